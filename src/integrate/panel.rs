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

/// A complex matrix of `cols` columns of length `len` by groups of [`G`] columns: group `b`,
/// chunk `q` (rows `4q..4q+4`) holds the real parts of its 4 columns' rows (column-major within
/// the chunk), then their imaginary parts. The last `cols % 4` columns are stored one by one,
/// each by chunks of `[re of 4 rows, im of 4 rows]`. Rows are padded with zeros to a multiple
/// of 4.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Panel {
    data: Vec<f64>,
    cols: usize,
    len: usize,
}

impl Panel {
    /// The panel of entries `f(col, row)`.
    pub(crate) fn from_fn(cols: usize, len: usize, f: impl Fn(usize, usize) -> C64) -> Panel {
        let len4 = len.div_ceil(G) * G;
        let mut p = Panel {
            data: vec![0.0; 2 * cols * len4],
            cols,
            len,
        };
        for c in 0..cols {
            for i in 0..len {
                let (re, im) = p.index(c, i);
                let z = f(c, i);
                (p.data[re], p.data[im]) = (z.re, z.im);
            }
        }
        p
    }

    /// The positions of entry `(col, row)`'s real and imaginary parts.
    #[inline]
    fn index(&self, col: usize, row: usize) -> (usize, usize) {
        let len4 = self.len.div_ceil(G) * G;
        let full = self.cols / G * G;
        let (q, j) = (row / G, row % G);
        if col < full {
            let re = (col / G) * len4 * 2 * G + q * 2 * G * G + (col % G) * G + j;
            (re, re + G * G)
        } else {
            let re = full * len4 * 2 + (col - full) * len4 * 2 + q * 2 * G + j;
            (re, re + G)
        }
    }

    /// Entry `(col, row)`.
    #[inline]
    pub(crate) fn get(&self, col: usize, row: usize) -> C64 {
        let (re, im) = self.index(col, row);
        C64::new(self.data[re], self.data[im])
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
}

/// `[f64; G]` from `v[at..at + G]`.
#[inline(always)]
fn lanes(v: &[f64], at: usize) -> [f64; G] {
    std::array::from_fn(|j| v[at + j])
}

/// The chunk of `2 G^2` numbers at `at`.
#[inline(always)]
fn chunk(v: &[f64], at: usize) -> &[f64; 2 * G * G] {
    v[at..at + 2 * G * G].try_into().expect("a whole chunk")
}

#[inline(always)]
fn modal_sum_body(v: &Panel, tr: &[f64], ti: &[f64], out: &mut [f64]) {
    let n2 = out.len();
    let len4 = v.len.div_ceil(G) * G;
    let full = v.cols / G * G;
    for b in 0..full / G {
        let k = b * G;
        let t: [f64; G] = lanes(tr, k);
        let u: [f64; G] = lanes(ti, k);
        let base = b * len4 * 2 * G;
        for q in 0..len4 / G {
            let ch = base + q * 2 * G * G;
            let p: &[f64; 2 * G * G] = chunk(&v.data, ch);
            let i0 = q * G;
            if i0 + G <= n2 {
                let o: &mut [f64; G] = (&mut out[i0..i0 + G]).try_into().expect("a chunk");
                for j in 0..G {
                    let mut x = o[j];
                    x += p[j] * t[0] - p[G * G + j] * u[0];
                    x += p[G + j] * t[1] - p[G * G + G + j] * u[1];
                    x += p[2 * G + j] * t[2] - p[G * G + 2 * G + j] * u[2];
                    x += p[3 * G + j] * t[3] - p[G * G + 3 * G + j] * u[3];
                    o[j] = x;
                }
            } else {
                for j in 0..n2 - i0 {
                    let mut o = out[i0 + j];
                    for l in 0..G {
                        o += p[l * G + j] * t[l] - p[G * G + l * G + j] * u[l];
                    }
                    out[i0 + j] = o;
                }
            }
        }
    }
    for k in full..v.cols {
        let base = full * len4 * 2 + (k - full) * len4 * 2;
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
    for blk in 0..full / G {
        let i = blk * G;
        let b: [f64; G] = lanes(bv, i);
        let base = blk * len4 * 2 * G;
        for q in 0..len4 / G {
            let ch = base + q * 2 * G * G;
            let p: &[f64; 2 * G * G] = chunk(&vt.data, ch);
            let k0 = q * G;
            if k0 + G <= r {
                let a: &mut [f64; G] = (&mut zr[k0..k0 + G]).try_into().expect("a chunk");
                let c: &mut [f64; G] = (&mut zi[k0..k0 + G]).try_into().expect("a chunk");
                for j in 0..G {
                    let mut x = a[j];
                    x += p[j] * b[0];
                    x += p[G + j] * b[1];
                    x += p[2 * G + j] * b[2];
                    x += p[3 * G + j] * b[3];
                    a[j] = x;
                    let mut y = c[j];
                    y += p[G * G + j] * b[0];
                    y += p[G * G + G + j] * b[1];
                    y += p[G * G + 2 * G + j] * b[2];
                    y += p[G * G + 3 * G + j] * b[3];
                    c[j] = y;
                }
            } else {
                for j in 0..r - k0 {
                    let (mut a, mut c) = (zr[k0 + j], zi[k0 + j]);
                    for l in 0..G {
                        a += p[l * G + j] * b[l];
                    }
                    for l in 0..G {
                        c += p[G * G + l * G + j] * b[l];
                    }
                    (zr[k0 + j], zi[k0 + j]) = (a, c);
                }
            }
        }
    }
    for (i, &bi) in bv.iter().enumerate().take(vt.cols).skip(full) {
        let base = full * len4 * 2 + (i - full) * len4 * 2;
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

    /// Both products give, bit for bit, the scalar loops they replace (the sums in order, the
    /// complex products as `num_complex` forms them), on both builds, for column counts and
    /// lengths with and without a partial group or chunk.
    #[test]
    fn the_panel_products_are_the_scalar_loops() {
        for (cols, len) in [
            (1, 1),
            (3, 5),
            (4, 4),
            (9, 18),
            (10, 20),
            (17, 34),
            (66, 132),
        ] {
            // modal_sum: V is len x cols (rows i, terms k).
            let v = Panel::from_fn(cols, len, |k, i| value(k, i, 1));
            let tr: Vec<f64> = (0..cols).map(|k| value(k, 999, 2).re).collect();
            let ti: Vec<f64> = (0..cols).map(|k| value(k, 999, 3).re).collect();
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
