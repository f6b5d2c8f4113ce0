//! The inverse of the s.d.o.f. return maps: the flow of eq. (A.1) run backward in time on the
//! closed-form pieces of eqs. (A.2)-(A.3) ([`SdofPiece`]), which hold for any `tau`, before the
//! piece start as well as after it.
//!
//! # Why the closed form
//! Backward in time the damped transient `exp(-zeta (tau - tau_i))` grows, by `exp(zeta T)`
//! (0.7 % at omega = 4.4, zeta = 0.005) per forcing period: harmless for the 2-D s.d.o.f.,
//! and the closed form has no discretisation error, so `P(P^-1(u)) = u` holds to round-off
//! (tested to 1e-10 in `tests/orbits/manifolds.rs`). The beam's inverse would need the same for a
//! 20-D state whose stiff modes grow by `exp(400 zeta_k T)` backward; it is not offered.
//!
//! # Never missing a crossing
//! Backward from a point at local backward time `s` (tau = tau_0 - s) the distance `g >= 0` of
//! `x` to a threshold satisfies `g(s + u) >= g + g_s u - M u^2 / 2` with `g_s = dg/ds` and
//! `M` a bound on `|x''|` over the step:
//! `M = omega^2 sqrt(gamma^2 + delta^2) + sqrt(A^2 + B^2) w_i^2 exp(zeta (s + H))`
//! (the transient is `Re((A - iB) e^{lambda (tau - tau_i)})` with `|lambda|^2 = w_i^2`, and it
//! grows backward at most by `exp(zeta H)` over a step no longer than `H`). The step `u` keeps
//! the lower bound positive ([`crate::integrate::root::RootFinder`], shared with
//! [`crate::integrate::exact`]), so no crossing can be jumped
//! over however close two crossings lie; once `g` is at round-off level, Newton steps on the
//! closed form land on the root.

use crate::integrate::root::{safe_step, Found, RootFinder, Switch};
use crate::model::sdof::SdofPiece;
use crate::model::{FaceId, FaceSet, Side, System};

/// Longest backward step `H` in tau (1.0, about T / 1.4 at omega = 4.4): bounds the backward
/// growth factor `exp(zeta H)` used in the curvature bound.
const H_MAX: f64 = 1.0;
/// Limit on root-search steps within one piece (far above what a piece needs).
const MAX_STEPS: usize = 1_000_000;

/// Errors of the backward flow.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InverseError {
    /// The backward flow is only implemented for the s.d.o.f. model.
    #[error("the inverse map needs model = sdof (got a beam)")]
    NotSdof,
    /// The closed form of eq. (A.2) needs elastic faces and a real load.
    #[error("the inverse map needs the closed form of eq. (A.2): {0}")]
    Unsupported(&'static str),
    /// No earlier impact on Sigma within the backward horizon.
    #[error("no earlier impact on the section within {periods} forcing periods backward")]
    NoImpact {
        /// The horizon searched, in forcing periods.
        periods: u64,
    },
    /// The state became non-finite or the step limit was hit.
    #[error("backward integration failed at tau = {tau}")]
    Failed {
        /// The time reached.
        tau: f64,
    },
}

/// A point of the s.d.o.f. phase space: time, displacement, velocity (all dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Time tau (may be negative: the backward flow keeps tau unwrapped).
    pub tau: f64,
    /// Displacement x = X / X0.
    pub x: f64,
    /// Velocity v = dx / dtau.
    pub v: f64,
}

/// The backward flow of the s.d.o.f. oscillator (eq. A.1) at one forcing frequency.
#[derive(Debug, Clone)]
pub struct SdofBackward {
    sys: System,
    omega: f64,
    t_period: f64,
    /// Backward horizon of the search for the previous impact, in forcing periods (default 200).
    pub max_periods: u64,
}

impl SdofBackward {
    /// The backward flow of the one-dof (s.d.o.f.) system `sys` at forcing frequency `omega`
    /// (> 0), with any faces of its one site.
    ///
    /// # Errors
    /// [`InverseError::NotSdof`] for a beam model; [`InverseError::Unsupported`] for a face with
    /// a dashpot, a phased load or base excitation (outside eq. A.2's closed form).
    pub fn new(sys: &System, omega: f64) -> Result<SdofBackward, InverseError> {
        if sys.ndof() != 1 || sys.sites.len() != 1 {
            return Err(InverseError::NotSdof);
        }
        let s = &sys.sites[0];
        if [s.pos, s.neg].iter().flatten().any(|f| f.damping != 0.0) {
            return Err(InverseError::Unsupported("a face has a dashpot"));
        }
        if sys.has_phased_load() {
            return Err(InverseError::Unsupported(
                "the load has a phase or a base excitation",
            ));
        }
        Ok(SdofBackward {
            sys: sys.clone(),
            omega,
            t_period: std::f64::consts::TAU / omega,
            max_periods: 200,
        })
    }

    /// Forcing period T = 2 pi / omega.
    pub fn period(&self) -> f64 {
        self.t_period
    }

    /// The contact state the trajectory was in just BEFORE `p` (on a threshold it depends on the
    /// direction of motion).
    fn state_before(&self, p: &Point) -> FaceSet {
        let site = &self.sys.sites[0];
        let mut st = FaceSet::FREE;
        if let Some(f) = site.pos {
            if p.x > f.gap || (p.x == f.gap && p.v < 0.0) {
                st = st.toggled(0, Side::Pos);
            }
        }
        if let Some(f) = site.neg {
            if p.x < -f.gap || (p.x == -f.gap && p.v > 0.0) {
                st = st.toggled(0, Side::Neg);
            }
        }
        st
    }

    /// Run backward from `p` to the previous point where the flow crosses a contact threshold or
    /// reaches `tau_stop` (<= p.tau), whichever comes first. Returns the point and the face
    /// crossed with the state before the crossing (backward), if one was.
    fn piece_back(
        &self,
        p: Point,
        st: FaceSet,
        tau_stop: f64,
    ) -> Result<(Point, Option<(FaceSet, FaceId)>), InverseError> {
        let piece = SdofPiece::new(&self.sys, self.omega, st, p.tau, p.x, p.v);
        let site = self.sys.sites[0];
        let gap_scale = site.gap_scale();
        let forced = self.omega * self.omega * piece.gamma.hypot(piece.delta);
        let wi2 = piece.omega_d * piece.omega_d + piece.zeta * piece.zeta;
        let tr = piece.a.hypot(piece.b) * wi2;
        let s_end = p.tau - tau_stop;
        // Smallest step when the safe step degenerates (exact tangency): a few ulps of tau.
        let h_min = 8.0 * f64::EPSILON * (1.0 + p.tau.abs());
        let finder = RootFinder {
            h_min,
            h_max: H_MAX,
            max_steps: MAX_STEPS,
        };
        let (pe, ne) = (st.engaged(0, Side::Pos), st.engaged(0, Side::Neg));
        let watch_far = site.overlaps();
        let found = finder.first_root(0.0, s_end, |s| {
            let tau = p.tau - s;
            let (x, v) = (piece.x(tau), piece.v(tau));
            if !(x.is_finite() && v.is_finite()) {
                return Err(InverseError::Failed { tau });
            }
            let grow = (piece.zeta * s).exp();
            // Round-off level of g: a few ulps of the largest term of the sum, as in `exact`.
            let scale = piece.a.hypot(piece.b) * grow
                + piece.gamma.hypot(piece.delta)
                + piece.offset.abs()
                + gap_scale;
            let tol = 16.0 * f64::EPSILON * scale;
            let m = forced + tr * grow * (piece.zeta * H_MAX).exp();
            // (distance g, dg/ds with s backward time, face, threshold); the far face of a site
            // with one face engaged cannot be reached first (unless the faces overlap).
            let pos = site.pos.and_then(|f| {
                if pe {
                    Some((x - f.gap, -v, FaceId::PAPER_SITE1, f.gap))
                } else if ne && !watch_far {
                    None
                } else {
                    Some((f.gap - x, v, FaceId::PAPER_SITE1, f.gap))
                }
            });
            let neg = site.neg.and_then(|f| {
                if ne {
                    Some((-f.gap - x, v, FaceId::PAPER_SITE2, -f.gap))
                } else if pe && !watch_far {
                    None
                } else {
                    Some((x + f.gap, -v, FaceId::PAPER_SITE2, -f.gap))
                }
            });
            Ok([pos, neg].map(|c| {
                c.map(|(g, d, face, thr)| Switch {
                    g,
                    d,
                    safe: safe_step(g, d, m),
                    land: (g <= tol && d < 0.0).then(|| g.max(0.0) / -d),
                    target: (face, thr),
                })
            }))
        })?;
        match found {
            Found::Root {
                s: se,
                target: (face, thr),
            } => {
                // Newton polish on the closed form: x(tau) = thr (the landing is already one
                // Newton step; two more take the root to round-off).
                let mut t = p.tau - se;
                for _ in 0..2 {
                    let dv = piece.v(t);
                    if dv != 0.0 {
                        let dt = (piece.x(t) - thr) / dv;
                        if dt.abs() < 1e-6 {
                            t -= dt;
                        }
                    }
                }
                let q = Point {
                    tau: t,
                    x: thr,
                    v: piece.v(t),
                };
                Ok((q, Some((st, face))))
            }
            Found::End => {
                let q = Point {
                    tau: tau_stop,
                    x: piece.x(tau_stop),
                    v: piece.v(tau_stop),
                };
                Ok((q, None))
            }
            Found::StepLimit { s } => Err(InverseError::Failed { tau: p.tau - s }),
        }
    }

    /// The previous impact on the impact section of `face` (its threshold entered inward)
    /// before `p`: the inverse of the impact map P of eq. (3) (Sigma for `face = 0+`). `p` is
    /// normally itself on the section.
    ///
    /// # Errors
    /// [`InverseError::NoImpact`] beyond `max_periods` periods backward; [`InverseError::Failed`].
    pub fn previous_impact(&self, p: Point, face: FaceId) -> Result<Point, InverseError> {
        let tau_stop = p.tau - self.max_periods as f64 * self.t_period;
        let mut st = self.state_before(&p);
        let mut cur = p;
        loop {
            let (q, cross) = self.piece_back(cur, st, tau_stop)?;
            match cross {
                None => {
                    return Err(InverseError::NoImpact {
                        periods: self.max_periods,
                    })
                }
                // Backward out of the face's contact: forward in time this is the impact.
                Some((from, f)) if f == face && from.contains(face) => return Ok(q),
                Some((from, f)) => {
                    st = from.toggled_face(f);
                    cur = q;
                }
            }
        }
    }

    /// The state at `tau_stop <= p.tau` on the backward trajectory through `p` (the inverse of
    /// the stroboscopic map of eq. (14) for `tau_stop = p.tau - T`).
    ///
    /// # Errors
    /// [`InverseError::Failed`].
    pub fn back_to(&self, p: Point, tau_stop: f64) -> Result<Point, InverseError> {
        let mut st = self.state_before(&p);
        let mut cur = p;
        loop {
            let (q, cross) = self.piece_back(cur, st, tau_stop)?;
            match cross {
                None => return Ok(q),
                Some((from, f)) => {
                    st = from.toggled_face(f);
                    cur = q;
                }
            }
        }
    }
}
