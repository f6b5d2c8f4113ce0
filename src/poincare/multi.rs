//! Poincaré sections and return maps of a rod on several supports ([`Supported`], issue 14):
//! the sections of [`super`] with the one contact site replaced by any face of any site.
//!
//! - [`MultiSection::Stroboscopic`]: Sigma_t = {tau = 0 mod 2 pi / omega} (eq. 14); the
//!   coordinates are the whole state `y` (2n values).
//! - [`MultiSection::Impact`] on face `(site K, side)`: Sigma_K+ = {x_d = +g, v_d > 0} or
//!   Sigma_K- = {x_d = -g, v_d < 0} (eq. 2 with the face's threshold and its inward velocity;
//!   `d` the site's dof, `g` the face's gap), the points just after the face engages. The
//!   reduced coordinates are eq. 3's `u = (tau, y without x_d)` (2n values; the phase in
//!   `[0, T)`).
//!
//! The Jacobian of `P^k` is the analytic one of [`super`]: the accumulated state-transition
//! matrix `Phi` of [`MultiExact::track_stm`] (the pieces and every face's saltation), and on an
//! impact section the projection onto the section at the final hit, with
//! `delta = Phi (dy0 - f0 dtau0)`: `dtau^ = -delta_d / v^_d`, `dy^ = (I - f^ e_d^T / v^_d)
//! delta` (`f0`, `f^` the vector fields of the engaged state at the start and at the hit; see
//! [`super`] for why `f^` belongs with the final saltation). For one two-sided site built by
//! [`Supported::from_system`] the maps are the one-site [`super::PoincareMap`]'s operation for
//! operation (`tests/supports_orbits.rs`).

use super::PoincareError;
use crate::integrate::multi::{FaceEvent, MultiExact, MultiState, MultiStep};
use crate::integrate::{IntegrateError, Time};
use crate::model::supports::{FaceSet, Side, Supported};
use nalgebra::{DMatrix, DVector};

/// A section of a multi-site model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MultiSection {
    /// Sigma_t (eq. 14): the start of every forcing period.
    Stroboscopic,
    /// The impacts on one face (eq. 2 generalised): face `side` of site `site` engaging.
    Impact {
        /// The site (index into [`Supported::sites`]).
        site: usize,
        /// The face.
        side: Side,
    },
}

impl MultiSection {
    /// The impact section of the paper's Sigma on a one-site model: site 0's positive face.
    pub const PAPER_IMPACT: MultiSection = MultiSection::Impact {
        site: 0,
        side: Side::Pos,
    };

    /// A short name for messages and file names: `time`, or `impact:K+` / `impact:K-`.
    pub fn label(self) -> String {
        match self {
            MultiSection::Stroboscopic => "time".into(),
            MultiSection::Impact { site, side } => {
                format!("impact:{site}{}", if side == Side::Pos { '+' } else { '-' })
            }
        }
    }

    /// The mirror section (`x -> -x`): the same site's other face; Sigma_t is its own mirror.
    pub fn mirror(self) -> MultiSection {
        match self {
            MultiSection::Stroboscopic => self,
            MultiSection::Impact { site, side } => MultiSection::Impact {
                site,
                side: match side {
                    Side::Pos => Side::Neg,
                    Side::Neg => Side::Pos,
                },
            },
        }
    }
}

/// Advance `state` to `until` with `integ`, calling `on_event` at every face switch.
///
/// # Errors
/// As [`MultiExact::step`].
pub fn run_until(
    integ: &mut MultiExact,
    state: &mut MultiState,
    until: Time,
    mut on_event: impl FnMut(&FaceEvent),
) -> Result<(), IntegrateError> {
    while integ.step(state, until)? == MultiStep::Contact {
        for e in integ.events() {
            on_event(e);
        }
    }
    Ok(())
}

/// The return map of one section of a [`Supported`] system at one forcing frequency.
#[derive(Debug, Clone)]
pub struct MultiMap {
    integ: MultiExact,
    section: MultiSection,
    /// Horizon in forcing periods for the search of the next impact (default 1000, as
    /// [`super::PoincareMap`]).
    pub max_periods: u64,
}

impl MultiMap {
    /// The map of `section` for `sup` at forcing frequency `omega` (dimensionless).
    ///
    /// # Errors
    /// As [`MultiExact::new`]; [`IntegrateError::InvalidParameter`] (key `section`) when the
    /// impact section names a site that does not exist or a face the site does not have.
    pub fn new(
        sup: &Supported,
        omega: f64,
        section: MultiSection,
    ) -> Result<MultiMap, PoincareError> {
        if let MultiSection::Impact { site, side } = section {
            let ok = sup.sites.get(site).is_some_and(|s| s.face(side).is_some());
            if !ok {
                let sign = if side == Side::Pos { '+' } else { '-' };
                return Err(PoincareError::Integrate(IntegrateError::InvalidParameter {
                    key: "section".into(),
                    value: format!("impact:{site}{sign}"),
                    allowed: format!(
                        "an existing face: site 0..{} with a stop on that side",
                        sup.sites.len()
                    ),
                }));
            }
        }
        Ok(MultiMap {
            integ: MultiExact::new(sup, omega)?,
            section,
            max_periods: 1000,
        })
    }

    /// The section.
    pub fn section(&self) -> MultiSection {
        self.section
    }

    /// The underlying integrator.
    pub fn integrator(&mut self) -> &mut MultiExact {
        &mut self.integ
    }

    /// The system.
    pub fn system(&self) -> &Supported {
        self.integ.system()
    }

    /// The forcing frequency omega.
    pub fn omega(&self) -> f64 {
        self.integ.omega()
    }

    /// The forcing period `T = 2 pi / omega`.
    pub fn period(&self) -> f64 {
        self.integ.period()
    }

    /// The impact face's dof and threshold (`+g` or `-g`), `None` on Sigma_t.
    fn face(&self) -> Option<(usize, Side, usize, f64)> {
        let MultiSection::Impact { site, side } = self.section else {
            return None;
        };
        let s = &self.system().sites[site];
        let g = s.face(side).expect("checked at construction").gap;
        let thr = if side == Side::Pos { g } else { -g };
        Some((site, side, s.dof, thr))
    }

    /// Whether `state` lies on the impact section (face engaged, on its threshold, moving in).
    fn on_impact_section(&self, state: &MultiState) -> bool {
        let Some((site, side, d, thr)) = self.face() else {
            return state.time.phase == 0.0;
        };
        let v = state.y[self.system().ndof() + d];
        let inward = if side == Side::Pos { v > 0.0 } else { v < 0.0 };
        state.faces.engaged(site, side) && state.y[d] == thr && inward
    }

    /// Run to the next impact on the section's face before `limit`; `false` if none.
    fn run_to_impact(
        &mut self,
        state: &mut MultiState,
        limit: Time,
        on_event: &mut impl FnMut(&FaceEvent),
    ) -> Result<bool, IntegrateError> {
        let (site, side, _, _) = self.face().expect("impact section");
        while self.integ.step(state, limit)? == MultiStep::Contact {
            let mut hit = false;
            for e in self.integ.events() {
                on_event(e);
                hit |= e.is_impact_on(site, side);
            }
            if hit {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Move `state` onto the section: to the next period start (Sigma_t) or to the next impact
    /// on the face. A state already on the section is left where it is.
    ///
    /// # Errors
    /// [`PoincareError::NoImpact`] if no impact on the face happens within `max_periods`.
    pub fn to_section(&mut self, state: &mut MultiState) -> Result<(), PoincareError> {
        match self.section {
            MultiSection::Stroboscopic => {
                if state.time.phase != 0.0 {
                    let next = Time::period_start(state.time.period + 1);
                    run_until(&mut self.integ, state, next, |_| {})?;
                }
                Ok(())
            }
            MultiSection::Impact { .. } => {
                if self.on_impact_section(state) {
                    return Ok(());
                }
                let limit = Time::period_start(state.time.period + self.max_periods);
                if self.run_to_impact(state, limit, &mut |_| {})? {
                    Ok(())
                } else {
                    Err(PoincareError::NoImpact {
                        omega: self.omega(),
                        periods: self.max_periods,
                    })
                }
            }
        }
    }

    /// Apply `P^k` to a state on the section, calling `on_event` at every face switch; with
    /// `jacobian` also return the Jacobian of `P^k` in the section's coordinates (2n x 2n).
    ///
    /// # Errors
    /// [`PoincareError::NotOnSection`] if `state` is not on the impact section (`offset` is
    /// `x_d` minus the threshold, `vc` the dof's velocity); [`PoincareError::NoImpact`] if an
    /// iterate finds no impact within `max_periods`; [`PoincareError::Integrate`].
    pub fn iterate(
        &mut self,
        state: &mut MultiState,
        k: usize,
        jacobian: bool,
        mut on_event: impl FnMut(&FaceEvent),
    ) -> Result<Option<DMatrix<f64>>, PoincareError> {
        let n = self.system().ndof();
        let face = self.face();
        if let Some((_, _, d, thr)) = face {
            if !self.on_impact_section(state) {
                return Err(PoincareError::NotOnSection {
                    offset: state.y[d] - thr,
                    vc: state.y[n + d],
                });
            }
        }
        let f0 = match (jacobian, face) {
            (true, Some(_)) => Some(self.integ.vector_field(state)?),
            _ => None,
        };
        self.integ.track_stm(jacobian);
        for _ in 0..k {
            let r = match face {
                None => {
                    let next = Time::period_start(state.time.period + 1);
                    run_until(&mut self.integ, state, next, &mut on_event).map(|_| true)
                }
                Some(_) => {
                    let limit = Time::period_start(state.time.period + self.max_periods);
                    self.run_to_impact(state, limit, &mut on_event)
                }
            };
            match r {
                Ok(true) => {}
                Ok(false) => {
                    self.integ.track_stm(false);
                    return Err(PoincareError::NoImpact {
                        omega: self.omega(),
                        periods: self.max_periods,
                    });
                }
                Err(e) => {
                    self.integ.track_stm(false);
                    return Err(e.into());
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
        let Some((_, _, d, _)) = face else {
            return Ok(Some(phi));
        };
        let f0 = f0.unwrap_or_else(|| DVector::zeros(2 * n));
        let f1 = self.integ.vector_field(state)?;
        let v1 = f1[d];
        let m = 2 * n;
        let mut jred = DMatrix::zeros(m, m);
        let cols = crate::poincare::reduced_indices(n, d);
        // Columns: d/dtau0 then d/dy0_j for j != d. delta = Phi (dy0 - f0 dtau0).
        let mut col = |jcol: usize, delta: DVector<f64>| {
            let dt = -delta[d] / v1;
            jred[(0, jcol)] = dt;
            for (r, &i) in cols.iter().enumerate() {
                jred[(r + 1, jcol)] = delta[i] + f1[i] * dt;
            }
        };
        col(0, -(&phi * &f0));
        for (r, &j) in cols.iter().enumerate() {
            col(r + 1, phi.column(j).into_owned());
        }
        Ok(Some(jred))
    }

    /// Reduced coordinates of a state on the section: `y` (Sigma_t) or `(phase, y without x_d)`
    /// (an impact section).
    pub fn coords(&self, state: &MultiState) -> DVector<f64> {
        match self.face() {
            None => state.y.clone(),
            Some((_, _, d, _)) => {
                let mut u = DVector::zeros(state.y.len());
                u[0] = state.time.phase;
                for (r, i) in (0..state.y.len()).filter(|&i| i != d).enumerate() {
                    u[r + 1] = state.y[i];
                }
                u
            }
        }
    }

    /// The state on the section with reduced coordinates `u`, in forcing period `period`. On an
    /// impact section the phase `u[0]` is wrapped into `[0, T)` and the face is engaged;
    /// `None` if the point is not on the section (velocity not inward, non-finite phase, or a
    /// negative period after wrapping).
    pub fn state_from(&self, u: &DVector<f64>, period: u64) -> Option<MultiState> {
        let sup = self.system();
        let n = sup.ndof();
        let Some((site, side, d, thr)) = self.face() else {
            return Some(MultiState {
                time: Time::period_start(period),
                faces: sup.faces_of(&u.as_slice()[..n]),
                y: u.clone(),
            });
        };
        let mut y = DVector::zeros(2 * n);
        for (r, i) in (0..2 * n).filter(|&i| i != d).enumerate() {
            y[i] = u[r + 1];
        }
        y[d] = thr;
        let v = y[n + d];
        let inward = if side == Side::Pos { v > 0.0 } else { v < 0.0 };
        if !inward || !u[0].is_finite() {
            return None;
        }
        let tp = self.period();
        let shift = (u[0] / tp).floor();
        let mut phase = u[0] - shift * tp;
        if phase >= tp {
            phase -= tp;
        }
        let p = period as i64 + shift as i64;
        if p < 0 {
            return None;
        }
        let faces = FaceSet(sup.faces_of(&y.as_slice()[..n]).0 | FaceSet::bit(site, side));
        Some(MultiState {
            time: Time {
                period: p as u64,
                phase: phase.max(0.0),
            },
            y,
            faces,
        })
    }
}
