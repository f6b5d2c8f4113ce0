//! Models: the finite-element beam of the paper's Table 1 and the equivalent s.d.o.f. oscillator
//! of Appendix A, both reduced to one dimensionless piecewise-linear [`System`] (eq. 1).
//!
//! The model knows no time stepping. It assembles
//!
//! ```text
//! M x'' + C x' + K x = f cos(omega tau) + f_c(x_c),        (eq. 1, second-order form)
//! f_c = -(k_c (x_c - x1) + c_d v_c) e_c   for x_c >  x1   (site 1, state Site1)
//! f_c = -(k_c (x_c + x2) + c_d v_c) e_c   for x_c < -x2   (site 2, state Site2)
//! f_c = 0                                 otherwise       (state Free)
//! ```
//!
//! with the contact dashpot `c_d = c_k k_c` when `contact.damping` is on (beam only) and
//! `c_d = 0` by default (undamped contact springs).
//!
//! with x = X / X0 for every degree of freedom, tau = omega0 t, omega = Omega / omega0, and every
//! matrix divided by the reference mass `m` (the beam's total mass, or the s.d.o.f. mass): `M / m`,
//! `C / (m omega0)`, `K / (m omega0^2)`, `f = F / (m omega0^2 X0)`, `k_c / (m omega0^2)`,
//! `c_d / (m omega0)`.
//! Energies of the dimensionless system are therefore in units of `m omega0^2 X0^2`.

//!
//! Files and their dependency direction (no cycle; `docs/architecture.md`, "Keys and errors"):
//! [`config`] (plain data) -> [`keys`] (a [`ModelKey`] reads and writes one value) ->
//! [`validate`] (the rules, [`ModelConfig::validate`]); [`config`] -> [`beam`] (FE matrices) ->
//! [`modes`] (eigenproblems) -> [`build`] ([`ModelConfig::build`], the dimensionless [`System`]);
//! [`sdof`] -> [`build`]. This file holds what all of them share: [`System`], [`ContactState`],
//! [`ModelError`] and the [`InvalidValue`] payload.

pub mod beam;
pub mod build;
pub mod config;
pub mod keys;
pub mod modes;
pub mod sdof;
pub mod supports;
pub mod supports_config;
pub mod validate;

pub use config::{
    BeamConfig, ContactConfig, ForceConfig, ModelConfig, ModelKind, Omega0, SdofConfig,
    DEFAULT_FORCE_FRACTION, K1_EQUIVALENT,
};
pub use keys::{KeyValue, ModelKey, ValueKind};
pub use validate::{Interval, Rule, SPAN};

use nalgebra::{DMatrix, DVector};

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
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Errors raised while building a model from its configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A configuration value lies outside its allowed range, or has the wrong type.
    #[error(transparent)]
    InvalidParameter(InvalidValue),
    /// A key names no model value (`--set no.such.key=1`).
    #[error("unknown key `{key}`; valid keys: {}", keys::ModelKey::names().join(", "))]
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
        "undamped resonance: omega = {omega} is an eigenfrequency of contact state {state:?} (harmonic response {amplification:.3e} \
         times the static one; the dynamic stiffness K_s - omega^2 M + i omega C is singular), so the map is undefined; \
         add damping (beam.c_m, beam.c_k, sdof.zeta > 0) or move omega"
    )]
    Resonance {
        /// The forcing frequency (dimensionless).
        omega: f64,
        /// The contact state in resonance.
        state: ContactState,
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

/// The three contact states of the two-sided elastic stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactState {
    /// `-x2 <= x_c <= x1`: no contact force.
    Free,
    /// `x_c > x1`: the spring of site 1 pushes back with `-k_c (x_c - x1)` (plus `-c_d v_c`
    /// with contact damping).
    Site1,
    /// `x_c < -x2`: the spring of site 2 pushes back with `-k_c (x_c + x2)` (plus `-c_d v_c`
    /// with contact damping).
    Site2,
}

impl ContactState {
    /// All states, in the order used to index per-state tables.
    pub const ALL: [ContactState; 3] =
        [ContactState::Free, ContactState::Site1, ContactState::Site2];

    /// Index into per-state tables (Free 0, Site1 1, Site2 2).
    pub fn index(self) -> usize {
        match self {
            ContactState::Free => 0,
            ContactState::Site1 => 1,
            ContactState::Site2 => 2,
        }
    }

    /// The site number as printed in the paper (0 for free flight, 1 or 2).
    pub fn site(self) -> u8 {
        self.index() as u8
    }

    /// The state the contact-node displacement `x_c` lies in for gaps `x1`, `x2`.
    /// Exactly at a threshold the state is `Free` (the contact force is zero there).
    pub fn of_displacement(x_c: f64, gap1: f64, gap2: f64) -> ContactState {
        if x_c > gap1 {
            ContactState::Site1
        } else if x_c < -gap2 {
            ContactState::Site2
        } else {
            ContactState::Free
        }
    }
}

/// The contact: one node, two linear springs at gaps `+x1` and `-x2` (dimensionless, units of X0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Index of the contact degree of freedom in `x` (for the beam: `2 * node`).
    pub dof: usize,
    /// Contact spring stiffness, dimensionless: `k_c / (m omega0^2)`.
    pub stiffness: f64,
    /// Gap of site 1, `x1 > 0`, in units of X0 (paper default 1).
    pub gap1: f64,
    /// Gap of site 2, `x2 > 0`, in units of X0 (paper default 1).
    pub gap2: f64,
    /// Contact dashpot of an engaged spring, dimensionless: `c_d / (m omega0)` with
    /// `c_d = c_k k_c` (N s/m) when `contact.damping` is on, so `c_k k_c / (m omega0)`; 0 when
    /// off (the default) and always 0 for the s.d.o.f. model.
    pub damping: f64,
}

/// A dimensionless piecewise-linear structural system (eq. 1 of the paper).
///
/// Built by [`ModelConfig::build`] from a beam or s.d.o.f. configuration. All quantities are
/// dimensionless as described in the module documentation.
#[derive(Debug, Clone)]
pub struct System {
    /// Mass matrix `M / m` (n x n, symmetric positive definite).
    pub mass: DMatrix<f64>,
    /// Damping matrix `C / (m omega0)` without contact (n x n, symmetric positive
    /// semi-definite); [`System::damping_in`] adds the contact dashpot of an engaged state.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix without contact `K / (m omega0^2)` (n x n, symmetric positive definite).
    pub stiffness: DMatrix<f64>,
    /// Amplitude of the harmonic load vector `f` in `f cos(omega tau)`.
    pub force: DVector<f64>,
    /// The contact sites.
    pub contact: Contact,
    /// The reference frequency omega0 in rad/s that scales time (`tau = omega0 t`).
    /// For the s.d.o.f. model this is 1 (its time is dimensionless already).
    pub omega0: f64,
    /// The gap X0 in metres that scales displacements (1 for the s.d.o.f. model).
    pub x0: f64,
}

impl System {
    /// Number of degrees of freedom `n` (the first-order state has `2 n` components).
    pub fn ndof(&self) -> usize {
        self.mass.nrows()
    }

    /// Stiffness matrix of contact state `s`: `K` plus `k_c e_c e_c^T` when a spring is engaged.
    pub fn stiffness_in(&self, s: ContactState) -> DMatrix<f64> {
        let mut k = self.stiffness.clone();
        if s != ContactState::Free {
            let c = self.contact.dof;
            k[(c, c)] += self.contact.stiffness;
        }
        k
    }

    /// Damping matrix of contact state `s`: `C` plus `c_d e_c e_c^T` when a spring is engaged
    /// and the contact dashpot `c_d` ([`Contact::damping`]) is nonzero; exactly `C` otherwise.
    pub fn damping_in(&self, s: ContactState) -> DMatrix<f64> {
        let mut c = self.damping.clone();
        if s != ContactState::Free && self.contact.damping != 0.0 {
            let d = self.contact.dof;
            c[(d, d)] += self.contact.damping;
        }
        c
    }

    /// Constant load of contact state `s` (the spring pre-load `k_c x1` or `-k_c x2` on the contact
    /// dof), so that the contact force is `-k_c x_c e_c + g_s`.
    pub fn contact_load(&self, s: ContactState) -> f64 {
        match s {
            ContactState::Free => 0.0,
            ContactState::Site1 => self.contact.stiffness * self.contact.gap1,
            ContactState::Site2 => -self.contact.stiffness * self.contact.gap2,
        }
    }

    /// Contact force on the contact dof at displacement `x_c` and velocity `v_c`: the elastic
    /// force `-k_c (x_c - x1)` (site 1) or `-k_c (x_c + x2)` (site 2), plus the dashpot
    /// `-c_d v_c` while a spring is engaged; 0 for `-x2 <= x_c <= x1`. The elastic part is
    /// continuous and zero at both thresholds; with `c_d > 0` the force jumps by `c_d v_c` there
    /// (and can pull, `-c_d v_c` of the sign opposite to the spring force, just before a release).
    pub fn contact_force(&self, x_c: f64, v_c: f64) -> f64 {
        let c = &self.contact;
        if x_c > c.gap1 {
            -c.stiffness * (x_c - c.gap1) - c.damping * v_c
        } else if x_c < -c.gap2 {
            -c.stiffness * (x_c + c.gap2) - c.damping * v_c
        } else {
            0.0
        }
    }

    /// Potential energy stored in the contact springs at `x_c`: `k_c ([|x_c| - x_i]^+)^2 / 2`
    /// (elastic only; the contact dashpot stores none).
    pub fn contact_energy(&self, x_c: f64) -> f64 {
        let c = &self.contact;
        let d = if x_c > c.gap1 {
            x_c - c.gap1
        } else if x_c < -c.gap2 {
            x_c + c.gap2
        } else {
            0.0
        };
        0.5 * c.stiffness * d * d
    }

    /// Total mechanical energy `v^T M v / 2 + x^T K x / 2 + contact energy` of a state.
    pub fn energy(&self, x: &DVector<f64>, v: &DVector<f64>) -> f64 {
        0.5 * v.dot(&(&self.mass * v))
            + 0.5 * x.dot(&(&self.stiffness * x))
            + self.contact_energy(x[self.contact.dof])
    }

    /// The first-order matrix `A_s = [[0, I], [-M^-1 K_s, -M^-1 C_s]]` of contact state `s`
    /// (2n x 2n), `K_s` = [`System::stiffness_in`], `C_s` = [`System::damping_in`].
    ///
    /// # Errors
    /// [`ModelError::Linalg`] if `M` is singular.
    pub fn first_order_matrix(&self, s: ContactState) -> Result<DMatrix<f64>, ModelError> {
        let n = self.ndof();
        let lu = self.mass.clone().lu();
        let minv_k = lu
            .solve(&self.stiffness_in(s))
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let minv_c = lu
            .solve(&self.damping_in(s))
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -minv_k[(i, j)];
                a[(n + i, n + j)] = -minv_c[(i, j)];
            }
        }
        Ok(a)
    }

    /// The mirror image of a state vector: `(x, v) -> (-x, -v)`. With equal gaps the map
    /// `x -> -x, tau -> tau + pi / omega` takes solutions to solutions.
    pub fn mirror(y: &DVector<f64>) -> DVector<f64> {
        -y
    }
}
