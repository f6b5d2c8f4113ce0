//! The largest Lyapunov exponent of a Poincaré map: the paper's "chaos at omega = 6.515"
//! (Section 6.1, Figs. 5b and 6) as a number instead of a reading of a spectrum.
//!
//! Benettin's method on the map's analytic Jacobian: a tangent vector `u` is pushed through
//! `u <- J(y_k) u` along the orbit and renormalized every iterate; the exponent is the mean of
//! `ln |J u| / |u|` per iterate (units: per forcing period on Sigma_t, per impact on Sigma).
//! Positive on a chaotic attractor, negative on a stable periodic orbit (there it tends to
//! `ln` of the largest multiplier's modulus divided by the period), zero on a torus.
//!
//! On Sigma_t the map's Jacobian is the state-transition matrix over one period, so the loop
//! pushes `u` through the integrator's accumulated STM in place (`mul_to`, the product the
//! operator `&J * &u` computes, so the estimate is bit-identical to forming `J`): no allocation
//! per iterate (`tests/alloc_per_iterate.rs` counts them). On Sigma the reduced Jacobian is
//! formed by [`PoincareMap::iterate`] (a few allocations per iterate).

use super::{PoincareError, PoincareMap, SectionKind};
use crate::integrate::{run_until, State, Time};
use nalgebra::DVector;
use serde::Serialize;

/// Estimate of the largest Lyapunov exponent.
#[derive(Debug, Clone, Serialize)]
pub struct LyapunovEstimate {
    /// The exponent over all `iterates` (per map iterate).
    pub exponent: f64,
    /// The exponent over the first half of the iterates only: `|exponent - first_half|` is
    /// the estimate's own convergence indicator.
    pub first_half: f64,
    /// Map iterates averaged (after the transient).
    pub iterates: usize,
}

/// Largest Lyapunov exponent of `map` from `start` (on the section): `transient` iterates
/// without the tangent vector, then `iterates` with it (at least 2).
///
/// # Errors
/// As [`PoincareMap::iterate`] (for example no impact on Sigma).
pub fn largest_lyapunov(
    map: &mut PoincareMap,
    start: &State,
    transient: usize,
    iterates: usize,
) -> Result<LyapunovEstimate, PoincareError> {
    let mut st = start.clone();
    for _ in 0..transient {
        map.iterate(&mut st, 1, false, |_| {})?;
    }
    let dim = map.coords(&st).len();
    // A fixed, generic direction (not aligned with any dof).
    let mut u = DVector::from_fn(dim, |i, _| 1.0 + 0.37 * i as f64);
    u /= u.norm();
    let iterates = iterates.max(2);
    let (mut sum, mut half) = (0.0, 0.0);
    let mut ju = DVector::zeros(dim);
    for k in 0..iterates {
        if map.kind() == SectionKind::Stroboscopic {
            // `PoincareMap::iterate(.., 1, true, ..)` on Sigma_t without its copy of the STM.
            let integ = map.integrator();
            integ.track_stm(true);
            let next = Time::period_start(st.time.period + 1);
            let run = run_until(integ, &mut st, next, |_, _| {});
            if let Some(phi) = integ.stm() {
                phi.mul_to(&u, &mut ju);
            }
            integ.track_stm(false);
            run?;
        } else {
            let j = map
                .iterate(&mut st, 1, true, |_| {})?
                .expect("jacobian requested")
                .jacobian;
            j.mul_to(&u, &mut ju);
        }
        std::mem::swap(&mut u, &mut ju);
        let g = u.norm();
        sum += g.ln();
        u /= g;
        if k + 1 == iterates / 2 {
            half = sum / (iterates / 2) as f64;
        }
    }
    Ok(LyapunovEstimate {
        exponent: sum / iterates as f64,
        first_half: half,
        iterates,
    })
}
