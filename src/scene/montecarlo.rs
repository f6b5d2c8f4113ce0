//! `montecarlo`: samples over load seeds and uncertain model values, each sample one `random`
//! long run ([`super::random::sample_run`]) and its statistics; the distribution of the mean
//! work-rate per face and of the lifetime to a wear depth with the work-rate held (Archard,
//! eq. 6 and 12, [`crate::random::montecarlo::held_lifetime`]): percentiles and histograms.
//! Sharded like every batch task (`--shard K/N --out PART.json`, then `merge`); the draws of
//! sample `i` depend on the study seed and `i` only ([`crate::random::montecarlo::draw`]), so
//! the merged document equals the unsharded run's byte for byte (`docs/random.md`,
//! `docs/scenes.md`).

use super::report::{check_outputs, line, report, Outputs, Run};
use super::SceneError;
use crate::model::{ModelConfig, ModelKey, ValueKind};
use crate::random::montecarlo::{draw, held_lifetime, Summary, Uncertain, DEFAULT_PERCENTILES};
use crate::random::stats::Estimate;
use crate::random::Spectrum;
use crate::sweep::Shard;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `format` of a Monte Carlo document.
pub const MONTECARLO_FORMAT: &str = "vibroimpact-montecarlo";
/// The version of the Monte Carlo document.
pub const MONTECARLO_VERSION: u32 = 1;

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
#[serde(deny_unknown_fields)]
pub struct MonteCarloTask {
    /// The one-sided PSD of the load multiplier (as `random`).
    pub spectrum: Spectrum,
    /// Study seed (default 0): sample `i` draws from it and `i` alone.
    #[serde(default)]
    pub seed: u64,
    /// Number of samples, `1..=1000000`.
    pub samples: usize,
    /// The uncertain model values: `{"key": "contact.gap1", "dist": "normal", "mean": 1,
    /// "sd": 0.05}` (`uniform`: `lo`, `hi`; `lognormal`: `median`, `sigma`); real-valued model
    /// keys, each at most once. Empty: seeds only.
    #[serde(default)]
    pub vary: Vec<Uncertain>,
    /// Batch length of each sample's run in correlation times (default 20), in `[0.01, 1e4]`.
    #[serde(default = "default_batch_factor")]
    pub batch_factor: f64,
    /// Transient of each run in correlation times (default 5), in `[0, 1e4]`.
    #[serde(default = "default_transient_factor")]
    pub transient_factor: f64,
    /// Load samples per period of the spectrum's highest frequency (default 20), `4..=1000`.
    #[serde(default = "default_ppp")]
    pub points_per_period: usize,
    /// The wear depth of the lifetime, in gap units X0 (default 0.1), finite and `> 0`.
    #[serde(default = "default_depth")]
    pub wear_depth: f64,
    /// Percentiles reported (default 1, 5, 10, 25, 50, 75, 90, 95, 99), each in `[0, 100]`,
    /// 1 to 100 of them.
    #[serde(default = "default_percentiles")]
    pub percentiles: Vec<f64>,
    /// Histogram bins (default 30), `1..=1000`.
    #[serde(default = "default_bins")]
    pub bins: usize,
    /// Compute only part `K/N` (samples `i` with `i mod N = K - 1`; needs `out`).
    #[serde(default)]
    pub shard: Option<String>,
    /// Write the Monte Carlo document (JSON; the input of `merge`).
    #[serde(default)]
    pub out: Option<String>,
    /// Write one line per sample (CSV).
    #[serde(default)]
    pub csv: Option<String>,
    /// Write the figures `PREFIX-work.svg` and `PREFIX-lifetime.svg` (histograms).
    #[serde(default)]
    pub svg: Option<String>,
}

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
        if !(1..=1_000_000).contains(&self.samples) {
            return Err(bad("samples", self.samples, "an integer in 1..=1000000"));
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
        if !(d.is_finite() && d > 0.0) {
            return Err(bad("wear_depth", d, "a finite number > 0 (gap units X0)"));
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

/// What a Monte Carlo study computes (hashed into the documents' `study_hash`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McStudy {
    /// The nominal model (the uncertain values replace their keys per sample).
    pub model: ModelConfig,
    /// The load spectrum.
    pub spectrum: Spectrum,
    /// Study seed.
    pub seed: u64,
    /// Number of samples.
    pub samples: usize,
    /// The uncertain values.
    pub vary: Vec<Uncertain>,
    /// Batch length in correlation times.
    pub batch_factor: f64,
    /// Transient in correlation times.
    pub transient_factor: f64,
    /// Load samples per period of the highest frequency.
    pub points_per_period: usize,
    /// Wear depth of the lifetime (X0).
    pub wear_depth: f64,
    /// Percentiles reported.
    pub percentiles: Vec<f64>,
    /// Histogram bins.
    pub bins: usize,
}

impl McStudy {
    /// The study of `task` on the model `cfg`.
    pub fn of(cfg: &ModelConfig, t: &MonteCarloTask) -> McStudy {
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

    /// FNV-1a (64 bit, hex) of the JSON of (format, version, program, study).
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(&(
            MONTECARLO_FORMAT,
            MONTECARLO_VERSION,
            crate::sweep::parts::program(),
            self,
        ))
        .unwrap_or_default();
        crate::sweep::parts::fnv1a_hex(&text)
    }
}

/// How one sample ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "end", rename_all = "snake_case", deny_unknown_fields)]
pub enum Outcome {
    /// The long run finished.
    Done {
        /// Impacts on every face (site 1 and site 2 for the paper's rod).
        impacts: Vec<u64>,
        /// Mean work-rate of every face (units `k X0^2` per unit tau, eq. 9), with the run's own
        /// 95 % batch-means interval.
        work_rate: Vec<Estimate>,
        /// RMS of the contact node's displacement (X0).
        rms_contact: f64,
    },
    /// The drawn model was refused (a value out of the model's range) or the run failed.
    Failed {
        /// The message.
        reason: String,
    },
}

/// One sample of a Monte Carlo document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McSample {
    /// The sample's index.
    pub index: usize,
    /// Seed of its load.
    pub load_seed: u64,
    /// The drawn model values, in the order of the study's `vary`.
    pub values: Vec<f64>,
    /// How it ended.
    pub outcome: Outcome,
}

/// A Monte Carlo document: part `K/N` of a study (samples `i` with `i mod N = K - 1`) or the
/// whole (1/1); the `--out` file of `montecarlo` and the input and output of `merge`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McDoc {
    /// [`MONTECARLO_FORMAT`].
    pub format: String,
    /// [`MONTECARLO_VERSION`].
    pub version: u32,
    /// `vibroimpact <version>`.
    pub program: String,
    /// [`McStudy::hash`].
    pub study_hash: String,
    /// The study.
    pub study: McStudy,
    /// Which part.
    pub shard: Shard,
    /// Content hash of `(shard, samples)` ([`crate::sweep::parts::results_hash`]).
    pub results_hash: String,
    /// The part's samples in index order.
    pub samples: Vec<McSample>,
}

impl McDoc {
    /// The document of part `shard` of `study` holding `samples`.
    pub fn new(study: &McStudy, shard: Shard, samples: Vec<McSample>) -> McDoc {
        McDoc {
            format: MONTECARLO_FORMAT.into(),
            version: MONTECARLO_VERSION,
            program: crate::sweep::parts::program(),
            study_hash: study.hash(),
            study: study.clone(),
            shard,
            results_hash: crate::sweep::parts::results_hash(shard, &samples),
            samples,
        }
    }
}

/// Sample `i` of `study`: its draw, the drawn model, one long run (module docs).
pub fn run_sample(study: &McStudy, i: usize) -> McSample {
    let d = draw(study.seed, i, &study.vary);
    let outcome = (|| -> Result<Outcome, String> {
        let mut cfg = study.model.clone();
        for (u, &x) in study.vary.iter().zip(&d.values) {
            let key: ModelKey = u
                .key
                .parse()
                .map_err(|e: crate::model::ModelError| e.to_string())?;
            key.set_f64(&mut cfg, x).map_err(|e| e.to_string())?;
        }
        cfg.validate().map_err(|e| e.to_string())?;
        let s = super::random::sample_run(
            &cfg,
            &study.spectrum,
            d.load_seed,
            study.batch_factor,
            study.transient_factor,
            study.points_per_period,
            false,
        )
        .map_err(|e| e.to_string())?;
        let r = &s.run;
        Ok(Outcome::Done {
            impacts: r.faces.iter().map(|f| f.impacts).collect(),
            work_rate: r.faces.iter().map(|f| f.work_rate).collect(),
            rms_contact: r.rms[s.sys.sites[0].dof].mean,
        })
    })()
    .unwrap_or_else(|reason| Outcome::Failed { reason });
    McSample {
        index: i,
        load_seed: d.load_seed,
        values: d.values,
        outcome,
    }
}

/// The samples of part `part` of `study`, in index order, in parallel (rayon), with a progress
/// bar over the samples unless `quiet`. The result does not depend on the thread count.
pub fn compute_part(study: &McStudy, part: Shard, quiet: bool) -> McDoc {
    let idx: Vec<usize> = (0..study.samples).filter(|&i| part.holds(i)).collect();
    let bar = crate::files::progress::Progress::new(idx.len() as u64, "samples", quiet);
    let done = std::sync::atomic::AtomicU64::new(0);
    let samples: Vec<McSample> = idx
        .par_iter()
        .map(|&i| {
            let s = run_sample(study, i);
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            bar.set(n);
            s
        })
        .collect();
    McDoc::new(study, part, samples)
}

/// Join part documents into the document of the whole study: each a Monte Carlo document of
/// the same study (format, version, program, study hash recomputed), each `K` of one `N` once,
/// none missing, each holding exactly its samples in index order, its `results_hash` intact.
///
/// # Errors
/// `(file, what was expected)`.
pub fn merge(docs: &[(String, McDoc)]) -> Result<McDoc, (String, String)> {
    use crate::sweep::parts::{check_hash, check_header, check_items, results_hash, Header, Parts};
    let Some((name0, first)) = docs.first() else {
        return Err((
            "(no files)".into(),
            "one or more Monte Carlo documents".into(),
        ));
    };
    let mut parts = Parts::new("part", name0, first.shard.n);
    for (name, d) in docs {
        let refuse = |e: String| (name.clone(), e);
        check_header(
            (MONTECARLO_FORMAT, MONTECARLO_VERSION),
            Header {
                format: &d.format,
                version: d.version,
                program: &d.program,
                study_hash: &d.study_hash,
            },
            &d.study.hash(),
            (name0, &first.study_hash),
            d.study == first.study,
        )
        .map_err(refuse)?;
        parts.admit(name, d.shard, "").map_err(refuse)?;
        let expect: Vec<usize> = (0..d.study.samples).filter(|&i| d.shard.holds(i)).collect();
        let got: Vec<usize> = d.samples.iter().map(|s| s.index).collect();
        check_items("part", "samples", d.shard, &expect, &got).map_err(refuse)?;
        check_hash(
            "samples",
            &d.results_hash,
            &results_hash(d.shard, &d.samples),
        )
        .map_err(refuse)?;
    }
    parts.complete(docs.len())?;
    let mut samples: Vec<McSample> = docs
        .iter()
        .flat_map(|(_, d)| d.samples.iter().cloned())
        .collect();
    samples.sort_by_key(|s| s.index);
    Ok(McDoc::new(&first.study, Shard::WHOLE, samples))
}

/// The distributions of one face.
#[derive(Debug, Clone, Serialize)]
pub struct FaceSummary {
    /// Which face: site 1 (`+x1`) or 2 (`-x2`) of the paper's rod, the face of any other model.
    #[serde(flatten)]
    pub tag: crate::model::FaceTag,
    /// Samples without an impact on this face.
    pub no_impact: usize,
    /// The mean work-rate `<w>` over the samples (units `k_c X0^2` per unit tau, eq. 9).
    pub work_rate: Summary,
    /// The lifetime `wear_depth / <w>` with the work-rate held (eq. 6, 12; units of the
    /// wear study's script-T, which contains `k'`); infinite without impacts.
    pub lifetime: Summary,
}

/// The summary of a whole study.
#[derive(Debug, Clone, Serialize)]
pub struct McSummary {
    /// Samples.
    pub samples: usize,
    /// Samples that failed (model refused or run failed), left out of the distributions.
    pub failed: usize,
    /// The first failure's message, if any.
    pub first_failure: Option<String>,
    /// The wear depth (X0).
    pub wear_depth: f64,
    /// Every face (site 1, site 2 for the paper's rod).
    pub faces: Vec<FaceSummary>,
    /// The lifetime of the support: the first face to wear `wear_depth`, `min_f T_f`.
    pub lifetime: Summary,
    /// The drawn values of each uncertain key (a check of the draws).
    pub values: Vec<ValueSummary>,
}

/// The drawn values of one uncertain key.
#[derive(Debug, Clone, Serialize)]
pub struct ValueSummary {
    /// The key.
    pub key: String,
    /// Their distribution over all samples (failed ones included).
    pub drawn: Summary,
}

/// The summary of a whole document.
pub fn summarize(doc: &McDoc) -> McSummary {
    let st = &doc.study;
    let (p, bins) = (&st.percentiles, st.bins);
    let done: Vec<(&Vec<u64>, &Vec<Estimate>)> = doc
        .samples
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Done {
                impacts, work_rate, ..
            } => Some((impacts, work_rate)),
            Outcome::Failed { .. } => None,
        })
        .collect();
    let life = |w: f64| held_lifetime(st.wear_depth, w).unwrap_or(f64::INFINITY);
    // The faces of the study's model (the draws change values, not faces).
    let ids: Vec<crate::model::FaceId> = st
        .model
        .build()
        .map(|sys| sys.faces().collect())
        .unwrap_or_else(|_| {
            vec![
                crate::model::FaceId::PAPER_SITE1,
                crate::model::FaceId::PAPER_SITE2,
            ]
        });
    let paper = st.model.build().is_ok_and(|sys| sys.paper_form());
    let nf = done.first().map_or(ids.len(), |(n, _)| n.len());
    let faces = (0..nf)
        .map(|f| {
            let w: Vec<f64> = done.iter().map(|(_, e)| e[f].mean).collect();
            let t: Vec<f64> = w.iter().map(|&x| life(x)).collect();
            let id = ids
                .get(f)
                .copied()
                .unwrap_or(crate::model::FaceId::PAPER_SITE1);
            FaceSummary {
                tag: crate::model::FaceTag::new(paper, id),
                no_impact: done.iter().filter(|(n, _)| n[f] == 0).count(),
                work_rate: Summary::of(&w, p, bins),
                lifetime: Summary::of(&t, p, bins),
            }
        })
        .collect();
    let first: Vec<f64> = done
        .iter()
        .map(|(_, e)| e.iter().map(|x| life(x.mean)).fold(f64::INFINITY, f64::min))
        .collect();
    let failures: Vec<&str> = doc
        .samples
        .iter()
        .filter_map(|s| match &s.outcome {
            Outcome::Failed { reason } => Some(reason.as_str()),
            Outcome::Done { .. } => None,
        })
        .collect();
    let values = st
        .vary
        .iter()
        .enumerate()
        .map(|(j, u)| ValueSummary {
            key: u.key.clone(),
            drawn: Summary::of(
                &doc.samples.iter().map(|s| s.values[j]).collect::<Vec<_>>(),
                p,
                bins,
            ),
        })
        .collect();
    McSummary {
        samples: doc.samples.len(),
        failed: failures.len(),
        first_failure: failures.first().map(|s| s.to_string()),
        wear_depth: st.wear_depth,
        faces,
        lifetime: Summary::of(&first, p, bins),
        values,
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

fn num(x: Option<f64>) -> String {
    x.map_or("inf".into(), |v| format!("{v:.4e}"))
}

fn summary_line(name: &str, s: &Summary) -> String {
    let ps: Vec<String> = s
        .percentiles
        .iter()
        .map(|q| format!("p{} {}", q.p, num(q.value)))
        .collect();
    format!(
        "{name}: mean {}, sd {}; {}{}",
        num(s.mean),
        num(s.sd),
        ps.join(", "),
        if s.infinite > 0 {
            format!(" ({} infinite)", s.infinite)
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
                for x in &t {
                    let _ = write!(s, ",{x:.10e}");
                }
                let first = t.iter().copied().fold(f64::INFINITY, f64::min);
                let _ = writeln!(s, ",{first:.10e}");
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
                    message: e,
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
/// As [`mc_svgs`]; a document that does not serialize.
pub fn whole_report(doc: &McDoc, svg: bool) -> Result<McReport, SceneError> {
    let summary = summarize(doc);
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
    let figs = svg_paths(t.svg.as_deref());
    let mut paths: Vec<Option<&str>> = vec![t.out.as_deref(), t.csv.as_deref()];
    paths.extend(figs.iter().map(|p| Some(p.as_str())));
    check_outputs(&paths)?;
    let study = McStudy::of(cfg, t);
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
