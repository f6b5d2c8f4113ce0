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
//!
//! # Far from the model's time scale
//! - **A tangent vector leaving the floating-point range.** The growth `g = |J u|` of one
//!   iterate is kept while it lies in `[1e-200, 1e200]` ([`GROWTH_RANGE`]: its logarithm and the
//!   renormalized vector keep full precision; `f64` stops at 1e-308 and 1.8e308). At omega =
//!   1e-4 the default beam's period is 62832 tau, spent mostly in contact where the slowest
//!   mode decays faster than in flight: the state-transition matrix of one period underflowed to
//!   exactly 0 (every entry), `ln 0 = -inf` and `u / 0` NaN (the exponent printed `NaN`). On
//!   Sigma_t such a period is redone from its start in 2, 4, 8, ... equal sub-intervals (up to
//!   2^20), the tangent vector pushed through each sub-interval's STM and renormalized, and the
//!   logarithms summed: the same product, regrouped, so the exponent is unchanged where the
//!   single product was representable (a period within range is not redone: the estimate stays
//!   bit-identical there). On Sigma the iterate cannot be split;
//!   [`PoincareError::TangentOutOfRange`] says so (exit 3).
//! - **A motion with no switch.** With no contact switch over the averaged iterates the flow is
//!   linear (one contact state `s`) and the map's Jacobian is the constant `e^{A_s T}`: its
//!   largest exponent is exactly `T max_j Re lambda_j(A_s)` per forcing period, the slowest
//!   modal decay, never positive for a damped model. Benettin's finite-N mean carries instead
//!   the `O(1) / N` transient of the tangent vector's norm, which dominates when `|Re lambda| T`
//!   is tiny: +7.0e-4 per period on the default beam at omega = 1e4 over 2000 iterates (first
//!   half +2.3e-3), against the exact -3.1e-6, once reported "chaotic". The exact value is
//!   reported there ([`LyapunovEstimate::switches`] = 0).
//! - **The verdict** ([`LyapunovEstimate::verdict`]) accounts for the estimate's own spread
//!   `sigma = |exponent - first_half|` (the criterion of [`crate::classify`] with a zero
//!   threshold): chaotic only if `exponent - 2 sigma > 0`.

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
    /// Contact switches over the averaged iterates; 0: the motion is linear and `exponent`
    /// (and `first_half`) is the exact `T max Re lambda` of its contact state (module docs).
    pub switches: u64,
}

/// The range of the growth `|J u| / |u|` of one iterate (or sub-interval) that the estimate
/// keeps as it is (module docs, "Far from the model's time scale"): far inside `f64`'s normal
/// range (1e-308 to 1.8e308), so that the growth and the renormalized vector keep full
/// precision.
pub const GROWTH_RANGE: (f64, f64) = (1e-200, 1e200);

/// The finest split of one period on Sigma_t: 2^20 sub-intervals.
const MAX_SPLIT: u32 = 20;

/// What an estimate says about the motion ([`LyapunovEstimate::verdict`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// `exponent - 2 sigma > 0`.
    Chaotic,
    /// `exponent + 2 sigma < 0`: an attracting orbit.
    Attracting,
    /// `|exponent| <= 2 sigma`: zero within the spread (a torus, or not converged).
    Unresolved,
    /// No switch: linear motion, the exact (negative) damping exponent.
    Linear,
}

impl LyapunovEstimate {
    /// The estimate's spread `sigma = |exponent - first_half|` (0 for a linear motion).
    pub fn sigma(&self) -> f64 {
        (self.exponent - self.first_half).abs()
    }

    /// The verdict (module docs): [`Verdict::Linear`] without switches, else chaotic,
    /// attracting or unresolved by `exponent` against `2 sigma`.
    pub fn verdict(&self) -> Verdict {
        let s = self.sigma();
        if self.switches == 0 {
            Verdict::Linear
        } else if self.exponent - 2.0 * s > 0.0 {
            Verdict::Chaotic
        } else if self.exponent + 2.0 * s < 0.0 {
            Verdict::Attracting
        } else {
            Verdict::Unresolved
        }
    }
}

fn in_range(g: f64) -> bool {
    (GROWTH_RANGE.0..=GROWTH_RANGE.1).contains(&g)
}

/// Copy `src` into `dst` without allocating (both of the same system).
fn copy_state(dst: &mut State, src: &State) {
    dst.time = src.time;
    dst.y.copy_from(&src.y);
    dst.faces = src.faces;
}

/// Scratch space of [`strobe_period`] (allocated once per estimate).
struct Scratch {
    ju: DVector<f64>,
    u0: DVector<f64>,
    saved: State,
}

/// One period on Sigma_t: `st` advanced one forcing period, the unit vector `u` pushed through
/// its STM and renormalized, the log of its growth returned and the switches added to
/// `switches`; a growth outside [`GROWTH_RANGE`] is redone from the period's start in 2, 4, ...
/// sub-intervals (module docs).
fn strobe_period(
    map: &mut PoincareMap,
    st: &mut State,
    u: &mut DVector<f64>,
    w: &mut Scratch,
    switches: &mut u64,
) -> Result<f64, PoincareError> {
    copy_state(&mut w.saved, st);
    w.u0.copy_from(u);
    let (omega, t) = (map.omega(), map.period());
    let integ = map.integrator();
    let next = Time::period_start(st.time.period + 1);
    let mut count = 0u64;
    integ.track_stm(true);
    let run = run_until(integ, st, next, |_, _| count += 1);
    if let Some(phi) = integ.stm() {
        phi.mul_to(u, &mut w.ju);
    }
    integ.track_stm(false);
    run?;
    *switches += count;
    let g = w.ju.norm();
    if in_range(g) {
        std::mem::swap(u, &mut w.ju);
        *u /= g;
        return Ok(g.ln());
    }
    let mut worst = g;
    for level in 1..=MAX_SPLIT {
        let parts = 1u64 << level;
        copy_state(st, &w.saved);
        u.copy_from(&w.u0);
        let mut sum = 0.0;
        for k in 1..=parts {
            let end = if k == parts {
                next
            } else {
                w.saved.time.add(t * k as f64 / parts as f64, t)
            };
            integ.track_stm(true);
            let run = run_until(integ, st, end, |_, _| {});
            if let Some(phi) = integ.stm() {
                phi.mul_to(u, &mut w.ju);
            }
            integ.track_stm(false);
            run?;
            let g = w.ju.norm();
            if !in_range(g) {
                worst = g;
                sum = f64::NAN;
                break;
            }
            std::mem::swap(u, &mut w.ju);
            *u /= g;
            sum += g.ln();
        }
        if sum.is_finite() {
            return Ok(sum);
        }
    }
    Err(PoincareError::TangentOutOfRange {
        omega,
        growth: worst,
        span: format!("1/{} of a forcing period", 1u64 << MAX_SPLIT),
    })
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
    // The fraction done, for a progress bar (a no-op without one).
    let all = (transient + iterates.max(2)) as f64;
    for i in 0..transient {
        map.iterate(&mut st, 1, false, |_| {})?;
        crate::files::progress::report(i as f64 / all);
    }
    let dim = map.coords(&st).len();
    // A fixed, generic direction (not aligned with any dof).
    let mut u = DVector::from_fn(dim, |i, _| 1.0 + 0.37 * i as f64);
    u /= u.norm();
    let iterates = iterates.max(2);
    let (mut sum, mut half) = (0.0, 0.0);
    let mut w = Scratch {
        ju: DVector::zeros(dim),
        u0: DVector::zeros(dim),
        saved: st.clone(),
    };
    let mut switches = 0u64;
    for k in 0..iterates {
        if map.kind() == SectionKind::Stroboscopic {
            // `PoincareMap::iterate(.., 1, true, ..)` on Sigma_t without its copy of the STM.
            sum += strobe_period(map, &mut st, &mut u, &mut w, &mut switches)?;
        } else {
            let j = map
                .iterate_with_jacobian(&mut st, 1, |_| switches += 1)?
                .jacobian;
            j.mul_to(&u, &mut w.ju);
            std::mem::swap(&mut u, &mut w.ju);
            let g = u.norm();
            if !in_range(g) {
                return Err(PoincareError::TangentOutOfRange {
                    omega: map.omega(),
                    growth: g,
                    span: "one impact-map iterate".into(),
                });
            }
            sum += g.ln();
            u /= g;
        }
        crate::files::progress::report((transient + k) as f64 / all);
        if k + 1 == iterates / 2 {
            half = sum / (iterates / 2) as f64;
        }
    }
    if switches == 0 {
        // Linear: the exact exponent of `e^{A_s T}` (module docs).
        let t = map.period();
        let tab = map.integrator().table(st.faces)?;
        let top = tab
            .lambda
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max);
        return Ok(LyapunovEstimate {
            exponent: top * t,
            first_half: top * t,
            iterates,
            switches,
        });
    }
    Ok(LyapunovEstimate {
        exponent: sum / iterates as f64,
        first_half: half,
        iterates,
        switches,
    })
}
