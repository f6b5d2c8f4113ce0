//! `random`: one long run under a stationary Gaussian load from a one-sided PSD
//! ([`crate::random`]), integrated exactly as a sampled signal ([`crate::random::run`]), and its
//! statistics ([`crate::random::stats`]): RMS per degree of freedom, impact rate and mean work-rate per face
//! with 95 % batch-means intervals, histograms of impact velocities and peak contact forces
//! (`docs/random.md`, `docs/scenes.md`).

use super::report::{check_outputs, line, report, Outputs, Run};
use super::SceneError;
use crate::model::ModelConfig;
use crate::random::run::{batch_psd, sample_run, RunPsd, SampleRun};
use crate::random::stats::{Estimate, Histogram, BATCHES};
use crate::random::{linear_variance, RandomError, Spectrum};
use serde::{Deserialize, Serialize};

/// Shortest batch of the `random` task, in correlation times: 5. Neighbouring batch means of
/// `x^2` correlate by `rho_1 ~ tau_c / (4 L)` (the envelope of a lightly damped response decays
/// at `2 / tau_c`), which leaves the grand mean's spread `sqrt(1 + 2 rho_1)` wider than the
/// batch-means interval assumes: 5 % at `L = 5 tau_c` (a nominal 95 % interval covers 93.9 %),
/// 29 % at `L = tau_c` (measured on the s.d.o.f.: 81 % of 200 seeds; docs/random.md, section
/// 3).
pub const BATCH_FACTOR_MIN: f64 = 5.0;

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
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct RandomTask {
    /// The one-sided PSD of the load multiplier (`{"kind": "band", "lo", "hi", "rms"}` or
    /// `{"kind": "table", "omega": [...], "density": [...]}`; dimensionless angular frequency).
    /// The command line builds it from `--band` and `--rms` or `--spectrum-file` (the value
    /// here is a placeholder it replaces).
    #[cfg_attr(
        feature = "cli",
        arg(skip = Spectrum::Band { lo: 0.0, hi: 0.0, rms: 0.0 })
    )]
    pub spectrum: Spectrum,
    /// Seed of the synthesis.
    #[serde(default = "default_seed")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_seed(), allow_negative_numbers = true)
    )]
    pub seed: u64,
    /// Batch length in correlation times tau_c (20 batches), in [5, 1e4]; the run takes at most
    /// 2^24 load samples, (transient_factor + 20 batch_factor) tau_c / h with h = 2 pi /
    /// (points_per_period omega_max): the load's memory within 384 MiB
    /// (`random::MAX_LOAD_SAMPLES`).
    #[serde(default = "default_batch_factor")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_batch_factor(), allow_negative_numbers = true)
    )]
    pub batch_factor: f64,
    /// Transient discarded first, in correlation times, in [0, 1e4].
    #[serde(default = "default_transient_factor")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_transient_factor(), allow_negative_numbers = true)
    )]
    pub transient_factor: f64,
    /// Load samples per period of the highest frequency, 4..=1000.
    #[serde(default = "default_ppp")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_ppp()))]
    pub points_per_period: usize,
    /// Histogram bins, 1..=1000.
    #[serde(default = "default_bins")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_bins()))]
    pub bins: usize,
    /// Write the histograms (CSV: site,quantity,lo,hi,count).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Write the figures PREFIX-impacts.svg, PREFIX-forces.svg (histograms of the impact
    /// velocity and the peak contact force) and PREFIX-psd.svg (displacement PSD of the
    /// contact node).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_name = "PREFIX"))]
    pub svg: Option<String>,
}

impl RandomTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.spectrum.validate().map_err(scene_error)?;
        let bf = self.batch_factor;
        if !(bf.is_finite() && (BATCH_FACTOR_MIN..=1e4).contains(&bf)) {
            return Err(SceneError::invalid(
                "batch_factor",
                bf,
                "a number in [5, 1e4] (shorter batches correlate: the 95 % interval would cover less, 81 % of seeds at 1; docs/random.md)",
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

/// One face's statistics in the report.
#[derive(Debug, Clone, Serialize)]
pub struct FaceReport {
    /// Which face: site 1 (`+x1`) or 2 (`-x2`) of the paper's rod, the face of any other model.
    #[serde(flatten)]
    pub tag: crate::model::FaceTag,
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
    /// Every face (site 1 then site 2 for the paper's rod).
    pub faces: Vec<FaceReport>,
    /// Displacement PSD of the contact node ([`crate::random::run::batch_psd`]).
    pub psd: RunPsd,
    /// CSV text.
    #[serde(skip)]
    pub csv: Option<String>,
    /// The figures `(suffix, SVG text)`.
    #[serde(skip)]
    pub svg: Vec<(String, String)>,
}

/// A histogram as a staircase line (for [`crate::plot::Figure`]).
pub fn histogram_line(h: &Histogram) -> Vec<(f64, f64)> {
    let mut pts = Vec::with_capacity(2 * h.counts.len() + 2);
    pts.push((h.edges[0], 0.0));
    for (i, &n) in h.counts.iter().enumerate() {
        pts.push((h.edges[i], n as f64));
        pts.push((h.edges[i + 1], n as f64));
    }
    pts.push((h.edges[h.counts.len()], 0.0));
    pts
}

fn random_svgs(r: &RandomReport) -> Result<Vec<(String, String)>, SceneError> {
    use crate::plot::{render_svg, Figure, Series, Style};
    let hist_fig = |title: &str, xlabel: &str, pick: &dyn Fn(&FaceReport) -> &Histogram| {
        let series = r
            .faces
            .iter()
            .enumerate()
            .map(|(i, f)| Series {
                points: histogram_line(pick(f)),
                style: if i % 2 == 0 {
                    Style::Solid
                } else {
                    Style::Dashed
                },
                color: i + 1,
                label: format!("{} ({} impacts)", f.tag.name, f.impacts),
            })
            .collect();
        Figure::new(title, xlabel, "count", series)
    };
    let psd = {
        let mut f = Figure::new(
            format!("displacement PSD of the contact node, seed {}", r.seed),
            "omega",
            "PSD (X0^2 per unit omega)",
            vec![Series {
                points: r
                    .psd
                    .frequency
                    .iter()
                    .copied()
                    .zip(r.psd.power.iter().copied())
                    .collect(),
                style: Style::Solid,
                color: 0,
                label: String::new(),
            }],
        );
        f.log_y = true;
        f
    };
    let figs = [
        (
            "impacts",
            hist_fig("impact velocities", "|v_c| at impact", &|f| {
                &f.impact_velocity
            }),
        ),
        (
            "forces",
            hist_fig("peak contact forces", "k_c d_max", &|f| &f.peak_force),
        ),
        ("psd", psd),
    ];
    figs.into_iter()
        .map(|(name, fig)| {
            render_svg(&fig)
                .map(|t| (name.to_string(), t))
                .map_err(|e| SceneError::Io {
                    path: "svg".into(),
                    message: e.to_string(),
                })
        })
        .collect()
}

/// Run the `random` task.
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_random(cfg: &ModelConfig, t: &RandomTask) -> Result<RandomReport, crate::Error> {
    t.validate()?;
    let SampleRun {
        run,
        sys,
        sample_step: h,
        load_samples,
    } = sample_run(
        cfg,
        &t.spectrum,
        t.seed,
        t.batch_factor,
        t.transient_factor,
        t.points_per_period,
        true,
    )
    .map_err(crate::Error::from)?;
    let (tau_c, transient, batch) = (run.correlation_time, run.transient, run.batch_length);
    let c = sys.sites[0].dof;
    // The run's RMS is about the undeformed axis, so under a constant load the linear reference
    // is the static deflection and the fluctuation about it together.
    let rest = sys.constant.as_ref().map_or(0.0, |k| k.rest[c]);
    let linear = (linear_variance(&sys, &t.spectrum, c, 100_000)? + rest * rest).sqrt();
    let faces: Vec<FaceReport> = run
        .faces
        .iter()
        .map(|f| FaceReport {
            tag: f.tag.clone(),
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
                    let site = match (f.tag.site, f.tag.face) {
                        (Some(k), _) => k.to_string(),
                        (None, Some(id)) => id.to_string(),
                        _ => String::new(),
                    };
                    let _ = writeln!(
                        s,
                        "{site},{name},{:.10e},{:.10e},{n}",
                        hist.edges[i],
                        hist.edges[i + 1]
                    );
                }
            }
        }
        s
    });
    let top = 1.5 * t.spectrum.support().1;
    let psd = batch_psd(&run.trace, h, top).map_err(crate::Error::from)?;
    let mut r = RandomReport {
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
        psd,
        csv,
        svg: Vec::new(),
    };
    check_finite(&r).map_err(crate::Error::from)?;
    if t.svg.is_some() {
        r.svg = random_svgs(&r)?;
    }
    Ok(r)
}

/// Every number of the report is finite (inside the bounded inputs an overflow is a numerical
/// failure, exit 3, never an `inf` or `NaN` printed).
///
/// # Errors
/// [`RandomError::NonFinite`] naming the first statistic that is not.
fn check_finite(r: &RandomReport) -> Result<(), RandomError> {
    let bad = |what: String, value: f64| Err(RandomError::NonFinite { what, value });
    let est = |what: String, e: &Estimate| {
        for v in [e.mean, e.lo, e.hi, e.lag1] {
            if !v.is_finite() {
                return bad(what, v);
            }
        }
        Ok(())
    };
    for (i, e) in r.rms.iter().enumerate() {
        est(format!("RMS of degree of freedom {i}"), e)?;
    }
    for f in &r.faces {
        est(format!("impact rate of {}", f.tag.name), &f.impact_rate)?;
        est(format!("work-rate of {}", f.tag.name), &f.work_rate)?;
        let hists = [&f.impact_velocity, &f.peak_force];
        if let Some(v) = hists.iter().flat_map(|h| &h.edges).find(|v| !v.is_finite()) {
            return bad(format!("histogram of {}", f.tag.name), *v);
        }
    }
    let psd = std::iter::once(r.psd.integrated).chain(r.psd.power.iter().copied());
    for (what, v) in [
        (
            "linear RMS of the contact node".to_string(),
            r.linear_rms_contact,
        ),
        ("load variance".to_string(), r.load_variance),
    ]
    .into_iter()
    .chain(psd.map(|v| ("displacement PSD".to_string(), v)))
    {
        if !v.is_finite() {
            return bad(what, v);
        }
    }
    Ok(())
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
    line!(
        out,
        "contact node PSD: peak at omega {:.4}, integral {:.6e}",
        r.psd.peak_frequency,
        r.psd.integrated
    );
    for f in &r.faces {
        line!(
            out,
            "{}: {} impacts, rate {}, work-rate {}",
            f.tag.name,
            f.impacts,
            est(&f.impact_rate),
            est(&f.work_rate)
        );
    }
    out
}
report!(RandomReport, text);

/// The figure files of `svg = PREFIX`: `PREFIX-impacts.svg`, `PREFIX-forces.svg`,
/// `PREFIX-psd.svg`.
pub fn svg_paths(prefix: Option<&str>) -> Vec<String> {
    prefix
        .map(|p| {
            ["impacts", "forces", "psd"]
                .iter()
                .map(|n| format!("{p}-{n}.svg"))
                .collect()
        })
        .unwrap_or_default()
}

/// Run the `random` task (a progress bar over its batches unless `quiet`) and prepare its CSV
/// and figures.
///
/// # Errors
/// As [`run_random`]; an output directory that does not exist before any work.
pub fn prepare(cfg: &ModelConfig, task: &RandomTask, quiet: bool) -> Result<Run, crate::Error> {
    task.validate()?;
    let figs = svg_paths(task.svg.as_deref());
    let mut paths: Vec<Option<&str>> = vec![task.csv.as_deref()];
    paths.extend(figs.iter().map(|p| Some(p.as_str())));
    check_outputs(&paths)?;
    let r = {
        let _bar = crate::files::progress::Progress::fraction("the random run's batches", quiet);
        run_random(cfg, task)?
    };
    let mut out = Outputs::default();
    out.add(task.csv.as_ref(), r.csv.as_ref());
    for (path, (_, text)) in figs.iter().zip(&r.svg) {
        out.add(Some(path), Some(text));
    }
    Ok(Run::new(r, out))
}
