//! Random loads: a stationary Gaussian load history from a one-sided power spectral density, by
//! spectral synthesis with a seed ([`synthesize`]), integrated exactly as a sampled signal
//! ([`crate::integrate::signal`]); one long run and its batch PSD ([`run`]); the statistics of a
//! long run ([`stats`]); the linear reference `sigma^2 = int |H(omega)|^2 S(omega) d omega`
//! ([`linear_variance`]); the Monte Carlo draws and distributions ([`montecarlo`]) and the
//! study over them: samples, documents, merge, summary ([`study`]).
//!
//! # Units
//! The load is `f s(tau)`, `f` the model's load vector (the harmonic load's amplitude, `force.*`
//! keys) and `s` a dimensionless multiplier; the spectrum is the one-sided PSD `S(omega)` of `s`
//! over the dimensionless angular frequency `omega = Omega / omega0` (the unit of the harmonic
//! `omega`), so `Var s = int_0^inf S d omega`. A force of RMS `F_rms` newtons on a model of load
//! amplitude `F` is `s` of RMS `F_rms / F`.
//!
//! # Synthesis
//! With sample step `h`, `L` (a power of two, at least the number of samples of the run) and
//! `d omega = 2 pi / (L h)`, the samples are
//!
//! ```text
//! s_k = sum_{j=1}^{L/2-1} sqrt(S(omega_j) d omega) (a_j cos(omega_j k h) + b_j sin(omega_j k h)),
//! omega_j = j d omega,   a_j, b_j ~ N(0, 1) independent,
//! ```
//!
//! one inverse real FFT of length `L` (realfft). Each `s_k` is exactly Gaussian with variance
//! `sum_j S(omega_j) d omega` (the Riemann sum of `int S`), and the sequence is stationary (it is
//! periodic with period `L h`, longer than the run). The normals are drawn in the order `a_1,
//! b_1, a_2, b_2, ...` from `ChaCha8Rng::seed_from_u64(seed)` through `rand_distr`'s
//! `StandardNormal`: ChaCha's stream is specified and portable (independent of the platform's
//! word size and endianness), so one seed gives one signal on every machine (up to the last bit
//! of the platform's `exp`/`ln` in the normal sampler's tails and the FFT's twiddles).
//!
//! # Sample step
//! `h = 2 pi / (p omega_max)`, `omega_max` the highest frequency where `S > 0` and `p` points
//! per period of it ([`POINTS_PER_PERIOD`] = 20 by default). The first-order hold (linear
//! interpolation: the samples convolved with a triangle of half-width `h`, whose transform is
//! `h sinc^2(omega h / 2)`) passes a component at `omega` with the amplitude gain
//! `sinc^2(omega h / 2) ~ 1 - (omega h)^2 / 12`, so its variance with `sinc^4(omega h / 2) ~ 1 -
//! (omega h)^2 / 6`: at `omega_max` and `p = 20` that is 1.6 % of its variance lost (0.8 % of
//! its RMS), less below; the images above `2 pi / h - omega_max` are filtered by the structure.
//! Nothing corrects by this factor (docs/random.md, section 2).

pub mod montecarlo;
pub mod run;
pub mod stats;
pub mod study;

use crate::integrate::signal::Signal;
use crate::model::{ModelError, System};
use nalgebra::{Complex, DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Default points per period of the highest frequency of the spectrum (see the module docs).
pub const POINTS_PER_PERIOD: usize = 20;

/// Largest RMS of the load multiplier `s`, `sqrt(int S)`: 1e6 (the load at most 1e6 times the
/// model's load amplitude, the bound `force.amplitude` has against its default). Beyond it the
/// squares of the response overflowed: `--rms 1e150` printed an RMS interval `[0, inf]` and a
/// work-rate `[-inf, inf]`.
pub const RMS_MAX: f64 = 1e6;

/// Largest tabulated density `S_i`: 1e16 = `RMS_MAX^2 / 1e-4`, the largest RMS in a band of
/// 1e-4, about the frequency resolution `2 pi / (run length)` of the default run (a narrower
/// peak is not resolved by the synthesis: its lines are `2 pi / (L h)` apart).
pub const DENSITY_MAX: f64 = 1e16;

/// Errors of the random-load set-up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RandomError {
    /// A spectrum value or option out of range.
    #[error(transparent)]
    Invalid(#[from] crate::model::InvalidValue),
    /// An integration failed.
    #[error(transparent)]
    Integrate(#[from] crate::integrate::IntegrateError),
    /// The model could not be prepared.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A statistic of a run came out infinite or NaN (an overflow inside the bounded inputs).
    #[error("the {what} came out {value} (an overflow of the run's sums); a smaller load (spectrum rms) or a stiffer model")]
    NonFinite {
        /// Which statistic.
        what: String,
        /// Its value (`inf` or `NaN`).
        value: f64,
    },
    /// Every sample of a Monte Carlo study failed: there is no distribution.
    #[error("all {samples} samples failed, no distribution; the first (sample {index}): {first}")]
    AllSamplesFailed {
        /// Samples in the study.
        samples: usize,
        /// The first failed sample's index.
        index: usize,
        /// Its message.
        first: String,
    },
}

fn invalid(key: &str, value: impl std::fmt::Display, allowed: &str) -> RandomError {
    RandomError::Invalid(crate::model::InvalidValue::new(key, value, allowed))
}

/// A one-sided power spectral density of the load multiplier `s` (module docs, "Units").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Spectrum {
    /// Band-limited white noise: `S = rms^2 / (hi - lo)` on `[lo, hi]`, 0 outside.
    Band {
        /// Lower band edge (dimensionless angular frequency, >= 0).
        lo: f64,
        /// Upper band edge (> lo).
        hi: f64,
        /// RMS of `s` (> 0).
        rms: f64,
    },
    /// A tabulated density: points `(omega_i, S_i)` with increasing `omega_i >= 0` and
    /// `S_i >= 0`, linear in between, 0 outside the table.
    Table {
        /// The frequencies `omega_i`.
        omega: Vec<f64>,
        /// The densities `S_i`.
        density: Vec<f64>,
    },
}

impl Spectrum {
    /// Check the spectrum (keys `spectrum.lo`, `spectrum.hi`, `spectrum.rms`,
    /// `spectrum.omega`, `spectrum.density`).
    ///
    /// # Errors
    /// [`RandomError::Invalid`] naming the field and its range.
    pub fn validate(&self) -> Result<(), RandomError> {
        match self {
            Spectrum::Band { lo, hi, rms } => {
                // Below the top of the omega range: a larger lo was refused as `spectrum.hi`.
                if !(lo.is_finite() && *lo >= 0.0 && *lo < crate::integrate::OMEGA_RANGE.1) {
                    return Err(invalid("spectrum.lo", lo, "a number in [0, 1e4)"));
                }
                if !(hi.is_finite() && hi > lo && *hi <= crate::integrate::OMEGA_RANGE.1) {
                    return Err(invalid(
                        "spectrum.hi",
                        hi,
                        &format!(
                            "a finite number > spectrum.lo = {} and <= 1e4",
                            crate::model::validate::show(*lo)
                        ),
                    ));
                }
                if !(rms.is_finite() && *rms > 0.0 && *rms <= RMS_MAX) {
                    return Err(invalid(
                        "spectrum.rms",
                        crate::model::validate::show(*rms),
                        "a number in (0, 1e6] (the RMS of the load multiplier s: at most 1e6 times the model's load amplitude, as force.amplitude)",
                    ));
                }
            }
            Spectrum::Table { omega, density } => {
                if omega.len() < 2 || omega.len() != density.len() {
                    return Err(invalid(
                        "spectrum.omega",
                        format!("{} frequencies, {} densities", omega.len(), density.len()),
                        "at least 2 points, as many densities as frequencies",
                    ));
                }
                for (i, w) in omega.iter().enumerate() {
                    let ok = w.is_finite()
                        && *w >= 0.0
                        && *w <= crate::integrate::OMEGA_RANGE.1
                        && (i == 0 || *w > omega[i - 1]);
                    if !ok {
                        return Err(invalid(
                            &format!("spectrum.omega[{i}]"),
                            w,
                            "finite numbers in [0, 1e4], strictly increasing",
                        ));
                    }
                }
                for (i, s) in density.iter().enumerate() {
                    if !(s.is_finite() && *s >= 0.0 && *s <= DENSITY_MAX) {
                        return Err(invalid(
                            &format!("spectrum.density[{i}]"),
                            crate::model::validate::show(*s),
                            "a number in [0, 1e16] (an RMS of at most 1e6 in a band of 1e-4)",
                        ));
                    }
                }
                let var = self.variance();
                if var <= 0.0 {
                    return Err(invalid(
                        "spectrum.density",
                        "all zero",
                        "a spectrum with a positive integral",
                    ));
                }
                if var.sqrt() > RMS_MAX {
                    return Err(invalid(
                        "spectrum.density",
                        format!("RMS sqrt(int S) = {:e}", var.sqrt()),
                        "an RMS of at most 1e6 (the load at most 1e6 times the model's load amplitude, as force.amplitude)",
                    ));
                }
            }
        }
        Ok(())
    }

    /// A tabulated spectrum from text: one `omega S` pair a line (whitespace or comma
    /// separated; `#` starts a comment; blank lines skipped).
    ///
    /// # Errors
    /// [`RandomError::Invalid`] (key `spectrum.file`, naming the line) for a malformed line,
    /// then [`Spectrum::validate`].
    pub fn parse_table(text: &str) -> Result<Spectrum, RandomError> {
        let (mut omega, mut density) = (Vec::new(), Vec::new());
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let f: Vec<&str> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .collect();
            let parsed: Option<Vec<f64>> = f.iter().map(|s| s.parse().ok()).collect();
            match parsed.as_deref() {
                Some([w, s]) => {
                    omega.push(*w);
                    density.push(*s);
                }
                _ => {
                    return Err(invalid(
                        "spectrum.file",
                        format!("line {}: {line:?}", i + 1),
                        "two numbers a line: omega (dimensionless) and S(omega)",
                    ))
                }
            }
        }
        let s = Spectrum::Table { omega, density };
        s.validate()?;
        Ok(s)
    }

    /// The density `S(omega)`.
    pub fn density(&self, w: f64) -> f64 {
        match self {
            Spectrum::Band { lo, hi, rms } => {
                if (*lo..=*hi).contains(&w) {
                    rms * rms / (hi - lo)
                } else {
                    0.0
                }
            }
            Spectrum::Table { omega, density } => {
                let n = omega.len();
                if n == 0 || w < omega[0] || w > omega[n - 1] {
                    return 0.0;
                }
                let j = omega.partition_point(|&x| x <= w).clamp(1, n - 1);
                let r = (w - omega[j - 1]) / (omega[j] - omega[j - 1]);
                density[j - 1] + r * (density[j] - density[j - 1])
            }
        }
    }

    /// `int_0^inf S d omega`, the variance of `s` (exact: the table is piecewise linear).
    pub fn variance(&self) -> f64 {
        match self {
            Spectrum::Band { rms, .. } => rms * rms,
            Spectrum::Table { omega, density } => (1..omega.len())
                .map(|j| 0.5 * (density[j] + density[j - 1]) * (omega[j] - omega[j - 1]))
                .sum(),
        }
    }

    /// The support `[lo, hi]` of the spectrum (`hi` the highest frequency with `S > 0`).
    pub fn support(&self) -> (f64, f64) {
        match self {
            Spectrum::Band { lo, hi, .. } => (*lo, *hi),
            Spectrum::Table { omega, density } => {
                let last = density.iter().rposition(|&s| s > 0.0).unwrap_or(0);
                let hi = omega[(last + 1).min(omega.len() - 1)];
                let first = density.iter().position(|&s| s > 0.0).unwrap_or(0);
                (omega[first.saturating_sub(1)], hi)
            }
        }
    }
}

/// The largest number of load samples of one run (2^24 = 16777216): a sample's load history
/// (8 bytes a sample, 128 MiB) and the buffers of its inverse FFT (length `L <= 2^24`: 128 MiB
/// in, 128 MiB out) stay within [`SAMPLE_LOAD_BYTES`]. `montecarlo` runs at most
/// [`study::MAX_SAMPLE_WORKERS`] samples at once (within [`study::MONTECARLO_BYTES`]).
pub const MAX_LOAD_SAMPLES: usize = 1 << 24;

/// The bound on the bytes of one run's load synthesis implied by [`MAX_LOAD_SAMPLES`]
/// (384 MiB: the history, and the FFT's input and output of length `2^24`).
pub const SAMPLE_LOAD_BYTES: usize = 384 << 20;

/// The sample step `h = 2 pi / (p omega_max)` (module docs, "Sample step").
pub fn sample_step(spectrum: &Spectrum, points_per_period: usize) -> f64 {
    std::f64::consts::TAU / (points_per_period.max(2) as f64 * spectrum.support().1)
}

/// The load history of `duration` (dimensionless time) from `spectrum` with `seed`, at the
/// sample step [`sample_step`] (module docs, "Synthesis").
///
/// # Errors
/// [`RandomError::Invalid`] for a bad spectrum, a `duration` not finite and `> 0`, or more
/// than [`MAX_LOAD_SAMPLES`] samples.
pub fn synthesize(
    spectrum: &Spectrum,
    seed: u64,
    duration: f64,
    points_per_period: usize,
) -> Result<Signal, RandomError> {
    synthesize_scaled(spectrum, seed, duration, points_per_period, |_| 1.0)
}

/// The base displacement `d` that goes with the load history `s` of [`synthesize`] (the same
/// `spectrum`, `seed`, `duration` and grid) when `s` is a base acceleration with the stops
/// fixed in space: `d'' = -s`, each spectral line of `s` divided by `omega_j^2` (the same
/// random draws, so the same phases; `integrate::signal`, "A moving base with the stops fixed
/// in space").
///
/// # Errors
/// As [`synthesize`]; [`RandomError::Invalid`] (key `spectrum`) for a spectrum whose support
/// reaches `omega = 0`, where the displacement of a random acceleration has no finite variance.
pub fn synthesize_base(
    spectrum: &Spectrum,
    seed: u64,
    duration: f64,
    points_per_period: usize,
) -> Result<Signal, RandomError> {
    spectrum.validate()?;
    let lo = spectrum.support().0;
    if !(lo > 0.0) {
        let why = "for a random base motion with the stops fixed in space (its displacement, S / omega^4, has no finite variance at omega = 0)";
        return Err(match spectrum {
            Spectrum::Band { .. } => invalid("spectrum.lo", lo, &format!("a number > 0 {why}")),
            Spectrum::Table { .. } => invalid(
                "spectrum.density",
                format!("nonzero from omega = {lo}"),
                &format!("a density that is zero below some omega > 0 {why}"),
            ),
        });
    }
    synthesize_scaled(spectrum, seed, duration, points_per_period, |w| {
        1.0 / (w * w)
    })
}

/// [`synthesize`] with each spectral line at `omega_j` multiplied by `scale(omega_j)`.
fn synthesize_scaled(
    spectrum: &Spectrum,
    seed: u64,
    duration: f64,
    points_per_period: usize,
    scale: impl Fn(f64) -> f64,
) -> Result<Signal, RandomError> {
    spectrum.validate()?;
    let h = sample_step(spectrum, points_per_period);
    let count = duration / h;
    if !(duration.is_finite() && duration > 0.0 && count.ceil() + 2.0 <= MAX_LOAD_SAMPLES as f64) {
        return Err(invalid(
            "duration",
            duration,
            &format!(
                "a finite number > 0 of at most 2^24 - 2 sample steps (h = {h:e} from the spectrum; the load's memory bound of 384 MiB)"
            ),
        ));
    }
    let n = count.ceil() as usize + 2;
    let l = n.next_power_of_two().max(4);
    let dw = std::f64::consts::TAU / (l as f64 * h);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let c2r = planner.plan_fft_inverse(l);
    let mut spec = c2r.make_input_vec();
    for (j, z) in spec.iter_mut().enumerate().take(l / 2).skip(1) {
        let a: f64 = StandardNormal.sample(&mut rng);
        let b: f64 = StandardNormal.sample(&mut rng);
        let w = j as f64 * dw;
        let amp = (spectrum.density(w) * dw).sqrt() * scale(w);
        // The inverse FFT gives x_k = X_0 + 2 sum Re(X_j e^{+i omega_j k h}) + ..., and
        // Re((a - i b) e^{i phi}) = a cos(phi) + b sin(phi).
        *z = Complex::new(0.5 * amp * a, -0.5 * amp * b);
    }
    let mut out = c2r.make_output_vec();
    c2r.process(&mut spec, &mut out).map_err(|e| {
        invalid(
            "duration",
            duration,
            &format!("an FFT length realfft takes ({e})"),
        )
    })?;
    out.truncate(n);
    Ok(Signal::new(h, out)?)
}

/// The linear (non-impacting) variance of the displacement of `dof` about its rest position
/// (the static equilibrium under a constant load, [`crate::model::rod::ConstantLoad`]; the mean
/// square is this plus the rest position squared) under `spectrum`:
/// `sigma^2 = int |H_d(omega)|^2 S(omega) d omega`, `H_d = [(K_s - omega^2 M + i omega C_s)^-1
/// f]_d` the FE frequency response of the state at rest `s` (free flight, or the preloaded faces
/// engaged) to the signal's load vector `f` ([`crate::integrate::signal`]), by composite Simpson
/// on `panels` panels over the spectrum's support (refined where `S` has kinks: each table
/// interval separately).
///
/// # Errors
/// [`ModelError::Linalg`] if the dynamic stiffness is singular on the grid.
pub fn linear_variance(
    sys: &System,
    spectrum: &Spectrum,
    dof: usize,
    panels: usize,
) -> Result<f64, ModelError> {
    let n = sys.ndof();
    // The state at rest: the static equilibrium's under a constant load, else at x = 0.
    let rest = match &sys.constant {
        Some(c) => sys.faces_of(c.rest.as_slice()),
        None => sys.faces_of(&vec![0.0; n]),
    };
    let k = sys.stiffness_in(rest);
    let c = sys.damping_in(rest);
    let load = crate::integrate::signal::signal_load_vector(sys);
    let h2 = |w: f64| -> Result<f64, ModelError> {
        // With the stops fixed in space the base adds `a K r d + a C r d'`, `d = s / omega^2`
        // line by line (`d'' = -s`, [`synthesize_base`]).
        let f = match &sys.base_strain {
            None => DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(load[i], 0.0)),
            Some(bs) => DVector::from_fn(n, |i, _| {
                Complex::new(load[i] + bs.kr[i] / (w * w), -sys.base_sin[i] / w)
            }),
        };
        let d = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            Complex::new(k[(i, j)] - w * w * sys.mass[(i, j)], w * c[(i, j)])
        });
        let x = d
            .lu()
            .solve(&f)
            .ok_or_else(|| ModelError::Linalg("dynamic stiffness is singular".into()))?;
        Ok(x[dof].norm_sqr() * spectrum.density(w))
    };
    let edges: Vec<f64> = match spectrum {
        Spectrum::Band { lo, hi, .. } => vec![*lo, *hi],
        Spectrum::Table { omega, .. } => omega.clone(),
    };
    let span = edges[edges.len() - 1] - edges[0];
    let mut total = 0.0;
    for e in edges.windows(2) {
        let m = (((e[1] - e[0]) / span * panels as f64).ceil() as usize).max(2);
        let m = m + m % 2;
        let dx = (e[1] - e[0]) / m as f64;
        // Inside the interval: the density is continuous there (end values taken from inside).
        let inner = |i: usize| e[0] + dx * i as f64;
        let mut sum = 0.0;
        for i in 0..=m {
            let w = inner(i).clamp(e[0] + 1e-12 * dx, e[1] - 1e-12 * dx);
            let wt = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += wt * h2(w)?;
        }
        total += sum * dx / 3.0;
    }
    Ok(total)
}
