//! `psd`: the displacement PSD of the contact node in steady state (paper Fig. 6), sampled on a
//! grid after a transient; the spectrum itself is [`crate::spectrum::psd`].

use super::checks::check_positive;
use super::report::{check_outputs, line, report, Outputs, Run};
use super::SceneError;
use crate::model::ModelConfig;
use crate::plot::{Figure, Series, Style};
use crate::simulation::{Runner, Schedule, State};
use crate::spectrum::{psd, Psd};
use serde::{Deserialize, Serialize};

/// The most samples of a `psd` run (`periods * samples_per_period`, 5e7): the signal, its
/// window and FFT within `scene::memory::PSD_ITEM_BYTES` each.
pub const MAX_SAMPLES: u64 = 50_000_000;

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

fn default_psd_spp() -> u32 {
    64
}
fn default_psd_transient() -> u64 {
    500
}

/// `psd`: the displacement PSD of the contact node at `omega` over `periods` periods after a
/// transient (Fig. 6).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct PsdTask {
    /// Forcing frequency (> 0).
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: f64,
    /// Forcing periods analysed, 4..=1e6.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub periods: u64,
    /// Forcing periods discarded first, 0..=1e8.
    #[serde(default = "default_psd_transient")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_psd_transient(), allow_negative_numbers = true)
    )]
    pub transient: u64,
    /// Samples per forcing period, 2..=4096 (Nyquist frequency samples-per-period * omega / 2).
    #[serde(default = "default_psd_spp")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_psd_spp(), allow_negative_numbers = true)
    )]
    pub samples_per_period: u32,
    /// Upper end of the plotted frequency axis (default 10 omega; the CSV has all bins).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub max_frequency: Option<f64>,
    /// Write frequency,psd (CSV).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Write the figure (SVG, log PSD axis).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Node drawn / analysed (default: the contact node; 0 for the s.d.o.f.).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub node: Option<usize>,
}

impl PsdTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_positive("omega", self.omega)?;
        if !(4..=1_000_000).contains(&self.periods) {
            return Err(bad("periods", self.periods, "an integer in 4..=1000000"));
        }
        if self.transient > 100_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=100000000",
            ));
        }
        if !(2..=4096).contains(&self.samples_per_period) {
            return Err(bad(
                "samples_per_period",
                self.samples_per_period,
                "an integer in 2..=4096",
            ));
        }
        if self.periods * self.samples_per_period as u64 > MAX_SAMPLES {
            return Err(bad(
                "periods",
                self.periods,
                "at most 5e7 samples (periods * samples_per_period)",
            ));
        }
        if let Some(f) = self.max_frequency {
            check_positive("max_frequency", f)?;
        }
        Ok(())
    }
}

/// A local maximum of the PSD.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Peak {
    /// Frequency (units of omega0).
    pub frequency: f64,
    /// Frequency over omega (harmonic number for a periodic response).
    pub over_omega: f64,
    /// PSD value at the peak.
    pub power: f64,
}

/// Report of the `psd` task.
#[derive(Debug, Clone, Serialize)]
pub struct PsdReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Number of samples N.
    pub samples: usize,
    /// Sample spacing in tau (`T / samples_per_period`).
    pub dtau: f64,
    /// Frequency resolution `dnu = omega / periods`.
    pub dnu: f64,
    /// Window.
    pub window: &'static str,
    /// Removed mean of `x_c`.
    pub mean: f64,
    /// Mean square of the windowed signal.
    pub mean_square: f64,
    /// `sum PSD dnu` (Parseval: equals `mean_square`).
    pub integrated: f64,
    /// The ten largest local maxima, by decreasing power.
    pub peaks: Vec<Peak>,
    /// The spectrum (not serialized; see the CSV).
    #[serde(skip)]
    pub spectrum: Option<Psd>,
    /// SVG text.
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text.
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Run the `psd` task.
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_psd(cfg: &ModelConfig, t: &PsdTask) -> Result<PsdReport, crate::Error> {
    t.validate()?;
    let (sys, c) = super::checks::model_and_reading(cfg, t.node)?;
    let mut integ = Runner::exact(&sys, t.omega)?;
    let tp = integ.period();
    let mut st = State::at_rest(&sys);
    integ.sample(&mut st, t.transient, Schedule::None, |_, _| {}, |_| {})?;
    let m = t.samples_per_period as u64;
    let mut x = Vec::with_capacity((t.periods * m) as usize);
    integ.sample(
        &mut st,
        t.transient + t.periods,
        Schedule::Uniform(m),
        |_, _| {},
        |s| x.push(c.displacement(&s.y)),
    )?;
    report_from_samples(&x, tp / m as f64, t)
}

/// The PSD report of the samples `x` at step `dtau`.
///
/// # Errors
/// Bad input (too few samples) or a figure failure.
pub(crate) fn report_from_samples(
    x: &[f64],
    dtau: f64,
    t: &PsdTask,
) -> Result<PsdReport, crate::Error> {
    let p = psd(x, dtau).map_err(|e| SceneError::invalid(e.key, e.value, e.allowed))?;
    let mut peaks: Vec<Peak> = (1..p.power.len() - 1)
        .filter(|&k| p.power[k] > p.power[k - 1] && p.power[k] >= p.power[k + 1])
        .map(|k| Peak {
            frequency: p.frequency[k],
            over_omega: p.frequency[k] / t.omega,
            power: p.power[k],
        })
        .collect();
    peaks.sort_by(|a, b| b.power.total_cmp(&a.power));
    peaks.truncate(10);
    let svg = match &t.svg {
        Some(_) => {
            Some(
                crate::plot::render_svg(&psd_figure(&p, t)).map_err(|e| SceneError::Io {
                    path: "svg".into(),
                    message: e.to_string(),
                })?,
            )
        }
        None => None,
    };
    let csv = t.csv.as_ref().map(|_| {
        use std::fmt::Write;
        let mut s = String::from("frequency,psd\n");
        for (f, q) in p.frequency.iter().zip(&p.power) {
            let _ = writeln!(s, "{f:.10e},{q:.10e}");
        }
        s
    });
    Ok(PsdReport {
        omega: t.omega,
        samples: x.len(),
        dtau,
        dnu: p.dnu,
        window: "hann",
        mean: p.mean,
        mean_square: p.mean_square,
        integrated: p.integrated,
        peaks,
        spectrum: Some(p),
        svg,
        csv,
    })
}

/// The PSD figure: log PSD against frequency in units of omega0 (Fig. 6).
pub fn psd_figure(p: &Psd, t: &PsdTask) -> Figure {
    let fmax = t.max_frequency.unwrap_or(10.0 * t.omega);
    let pts: Vec<(f64, f64)> = p
        .frequency
        .iter()
        .zip(&p.power)
        .filter(|(f, _)| **f > 0.0 && **f <= fmax)
        .map(|(&f, &q)| (f, q))
        .collect();
    let mut fig = Figure::new(
        format!(
            "Displacement PSD of the contact node, omega = {} ({} periods, Hann window)",
            t.omega, t.periods
        ),
        "frequency / omega0 (dimensionless angular frequency, like omega)",
        "PSD of x (X0^2 per unit frequency)",
        vec![Series {
            points: pts,
            style: Style::Solid,
            color: 0,
            label: String::new(),
        }],
    );
    fig.log_y = true;
    fig.x_range = Some((0.0, fmax));
    fig
}

fn text(r: &PsdReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "omega = {}: {} samples, dtau = {:.6}, dnu = {:.6}, Hann window, mean x = {:.6}",
        r.omega,
        r.samples,
        r.dtau,
        r.dnu,
        r.mean
    );
    line!(
        out,
        "Parseval: mean square {:.9e}, integrated PSD {:.9e}",
        r.mean_square,
        r.integrated
    );
    for p in &r.peaks {
        line!(
            out,
            "  peak at nu = {:.6} ({:.6} omega): {:.6e}",
            p.frequency,
            p.over_omega,
            p.power
        );
    }
    out
}
report!(PsdReport, text);

/// Run the `psd` task and prepare its CSV and figure.
///
/// # Errors
/// As [`run_psd`]; an output directory that does not exist before any work.
pub fn prepare(cfg: &ModelConfig, task: &PsdTask) -> Result<Run, crate::Error> {
    task.validate()?;
    check_outputs(&[task.csv.as_deref(), task.svg.as_deref()])?;
    let r = run_psd(cfg, task)?;
    let mut out = Outputs::default();
    out.add(task.csv.as_ref(), r.csv.as_ref());
    out.add(task.svg.as_ref(), r.svg.as_ref());
    Ok(Run::new(r, out))
}
