//! The modal part of one dof's closed-form series over a piece, `sum_k Re(w_k e^{lambda_k u})`,
//! and the search for the sign changes of a derivative of a whole series: what the work-rate
//! of a face needs (its turning points, the zeros of `v_d`), shared by the harmonic pieces'
//! series ([`crate::wear::ContactSeries`]) and the signal pieces' ([`super::signal::SignalSeries`]),
//! which differ only in their particular part.
//!
//! # One pass per probe
//! A probe of the search at `u` needs four sums over the terms: the derivatives `m` and `m + 1`
//! (the function and its slope) and the bounds of the derivatives `m + 2` (the curvature of the
//! safe step) and `m` (the round-off scale), each `sum |w_k| |lambda_k|^p e^{Re lambda_k u}`.
//! [`ModalTerms::probe`] forms them in one pass with one `exp` and one `sin`/`cos` per term
//! (`e^{lambda_k u}`, whose modulus `e^{Re lambda_k u}` is the bounds' factor) and the moduli
//! `|w_k|`, `|lambda_k|` kept from the series' start, where four separate sums took two complex
//! exponentials, two real ones and four `hypot` per term. Each sum still adds its terms in
//! index order from the same starting value with the same products, so every value is the one
//! the separate sums gave, bit for bit (`tests::one_pass_is_the_four_sums`).

use super::root::{safe_step, Found, RootFinder, Switch};
use nalgebra::Complex;

type C64 = Complex<f64>;

/// The terms `(w_k, lambda_k)` of a series with their moduli `|w_k|`, `|lambda_k|`.
#[derive(Debug, Clone, Default)]
pub(crate) struct ModalTerms {
    terms: Vec<(C64, C64)>,
    norms: Vec<(f64, f64)>,
}

/// A probe's four values: the derivatives `m` and `m + 1` and the bounds of the derivatives
/// `m + 2` and `m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SeriesProbe {
    /// `x^(m)`.
    pub(crate) f: f64,
    /// `x^(m + 1)`.
    pub(crate) slope: f64,
    /// A bound on `|x^(m + 2)|` from `u` on.
    pub(crate) curv: f64,
    /// A bound on `|x^(m)|` from `u` on (the round-off scale of `f`).
    pub(crate) scale: f64,
}

impl ModalTerms {
    /// The terms `(w_k, lambda_k)`, every `Re lambda_k <= 0` (a bound's factor
    /// `e^{min(Re lambda_k, 0) u}` is 1 for a growing term).
    pub(crate) fn new(terms: Vec<(C64, C64)>) -> ModalTerms {
        let norms = terms.iter().map(|(w, l)| (w.norm(), l.norm())).collect();
        ModalTerms { terms, norms }
    }

    /// `start + sum_k Re(w_k lambda_k^m e^{lambda_k u})`.
    pub(crate) fn derivative(&self, start: f64, u: f64, m: i32) -> f64 {
        let mut x = start;
        for (w, l) in &self.terms {
            x += (w * l.powi(m) * (l * u).exp()).re;
        }
        x
    }

    /// `start + sum_k |w_k| |lambda_k|^m e^{min(Re lambda_k, 0) u}`.
    pub(crate) fn bound(&self, start: f64, u: f64, m: i32) -> f64 {
        let mut b = start;
        for ((_, l), (wn, ln)) in self.terms.iter().zip(&self.norms) {
            b += wn * ln.powi(m) * (l.re.min(0.0) * u).exp();
        }
        b
    }

    /// The four sums of a probe at `u` in one pass, each from its own starting value in
    /// `start` (the particular part's share: `f`, `slope`, `curv`, `scale`); the same values as
    /// [`Self::derivative`] (`m`, `m + 1`) and [`Self::bound`] (`m + 2`, `m`).
    pub(crate) fn probe(&self, u: f64, m: i32, start: SeriesProbe) -> SeriesProbe {
        let SeriesProbe {
            mut f,
            mut slope,
            mut curv,
            mut scale,
        } = start;
        for ((w, l), (wn, ln)) in self.terms.iter().zip(&self.norms) {
            let (a, b) = (l.re * u, l.im * u);
            let r = a.exp();
            // `(l u).exp()` is `from_polar(e^a, b)` for a finite `a` (num-complex); its corner
            // cases (an infinite or NaN `a`) go through it.
            let e = if a.is_finite() {
                C64::from_polar(r, b)
            } else {
                (l * u).exp()
            };
            // `e^{min(Re l, 0) u}`: `e^a` itself for a decaying term, formed as the separate
            // sum did for the others (`+-0`, growing, NaN: no `exp` saved there).
            let er = if l.re < 0.0 {
                r
            } else {
                (l.re.min(0.0) * u).exp()
            };
            f += (w * l.powi(m) * e).re;
            slope += (w * l.powi(m + 1) * e).re;
            curv += wn * ln.powi(m + 2) * er;
            scale += wn * ln.powi(m) * er;
        }
        SeriesProbe {
            f,
            slope,
            curv,
            scale,
        }
    }
}

/// All sign changes of a series' derivative `x^(m)` in `(0, end)`, in order, from its probes
/// (`probe(u)`: [`SeriesProbe`] at `u`, the particular part included): safe steps that keep
/// `|f| + f' u sign(f) - M u^2 / 2 > 0` (`M` the bound of `|x^(m+2)|`), so that no root is
/// stepped over, and one Newton step once `|f|` is at its round-off level (`16 eps` of the
/// scale).
pub(crate) fn sign_changes(end: f64, probe: impl Fn(f64) -> SeriesProbe) -> Vec<f64> {
    let mut out = Vec::new();
    let finder = RootFinder {
        h_min: 8.0 * f64::EPSILON * (1.0 + end.abs()),
        h_max: f64::INFINITY,
        max_steps: 1_000_000,
    };
    // The sign of f on the current root-free stretch: fixed until a root is recorded, so a
    // step that lands a rounding error past a root is caught (g < 0) instead of silently
    // changing sides.
    let p0 = probe(0.0);
    let mut sg = if p0.f > 0.0 || (p0.f == 0.0 && p0.slope >= 0.0) {
        1.0
    } else {
        -1.0
    };
    let (mut s, mut fresh) = (0.0, false);
    loop {
        let found = finder.first_root(s, end, |u| {
            let p = probe(u);
            let mut g = sg * p.f;
            let d = sg * p.slope;
            let tol = 16.0 * f64::EPSILON * p.scale;
            let mut land = None;
            if fresh {
                // Just past a recorded root: f is at its round-off level there, whatever its
                // sign.
                fresh = false;
                if g.abs() <= tol {
                    g = 0.0;
                }
            } else if g < 0.0 || (g <= tol && d < 0.0) {
                land = Some(g.max(0.0) / -d.min(-f64::MIN_POSITIVE));
            }
            Ok::<_, std::convert::Infallible>([Some(Switch {
                g,
                d,
                safe: safe_step(g.max(0.0), d, p.curv),
                land,
                target: (),
            })])
        });
        match found {
            Ok(Found::Root { s: r, .. }) if r < end => {
                out.push(r);
                s = r;
                sg = -sg;
                fresh = true;
            }
            _ => break,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-pass probe is, bit for bit, the four sums of the separate loops the series had
    /// (`(w lambda^m e^{lambda u}).re` with a complex exponential, `|w| |lambda|^p e^{min(Re
    /// lambda, 0) u}` with `hypot` moduli), over random terms with decaying, oscillating,
    /// zero-real (`+-0`) and growing eigenvalues, `m` 0 to 2 and `u` from 0 to large.
    #[test]
    fn one_pass_is_the_four_sums() {
        let mut h = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..400i32 {
            let n = 1 + case as usize % 13;
            let terms: Vec<(C64, C64)> = (0..n)
                .map(|k| {
                    let w = C64::new(next() * 10.0, next());
                    let re = match k % 5 {
                        0 => -next().abs() * 1e3,
                        1 => 0.0,
                        2 => -0.0,
                        3 => next().abs() * 1e-3,
                        _ => -next().abs(),
                    };
                    (w, C64::new(re, next() * 50.0))
                })
                .collect();
            let series = ModalTerms::new(terms.clone());
            let u = next().abs() * 10f64.powi(case % 5 - 2);
            let m = case % 3;
            let start = SeriesProbe {
                f: next(),
                slope: next(),
                curv: next().abs(),
                scale: next().abs(),
            };
            let p = series.probe(u, m, start);
            let der = |x0: f64, m: i32| {
                let mut x = x0;
                for (w, l) in &terms {
                    x += (w * l.powi(m) * (l * u).exp()).re;
                }
                x
            };
            let bound = |b0: f64, m: i32| {
                let mut b = b0;
                for (w, l) in &terms {
                    b += w.norm() * l.norm().powi(m) * (l.re.min(0.0) * u).exp();
                }
                b
            };
            let want = [
                der(start.f, m),
                der(start.slope, m + 1),
                bound(start.curv, m + 2),
                bound(start.scale, m),
            ];
            let got = [p.f, p.slope, p.curv, p.scale];
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.to_bits(), w.to_bits(), "case {case}: {got:?} vs {want:?}");
            }
            assert_eq!(
                series.derivative(start.f, u, m).to_bits(),
                want[0].to_bits()
            );
            assert_eq!(series.bound(start.scale, u, m).to_bits(), want[3].to_bits());
        }
    }
}
