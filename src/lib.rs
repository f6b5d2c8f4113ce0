//! # vibroimpact
//!
//! Vibro-impact dynamics and impact-wear lifetime of a loosely supported rod: a finite-element
//! Euler-Bernoulli beam between two-sided elastic stops under a harmonic load, and the equivalent
//! single-degree-of-freedom impact oscillator, after the paper in `shared/paper/`
//! ("Impact oscillations and wear of loosely supported rod subject to harmonic load").
//!
//! The pipeline runs one way (`docs/architecture.md`):
//! [`model`] (FE beam, s.d.o.f., modes) -> [`integrate`] (exact and Newmark integrators with
//! contact-switch location) -> [`poincare`] (sections, return maps, Jacobians) -> [`orbit`]
//! (Newton, Floquet multipliers) -> [`continuation`], [`wear`], [`manifold`], [`sweep`] (the
//! brute-force diagram sweep), [`spectrum`] (the PSD), [`calibrate`] -> [`scene`] (JSON scenes,
//! one file per task, the one runner `scene::run`) -> `cli` (feature `cli`: each task's settings
//! struct is its clap argument struct) -> the `vibroimpact` binary.
//!
//! ```
//! use vibroimpact::model::ModelConfig;
//! use vibroimpact::integrate::{exact::ExactIntegrator, run_until, State, Time};
//!
//! let sys = ModelConfig::default().build().unwrap();           // Table 1, contact node 3, force node 2
//! let mut integ = ExactIntegrator::new(&sys, 6.505).unwrap();  // omega = Omega / omega0
//! let mut state = State::at_rest(&sys);
//! let mut impacts = 0;
//! run_until(&mut integ, &mut state, Time::period_start(50), |e, _| {
//!     if e.is_impact_section() { impacts += 1 }
//! }).unwrap();
//! assert!(impacts > 0);
//! ```
#![warn(missing_docs)]
// Range checks are written `!(x > 0.0)`: true for NaN, so a NaN is refused with the range
// (`partial_cmp` would hide that the comparison is the NaN test).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod calibrate;
pub mod cancel;
pub mod classify;
#[cfg(feature = "cli")]
pub mod cli;
pub mod continuation;
pub mod files;
pub mod integrate;
pub mod manifold;
pub mod model;
pub mod orbit;
pub mod plot;
pub mod poincare;
pub mod random;
pub mod scene;
pub mod simulation;
pub mod spectrum;
pub mod stop;
pub mod sweep;
pub mod wear;

/// The crate's error: one variant per module, joined with `#[from]`. [`Error::kind`] sorts it
/// into bad input, a numerical failure or an I/O failure (`docs/architecture.md`, "Keys and
/// errors").
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model could not be built.
    #[error(transparent)]
    Model(#[from] model::ModelError),
    /// An integration failed.
    #[error(transparent)]
    Integrate(#[from] integrate::IntegrateError),
    /// A Poincaré map failed.
    #[error(transparent)]
    Poincare(#[from] poincare::PoincareError),
    /// A periodic-orbit solve failed.
    #[error(transparent)]
    Orbit(#[from] orbit::OrbitError),
    /// A scene or option is malformed.
    #[error(transparent)]
    Scene(#[from] scene::SceneError),
    /// A continuation failed.
    #[error(transparent)]
    Continuation(#[from] continuation::ContinuationError),
    /// A wear study failed.
    #[error(transparent)]
    Wear(#[from] wear::WearError),
    /// The fixed points of a manifold or basin were not found.
    #[error(transparent)]
    Manifold(#[from] manifold::ManifoldError),
    /// The backward flow of the s.d.o.f. (stable half-manifolds) failed.
    #[error(transparent)]
    Inverse(#[from] manifold::inverse::InverseError),
    /// A random-load run could not be set up or failed.
    #[error(transparent)]
    Random(#[from] random::RandomError),
    /// A two-parameter grid (period map) could not be set up or merged.
    #[error(transparent)]
    Grid(#[from] classify::GridError),
    /// The computation was cancelled ([`cancel::request`]; never from the command line).
    #[error(transparent)]
    Interrupted(#[from] cancel::Interrupted),
}

/// What kind of failure an error is: the seam for the binary's exit codes (2 for bad
/// input, 3 for a numerical failure).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// The input is wrong: a value out of range, an unknown key, a malformed file, an option
    /// that does not apply. The message names the key and what is allowed.
    BadInput,
    /// The input is valid but the computation failed or found nothing: Newton did not
    /// converge, no impact within the horizon, no saddle at this omega, a factorization or an
    /// undamped resonance of a valid model, a non-finite state.
    Numerical,
    /// A file could not be read or written (also a closed stdout).
    Io,
}

impl ErrorKind {
    /// The exit code: 2 for [`ErrorKind::BadInput`] and [`ErrorKind::Io`]
    /// (as today), 3 for [`ErrorKind::Numerical`].
    pub fn exit_code(self) -> u8 {
        match self {
            ErrorKind::BadInput | ErrorKind::Io => 2,
            ErrorKind::Numerical => 3,
        }
    }

    /// The kind of any error value: a crate error found by downcasting `e` (or, for a wrapper
    /// such as `anyhow::Error`, the first error of its `source()` chain that is one); anything
    /// else is [`ErrorKind::BadInput`], what the binary has always reported.
    pub fn of(e: &(dyn std::error::Error + 'static)) -> ErrorKind {
        let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
        while let Some(x) = cur {
            macro_rules! try_kind {
                ($($t:ty),*) => {$(
                    if let Some(err) = x.downcast_ref::<$t>() {
                        return err.kind();
                    }
                )*};
            }
            try_kind!(
                Error,
                model::ModelError,
                integrate::IntegrateError,
                poincare::PoincareError,
                orbit::OrbitError,
                scene::SceneError,
                continuation::ContinuationError,
                wear::WearError,
                manifold::ManifoldError,
                manifold::inverse::InverseError,
                random::RandomError,
                classify::GridError
            );
            if x.downcast_ref::<std::io::Error>().is_some() {
                return ErrorKind::Io;
            }
            cur = x.source();
        }
        ErrorKind::BadInput
    }
}

impl Error {
    /// Bad input, a numerical failure or I/O ([`ErrorKind`]).
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Model(e) => e.kind(),
            Error::Integrate(e) => e.kind(),
            Error::Poincare(e) => e.kind(),
            Error::Orbit(e) => e.kind(),
            Error::Scene(e) => e.kind(),
            Error::Continuation(e) => e.kind(),
            Error::Wear(e) => e.kind(),
            Error::Manifold(e) => e.kind(),
            Error::Inverse(e) => e.kind(),
            Error::Random(e) => e.kind(),
            Error::Grid(e) => e.kind(),
            Error::Interrupted(_) => ErrorKind::Numerical,
        }
    }
}

impl manifold::inverse::InverseError {
    /// A beam or a model without the closed form is bad input; no earlier impact or a failed
    /// backward integration numerical.
    pub fn kind(&self) -> ErrorKind {
        use manifold::inverse::InverseError as E;
        match self {
            E::NotSdof | E::Unsupported(_) => ErrorKind::BadInput,
            E::NoImpact { .. } | E::Failed { .. } => ErrorKind::Numerical,
        }
    }
}

impl random::RandomError {
    /// A value out of range is bad input; a non-finite statistic or a Monte Carlo study whose
    /// every sample failed numerical; the model's or the integration's kind otherwise.
    pub fn kind(&self) -> ErrorKind {
        use random::RandomError as E;
        match self {
            E::Invalid(_) => ErrorKind::BadInput,
            E::Integrate(e) => e.kind(),
            E::Model(e) => e.kind(),
            E::NonFinite { .. } | E::AllSamplesFailed { .. } => ErrorKind::Numerical,
        }
    }
}

impl classify::GridError {
    /// Settings, fields and parts out of range are bad input.
    pub fn kind(&self) -> ErrorKind {
        ErrorKind::BadInput
    }
}

impl model::ModelError {
    /// A bad value, unknown key or wrong type is bad input; a valid model that cannot be
    /// assembled (factorization, undamped resonance) is numerical.
    pub fn kind(&self) -> ErrorKind {
        use model::ModelError as E;
        match self {
            E::InvalidParameter(_) | E::UnknownKey { .. } | E::WrongType { .. } => {
                ErrorKind::BadInput
            }
            E::Linalg(_) | E::Resonance { .. } => ErrorKind::Numerical,
        }
    }
}

impl integrate::IntegrateError {
    /// An option out of range is bad input; a non-finite state or the step limit numerical.
    pub fn kind(&self) -> ErrorKind {
        use integrate::IntegrateError as E;
        match self {
            E::Model(e) => e.kind(),
            E::InvalidParameter { .. } => ErrorKind::BadInput,
            E::NonFinite { .. } | E::StepLimit { .. } => ErrorKind::Numerical,
        }
    }
}

impl poincare::PoincareError {
    /// The integration's kind; no impact, or a point off the section, numerical.
    pub fn kind(&self) -> ErrorKind {
        match self {
            poincare::PoincareError::Integrate(e) => e.kind(),
            _ => ErrorKind::Numerical,
        }
    }
}

impl orbit::OrbitError {
    /// The map's kind; Newton and eigenvalue failures numerical.
    pub fn kind(&self) -> ErrorKind {
        match self {
            orbit::OrbitError::Map(e) => e.kind(),
            _ => ErrorKind::Numerical,
        }
    }
}

impl scene::SceneError {
    /// Malformed input, unknown keys and invalid values are bad input; a model that cannot be
    /// assembled numerical; a file that cannot be read or written I/O.
    pub fn kind(&self) -> ErrorKind {
        use scene::SceneError as E;
        match self {
            E::Malformed { .. } | E::UnknownKey { .. } | E::InvalidValue(_) => ErrorKind::BadInput,
            E::Model(e) => e.kind(),
            E::Io { .. } => ErrorKind::Io,
        }
    }
}

impl continuation::ContinuationError {
    /// The kind of the cause: the model's, the map's, or the start orbit's solve (Newton's
    /// failure numerical).
    pub fn kind(&self) -> ErrorKind {
        use continuation::ContinuationError as E;
        match self {
            E::Model(e) => e.kind(),
            E::Map(e) => e.kind(),
            E::Start(e) => e.kind(),
            E::Setting { .. } => ErrorKind::BadInput,
            E::NotFound { .. } => ErrorKind::Numerical,
        }
    }
}

impl wear::WearError {
    /// The kind of the cause (no start orbit: the kind of why; a lost orbit: Newton's).
    pub fn kind(&self) -> ErrorKind {
        use wear::WearError as E;
        match self {
            E::Model(e) => e.kind(),
            E::Integrate(e) => e.kind(),
            E::Map(e) => e.kind(),
            E::Start { cause, .. } => cause.kind(),
            E::OrbitLost { source, .. } => source.kind(),
        }
    }
}

impl manifold::ManifoldError {
    /// The kind of the cause where there is one (model, map, orbit solve, continuation);
    /// no saddle found, not a saddle, no eigenvector, no foci: numerical.
    pub fn kind(&self) -> ErrorKind {
        use manifold::ManifoldError as E;
        match self {
            E::Model(e) => e.kind(),
            E::Map(e) => e.kind(),
            E::Orbit(e) | E::NoOrbit { source: e, .. } => e.kind(),
            E::Continuation { source, .. } => source.kind(),
            E::NoStableStart { .. }
            | E::BranchShort { .. }
            | E::NotASaddle { .. }
            | E::NoEigenvector { .. }
            | E::NoFoci { .. } => ErrorKind::Numerical,
            E::NoCensusEntry { .. } => ErrorKind::BadInput,
        }
    }
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
