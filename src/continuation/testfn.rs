//! Test functions of the codimension-one events (docs/continuation.md, "Test functions").
//!
//! At a fixed point of `P^k` with Jacobian `J` and multipliers `mu_i`:
//! - fold `det(J - I)` (a real multiplier through +1),
//! - flip `det(J + I)` (through -1),
//! - Neimark-Sacker: the bialternate product `det(J (.) J - I) = prod_{i<j} (mu_i mu_j - 1)`,
//!   zero when a complex pair has `|mu| = 1` (also, falsely, for a real pair `mu, 1/mu`: a
//!   located zero is kept only if a complex pair sits on the unit circle),
//! - on a mirror-symmetric orbit of `n` (odd) forcing periods, the half-period map
//!   `G = R o P_{n T / 2}` (`R y = -y`; for `n = 1` the paper's `H = R o P_{T/2}`) on the
//!   stroboscopic section has the orbit as a fixed point and `DP^n = DG^2`, so every multiplier of
//!   the orbit is `lambda^2` for a multiplier `lambda` of `DG`: the symmetric fold is
//!   `det(DG - I)` and the symmetry breaking `det(DG + I)` (a real `lambda` through -1,
//!   `mu = lambda^2` through +1);
//! - on an asymmetric orbit the defect `d = G(y) - y`: it reverses (`d -> -d`) when the branch
//!   passes through a symmetric orbit onto its mirror, so `d_a . d_b < 0` between two points
//!   marks a symmetry breaking met from the asymmetric side.

use crate::integrate::{exact::ExactIntegrator, run_until, Integrator, State, Time};
use crate::poincare::PoincareError;
use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// The test-function values at one branch point.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TestValues {
    /// `det(J - I)` (fold).
    pub fold: f64,
    /// `det(J + I)` (flip).
    pub flip: f64,
    /// `prod_{i<j} (mu_i mu_j - 1)` (Neimark-Sacker; sign exact, magnitude clamped to `1e300`).
    pub neimark_sacker: f64,
    /// `det(DG - I)` on a symmetric orbit (symmetric fold), else `None`.
    pub symmetric_fold: Option<f64>,
    /// `det(DG + I)` on a symmetric orbit (symmetry breaking), else `None`.
    pub symmetry_breaking: Option<f64>,
    /// The defect `G(y) - y` on an asymmetric orbit with equal gaps and odd `n` (not
    /// serialized).
    #[serde(skip)]
    pub defect: Option<DVector<f64>>,
}

/// `det(J + s I)`.
pub fn det_shift(j: &DMatrix<f64>, s: f64) -> f64 {
    let n = j.nrows();
    (j + DMatrix::identity(n, n) * s).determinant()
}

/// `prod_{i<j} (mu_i mu_j - 1)`, real for a real matrix; the sign is exact, the magnitude is
/// accumulated in logarithms and clamped to `1e300` (a 16 x 16 Jacobian has 120 factors).
pub fn bialternate_product(mults: &[Complex<f64>]) -> f64 {
    let mut sign = Complex::new(1.0, 0.0);
    let mut log = 0.0;
    for i in 0..mults.len() {
        for j in i + 1..mults.len() {
            let t = mults[i] * mults[j] - Complex::new(1.0, 0.0);
            let r = t.norm();
            if r == 0.0 {
                return 0.0;
            }
            sign *= t / r;
            log += r.ln();
        }
    }
    sign.re.signum() * log.min(690.0).exp()
}

/// The half-period map `G(y) = -y(tau0 + n T / 2)` from the stroboscopic point `y` at the
/// start of forcing period `period`, with `DG = -Phi` when `jac`.
///
/// # Errors
/// [`PoincareError::Integrate`].
pub fn half_map(
    integ: &mut ExactIntegrator,
    y: &DVector<f64>,
    period: u64,
    n: u64,
    jac: bool,
) -> Result<(DVector<f64>, Option<DMatrix<f64>>), PoincareError> {
    let tp = integ.period();
    let mut st = State::from_y(integ.system(), Time::period_start(period), y.clone());
    let until = st.time.add(0.5 * n as f64 * tp, tp);
    integ.track_stm(jac);
    let r = run_until(integ, &mut st, until, |_, _| {});
    let phi = integ.stm().cloned();
    integ.track_stm(false);
    r?;
    Ok((-st.y, phi.map(|p| -p)))
}

/// The stroboscopic point of the orbit through `start`: `start` itself at a period start, else
/// the state at the next period start.
///
/// # Errors
/// [`PoincareError::Integrate`].
pub fn strobe_point(integ: &mut ExactIntegrator, start: &State) -> Result<State, PoincareError> {
    let mut st = start.clone();
    if st.time.phase != 0.0 {
        let next = Time::period_start(st.time.period + 1);
        run_until(integ, &mut st, next, |_, _| {})?;
    }
    Ok(st)
}

/// All test values at an orbit with Jacobian `j`, multipliers `mults`, fixed point `start`,
/// `n` forcing periods; `symmetric` and `equal_gaps` select the symmetric or the asymmetric
/// tests.
///
/// # Errors
/// [`PoincareError::Integrate`] from the half-period map.
pub fn evaluate(
    integ: &mut ExactIntegrator,
    j: &DMatrix<f64>,
    mults: &[Complex<f64>],
    start: &State,
    n: u64,
    symmetric: bool,
) -> Result<TestValues, PoincareError> {
    let mut t = TestValues {
        fold: det_shift(j, -1.0),
        flip: det_shift(j, 1.0),
        neimark_sacker: bialternate_product(mults),
        ..TestValues::default()
    };
    // The half-period map is a symmetry of a mirror-symmetric model only.
    if !integ.system().is_mirror_symmetric() || n % 2 == 0 {
        return Ok(t);
    }
    let s = strobe_point(integ, start)?;
    if symmetric {
        let (_, dg) = half_map(integ, &s.y, s.time.period, n, true)?;
        let dg = dg.unwrap_or_else(|| DMatrix::identity(s.y.len(), s.y.len()));
        t.symmetric_fold = Some(det_shift(&dg, -1.0));
        t.symmetry_breaking = Some(det_shift(&dg, 1.0));
    } else {
        let (g, _) = half_map(integ, &s.y, s.time.period, n, false)?;
        t.defect = Some(g - &s.y);
    }
    Ok(t)
}

/// The angle `arg(mu)` in `(0, pi)` of the complex multiplier nearest the unit circle, if any.
pub fn critical_angle(mults: &[[f64; 2]]) -> Option<f64> {
    mults
        .iter()
        .filter(|z| z[1] > 0.0)
        .min_by(|x, y| {
            (x[0].hypot(x[1]) - 1.0)
                .abs()
                .total_cmp(&(y[0].hypot(y[1]) - 1.0).abs())
        })
        .map(|z| z[1].atan2(z[0]))
}
