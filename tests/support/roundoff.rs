//! Round-off magnitude of a Newmark step's discrete energy balance, shared by
//! `tests/newmark.rs` (where `ENERGY_TOL` explains the bound) and `tests/contact_damping.rs`.

use vibroimpact::model::System;

/// `sum_i |a_i| sum_j |m_ij| |b_j|`.
fn abs_form(m: &nalgebra::DMatrix<f64>, a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    (0..n)
        .map(|i| a[i].abs() * (0..n).map(|j| m[(i, j)].abs() * b[j].abs()).sum::<f64>())
        .sum()
}

/// Round-off magnitude of the energy balance of a step from `y0` to `y1`: `scale` +
/// `|x|^T (|K_s| |x| + |f|)` + `|v|^T |M| |v|` + `k_c (x1 + x2) |x_c|` at both ends.
pub fn roundoff_magnitude(sys: &System, scale: f64, y0: &[f64], y1: &[f64]) -> f64 {
    let n = sys.mass.nrows();
    let c = &sys.contact;
    let mut ks = sys.stiffness.clone();
    ks[(c.dof, c.dof)] += c.stiffness;
    let fabs: Vec<f64> = sys.force.iter().map(|f| f.abs()).collect();
    let mut m = scale;
    for y in [y0, y1] {
        let (x, v) = (&y[..n], &y[n..]);
        m += abs_form(&ks, x, x) + x.iter().zip(&fabs).map(|(a, b)| a.abs() * b).sum::<f64>();
        m += abs_form(&sys.mass, v, v);
        m += c.stiffness * (c.gap1 + c.gap2) * x[c.dof].abs();
    }
    m
}
