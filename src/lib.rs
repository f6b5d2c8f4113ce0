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
//! (Newton, Floquet multipliers) -> [`scene`] (JSON scenes and tasks) -> the `vibroimpact` binary.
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

pub mod calibrate;
pub mod continuation;
pub mod files;
pub mod integrate;
pub mod manifold;
pub mod model;
pub mod orbit;
pub mod plot;
pub mod poincare;
pub mod scene;
pub mod wear;

/// The crate's error: one variant per module, joined with `#[from]`.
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
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
