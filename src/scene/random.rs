//! `random`: one long run under a stationary Gaussian load from a one-sided PSD
//! ([`crate::random`]), integrated exactly as a sampled signal, and its statistics
//! ([`crate::random::stats`]): RMS per degree of freedom, impact rate and mean work-rate per face
//! with 95 % batch-means intervals, histograms of impact velocities and peak contact forces
//! (`docs/random.md`, `docs/scenes.md`).

use super::report::{check_outputs, line, report, Outputs, Run};
use super::SceneError;
use crate::integrate::exact::ExactIntegrator;
use crate::integrate::State;
use crate::model::ModelConfig;
use crate::random::stats::{correlation_time, long_run, Estimate, Histogram, LongRun, BATCHES};
use crate::random::{linear_variance, sample_step, synthesize, RandomError, Spectrum};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The frequency that sets the integrator's period `T` (the unit of [`crate::integrate::Time`])
/// under a signal load: `0.1 sqrt 2`, below the fundamental of both models and irrational to it,
/// so the (unused) harmonic tables never meet a resonance. Results do not depend on it beyond
/// round-off.
pub const TIME_UNIT_OMEGA: f64 = 0.1 * std::f64::consts::SQRT_2;

fn default_seed() -> u64 {
    0
}
fn default_batch_factor() -> f64 {
    20.0
}
fn default_transient_factor() -> f64 {
    5.0
}
fn default_ppp() -> usize {
    crate::random::POINTS_PER_PERIOD
}
fn default_bins() -> usize {
    30
}

/// `random`: the settings of one long run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomTask {
    /// The one-sided PSD of the load multiplier (`{"kind": "band", "lo", "hi", "rms"}` or
    /// `{"kind": "table", "omega": [...], "density": [...]}`; dimensionless angular frequency).
    pub spectrum: Spectrum,
    /// Seed of the synthesis (default 0).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Batch length in correlation times `tau_c` (default 20), in `[1, 1e4]`.
    #[serde(default = "default_batch_factor")]
    pub batch_factor: f64,
    /// Transient discarded first, in correlation times (default 5), in `[0, 1e4]`.
    #[serde(default = "default_transient_factor")]
    pub transient_factor: f64,
    /// Samples per period of the spectrum's highest frequency (default 20), `4..=1000`.
    #[serde(default = "default_ppp")]
    pub points_per_period: usize,
    /// Histogram bins (default 30), `1..=1000`.
    #[serde(default = "default_bins")]
    pub bins: usize,
    /// Write the histograms here (`site,quantity,lo,hi,count`).
    #[serde(default)]
    pub csv: Option<String>,
}

impl RandomTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.spectrum.validate().map_err(scene_error)?;
        let bf = self.batch_factor;
        if !(bf.is_finite() && (1.0..=1e4).contains(&bf)) {
            return Err(SceneError::invalid(
                "batch_factor",
                bf,
                "a number in [1, 1e4]",
            ));
        }
        let tf = self.transient_factor;
        if !(tf.is_finite() && (0.0..=1e4).contains(&tf)) {
            return Err(SceneError::invalid(
                "transient_factor",
                tf,
                "a number in [0, 1e4]",
            ));
        }
        if !(4..=1000).contains(&self.points_per_period) {
            return Err(SceneError::invalid(
                "points_per_period",
                self.points_per_period,
                "an integer in 4..=1000",
            ));
        }
        if !(1..=1000).contains(&self.bins) {
            return Err(SceneError::invalid(
                "bins",
                self.bins,
                "an integer in 1..=1000",
            ));
        }
        Ok(())
    }
}

fn scene_error(e: RandomError) -> SceneError {
    match e {
        RandomError::Invalid(v) => SceneError::InvalidValue(v),
        other => SceneError::invalid("spectrum", other.to_string(), "a spectrum the model takes"),
    }
}

fn crate_error(e: RandomError) -> crate::Error {
    match e {
        RandomError::Invalid(v) => SceneError::InvalidValue(v).into(),
        RandomError::Integrate(e) => e.into(),
        RandomError::Model(e) => e.into(),
    }
}

/// One face's statistics in the report.
#[derive(Debug, Clone, Serialize)]
pub struct FaceReport {
    /// Site 1 (`+x1`) or 2 (`-x2`).
    pub site: u8,
    /// Impacts over the measured time.
    pub impacts: u64,
    /// Impacts per unit tau, with the 95 % interval.
    pub impact_rate: Estimate,
    /// Mean work-rate `<w>` (units `k_c X0^2` per unit tau, eq. 9), with the 95 % interval.
    pub work_rate: Estimate,
    /// Histogram of `|v_c|` at impact.
    pub impact_velocity: Histogram,
    /// Histogram of the peak contact force `k_c d_max` of each contact phase (dimensionless).
    pub peak_force: Histogram,
}

/// Report of the `random` task.
#[derive(Debug, Clone, Serialize)]
pub struct RandomReport {
    /// The seed.
    pub seed: u64,
    /// `Var s = int S d omega` of the spectrum.
    pub load_variance: f64,
    /// Sample step `h` of the load (tau).
    pub sample_step: f64,
    /// Number of load samples.
    pub load_samples: usize,
    /// Correlation time `tau_c = 1 / min |Re lambda|` of the free state.
    pub correlation_time: f64,
    /// Transient discarded (tau).
    pub transient: f64,
    /// Batch length (tau).
    pub batch_length: f64,
    /// Number of batches.
    pub batches: usize,
    /// Measured time (tau).
    pub duration: f64,
    /// Contact degree of freedom.
    pub contact_dof: usize,
    /// RMS of each degree of freedom's displacement (units X0), with 95 % intervals.
    pub rms: Vec<Estimate>,
    /// RMS of the contact node's displacement without contact, `sqrt(int |H_c|^2 S)` from the FE
    /// frequency response (the linear reference).
    pub linear_rms_contact: f64,
    /// Site 1 then site 2.
    pub faces: Vec<FaceReport>,
    /// CSV text.
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Run the `random` task.
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_random(cfg: &ModelConfig, t: &RandomTask) -> Result<RandomReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let integ = ExactIntegrator::new(&sys, TIME_UNIT_OMEGA)?;
    let tau_c = correlation_time(&integ)?;
    let batch = t.batch_factor * tau_c;
    let transient = t.transient_factor * tau_c;
    let duration = transient + batch * BATCHES as f64;
    let h = sample_step(&t.spectrum, t.points_per_period);
    if duration / h > (1u64 << 27) as f64 {
        return Err(SceneError::invalid(
            "batch_factor",
            t.batch_factor,
            format!(
                "at most 2^27 load samples: (transient_factor + 20 batch_factor) tau_c / h with tau_c = {tau_c:e}, h = {h:e}"
            ),
        )
        .into());
    }
    // One step of slack so that the last batch never runs past the last sample.
    let sig = synthesize(&t.spectrum, t.seed, duration + 2.0 * h, t.points_per_period)
        .map_err(crate_error)?;
    let load_samples = sig.samples().len();
    let mut integ = integ.with_signal(Arc::new(sig))?;
    let run: LongRun = long_run(&mut integ, State::at_rest(&sys), transient, batch, BATCHES)?;
    let c = sys.contact.dof;
    let linear = linear_variance(&sys, &t.spectrum, c, 100_000)?.sqrt();
    let faces: Vec<FaceReport> = run
        .faces
        .iter()
        .map(|f| FaceReport {
            site: f.site,
            impacts: f.impacts,
            impact_rate: f.impact_rate,
            work_rate: f.work_rate,
            impact_velocity: Histogram::of(&f.impact_velocities, t.bins),
            peak_force: Histogram::of(&f.peak_forces, t.bins),
        })
        .collect();
    let csv = t.csv.as_ref().map(|_| {
        use std::fmt::Write;
        let mut s = String::from("site,quantity,lo,hi,count\n");
        for f in &faces {
            for (name, hist) in [
                ("impact_velocity", &f.impact_velocity),
                ("peak_force", &f.peak_force),
            ] {
                for (i, n) in hist.counts.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "{},{name},{:.10e},{:.10e},{n}",
                        f.site,
                        hist.edges[i],
                        hist.edges[i + 1]
                    );
                }
            }
        }
        s
    });
    Ok(RandomReport {
        seed: t.seed,
        load_variance: t.spectrum.variance(),
        sample_step: h,
        load_samples,
        correlation_time: tau_c,
        transient,
        batch_length: batch,
        batches: BATCHES,
        duration: batch * BATCHES as f64,
        contact_dof: c,
        rms: run.rms,
        linear_rms_contact: linear,
        faces,
        csv,
    })
}

fn est(e: &Estimate) -> String {
    format!(
        "{:.6e} [{:.6e}, {:.6e}] (lag-1 {:.2})",
        e.mean, e.lo, e.hi, e.lag1
    )
}

fn text(r: &RandomReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "seed {}: load variance {:.6e}, {} samples at h = {:.6e}; tau_c = {:.6e}, {} batches of {:.6e} after {:.6e}",
        r.seed,
        r.load_variance,
        r.load_samples,
        r.sample_step,
        r.correlation_time,
        r.batches,
        r.batch_length,
        r.transient
    );
    line!(
        out,
        "contact node RMS {} (linear, no contact: {:.6e})",
        est(&r.rms[r.contact_dof]),
        r.linear_rms_contact
    );
    for f in &r.faces {
        line!(
            out,
            "site {}: {} impacts, rate {}, work-rate {}",
            f.site,
            f.impacts,
            est(&f.impact_rate),
            est(&f.work_rate)
        );
    }
    out
}
report!(RandomReport, text);

/// Run the `random` task and prepare its CSV.
///
/// # Errors
/// As [`run_random`]; an output directory that does not exist before any work.
pub fn prepare(cfg: &ModelConfig, task: &RandomTask) -> Result<Run, crate::Error> {
    task.validate()?;
    check_outputs(&[task.csv.as_deref()])?;
    let r = run_random(cfg, task)?;
    let mut out = Outputs::default();
    out.add(task.csv.as_ref(), r.csv.as_ref());
    Ok(Run::new(r, out))
}
