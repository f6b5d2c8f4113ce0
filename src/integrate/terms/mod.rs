//! The active modal terms of a piece, in lane order, and the per-term values of a probe: the
//! `O(r)` part of the switch search's probe of the exact integrator ([`super::exact`]), per
//! site.
//!
//! A probe at local time `s` needs, for every term `k` still above the drop level,
//! `t_k = w_k e^{lambda_k s}` (from the lanes' `e^{Re lambda_k s}`, `sin` and `cos` of
//! `Im lambda_k s`, [`super::lanes`]), its real part, `Re(lambda_k t_k)`, the magnitude bound
//! `m_k = |w_k| e^{Re lambda_k s}` and `m_k |lambda_k|^2`. Those are elementwise, so they are
//! computed for all terms at once in vector registers ([`ActiveTerms::accumulate`], a baseline
//! and an AVX2 build of one loop, chosen at run time); only the sums (`x_c`, `x_c'`, the
//! curvature bound and the round-off scale) and the drop test, which depend on the running sums,
//! stay a scalar pass in the terms' order. Each product is the same IEEE-754 operation as in the
//! scalar loop it replaces (the complex products as `num_complex` forms them, no fused
//! multiply-add), and every sum runs in the same order, so a probe gives the same bits as before
//! on every CPU: `validation/regress` byte-identical, and
//! `tests::kernel_and_split_match_the_scalar_loops`.
//!
//! The coefficients are gathered per piece in the split bound's fastest-first order
//! ([`ActiveTerms::start`]); a dropped term is removed by compaction, which keeps that order.

use super::lanes::{Lanes, L};
use super::root::safe_step;
mod kernels;

use kernels::{products_dispatch, weights_dispatch};

/// Relative size below which a decayed term no longer changes `x_c` at double precision: a term
/// whose bound `m_k (1 + |lambda_k|^2)` is below `DROP` times the sum's scale (at least 1) is
/// dropped for the rest of the piece, its bounds kept in [`ActiveTerms::dropped_x`] and
/// [`ActiveTerms::dropped_curv`] (every `Re lambda_k <= 0`, so they stay bounds).
pub(crate) const DROP: f64 = 1e-18;

/// The transcendentals of the current probe that its sites share (a many-site model), by the
/// terms' position in the piece's order: `e^{Re lambda s}`, `sin` and `cos` of `Im lambda s`,
/// each stamped with the probe it belongs to (the integrator's count of probes, from 1: a new
/// probe, or piece, makes every entry stale), and the probe whose first site's values are still
/// in the lanes (`owner`, 0 for none) with that site's positions.
#[derive(Debug, Clone, Default)]
pub(crate) struct SharedLanes {
    er: Vec<f64>,
    sn: Vec<f64>,
    cs: Vec<f64>,
    stamp: Vec<u64>,
    owner: u64,
    owner_n: usize,
    owner_pos: Vec<u32>,
    /// Work buffer: the lanes a site lacks.
    missing: Vec<u32>,
}

impl SharedLanes {
    /// Room for `r` terms, every entry stale.
    pub(crate) fn new(r: usize) -> SharedLanes {
        SharedLanes {
            er: vec![0.0; r],
            sn: vec![0.0; r],
            cs: vec![0.0; r],
            stamp: vec![0; r],
            owner: 0,
            owner_n: 0,
            owner_pos: vec![0; r],
            missing: vec![0; r],
        }
    }
}

/// The running sums of a probe at one contact dof: `x`, `v = x'`, the curvature bound `curv`
/// (on `|x''|` from `s` on) and the round-off `scale` (the sum of the terms' magnitudes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Sums {
    pub(crate) x: f64,
    pub(crate) v: f64,
    pub(crate) curv: f64,
    pub(crate) scale: f64,
}

/// The active terms of the current piece at one contact dof (lane `i < n`, fastest first) and
/// the values of the last probe, in the same lanes.
#[derive(Debug, Clone, Default)]
pub(crate) struct ActiveTerms {
    /// Active terms.
    pub(crate) n: usize,
    /// Per lane, the term's position in the piece's order (fastest first): where a probe's
    /// transcendentals shared by its sites are kept ([`SharedLanes`]).
    pos: Vec<u32>,
    lre: Vec<f64>,
    lim: Vec<f64>,
    wre: Vec<f64>,
    wim: Vec<f64>,
    wmag: Vec<f64>,
    l2: Vec<f64>,
    /// Of the last probe, per active term (lane): `Re t_k`, `Re(lambda_k t_k)`, `m_k`,
    /// `m_k |lambda_k|^2` and `m_k (1 + |lambda_k|^2)` (the drop test's).
    x: Vec<f64>,
    v: Vec<f64>,
    m: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    /// Of the last probe, the split bound's running sums over the kept terms `0..=i`, each from
    /// zero in the terms' order: `sum Re t_j`, `sum Re(lambda_j t_j)`, `sum m_j`,
    /// `sum m_j |lambda_j|^2` ([`split_safe_step`]).
    pub(crate) px: Vec<f64>,
    pub(crate) pv: Vec<f64>,
    pub(crate) pm: Vec<f64>,
    pub(crate) pc: Vec<f64>,
    /// Upper bounds on the dropped terms' contributions to `x_c` and to `|x_c''|`.
    pub(crate) dropped_x: f64,
    pub(crate) dropped_curv: f64,
    /// Work buffer of a probe's fold: the lanes it dropped, in order.
    drops: Vec<u32>,
}

impl ActiveTerms {
    /// Buffers for up to `r` terms (rounded up to whole blocks of lanes).
    pub(crate) fn new(r: usize) -> ActiveTerms {
        let r = r.div_ceil(L) * L;
        let z = || vec![0.0; r];
        ActiveTerms {
            n: 0,
            pos: (0..r as u32).collect(),
            lre: z(),
            lim: z(),
            wre: z(),
            wim: z(),
            wmag: z(),
            l2: z(),
            x: z(),
            v: z(),
            m: z(),
            c: z(),
            d: z(),
            px: z(),
            pv: z(),
            pm: z(),
            pc: z(),
            dropped_x: 0.0,
            dropped_curv: 0.0,
            drops: vec![0; r],
        }
    }

    /// Start a piece: its `r` terms in the split bound's order (fastest first), whose
    /// eigenvalues' real and imaginary parts and `|lambda|^2` are `lre`, `lim`, `l2`, with the
    /// contact-row weight `w_k = (row_k z_k) weight_k` (the site's row of `V`, the modal
    /// coordinate, 1 or 2 for a conjugate pair; each by real and imaginary parts in the same
    /// order, at least `r` rounded up to whole blocks of lanes, zero past `r`) and `|w_k|`;
    /// nothing dropped. The weights are formed a block of lanes at a time
    /// ([`kernels`]) in the operations of `num_complex`'s products, so they are the
    /// bits of the scalar `row[k] * z[k] * weight[k]` they replace.
    pub(crate) fn start(
        &mut self,
        (lre, lim, l2): (&[f64], &[f64], &[f64]),
        row: [&[f64]; 2],
        z: [&[f64]; 2],
        weight: &[f64],
    ) {
        let r = lre.len();
        for (i, p) in self.pos[..r].iter_mut().enumerate() {
            *p = i as u32;
        }
        self.lre[..r].copy_from_slice(lre);
        self.lim[..r].copy_from_slice(lim);
        self.l2[..r].copy_from_slice(l2);
        // Whole blocks: the lanes past `n` get zero coefficients (finite products).
        let full = r.div_ceil(L) * L;
        for v in [&mut self.lre, &mut self.lim, &mut self.l2] {
            v[r..full].fill(0.0);
        }
        weights_dispatch(self, row, z, weight, full);
        self.n = r;
        self.dropped_x = 0.0;
        self.dropped_curv = 0.0;
    }

    /// The lanes' arguments of a probe at local time `s`: lane `i` gets `Re(lambda) s` and
    /// `Im(lambda) s` of active term `i` (the products the scalar code formed).
    #[inline]
    pub(crate) fn arguments(&self, s: f64, lanes: &mut Lanes) {
        let n = self.n;
        for ((a, b), (lr, li)) in lanes.a[..n]
            .iter_mut()
            .zip(&mut lanes.b[..n])
            .zip(self.lre[..n].iter().zip(&self.lim[..n]))
        {
            *a = lr * s;
            *b = li * s;
        }
    }

    /// Note that the lanes hold this site's transcendentals of probe `id` (just evaluated, the
    /// probe's first site), so that a later site of the probe can take them
    /// ([`ActiveTerms::shared_transcendentals`]); the lanes must not be evaluated again before.
    #[inline]
    pub(crate) fn hand_over(&self, id: u64, shared: &mut SharedLanes) {
        shared.owner = id;
        shared.owner_n = self.n;
        shared.owner_pos[..self.n].copy_from_slice(&self.pos[..self.n]);
    }

    /// The lanes' transcendentals of a probe `id` at local time `s > 0` for a site after the
    /// probe's first: each term of a piece has the argument `lambda_k s` at every site, so the
    /// values the probe's earlier sites computed are taken (the first site's from the lanes it
    /// left, [`ActiveTerms::hand_over`]) and only the terms none of them had are evaluated, then
    /// kept. The lanes compute each lane alone, so every value is the one
    /// [`ActiveTerms::arguments`] and [`Lanes::eval`] give, bit for bit
    /// (`tests::shared_transcendentals_are_the_sites_own`).
    #[inline]
    pub(crate) fn shared_transcendentals(
        &self,
        s: f64,
        id: u64,
        lanes: &mut Lanes,
        shared: &mut SharedLanes,
    ) {
        if shared.owner == id {
            for (q, &p) in shared.owner_pos[..shared.owner_n].iter().enumerate() {
                let p = p as usize;
                shared.stamp[p] = id;
                (shared.er[p], shared.sn[p], shared.cs[p]) =
                    (lanes.er[q], lanes.sn[q], lanes.cs[q]);
            }
            shared.owner = 0;
        }
        let n = self.n;
        let mut k = 0;
        for i in 0..n {
            if shared.stamp[self.pos[i] as usize] != id {
                shared.missing[k] = i as u32;
                lanes.a[k] = self.lre[i] * s;
                lanes.b[k] = self.lim[i] * s;
                k += 1;
            }
        }
        if k > 0 {
            lanes.eval(k);
            for (q, &i) in shared.missing[..k].iter().enumerate() {
                let p = self.pos[i as usize] as usize;
                shared.stamp[p] = id;
                (shared.er[p], shared.sn[p], shared.cs[p]) =
                    (lanes.er[q], lanes.sn[q], lanes.cs[q]);
            }
        }
        for i in 0..n {
            let p = self.pos[i] as usize;
            (lanes.er[i], lanes.sn[i], lanes.cs[i]) = (shared.er[p], shared.sn[p], shared.cs[p]);
        }
    }

    /// The probe's terms from the lanes' transcendentals (lanes `0..n`, as
    /// [`ActiveTerms::arguments`] set them), added to the running sums `acc` in the terms'
    /// order; a term below the drop level ([`DROP`]) is moved to the dropped bounds and removed.
    /// Successive calls within a piece must have non-decreasing `s`. Afterwards lanes `0..n`
    /// of `px`, `pv`, `pm`, `pc` hold the split bound's running sums of the kept terms (their
    /// chains run beside the sums', so the split bound does not wait for them).
    #[inline]
    pub(crate) fn accumulate(&mut self, lanes: &Lanes, acc: Sums) -> Sums {
        products_dispatch(self, Some(lanes), self.n.div_ceil(L) * L);
        self.fold(acc)
    }

    /// [`ActiveTerms::accumulate`] at a piece's first probe, `s = 0`, without the lanes: each
    /// term's transcendentals are those of the argument `lambda * 0`, `er = 1 + Re(lambda) 0`,
    /// `sn = Im(lambda) 0`, `cs = 1 + Im(lambda) 0` ([`Lanes::eval_zero`]'s values), formed
    /// beside the products (`kernels::products_body` without lanes), so the sums are those of
    /// [`ActiveTerms::arguments`], [`Lanes::eval_zero`] and `accumulate` bit for bit
    /// (`tests::the_first_probe_without_lanes_is_the_lanes_probe`).
    #[inline]
    pub(crate) fn accumulate_at_zero(&mut self, acc: Sums) -> Sums {
        products_dispatch(self, None, self.n.div_ceil(L) * L);
        self.fold(acc)
    }

    /// The probe's products (`x`, `v`, `m`, `c`, `d`, lanes `0..n`) added to the running sums
    /// `acc` in the terms' order, the drops and the split bound's running sums
    /// ([`ActiveTerms::accumulate`]).
    #[inline(always)]
    fn fold(&mut self, mut acc: Sums) -> Sums {
        let na = self.n;
        // The fields as separate slices of `na` lanes (no bounds checks, and the pointers stay
        // in registers: the stores into `px..pc` cannot alias them).
        let ActiveTerms {
            pos,
            lre,
            lim,
            wre,
            wim,
            wmag,
            l2,
            x,
            v,
            m,
            c,
            d,
            px,
            pv,
            pm,
            pc,
            dropped_x,
            dropped_curv,
            drops,
            ..
        } = self;
        let (x, v, m, c, d) = (&x[..na], &v[..na], &m[..na], &c[..na], &d[..na]);
        let (px, pv, pm, pc) = (&mut px[..na], &mut pv[..na], &mut pm[..na], &mut pc[..na]);
        // `j` walks the lanes (the active terms at entry), `i` the terms still active.
        let mut i = 0;
        let (mut sx, mut sv, mut sm, mut sc) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..na {
            if d[j] < DROP * acc.scale.max(1.0) {
                *dropped_x += m[j];
                *dropped_curv += c[j];
                acc.curv += c[j];
                acc.scale += m[j];
                drops[j - i] = j as u32;
                continue;
            }
            acc.x += x[j];
            acc.v += v[j];
            acc.curv += c[j];
            acc.scale += m[j];
            sx += x[j];
            sv += v[j];
            sm += m[j];
            sc += c[j];
            (px[i], pv[i], pm[i], pc[i]) = (sx, sv, sm, sc);
            i += 1;
        }
        // The drops' compaction, which keeps the order: each run of kept lanes after a drop
        // moves down by the drops before it, one block move per coefficient array (moving lane
        // by lane inside the loop above cost most of a probe after an early drop: the fastest
        // terms come first, so every later lane moved).
        let nd = na - i;
        for q in 0..nd {
            let from = drops[q] as usize + 1;
            let to = if q + 1 < nd {
                drops[q + 1] as usize
            } else {
                na
            };
            if from < to {
                let dst = from - (q + 1);
                pos.copy_within(from..to, dst);
                for a in [
                    &mut *lre, &mut *lim, &mut *wre, &mut *wim, &mut *wmag, &mut *l2,
                ] {
                    a.copy_within(from..to, dst);
                }
            }
        }
        self.n = i;
        acc
    }
}

/// The safe step of the split bound for the switch function `g = sigma x_c + const`
/// (`d = g'`, `curv` the bound on `|x_c''|` over all terms, `margin` the root tolerance): the
/// largest of [`safe_step`] over the cuts `k = 0..=n` of the active terms (fastest first), where
/// the `k` fastest terms are bounded by their amplitude and the others by their curvature:
/// `g_k = g - sigma sum_{j<k} Re t_j - sum_{j<k} |t_j| - margin`, `d_k = d - sigma sum_{j<k}
/// Re(lambda_j t_j)`, `M_k = curv - sum_{j<k} |t_j| |lambda_j|^2` (the proof: module docs of
/// [`super::exact`]). Cut 0 is the global bound. The running sums are those of the last
/// [`ActiveTerms::accumulate`] (`px`, `pv`, `pm`, `pc`, lanes `0..n`).
pub(crate) fn split_safe_step(
    g: f64,
    d: f64,
    sigma: f64,
    curv: f64,
    margin: f64,
    t: &ActiveTerms,
) -> f64 {
    let n = t.n;
    let (px, pv, pm, pc) = (&t.px[..n], &t.pv[..n], &t.pm[..n], &t.pc[..n]);
    let mut best = safe_step(g, d, curv);
    for j in 0..n {
        // The amplitude sum is rounded up by a relative 4 eps so that the bound stays a bound
        // after rounding; `margin` (the root tolerance) covers the rounding of `g` itself.
        let gk = g - sigma * px[j] - pm[j] * (1.0 + 4.0 * f64::EPSILON) - margin;
        if gk <= 0.0 {
            continue;
        }
        // The slow curvature: the total minus the fast terms', padded by 8 eps of the total so
        // that the rounding of the difference cannot make it smaller than the true sum.
        let mk = (curv - pc[j]).max(0.0) + 8.0 * f64::EPSILON * curv;
        best = best.max(safe_step(gk, d - sigma * pv[j], mk));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::kernels::weights_baseline;
    use super::*;
    use nalgebra::Complex;

    type C64 = Complex<f64>;

    /// The scalar loop the kernel replaced (the probe's term loop before the lane
    /// kernels), as the oracle of its bits: the sums, and the kept terms' values in order.
    #[allow(clippy::too_many_arguments)]
    fn scalar(
        order: &[usize],
        lambda: &[C64],
        l2: &[f64],
        w: &[C64],
        wmag: &[f64],
        lanes: &Lanes,
        mut acc: Sums,
    ) -> (Sums, [Vec<f64>; 4], Vec<usize>) {
        let (er, sn, cs) = (&lanes.er, &lanes.sn, &lanes.cs);
        let mut kept = Vec::new();
        let mut vals: [Vec<f64>; 4] = Default::default();
        for (j, &k) in order.iter().enumerate() {
            let m = wmag[k] * er[j];
            if m * (1.0 + l2[k]) < DROP * acc.scale.max(1.0) {
                acc.curv += m * l2[k];
                acc.scale += m;
                continue;
            }
            let t = w[k] * C64::new(er[j] * cs[j], er[j] * sn[j]);
            let tv = (lambda[k] * t).re;
            acc.x += t.re;
            acc.v += tv;
            acc.curv += m * l2[k];
            acc.scale += m;
            for (v, a) in vals.iter_mut().zip([t.re, tv, m, m * l2[k]]) {
                v.push(a);
            }
            kept.push(k);
        }
        (acc, vals, kept)
    }

    /// The split bound as it was written before its running sums moved into the probe's pass:
    /// the oracle of [`split_safe_step`]'s bits.
    #[allow(clippy::too_many_arguments)]
    fn split_scalar(
        g: f64,
        d: f64,
        sigma: f64,
        curv: f64,
        margin: f64,
        vals: &[Vec<f64>; 4],
    ) -> f64 {
        let [tx, tv, tm, tc] = vals;
        let mut best = safe_step(g, d, curv);
        let (mut sx, mut sv, mut sa, mut sc) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..tx.len() {
            sx += tx[j];
            sv += tv[j];
            sa += tm[j];
            sc += tc[j];
            let gk = g - sigma * sx - sa * (1.0 + 4.0 * f64::EPSILON) - margin;
            if gk <= 0.0 {
                continue;
            }
            let mk = (curv - sc).max(0.0) + 8.0 * f64::EPSILON * curv;
            best = best.max(safe_step(gk, d - sigma * sv, mk));
        }
        best
    }

    /// The fastest-first order of `lambda` (by `|lambda|^2` descending, as the tables sort it)
    /// and `Re lambda`, `Im lambda`, `|lambda|^2` in it (what `Eigen` holds for
    /// [`ActiveTerms::start`]).
    fn fast_first(lambda: &[C64]) -> (Vec<usize>, [Vec<f64>; 3]) {
        let l2: Vec<f64> = lambda.iter().map(|l| l.norm_sqr()).collect();
        let mut order: Vec<usize> = (0..lambda.len()).collect();
        order.sort_by(|&a, &b| l2[b].total_cmp(&l2[a]));
        let in_order = |f: &dyn Fn(usize) -> f64| order.iter().map(|&k| f(k)).collect::<Vec<_>>();
        let cols = [
            in_order(&|k| lambda[k].re),
            in_order(&|k| lambda[k].im),
            in_order(&|k| l2[k]),
        ];
        (order, cols)
    }

    /// A site's row, the modal coordinates and the weights in index order (as the tables hold
    /// them) gathered in `order` by parts and padded to whole blocks, as the integrator gathers
    /// them for [`ActiveTerms::start`].
    fn gathered(order: &[usize], row: &[C64], z: &[C64], weight: &[f64]) -> [Vec<f64>; 5] {
        let full = order.len().div_ceil(L) * L;
        let part = |f: &dyn Fn(usize) -> f64| {
            let mut v: Vec<f64> = order.iter().map(|&k| f(k)).collect();
            v.resize(full, 0.0);
            v
        };
        [
            part(&|k| row[k].re),
            part(&|k| row[k].im),
            part(&|k| z[k].re),
            part(&|k| z[k].im),
            part(&|k| weight[k]),
        ]
    }

    /// [`ActiveTerms::start`] from the index-order inputs of [`gathered`].
    fn start_in_order(
        t: &mut ActiveTerms,
        order: &[usize],
        cols: (&[f64], &[f64], &[f64]),
        row: &[C64],
        z: &[C64],
        weight: &[f64],
    ) {
        let [rr, ri, zr, zi, wt] = gathered(order, row, z, weight);
        t.start(cols, [&rr, &ri], [&zr, &zi], &wt);
    }

    /// The piece's weights from the lanes (either build) are the scalar
    /// `row[k] * z[k] * weight[k]` and `|w|` of `num_complex`, bit for bit, in the fastest-first
    /// order: random rows and coordinates over 40 decades, exact zeros and weights 1 and 2.
    #[test]
    fn the_weights_in_lanes_are_the_scalar_products() {
        let mut seed = 5;
        for case in 0..2000 {
            let r = 1 + case % 17;
            let mut draw = |zero: bool| {
                let mag = if zero {
                    0.0
                } else {
                    10f64.powf(20.0 - 40.0 * lcg(&mut seed))
                };
                C64::new(mag * (lcg(&mut seed) - 0.5), mag * (lcg(&mut seed) - 0.5))
            };
            let row: Vec<C64> = (0..r).map(|k| draw(k % 6 == 5)).collect();
            let z: Vec<C64> = (0..r).map(|k| draw(k % 7 == 4)).collect();
            let weight: Vec<f64> = (0..r).map(|k| [1.0, 2.0][(k * 3 + case) % 2]).collect();
            let lambda: Vec<C64> = (0..r)
                .map(|k| C64::new(-(k as f64), 3.0 * k as f64))
                .collect();
            let (order, [lre, lim, lo2]) = fast_first(&lambda);
            let mut t = ActiveTerms::new(r);
            start_in_order(&mut t, &order, (&lre, &lim, &lo2), &row, &z, &weight);
            // The baseline build from weights cleared, so that it must form every one.
            let mut base = t.clone();
            for v in [&mut base.wre, &mut base.wim, &mut base.wmag] {
                v.fill(f64::NAN);
            }
            let full = r.div_ceil(L) * L;
            let [rr, ri, zr, zi, wt] = gathered(&order, &row, &z, &weight);
            weights_baseline(&mut base, [&rr, &ri], [&zr, &zi], &wt, full);
            for (i, &k) in order.iter().enumerate() {
                let w = row[k] * z[k] * weight[k];
                let want = [w.re, w.im, w.norm_sqr().sqrt()].map(f64::to_bits);
                for u in [&t, &base] {
                    let got = [u.wre[i], u.wim[i], u.wmag[i]].map(f64::to_bits);
                    assert_eq!(got, want, "case {case} term {i}");
                }
            }
            for u in [&t, &base] {
                assert!(u.wre[r..full]
                    .iter()
                    .chain(&u.wmag[r..full])
                    .all(|&x| x == 0.0));
            }
        }
    }

    /// A small deterministic generator (no dependency for a test's arguments).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The piece's first probe without lanes (`accumulate_at_zero`) against the lanes' probe at
    /// `s = 0` (`arguments`, `Lanes::eval_probe`, `accumulate`), bit for bit: the sums, the
    /// drops, the split bound's running sums and the compaction, on random pieces with real
    /// eigenvalues (`Im` of either zero sign), zero weights and amplitudes over 30 decades.
    #[test]
    fn the_first_probe_without_lanes_is_the_lanes_probe() {
        let mut seed = 11;
        let mut dropped = 0;
        for case in 0..3000 {
            let r = 1 + case % 13;
            // Real eigenvalues (`Im = +-0`) and a zero weight among them, as the tables have.
            let lambda: Vec<C64> = (0..r)
                .map(|k| match k % 5 {
                    0 => C64::new(-lcg(&mut seed) * 2e7, 0.0),
                    1 => C64::new(-lcg(&mut seed) * 50.0, -0.0),
                    _ => C64::new(-lcg(&mut seed) * 50.0, (lcg(&mut seed) - 0.5) * 800.0),
                })
                .collect();
            let w: Vec<C64> = (0..r)
                .map(|k| {
                    let mag = if k % 7 == 3 {
                        0.0
                    } else {
                        10f64.powf(-30.0 * lcg(&mut seed))
                    };
                    C64::new(mag * (lcg(&mut seed) - 0.5), mag * (lcg(&mut seed) - 0.5))
                })
                .collect();
            let (order, [lre, lim, lo2]) = fast_first(&lambda);
            let ones = vec![C64::new(1.0, 0.0); r];
            let mut lanes_probe = ActiveTerms::new(r);
            start_in_order(
                &mut lanes_probe,
                &order,
                (&lre, &lim, &lo2),
                &w,
                &ones,
                &vec![1.0; r],
            );
            let mut fused = lanes_probe.clone();
            let acc0 = Sums {
                x: 0.3 * lcg(&mut seed),
                v: -0.1,
                curv: 2.0,
                scale: 10f64.powf(-8.0 * lcg(&mut seed)),
            };
            let mut lanes = Lanes::new(r + 1);
            lanes_probe.arguments(0.0, &mut lanes);
            lanes.eval_probe(lanes_probe.n, 0.0, None);
            let want = lanes_probe.accumulate(&lanes, acc0);
            let got = fused.accumulate_at_zero(acc0);
            let bits = |a: Sums| [a.x, a.v, a.curv, a.scale].map(f64::to_bits);
            assert_eq!(bits(got), bits(want), "case {case}");
            let n = lanes_probe.n;
            assert_eq!(fused.n, n, "case {case}");
            dropped += r - n;
            let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (g, w) in [
                (&fused.px, &lanes_probe.px),
                (&fused.pv, &lanes_probe.pv),
                (&fused.pm, &lanes_probe.pm),
                (&fused.pc, &lanes_probe.pc),
                (&fused.wre, &lanes_probe.wre),
            ] {
                assert_eq!(b(&g[..n]), b(&w[..n]), "case {case}");
            }
            assert_eq!(fused.pos[..n], lanes_probe.pos[..n], "case {case}");
            assert_eq!(
                (fused.dropped_x.to_bits(), fused.dropped_curv.to_bits()),
                (
                    lanes_probe.dropped_x.to_bits(),
                    lanes_probe.dropped_curv.to_bits()
                )
            );
        }
        assert!(dropped > 100, "the drops at s = 0 are exercised: {dropped}");
    }

    /// Random pieces (1 to 13 terms, amplitudes over 30 decades so that terms drop, probes at
    /// increasing `s` from 0), each probe against the scalar loop and each split bound against
    /// the scalar split, bit for bit.
    #[test]
    fn kernel_and_split_match_the_scalar_loops() {
        let mut seed = 7;
        let mut dropped = 0;
        for case in 0..3000 {
            let r = 1 + case % 13;
            let lambda: Vec<C64> = (0..r)
                .map(|_| C64::new(-lcg(&mut seed) * 50.0, lcg(&mut seed) * 400.0))
                .collect();
            let l2: Vec<f64> = lambda.iter().map(|l| l.norm_sqr()).collect();
            let w: Vec<C64> = (0..r)
                .map(|_| {
                    let mag = 10f64.powf(-30.0 * lcg(&mut seed));
                    C64::new(mag * (lcg(&mut seed) - 0.5), mag * (lcg(&mut seed) - 0.5))
                })
                .collect();
            let wmag: Vec<f64> = w.iter().map(|w| w.norm_sqr().sqrt()).collect();
            let (order, [lre, lim, lo2]) = fast_first(&lambda);
            let mut terms = ActiveTerms::new(r);
            // w_k = w_k * 1 * 1: the same bits.
            let ones = vec![C64::new(1.0, 0.0); r];
            start_in_order(
                &mut terms,
                &order,
                (&lre, &lim, &lo2),
                &w,
                &ones,
                &vec![1.0; r],
            );
            let mut lanes = Lanes::new(r + 1);
            let mut active = order.clone();
            let mut s = 0.0;
            for step in 0..5 {
                let acc0 = Sums {
                    x: 0.3 + 0.01 * step as f64,
                    v: -0.1,
                    curv: 2.0,
                    scale: 1.0,
                };
                terms.arguments(s, &mut lanes);
                lanes.eval_probe(terms.n, s, None);
                let (want, vals, kept) = scalar(&active, &lambda, &l2, &w, &wmag, &lanes, acc0);
                let got = terms.accumulate(&lanes, acc0);
                let bits = |a: Sums| [a.x, a.v, a.curv, a.scale].map(f64::to_bits);
                assert_eq!(bits(got), bits(want), "case {case} step {step}");
                assert_eq!(terms.n, kept.len(), "case {case} step {step}");
                dropped += active.len() - kept.len();
                for sigma in [1.0, -1.0] {
                    let (g, d) = (lcg(&mut seed), lcg(&mut seed) - 0.5);
                    // The probe's curvature bound, and 0 (every cut's M_k = 0, the
                    // `safe_step` branch for m <= 0).
                    for curv in [want.curv, 0.0] {
                        let margin = 1e-15;
                        assert_eq!(
                            split_safe_step(g, d, sigma, curv, margin, &terms).to_bits(),
                            split_scalar(g, d, sigma, curv, margin, &vals).to_bits(),
                            "case {case} step {step} sigma {sigma} curv {curv}"
                        );
                    }
                }
                active = kept;
                s += 0.05 * lcg(&mut seed);
            }
        }
        // The drop path is exercised (and compacts the lanes in order).
        assert!(dropped > 100, "{dropped} terms dropped");
    }

    /// The transcendentals a site takes from its probe's earlier sites are those it computes
    /// itself, bit for bit: random pieces of 1-13 terms shared by 2-4 sites whose amplitudes span
    /// 30 decades (so each drops its own terms and the lanes' layouts part), probes at
    /// increasing `s > 0`, the first site handing its lanes over as the integrator's first site
    /// does (with the load's phase in the lane after its terms).
    #[test]
    fn shared_transcendentals_are_the_sites_own() {
        let mut seed = 11;
        let mut parted = 0;
        for case in 0..1500 {
            let r = 1 + case % 13;
            let nsites = 2 + case % 3;
            let lambda: Vec<C64> = (0..r)
                .map(|_| C64::new(-lcg(&mut seed) * 80.0, lcg(&mut seed) * 400.0))
                .collect();
            let (order, [lre, lim, lo2]) = fast_first(&lambda);
            let ones = vec![C64::new(1.0, 0.0); r];
            let mut sites: Vec<ActiveTerms> = (0..nsites)
                .map(|_| {
                    let w: Vec<C64> = (0..r)
                        .map(|_| {
                            let mag = 10f64.powf(-30.0 * lcg(&mut seed));
                            C64::new(mag * (lcg(&mut seed) - 0.5), mag * (lcg(&mut seed) - 0.5))
                        })
                        .collect();
                    let mut t = ActiveTerms::new(r);
                    start_in_order(&mut t, &order, (&lre, &lim, &lo2), &w, &ones, &vec![1.0; r]);
                    t
                })
                .collect();
            let (mut lanes, mut own) = (Lanes::new(r + 1), Lanes::new(r + 1));
            let mut shared = SharedLanes::new(r);
            let mut s = 0.0;
            for id in 1..=6u64 {
                s += 0.02 * lcg(&mut seed) + 1e-3;
                let acc0 = Sums {
                    x: 0.0,
                    v: 0.0,
                    curv: 0.0,
                    scale: 1.0,
                };
                for (j, t) in sites.iter_mut().enumerate() {
                    t.arguments(s, &mut own);
                    own.eval(t.n);
                    if j == 0 {
                        t.arguments(s, &mut lanes);
                        lanes.eval_probe(t.n, s, Some(0.7 * s));
                        t.hand_over(id, &mut shared);
                    } else {
                        t.shared_transcendentals(s, id, &mut lanes, &mut shared);
                    }
                    let bits = |l: &Lanes| {
                        (0..t.n)
                            .map(|i| [l.er[i], l.sn[i], l.cs[i]].map(f64::to_bits))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&lanes), bits(&own), "case {case} probe {id} site {j}");
                    t.accumulate(&lanes, acc0);
                }
                let n0 = sites[0].n;
                parted += usize::from(sites.iter().any(|t| t.n != n0));
            }
        }
        // The sites' layouts differ in many probes (the positions, not the lanes, are shared).
        assert!(parted > 500, "{parted} probes with parted layouts");
    }
}
