//! The two `O(n r)` products of a piece's ends, `z = V^-1 (y - y_p)` at its start
//! ([`modal_start`]) and the state `sum_k Re(V[., k] t_k)` at its end ([`modal_sum`]), and the
//! layout they read `V` and `V^-1` in ([`Panel`]).
//!
//! # One stream per pass
//! Each product runs in passes of 4 columns (4 terms of `V`, 4 state rows of `V^-1`), the
//! partial sums in registers. Stored as separate real and imaginary column-major arrays, a
//! pass read 8 streams at once; a many-site rod's pieces are in different states among
//! hundreds, whose tables cannot stay in cache, and there those reads cost 3.3x what they cost
//! from cache (a `modal_sum` call at `2n = 324`: 52 us against 15.7 us, perf,
//! docs/performance.md "A full-length rod"). A [`Panel`] stores each group of 4 columns as
//! chunks of 4 rows, `[re of the 4 columns' rows, im of the 4 columns' rows]` (32 numbers), one
//! after the other, so a pass reads one contiguous stream, and a chunk is 8 vectors of 4 lanes.
//!
//! # Real chunks, and terms that have decayed to zero
//! With Rayleigh damping a large model's fast modes are overdamped: their eigenvalues and
//! eigenvectors are real (of the 80-element rod's 302 representatives, 280). A chunk whose
//! imaginary parts are all `+0.0` is stored by its real parts alone (a *real chunk*, [`Panel`]),
//! so the tables hold ~54 % of the numbers and a piece's products read that much less; and
//! their fastest terms, `e^{lambda s}` with `lambda` down to `-2e7`, are exactly zero at a
//! piece's end (124 of the 302 at `s = 0.03`, in groups: the decomposition orders them fastest
//! first), so [`modal_sum`] skips a group of four terms that are all zero. Neither changes a
//! sum but for the sign of an exact zero: a real chunk's products skip `(+0) u`, a zero term
//! adds `+-0`, and `x - (+-0) = x`, `x + (+-0) = x` for every `x` but `-0.0` (which a state
//! component, a sum of the particular solution and the terms, is not in practice; the
//! regression commands are byte-identical).
//!
//! # The same bits
//! The layout changes where the numbers are, not the arithmetic: every sum runs in the order of
//! the scalar loops these replace (`((out + Re(V[i,0] t_0)) + Re(V[i,1] t_1)) + ...` in the
//! order of `k`; `z_k` summed over `i` in index order), each product formed as before (no fused
//! multiply-add, no reassociation), on both builds (the x86-64 baseline and AVX2, chosen at run
//! time). `tests::the_panel_products_are_the_scalar_loops` checks the bits.

use nalgebra::Complex;

type C64 = Complex<f64>;

/// Columns per group and rows per chunk.
const G: usize = 4;

/// The imaginary parts of a chunk held by its real parts alone (all `+0.0`).
const ZERO_CHUNK: [f64; G * G] = [0.0; G * G];

/// A complex matrix of `cols` columns of length `len` by groups of [`G`] columns: group `b`,
/// chunk `q` (rows `4q..4q+4`) holds the real parts of its 4 columns' rows (column-major within
/// the chunk), then their imaginary parts, unless these are all `+0.0`: then the chunk is its
/// real parts alone (a *real chunk*). The last `cols % 4` columns are stored one by one, each by
/// chunks of `[re of 4 rows, im of 4 rows]`. Rows are padded with zeros to a multiple of 4.
///
/// Real chunks are most of a large model's tables: with Rayleigh damping the fast modes are
/// overdamped, their eigenvalues and eigenvectors real (of the 80-element rod's 302
/// representatives 280 are real, 69 of its 75 groups of columns all real), so `V` and `V^-1`
/// hold ~54 % of the numbers and a piece's two products read that much less from memory. The
/// products take a real chunk's imaginary parts as `+0.0` ([`ZERO_CHUNK`]) in the same
/// arithmetic, so every sum keeps its bits.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Panel {
    data: Vec<f64>,
    cols: usize,
    len: usize,
    /// Per chunk of the full groups (group-major: chunk `q` of group `b` is entry `b nq + q`,
    /// `nq = len4 / 4`): where it starts in `data`, and whether it is a real chunk.
    at: Vec<usize>,
    real: Vec<bool>,
    /// Where the columns stored one by one start.
    tail: usize,
}

impl Panel {
    /// The panel of entries `f(col, row)`.
    pub(crate) fn from_fn(cols: usize, len: usize, f: impl Fn(usize, usize) -> C64) -> Panel {
        let len4 = len.div_ceil(G) * G;
        let (nq, full) = (len4 / G, cols / G * G);
        let entry = |c: usize, i: usize| if i < len { f(c, i) } else { C64::new(0.0, 0.0) };
        let mut data = Vec::with_capacity(2 * cols * len4);
        let (mut at, mut real) = (Vec::with_capacity(full / G * nq), Vec::new());
        for b in 0..full / G {
            for q in 0..nq {
                let z: [C64; G * G] = std::array::from_fn(|e| entry(b * G + e / G, q * G + e % G));
                let is_real = z.iter().all(|z| z.im.to_bits() == 0);
                at.push(data.len());
                real.push(is_real);
                data.extend(z.iter().map(|z| z.re));
                if !is_real {
                    data.extend(z.iter().map(|z| z.im));
                }
            }
        }
        let tail = data.len();
        data.resize(tail + 2 * (cols - full) * len4, 0.0);
        let mut p = Panel {
            data,
            cols,
            len,
            at,
            real,
            tail,
        };
        for c in full..cols {
            for i in 0..len {
                let (re, im) = p.index(c, i);
                let z = f(c, i);
                p.data[re] = z.re;
                if let Some(im) = im {
                    p.data[im] = z.im;
                }
            }
        }
        p
    }

    /// The positions of entry `(col, row)`'s real and imaginary parts (`None`: a real chunk's
    /// `+0.0`).
    #[inline]
    fn index(&self, col: usize, row: usize) -> (usize, Option<usize>) {
        let len4 = self.len.div_ceil(G) * G;
        let full = self.cols / G * G;
        let (q, j) = (row / G, row % G);
        if col < full {
            let c = (col / G) * (len4 / G) + q;
            let re = self.at[c] + (col % G) * G + j;
            (re, (!self.real[c]).then_some(re + G * G))
        } else {
            let re = self.tail + (col - full) * len4 * 2 + q * 2 * G + j;
            (re, Some(re + G))
        }
    }

    /// Entry `(col, row)`.
    #[inline]
    pub(crate) fn get(&self, col: usize, row: usize) -> C64 {
        let (re, im) = self.index(col, row);
        C64::new(self.data[re], im.map_or(0.0, |im| self.data[im]))
    }

    /// `f(col, row, entry)` for every entry, in the order they are stored (one pass over the
    /// numbers, not [`Panel::get`]'s index per entry; a real chunk's imaginary parts `+0.0`).
    pub(crate) fn for_each(&self, mut f: impl FnMut(usize, usize, C64)) {
        let len4 = self.len.div_ceil(G) * G;
        let (nq, full) = (len4 / G, self.cols / G * G);
        for b in 0..full / G {
            for q in 0..nq {
                let (re, im) = self.chunk(b * nq + q);
                for e in 0..G * G {
                    let row = q * G + e % G;
                    if row < self.len {
                        f(b * G + e / G, row, C64::new(re[e], im[e]));
                    }
                }
            }
        }
        for c in full..self.cols {
            let col = &self.data[self.tail + (c - full) * len4 * 2..][..len4 * 2];
            for (q, chunk) in col.chunks_exact(2 * G).enumerate() {
                for j in 0..G {
                    if q * G + j < self.len {
                        f(c, q * G + j, C64::new(chunk[j], chunk[G + j]));
                    }
                }
            }
        }
    }

    /// The numbers held (padding included).
    pub(crate) fn len(&self) -> usize {
        self.data.len()
    }

    /// The raw numbers, for the bit-for-bit comparison of two panels.
    #[cfg(test)]
    pub(crate) fn data(&self) -> &[f64] {
        &self.data
    }

    /// Chunk `c` of the full groups: its real parts and its imaginary parts (`G^2` numbers
    /// each).
    #[inline(always)]
    fn chunk(&self, c: usize) -> (&[f64], &[f64]) {
        let at = self.at[c];
        let re = &self.data[at..at + G * G];
        let im = if self.real[c] {
            &ZERO_CHUNK[..]
        } else {
            &self.data[at + G * G..at + 2 * G * G]
        };
        (re, im)
    }
}

/// `[f64; G]` from `v[at..at + G]`.
#[inline(always)]
fn lanes(v: &[f64], at: usize) -> [f64; G] {
    std::array::from_fn(|j| v[at + j])
}

/// `x[j] += p[l G + j] s` for the `G` lanes (row `l` of a chunk's part `p`): one vector
/// operation per call, each lane's sum in the order of the calls.
#[inline(always)]
fn add_products(x: &mut [f64; G], p: &[f64], l: usize, s: f64) {
    let p: [f64; G] = lanes(p, l * G);
    for j in 0..G {
        x[j] += p[j] * s;
    }
}

/// `x[j] += p[l G + j] t - pi[l G + j] u` for the `G` lanes (the real part of `(p + i pi) (t + i
/// u)` as `num_complex` forms it, added).
#[inline(always)]
fn add_real_parts(x: &mut [f64; G], (p, pi): (&[f64], &[f64]), l: usize, (t, u): (f64, f64)) {
    let (p, pi): ([f64; G], [f64; G]) = (lanes(p, l * G), lanes(pi, l * G));
    for j in 0..G {
        x[j] += p[j] * t - pi[j] * u;
    }
}

#[inline(always)]
fn modal_sum_body(v: &Panel, tr: &[f64], ti: &[f64], out: &mut [f64]) {
    let n2 = out.len();
    let len4 = v.len.div_ceil(G) * G;
    let full = v.cols / G * G;
    let nq = len4 / G;
    for b in 0..full / G {
        let k = b * G;
        let t: [f64; G] = lanes(tr, k);
        let u: [f64; G] = lanes(ti, k);
        if t.iter().chain(&u).all(|&x| x == 0.0) {
            // Four terms decayed to exactly zero (the overdamped fast modes, `e^{lambda s}`
            // below the smallest double): each would add `+-0` (module docs).
            continue;
        }
        for q in 0..nq {
            let c = b * nq + q;
            let (p, pi) = v.chunk(c);
            let i0 = q * G;
            if let Some(o) = out[i0..n2].first_chunk_mut::<G>() {
                if v.real[c] {
                    // `x + (p t - (+0) u)` is `x + p t` but for the sign of an exact zero.
                    for (l, &tl) in t.iter().enumerate() {
                        add_products(o, p, l, tl);
                    }
                    continue;
                }
                for (l, (&tl, &ul)) in t.iter().zip(&u).enumerate() {
                    add_real_parts(o, (p, pi), l, (tl, ul));
                }
            } else {
                for j in 0..n2 - i0 {
                    let mut o = out[i0 + j];
                    for l in 0..G {
                        o += p[l * G + j] * t[l] - pi[l * G + j] * u[l];
                    }
                    out[i0 + j] = o;
                }
            }
        }
    }
    for k in full..v.cols {
        if tr[k] == 0.0 && ti[k] == 0.0 {
            continue;
        }
        let base = v.tail + (k - full) * len4 * 2;
        for (i, o) in out.iter_mut().enumerate() {
            let re = base + (i / G) * 2 * G + i % G;
            *o += v.data[re] * tr[k] - v.data[re + G] * ti[k];
        }
    }
}

fn modal_sum_baseline(v: &Panel, tr: &[f64], ti: &[f64], out: &mut [f64]) {
    modal_sum_body(v, tr, ti, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn modal_sum_avx2(v: &Panel, tr: &[f64], ti: &[f64], out: &mut [f64]) {
    modal_sum_body(v, tr, ti, out)
}

/// `out[i] += sum_k Re(V[i, k] t_k)` over the `tr.len()` columns of `v` (`V` by columns: column
/// `k` is the eigenvector of term `k`, of length `out.len()`), `k` in index order, each term
/// `Re V[i,k] t_k.re - Im V[i,k] t_k.im` (the real part of the complex product as `num_complex`
/// forms it).
pub(crate) fn modal_sum(v: &Panel, tr: &[f64], ti: &[f64], out: &mut [f64]) {
    debug_assert!(tr.len() == v.cols && ti.len() == v.cols && out.len() == v.len);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the only feature the function is compiled for.
            return unsafe { modal_sum_avx2(v, tr, ti, out) };
        }
    }
    modal_sum_baseline(v, tr, ti, out)
}

#[inline(always)]
fn modal_start_body(vt: &Panel, bv: &[f64], zr: &mut [f64], zi: &mut [f64]) {
    let r = zr.len();
    zr.fill(0.0);
    zi.fill(0.0);
    let len4 = vt.len.div_ceil(G) * G;
    let full = vt.cols / G * G;
    let nq = len4 / G;
    for blk in 0..full / G {
        let i = blk * G;
        let b: [f64; G] = lanes(bv, i);
        for q in 0..nq {
            let ci = blk * nq + q;
            let (p, pi) = vt.chunk(ci);
            let k0 = q * G;
            if let (Some(a), Some(c)) = (
                zr[k0..r].first_chunk_mut::<G>(),
                zi[k0..r].first_chunk_mut::<G>(),
            ) {
                if vt.real[ci] {
                    // `zi` stays `+0.0`: from the fill, adding `(+0) b` keeps it (for finite
                    // `b`; a non-finite `b` shows in `zr`).
                    for (l, &bl) in b.iter().enumerate() {
                        add_products(a, p, l, bl);
                    }
                    continue;
                }
                for (l, &bl) in b.iter().enumerate() {
                    add_products(a, p, l, bl);
                }
                for (l, &bl) in b.iter().enumerate() {
                    add_products(c, pi, l, bl);
                }
            } else {
                for j in 0..r - k0 {
                    let (mut a, mut c) = (zr[k0 + j], zi[k0 + j]);
                    for l in 0..G {
                        a += p[l * G + j] * b[l];
                    }
                    for l in 0..G {
                        c += pi[l * G + j] * b[l];
                    }
                    (zr[k0 + j], zi[k0 + j]) = (a, c);
                }
            }
        }
    }
    for (i, &bi) in bv.iter().enumerate().take(vt.cols).skip(full) {
        let base = vt.tail + (i - full) * len4 * 2;
        for (k, (a, c)) in zr.iter_mut().zip(zi.iter_mut()).enumerate() {
            let re = base + (k / G) * 2 * G + k % G;
            *a += vt.data[re] * bi;
            *c += vt.data[re + G] * bi;
        }
    }
}

fn modal_start_baseline(vt: &Panel, bv: &[f64], zr: &mut [f64], zi: &mut [f64]) {
    modal_start_body(vt, bv, zr, zi)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn modal_start_avx2(vt: &Panel, bv: &[f64], zr: &mut [f64], zi: &mut [f64]) {
    modal_start_body(vt, bv, zr, zi)
}

/// The modal coordinates of a piece start, `z_k = sum_i V^-1[k, i] b_i` for `k < zr.len()`, real
/// parts into `zr`, imaginary into `zi`, from `V^-1` transposed (`vt`: column `i` holds
/// `V^-1[., i]`, of length `zr.len()`); each sum runs over `i` in index order from 0, as `sum +=
/// V^-1[k, i] * b_i` in complex arithmetic with a real `b_i`.
pub(crate) fn modal_start(vt: &Panel, b: &[f64], zr: &mut [f64], zi: &mut [f64]) {
    debug_assert!(b.len() == vt.cols && zr.len() == vt.len && zi.len() == vt.len);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the only feature the function is compiled for.
            return unsafe { modal_start_avx2(vt, b, zr, zi) };
        }
    }
    modal_start_baseline(vt, b, zr, zi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic spread of values with every exponent class a table holds.
    fn value(c: usize, i: usize, salt: u64) -> C64 {
        let h = |x: u64| {
            let mut z = x.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt;
            z ^= z >> 29;
            z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
            (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let k = (c * 1009 + i) as u64;
        C64::new(h(2 * k) * 1e3f64.powf(h(7 * k)), h(2 * k + 1))
    }

    /// [`value`] with the imaginary part `+0.0` for `real(c, i)`, and `-0.0` (which a real
    /// chunk cannot hold) where `c % 7 == 5`.
    fn value_real(c: usize, i: usize, salt: u64, real: impl Fn(usize, usize) -> bool) -> C64 {
        let z = value(c, i, salt);
        match (real(c, i), c % 7 == 5) {
            (true, false) => C64::new(z.re, 0.0),
            (true, true) => C64::new(z.re, -0.0),
            _ => z,
        }
    }

    /// Both products give, bit for bit, the scalar loops they replace (the sums in order, the
    /// complex products as `num_complex` forms them), on both builds, for column counts and
    /// lengths with and without a partial group or chunk, with real chunks (imaginary parts
    /// `+0.0`, held by their real parts alone) among complex ones: of `V` whole groups of real
    /// columns, of `V^-1` transposed chunks of real rows, as a large model's tables have; and
    /// with terms that are exactly zero, which `modal_sum` skips.
    #[test]
    fn the_panel_products_are_the_scalar_loops() {
        let complex: fn(usize, usize) -> bool = |_, _| false;
        let real_cols: fn(usize, usize) -> bool = |c, _| c % 9 > 2;
        let real_rows: fn(usize, usize) -> bool = |_, i| i % 11 > 3;
        for (cols, len) in [
            (1, 1),
            (3, 5),
            (4, 4),
            (9, 18),
            (10, 20),
            (17, 34),
            (66, 132),
        ] {
            for (vreal, vtreal) in [(complex, complex), (real_cols, real_rows)] {
                products_match((cols, len), vreal, vtreal);
            }
        }
        // `for_each` visits every entry once, with `get`'s bits.
        for (cols, len) in [(5, 3), (8, 8), (66, 131)] {
            let v = Panel::from_fn(cols, len, |c, i| value_real(c, i, 1, |c, _| c % 3 == 0));
            let mut seen = vec![0u8; cols * len];
            v.for_each(|c, i, z| {
                seen[c * len + i] += 1;
                let g = v.get(c, i);
                assert_eq!(
                    (z.re.to_bits(), z.im.to_bits()),
                    (g.re.to_bits(), g.im.to_bits())
                );
            });
            assert!(seen.iter().all(|&n| n == 1), "{cols} x {len}");
        }
        // The real chunks are held by half the numbers.
        let all = Panel::from_fn(66, 132, |c, i| value(c, i, 1));
        let real = Panel::from_fn(66, 132, |c, i| value_real(c, i, 1, |_, _| true));
        let (full, tail) = (64 * 132, 2 * 2 * 132);
        assert_eq!(all.len(), 2 * full + tail);
        // Groups with a column `c % 7 == 5` (-0.0) stay complex: 9 of the 16 full groups.
        assert_eq!(real.len(), 7 * 4 * 132 + 9 * 2 * 4 * 132 + tail);
    }

    /// [`the_panel_products_are_the_scalar_loops`] for one shape, the entries of `V` and of
    /// `V^-1` transposed real where `vreal`, `vtreal` say.
    fn products_match(
        (cols, len): (usize, usize),
        vreal: fn(usize, usize) -> bool,
        vtreal: fn(usize, usize) -> bool,
    ) {
        let value = |c: usize, i: usize, salt: u64| {
            if salt == 1 {
                value_real(c, i, salt, vreal)
            } else if salt == 5 {
                value_real(c, i, salt, vtreal)
            } else {
                value(c, i, salt)
            }
        };
        {
            // modal_sum: V is len x cols (rows i, terms k).
            let v = Panel::from_fn(cols, len, |k, i| value(k, i, 1));
            // Terms decayed to zero (signed zeros) in every third group and the last column,
            // as a large model's fastest terms at a piece's end.
            let zero = |k: usize| (k / G) % 3 == 1 || k + 1 == cols;
            let term = |k: usize, salt: u64| match (zero(k), k % 2) {
                (true, 0) => 0.0,
                (true, _) => -0.0,
                _ => value(k, 999, salt).re,
            };
            let tr: Vec<f64> = (0..cols).map(|k| term(k, 2)).collect();
            let ti: Vec<f64> = (0..cols).map(|k| term(k, 3)).collect();
            let mut want: Vec<f64> = (0..len).map(|i| value(0, i, 4).re).collect();
            let start = want.clone();
            for (k, (t, u)) in tr.iter().zip(&ti).enumerate() {
                for (i, w) in want.iter_mut().enumerate() {
                    let z = value(k, i, 1);
                    *w += z.re * t - z.im * u;
                }
            }
            let (mut got, mut base) = (start.clone(), start.clone());
            modal_sum(&v, &tr, &ti, &mut got);
            modal_sum_baseline(&v, &tr, &ti, &mut base);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "modal_sum {cols} x {len}");
            assert_eq!(
                bits(&base),
                bits(&want),
                "modal_sum baseline {cols} x {len}"
            );
            // modal_start: V^-1 transposed, column i of length `len` (terms k).
            let vt = Panel::from_fn(cols, len, |i, k| value(i, k, 5));
            let b: Vec<f64> = (0..cols).map(|i| value(i, 7, 6).re).collect();
            let mut want = vec![C64::new(0.0, 0.0); len];
            for (i, bi) in b.iter().enumerate() {
                for (k, w) in want.iter_mut().enumerate() {
                    *w += value(i, k, 5) * bi;
                }
            }
            let (mut zr, mut zi) = (vec![0.0; len], vec![0.0; len]);
            modal_start(&vt, &b, &mut zr, &mut zi);
            let want_re: Vec<f64> = want.iter().map(|z| z.re).collect();
            let want_im: Vec<f64> = want.iter().map(|z| z.im).collect();
            assert_eq!(bits(&zr), bits(&want_re), "modal_start re {cols} x {len}");
            assert_eq!(bits(&zi), bits(&want_im), "modal_start im {cols} x {len}");
            let (mut br, mut bi) = (vec![0.0; len], vec![0.0; len]);
            modal_start_baseline(&vt, &b, &mut br, &mut bi);
            assert_eq!(bits(&br), bits(&zr), "modal_start baseline {cols} x {len}");
            assert_eq!(bits(&bi), bits(&zi), "modal_start baseline {cols} x {len}");
            for c in 0..cols {
                for i in 0..len {
                    assert_eq!(v.get(c, i), value(c, i, 1));
                }
            }
        }
    }
}
