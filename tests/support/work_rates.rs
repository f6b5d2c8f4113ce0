//! Comparing per-face work-rates (eq. 9) between two models, shared by the reduction tests and
//! the `reduction_orbit` bench.

/// The largest relative difference of `b` against `a` over the faces that work (more than
/// 1e-3 of the largest rate of `a`).
pub fn rate_error(a: &[f64], b: &[f64]) -> f64 {
    let top = a.iter().cloned().fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .filter(|(x, _)| **x > 1e-3 * top)
        .map(|(x, y)| (x - y).abs() / x)
        .fold(0.0, f64::max)
}
