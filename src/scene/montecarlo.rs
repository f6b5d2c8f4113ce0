//! `montecarlo`: samples over load seeds and uncertain model values, each sample one `random`
//! long run and its statistics; the distribution of the mean work-rate per face and of the
//! lifetime to a wear depth with the work-rate held: percentiles and histograms. The study,
//! its samples, documents, merge and summary are [`crate::random::study`]; this file holds the
//! task's settings, the report (text, CSV, figures) and the outputs. Sharded like every batch
//! task (`--shard K/N --out PART.json`, then `merge`); the draws of sample `i` depend on the
//! study seed and `i` only ([`crate::random::montecarlo::draw`]), so the merged document equals
//! the unsharded run's byte for byte (`docs/random.md`, `docs/scenes.md`).

use super::report::{check_outputs, line, report, Outputs, Run};
use super::SceneError;
use crate::model::{ModelConfig, ModelKey, ValueKind};
use crate::random::montecarlo::{held_lifetime, Summary, Uncertain, DEFAULT_PERCENTILES};
use crate::random::study::{compute_part, summarize, McDoc, McStudy, McSummary, Outcome};
use crate::random::Spectrum;
use crate::sweep::Shard;
use serde::{Deserialize, Serialize};

/// The most samples of a Monte Carlo study (1e6), each a record kept for the distributions.
pub const MAX_SAMPLES: usize = 1_000_000;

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
fn default_depth() -> f64 {
    0.1
}
fn default_percentiles() -> Vec<f64> {
    DEFAULT_PERCENTILES.to_vec()
}

/// `montecarlo`: the settings of a Monte Carlo study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct MonteCarloTask {
    /// The one-sided PSD of the load multiplier (as `random`; the command line builds it from
    /// `--band` and `--rms` or `--spectrum-file`, the value here is a placeholder it replaces).
    #[cfg_attr(
        feature = "cli",
        arg(skip = Spectrum::Band { lo: 0.0, hi: 0.0, rms: 0.0 })
    )]
    pub spectrum: Spectrum,
    /// Study seed: sample i draws its load seed and model values from (seed, i) alone.
    #[serde(default)]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t, allow_negative_numbers = true)
    )]
    pub seed: u64,
    /// Number of samples, `1..=1000000` (the command line's `--samples`, read as a signed
    /// integer so that a negative one is refused by this range).
    #[cfg_attr(feature = "cli", arg(skip))]
    pub samples: usize,
    /// The uncertain model values: `{"key": "contact.gap1", "dist": "normal", "mean": 1,
    /// "sd": 0.05}` (`uniform`: `lo`, `hi`; `lognormal`: `median`, `sigma`); real-valued model
    /// keys, each at most once. Empty: seeds only. (The command line parses `--vary`.)
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub vary: Vec<Uncertain>,
    /// Batch length of each sample's run in correlation times (20 batches), in [0.01, 1e4]; a
    /// sample takes at most 2^24 load samples (its load within 384 MiB,
    /// `random::MAX_LOAD_SAMPLES`; with its integrator's tables, 640 MiB), and at most 8
    /// samples run at once (one per worker thread, RAYON_NUM_THREADS, default the cores, at most
    /// 8): the samples' memory is within 5 GiB (`random::study::MONTECARLO_BYTES`).
    #[serde(default = "default_batch_factor")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_batch_factor(), allow_negative_numbers = true)
    )]
    pub batch_factor: f64,
    /// Transient of each run in correlation times, in [0, 1e4].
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
    /// Wear depth of the lifetime (gap units X0), > 0.
    #[serde(default = "default_depth")]
    #[cfg_attr(
        feature = "cli",
        arg(
            long = "depth",
            value_name = "DEPTH",
            default_value_t = default_depth(),
            allow_negative_numbers = true
        )
    )]
    pub wear_depth: f64,
    /// Percentiles reported (default 1, 5, 10, 25, 50, 75, 90, 95, 99), each in `[0, 100]`,
    /// 1 to 100 of them. (The command line parses `--percentiles`.)
    #[serde(default = "default_percentiles")]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub percentiles: Vec<f64>,
    /// Histogram bins, 1..=1000.
    #[serde(default = "default_bins")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_bins()))]
    pub bins: usize,
    /// Compute only the K-th of N parts (samples i with i mod N = K - 1; needs --out).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_name = "K/N"))]
    pub shard: Option<String>,
    /// Write the Monte Carlo document (JSON; the input of `merge`).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub out: Option<String>,
    /// Write one line per sample (CSV).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Write the figures PREFIX-work.svg and PREFIX-lifetime.svg (histograms).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_name = "PREFIX"))]
    pub svg: Option<String>,
}

/// Largest wear depth (gap units X0): 1000 gaps. The held-rate lifetime `D / <w>` is linear in
/// `D`, so a larger depth only rescales it, and with `D <= 1000` it is finite for every
/// work-rate above 1e-305 (`--depth 1e308` made every lifetime overflow to `inf` although the
/// faces impacted).
pub const WEAR_DEPTH_MAX: f64 = 1000.0;

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

impl MonteCarloTask {
    /// The part to compute.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] for `shard`.
    pub fn part(&self) -> Result<Shard, SceneError> {
        match &self.shard {
            None => Ok(Shard::WHOLE),
            Some(s) => super::diagram::parse_shard(s),
        }
    }

    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its range.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.spectrum.validate().map_err(|e| match e {
            crate::random::RandomError::Invalid(v) => SceneError::InvalidValue(v),
            other => bad("spectrum", other.to_string(), "a valid spectrum"),
        })?;
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(bad(
                "samples",
                self.samples,
                format!("an integer in 1..={MAX_SAMPLES}"),
            ));
        }
        let bf = self.batch_factor;
        if !(bf.is_finite() && (0.01..=1e4).contains(&bf)) {
            return Err(bad("batch_factor", bf, "a number in [0.01, 1e4]"));
        }
        let tf = self.transient_factor;
        if !(tf.is_finite() && (0.0..=1e4).contains(&tf)) {
            return Err(bad("transient_factor", tf, "a number in [0, 1e4]"));
        }
        if !(4..=1000).contains(&self.points_per_period) {
            return Err(bad(
                "points_per_period",
                self.points_per_period,
                "an integer in 4..=1000",
            ));
        }
        let d = self.wear_depth;
        if !(d.is_finite() && d > 0.0 && d <= WEAR_DEPTH_MAX) {
            return Err(bad(
                "wear_depth",
                crate::model::validate::show(d),
                "a number in (0, 1000] (gap units X0; the held-rate lifetime D / <w> is linear in D, and up to 1000 gaps it stays finite for every work-rate above 1e-305)",
            ));
        }
        if self.percentiles.is_empty() || self.percentiles.len() > 100 {
            return Err(bad(
                "percentiles",
                format!("{} values", self.percentiles.len()),
                "1 to 100 percentages",
            ));
        }
        for (i, p) in self.percentiles.iter().enumerate() {
            if !(p.is_finite() && (0.0..=100.0).contains(p)) {
                return Err(bad(&format!("percentiles[{i}]"), p, "a number in [0, 100]"));
            }
        }
        if !(1..=1000).contains(&self.bins) {
            return Err(bad("bins", self.bins, "an integer in 1..=1000"));
        }
        if self.vary.len() > 100 {
            return Err(bad("vary", self.vary.len(), "at most 100 uncertain values"));
        }
        for (i, u) in self.vary.iter().enumerate() {
            let name = format!("vary[{i}]");
            let key: ModelKey = u.key.parse().map_err(|_| {
                bad(
                    &format!("{name}.key"),
                    format!("`{}`", u.key),
                    "a real-valued model key (contact.gap1, contact.gap2, contact.stiffness, beam.c_k, beam.c_m, sdof.zeta, ...)",
                )
            })?;
            // A real number: a plain value, a gap (a drawn gap is a number), or an optional one
            // (a site's stiffness, a load's position) that the draw sets.
            if !matches!(
                key.kind(),
                ValueKind::Number | ValueKind::Gap | ValueKind::OptionalNumber
            ) {
                return Err(bad(
                    &format!("{name}.key"),
                    format!("`{}`", u.key),
                    "a real-valued model key (not a count, switch or named value)",
                ));
            }
            if self.vary[..i].iter().any(|v| v.key == u.key) {
                return Err(bad(
                    &format!("{name}.key"),
                    format!("`{}`", u.key),
                    "each key at most once",
                ));
            }
            u.dist.validate(&name)?;
        }
        let part = self.part()?;
        if part != Shard::WHOLE && self.out.is_none() {
            return Err(bad(
                "out",
                "missing",
                "a file for the part's document when shard is a part K/N with N > 1",
            ));
        }
        if part != Shard::WHOLE && (self.svg.is_some() || self.csv.is_some()) {
            return Err(bad(
                if self.svg.is_some() { "svg" } else { "csv" },
                "given",
                "no figure or CSV for a part (merge the parts, then --svg/--csv)",
            ));
        }
        Ok(())
    }
}

/// The study of `t` on the model `cfg` ([`McStudy`]: the task's settings without its shard
/// and outputs).
pub fn study_of(cfg: &ModelConfig, t: &MonteCarloTask) -> McStudy {
    McStudy {
        model: cfg.clone(),
        spectrum: t.spectrum.clone(),
        seed: t.seed,
        samples: t.samples,
        vary: t.vary.clone(),
        batch_factor: t.batch_factor,
        transient_factor: t.transient_factor,
        points_per_period: t.points_per_period,
        wear_depth: t.wear_depth,
        percentiles: t.percentiles.clone(),
        bins: t.bins,
    }
}

/// The report of a whole study (the unsharded run, or a merge).
#[derive(Debug, Clone, Serialize)]
pub struct McReport {
    /// The study hash.
    pub study_hash: String,
    /// The study seed.
    pub seed: u64,
    /// The distributions.
    #[serde(flatten)]
    pub summary: McSummary,
    /// The document's JSON.
    #[serde(skip)]
    pub doc: String,
    /// The CSV text.
    #[serde(skip)]
    pub csv: String,
    /// The figures `(suffix, SVG text)`.
    #[serde(skip)]
    pub svg: Vec<(String, String)>,
}

/// A statistic of the text report: `undefined` where the sample count does not define it (no
/// finite value for a mean, fewer than 2 for an sd).
fn num(x: Option<f64>) -> String {
    x.map_or("undefined".into(), |v| format!("{v:.4e}"))
}

fn summary_line(name: &str, s: &Summary) -> String {
    // A percentile beyond the last finite value reaches a sample without wear.
    let ps: Vec<String> = s
        .percentiles
        .iter()
        .map(|q| {
            let v = q
                .value
                .map_or("none (no wear)".into(), |v| format!("{v:.4e}"));
            format!("p{} {v}", q.p)
        })
        .collect();
    format!(
        "{name}: mean {}, sd {}; {}{}",
        num(s.mean),
        num(s.sd),
        ps.join(", "),
        if s.infinite > 0 {
            format!(" ({} without wear: no finite lifetime)", s.infinite)
        } else {
            String::new()
        }
    )
}

fn text(r: &McReport) -> String {
    let s = &r.summary;
    let mut out = String::new();
    line!(
        out,
        "montecarlo: {} samples ({} failed), seed {}, study hash {}; lifetime to wear depth {} (work-rate held, eq. 6)",
        s.samples,
        s.failed,
        r.seed,
        r.study_hash,
        s.wear_depth
    );
    if let Some(f) = &s.first_failure {
        line!(out, "  first failure: {f}");
    }
    for v in &s.values {
        line!(
            out,
            "  {}",
            summary_line(&format!("drawn {}", v.key), &v.drawn)
        );
    }
    for f in &s.faces {
        line!(
            out,
            "  {}",
            summary_line(&format!("{} work-rate", f.tag.name), &f.work_rate)
        );
        line!(
            out,
            "  {}",
            summary_line(&format!("{} lifetime", f.tag.name), &f.lifetime)
        );
    }
    line!(
        out,
        "  {}",
        summary_line("lifetime (first face)", &s.lifetime)
    );
    out
}
report!(McReport, text);

/// A computed part of a study.
#[derive(Debug, Clone, Serialize)]
pub struct McPartReport {
    /// Which part.
    pub shard: Shard,
    /// Samples computed.
    pub samples: usize,
    /// Of them, failed.
    pub failed: usize,
    /// The study hash.
    pub study_hash: String,
}

fn part_text(r: &McPartReport) -> String {
    let mut out = String::new();
    line!(
        out,
        "montecarlo part {}/{}: {} samples ({} failed), study hash {}; merge the parts for the distributions",
        r.shard.k,
        r.shard.n,
        r.samples,
        r.failed,
        r.study_hash
    );
    out
}
report!(McPartReport, part_text);

fn doc_json(doc: &McDoc) -> Result<String, SceneError> {
    serde_json::to_string(doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })
}

/// The CSV of a document: per sample its draw, then per face (1, 2, ... in the model's face
/// order: site 1, site 2 for the paper's rod) impacts, work-rate and lifetime, then the first
/// face's lifetime.
fn csv_text(doc: &McDoc) -> String {
    use std::fmt::Write;
    let st = &doc.study;
    let nf = doc
        .samples
        .iter()
        .find_map(|x| match &x.outcome {
            Outcome::Done { impacts, .. } => Some(impacts.len()),
            Outcome::Failed { .. } => None,
        })
        .unwrap_or(2);
    let mut s = String::from("index,load_seed");
    for u in &st.vary {
        let _ = write!(s, ",{}", u.key);
    }
    for col in ["impacts", "work_rate", "lifetime"] {
        for f in 1..=nf {
            let _ = write!(s, ",{col}{f}");
        }
    }
    s.push_str(",lifetime\n");
    let life = |w: f64| held_lifetime(st.wear_depth, w).unwrap_or(f64::INFINITY);
    for x in &doc.samples {
        let _ = write!(s, "{},{}", x.index, x.load_seed);
        for v in &x.values {
            let _ = write!(s, ",{v:.10e}");
        }
        match &x.outcome {
            Outcome::Done {
                impacts, work_rate, ..
            } => {
                let t: Vec<f64> = work_rate.iter().map(|w| life(w.mean)).collect();
                for n in impacts {
                    let _ = write!(s, ",{n}");
                }
                for w in work_rate {
                    let _ = write!(s, ",{:.10e}", w.mean);
                }
                // An empty cell: no wear on the face, no finite lifetime (never `inf`).
                let cell = |x: f64| {
                    if x.is_finite() {
                        format!("{x:.10e}")
                    } else {
                        String::new()
                    }
                };
                for x in &t {
                    let _ = write!(s, ",{}", cell(*x));
                }
                let first = t.iter().copied().fold(f64::INFINITY, f64::min);
                let _ = writeln!(s, ",{}", cell(first));
            }
            Outcome::Failed { .. } => {
                s.push_str(&",".repeat(3 * nf + 1));
                s.push('\n');
            }
        }
    }
    s
}

/// The figures of a summary: `("work", ...)` the work-rate histograms of both faces,
/// `("lifetime", ...)` the lifetime histograms (site 1, site 2, first face).
///
/// # Errors
/// [`SceneError::Io`] if plotters fails.
pub fn mc_svgs(s: &McSummary) -> Result<Vec<(String, String)>, SceneError> {
    use super::random::histogram_line;
    use crate::plot::{render_svg, Figure, Series, Style};
    let ser = |h: &Summary, style, color, label: String| Series {
        points: histogram_line(&h.histogram),
        style,
        color,
        label,
    };
    let work = Figure::new(
        format!("mean work-rate over {} samples", s.samples - s.failed),
        "<w> (k_c X0^2 per unit tau)",
        "samples",
        s.faces
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let st = if i % 2 == 0 {
                    Style::Solid
                } else {
                    Style::Dashed
                };
                ser(&f.work_rate, st, i + 1, f.tag.name.clone())
            })
            .collect(),
    );
    let mut life_series: Vec<Series> = s
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let st = if i % 2 == 0 {
                Style::Solid
            } else {
                Style::Dashed
            };
            ser(&f.lifetime, st, i + 1, f.tag.name.clone())
        })
        .collect();
    life_series.push(ser(&s.lifetime, Style::Dotted, 0, "first face".into()));
    let life = Figure::new(
        format!(
            "lifetime to wear depth {} (work-rate held, eq. 6)",
            s.wear_depth
        ),
        "T (units of the wear time, contains k')",
        "samples",
        life_series,
    );
    [("work", work), ("lifetime", life)]
        .into_iter()
        .map(|(n, f)| {
            render_svg(&f)
                .map(|t| (n.to_string(), t))
                .map_err(|e| SceneError::Io {
                    path: "svg".into(),
                    message: e.to_string(),
                })
        })
        .collect()
}

/// The figure files of `svg = PREFIX`: `PREFIX-work.svg`, `PREFIX-lifetime.svg`.
pub fn svg_paths(prefix: Option<&str>) -> Vec<String> {
    prefix
        .map(|p| vec![format!("{p}-work.svg"), format!("{p}-lifetime.svg")])
        .unwrap_or_default()
}

/// The report, CSV and figures of a whole document.
///
/// # Errors
/// [`crate::random::RandomError::AllSamplesFailed`] (exit 3) when no sample succeeded; as
/// [`mc_svgs`]; a document that does not serialize.
pub fn whole_report(doc: &McDoc, svg: bool) -> Result<McReport, crate::Error> {
    let summary = summarize(doc);
    if summary.failed == summary.samples {
        let first = doc.samples.iter().find_map(|s| match &s.outcome {
            Outcome::Failed { failure } => Some((s.index, failure.message.clone())),
            Outcome::Done { .. } => None,
        });
        let (index, first) = first.unwrap_or((0, "no sample".into()));
        return Err(crate::random::RandomError::AllSamplesFailed {
            samples: summary.samples,
            index,
            first,
        }
        .into());
    }
    let svg = if svg { mc_svgs(&summary)? } else { Vec::new() };
    Ok(McReport {
        study_hash: doc.study_hash.clone(),
        seed: doc.study.seed,
        summary,
        doc: doc_json(doc)?,
        csv: csv_text(doc),
        svg,
    })
}

/// The outputs of a whole document: `out` (the document), `csv`, the figures of the prefix
/// `svg`.
pub fn whole_outputs(
    r: &McReport,
    out: Option<&str>,
    csv: Option<&str>,
    svg: Option<&str>,
) -> Outputs {
    let mut o = Outputs::default();
    o.add(out.map(String::from).as_ref(), Some(&r.doc));
    o.add(csv.map(String::from).as_ref(), Some(&r.csv));
    for (path, (_, text)) in svg_paths(svg).iter().zip(&r.svg) {
        o.add(Some(path), Some(text));
    }
    o
}

/// Run the `montecarlo` task (or the part it names) and prepare its document, CSV and figures.
///
/// # Errors
/// Bad input (before any work, including an output directory that does not exist).
pub fn prepare(cfg: &ModelConfig, t: &MonteCarloTask, quiet: bool) -> Result<Run, crate::Error> {
    t.validate()?;
    // A varied key the model does not read was drawn and reported, its samples all alike.
    for (i, u) in t.vary.iter().enumerate() {
        let key: ModelKey = u.key.parse()?;
        key.check_read(cfg, &format!("vary[{i}].key"))
            .map_err(SceneError::from)?;
    }
    let figs = svg_paths(t.svg.as_deref());
    let mut paths: Vec<Option<&str>> = vec![t.out.as_deref(), t.csv.as_deref()];
    paths.extend(figs.iter().map(|p| Some(p.as_str())));
    check_outputs(&paths)?;
    let study = study_of(cfg, t);
    let part = t.part()?;
    let doc = compute_part(&study, part, quiet);
    if part != Shard::WHOLE {
        let text = doc_json(&doc)?;
        let mut out = Outputs::default();
        out.add(t.out.as_ref(), Some(&text));
        let rep = McPartReport {
            shard: part,
            samples: doc.samples.len(),
            failed: doc
                .samples
                .iter()
                .filter(|s| matches!(s.outcome, Outcome::Failed { .. }))
                .count(),
            study_hash: doc.study_hash,
        };
        return Ok(Run::new(rep, out));
    }
    let r = whole_report(&doc, t.svg.is_some())?;
    let out = whole_outputs(&r, t.out.as_deref(), t.csv.as_deref(), t.svg.as_deref());
    Ok(Run::new(r, out))
}
