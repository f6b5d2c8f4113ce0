//! One long run under a random load: the synthesis of the load ([`super::synthesize`]), the
//! correlation time of the free state ([`correlation_time`]), the exact integration of the
//! sampled signal and the statistics of the run ([`long_run_recording`]): [`sample_run`], the
//! run of the `random` task and of every Monte Carlo sample ([`super::study`]); and the
//! batch-averaged displacement PSD of a recorded run ([`batch_psd`]).

use super::stats::{correlation_time, long_run_recording, LongRun, BATCHES};
use super::{sample_step, synthesize, synthesize_base, RandomError, Spectrum};
use crate::integrate::exact::ExactIntegrator;
use crate::integrate::State;
use crate::model::{InvalidValue, ModelConfig};
use serde::Serialize;
use std::sync::Arc;

/// The frequency that sets the integrator's period `T` (the unit of [`crate::integrate::Time`])
/// under a signal load: `0.1 sqrt 2`, below the fundamental of both models and irrational to it,
/// so the (unused) harmonic tables never meet a resonance. Results do not depend on it beyond
/// round-off.
pub const TIME_UNIT_OMEGA: f64 = 0.1 * std::f64::consts::SQRT_2;

/// One long run of the `random` task's kind: the statistics and what set them up.
#[derive(Debug, Clone)]
pub struct SampleRun {
    /// The statistics ([`crate::random::stats::long_run_recording`]).
    pub run: LongRun,
    /// The model built.
    pub sys: crate::model::System,
    /// Sample step `h` of the load (tau).
    pub sample_step: f64,
    /// Number of load samples.
    pub load_samples: usize,
}

/// One long run on the model `cfg` under `spectrum` with the load seed `seed`: from rest, a
/// transient of `transient_factor tau_c`, then [`BATCHES`] batches of `batch_factor tau_c`
/// (`tau_c` the correlation time, [`correlation_time`]); with `record`, the contact node's
/// displacement at every sample time is kept ([`LongRun::trace`]). The settings are not
/// range-checked here (the tasks do it); at most [`super::MAX_LOAD_SAMPLES`] load samples.
///
/// # Errors
/// [`RandomError::Model`] for a model that does not build, [`RandomError::Invalid`] for more
/// than [`super::MAX_LOAD_SAMPLES`] load samples (key `batch_factor`) or a spectrum the synthesis refuses,
/// [`RandomError::Integrate`] for an integration failure.
pub fn sample_run(
    cfg: &ModelConfig,
    spectrum: &Spectrum,
    seed: u64,
    batch_factor: f64,
    transient_factor: f64,
    points_per_period: usize,
    record: bool,
) -> Result<SampleRun, RandomError> {
    let sys = cfg.build()?;
    let mut integ = ExactIntegrator::new(&sys, TIME_UNIT_OMEGA)?;
    let tau_c = correlation_time(&mut integ)?;
    let batch = batch_factor * tau_c;
    let transient = transient_factor * tau_c;
    let duration = transient + batch * BATCHES as f64;
    let h = sample_step(spectrum, points_per_period);
    // The synthesis takes `duration + 2 h` and two samples of slack, rounded up: 5 steps.
    if duration / h + 5.0 > super::MAX_LOAD_SAMPLES as f64 {
        return Err(RandomError::Invalid(InvalidValue::new(
            "batch_factor",
            batch_factor,
            format!(
                "at most 2^24 load samples (a sample's load within 384 MiB): (transient_factor + 20 batch_factor) tau_c / h with tau_c = {tau_c:e}, h = {h:e}"
            ),
        )));
    }
    // One step of slack so that the last batch never runs past the last sample.
    let sig = synthesize(spectrum, seed, duration + 2.0 * h, points_per_period)?;
    let load_samples = sig.samples().len();
    // With the stops fixed in space the base moves by `a d(tau)`, `d'' = -s`: its own history,
    // of the same draws (`integrate::signal`, "A moving base with the stops fixed in space").
    let base = if sys.base_strain.is_some() {
        let d = synthesize_base(spectrum, seed, duration + 2.0 * h, points_per_period)?;
        Some(Arc::new(d))
    } else {
        None
    };
    let mut integ = integ.with_signal_and_base(Arc::new(sig), base)?;
    let dof = record.then_some(sys.sites[0].dof);
    let run = long_run_recording(
        &mut integ,
        State::at_rest(&sys),
        transient,
        batch,
        BATCHES,
        dof,
    )?;
    Ok(SampleRun {
        run,
        sys,
        sample_step: h,
        load_samples,
    })
}

/// The displacement PSD of a long run: the Hann periodogram of [`crate::spectrum::psd`]
/// averaged over the batches (Welch's method with the batches as segments, no overlap: 20
/// segments give a relative scatter of about `1 / sqrt(20) = 22 %` per bin), then averaged over
/// groups of consecutive bins (the integral kept) to at most [`PSD_POINTS`] points up to
/// `1.5 omega_max` of the load spectrum.
#[derive(Debug, Clone, Serialize)]
pub struct RunPsd {
    /// Centre frequencies (dimensionless angular frequency, like omega).
    pub frequency: Vec<f64>,
    /// Power per unit of dimensionless angular frequency (units X0^2).
    pub power: Vec<f64>,
    /// The frequency of the largest power.
    pub peak_frequency: f64,
    /// `sum power dnu` over the whole periodogram (all bins): the mean square of the windowed,
    /// mean-removed batches (Parseval), close to the RMS^2 of the contact node.
    pub integrated: f64,
}

/// Points of the reported PSD (see [`RunPsd`]).
pub const PSD_POINTS: usize = 400;

/// The batch-averaged PSD of `trace` (one vector per batch, samples `h` apart, tau) up to the
/// frequency `top` (dimensionless angular frequency) ([`RunPsd`]).
///
/// # Errors
/// [`RandomError::Invalid`] (key `batch_factor`) when a batch has fewer than 4 samples, (key
/// `batches`) when there is no batch.
pub fn batch_psd(trace: &[Vec<f64>], h: f64, top: f64) -> Result<RunPsd, RandomError> {
    let len = trace.iter().map(Vec::len).min().unwrap_or(0);
    let mut sum: Option<crate::spectrum::Psd> = None;
    for b in trace {
        let p = crate::spectrum::psd(&b[..len], h).map_err(|e| {
            RandomError::Invalid(InvalidValue::new("batch_factor", e.value, e.allowed))
        })?;
        match &mut sum {
            None => sum = Some(p),
            Some(s) => {
                for (a, x) in s.power.iter_mut().zip(&p.power) {
                    *a += x;
                }
            }
        }
    }
    let Some(mut s) = sum else {
        return Err(RandomError::Invalid(InvalidValue::new(
            "batches",
            0,
            "at least one batch",
        )));
    };
    let nb = trace.len() as f64;
    for a in &mut s.power {
        *a /= nb;
    }
    let integrated = s.power.iter().sum::<f64>() * s.dnu;
    let keep = s.frequency.iter().take_while(|&&f| f <= top).count().max(1);
    let group = keep.div_ceil(PSD_POINTS).max(1);
    let (mut frequency, mut power) = (Vec::new(), Vec::new());
    for c in (0..keep).step_by(group) {
        let e = (c + group).min(keep);
        let m = (e - c) as f64;
        frequency.push(s.frequency[c..e].iter().sum::<f64>() / m);
        power.push(s.power[c..e].iter().sum::<f64>() / m);
    }
    let peak = power
        .iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &p)| if p > b.1 { (i, p) } else { b },
        )
        .0;
    Ok(RunPsd {
        peak_frequency: frequency[peak],
        frequency,
        power,
        integrated,
    })
}
