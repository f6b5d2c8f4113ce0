//! Eigenfrequencies: the FE generalized symmetric eigenproblem `K phi = omega^2 M phi`, and the
//! frequency equation of the continuous Euler-Bernoulli beam with the same spring supports
//! (the oracle the FE values converge to).

use super::config::BeamConfig;
use super::rod::{End, SpringConfig};
use super::ModelError;
use nalgebra::{DMatrix, Matrix4};

/// Undamped eigenfrequencies in rad/s of `K phi = omega^2 M phi`, ascending.
///
/// Solved as the standard symmetric problem `L^-1 M L^-T psi = mu psi` with `K = L L^T`
/// (Cholesky) and `omega = mu^-1/2`: the low modes are the largest `mu`, so they are computed to
/// relative round-off even when the fine meshes and stiff support springs make `K` ill
/// conditioned (factoring `M` instead floors the fundamental at ~3e-8 relative with 64 elements).
///
/// # Errors
/// [`ModelError::Linalg`] if `K` is not positive definite (an unsupported beam) or `M` singular.
pub fn eigenfrequencies(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Vec<f64>, ModelError> {
    let chol = k
        .clone()
        .cholesky()
        .ok_or_else(|| ModelError::Linalg("stiffness matrix is not positive definite".into()))?;
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or_else(|| ModelError::Linalg("Cholesky factor is singular".into()))?;
    let a = &linv * m * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut w: Vec<f64> = Vec::with_capacity(eig.eigenvalues.len());
    for &mu in eig.eigenvalues.iter() {
        if mu <= 0.0 {
            return Err(ModelError::Linalg(format!(
                "mass matrix has a non-positive eigenvalue {mu}"
            )));
        }
        w.push(1.0 / mu.sqrt());
    }
    w.sort_by(f64::total_cmp);
    Ok(w)
}

/// FE eigenfrequencies of the beam without contact in rad/s, ascending.
///
/// # Errors
/// As [`eigenfrequencies`].
pub fn beam_eigenfrequencies(b: &BeamConfig) -> Result<Vec<f64>, ModelError> {
    supported_eigenfrequencies(b, &[])
}

/// FE eigenfrequencies in rad/s of the beam with its end conditions and the spring supports
/// `supports`, without contact, ascending (the constrained dofs removed, `super::rod`).
///
/// # Errors
/// As [`eigenfrequencies`].
pub fn supported_eigenfrequencies(
    b: &BeamConfig,
    supports: &[SpringConfig],
) -> Result<Vec<f64>, ModelError> {
    let (m, k) = super::rod::assemble(b, supports);
    eigenfrequencies(&m, &k)
}

/// The two boundary rows of the frequency determinant at one end and their normalisation, in
/// the columns `A, B, C, D` of `w = A cos bx + B sin bx + C cosh bx + D sinh bx` (the hyperbolic
/// columns times `exp(-b L)`); `f` = `[cos, sin, cosh, sinh]` at that end, so that `w = [c, s,
/// ch, sh]`, `w' / b = [-s, c, sh, ch]`, `w'' / b^2 = [-c, -s, ch, sh]`, `w''' / b^3 = [s, -c,
/// sh, ch]`. Springs at x = 0: `EI w''' = -k_tra w`, `EI w'' = k_rot w'`; at x = L: `EI w''' =
/// k_tra w`, `EI w'' = -k_rot w'`.
fn end_rows(
    b: &BeamConfig,
    end: End,
    at_tip: bool,
    beta: f64,
    f: [f64; 4],
) -> ([[f64; 4]; 2], f64) {
    let [c, s, ch, sh] = f;
    let w = [c, s, ch, sh];
    let w1 = [-s, c, sh, ch];
    let w2 = [-c, -s, ch, sh];
    let w3 = [s, -c, sh, ch];
    let ei = b.flexural_rigidity;
    let (b3, b2) = (ei * beta.powi(3), ei * beta * beta);
    let (kt, kr) = (b.k_tra, b.k_rot);
    let sg = if at_tip { -1.0 } else { 1.0 };
    let comb = |p: f64, u: [f64; 4], q: f64, v: [f64; 4]| {
        [
            p * u[0] + q * v[0],
            p * u[1] + q * v[1],
            p * u[2] + q * v[2],
            p * u[3] + q * v[3],
        ]
    };
    match end {
        End::Clamped => ([w, w1], 1.0),
        End::Pinned => ([w, w2], 1.0),
        End::Free => ([w2, w3], 1.0),
        End::Springs => (
            [comb(b3, w3, sg * kt, w), comb(b2, w2, -sg * kr * beta, w1)],
            (kt + b3) * (b2 + kr * beta),
        ),
    }
}

/// Determinant of the continuous beam's boundary-condition matrix at wavenumber `beta` (1/m),
/// scaled by `exp(-2 beta L)` so that it stays finite; its roots are the eigen-wavenumbers.
///
/// `w(x) = A cos bx + B sin bx + C cosh bx + D sinh bx` with, at x = 0 (springs),
/// `EI w''' = -k_tra w` and `EI w'' = k_rot w'`, and at x = L (free) `w'' = w''' = 0`.
pub fn frequency_determinant(b: &BeamConfig, beta: f64) -> f64 {
    if b.end0.is_springs() && b.end1.is_free() {
        return springs_free_determinant(b, beta);
    }
    let a = beta * b.length;
    let e = (-a).exp();
    let (ch, sh) = (0.5 * (1.0 + e * e), 0.5 * (1.0 - e * e));
    let (r0, n0) = end_rows(b, b.end0, false, beta, [1.0, 0.0, e, 0.0]);
    let (r1, n1) = end_rows(b, b.end1, true, beta, [a.cos(), a.sin(), ch, sh]);
    let rows = [r0[0], r0[1], r1[0], r1[1]];
    let m = Matrix4::from_fn(|i, j| rows[i][j]);
    m.determinant() / (n0 * n1)
}

/// [`frequency_determinant`] of the paper's supports (springs at x = 0, free at x = L), as it
/// has always been computed (its roots are the `modes` task's documented output).
fn springs_free_determinant(b: &BeamConfig, beta: f64) -> f64 {
    let ei = b.flexural_rigidity;
    let a = beta * b.length;
    let (ca, sa) = (a.cos(), a.sin());
    let e = (-a).exp();
    // cosh and sinh times exp(-a): the hyperbolic columns scaled together with the whole det.
    let (ch, sh) = (0.5 * (1.0 + e * e), 0.5 * (1.0 - e * e));
    let (kt, kr) = (b.k_tra, b.k_rot);
    let b3 = ei * beta.powi(3);
    let b2 = ei * beta * beta;
    // Rows: shear at 0, moment at 0, moment at L, shear at L. Columns A, B, C, D; the C and D
    // columns are multiplied by exp(-a), which scales the determinant by exp(-2a) and keeps
    // its sign.
    let m = Matrix4::new(
        kt,
        -b3,
        kt * e,
        b3 * e, //
        -b2,
        -kr * beta,
        b2 * e,
        -kr * beta * e, //
        -ca,
        -sa,
        ch,
        sh, //
        sa,
        -ca,
        sh,
        ch,
    );
    // Normalize rows 1 and 2 so the magnitude is O(1) over the range of beta.
    m.determinant() / ((kt + b3) * (b2 + kr * beta))
}

/// The first `count` eigenfrequencies in rad/s of the continuous beam with the same spring
/// supports: roots of [`frequency_determinant`] located by a scan in `beta L` of step 0.01 and
/// refined by bisection to round-off, `omega = beta^2 sqrt(EI / (rho A))`.
pub fn continuous_eigenfrequencies(b: &BeamConfig, count: usize) -> Vec<f64> {
    let l = b.length;
    let mut out = Vec::with_capacity(count);
    let step = 0.01 / l;
    let mut lo = 1e-6 / l;
    let mut dlo = frequency_determinant(b, lo);
    while out.len() < count && lo * l < 1e3 {
        let hi = lo + step;
        let dhi = frequency_determinant(b, hi);
        if dlo == 0.0 || dlo.signum() != dhi.signum() {
            let (mut a, mut c, mut da) = (lo, hi, dlo);
            for _ in 0..200 {
                let mid = 0.5 * (a + c);
                if mid <= a || mid >= c {
                    break;
                }
                let dm = frequency_determinant(b, mid);
                if dm.signum() == da.signum() {
                    a = mid;
                    da = dm;
                } else {
                    c = mid;
                }
            }
            let beta = 0.5 * (a + c);
            out.push(beta * beta * (b.flexural_rigidity / (b.density * b.area)).sqrt());
        }
        lo = hi;
        dlo = dhi;
    }
    out
}
