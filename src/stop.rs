//! Why a computation along a path ended before its end, and why a step of it was rejected: one
//! vocabulary ([`Stop`], JSON tag `reason`) for the continuation of a branch
//! ([`crate::continuation`]), a two-parameter curve and a wear path ([`crate::wear`]). Printed as
//! the sentence it stands for; serialized as `{"reason": "snake_case_name", ...fields}`.

use crate::model::{FaceId, FaceTag};
use serde::Serialize;

/// Why a step was rejected by the branch guard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GuardFailure {
    /// Newton did not converge (or the map failed).
    NewtonFailed,
    /// Newton needed more than `guard.max_iterations`.
    SlowNewton,
    /// The corrected orbit's mirror symmetry differs from the branch's.
    SymmetryChanged,
    /// The impacts per period changed and no continuous change was located between the points.
    ImpactsJumped,
    /// The angle between successive secants exceeded `guard.max_angle_deg`.
    SecantAngle,
    /// A period-doubled branch fell back onto the orbit of half its period.
    PeriodHalved,
    /// The pseudo-arclength corrector converged farther than `crate::continuation::CORRECTOR_JUMP` step lengths
    /// from its prediction: it jumped onto another part of the branch, or another orbit
    /// (checked whether the guard is enabled or not).
    CorrectorJump,
}

impl std::fmt::Display for GuardFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GuardFailure::NewtonFailed => "Newton failed",
            GuardFailure::SlowNewton => "Newton needed too many iterations",
            GuardFailure::SymmetryChanged => "the orbit's symmetry changed",
            GuardFailure::ImpactsJumped => "the impacts per period jumped",
            GuardFailure::SecantAngle => "the secant turned too sharply",
            GuardFailure::PeriodHalved => "the orbit fell back to half its period",
            GuardFailure::CorrectorJump => "the corrector jumped away from its prediction",
        })
    }
}

/// A control gap as a stop names it: the control face, its gap (units of X0), and the text
/// (`x1 = 1.000000` for the paper's site 1, else `gap 0- = 1.000000`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GapAt {
    /// The control face.
    pub control: FaceId,
    /// Its gap.
    pub gap: f64,
    /// The text (not serialized).
    #[serde(skip)]
    pub text: String,
}

impl GapAt {
    /// Control face `control` at `gap`; `paper` for the paper's rod (one site, both faces).
    pub fn new(paper: bool, control: FaceId, gap: f64) -> GapAt {
        let text = if paper && control == FaceId::PAPER_SITE1 {
            format!("x1 = {gap:.6}")
        } else {
            format!("gap {control} = {gap:.6}")
        };
        GapAt { control, gap, text }
    }
}

/// A failure kept in a result (a path's end, a sample or a cell of a study): its class
/// ([`crate::ErrorKind`]) and message.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// Bad input, numerical or I/O.
    pub kind: crate::ErrorKind,
    /// What failed.
    pub message: String,
}

impl Failure {
    /// The failure of `e`.
    pub fn of(e: &crate::Error) -> Failure {
        Failure {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

/// Why a branch, a curve or a wear path ended before its end.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum Stop {
    /// `max_points` reached (branch, curve).
    MaxPoints,
    /// The step was halved to its floor and still rejected (branch).
    StepTooSmall {
        /// The parameter of the last accepted point.
        param: f64,
        /// The last rejection.
        failure: GuardFailure,
    },
    /// No second point for the first secant (arclength; 16 halvings of the step).
    NoSecant,
    /// The asymmetric branch ended on the symmetric branch at a located symmetry breaking.
    MetSymmetricBranch {
        /// The symmetry breaking.
        param: f64,
    },
    /// Newton failed at the step floor (curve).
    NewtonFailed {
        /// The last `param2` reached.
        param2: f64,
    },
    /// The control face does no work (or has no impact) on the orbit at `at` (wear path).
    NoImpacts {
        /// The control face.
        face: FaceTag,
        /// The control gap.
        at: GapAt,
    },
    /// Impacts at `face` ceased inside a step; the control gap located by bisection to 1e-6
    /// (wear path).
    ImpactsCease {
        /// The face whose impacts ceased.
        face: FaceTag,
        /// The control gap where they cease.
        at: GapAt,
    },
    /// The orbit was lost: the RK4 step failed after four halvings (wear path).
    Failed {
        /// Why.
        failure: Failure,
    },
    /// The orbit became unstable, and the settings stop there (wear path).
    Unstable {
        /// The control gap.
        at: GapAt,
        /// Largest multiplier modulus.
        spectral_radius: f64,
    },
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::MaxPoints => write!(f, "max_points reached"),
            Stop::StepTooSmall { param, failure } => write!(
                f,
                "step at its floor after {param}: {failure} (orbit lost: fold, grazing or loss of the impact)"
            ),
            Stop::NoSecant => write!(f, "no second point for the secant (16 halvings of the step)"),
            Stop::MetSymmetricBranch { param } => write!(
                f,
                "the asymmetric branch ends on the symmetric branch at the symmetry breaking {param}"
            ),
            Stop::NewtonFailed { param2 } => write!(f, "Newton failed at param2 = {param2}"),
            Stop::NoImpacts { face, at } => write!(f, "no impacts at {} at {}", face.name, at.text),
            Stop::ImpactsCease { face, at } => {
                write!(f, "impacts cease at {} at {}", face.name, at.text)
            }
            Stop::Failed { failure } => write!(f, "{}", failure.message),
            Stop::Unstable {
                at,
                spectral_radius,
            } => write!(
                f,
                "orbit unstable at {} (largest |multiplier| {spectral_radius:.6})",
                at.text
            ),
        }
    }
}
