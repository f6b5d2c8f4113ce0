//! Continuation of periodic orbits in a parameter (paper Section 4.2), bifurcation detection and
//! location.
//!
//! - Sequential continuation (the paper's): the orbit at `alpha_j` is the Newton guess at
//!   `alpha_{j+1}`.
//! - Pseudo-arclength (`arclength = true`): unknowns `z = (u, alpha)`, secant predictor
//!   `z_pred = z_j + h t_j`, corrector Newton on `[F(u, alpha); t_j . (z - z_pred)] = 0` with
//!   `dF/du` analytic and `dF/dalpha` by central differences. It passes folds, so unstable parts
//!   of a branch are traced (the broken lines of Figs. 7 and 17).
//!
//! At every accepted point the test functions of [`testfn`] are evaluated (fold `det(J - I)`,
//! flip `det(J + I)`, Neimark-Sacker bialternate product, on symmetric orbits `det(DG -+ I)` of
//! the half-period map `G = R o P_{nT/2}`, on asymmetric ones the symmetry defect); a sign
//! change between two points is located by bisection along the segment to `1e-9` in the
//! parameter. A change in the number of impacts per period is located likewise and reported as
//! `impact_count_change` when no multiplier leaves the unit circle (paper 6.1.1), else as
//! `grazing`. A step is accepted only if it passes the branch guard ([`GuardSettings`]); else
//! it is halved and retried. [`run_tree`] follows what is born at the located points
//! ([`switch`]), [`curve`] follows a located point in a second parameter. The algorithm, its
//! rules and their limits: docs/continuation.md.

pub mod curve;
mod engine;
pub mod graze_linear;
mod locate;
pub mod switch;
pub mod testfn;

pub use crate::stop::{GuardFailure, Stop};
pub use curve::{
    curve_from, run_curve, CurveEvent, CurveKind, CurvePoint, CurveResult, CurveSettings,
    StableSide,
};
pub use engine::{continue_branch, Branch, CORRECTOR_JUMP};
pub use switch::{run_tree, BirthPoint, BranchOrigin, BranchTree, FailedSwitch, TreeNode};
pub use testfn::TestValues;

use crate::integrate::State;
use crate::model::{FaceId, ModelConfig, ModelError, ModelKey};
use crate::orbit::{NewtonSettings, OrbitError};
use crate::poincare::SectionKind;
use nalgebra::{Complex, DVector};
use serde::Serialize;

/// The continuation parameter: the forcing frequency, or any numeric model key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    /// omega = Omega / omega0.
    Omega,
    /// A model value by its key (e.g. `contact.gap1`, `sdof.beta`), set by
    /// [`ModelKey::set_f64`].
    Model(ModelKey),
}

impl Param {
    /// Parse `omega` or a model key.
    ///
    /// # Errors
    /// [`ModelError::UnknownKey`] for a name that is neither.
    pub fn parse(s: &str) -> Result<Param, ModelError> {
        if s == "omega" {
            Ok(Param::Omega)
        } else {
            s.parse().map(Param::Model)
        }
    }

    /// The name (`omega` or the key).
    pub fn name(&self) -> String {
        match self {
            Param::Omega => "omega".into(),
            Param::Model(k) => k.name(),
        }
    }
}

/// A swept forcing frequency `w` (field `key`: a sweep's end, a scan's) must lie in
/// [`crate::integrate::OMEGA_RANGE`], the integrator's range (refused there only per cell or per
/// point: a sweep past it ran to exit 0 with "failed" cells).
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming `key` and the range.
pub fn check_omega_range(key: &str, w: f64) -> Result<(), ModelError> {
    let (lo, hi) = crate::integrate::OMEGA_RANGE;
    if (lo..=hi).contains(&w) {
        return Ok(());
    }
    Err(ModelError::InvalidParameter(crate::model::InvalidValue::new(
        key,
        crate::model::validate::show(w),
        format!("a number in [{lo:e}, {hi:e}] (omega = Omega / omega0, four decades either side of the fundamental)"),
    )))
}

/// A model and forcing frequency with the parameter applied, and the model validated.
///
/// # Errors
/// [`ModelError::InvalidParameter`] if the value is not finite or the model refuses it.
pub fn with_param(
    cfg: &ModelConfig,
    omega: f64,
    p: &Param,
    value: f64,
) -> Result<(ModelConfig, f64), ModelError> {
    match p {
        Param::Omega => Ok((cfg.clone(), value)),
        Param::Model(key) => {
            let mut c = cfg.clone();
            key.set_f64(&mut c, value)?;
            c.validate()?;
            Ok((c, omega))
        }
    }
}

/// Errors of continuation.
#[derive(Debug, thiserror::Error)]
pub enum ContinuationError {
    /// Bad parameter or model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The first orbit could not be found.
    #[error("no periodic orbit at the start of the branch: {0}")]
    Start(OrbitError),
    /// Building the map failed.
    #[error(transparent)]
    Map(#[from] crate::poincare::PoincareError),
    /// No located point of the kind asked for (a numerical failure, not bad input): the
    /// `curve` task's search around its start frequency found none, or the curve could not
    /// start from it.
    #[error("no {what}: {cause}")]
    NotFound {
        /// What was searched, e.g. `flip point within 4.4 +- 0.1 in omega`.
        what: String,
        /// Why none was found.
        cause: String,
    },
    /// A setting is out of its range.
    #[error("{key} = {value}: allowed {allowed}")]
    Setting {
        /// The field.
        key: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// The branch guard: a step is accepted only if the corrected point stayed on the branch
/// (docs/continuation.md, "Branch guard"). Defaults in brackets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GuardSettings {
    /// Check the guard at all (true). Off, every converged correction is accepted (the
    /// behaviour before the guard).
    pub enabled: bool,
    /// Reject a correction that needed more Newton iterations than this (12: from a
    /// neighbour on the branch Newton converges quadratically in 2-6; more means it wandered).
    pub max_iterations: usize,
    /// Largest angle in degrees between two successive secants in the metric
    /// `w |du|^2 + dp^2` (90: the branch must not reverse; 45 rejected two steps at the
    /// beam's cyclic fold that it passes correctly, docs/continuation.md).
    pub max_angle_deg: f64,
}

impl Default for GuardSettings {
    fn default() -> Self {
        GuardSettings {
            enabled: true,
            max_iterations: 12,
            max_angle_deg: 90.0,
        }
    }
}

/// Settings of a continuation run.
#[derive(Debug, Clone)]
pub struct ContinuationSettings {
    /// The parameter (omega).
    pub param: Param,
    /// Start value (0).
    pub from: f64,
    /// End value (1).
    pub to: f64,
    /// Step in the parameter (sequential) or initial arclength step (arclength) (0.01).
    /// Sequential steps halve on a rejection down to `step / 64` and grow by 1.5 up to `step`;
    /// arclength steps halve down to `1e-6 step` and grow by 1.3 up to `20 step`.
    pub step: f64,
    /// Section the orbits are solved on (impact).
    pub section: SectionKind,
    /// The face of an impact section (`None`: the model's reference face, the paper's site 1).
    pub face: Option<FaceId>,
    /// Map iterates of the fixed point (impacts per orbit on Sigma, periods on Sigma_t) (1).
    pub k: usize,
    /// Pseudo-arclength instead of sequential continuation (false).
    pub arclength: bool,
    /// Locate bifurcations by bisection (true).
    pub locate: bool,
    /// Maximum number of branch points (10000).
    pub max_points: usize,
    /// Newton settings.
    pub newton: NewtonSettings,
    /// The branch guard.
    pub guard: GuardSettings,
    /// Branch-switching depth for [`run_tree`]: 0 follows only the first branch, `d` follows
    /// what is born at each located point of the branches of depth `< d` (0).
    pub switch: usize,
}

/// The most points of a continued branch (10000, [`ContinuationSettings::max_points`]'s
/// default; the command line does not change it).
pub const MAX_BRANCH_POINTS: usize = 10_000;

impl Default for ContinuationSettings {
    fn default() -> Self {
        ContinuationSettings::new(Param::Omega, 0.0, 1.0, 0.01, SectionKind::Impact)
    }
}

impl ContinuationSettings {
    /// Sequential continuation from `from` to `to` in steps of `step` on `section`.
    pub fn new(param: Param, from: f64, to: f64, step: f64, section: SectionKind) -> Self {
        ContinuationSettings {
            param,
            from,
            to,
            step,
            section,
            face: None,
            k: 1,
            arclength: false,
            locate: true,
            max_points: MAX_BRANCH_POINTS,
            newton: NewtonSettings::default(),
            guard: GuardSettings::default(),
            switch: 0,
        }
    }

    /// Check the ranges.
    ///
    /// # Errors
    /// [`ContinuationError::Setting`] naming the field.
    pub fn validate(&self) -> Result<(), ContinuationError> {
        let bad = |key, value: String, allowed| {
            Err(ContinuationError::Setting {
                key,
                value,
                allowed,
            })
        };
        if !self.from.is_finite() || !self.to.is_finite() || self.from == self.to {
            return bad("to", self.to.to_string(), "finite, different from `from`");
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad("step", self.step.to_string(), "a finite number > 0");
        }
        if self.k == 0 {
            return bad("k", "0".into(), "at least 1");
        }
        if !(self.guard.max_angle_deg > 0.0 && self.guard.max_angle_deg <= 180.0) {
            return bad(
                "guard.max_angle_deg",
                self.guard.max_angle_deg.to_string(),
                "(0, 180]",
            );
        }
        if self.guard.max_iterations == 0 {
            return bad("guard.max_iterations", "0".into(), "at least 1");
        }
        if self.switch > 8 {
            return bad("switch", self.switch.to_string(), "0 to 8");
        }
        Ok(())
    }
}

/// One point of a branch.
#[derive(Debug, Clone, Serialize)]
pub struct BranchPoint {
    /// Parameter value.
    pub param: f64,
    /// Impact velocities on the reference face (the paper's Sigma, site 1) along one period of
    /// the orbit.
    pub section_velocities: Vec<f64>,
    /// Impact velocities on its mirror face (the paper's site 2, entering with `v < 0`) along
    /// one period of the orbit.
    pub site2_velocities: Vec<f64>,
    /// Impacts on the reference face per orbit period.
    pub impacts: usize,
    /// Impacts on every face of the model per orbit period, `(face, count)`, for models beyond
    /// the paper's one site (not serialized: the reports name the faces).
    #[serde(skip)]
    pub face_impacts: Vec<(FaceId, usize)>,
    /// Stable (all multipliers inside the unit circle).
    pub stable: bool,
    /// Mirror-symmetric orbit.
    pub symmetric: bool,
    /// Floquet multipliers `[re, im]`, by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Newton iterations of the correction.
    pub iterations: usize,
    /// For an orbit of `k` even map iterates: `|P^{k/2}(u) - u|_inf / max(1, |u|_inf)`, zero
    /// when the orbit is a shorter one counted twice (the guard keeps a period-doubled branch
    /// off the period-one orbit).
    pub half_period_distance: Option<f64>,
    /// The test-function values.
    pub tests: TestValues,
    /// The stroboscopic or impact-section coordinates (not serialized).
    #[serde(skip)]
    pub coords: DVector<f64>,
    /// The fixed point (not serialized).
    #[serde(skip)]
    pub start: Option<State>,
    /// Map iterates `k` and periods `n` of the fixed point.
    #[serde(skip)]
    pub kn: (usize, u64),
}

impl BranchPoint {
    /// Impacts per orbit period on every face (for the paper's rod: on site 1 and site 2): a
    /// change of it between two points is an impact-count change or a grazing.
    pub fn signature(&self) -> Vec<usize> {
        self.face_impacts.iter().map(|&(_, n)| n).collect()
    }

    /// The first face whose impacts per period differ between `self` and `other` (`None` if
    /// none does).
    pub fn changed_face(&self, other: &BranchPoint) -> Option<FaceId> {
        self.face_impacts
            .iter()
            .zip(&other.face_impacts)
            .find(|(a, b)| a.1 != b.1)
            .map(|(a, _)| a.0)
    }

    /// Whether the point's faces are the paper's two (site 0's `+` and `-`).
    pub fn paper_faces(&self) -> bool {
        self.face_impacts.len() == 2
            && self.face_impacts[0].0 == FaceId::PAPER_SITE1
            && self.face_impacts[1].0 == FaceId::PAPER_SITE2
    }
}

/// Kinds of events between two branch points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BifurcationKind {
    /// A real multiplier through +1 (a fold of the branch).
    CyclicFold,
    /// A real multiplier through -1.
    Flip,
    /// A complex pair through the unit circle.
    NeimarkSacker,
    /// A real multiplier through +1 on a mirror-symmetric orbit (pitchfork): a real multiplier
    /// of the half-period map through -1.
    SymmetryBreaking,
    /// The number of impacts changes together with a loss of smoothness of the map.
    Grazing,
    /// The number of impacts per period changes with no multiplier leaving the unit circle.
    ImpactCountChange,
}

/// A located event.
#[derive(Debug, Clone, Serialize)]
pub struct Bifurcation {
    /// Kind.
    pub kind: BifurcationKind,
    /// Parameter value (located to `1e-9` when `resolved`).
    pub param: f64,
    /// The bisection closed to `|dp| <= 1e-9` onto one point (false: a midpoint could not be
    /// corrected and `param` is only bracketed by the segment).
    pub resolved: bool,
    /// Multipliers at the located point `[re, im]`.
    pub multipliers: Vec<[f64; 2]>,
    /// Angle `arg(mu)` of the critical pair in radians (Neimark-Sacker only).
    pub angle: Option<f64>,
    /// Impacts per period before and after (impact-count changes): on the reference face for
    /// the paper's rod, else on [`Bifurcation::face`].
    pub impacts: Option<(usize, usize)>,
    /// The face whose impacts per period change (impact-count changes and grazings of a model
    /// beyond the paper's two faces; `None` for the paper's rod, whose `impacts` are site 1's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub face: Option<FaceId>,
    /// Index of the branch point before the event.
    pub segment: usize,
    /// Met from the asymmetric side (a symmetry breaking where an asymmetric branch ends on, or
    /// passes through, the symmetric one).
    pub from_asymmetric: bool,
    /// The located point on the branch's section (not serialized; the start for switching
    /// and two-parameter curves).
    #[serde(skip)]
    pub point: Option<BranchPoint>,
}

fn mults(m: &[Complex<f64>]) -> Vec<[f64; 2]> {
    m.iter().map(|m| [m.re, m.im]).collect()
}

/// The critical multiplier modulus of a point (for reports).
pub fn spectral_radius(m: &[[f64; 2]]) -> f64 {
    m.iter()
        .map(|z| Complex::new(z[0], z[1]).norm())
        .fold(0.0, f64::max)
}
