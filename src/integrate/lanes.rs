//! `e^a` and `(sin b, cos b)` for a batch of modal terms at once: the transcendentals of the
//! exact integrator's probe.
//!
//! A probe of the switch search evaluates `t_k(s) = w_k e^{lambda_k s}` for every active modal
//! term, one `exp` and one `sincos` each (r = 10 terms at 4 elements, plus the load's phase).
//! With glibc's scalar `exp` and `sincos` those calls were 37-44 % of the run time (the profiles
//! in `docs/performance.md`). Here the same functions are evaluated four lanes at a time.
//!
//! # Why our own lanes and not `wide`
//! The algorithms are those of `wide`'s `f64x4::exp` and `f64x4::sin_cos` (Agner Fog's
//! vector class library: a three-part Cody-Waite reduction by `pi/2` with the minimax
//! polynomials of Cephes for sin and cos on `[-pi/4, pi/4]`; a two-part reduction by `ln 2` and
//! the degree-13 Taylor polynomial for exp). `wide` chooses its instruction set when the crate is
//! compiled, and this crate is compiled for the portable x86-64 baseline (SSE2), where `wide`
//! gains 1.6-1.8x over glibc; compiled for the host CPU it gains 4-5x, but such a binary does not
//! run on a CPU without AVX2, and its fused multiply-adds give other last bits than the SSE2
//! build. Written here as plain lane loops, the same code is compiled twice, for the baseline and
//! with AVX2 enabled, and chosen at run time. Measured on the development machine (12 terms, a
//! micro-benchmark, `docs/performance.md`): glibc 175-200 ns, these lanes at the baseline
//! 94-99 ns, with AVX2 65-72 ns.
//!
//! # One result on every CPU
//! Both builds perform the same IEEE-754 operations in the same order (additions,
//! multiplications, bit operations; no fused multiply-add, which Rust never forms on its own), so
//! they give the same bits; `tests::avx2_and_baseline_agree_to_the_bit` checks that over a
//! million arguments. A result therefore does not depend on the machine that computed it, which
//! the sharded sweeps and their byte-identical merges rely on.
//!
//! # Accuracy and range
//! Measured against glibc over a million arguments (`tests`): `|sin|`, `|cos|` within `1 eps`
//! absolute for `|b| <= 1e5`, `exp` within `1 eps` relative for `-700 <= a <= 0`. glibc's results are within
//! about half an ulp, so these are within about 1.5 ulps of the exact values. The switch search
//! pads its bounds by several `eps` of their sums and by the root tolerance (`16 eps` of the
//! contact-node scale, `integrate::exact`), which covers that. Below `a = -708` a lane returns
//! 0 (the exact value is below 3.3e-308; see [`EXP_LO`]). Above `a = 700` or `|b| = 1e8` (where
//! the reduction by `pi/2` stops being exact), and for non-finite arguments, a lane falls back
//! to the standard library's `exp` / `sin_cos`, identically on both builds.

// The polynomial coefficients are written as published (Cephes, via Agner Fog); clippy finds
// more digits than an f64 holds, which round to the same values.
#![allow(clippy::excessive_precision)]

/// Lanes per block.
pub(crate) const L: usize = 4;
/// `1.5 * 2^52`: for `|x| < 2^51`, `(x + MAGIC) - MAGIC` is `x` rounded to the nearest integer
/// (ties to even), and the low bits of `x + MAGIC` hold that integer in two's complement.
const MAGIC: f64 = 6_755_399_441_055_744.0;
/// Range of `a` computed in lanes (`e^-708` is the smallest normal power reached); below it a
/// lane returns 0 (the exact value is below 3.3e-308, subnormal or 0 in f64; a modal term that
/// small is far under the switch search's drop level, 1e-18 of the sum, and under its padding).
/// The standard library's `exp` takes a slow path with `errno` there, which cost 4 % of a run at
/// 32 elements, where the stiff modes decay past it within a piece.
const EXP_LO: f64 = -708.0;
const EXP_HI: f64 = 700.0;
/// Range of `|b|` computed in lanes: `y = round(|b| 2 / pi)` below `2^27`, so `y * DP1` and
/// `y * DP2` are exact (26 and 27 significant bits).
const SIN_MAX: f64 = 1e8;

#[inline(always)]
fn exp_lane(a: f64) -> f64 {
    const LN2_HI: f64 = 0.693_145_751_953_125;
    const LN2_LO: f64 = 1.428_606_820_309_417_232_12e-6;
    // Clamped so that the bit assembly of 2^r below stays in range; below the range the lane
    // returns 0, above it the standard library's value replaces it afterwards.
    let x = a.clamp(EXP_LO, EXP_HI);
    let rm = x * std::f64::consts::LOG2_E + MAGIC;
    let r = rm - MAGIC;
    let y = (x - r * LN2_HI) - r * LN2_LO;
    // e^y - 1 - y = y^2 (1/2 + y/6 + ... + y^11/13!), |y| <= ln2 / 2 (Horner).
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * y + 1.0 / 479_001_600.0;
    p = p * y + 1.0 / 39_916_800.0;
    p = p * y + 1.0 / 3_628_800.0;
    p = p * y + 1.0 / 362_880.0;
    p = p * y + 1.0 / 40_320.0;
    p = p * y + 1.0 / 5_040.0;
    p = p * y + 1.0 / 720.0;
    p = p * y + 1.0 / 120.0;
    p = p * y + 1.0 / 24.0;
    p = p * y + 1.0 / 6.0;
    p = p * y + 0.5;
    let z = (p * (y * y) + y) + 1.0;
    // 2^r: the integer r sits in the low bits of rm; r + 1023 is the biased exponent.
    let two_r = f64::from_bits(rm.to_bits().wrapping_add(1023) << 52);
    // Below the range: 0 (a bit mask, so that the lanes stay branch-free).
    let keep = u64::from(a >= EXP_LO).wrapping_neg();
    f64::from_bits((z * two_r).to_bits() & keep)
}

#[inline(always)]
fn sincos_lane(b: f64) -> (f64, f64) {
    const S0: f64 = -1.666_666_666_666_663_072_95e-1;
    const S1: f64 = 8.333_333_333_322_118_588_78e-3;
    const S2: f64 = -1.984_126_982_958_953_859_96e-4;
    const S3: f64 = 2.755_731_362_138_572_452_13e-6;
    const S4: f64 = -2.505_074_776_285_780_728_66e-8;
    const S5: f64 = 1.589_623_015_765_465_680_60e-10;
    const C0: f64 = 4.166_666_666_666_659_292_18e-2;
    const C1: f64 = -1.388_888_888_887_305_641_16e-3;
    const C2: f64 = 2.480_158_728_885_170_453_48e-5;
    const C3: f64 = -2.755_731_417_929_673_881_12e-7;
    const C4: f64 = 2.087_570_084_197_473_167_78e-9;
    const C5: f64 = -1.135_853_652_138_768_173_00e-11;
    // pi/2 in three parts, the first two with few enough bits that y * DP1, y * DP2 are exact.
    const DP1: f64 = 7.853_981_554_508_209_228_515_625e-1 * 2.0;
    const DP2: f64 = 7.946_627_356_147_928_367_14e-9 * 2.0;
    const DP3: f64 = 3.061_616_997_868_382_943_07e-17 * 2.0;
    let xa = b.abs();
    let ym = xa * std::f64::consts::FRAC_2_PI + MAGIC;
    let y = ym - MAGIC;
    let q = ym.to_bits();
    let x = ((xa - y * DP1) - y * DP2) - y * DP3;
    let x2 = x * x;
    let ps = ((((S5 * x2 + S4) * x2 + S3) * x2 + S2) * x2 + S1) * x2 + S0;
    let pc = ((((C5 * x2 + C4) * x2 + C3) * x2 + C2) * x2 + C1) * x2 + C0;
    let s = (x * x2) * ps + x;
    let c = (x2 * x2) * pc + (1.0 - x2 * 0.5);
    // Odd quadrant: sin and cos swap (a bit mask, so that the lanes stay branch-free).
    let swap = (q & 1).wrapping_neg();
    let s1 = (c.to_bits() & swap) | (s.to_bits() & !swap);
    let c1 = (s.to_bits() & swap) | (c.to_bits() & !swap);
    // Signs: sin by quadrant bit 1 and the sign of b; cos by bit 1 of q + 1.
    let sign_s = ((q << 62) ^ b.to_bits()) & (1 << 63);
    let sign_c = (q.wrapping_add(1) & 2) << 62;
    (f64::from_bits(s1 ^ sign_s), f64::from_bits(c1 ^ sign_c))
}

/// Lanes `0..a.len()` (a multiple of `L`); returns whether every argument was inside the lanes'
/// range (otherwise the caller replaces the lanes outside by the standard library's values).
///
/// Up to three blocks are evaluated as one unit ([`unit()`]), so that their polynomial chains
/// (the exp's Horner chain of 13 dependent multiply-adds is the longest) run interleaved rather
/// than one after the other; every lane still performs the same operations, so the bits are
/// those of one block at a time.
#[inline(always)]
fn blocks(a: &[f64], b: &[f64], er: &mut [f64], sn: &mut [f64], cs: &mut [f64]) -> bool {
    let mut inside = true;
    let n = a.len();
    let mut i = 0;
    while i < n {
        let w = (n - i).min(3 * L);
        let (ra, rb) = (&a[i..i + w], &b[i..i + w]);
        let (rer, rsn, rcs) = (&mut er[i..i + w], &mut sn[i..i + w], &mut cs[i..i + w]);
        inside &= match w {
            12 => unit::<12>(ra, rb, rer, rsn, rcs),
            8 => unit::<8>(ra, rb, rer, rsn, rcs),
            _ => unit::<L>(ra, rb, rer, rsn, rcs),
        };
        i += w;
    }
    inside
}

/// `W` lanes at once (`W` a multiple of `L`, the slices exactly `W` long; the caller slices
/// them so). Copied into fixed-size arrays, so that each loop is `W / L` vector operations.
#[inline(always)]
fn unit<const W: usize>(
    a: &[f64],
    b: &[f64],
    er: &mut [f64],
    sn: &mut [f64],
    cs: &mut [f64],
) -> bool {
    // Sliced to `W` first, so that the copies carry no bounds check per lane.
    let (a, b) = (&a[..W], &b[..W]);
    let a: [f64; W] = std::array::from_fn(|j| a[j]);
    let b: [f64; W] = std::array::from_fn(|j| b[j]);
    let (mut e, mut s, mut c) = ([0.0; W], [0.0; W], [0.0; W]);
    for j in 0..W {
        e[j] = exp_lane(a[j]);
    }
    for j in 0..W {
        (s[j], c[j]) = sincos_lane(b[j]);
    }
    er[..W].copy_from_slice(&e);
    sn[..W].copy_from_slice(&s);
    cs[..W].copy_from_slice(&c);
    let mut inside = true;
    for j in 0..W {
        // `&`, not `&&`: no branch per lane; NaN compares false and so counts as outside.
        inside &= (a[j] <= EXP_HI) & (b[j].abs() <= SIN_MAX);
    }
    inside
}

fn blocks_baseline(a: &[f64], b: &[f64], er: &mut [f64], sn: &mut [f64], cs: &mut [f64]) -> bool {
    blocks(a, b, er, sn, cs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn blocks_avx2(
    a: &[f64],
    b: &[f64],
    er: &mut [f64],
    sn: &mut [f64],
    cs: &mut [f64],
) -> bool {
    blocks(a, b, er, sn, cs)
}

/// [`blocks`] by the widest build the CPU runs.
#[inline]
fn blocks_dispatch(a: &[f64], b: &[f64], er: &mut [f64], sn: &mut [f64], cs: &mut [f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the only feature the function is compiled for.
            return unsafe { blocks_avx2(a, b, er, sn, cs) };
        }
    }
    blocks_baseline(a, b, er, sn, cs)
}

/// The lanes outside the lanes' range by the standard library's `exp` / `sin_cos`.
#[cold]
fn outside(a: &[f64], b: &[f64], er: &mut [f64], sn: &mut [f64], cs: &mut [f64]) {
    for i in 0..a.len() {
        if !(a[i] <= EXP_HI) {
            er[i] = a[i].exp();
        }
        if !(b[i].abs() <= SIN_MAX) {
            (sn[i], cs[i]) = b[i].sin_cos();
        }
    }
}

/// `er[i] = e^{a[i]}`, `(sn[i], cs[i]) = (sin b[i], cos b[i])` for every `i < a.len()` (any length;
/// the integrators use [`Lanes`], whose buffers are whole blocks; this is the form the tests check).
#[cfg(test)]
///
/// The same bits on every CPU (see the module docs); within about 1.5 ulps of the exact values
/// on `-708 <= a <= 700`, `|b| <= 1e8`; 0 for `a < -708`; the standard library's `exp` /
/// `sin_cos` above or for non-finite arguments.
///
/// # Panics
/// If `b`, `er`, `sn` or `cs` is shorter than `a`.
pub fn exp_sincos(a: &[f64], b: &[f64], er: &mut [f64], sn: &mut [f64], cs: &mut [f64]) {
    exp_sincos_by(blocks_dispatch, a, b, er, sn, cs)
}

/// A whole-blocks kernel of [`exp_sincos`]: `(a, b, e^a, sin b, cos b)`, true when done.
#[cfg(test)]
type BlocksFn = fn(&[f64], &[f64], &mut [f64], &mut [f64], &mut [f64]) -> bool;

/// [`exp_sincos`] with the whole blocks by `blocks` (the dispatched or the baseline build).
#[cfg(test)]
fn exp_sincos_by(
    blocks: BlocksFn,
    a: &[f64],
    b: &[f64],
    er: &mut [f64],
    sn: &mut [f64],
    cs: &mut [f64],
) {
    let n = a.len();
    let (b, er, sn, cs) = (&b[..n], &mut er[..n], &mut sn[..n], &mut cs[..n]);
    let full = n / L * L;
    let mut inside = blocks(&a[..full], &b[..full], er, sn, cs);
    for j in full..n {
        er[j] = exp_lane(a[j]);
        (sn[j], cs[j]) = sincos_lane(b[j]);
        inside &= (a[j] <= EXP_HI) & (b[j].abs() <= SIN_MAX);
    }
    if !inside {
        outside(a, b, er, sn, cs);
    }
}

/// Work buffers of the lanes for one integrator: the arguments `a`, `b` and the results
/// `er = e^a`, `sn = sin b`, `cs = cos b`, each as long as the most lanes a probe uses.
#[derive(Debug, Clone, Default)]
pub(crate) struct Lanes {
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) er: Vec<f64>,
    pub(crate) sn: Vec<f64>,
    pub(crate) cs: Vec<f64>,
}

impl Lanes {
    /// Buffers of at least `n` lanes (rounded up to whole blocks of `L`).
    pub(crate) fn new(n: usize) -> Lanes {
        let n = n.div_ceil(L) * L;
        Lanes {
            a: vec![0.0; n],
            b: vec![0.0; n],
            er: vec![0.0; n],
            sn: vec![0.0; n],
            cs: vec![0.0; n],
        }
    }

    /// Evaluate the first `n` lanes (whole blocks: the lanes past `n` get zero arguments,
    /// finite and inside the range).
    #[inline]
    pub(crate) fn eval(&mut self, n: usize) {
        let full = n.div_ceil(L) * L;
        // The (at most L - 1) lanes past `n`, by a loop of fixed length: `fill` on a slice this
        // short calls `memset` (1.2 % of a chaotic run, measured).
        if full > n {
            for i in full - L..full {
                if i >= n {
                    self.a[i] = 0.0;
                    self.b[i] = 0.0;
                }
            }
        }
        let (a, b) = (&self.a[..full], &self.b[..full]);
        let (er, sn, cs) = (
            &mut self.er[..full],
            &mut self.sn[..full],
            &mut self.cs[..full],
        );
        if !blocks_dispatch(a, b, er, sn, cs) {
            outside(a, b, er, sn, cs);
        }
    }

    /// Lane `i` alone, the value [`Lanes::eval`] gives it, bit for bit (the same lane
    /// functions, and the standard library's outside their range), without the rest of its
    /// block: for a probe's one lane with a nonzero argument at `s = 0` (the load's phase).
    #[inline]
    pub(crate) fn eval_one(&mut self, i: usize) {
        let (a, b) = (self.a[i], self.b[i]);
        self.er[i] = if a <= EXP_HI { exp_lane(a) } else { a.exp() };
        (self.sn[i], self.cs[i]) = if b.abs() <= SIN_MAX {
            sincos_lane(b)
        } else {
            b.sin_cos()
        };
    }

    /// Lanes `0..n` when their arguments are `lambda * 0` (a probe at the piece's start, where
    /// every term's argument is zero): `er = 1 + a`, `sn = b`, `cs = 1 + b`, which are the
    /// values [`Lanes::eval`] computes for `a = +-0`, `b = +-0` bit for bit (the lanes give
    /// `e^{+-0} = 1`, `sin(+-0) = +-0`, `cos(+-0) = 1` exactly) and NaN for a NaN argument
    /// (`lambda` not finite) as the standard library does there (`tests::zero_arguments_exact`).
    /// A probe at `s = 0` thus costs no transcendental but the load's; measured in
    /// docs/performance.md (the fifth session on the switch search).
    #[inline]
    pub(crate) fn eval_zero(&mut self, n: usize) {
        for i in 0..n {
            let (a, b) = (self.a[i], self.b[i]);
            debug_assert!(a == 0.0 || a.is_nan());
            debug_assert!(b == 0.0 || b.is_nan());
            self.er[i] = 1.0 + a;
            self.sn[i] = b;
            self.cs[i] = 1.0 + b;
        }
    }

    /// The transcendentals of a probe at local time `s` whose terms' arguments are already in
    /// lanes `0..na` (`lambda * s`, [`super::terms::ActiveTerms::arguments`]); with
    /// `load_phase`, lane `na` gets its `(sin, cos)` (and `e^0`). At `s = 0` the terms' lanes
    /// are filled by [`Lanes::eval_zero`] and the load's by [`Lanes::eval_one`], otherwise all
    /// by [`Lanes::eval`]: the same bits either way.
    #[inline]
    pub(crate) fn eval_probe(&mut self, na: usize, s: f64, load_phase: Option<f64>) {
        if let Some(b) = load_phase {
            self.a[na] = 0.0;
            self.b[na] = b;
        }
        if s == 0.0 {
            self.eval_zero(na);
            if load_phase.is_some() {
                self.eval_one(na);
            }
        } else {
            self.eval(na + usize::from(load_phase.is_some()));
        }
    }

    /// `e^{lambda_k s}` of every term `k` into the lanes: the term is
    /// `(er[k] cs[k], er[k] sn[k])`, the value of `num_complex`'s `(lambda_k s).exp()`
    /// up to the rounding of the transcendentals.
    #[inline]
    pub(crate) fn modal(&mut self, lambda: &[nalgebra::Complex<f64>], s: f64) {
        for (k, l) in lambda.iter().enumerate() {
            self.a[k] = l.re * s;
            self.b[k] = l.im * s;
        }
        self.eval(lambda.len());
    }

    /// Term `k` of the last [`Lanes::modal`]: `e^{lambda_k s}`.
    #[inline]
    pub(crate) fn term(&self, k: usize) -> nalgebra::Complex<f64> {
        nalgebra::Complex::new(self.er[k] * self.cs[k], self.er[k] * self.sn[k])
    }
}

/// The lanes of the baseline build alone (the check of the two builds' identity).
#[cfg(test)]
fn exp_sincos_baseline(a: &[f64], b: &[f64], er: &mut [f64], sn: &mut [f64], cs: &mut [f64]) {
    exp_sincos_by(blocks_baseline, a, b, er, sn, cs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Arguments spread over the ranges a probe meets: `a = Re(lambda) s` in `[-745, 0]`
    /// (cubed so that small magnitudes are dense), `b = Im(lambda) s` up to `1e5` and a third of
    /// them below `10`; plus the special values.
    fn arguments(m: usize) -> (Vec<f64>, Vec<f64>) {
        let mut st = 0x2545_f491_4f6c_dd1d_u64;
        let mut a = Vec::with_capacity(m + 8);
        let mut b = Vec::with_capacity(m + 8);
        for i in 0..m {
            st = st
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (st >> 11) as f64 / (1u64 << 53) as f64;
            a.push(-745.0 * u * u * u);
            b.push((u - 0.5) * 2e5 * if i % 3 == 0 { 1e-4 } else { 1.0 });
        }
        for (x, y) in [
            (0.0, 0.0),
            (-0.0, -0.0),
            (f64::NAN, f64::NAN),
            (f64::NEG_INFINITY, f64::INFINITY),
            (-800.0, 3e8),
            (750.0, -3e8),
            (-708.0, std::f64::consts::FRAC_PI_2),
            (EXP_HI, -std::f64::consts::PI),
        ] {
            a.push(x);
            b.push(y);
        }
        (a, b)
    }

    #[test]
    fn avx2_and_baseline_agree_to_the_bit() {
        let (a, b) = arguments(1_000_000);
        let n = a.len();
        let (mut e1, mut s1, mut c1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut e2, mut s2, mut c2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        exp_sincos(&a, &b, &mut e1, &mut s1, &mut c1);
        exp_sincos_baseline(&a, &b, &mut e2, &mut s2, &mut c2);
        let differ = (0..n)
            .filter(|&i| {
                e1[i].to_bits() != e2[i].to_bits()
                    || s1[i].to_bits() != s2[i].to_bits()
                    || c1[i].to_bits() != c2[i].to_bits()
            })
            .count();
        assert_eq!(differ, 0, "lanes whose bits differ between the builds");
    }

    #[test]
    fn within_an_eps_of_the_standard_library() {
        let (a, b) = arguments(1_000_000);
        let n = a.len();
        let (mut er, mut sn, mut cs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        exp_sincos(&a, &b, &mut er, &mut sn, &mut cs);
        let (mut worst_e, mut worst_t) = (0.0f64, 0.0f64);
        for i in 0..n {
            let (s, c) = b[i].sin_cos();
            if b[i].is_nan() {
                assert!(sn[i].is_nan() && cs[i].is_nan());
                continue;
            }
            if b[i].is_infinite() {
                continue;
            }
            worst_t = worst_t.max((sn[i] - s).abs()).max((cs[i] - c).abs());
            let e = a[i].exp();
            if a[i].is_nan() {
                assert!(er[i].is_nan());
            } else if a[i] < EXP_LO {
                assert_eq!(er[i], 0.0, "below the lanes' range: 0");
                assert!(e < 3.4e-308, "e^{} = {e:e}", a[i]);
            } else if a[i] > EXP_HI {
                assert_eq!(
                    er[i], e,
                    "above the lanes' range: the standard library's value"
                );
            } else {
                worst_e = worst_e.max(((er[i] - e) / e).abs());
            }
        }
        // One eps: the lanes' error (about one ulp) plus glibc's (half an ulp), measured
        // 1.1e-16 / 2.2e-16 (sin, cos absolute; exp relative).
        assert!(worst_t <= f64::EPSILON, "sin/cos: {worst_t:e}");
        assert!(worst_e <= f64::EPSILON, "exp: {worst_e:e}");
        // The exact special values the integrator relies on: e^0 = 1, sin 0 = 0, cos 0 = 1.
        assert_eq!(er[n - 8], 1.0);
        assert_eq!((sn[n - 8], cs[n - 8]), (0.0, 1.0));
    }

    /// The bits of lanes `0..n` of `l` (e, sin, cos).
    fn lane_bits(l: &Lanes, n: usize) -> Vec<[u64; 3]> {
        (0..n)
            .map(|i| [l.er[i].to_bits(), l.sn[i].to_bits(), l.cs[i].to_bits()])
            .collect()
    }

    /// `eval_zero` and `eval_one` are shortcuts of `eval`: the same bits. Zero-time arguments
    /// `lambda * 0` of eigenvalues with either sign of zero and non-finite ones (NaN, inf * 0)
    /// for `eval_zero`; every argument of the million of `arguments` for `eval_one`, each as the
    /// only nonzero lane of its block.
    #[test]
    fn zero_arguments_exact_and_one_lane_alone() {
        let lambdas = [
            (-3.5, 120.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-1e-300, 1e300),
            (f64::NAN, 2.0),
            (-2.0, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NAN),
        ];
        let n = lambdas.len();
        let (mut full, mut zero) = (Lanes::new(n), Lanes::new(n));
        for (i, &(re, im)) in lambdas.iter().enumerate() {
            for l in [&mut full, &mut zero] {
                (l.a[i], l.b[i]) = (re * 0.0, im * 0.0);
            }
        }
        full.eval(n);
        zero.eval_zero(n);
        assert_eq!(lane_bits(&zero, n), lane_bits(&full, n));

        let (a, b) = arguments(1_000_000);
        let (mut full, mut one) = (Lanes::new(L), Lanes::new(L));
        for i in 0..a.len() {
            for l in [&mut full, &mut one] {
                l.a.fill(0.0);
                l.b.fill(0.0);
                (l.a[1], l.b[1]) = (a[i], b[i]);
            }
            full.eval(2);
            one.eval_one(1);
            assert_eq!(
                lane_bits(&one, 2)[1],
                lane_bits(&full, 2)[1],
                "a = {}, b = {}",
                a[i],
                b[i]
            );
        }
    }
}
