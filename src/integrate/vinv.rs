//! The rows of `V^-1` a state table needs: those of the representative eigenvalues (real ones
//! and those with `Im > 0`, [`super::tables`]), for the modal start `z = V^-1 (y - y_p)`.
//!
//! Two ways, chosen by size:
//! - below [`REAL_BASIS_FROM`] state rows, the inverse of the complex `V` (nalgebra's LU), as
//!   the tables always had: every output of the paper's rod and of the small beams stays bit
//!   for bit what it was;
//! - from [`REAL_BASIS_FROM`] on, the inverse of the real matrix `W` whose columns are `v_k` for
//!   a real eigenvalue and `Re v_k`, `Im v_k` for a conjugate pair (faer's partial-pivot LU).
//!   With `V = W T`, `T` block diagonal with the blocks `[[1, 1], [i, -i]]` on each pair, `V^-1
//!   = T^-1 W^-1`, so the row of `v_k` is `(w_a - i w_b) / 2`, `w_a` and `w_b` the rows of
//!   `W^-1` of `Re v_k` and `Im v_k` (a real eigenvalue's row is `w_a`). Half the size of the
//!   complex problem in real arithmetic: measured 3.5 ms against 56 ms for nalgebra's complex
//!   inverse at `2n = 324` in a timing program, and the inverse was 89 % of the full
//!   80-element, 8-site rod's run from rest (perf; docs/performance.md, "A full-length rod").
//!   It changes the last bits of `V^-1` (another factorization), so the outputs of the large
//!   models move within their round-off; `tests::real_basis_rows_match_the_complex_inverse`.
//!
//! A real eigenvalue's eigenvector is real in faer's decomposition of a real matrix; should one
//! come with a nonzero imaginary part, the complex inverse is taken instead.

use nalgebra::{Complex, DMatrix};

type C64 = Complex<f64>;

/// The state-row count `2n` from which the real basis is inverted (64: a beam of about 16
/// elements and more), and from which `tables::eigenvectors` balances every row of `A_s`
/// before the eigendecomposition. At `2n = 32` the two inverses cost the same (the timing
/// program of the module docs); below 64 the complex one and the one-scale balance keep the
/// small models' outputs to the bit.
pub(crate) const REAL_BASIS_FROM: usize = 64;

/// The rows of `V^-1` of the representatives: entry `(k, i)` is `V^-1[reps[k], i]`.
pub(crate) enum RepRows {
    /// The inverse of the complex `V` (all rows).
    Complex(DMatrix<C64>),
    /// `W^-1` and per representative the row of its real part (its imaginary part's row next,
    /// for a pair).
    Real {
        winv: faer::Mat<f64>,
        row: Vec<usize>,
        pair: Vec<bool>,
    },
}

impl RepRows {
    /// `V^-1[reps[k], i]`.
    #[inline]
    pub(crate) fn at(&self, reps: &[usize], k: usize, i: usize) -> C64 {
        match self {
            RepRows::Complex(m) => m[(reps[k], i)],
            RepRows::Real { winv, row, pair } => {
                let a = winv[(row[k], i)];
                if pair[k] {
                    C64::new(0.5 * a, -0.5 * winv[(row[k] + 1, i)])
                } else {
                    C64::new(a, 0.0)
                }
            }
        }
    }
}

/// The representatives' rows of `V^-1` (`reps` the columns of `V` kept, `weight` 1 for a real
/// eigenvalue, 2 for a pair); `None` when `V` is singular (a zero pivot or a non-finite
/// inverse).
pub(crate) fn rep_rows(v: &DMatrix<C64>, reps: &[usize], weight: &[f64]) -> Option<RepRows> {
    let n2 = v.nrows();
    // `||` stops before the scan of the eigenvectors below the size.
    if n2 < REAL_BASIS_FROM
        || !reps
            .iter()
            .zip(weight)
            .all(|(&j, &w)| w == 2.0 || v.column(j).iter().all(|z| z.im == 0.0))
    {
        return v.clone().try_inverse().map(RepRows::Complex);
    }
    let mut w = faer::Mat::<f64>::zeros(n2, n2);
    let (mut row, mut pair) = (
        Vec::with_capacity(reps.len()),
        Vec::with_capacity(reps.len()),
    );
    let mut c = 0;
    for (&j, &wt) in reps.iter().zip(weight) {
        row.push(c);
        pair.push(wt == 2.0);
        for i in 0..n2 {
            w[(i, c)] = v[(i, j)].re;
        }
        c += 1;
        if wt == 2.0 {
            for i in 0..n2 {
                w[(i, c)] = v[(i, j)].im;
            }
            c += 1;
        }
    }
    if c != n2 {
        return None;
    }
    use faer::linalg::solvers::DenseSolveCore;
    let lu = faer::linalg::solvers::PartialPivLu::new(w.as_ref());
    let u = lu.U();
    if (0..n2).any(|i| u[(i, i)] == 0.0) {
        return None;
    }
    let winv = lu.inverse();
    let finite = (0..n2).all(|j| (0..n2).all(|i| winv[(i, j)].is_finite()));
    finite.then_some(RepRows::Real { winv, row, pair })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{FaceSet, ModelConfig};

    /// On a 32-element beam (`2n = 132`, above [`REAL_BASIS_FROM`]) in free flight and with a
    /// face engaged, the rows from the real basis agree with those of the complex inverse to
    /// `1e-10` of the largest entry: both are backward stable, so they differ by at most about
    /// `eps` times the condition number of `V` (about 1e5 balanced, `tables::eigenvectors`:
    /// 2e-11); measured 4e-14.
    #[test]
    fn real_basis_rows_match_the_complex_inverse() {
        let mut cfg = ModelConfig::default();
        cfg.beam.elements = 32;
        cfg.contact.node = 32;
        let sys = cfg.build().unwrap();
        for st in [FaceSet::FREE, FaceSet(1)] {
            let a = crate::integrate::tables::Forced::new(&sys, st, 6.5)
                .unwrap()
                .a;
            let e = crate::integrate::tables::eigenvectors(&a).unwrap();
            let (v, reps, weight) = (e.v, e.reps, e.weight);
            assert!(v.nrows() >= REAL_BASIS_FROM);
            let real = rep_rows(&v, &reps, &weight).unwrap();
            assert!(
                matches!(real, RepRows::Real { .. }),
                "the real basis is taken"
            );
            let full = v.clone().try_inverse().unwrap();
            let scale = full.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let mut worst = 0.0f64;
            for k in 0..reps.len() {
                for i in 0..v.nrows() {
                    worst = worst.max((real.at(&reps, k, i) - full[(reps[k], i)]).norm());
                }
            }
            assert!(
                worst < 1e-10 * scale,
                "{}: {:.2e} of {scale:.2e}",
                st.name(),
                worst
            );
            eprintln!("{}: rows within {:.2e} of {scale:.2e}", st.name(), worst);
        }
    }
}
