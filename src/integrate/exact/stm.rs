//! The state-transition matrix of a piece, `Phi(s) = Re(V e^{Lambda s} V^-1)`, multiplied into
//! the accumulated STM ([`ExactIntegrator::track_stm`]; the Jacobian of the Poincare maps).
//!
//! A small model sums it term by term (`k` outer, then `j`, `i`), the loop whose bits the
//! paper's rod's documented orbits and multipliers carry. A model of `2n >=` [`DENSE_DIM`]
//! (the many-site rods) forms it by two dense products, `Re V Re(D V^-1) - Im V Im(D V^-1)`
//! (`D = diag(e^{lambda_k s} weight_k)`; the second over the representatives whose vectors are
//! complex, 22 of the 80-element rod's 302), read from the tables in one pass each
//! (`Panel::for_each`): `O((2n)^2 r)` in blocked matrix products instead of `(2n)^2 r` indexed
//! reads, the same sums in another order (agreement to round-off:
//! `tests::the_dense_piece_stm_is_the_loop_to_round_off`).

use super::{ExactIntegrator, StateTable, C64, STM_PRODUCTS_TOTAL};
use nalgebra::DMatrix;
use std::sync::atomic::Ordering;

/// Smallest first-order dimension `2n` whose piece STM is formed by dense products: below it
/// (the paper's rod, `2n = 20`; every beam of up to 30 elements, `2n = 4 (elements + 1)`) the
/// term loop stays, bit for bit. The 80-element rod's `2n = 324` spent 88 % of an `orbit` in
/// the loop (`perf`, docs/performance.md).
pub(super) const DENSE_DIM: usize = 128;

/// `Phi = Re(V D V^-1)` of table `tab` with `d_k = terms[k]` into `out` by the term loop.
fn piece_stm_loop(tab: &StateTable, terms: &[C64], out: &mut DMatrix<f64>) {
    let n2 = out.nrows();
    out.fill(0.0);
    for (k, &e) in terms.iter().enumerate() {
        for j in 0..n2 {
            let rj = tab.vinv(k, j) * e;
            for i in 0..n2 {
                out[(i, j)] += (tab.vcol(i, k) * rj).re;
            }
        }
    }
}

/// [`piece_stm_loop`] by dense products (module docs).
fn piece_stm_dense(tab: &StateTable, terms: &[C64], out: &mut DMatrix<f64>) {
    let (n2, r) = (out.nrows(), terms.len());
    let (reps, place) = tab.complex_reps();
    let nc = reps.len();
    let (mut v_re, mut v_im) = (DMatrix::zeros(n2, r), DMatrix::zeros(n2, nc));
    tab.eigen.vcols.for_each(|k, i, v| {
        v_re[(i, k)] = v.re;
        if let Some(q) = place[k] {
            v_im[(i, q)] = v.im;
        }
    });
    let (mut x_re, mut x_im) = (DMatrix::zeros(r, n2), DMatrix::zeros(nc, n2));
    tab.eigen.vinv_t.for_each(|i, k, v| {
        let x = terms[k] * v;
        x_re[(k, i)] = x.re;
        if let Some(q) = place[k] {
            x_im[(q, i)] = x.im;
        }
    });
    v_re.mul_to(&x_re, out);
    out.gemm(-1.0, &v_im, &x_im, 1.0);
}

impl ExactIntegrator {
    /// Multiply the accumulated STM by the piece's `Phi(s) = Re(V e^{Lambda s} V^-1)`.
    pub(super) fn accumulate_stm(&mut self, ti: usize, s: f64) {
        let Some(acc) = self.stm.as_mut() else { return };
        self.counters.stm_products += 1;
        STM_PRODUCTS_TOTAL.fetch_add(1, Ordering::Relaxed);
        let tab = &self.tables[ti];
        self.lanes.modal(&tab.lambda, s);
        let lanes = &self.lanes;
        let terms = &mut self.stm_terms;
        terms.clear();
        terms.extend((0..tab.lambda.len()).map(|k| lanes.term(k) * tab.weight()[k]));
        if acc.nrows() >= DENSE_DIM {
            // Its matrices are allocated a call (`O((2n) r)`, next to its `O((2n)^2 r)` products).
            piece_stm_dense(tab, terms, &mut self.stm_piece);
        } else {
            piece_stm_loop(tab, terms, &mut self.stm_piece);
        }
        self.stm_piece.mul_to(acc, &mut self.stm_tmp);
        std::mem::swap(acc, &mut self.stm_tmp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{FaceId, FaceSet, KeyValue, ModelConfig, ModelKey, Side};

    /// The dense piece STM against the term loop on the 32-element rod with a site at its tip
    /// (`2n = 132`), free and with the tip's face engaged, at three piece lengths. Both sum the
    /// same `r` products `Re(V_ik d_k W_kj)` in other orders, so each entry may differ by the
    /// a priori bound of such sums, `2 gamma_{r+2} S_ij` with `S_ij = sum_k |V_ik| |d_k W_kj|`
    /// and `gamma_m = m eps / (1 - m eps)` (two orders of an `r`-term sum of products of two
    /// factors, each within `gamma_{r+2} S`); measured below it by a factor printed here.
    #[test]
    fn the_dense_piece_stm_is_the_loop_to_round_off() {
        let mut cfg = ModelConfig::default();
        for (key, value) in [("beam.elements", 32), ("contact.node", 32)] {
            let key: ModelKey = key.parse().unwrap();
            key.set(&mut cfg, KeyValue::Count(value)).unwrap();
        }
        let sys = cfg.build().unwrap();
        let mut integ = ExactIntegrator::new(&sys, 6.5).unwrap();
        let engaged = FaceSet::FREE.toggled_face(FaceId::new(0, Side::Pos));
        for faces in [FaceSet::FREE, engaged] {
            let tab = integ.table(faces).unwrap().clone();
            let n2 = tab.y_const.len();
            assert!(n2 >= DENSE_DIM, "2n = {n2}");
            for s in [1e-4, 1e-2, 0.3] {
                let terms: Vec<C64> = tab
                    .lambda
                    .iter()
                    .zip(tab.weight())
                    .map(|(l, w)| (l * s).exp() * *w)
                    .collect();
                let (mut a, mut b) = (DMatrix::zeros(n2, n2), DMatrix::zeros(n2, n2));
                piece_stm_loop(&tab, &terms, &mut a);
                piece_stm_dense(&tab, &terms, &mut b);
                let m = (terms.len() + 2) as f64 * f64::EPSILON;
                let gamma = m / (1.0 - m);
                let mut worst = 0.0f64;
                for j in 0..n2 {
                    for i in 0..n2 {
                        let scale: f64 = (0..terms.len())
                            .map(|k| tab.vcol(i, k).norm() * (terms[k] * tab.vinv(k, j)).norm())
                            .sum();
                        let d = (a[(i, j)] - b[(i, j)]).abs();
                        if d > 0.0 {
                            worst = worst.max(d / (2.0 * gamma * scale));
                        }
                    }
                }
                println!("faces {faces:?}, s = {s}: worst difference {worst:.2e} of the bound");
                assert!(worst <= 1.0, "{worst:e}");
                assert!(a.iter().all(|v| v.is_finite()));
            }
        }
    }
}
