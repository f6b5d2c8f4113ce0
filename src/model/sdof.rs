//! The s.d.o.f. impact oscillator of Appendix A (eq. A.1) and its closed-form piece solution
//! (eqs. A.2-A.3).
//!
//! `x'' + 2 zeta x' + h(x) = beta cos(omega tau)`, `h(x) = x` for `-x2 <= x <= x1` and
//! `h(x) = w^2 x - (w^2 - 1) x1` above `x1` (`+ (w^2 - 1) x2` below `-x2`); the paper has
//! `x1 = x2 = 1`. As a [`System`] it is `M = 1`, `C = 2 zeta`, `K = 1`, `k_c = w^2 - 1`, `f = beta`.

use super::config::{ContactConfig, SdofConfig};
use super::{Contact, ContactState, System};
use nalgebra::{DMatrix, DVector};

/// The s.d.o.f. oscillator as a one-dof [`System`] (omega0 = 1, X0 = 1: already dimensionless).
/// Its contact is undamped: `contact.damping` is ignored (eq. A.1 has no contact dashpot).
pub fn build_system(s: &SdofConfig, c: &ContactConfig) -> System {
    System {
        mass: DMatrix::from_element(1, 1, 1.0),
        damping: DMatrix::from_element(1, 1, 2.0 * s.zeta),
        stiffness: DMatrix::from_element(1, 1, 1.0),
        force: DVector::from_element(1, s.beta),
        contact: Contact {
            dof: 0,
            stiffness: s.w2 - 1.0,
            gap1: c.gap1,
            gap2: c.gap2,
            damping: 0.0,
        },
        omega0: 1.0,
        x0: 1.0,
    }
}

/// The closed-form solution of eq. (A.1) on one piece (one contact state), eqs. (A.2)-(A.3):
///
/// ```text
/// x(tau)  = x_tr(tau) + x_st(tau) + o_i
/// x_tr    = exp(-zeta (tau - tau_i)) [A_i cos(W_i (tau - tau_i)) + B_i sin(W_i (tau - tau_i))]
/// x_st    = gamma_i cos(omega tau) + delta_i sin(omega tau)
/// gamma_i = (w_i^2 - omega^2) beta / D_i,  delta_i = 2 zeta omega beta / D_i,
/// D_i     = (w_i^2 - omega^2)^2 + (2 zeta omega)^2,  W_i^2 = w_i^2 - zeta^2,
/// ```
///
/// with `w_i^2 = w^2`, offset `o_i = +-(1 - 1/w^2) x_gap` in contact and `w_i = 1`, `o_i = 0` in
/// free flight (the paper's `-sgn(x_i)(1/w_i^2 - 1)` for unit gaps), and `A_i`, `B_i` from the
/// state `(x_i, v_i)` at the piece start `tau_i` (A.3 written at a general start point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdofPiece {
    /// Piece start time tau_i.
    pub tau0: f64,
    /// Forcing frequency omega.
    pub omega: f64,
    /// Damping ratio zeta.
    pub zeta: f64,
    /// Damped frequency W_i = sqrt(w_i^2 - zeta^2).
    pub omega_d: f64,
    /// Transient cosine amplitude A_i.
    pub a: f64,
    /// Transient sine amplitude B_i.
    pub b: f64,
    /// Steady-state cosine amplitude gamma_i.
    pub gamma: f64,
    /// Steady-state sine amplitude delta_i.
    pub delta: f64,
    /// Static offset o_i of the contact state.
    pub offset: f64,
}

impl SdofPiece {
    /// The piece starting at `(tau0, x0, v0)` in contact state `state`.
    pub fn new(
        cfg: &SdofConfig,
        c: &ContactConfig,
        omega: f64,
        state: ContactState,
        tau0: f64,
        x0: f64,
        v0: f64,
    ) -> Self {
        let (wi2, offset) = match state {
            ContactState::Free => (1.0, 0.0),
            ContactState::Site1 => (cfg.w2, (1.0 - 1.0 / cfg.w2) * c.gap1),
            ContactState::Site2 => (cfg.w2, -(1.0 - 1.0 / cfg.w2) * c.gap2),
        };
        let zeta = cfg.zeta;
        let d = (wi2 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2);
        let gamma = (wi2 - omega * omega) * cfg.beta / d;
        let delta = 2.0 * zeta * omega * cfg.beta / d;
        let omega_d = (wi2 - zeta * zeta).sqrt();
        let (c0, s0) = ((omega * tau0).cos(), (omega * tau0).sin());
        let xst = gamma * c0 + delta * s0;
        let vst = omega * (-gamma * s0 + delta * c0);
        let a = x0 - xst - offset;
        let b = (v0 - vst + zeta * a) / omega_d;
        SdofPiece {
            tau0,
            omega,
            zeta,
            omega_d,
            a,
            b,
            gamma,
            delta,
            offset,
        }
    }

    /// Displacement x(tau), eq. (A.2).
    pub fn x(&self, tau: f64) -> f64 {
        let s = tau - self.tau0;
        let e = (-self.zeta * s).exp();
        let (cw, sw) = ((self.omega_d * s).cos(), (self.omega_d * s).sin());
        e * (self.a * cw + self.b * sw)
            + self.gamma * (self.omega * tau).cos()
            + self.delta * (self.omega * tau).sin()
            + self.offset
    }

    /// Velocity v(tau) = dx/dtau of eq. (A.2).
    pub fn v(&self, tau: f64) -> f64 {
        let s = tau - self.tau0;
        let e = (-self.zeta * s).exp();
        let (cw, sw) = ((self.omega_d * s).cos(), (self.omega_d * s).sin());
        let w = self.omega_d;
        e * ((-self.zeta * self.a + w * self.b) * cw + (-self.zeta * self.b - w * self.a) * sw)
            + self.omega
                * (-self.gamma * (self.omega * tau).sin() + self.delta * (self.omega * tau).cos())
    }
}
