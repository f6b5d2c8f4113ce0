//! Poincaré sections and return maps (paper Sections 3.1 and 6.1.1).
//!
//! - [`SectionKind::Impact`]: Sigma = {x_c = +x1, v_c > 0} (eq. 2), the map P of eq. (3) from
//!   one impact on site 1 to the next. A point of Sigma is `(tau, y)` with `x_c = x1`; its
//!   reduced coordinates (eq. 3's `(tau, x^r, v)`) are `u = (tau, y without x_c)`, 2n values.
//! - [`SectionKind::Stroboscopic`]: Sigma_t = {tau = 0 mod 2 pi / omega} (eq. 14); the
//!   coordinates are the whole state `y`, 2n values.
//!
//! On request the Jacobian of `P^k` in these coordinates, computed analytically: the product
//! `Phi` of the pieces' state-transition matrices and of the saltation matrices of the switches
//! (the identity for undamped contact; a jump in the velocity rows with the contact dashpot, see
//! [`ExactIntegrator::track_stm`]), and for Sigma the projection onto the section at the final
//! hit: with `delta = Phi (dy0 - f0 dtau0)`,
//! `dtau^ = -delta_c / v^_c` and `dy^ = (I - f^ e_c^T / v^_c) delta`. Here `f0` and `f^` are
//! the vector fields of the engaged state (site 1) at the start and at the hit, the states in
//! which the points of Sigma lie: `f0` is the field the map starts with, and `f^` belongs with
//! `Phi` including the final switch's saltation (`(I - f+ e_c^T / v_c) S = I - f- e_c^T / v_c`,
//! so the result is the projection along the free-flight field `f-` the hit arrives with).
//! Nothing here assumes `f+ = f-`.

use crate::integrate::{
    exact::ExactIntegrator, run_to_event, run_until, Event, IntegrateError, Integrator, State, Time,
};
use crate::model::{ContactState, System};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub mod lyapunov;
pub mod multi;
pub use lyapunov::{largest_lyapunov, LyapunovEstimate};

/// Which Poincaré section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum SectionKind {
    /// The impact section Sigma (eq. 2): site 1 engaged with `v_c > 0`.
    #[default]
    Impact,
    /// The stroboscopic section Sigma_t (eq. 14): the start of every forcing period.
    #[cfg_attr(feature = "cli", value(name = "time"))]
    #[serde(rename = "time")]
    Stroboscopic,
}

/// Errors of the return maps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoincareError {
    /// The integration failed.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// No impact on Sigma within the search horizon.
    #[error(
        "no impact on the section (site 1) within {periods} forcing periods at omega = {omega}"
    )]
    NoImpact {
        /// Forcing frequency.
        omega: f64,
        /// The horizon searched.
        periods: u64,
    },
    /// A point handed to the impact map does not lie on Sigma.
    #[error(
        "state is not on the impact section: x_c - x1 = {offset}, v_c = {vc} (need 0 and > 0)"
    )]
    NotOnSection {
        /// `x_c - x1`.
        offset: f64,
        /// `v_c`.
        vc: f64,
    },
}

/// The return map of one section for one system and forcing frequency.
#[derive(Debug, Clone)]
pub struct PoincareMap {
    integ: ExactIntegrator,
    kind: SectionKind,
    /// Horizon in forcing periods for the search of the next impact (default 1000).
    pub max_periods: u64,
}

/// The result of `P^k` with its Jacobian.
#[derive(Debug, Clone)]
pub struct MapJacobian {
    /// Jacobian of the reduced coordinates, 2n x 2n.
    pub jacobian: DMatrix<f64>,
}

impl PoincareMap {
    /// The map of section `kind` for `sys` at forcing frequency `omega`.
    ///
    /// # Errors
    /// As [`ExactIntegrator::new`].
    pub fn new(sys: &System, omega: f64, kind: SectionKind) -> Result<PoincareMap, PoincareError> {
        Ok(PoincareMap {
            integ: ExactIntegrator::new(sys, omega)?,
            kind,
            max_periods: 1000,
        })
    }

    /// The section.
    pub fn kind(&self) -> SectionKind {
        self.kind
    }

    /// The underlying integrator.
    pub fn integrator(&mut self) -> &mut ExactIntegrator {
        &mut self.integ
    }

    /// The system.
    pub fn system(&self) -> &System {
        self.integ.system()
    }

    /// Forcing period T.
    pub fn period(&self) -> f64 {
        self.integ.period()
    }

    /// Move `state` onto the section: to the next period start (Sigma_t) or to the next impact on
    /// site 1 (Sigma). A state already on the section is left where it is.
    ///
    /// # Errors
    /// [`PoincareError::NoImpact`] if no impact happens within `max_periods`.
    pub fn to_section(&mut self, state: &mut State) -> Result<(), PoincareError> {
        match self.kind {
            SectionKind::Stroboscopic => {
                if state.time.phase != 0.0 {
                    let next = Time::period_start(state.time.period + 1);
                    run_until(&mut self.integ, state, next, |_, _| {})?;
                }
                Ok(())
            }
            SectionKind::Impact => {
                if self.on_impact_section(state) {
                    return Ok(());
                }
                let limit = Time::period_start(state.time.period + self.max_periods);
                match run_to_event(&mut self.integ, state, limit, |e| e.is_impact_section())? {
                    Some(_) => Ok(()),
                    None => Err(PoincareError::NoImpact {
                        omega: self.integ.omega(),
                        periods: self.max_periods,
                    }),
                }
            }
        }
    }

    fn on_impact_section(&self, state: &State) -> bool {
        let sys = self.integ.system();
        state.contact == ContactState::Site1
            && state.xc(sys) == sys.contact.gap1
            && state.vc(sys) > 0.0
    }

    /// Apply `P^k` to a state on the section, calling `on_event` at every contact switch; with
    /// `jacobian` also return the Jacobian of `P^k` in the section's coordinates.
    ///
    /// # Errors
    /// [`PoincareError::NotOnSection`] if `state` is not on Sigma (impact map);
    /// [`PoincareError::NoImpact`] if an iterate finds no impact within `max_periods`.
    pub fn iterate(
        &mut self,
        state: &mut State,
        k: usize,
        jacobian: bool,
        mut on_event: impl FnMut(&Event),
    ) -> Result<Option<MapJacobian>, PoincareError> {
        let sys_c = self.integ.system().contact;
        let n = self.integ.system().ndof();
        if self.kind == SectionKind::Impact && !self.on_impact_section(state) {
            return Err(PoincareError::NotOnSection {
                offset: state.y[sys_c.dof] - sys_c.gap1,
                vc: state.y[n + sys_c.dof],
            });
        }
        let f0 = if jacobian && self.kind == SectionKind::Impact {
            Some(self.integ.vector_field(state))
        } else {
            None
        };
        self.integ.track_stm(jacobian);
        for _ in 0..k {
            match self.kind {
                SectionKind::Stroboscopic => {
                    let next = Time::period_start(state.time.period + 1);
                    run_until(&mut self.integ, state, next, |e, _| on_event(e))?;
                }
                SectionKind::Impact => {
                    let limit = Time::period_start(state.time.period + self.max_periods);
                    let hit = run_to_event(&mut self.integ, state, limit, |e| {
                        on_event(e);
                        e.is_impact_section()
                    })?;
                    if hit.is_none() {
                        self.integ.track_stm(false);
                        return Err(PoincareError::NoImpact {
                            omega: self.integ.omega(),
                            periods: self.max_periods,
                        });
                    }
                }
            }
        }
        if !jacobian {
            return Ok(None);
        }
        let phi = self
            .integ
            .stm()
            .cloned()
            .unwrap_or_else(|| DMatrix::identity(2 * n, 2 * n));
        self.integ.track_stm(false);
        let jac = match self.kind {
            SectionKind::Stroboscopic => phi,
            SectionKind::Impact => {
                let f0 = f0.unwrap_or_else(|| DVector::zeros(2 * n));
                let f1 = self.integ.vector_field(state);
                let c = sys_c.dof;
                let v1 = f1[c];
                // Columns: d/dtau0 then d/dy0_j for j != c. delta = Phi (dy0 - f0 dtau0).
                let m = 2 * n;
                let mut jred = DMatrix::zeros(m, m);
                let cols = reduced_indices(n, c);
                let mut col = |jcol: usize, delta: DVector<f64>| {
                    let dt = -delta[c] / v1;
                    jred[(0, jcol)] = dt;
                    for (r, &i) in cols.iter().enumerate() {
                        jred[(r + 1, jcol)] = delta[i] + f1[i] * dt;
                    }
                };
                col(0, -(&phi * &f0));
                for (r, &j) in cols.iter().enumerate() {
                    col(r + 1, phi.column(j).into_owned());
                }
                jred
            }
        };
        Ok(Some(MapJacobian { jacobian: jac }))
    }

    /// Reduced coordinates of a state on the section: `y` (Sigma_t) or `(phase, y without x_c)`
    /// (Sigma; the time enters through its phase in `[0, T)`).
    pub fn coords(&self, state: &State) -> DVector<f64> {
        let mut u = DVector::zeros(state.y.len());
        self.coords_into(state, &mut u);
        u
    }

    /// [`PoincareMap::coords`] into `out` (length `2n`), allocating nothing (the basin loop's
    /// per-iterate coordinates, issue 13).
    pub fn coords_into(&self, state: &State, out: &mut DVector<f64>) {
        match self.kind {
            SectionKind::Stroboscopic => out.copy_from(&state.y),
            SectionKind::Impact => {
                let c = self.integ.system().contact.dof;
                out[0] = state.time.phase;
                // The reduced indices (`reduced_indices`): every coordinate but x_c.
                let idx = (0..state.y.len()).filter(|&i| i != c);
                for (r, i) in idx.enumerate() {
                    out[r + 1] = state.y[i];
                }
            }
        }
    }

    /// The state on the section with reduced coordinates `u`, in forcing period `period`.
    /// For Sigma the phase `u[0]` is wrapped into `[0, T)`. Returns `None` if the point is not on
    /// Sigma (`v_c <= 0`).
    pub fn state_from(&self, u: &DVector<f64>, period: u64) -> Option<State> {
        let sys = self.integ.system();
        let n = sys.ndof();
        match self.kind {
            SectionKind::Stroboscopic => {
                let c = &sys.contact;
                Some(State {
                    time: Time::period_start(period),
                    contact: ContactState::of_displacement(u[c.dof], c.gap1, c.gap2),
                    y: u.clone(),
                })
            }
            SectionKind::Impact => {
                let c = sys.contact.dof;
                let tp = self.period();
                let mut y = DVector::zeros(2 * n);
                for (r, &i) in reduced_indices(n, c).iter().enumerate() {
                    y[i] = u[r + 1];
                }
                y[c] = sys.contact.gap1;
                if y[n + c].is_nan() || y[n + c] <= 0.0 || !u[0].is_finite() {
                    return None;
                }
                let shift = (u[0] / tp).floor();
                let mut phase = u[0] - shift * tp;
                if phase >= tp {
                    phase -= tp;
                }
                let p = period as i64 + shift as i64;
                if p < 0 {
                    return None;
                }
                Some(State {
                    time: Time {
                        period: p as u64,
                        phase: phase.max(0.0),
                    },
                    y,
                    contact: ContactState::Site1,
                })
            }
        }
    }
}

/// Indices of `y` kept in the impact section's reduced coordinates: all but `x_c`.
pub fn reduced_indices(n: usize, c: usize) -> Vec<usize> {
    (0..2 * n).filter(|&i| i != c).collect()
}
