//! The lane kernels of [`super::ActiveTerms`]: a piece start's weights and a probe's
//! products, each a block of [`L`] lanes at a time as fixed-size arrays (one vector operation a
//! line), compiled twice (the x86-64 baseline and AVX2, chosen at run time) with the IEEE-754
//! operations of the scalar loops they replace, in the same order and without fused
//! multiply-adds, so both builds give those loops' bits (the tests of [`super`]).

use super::super::lanes::{Lanes, L};
use super::ActiveTerms;

/// A kernel `body` compiled twice, for the x86-64 baseline (`base`) and with AVX2 enabled
/// (`avx2`), and `dispatch`, which runs the widest build the CPU has.
macro_rules! two_builds {
    ($(#[$doc:meta])* $dispatch:ident, $base:ident, $avx2:ident => $body:ident
     ($($arg:ident: $ty:ty),*)) => {
        pub(super) fn $base($($arg: $ty),*) {
            $body($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn $avx2($($arg: $ty),*) {
            $body($($arg),*)
        }

        $(#[$doc])*
        #[inline]
        pub(super) fn $dispatch($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2, the only feature the function is compiled for.
                    return unsafe { $avx2($($arg),*) };
                }
            }
            $base($($arg),*)
        }
    };
}

/// Lanes `0..full` of a piece's weights: `w = (row z) weight` as `num_complex` forms the two
/// products (`(a + ib)(c + id) = (ac - bd) + i(ad + bc)`, then both parts times the real
/// weight), and `|w| = sqrt(Re w^2 + Im w^2)`, not `hypot` (5.7 % of a chaotic run, measured):
/// the 1-2 ulps it may differ by are inside the padding of the bounds. The square root is
/// correctly rounded in either build, so every lane has the scalar loop's bits.
#[inline(always)]
fn weights_body(
    t: &mut ActiveTerms,
    [rre, rim]: [&[f64]; 2],
    [zre, zim]: [&[f64]; 2],
    weight: &[f64],
    full: usize,
) {
    for i in (0..full).step_by(L) {
        let blk = |v: &[f64]| -> [f64; L] {
            let v = &v[i..i + L];
            std::array::from_fn(|j| v[j])
        };
        let (a, b, c, d, wt) = (blk(rre), blk(rim), blk(zre), blk(zim), blk(weight));
        let (mut wr, mut wi, mut wm) = ([0.0; L], [0.0; L], [0.0; L]);
        for j in 0..L {
            wr[j] = (a[j] * c[j] - b[j] * d[j]) * wt[j];
            wi[j] = (a[j] * d[j] + b[j] * c[j]) * wt[j];
            wm[j] = (wr[j] * wr[j] + wi[j] * wi[j]).sqrt();
        }
        t.wre[i..i + L].copy_from_slice(&wr);
        t.wim[i..i + L].copy_from_slice(&wi);
        t.wmag[i..i + L].copy_from_slice(&wm);
    }
}

two_builds!(
    /// [`weights_body`] by the widest build the CPU runs.
    weights_dispatch, weights_baseline, weights_avx2 => weights_body
    (t: &mut ActiveTerms, row: [&[f64]; 2], z: [&[f64]; 2], w: &[f64], full: usize)
);

/// Lanes `0..full` of the probe's products. Per lane, the operations of the scalar loop this
/// replaces: `t = w * Complex(er cs, er sn)` (`num_complex`'s product), `Re t`,
/// `Re(lambda t) = lre Re t - lim Im t`, `m = |w| er`, `m |lambda|^2`, `m (1 + |lambda|^2)`.
#[inline(always)]
fn products_body(t: &mut ActiveTerms, lanes: Option<&Lanes>, full: usize) {
    // Blocks of `L` lanes as fixed-size arrays, so that each line is one vector operation (a
    // loop over `full` lanes stays scalar at these lengths: the vectorizer's minimum trip count
    // is above 12).
    for i in (0..full).step_by(L) {
        let blk = |v: &[f64]| -> [f64; L] {
            let v = &v[i..i + L];
            std::array::from_fn(|j| v[j])
        };
        let (lre, lim, wre, wim) = (blk(&t.lre), blk(&t.lim), blk(&t.wre), blk(&t.wim));
        let (er, sn, cs) = match lanes {
            Some(l) => (blk(&l.er), blk(&l.sn), blk(&l.cs)),
            // At `s = 0` the transcendentals of `lambda * 0` as `Lanes::eval_zero` forms them.
            None => {
                let (a, b): ([f64; L], [f64; L]) = (lre.map(|x| x * 0.0), lim.map(|x| x * 0.0));
                (a.map(|x| 1.0 + x), b, b.map(|x| 1.0 + x))
            }
        };
        let (wmag, l2) = (blk(&t.wmag), blk(&t.l2));
        let (mut x, mut v, mut m, mut c, mut d) =
            ([0.0; L], [0.0; L], [0.0; L], [0.0; L], [0.0; L]);
        for j in 0..L {
            let e = er[j];
            let (ecs, esn) = (e * cs[j], e * sn[j]);
            let tre = wre[j] * ecs - wim[j] * esn;
            let tim = wre[j] * esn + wim[j] * ecs;
            x[j] = tre;
            v[j] = lre[j] * tre - lim[j] * tim;
            let mj = wmag[j] * e;
            m[j] = mj;
            c[j] = mj * l2[j];
            d[j] = mj * (1.0 + l2[j]);
        }
        t.x[i..i + L].copy_from_slice(&x);
        t.v[i..i + L].copy_from_slice(&v);
        t.m[i..i + L].copy_from_slice(&m);
        t.c[i..i + L].copy_from_slice(&c);
        t.d[i..i + L].copy_from_slice(&d);
    }
}

two_builds!(
    /// [`products_body`] by the widest build the CPU runs.
    products_dispatch, products_baseline, products_avx2 => products_body
    (t: &mut ActiveTerms, lanes: Option<&Lanes>, full: usize)
);
