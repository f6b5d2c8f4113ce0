//! The s.d.o.f. impact oscillator of Appendix A (eq. A.1) and its closed-form piece solution
//! (eqs. A.2-A.3).
//!
//! `x'' + 2 zeta x' + h(x) = beta cos(omega tau)`, `h(x) = x` for `-x2 <= x <= x1` and
//! `h(x) = w^2 x - (w^2 - 1) x1` above `x1` (`+ (w^2 - 1) x2` below `-x2`); the paper has
//! `x1 = x2 = 1`. As a [`System`] it is `M = 1`, `C = 2 zeta`, `K = 1`, `f = beta`, with one site
//! whose faces have `k = w^2 - 1` (`sdof.w2`, or `sdof.w2_1` / `sdof.w2_2` per face).

use super::config::SdofConfig;
use super::supports::{FaceSet, Side};
use super::System;
use nalgebra::{DMatrix, DVector};

/// The s.d.o.f. oscillator as a one-dof [`System`] with load 0 (`beta`) and no site yet
/// (omega0 = 1, X0 = 1: already dimensionless; the site is attached by
/// [`super::ModelConfig::build`]). Its faces are undamped unless `contact.damping` (eq. A.1 has
/// no contact dashpot).
pub fn build_system(s: &SdofConfig) -> System {
    System {
        mass: DMatrix::from_element(1, 1, 1.0),
        damping: DMatrix::from_element(1, 1, 2.0 * s.zeta),
        stiffness: DMatrix::from_element(1, 1, 1.0),
        force: DVector::from_element(1, s.beta),
        force_sin: DVector::zeros(1),
        base_sin: DVector::zeros(1),
        base: DVector::zeros(1),
        sites: Vec::new(),
        omega0: 1.0,
        x0: 1.0,
        constant: None,
        base_strain: None,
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
    /// The piece starting at `(tau0, x0, v0)` in contact state `state` of the s.d.o.f. `sys`
    /// (one dof: `M = 1`, `C = 2 zeta`, `K = 1`, the cosine load beta; the engaged faces' springs
    /// `k` and gaps `g` give `w_i^2 = 1 + sum k` and the offset `sum(+-k g) / w_i^2`). The faces
    /// must be undamped (eq. A.1's contact), the load real (no phase, no base excitation).
    pub fn new(sys: &System, omega: f64, state: FaceSet, tau0: f64, x0: f64, v0: f64) -> Self {
        let mut wi2 = 1.0;
        let mut push = 0.0;
        for (_, side, f) in sys.engaged(state) {
            wi2 += f.stiffness;
            push += match side {
                Side::Pos => f.stiffness * f.gap,
                Side::Neg => -f.stiffness * f.gap,
            };
        }
        // One engaged face: o = (1 - 1/w^2) g = k g / w^2, the operations of eq. (A.2).
        let offset = if state.is_free() {
            0.0
        } else if let [(_, side, f)] = sys.engaged(state).collect::<Vec<_>>()[..] {
            let w2 = 1.0 + f.stiffness;
            side.sign() * ((1.0 - 1.0 / w2) * f.gap)
        } else {
            push / wi2
        };
        let zeta = 0.5 * sys.damping[(0, 0)];
        let beta = sys.force[0];
        let d = (wi2 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2);
        let gamma = (wi2 - omega * omega) * beta / d;
        let delta = 2.0 * zeta * omega * beta / d;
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
