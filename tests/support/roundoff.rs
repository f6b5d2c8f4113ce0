//! Round-off magnitude of a Newmark step's discrete energy balance, shared by
//! `tests/integrate/newmark.rs` (where `ENERGY_TOL` explains the bound) and
//! `tests/integrate/contact_damping.rs`.

use vibroimpact::model::System;

/// `sum_i |a_i| sum_j |m_ij| |b_j|`.
fn abs_form(m: &nalgebra::DMatrix<f64>, a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    (0..n)
        .map(|i| a[i].abs() * (0..n).map(|j| m[(i, j)].abs() * b[j].abs()).sum::<f64>())
        .sum()
}

/// Round-off magnitude of the energy balance of a step from `y0` to `y1`: `scale` +
/// `|x|^T (|K_s| |x| + |f|)` + `|v|^T |M| |v|` + `k_c (x1 + x2) |x_c|` at both ends (`K_s` with
/// the contact spring of site 0 engaged, `k_c` its stiffness: both faces' is the same on the
/// paper's rod; the larger of the two otherwise).
pub fn roundoff_magnitude(sys: &System, scale: f64, y0: &[f64], y1: &[f64]) -> f64 {
    let n = sys.mass.nrows();
    let site = &sys.sites[0];
    let (pos, neg) = (
        site.pos.expect("site 0 has a positive face"),
        site.neg.expect("site 0 has a negative face"),
    );
    let kc = pos.stiffness.max(neg.stiffness);
    let mut ks = sys.stiffness.clone();
    ks[(site.dof, site.dof)] += kc;
    let fabs: Vec<f64> = sys.force.iter().map(|f| f.abs()).collect();
    let mut m = scale;
    for y in [y0, y1] {
        let (x, v) = (&y[..n], &y[n..]);
        m += abs_form(&ks, x, x) + x.iter().zip(&fabs).map(|(a, b)| a.abs() * b).sum::<f64>();
        m += abs_form(&sys.mass, v, v);
        m += kc * (pos.gap + neg.gap) * x[site.dof].abs();
    }
    m
}
