//! The displacement power spectral density of the paper's Fig. 6: a Hann-windowed one-sided
//! periodogram (realfft), power per unit of dimensionless angular frequency (the unit of omega),
//! normalised so that Parseval's identity holds to round-off. The `psd` task that samples the
//! contact node and reports the peaks is `scene::psd`.

use serde::Serialize;

/// Why [`psd`] refused its input: the quantity, the value given and what is allowed (the scene
/// layer reports it as an invalid value of that key).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid value {value} for `{key}`: allowed {allowed}")]
pub struct SpectrumError {
    /// `samples` or `dtau`.
    pub key: &'static str,
    /// The value given.
    pub value: String,
    /// The allowed range.
    pub allowed: String,
}

fn bad(key: &'static str, value: impl ToString, allowed: impl Into<String>) -> SpectrumError {
    SpectrumError {
        key,
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// A one-sided power spectral density.
#[derive(Debug, Clone, Serialize)]
pub struct Psd {
    /// Dimensionless angular frequencies `nu_k = 2 pi k / (N dtau)`, `k = 0..=N/2`, in units of
    /// omega0 (the forcing appears at `nu = omega`).
    pub frequency: Vec<f64>,
    /// Power per unit of `nu` (units of X0^2 per unit of dimensionless angular frequency).
    pub power: Vec<f64>,
    /// Bin width `dnu = 2 pi / (N dtau)`.
    pub dnu: f64,
    /// Mean square of the windowed, mean-removed signal, `sum (w x)^2 / sum w^2`.
    pub mean_square: f64,
    /// `sum_k power_k dnu`: equals `mean_square` to round-off (Parseval).
    pub integrated: f64,
    /// The removed mean of the signal.
    pub mean: f64,
}

/// Displacement PSD of samples `x` spaced `dtau`: mean removed, Hann window
/// `w_n = sin^2(pi n / N)` (periodic form), real FFT `X_k`, one-sided
/// `P_k = s_k dtau |X_k|^2 / (2 pi sum w^2)`, `s_k = 2` except `s_0 = s_{N/2} = 1`.
/// With this normalization `sum_k P_k dnu = sum (w x)^2 / sum w^2` exactly (Parseval), which for
/// a sine of amplitude A spread over its peak bins gives the power A^2 / 2.
///
/// # Errors
/// [`SpectrumError`] for fewer than 4 samples, non-finite samples or `dtau <= 0`.
pub fn psd(x: &[f64], dtau: f64) -> Result<Psd, SpectrumError> {
    let n = x.len();
    if n < 4 {
        return Err(bad("samples", n, "at least 4 samples"));
    }
    if !(dtau.is_finite() && dtau > 0.0) {
        return Err(bad("dtau", dtau, "a finite number > 0"));
    }
    if x.iter().any(|z| !z.is_finite()) {
        return Err(bad("samples", "non-finite", "finite samples"));
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|i| (std::f64::consts::PI * i as f64 / n as f64).sin().powi(2))
        .collect();
    let sw2: f64 = w.iter().map(|a| a * a).sum();
    let mut input: Vec<f64> = x.iter().zip(&w).map(|(a, b)| (a - mean) * b).collect();
    let msq = input.iter().map(|a| a * a).sum::<f64>() / sw2;
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(n);
    let mut spec = r2c.make_output_vec();
    r2c.process(&mut input, &mut spec)
        .map_err(|e| bad("samples", n, format!("a length the FFT accepts ({e})")))?;
    let dnu = std::f64::consts::TAU / (n as f64 * dtau);
    let c = dtau / (std::f64::consts::TAU * sw2);
    let power: Vec<f64> = spec
        .iter()
        .enumerate()
        .map(|(k, z)| {
            // One-sided: the bins k and N - k are folded, except k = 0 and (even N) k = N/2.
            let s = if k == 0 || (n % 2 == 0 && k == n / 2) {
                1.0
            } else {
                2.0
            };
            s * c * z.norm_sqr()
        })
        .collect();
    let integrated = power.iter().sum::<f64>() * dnu;
    let frequency = (0..power.len()).map(|k| k as f64 * dnu).collect();
    Ok(Psd {
        frequency,
        power,
        dnu,
        mean_square: msq,
        integrated,
        mean,
    })
}
