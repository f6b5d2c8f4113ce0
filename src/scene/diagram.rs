//! `diagram`: the brute-force bifurcation diagram task (paper Fig. 2) around the sweep of
//! [`crate::sweep`]: its settings, the data document (the `--out` file, the input of `merge`),
//! its CSV, figure and text report.

use super::checks::check_param;
use super::initial::{initial_state_for, InitialState};
use super::report::{check_outputs, line, Outputs, Report, Run};
use super::SceneError;
use crate::continuation::{with_param, Param};
use crate::model::ModelConfig;
use crate::plot::{Figure, Series, Style};
use crate::poincare::SectionKind;
use crate::sweep::{self, model_hash, periodic_windows, DiagramPoint, Shard, Sweep};
use serde::{Deserialize, Serialize};

/// The most kept points of a diagram (`steps * keep`, 1e7): each is held with its text in the
/// document, the CSV and the figure until they are written (`scene::memory::DIAGRAM_ITEM_BYTES`),
/// and the document of 1e7 points (about 18 bytes a point) fits a `merge` input
/// (`files::DOCUMENT_MAX_BYTES`).
pub const MAX_POINTS: usize = 10_000_000;

/// The `format` tag of a diagram data document.
pub const DIAGRAM_FORMAT: &str = "vibroimpact-diagram";
/// The version of the diagram data document (2: `results_hash` added).
pub const DIAGRAM_VERSION: u32 = 2;

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

/// Parse a shard `K/N`.
///
/// # Errors
/// [`SceneError::InvalidValue`] for `shard` unless `1 <= K <= N <= 10000`.
pub fn parse_shard(s: &str) -> Result<Shard, SceneError> {
    Shard::parse(s).ok_or_else(|| {
        bad(
            "shard",
            format!("`{s}`"),
            "K/N with integers 1 <= K <= N <= 10000",
        )
    })
}

fn default_param() -> String {
    "omega".into()
}
fn default_diagram_transient() -> usize {
    800
}
fn default_keep() -> usize {
    200
}

/// `diagram`: a brute-force bifurcation diagram (paper Fig. 2: "for each omega, 200 consecutive
/// impact velocities ... the last of 1000 iterates of the return map, eq. (3)").
///
/// The parameter values are `p_i = from + (to - from) i / (steps - 1)`, `i = 0..steps`
/// (`p_0 = from` for `steps = 1`). For each, the start state (from rest, or with `follow` the
/// final state of the previous value of the same shard; `initial` replaces rest for the first
/// value) is moved onto the section, the map is applied `transient` times, then `keep` more
/// times, each image kept.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct DiagramTask {
    /// omega, or a numeric model key (contact.gap1, sdof.beta, force.amplitude, ...).
    #[serde(default = "default_param")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_param()))]
    pub param: String,
    /// First parameter value.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub from: f64,
    /// Last parameter value (may be below from).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub to: f64,
    /// Number of parameter values (from and to included), 1..=1e6.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub steps: usize,
    /// Forcing frequency when --param is not omega.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: Option<f64>,
    /// Map iterates discarded per value, 0..=1e7.
    #[serde(default = "default_diagram_transient")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_diagram_transient(), allow_negative_numbers = true)
    )]
    pub transient: usize,
    /// Map iterates kept per value, 1..=1e5, and steps * keep <= 1e7.
    #[serde(default = "default_keep")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_keep(), allow_negative_numbers = true)
    )]
    pub keep: usize,
    /// Section: impact (Sigma, keeps v) or time (Sigma_t, keeps x and v).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub section: SectionKind,
    /// Start each value from the previous value's final state (sequential within a shard).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub follow: bool,
    /// Start state instead of rest (default `None`: from rest), the form of the `initial` of
    /// `continue`, `orbit`, `simulate` (the `final` state of a `trajectory` or `simulate` report
    /// works), read at the forcing frequency of the first value. Without `follow` it is used
    /// for the first value `p_0` only (the other values start from rest); with `follow` it
    /// starts the sequence of each shard (the whole sweep: `p_0`), so a sweep can start on a
    /// chosen branch where the first value has several attractors. Part of the sweep's identity
    /// (`merge` checks it). The command line reads it from the `--initial` file.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
    /// Compute only the K-th of N interleaved parts (values i with i mod N = K - 1; needs out).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_name = "K/N"))]
    pub shard: Option<String>,
    /// Worker threads, 1..=16 (default: one per core, at most 16); the output does not depend on it.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub threads: Option<usize>,
    /// Write the data document (JSON; the input of `merge`).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub out: Option<String>,
    /// Write the kept points (CSV).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Write the figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
}

impl DiagramTask {
    /// Check the task's values (without a model: the parameter range is checked against the
    /// model by [`DiagramTask::validate_for`]).
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_inner(None)
    }

    /// Check the task's values and that the model accepts the parameter at `from` and `to`.
    ///
    /// # Errors
    /// As [`DiagramTask::validate`].
    pub fn validate_for(&self, cfg: &ModelConfig) -> Result<(), SceneError> {
        self.validate_inner(Some(cfg))
    }

    fn validate_inner(&self, cfg: Option<&ModelConfig>) -> Result<(), SceneError> {
        if !(1..=1_000_000).contains(&self.steps) {
            return Err(bad("steps", self.steps, "an integer in 1..=1000000"));
        }
        if let (true, Some(w)) = (self.param == "omega", self.omega) {
            return Err(bad(
                "omega",
                w,
                "absent when param = omega (the swept forcing frequency is given by from and to)",
            ));
        }
        check_param(
            cfg,
            "param",
            &self.param,
            self.omega,
            &[("from", self.from), ("to", self.to)],
        )?;
        if self.steps > 1 && self.to == self.from {
            return Err(bad("to", self.to, "a number != from when steps > 1"));
        }
        if self.transient > 10_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=10000000",
            ));
        }
        if !(1..=100_000).contains(&self.keep) {
            return Err(bad("keep", self.keep, "an integer in 1..=100000"));
        }
        // Every kept point is held with its texts until written: at most 1e7 points
        // (`--steps 1000000 --keep 100000` would ask for 1e11; 1e8 was about 30 GB).
        if (self.steps as u64).saturating_mul(self.keep as u64) > MAX_POINTS as u64 {
            return Err(bad(
                "keep",
                self.keep,
                format!(
                    "at most 1e7 points: steps * keep <= {MAX_POINTS} (steps = {}; each point held with its text until written, scene::memory)",
                    self.steps
                ),
            ));
        }
        if let Some(s) = &self.shard {
            // A part without its own file was printed and dropped: it is the input of `merge`.
            if parse_shard(s)?.n > 1 && self.out.is_none() {
                return Err(bad(
                    "out",
                    "absent",
                    "a file for the part's document when shard is a part K/N with N > 1",
                ));
            }
        }
        if let Some(t) = self.threads {
            if !(1..=super::memory::MAX_WORKERS).contains(&t) {
                return Err(bad("threads", t, super::memory::threads_allowed()));
            }
        }
        Ok(())
    }

    /// The shard to compute.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] for `shard` unless `1 <= K <= N <= 10000`.
    pub fn shard(&self) -> Result<Shard, SceneError> {
        self.shard
            .as_deref()
            .map(parse_shard)
            .transpose()
            .map(|s| s.unwrap_or(Shard::WHOLE))
    }

    /// Parameter value `i`.
    pub fn value(&self, i: usize) -> f64 {
        sweep::value(self.from, self.to, self.steps, i)
    }

    /// The numerical sweep of this task (its shard checked).
    ///
    /// # Errors
    /// As [`DiagramTask::shard`].
    pub fn sweep(&self) -> Result<Sweep, SceneError> {
        Ok(Sweep {
            param: Param::parse(&self.param)?,
            from: self.from,
            to: self.to,
            steps: self.steps,
            omega: self.omega,
            transient: self.transient,
            keep: self.keep,
            section: self.section,
            face: None,
            follow: self.follow,
            shard: self.shard()?,
            threads: self.threads,
        })
    }
}

/// What identifies a sweep: shards of one sweep carry equal `SweepMeta`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepMeta {
    /// The parameter.
    pub param: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values.
    pub steps: usize,
    /// Forcing frequency when the parameter is not omega.
    pub omega: Option<f64>,
    /// Section.
    pub section: SectionKind,
    /// Discarded iterates per value.
    pub transient: usize,
    /// Kept iterates per value.
    pub keep: usize,
    /// Follow mode (start from the previous value's state).
    pub follow: bool,
    /// The start state of the first value, if not rest (absent from documents without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialState>,
    /// FNV-1a 64-bit hash (hex) of the model's canonical JSON ([`model_hash`]).
    pub model_hash: String,
    /// The model.
    pub model: ModelConfig,
}

/// A diagram data document: the `--out` file of `diagram`, the input and output of `merge`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramDoc {
    /// Always [`DIAGRAM_FORMAT`].
    pub format: String,
    /// Always [`DIAGRAM_VERSION`].
    pub version: u32,
    /// The sweep.
    pub sweep: SweepMeta,
    /// Which part of the sweep the points are (`1/1` for a whole or merged sweep).
    pub shard: Shard,
    /// Content hash of `(shard, points)` ([`crate::sweep::parts::results_hash`]): `merge`
    /// refuses a document whose points were edited after they were computed.
    pub results_hash: String,
    /// The points, by increasing index.
    pub points: Vec<DiagramPoint>,
}

impl DiagramDoc {
    /// The document of part `shard` of `sweep` holding `points` (its content hash computed).
    pub fn new(sweep: SweepMeta, shard: Shard, points: Vec<DiagramPoint>) -> DiagramDoc {
        DiagramDoc {
            format: DIAGRAM_FORMAT.into(),
            version: DIAGRAM_VERSION,
            sweep,
            shard,
            results_hash: crate::sweep::parts::results_hash(shard, &points),
            points,
        }
    }
}

/// Run the `diagram` task (the shard it names), calling `progress` once per parameter value
/// done (from worker threads).
///
/// # Errors
/// Bad input ([`SceneError`]); failures at single parameter values are not errors but notes
/// on their points.
pub fn run_diagram(
    cfg: &ModelConfig,
    t: &DiagramTask,
    progress: &(dyn Fn() + Sync),
) -> Result<DiagramDoc, crate::Error> {
    t.validate_for(cfg)?;
    let spec = t.sweep()?;
    // The system does not depend on omega: build it once for an omega sweep.
    let base = if spec.param == Param::Omega {
        Some(cfg.build()?)
    } else {
        None
    };
    // The checked start state of the first value (bad input is an error, not a note).
    let start = match &t.initial {
        None => None,
        Some(init) => {
            let omega = t.omega.unwrap_or(t.value(0));
            let built;
            let sys0 = match &base {
                Some(s) => s,
                None => {
                    built = with_param(cfg, omega, &spec.param, t.value(0))?.0.build()?;
                    &built
                }
            };
            let st = initial_state_for(cfg, sys0, omega, Some(init))?;
            Some((st, std::f64::consts::TAU / omega))
        }
    };
    let points = sweep::run(cfg, &spec, base.as_ref(), start, progress).map_err(|e| {
        SceneError::invalid(
            "threads",
            spec.threads.unwrap_or(0),
            format!("a thread count the system can start ({e})"),
        )
    })?;
    Ok(DiagramDoc::new(sweep_meta(cfg, t), spec.shard, points))
}

/// The [`SweepMeta`] of a task on a model.
pub fn sweep_meta(cfg: &ModelConfig, t: &DiagramTask) -> SweepMeta {
    SweepMeta {
        param: t.param.clone(),
        from: t.from,
        to: t.to,
        steps: t.steps,
        omega: if t.param == "omega" { None } else { t.omega },
        section: t.section,
        transient: t.transient,
        keep: t.keep,
        follow: t.follow,
        initial: t.initial.clone(),
        model_hash: model_hash(cfg),
        model: cfg.clone(),
    }
}

/// CSV of the kept points: `index,param,iterate,v` (Sigma) or `index,param,iterate,x,v`
/// (Sigma_t), shortest round-trip decimal numbers.
pub fn diagram_csv(doc: &DiagramDoc) -> String {
    use std::fmt::Write;
    let time = doc.sweep.section == SectionKind::Stroboscopic;
    let mut s = String::from(if time {
        "index,param,iterate,x,v\n"
    } else {
        "index,param,iterate,v\n"
    });
    for p in &doc.points {
        for (j, v) in p.v.iter().enumerate() {
            let _ = match p.x.get(j) {
                Some(x) if time => writeln!(s, "{},{},{},{},{}", p.index, p.param, j, x, v),
                _ => writeln!(s, "{},{},{},{}", p.index, p.param, j, v),
            };
        }
    }
    s
}

/// The diagram figure: every kept `v` against the parameter (Fig. 2).
pub fn diagram_figure(doc: &DiagramDoc) -> Figure {
    let pts: Vec<(f64, f64)> = doc
        .points
        .iter()
        .flat_map(|p| p.v.iter().map(move |&v| (p.param, v)))
        .collect();
    let sw = &doc.sweep;
    let (sec, ylabel) = match sw.section {
        SectionKind::Impact => ("impact section Sigma", "v (impact velocity at x = +x1)"),
        SectionKind::Stroboscopic => (
            "time section Sigma_t",
            "v (contact-node velocity on Sigma_t)",
        ),
    };
    let mut title = format!(
        "{} vs {}: last {} of {} iterates ({sec})",
        if sw.section == SectionKind::Impact {
            "Impact velocity"
        } else {
            "Velocity"
        },
        sw.param,
        sw.keep,
        sw.keep + sw.transient
    );
    if doc.shard != Shard::WHOLE {
        title.push_str(&format!(", shard {}/{}", doc.shard.k, doc.shard.n));
    }
    Figure::new(
        title,
        sw.param.clone(),
        ylabel,
        vec![Series {
            points: pts,
            style: Style::Points,
            color: 0,
            label: String::new(),
        }],
    )
}

/// The text lines of the periodic windows of a diagram (shared with `merge`).
pub(crate) fn windows_text(doc: &DiagramDoc) -> String {
    let mut out = String::new();
    let w = periodic_windows(&doc.points, doc.shard.n, 1);
    if w.is_empty() {
        line!(
            out,
            "no periodic values (period detector: tolerance 1e-6 relative)"
        );
    }
    for win in w {
        let per: Vec<String> = win
            .periods
            .iter()
            .map(|(p, n)| format!("{p} iterate(s) / {n} period(s)"))
            .collect();
        line!(
            out,
            "periodic {} in [{}, {}] ({} values): {}",
            doc.sweep.param,
            win.from,
            win.to,
            win.count,
            per.join(", ")
        );
    }
    out
}

/// A finished diagram: the document and what the text report says about the run.
struct DiagramRun {
    doc: DiagramDoc,
    json: String,
    task: DiagramTask,
    shard: Shard,
    count: usize,
    elapsed: f64,
}

impl Report for DiagramRun {
    fn text(&self) -> String {
        let (doc, task, shard, count, elapsed) =
            (&self.doc, &self.task, &self.shard, self.count, self.elapsed);
        let mut out = String::new();
        let iterates = count * (task.transient + task.keep);
        line!(
        out,
        "{} values of {} in [{}, {}] (shard {}/{}), section {:?}, {} + {} iterates each: {:.2} s ({:.0} iterates/s)",
        count, task.param, task.from, task.to, shard.k, shard.n, task.section, task.transient, task.keep, elapsed, iterates as f64 / elapsed.max(1e-9)
    );
        let notes = doc.points.iter().filter(|p| p.note.is_some()).count();
        if notes > 0 {
            line!(
                out,
                "{notes} value(s) with a note (e.g. {})",
                doc.points
                    .iter()
                    .find_map(|p| p.note.clone())
                    .unwrap_or_default()
            );
        }
        out.push_str(&windows_text(doc));
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        Ok(self.json.clone())
    }
}

fn progress_bar(len: u64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} values, eta {eta}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    // Drawn from the start: a value's transient of up to 1e7 iterates shows the elapsed time.
    pb.enable_steady_tick(std::time::Duration::from_secs(1));
    pb
}

/// The figure of a diagram document as SVG text.
///
/// # Errors
/// [`SceneError::Io`] if plotters fails.
pub fn diagram_svg(doc: &DiagramDoc) -> Result<String, SceneError> {
    crate::plot::render_svg(&diagram_figure(doc)).map_err(|e| SceneError::Io {
        path: "svg".into(),
        message: e.to_string(),
    })
}

/// Run the `diagram` task with a progress bar on a terminal (unless `quiet`) and prepare its
/// data document, CSV and figure.
///
/// # Errors
/// As [`run_diagram`]; an output directory that does not exist before any work.
pub fn prepare(cfg: &ModelConfig, task: &DiagramTask, quiet: bool) -> Result<Run, crate::Error> {
    task.validate_for(cfg)?;
    check_outputs(&[
        task.out.as_deref(),
        task.csv.as_deref(),
        task.svg.as_deref(),
    ])?;
    let shard = task.shard()?;
    let count = (0..task.steps).filter(|&i| shard.holds(i)).count();
    let pb = progress_bar(count as u64, quiet);
    let t0 = std::time::Instant::now();
    let doc = run_diagram(cfg, task, &|| {
        pb.inc(1);
        crate::cancel::tick(pb.position(), count as u64);
    })?;
    let elapsed = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let text = serde_json::to_string(&doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })?;
    let svg = match &task.svg {
        Some(_) => Some(diagram_svg(&doc)?),
        None => None,
    };
    let csv = task.csv.as_ref().map(|_| diagram_csv(&doc));
    let mut out = Outputs::default();
    out.add(task.out.as_ref(), Some(&text));
    out.add(task.csv.as_ref(), csv.as_ref());
    out.add(task.svg.as_ref(), svg.as_ref());
    let run = DiagramRun {
        doc,
        json: text,
        task: task.clone(),
        shard,
        count,
        elapsed,
    };
    Ok(Run::new(run, out))
}
