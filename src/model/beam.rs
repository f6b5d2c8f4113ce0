//! The finite-element Euler-Bernoulli beam of Section 2 and Table 1.
//!
//! `n` cubic Hermite elements of length `l = L / n`, nodes 0 (supported end) to `n` (free end),
//! two degrees of freedom per node: deflection `w_i` (index `2 i`) and rotation `theta_i`
//! (index `2 i + 1`). Consistent mass, a lateral spring `k_tra` and a torsion spring `k_rot` at
//! node 0 (no dof is fixed), Rayleigh damping `C = c_m M + c_k K` with `K` the stiffness of the
//! beam and its support springs. The contact springs add no damping by default; with
//! `contact.damping` an engaged spring adds the dashpot `c_k k_c` on the contact dof
//! (`super::Contact::damping`), so an engaged state's damping is `c_m M + c_k (K + k_c e_c e_c^T)`.

//!
//! This file holds the FE matrices only; [`super::modes`] solves their eigenproblem and
//! [`super::build`] scales them into the dimensionless [`super::System`].

use super::config::{BeamConfig, ForceConfig, DEFAULT_FORCE_FRACTION};
use super::{invalid, ModelError};
use nalgebra::{DMatrix, DVector, Matrix4};

/// Element stiffness of a cubic Hermite Euler-Bernoulli element, `EI / l^3 [...]` (N/m units).
pub fn element_stiffness(ei: f64, l: f64) -> Matrix4<f64> {
    let k = ei / (l * l * l);
    let (l2, l1) = (l * l, l);
    k * Matrix4::new(
        12.0,
        6.0 * l1,
        -12.0,
        6.0 * l1, //
        6.0 * l1,
        4.0 * l2,
        -6.0 * l1,
        2.0 * l2, //
        -12.0,
        -6.0 * l1,
        12.0,
        -6.0 * l1, //
        6.0 * l1,
        2.0 * l2,
        -6.0 * l1,
        4.0 * l2,
    )
}

/// Consistent element mass of a cubic Hermite element, `rho A l / 420 [...]` (kg units).
pub fn element_mass(rho_a: f64, l: f64) -> Matrix4<f64> {
    let m = rho_a * l / 420.0;
    let (l2, l1) = (l * l, l);
    m * Matrix4::new(
        156.0,
        22.0 * l1,
        54.0,
        -13.0 * l1, //
        22.0 * l1,
        4.0 * l2,
        13.0 * l1,
        -3.0 * l2, //
        54.0,
        13.0 * l1,
        156.0,
        -22.0 * l1, //
        -13.0 * l1,
        -3.0 * l2,
        -22.0 * l1,
        4.0 * l2,
    )
}

/// Cubic Hermite shape functions at `xi in [0, 1]` of an element of length `l`:
/// `N1 = 1 - 3 xi^2 + 2 xi^3`, `N2 = l (xi - 2 xi^2 + xi^3)`, `N3 = 3 xi^2 - 2 xi^3`,
/// `N4 = l (xi^3 - xi^2)`. A point load `F` at `xi` is the consistent nodal load `F N(xi)`.
pub fn hermite_shape(xi: f64, l: f64) -> [f64; 4] {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (x3 - x2),
    ]
}

/// Dimensional global matrices `(M, K)` in kg and N/m of the beam with its node-0 support
/// springs (when `beam.end0` is `springs`, the default), all `2 (n + 1)` dofs; the other
/// springs and the constraints are [`super::rod`]'s.
pub fn assemble(b: &BeamConfig) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = b.elements;
    let ndof = 2 * (n + 1);
    let l = b.length / n as f64;
    let ke = element_stiffness(b.flexural_rigidity, l);
    let me = element_mass(b.density * b.area, l);
    let mut m = DMatrix::zeros(ndof, ndof);
    let mut k = DMatrix::zeros(ndof, ndof);
    for e in 0..n {
        let o = 2 * e;
        for i in 0..4 {
            for j in 0..4 {
                m[(o + i, o + j)] += me[(i, j)];
                k[(o + i, o + j)] += ke[(i, j)];
            }
        }
    }
    if b.end0.is_springs() {
        k[(0, 0)] += b.k_tra;
        k[(1, 1)] += b.k_rot;
    }
    (m, k)
}

/// Dimensional load vector (N) of the force `f`: at a node, or at `position_m` (default
/// [`DEFAULT_FORCE_FRACTION`] of the length) as a consistent nodal load through the Hermite
/// shape functions.
pub fn load_vector(b: &BeamConfig, f: &ForceConfig) -> Result<DVector<f64>, ModelError> {
    let n = b.elements;
    let mut load = DVector::zeros(2 * (n + 1));
    let position = match (f.node, f.position_m) {
        (None, None) => Some(DEFAULT_FORCE_FRACTION * b.length),
        (None, p) => p,
        _ => None,
    };
    match (f.node, position) {
        (Some(node), None) if node <= n => load[2 * node] = f.amplitude,
        (None, Some(p)) if p.is_finite() && (0.0..=b.length).contains(&p) => {
            let l = b.length / n as f64;
            let e = ((p / l).floor() as usize).min(n - 1);
            let xi = ((p - e as f64 * l) / l).clamp(0.0, 1.0);
            let shape = hermite_shape(xi, l);
            for (i, s) in shape.iter().enumerate() {
                load[2 * e + i] += f.amplitude * s;
            }
        }
        _ => {
            return Err(invalid(
                "force.node",
                format!("{:?} / position_m {:?}", f.node, f.position_m),
                "exactly one of force.node (0..=elements) and force.position_m (0..=length)",
            ))
        }
    }
    Ok(load)
}
