//! Monte Carlo over seeds and uncertain model values: the draw of sample `i` from
//! the study seed alone ([`draw`]), the distributions ([`Distribution`]), the lifetime of Archard's
//! law with the work-rate held ([`held_lifetime`], eq. 6 and eq. 12), and the summary of a set of
//! sample values: percentiles ([`quantile`]) and a histogram ([`Summary`]).
//!
//! # Determinism
//! Sample `i` of a study with seed `s` draws from `ChaCha8Rng::seed_from_u64(s)` on stream `i`
//! (`set_stream(i)`: ChaCha's 64-bit stream number, an independent key stream per sample, no
//! skipping through the other samples' numbers). From it, in this order: the load seed of the
//! sample's `random` run (one `u64`), then one value per uncertain model value in the order
//! they are listed. Nothing else reads the stream, so sample `i` is the same whichever shard,
//! thread or order computes it, and a merged study equals the unsharded one.
//!
//! # Distributions
//! Each value is one transformed primitive draw: normal `mean + sd Z`, lognormal `median
//! exp(sigma Z)` (`Z` from `rand_distr::StandardNormal`; `sigma` the standard deviation of the
//! logarithm), uniform `lo + (hi - lo) U` (`U` from `StandardUniform`, in `[0, 1)`).
//!
//! # Lifetime (Archard, eq. 6)
//! `Delta V = k <W> Delta T`; with the volume loss proportional to the gap increment (eq. 10),
//! the time for face `i` to wear a depth `D` at the work-rate `<w>_i` held is `T_i = D / <w>_i`
//! (eq. 12 with `k'` in the time unit, as the harmonic wear study's script-T and its linear
//! estimate [`crate::wear::lifetime`]). A face without work has no finite lifetime (`None`).
//! The study's lifetime is the first face's to reach `D`, `min_i T_i`.
//!
//! # Percentiles
//! The sample quantile of probability `p` is the linear interpolation of the order statistics at
//! the position `h = (n - 1) p` (Hyndman and Fan's type 7, R's default): `x_(floor h) + (h -
//! floor h) (x_(floor h + 1) - x_(floor h))` over the sorted values. An infinite value (a face
//! that never impacted: lifetime infinite) sorts last; a quantile that reaches it is `None`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, StandardNormal, StandardUniform};
use serde::{Deserialize, Serialize};

use crate::model::InvalidValue;

/// The distribution of one uncertain model value (module docs, "Distributions").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Normal: `mean + sd Z`.
    Normal {
        /// Mean (finite).
        mean: f64,
        /// Standard deviation (finite, >= 0).
        sd: f64,
    },
    /// Uniform on `[lo, hi)`.
    Uniform {
        /// Lower end (finite).
        lo: f64,
        /// Upper end (finite, >= lo).
        hi: f64,
    },
    /// Lognormal: `median exp(sigma Z)`.
    Lognormal {
        /// Median (finite, > 0).
        median: f64,
        /// Standard deviation of the logarithm (finite, in [0, 10]).
        sigma: f64,
    },
}

impl Distribution {
    /// Check the parameters; `key` prefixes the field names in the message (`vary[0]`).
    ///
    /// # Errors
    /// [`InvalidValue`] naming `KEY.FIELD` and its range.
    pub fn validate(&self, key: &str) -> Result<(), InvalidValue> {
        let bad = |f: &str, v: f64, a: &str| Err(InvalidValue::new(format!("{key}.{f}"), v, a));
        match *self {
            Distribution::Normal { mean, sd } => {
                if !mean.is_finite() {
                    return bad("mean", mean, "a finite number");
                }
                if !(sd.is_finite() && sd >= 0.0) {
                    return bad("sd", sd, "a finite number >= 0");
                }
            }
            Distribution::Uniform { lo, hi } => {
                if !lo.is_finite() {
                    return bad("lo", lo, "a finite number");
                }
                if !(hi.is_finite() && hi >= lo) {
                    return bad("hi", hi, &format!("a finite number >= lo = {lo}"));
                }
            }
            Distribution::Lognormal { median, sigma } => {
                if !(median.is_finite() && median > 0.0) {
                    return bad("median", median, "a finite number > 0");
                }
                if !(sigma.is_finite() && (0.0..=10.0).contains(&sigma)) {
                    return bad("sigma", sigma, "a finite number in [0, 10]");
                }
            }
        }
        Ok(())
    }

    /// One value from `rng` (module docs).
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match *self {
            Distribution::Normal { mean, sd } => {
                let z: f64 = StandardNormal.sample(rng);
                mean + sd * z
            }
            Distribution::Uniform { lo, hi } => {
                let u: f64 = StandardUniform.sample(rng);
                lo + (hi - lo) * u
            }
            Distribution::Lognormal { median, sigma } => {
                let z: f64 = StandardNormal.sample(rng);
                median * (sigma * z).exp()
            }
        }
    }
}

/// One uncertain model value: a `--set` key and its distribution. In a scene:
/// `{"key": "contact.gap1", "dist": "normal", "mean": 1, "sd": 0.05}` (`uniform`: `lo`, `hi`;
/// `lognormal`: `median`, `sigma`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "UncertainRepr", into = "UncertainRepr")]
pub struct Uncertain {
    /// A real-valued model key (`contact.gap1`, `contact.stiffness`, `beam.c_k`, `sdof.zeta`, ...).
    pub key: String,
    /// Its distribution.
    pub dist: Distribution,
}

/// The scene form of [`Uncertain`] (one flat object, unknown fields refused).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
enum UncertainRepr {
    Normal {
        key: String,
        mean: f64,
        sd: f64,
    },
    Uniform {
        key: String,
        lo: f64,
        hi: f64,
    },
    Lognormal {
        key: String,
        median: f64,
        sigma: f64,
    },
}

impl From<UncertainRepr> for Uncertain {
    fn from(r: UncertainRepr) -> Uncertain {
        match r {
            UncertainRepr::Normal { key, mean, sd } => Uncertain {
                key,
                dist: Distribution::Normal { mean, sd },
            },
            UncertainRepr::Uniform { key, lo, hi } => Uncertain {
                key,
                dist: Distribution::Uniform { lo, hi },
            },
            UncertainRepr::Lognormal { key, median, sigma } => Uncertain {
                key,
                dist: Distribution::Lognormal { median, sigma },
            },
        }
    }
}

impl From<Uncertain> for UncertainRepr {
    fn from(u: Uncertain) -> UncertainRepr {
        let key = u.key;
        match u.dist {
            Distribution::Normal { mean, sd } => UncertainRepr::Normal { key, mean, sd },
            Distribution::Uniform { lo, hi } => UncertainRepr::Uniform { key, lo, hi },
            Distribution::Lognormal { median, sigma } => {
                UncertainRepr::Lognormal { key, median, sigma }
            }
        }
    }
}

/// What sample `i` draws: the load seed and one value per uncertain model value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    /// The sample's index.
    pub index: usize,
    /// Seed of the sample's load history ([`crate::random::synthesize`]).
    pub load_seed: u64,
    /// The drawn values, in the order of the uncertain values.
    pub values: Vec<f64>,
}

/// The generator of sample `i` of a study with seed `seed` (module docs, "Determinism").
pub fn sample_rng(seed: u64, i: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(i as u64);
    rng
}

/// The draw of sample `i` (module docs, "Determinism").
pub fn draw(seed: u64, i: usize, uncertain: &[Uncertain]) -> Draw {
    let mut rng = sample_rng(seed, i);
    let load_seed = rng.next_u64();
    let values = uncertain.iter().map(|u| u.dist.sample(&mut rng)).collect();
    Draw {
        index: i,
        load_seed,
        values,
    }
}

/// The time to wear `depth` at the work-rate `rate` held (eq. 6, 12: `depth / rate`, units of
/// the wear study's script-T); `None` when `rate <= 0` (no wear) or either is not finite.
pub fn held_lifetime(depth: f64, rate: f64) -> Option<f64> {
    let t = depth / rate;
    (rate > 0.0 && depth.is_finite() && t.is_finite()).then_some(t)
}

/// The type-7 quantile of probability `p` in `[0, 1]` of `sorted` (ascending; `+inf` last;
/// module docs, "Percentiles"); `None` for no values or when it reaches an infinite one.
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 || !(0.0..=1.0).contains(&p) {
        return None;
    }
    let h = (n - 1) as f64 * p;
    let j = (h.floor() as usize).min(n - 1);
    let f = h - j as f64;
    let lo = sorted[j];
    let q = if f > 0.0 && j + 1 < n {
        lo + f * (sorted[j + 1] - lo)
    } else {
        lo
    };
    q.is_finite().then_some(q)
}

/// One percentile of a summary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentile {
    /// The percentage (0-100).
    pub p: f64,
    /// The value (`None`: infinite, i.e. beyond the last finite value: a lifetime without
    /// wear). Left out of the JSON when `None` (JSON has no infinity, and `null` is not a
    /// number); the text says `none (no wear)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

/// The distribution of one quantity over the samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Values summarised (the samples that did not fail).
    pub count: usize,
    /// Of them, infinite (a lifetime without wear).
    pub infinite: usize,
    /// Mean of the finite values (`None` without any). The `None`s of this struct are left out
    /// of the JSON (a statistic the sample count does not define is absent, never `null` or
    /// `inf`); the text says `undefined`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Sample standard deviation of the finite values (`None` for fewer than 2: one value has
    /// no spread).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sd: Option<f64>,
    /// Smallest finite value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Largest finite value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// The percentiles asked for, type 7 over all values (infinite ones last).
    pub percentiles: Vec<Percentile>,
    /// Histogram of the finite values: `bins` equal bins on `[min, max]`.
    pub histogram: crate::random::stats::Histogram,
}

impl Summary {
    /// The summary of `values` (`+inf` allowed, NaN not expected) with the percentiles
    /// `percents` (0-100) and `bins` histogram bins.
    pub fn of(values: &[f64], percents: &[f64], bins: usize) -> Summary {
        let mut sorted: Vec<f64> = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let finite: Vec<f64> = sorted.iter().copied().filter(|x| x.is_finite()).collect();
        let m = finite.len();
        let mean = (m > 0).then(|| finite.iter().sum::<f64>() / m as f64);
        let sd = mean.filter(|_| m > 1).map(|mu| {
            (finite.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (m - 1) as f64).sqrt()
        });
        let (min, max) = (finite.first().copied(), finite.last().copied());
        let bins = bins.max(1);
        let (lo, hi) = match (min, max) {
            (Some(a), Some(b)) if b > a => (a, b),
            (Some(a), _) => (a - 0.5 * a.abs().max(1e-300), a + 0.5 * a.abs().max(1e-300)),
            _ => (0.0, 1.0),
        };
        let edges: Vec<f64> = (0..=bins)
            .map(|i| lo + (hi - lo) * i as f64 / bins as f64)
            .collect();
        let mut counts = vec![0u64; bins];
        for x in &finite {
            let i = (((x - lo) / (hi - lo)) * bins as f64) as usize;
            counts[i.min(bins - 1)] += 1;
        }
        Summary {
            count: sorted.len(),
            infinite: sorted.len() - m,
            mean,
            sd,
            min,
            max,
            percentiles: percents
                .iter()
                .map(|&p| Percentile {
                    p,
                    value: quantile(&sorted, p / 100.0),
                })
                .collect(),
            histogram: crate::random::stats::Histogram { edges, counts },
        }
    }
}

/// The default percentiles: 5, 50, 95 (the issue's) and 1, 10, 25, 75, 90, 99 (the quartiles
/// for the body, 1 and 99 for the tails that a 1,000-sample study still resolves: 10 samples
/// beyond each).
pub const DEFAULT_PERCENTILES: [f64; 9] = [1.0, 5.0, 10.0, 25.0, 50.0, 75.0, 90.0, 95.0, 99.0];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_type7() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&x, 0.0), Some(1.0));
        assert_eq!(quantile(&x, 1.0), Some(4.0));
        assert_eq!(quantile(&x, 0.5), Some(2.5));
        assert_eq!(quantile(&x, 0.25), Some(1.75));
        let y = [1.0, 2.0, f64::INFINITY];
        assert_eq!(quantile(&y, 0.5), Some(2.0));
        assert_eq!(quantile(&y, 0.75), None);
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn draws_depend_on_seed_and_index_only() {
        let u = [Uncertain {
            key: "contact.gap1".into(),
            dist: Distribution::Normal { mean: 1.0, sd: 0.1 },
        }];
        let a = draw(7, 3, &u);
        assert_eq!(a, draw(7, 3, &u));
        assert_ne!(a, draw(7, 4, &u));
        assert_ne!(a, draw(8, 3, &u));
        assert_eq!(a.index, 3);
    }
}
