//! Poincaré sections and return maps (paper Sections 3.1 and 6.1.1).
//!
//! - An impact section [`Section::Impact`] on face `f` (site `K`, side `+` or `-`):
//!   Sigma_f = {x_d = +g, v_d > 0} (positive face) or {x_d = -g, v_d < 0} (negative face), the
//!   points just after the face engages (`d` the site's dof, `g` the face's gap). The paper's
//!   Sigma (eq. 2) is the positive face of site 0, `0+` (its "site 1"), and the map P of eq. (3)
//!   runs from one impact on it to the next. A point of Sigma_f is `(tau, y)` with `x_d` on the
//!   threshold; its reduced coordinates (eq. 3's `(tau, x^r, v)`) are `u = (tau, y without x_d)`,
//!   2n values (the phase in `[0, T)`).
//! - [`Section::Stroboscopic`]: Sigma_t = {tau = 0 mod 2 pi / omega} (eq. 14); the coordinates
//!   are the whole state `y`, 2n values.
//!
//! On request the Jacobian of `P^k` in these coordinates, computed analytically: the product
//! `Phi` of the pieces' state-transition matrices and of the saltation matrices of the switches
//! (the identity for an elastic face; a jump in the velocity rows with a dashpot, see
//! [`ExactIntegrator::track_stm`]), and for an impact section the projection onto the section
//! at the final hit: with `delta = Phi (dy0 - f0 dtau0)`,
//! `dtau^ = -delta_d / v^_d` and `dy^ = (I - f^ e_d^T / v^_d) delta`. Here `f0` and `f^` are
//! the vector fields of the engaged state at the start and at the hit, the states in which the
//! points of the section lie: `f0` is the field the map starts with, and `f^` belongs with
//! `Phi` including the final switch's saltation (`(I - f+ e_d^T / v_d) S = I - f- e_d^T / v_d`,
//! so the result is the projection along the free-flight field `f-` the hit arrives with).
//! Nothing here assumes `f+ = f-`.

use crate::integrate::{
    exact::ExactIntegrator, run_to_event, run_until, Event, IntegrateError, Integrator, State, Time,
};
use crate::model::{FaceId, FaceSet, Side, System};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub mod lyapunov;
pub use lyapunov::{largest_lyapunov, LyapunovEstimate, Verdict};

/// Which kind of Poincaré section (a task's setting; the face of an impact section is a
/// separate setting, resolved into a [`Section`] by [`Section::of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum SectionKind {
    /// An impact section (eq. 2): the impacts on one face (by default the paper's site 1, `0+`).
    #[default]
    Impact,
    /// The stroboscopic section Sigma_t (eq. 14): the start of every forcing period.
    #[cfg_attr(feature = "cli", value(name = "time"))]
    #[serde(rename = "time")]
    Stroboscopic,
}

/// A Poincaré section of a model: Sigma_t, or the impact section of one face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Section {
    /// Sigma_t (eq. 14): the start of every forcing period.
    Stroboscopic,
    /// The impacts on one face (eq. 2 generalised): the face engaging.
    Impact(FaceId),
}

impl Section {
    /// The paper's Sigma (eq. 2): the impacts on site 0's positive face.
    pub const PAPER_IMPACT: Section = Section::Impact(FaceId::PAPER_SITE1);

    /// The section of `kind` on `sys`: an impact section on `face`, by default the model's
    /// reference face ([`System::reference_face`]: `0+`, or `0-` when site 0 has no positive
    /// face).
    ///
    /// # Errors
    /// [`PoincareError::Integrate`] with an invalid value of `face` when the model has no such
    /// face.
    pub fn of(
        kind: SectionKind,
        face: Option<FaceId>,
        sys: &System,
    ) -> Result<Section, PoincareError> {
        match kind {
            SectionKind::Stroboscopic => Ok(Section::Stroboscopic),
            SectionKind::Impact => {
                let f = face.unwrap_or_else(|| sys.reference_face());
                if sys.face(f).is_none() {
                    return Err(PoincareError::Integrate(IntegrateError::InvalidParameter {
                        key: "face".into(),
                        value: f.to_string(),
                        allowed: format!("a face of the model: {}", face_list(sys)),
                    }));
                }
                Ok(Section::Impact(f))
            }
        }
    }

    /// The kind of the section.
    pub fn kind(self) -> SectionKind {
        match self {
            Section::Stroboscopic => SectionKind::Stroboscopic,
            Section::Impact(_) => SectionKind::Impact,
        }
    }

    /// The face of an impact section.
    pub fn face(self) -> Option<FaceId> {
        match self {
            Section::Stroboscopic => None,
            Section::Impact(f) => Some(f),
        }
    }

    /// A short name for messages and file names: `time`, or `impact:K+` / `impact:K-`.
    pub fn label(self) -> String {
        match self {
            Section::Stroboscopic => "time".into(),
            Section::Impact(f) => format!("impact:{f}"),
        }
    }

    /// The mirror section (`x -> -x`): the same site's other face; Sigma_t is its own mirror.
    pub fn mirror(self) -> Section {
        match self {
            Section::Stroboscopic => self,
            Section::Impact(f) => Section::Impact(f.mirror()),
        }
    }
}

/// The faces of `sys` for a message (`0+, 0-, 1+`).
pub fn face_list(sys: &System) -> String {
    sys.faces()
        .map(|f| f.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The name of face `f` of `sys` in messages: `site 1` / `site 2` for the paper's form
/// ([`System::paper_form`]), else `face K+`.
pub fn face_name(sys: &System, f: FaceId) -> String {
    if sys.paper_form() {
        format!("site {}", f.side.paper_site())
    } else {
        format!("face {f}")
    }
}

/// Errors of the return maps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoincareError {
    /// The integration failed.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// No impact on the section's face within the search horizon.
    #[error(
        "no impact on the section ({face}) within {periods} forcing periods at omega = {omega}"
    )]
    NoImpact {
        /// Forcing frequency.
        omega: f64,
        /// The horizon searched.
        periods: u64,
        /// The section's face ([`face_name`]: `site 1` for the paper's Sigma).
        face: String,
    },
    /// The tangent vector of [`largest_lyapunov`] left the floating-point range over one
    /// iterate even when the iterate was split (on Sigma_t) into the finest sub-intervals.
    #[error(
        "the tangent vector of the Lyapunov estimate grew by {growth:e} over {span} at omega = {omega} (outside [1e-200, 1e200], the range kept for its logarithm): the exponent per iterate is beyond what one iterate resolves; use the time section (it splits the period) or a larger omega"
    )]
    TangentOutOfRange {
        /// Forcing frequency.
        omega: f64,
        /// The growth factor `|J u| / |u|` found (0 or infinite when it over- or underflowed).
        growth: f64,
        /// Over what: one impact-map iterate, or the finest sub-interval of a period.
        span: String,
    },
    /// A point handed to the impact map does not lie on the section.
    #[error(
        "state is not on the impact section: x_c - x1 = {offset}, v_c = {vc} (need 0 and > 0)"
    )]
    NotOnSection {
        /// `x_d` minus the face's threshold.
        offset: f64,
        /// `v_d` (its sign must be the face's inward one).
        vc: f64,
    },
}

/// The return map of one section for one system and forcing frequency.
#[derive(Debug, Clone)]
pub struct PoincareMap {
    integ: ExactIntegrator,
    section: Section,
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
    /// The map of section `kind` for `sys` at forcing frequency `omega`, an impact section on
    /// the model's reference face (the paper's Sigma, `0+`).
    ///
    /// # Errors
    /// As [`ExactIntegrator::new`]; as [`Section::of`].
    pub fn new(sys: &System, omega: f64, kind: SectionKind) -> Result<PoincareMap, PoincareError> {
        PoincareMap::on(sys, omega, Section::of(kind, None, sys)?)
    }

    /// The map of `section` for `sys` at forcing frequency `omega`.
    ///
    /// # Errors
    /// As [`ExactIntegrator::new`]; [`IntegrateError::InvalidParameter`] (key `face`) when the
    /// impact section names a face the model does not have.
    pub fn on(sys: &System, omega: f64, section: Section) -> Result<PoincareMap, PoincareError> {
        if let Section::Impact(f) = section {
            Section::of(SectionKind::Impact, Some(f), sys)?;
        }
        Ok(PoincareMap {
            integ: ExactIntegrator::new(sys, omega)?,
            section,
            max_periods: 1000,
        })
    }

    /// The section's kind.
    pub fn kind(&self) -> SectionKind {
        self.section.kind()
    }

    /// The section.
    pub fn section(&self) -> Section {
        self.section
    }

    /// The underlying integrator.
    pub fn integrator(&mut self) -> &mut ExactIntegrator {
        &mut self.integ
    }

    /// The system.
    pub fn system(&self) -> &System {
        self.integ.system()
    }

    /// The forcing frequency omega.
    pub fn omega(&self) -> f64 {
        self.integ.omega()
    }

    /// Forcing period T.
    pub fn period(&self) -> f64 {
        self.integ.period()
    }

    /// The impact face, its dof and threshold (`+g` or `-g`), `None` on Sigma_t.
    fn face(&self) -> Option<(FaceId, usize, f64)> {
        let f = self.section.face()?;
        let sys = self.system();
        Some((f, sys.dof(f), sys.threshold(f)))
    }

    fn no_impact(&self) -> PoincareError {
        let f = self.section.face().unwrap_or(FaceId::PAPER_SITE1);
        PoincareError::NoImpact {
            omega: self.integ.omega(),
            periods: self.max_periods,
            face: face_name(self.system(), f),
        }
    }

    /// Move `state` onto the section: to the next period start (Sigma_t) or to the next impact
    /// on the section's face. A state already on the section is left where it is.
    ///
    /// # Errors
    /// [`PoincareError::NoImpact`] if no impact happens within `max_periods`.
    pub fn to_section(&mut self, state: &mut State) -> Result<(), PoincareError> {
        match self.face() {
            None => {
                if state.time.phase != 0.0 {
                    let next = Time::period_start(state.time.period + 1);
                    run_until(&mut self.integ, state, next, |_, _| {})?;
                }
                Ok(())
            }
            Some((f, _, _)) => {
                if self.on_impact_section(state) {
                    return Ok(());
                }
                let limit = Time::period_start(state.time.period + self.max_periods);
                match run_to_event(&mut self.integ, state, limit, |e| e.is_impact_on(f))? {
                    Some(_) => Ok(()),
                    None => Err(self.no_impact()),
                }
            }
        }
    }

    /// Whether `state` lies on the impact section: the face engaged, its site on the threshold,
    /// moving in.
    fn on_impact_section(&self, state: &State) -> bool {
        let Some((f, d, thr)) = self.face() else {
            return state.time.phase == 0.0;
        };
        let v = state.y[self.system().ndof() + d];
        let inward = match f.side {
            Side::Pos => v > 0.0,
            Side::Neg => v < 0.0,
        };
        state.faces.contains(f) && state.y[d] == thr && inward
    }

    /// Apply `P^k` to a state on the section, calling `on_event` at every contact switch; with
    /// `jacobian` also return the Jacobian of `P^k` in the section's coordinates
    /// ([`PoincareMap::iterate_with_jacobian`]).
    ///
    /// # Errors
    /// [`PoincareError::NotOnSection`] if `state` is not on the impact section;
    /// [`PoincareError::NoImpact`] if an iterate finds no impact within `max_periods`.
    pub fn iterate(
        &mut self,
        state: &mut State,
        k: usize,
        jacobian: bool,
        mut on_event: impl FnMut(&Event),
    ) -> Result<Option<MapJacobian>, PoincareError> {
        if jacobian {
            return self.iterate_with_jacobian(state, k, on_event).map(Some);
        }
        self.check_on_section(state)?;
        self.integ.track_stm(false);
        self.advance(state, k, &mut on_event)?;
        Ok(None)
    }

    /// [`PoincareMap::iterate`] with the Jacobian of `P^k` in the section's coordinates.
    ///
    /// # Errors
    /// As [`PoincareMap::iterate`].
    pub fn iterate_with_jacobian(
        &mut self,
        state: &mut State,
        k: usize,
        mut on_event: impl FnMut(&Event),
    ) -> Result<MapJacobian, PoincareError> {
        let n = self.integ.system().ndof();
        let face = self.face();
        self.check_on_section(state)?;
        let f0 = match face {
            Some(_) => Some(self.integ.vector_field(state)?),
            None => None,
        };
        self.integ.track_stm(true);
        self.advance(state, k, &mut on_event)?;
        let phi = self
            .integ
            .stm()
            .cloned()
            .unwrap_or_else(|| DMatrix::identity(2 * n, 2 * n));
        self.integ.track_stm(false);
        let jac = match face {
            None => phi,
            Some((_, c, _)) => {
                let f0 = f0.unwrap_or_else(|| DVector::zeros(2 * n));
                let f1 = self.integ.vector_field(state)?;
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
        Ok(MapJacobian { jacobian: jac })
    }

    /// [`PoincareError::NotOnSection`] unless `state` lies on the impact section (always `Ok`
    /// on Sigma_t).
    fn check_on_section(&self, state: &State) -> Result<(), PoincareError> {
        if let Some((_, d, thr)) = self.face() {
            if !self.on_impact_section(state) {
                let n = self.integ.system().ndof();
                return Err(PoincareError::NotOnSection {
                    offset: state.y[d] - thr,
                    vc: state.y[n + d],
                });
            }
        }
        Ok(())
    }

    /// The `k` iterates of `P` (periods on Sigma_t, impacts on the face otherwise), the state
    /// transition matrix tracked as the caller set it; tracking off on an error.
    fn advance(
        &mut self,
        state: &mut State,
        k: usize,
        on_event: &mut impl FnMut(&Event),
    ) -> Result<(), PoincareError> {
        let face = self.face();
        for _ in 0..k {
            crate::cancel::point();
            match face {
                None => {
                    let next = Time::period_start(state.time.period + 1);
                    if let Err(e) = run_until(&mut self.integ, state, next, |e, _| on_event(e)) {
                        self.integ.track_stm(false);
                        return Err(e.into());
                    }
                }
                Some((f, _, _)) => {
                    let limit = Time::period_start(state.time.period + self.max_periods);
                    let hit = run_to_event(&mut self.integ, state, limit, |e| {
                        on_event(e);
                        e.is_impact_on(f)
                    });
                    match hit {
                        Ok(Some(_)) => {}
                        Ok(None) => {
                            self.integ.track_stm(false);
                            return Err(self.no_impact());
                        }
                        Err(e) => {
                            self.integ.track_stm(false);
                            return Err(e.into());
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Reduced coordinates of a state on the section: `y` (Sigma_t) or `(phase, y without x_d)`
    /// (an impact section; the time enters through its phase in `[0, T)`).
    pub fn coords(&self, state: &State) -> DVector<f64> {
        let mut u = DVector::zeros(state.y.len());
        self.coords_into(state, &mut u);
        u
    }

    /// [`PoincareMap::coords`] into `out` (length `2n`), allocating nothing (the basin loop's
    /// per-iterate coordinates).
    pub fn coords_into(&self, state: &State, out: &mut DVector<f64>) {
        match self.face() {
            None => out.copy_from(&state.y),
            Some((_, c, _)) => {
                out[0] = state.time.phase;
                // The reduced indices (`reduced_indices`): every coordinate but x_d.
                let idx = (0..state.y.len()).filter(|&i| i != c);
                for (r, i) in idx.enumerate() {
                    out[r + 1] = state.y[i];
                }
            }
        }
    }

    /// The state on the section with reduced coordinates `u`, in forcing period `period`.
    /// On an impact section the phase `u[0]` is wrapped into `[0, T)` and the face is engaged.
    /// Returns `None` if the point is not on the section (velocity not inward, a non-finite
    /// phase, or a negative period after wrapping).
    pub fn state_from(&self, u: &DVector<f64>, period: u64) -> Option<State> {
        let sys = self.integ.system();
        let n = sys.ndof();
        let Some((f, c, thr)) = self.face() else {
            return Some(State {
                time: Time::period_start(period),
                faces: sys.faces_of(&u.as_slice()[..n]),
                y: u.clone(),
            });
        };
        let tp = self.period();
        let mut y = DVector::zeros(2 * n);
        for (r, &i) in reduced_indices(n, c).iter().enumerate() {
            y[i] = u[r + 1];
        }
        y[c] = thr;
        let v = y[n + c];
        let inward = match f.side {
            Side::Pos => v > 0.0,
            Side::Neg => v < 0.0,
        };
        if v.is_nan() || !inward || !u[0].is_finite() {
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
        let faces = FaceSet(sys.faces_of(&y.as_slice()[..n]).0 | f.bit());
        Some(State {
            time: Time {
                period: p as u64,
                phase: phase.max(0.0),
            },
            y,
            faces,
        })
    }
}

/// Indices of `y` kept in an impact section's reduced coordinates: all but the face's `x_d`.
pub fn reduced_indices(n: usize, c: usize) -> Vec<usize> {
    (0..2 * n).filter(|&i| i != c).collect()
}
