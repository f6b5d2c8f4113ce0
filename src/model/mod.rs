//! Models: the finite-element beam of the paper's Table 1 and the equivalent s.d.o.f. oscillator
//! of Appendix A, each with its contact sites, reduced to one dimensionless piecewise-linear
//! [`System`] (eq. 1; `system.rs` states it in full).
//!
//! The model knows no time stepping. Files and their dependency direction (no cycle;
//! `docs/architecture.md`, "Keys and errors"): [`config`] (plain data: [`ModelConfig`]) and
//! [`supports_config`] (its sites, extra loads and base excitation) -> [`keys`] (a [`ModelKey`]
//! reads and writes one value) -> [`validate`] (the rules, [`ModelConfig::validate`]);
//! [`config`] -> [`beam`] (FE matrices) -> [`modes`] (eigenproblems) -> [`build`]
//! ([`ModelConfig::build`], the dimensionless [`System`] of [`system`], its sites and faces in
//! [`supports`]); [`sdof`] -> [`build`]. This file holds what all of them share: [`ModelError`]
//! and the [`InvalidValue`] payload.

pub mod beam;
pub mod build;
pub mod config;
pub mod key_fields;
pub mod keys;
pub mod modes;
pub mod reduction;
pub mod rod;
pub mod sdof;
pub mod supports;
pub mod supports_config;
pub mod system;
pub mod validate;

pub use config::{
    BeamConfig, ContactConfig, ForceConfig, ModelConfig, ModelKind, Omega0, ReductionConfig,
    SdofConfig, DEFAULT_FORCE_FRACTION, K1_EQUIVALENT,
};
pub use key_fields::{LoadField, SiteField, SupportField};
pub use keys::{KeyValue, ModelKey, ValueKind};
pub use rod::{ConstantLoad, End, SpringConfig};
pub use supports::{Face, FaceId, FaceSet, FaceTag, Side, Site, MAX_SITES};
pub use supports_config::{BaseConfig, Gap, LoadConfig, SiteConfig};
pub use system::{BaseStrain, Energies, FirstOrderBase, System};
pub use validate::{Interval, Rule, SPAN};

/// A value outside its allowed range: the one payload every layer reports bad values with
/// ([`ModelError::InvalidParameter`], `scene::SceneError::InvalidValue`,
/// `manifold::ManifoldError`). Printed `invalid value VALUE for `KEY`: allowed ALLOWED`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid value {value} for `{key}`: allowed {allowed}")]
pub struct InvalidValue {
    /// The scene key or option of the offending value (e.g. `contact.node`, `omega`).
    pub key: String,
    /// The value given, as text.
    pub value: String,
    /// The allowed range, in words.
    pub allowed: String,
}

impl InvalidValue {
    /// The payload for `key` = `value`, allowed `allowed`.
    pub fn new(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> InvalidValue {
        InvalidValue {
            key: key.into(),
            value: short_number(value.to_string()),
            allowed: allowed.into(),
        }
    }
}

/// A value's text as a message shows it: a real number that Rust's `{}` expands to hundreds of
/// digits (`1e-300` is `0.000...0001`, `1e300` a 301-digit integer) in the shortest round-trip
/// exponent form (`1e-300`, `1e300`) below 1e-5 or from 1e21 on in magnitude (an integer of up
/// to 20 digits may be a count, `u64::MAX` included, and is kept); any other text as it is.
fn short_number(text: String) -> String {
    let digits = text.strip_prefix('-').unwrap_or(&text);
    let decimal = digits.contains('.') && digits.bytes().all(|b| b.is_ascii_digit() || b == b'.');
    let long_integer = digits.len() > 20 && digits.bytes().all(|b| b.is_ascii_digit());
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && (decimal || long_integer) => {
            let a = x.abs();
            if (a != 0.0 && a < 1e-5) || a >= 1e21 {
                format!("{x:e}")
            } else {
                text
            }
        }
        _ => text,
    }
}

/// Errors raised while building a model from its configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A configuration value lies outside its allowed range, or has the wrong type.
    #[error(transparent)]
    InvalidParameter(InvalidValue),
    /// A key names no model value (`--set no.such.key=1`).
    #[error("unknown key `{key}`; valid keys: {}", keys::ModelKey::all_names().join(", "))]
    UnknownKey {
        /// The key given.
        key: String,
    },
    /// A [`KeyValue`] of a type the key does not hold was handed to [`ModelKey::set`]
    /// (for example a count for `contact.gap1`). A programming error of the caller; the
    /// command line cannot produce it.
    #[error("a {value:?} does not fit `{key}` (it holds {expected:?})")]
    WrongType {
        /// The key.
        key: ModelKey,
        /// The value handed over.
        value: KeyValue,
        /// The kind of value the key holds.
        expected: ValueKind,
    },
    /// A matrix factorization failed (the model is singular or not positive definite).
    #[error("linear algebra failure: {0}")]
    Linalg(String),
    /// The forcing frequency is (numerically) an eigenfrequency of a contact state whose
    /// damping is too small: the harmonic particular solution, and with it the map, is undefined
    /// (singular dynamic stiffness `K_s - omega^2 M + i omega C`) or exceeds the static response
    /// by more than [`RESONANCE_LIMIT`], where the closed form loses more than half its digits.
    #[error(
        "undamped resonance: omega = {omega} is an eigenfrequency of contact state {} (harmonic response {amplification:.3e} \
         times the static one; the dynamic stiffness K_s - omega^2 M + i omega C is singular), so the map is undefined; \
         add damping (beam.c_m, beam.c_k, sdof.zeta > 0) or move omega",
        state.name()
    )]
    Resonance {
        /// The forcing frequency (dimensionless).
        omega: f64,
        /// The contact state in resonance (its engaged faces).
        state: FaceSet,
        /// `|X|_inf / |K_s^-1 f|_inf` (infinite when the dynamic stiffness is exactly singular).
        amplification: f64,
    },
}

/// Largest accepted amplification `|X| / |X_static|` of the harmonic response over the static
/// one (1e8): the closed form `y = y_p + homogeneous part` starts from rest with the two parts
/// cancelling, so an amplification `A` costs `log10 A` of the 16 digits; above 1e8 fewer than 8
/// remain (undamped at omega = 1, the default beam's velocities came out in steps of 1/8).
/// Physical damping is far from it: `A ~ 1 / (2 zeta)` needs `zeta < 5e-9`.
pub const RESONANCE_LIMIT: f64 = 1e8;

impl ModelError {
    /// The invalid-value payload of a bad value (`InvalidParameter`), if this is one.
    pub fn invalid_value(&self) -> Option<&InvalidValue> {
        match self {
            ModelError::InvalidParameter(v) => Some(v),
            _ => None,
        }
    }
}

/// Build a [`ModelError::InvalidParameter`].
pub(crate) fn invalid(
    key: &str,
    value: impl std::fmt::Display,
    allowed: impl Into<String>,
) -> ModelError {
    ModelError::InvalidParameter(InvalidValue::new(key, value, allowed))
}
