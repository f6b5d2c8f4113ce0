//! Sharding of the calibration study by candidate: part `K/N` evaluates the
//! candidates `i` (in the order of [`super::candidates`]) with `i mod N = K - 1`; a part's
//! document holds its fingerprints in candidate order, and [`merge`] joins the parts of one
//! study into the document of the unsharded run, byte for byte. The ranking is the stable sort
//! of the fingerprints by distance, the same as [`super::study`]'s.

use super::{evaluate, Candidate, Fingerprint, Omega0};
use crate::model::ModelConfig;
use crate::sweep::Shard;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `format` of a calibration document.
pub const CALIBRATE_FORMAT: &str = "vibroimpact-calibrate";
/// Its layout version (2: `results_hash` added).
pub const CALIBRATE_VERSION: u32 = 2;

/// What determines a calibration study's fingerprints (the study hash covers it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrateStudy {
    /// Contact nodes tried.
    pub contact_nodes: Vec<usize>,
    /// Force positions, m (`None`: every node and element midpoint).
    pub positions_m: Option<Vec<f64>>,
    /// omega0 definitions tried.
    pub omega0: Vec<Omega0>,
    /// Contact damping switches tried.
    pub contact_damping: Vec<bool>,
    /// The continuation's omega range.
    pub scan: (f64, f64),
    /// The base model.
    pub model: ModelConfig,
}

impl CalibrateStudy {
    /// The candidates, in order (index `i` is candidate `i` of every part).
    pub fn candidates(&self) -> Vec<Candidate> {
        super::candidates(
            &self.model,
            &self.contact_nodes,
            self.positions_m.as_deref(),
            &self.contact_damping,
        )
        .into_iter()
        .filter(|c| self.omega0.contains(&c.omega0))
        .collect()
    }

    /// FNV-1a (64 bit, hex) of the JSON of (format, version, program, study).
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(&(CALIBRATE_FORMAT, CALIBRATE_VERSION, program(), self))
            .unwrap_or_default();
        crate::sweep::parts::fnv1a_hex(&text)
    }
}

fn program() -> String {
    format!("vibroimpact {}", env!("CARGO_PKG_VERSION"))
}

/// A fingerprint as a document stores it (the fields of [`Fingerprint`], the loss kind by its
/// serialized name), with the candidate's index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// Index of the candidate in [`CalibrateStudy::candidates`].
    pub index: usize,
    /// The candidate.
    pub candidate: Candidate,
    /// omega0 used, rad/s.
    pub omega0_rad_s: f64,
    /// Impact velocity of the period-one orbit at omega = 6.505.
    pub v_6505: Option<f64>,
    /// omega of the first 1 -> 2 impacts change.
    pub omega_12: Option<f64>,
    /// omega of the first loss of stability after it.
    pub omega_loss: Option<f64>,
    /// Kind of that loss (`cyclic_fold`, `flip`, ...).
    pub loss_kind: Option<String>,
    /// Largest Lyapunov exponent at 6.515.
    pub lyapunov_6515: Option<f64>,
    /// Distance to the paper.
    pub distance: f64,
    /// Why an item is missing.
    pub note: Option<String>,
}

impl Entry {
    fn of(index: usize, f: &Fingerprint) -> Entry {
        Entry {
            index,
            candidate: f.candidate,
            omega0_rad_s: f.omega0_rad_s,
            v_6505: f.v_6505,
            omega_12: f.omega_12,
            omega_loss: f.omega_loss,
            loss_kind: f.loss_kind.and_then(|k| {
                serde_json::to_value(k)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
            }),
            lyapunov_6515: f.lyapunov_6515,
            distance: f.distance,
            note: f.note.clone(),
        }
    }
}

/// A calibration document: a part of a study (or the whole, shard 1/1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrateDoc {
    /// [`CALIBRATE_FORMAT`].
    pub format: String,
    /// [`CALIBRATE_VERSION`].
    pub version: u32,
    /// `vibroimpact <version>`.
    pub program: String,
    /// [`CalibrateStudy::hash`].
    pub study_hash: String,
    /// The study.
    pub study: CalibrateStudy,
    /// Which part.
    pub shard: Shard,
    /// Candidates of the whole study.
    pub candidates: usize,
    /// Content hash of `(shard, entries)` ([`crate::sweep::parts::results_hash`]): [`merge`]
    /// refuses a part whose fingerprints were edited after they were computed.
    pub results_hash: String,
    /// The part's fingerprints, in candidate order.
    pub entries: Vec<Entry>,
}

impl CalibrateDoc {
    /// The entries nearest to the paper first (stable: ties in candidate order).
    pub fn ranking(&self) -> Vec<&Entry> {
        let mut v: Vec<&Entry> = self.entries.iter().collect();
        v.sort_by(|a, b| a.distance.total_cmp(&b.distance));
        v
    }
}

/// Evaluate part `part` of `study` in parallel: `(index, fingerprint)` in candidate order.
/// `progress(done, total)` after each candidate.
pub fn evaluate_part(
    study: &CalibrateStudy,
    part: Shard,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<(usize, Fingerprint)> {
    let held: Vec<(usize, Candidate)> = study
        .candidates()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| part.holds(*i))
        .collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    held.par_iter()
        .map(|&(i, c)| {
            let f = evaluate(&study.model, c, study.scan);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(k, held.len());
            (i, f)
        })
        .collect()
}

/// The document of a part from its fingerprints.
pub fn document(study: &CalibrateStudy, part: Shard, fps: &[(usize, Fingerprint)]) -> CalibrateDoc {
    with_entries(
        study,
        part,
        fps.iter().map(|(i, f)| Entry::of(*i, f)).collect(),
    )
}

/// The document of part `part` of `study` holding `entries` (its content hash computed).
fn with_entries(study: &CalibrateStudy, part: Shard, entries: Vec<Entry>) -> CalibrateDoc {
    CalibrateDoc {
        format: CALIBRATE_FORMAT.into(),
        version: CALIBRATE_VERSION,
        program: program(),
        study_hash: study.hash(),
        study: study.clone(),
        shard: part,
        candidates: study.candidates().len(),
        results_hash: crate::sweep::parts::results_hash(part, &entries),
        entries,
    }
}

/// Join the parts of one study (any order) into the whole study's document. Checks, naming
/// the file: format and version, the hash against the study and the first document's, the
/// same `N`, each `K` once, each part holding exactly its candidates, none missing. Errors are
/// `(file, expected)`.
///
/// # Errors
/// `(file, what was expected)`.
pub fn merge(docs: &[(String, CalibrateDoc)]) -> Result<CalibrateDoc, (String, String)> {
    use crate::sweep::parts::{check_hash, check_items, results_hash, Parts};
    let Some((name0, first)) = docs.first() else {
        return Err((
            "(no files)".into(),
            "one or more calibration documents".into(),
        ));
    };
    let mut parts = Parts::new("part", name0, first.shard.n);
    let candidates = first.study.candidates();
    for (name, d) in docs {
        let refuse = |e: String| (name.clone(), e);
        let header = crate::sweep::parts::Header {
            format: &d.format,
            version: d.version,
            program: &d.program,
            study_hash: &d.study_hash,
        };
        let study = (d.study.hash(), d.study == first.study);
        parts
            .admit_document(
                name,
                (CALIBRATE_FORMAT, CALIBRATE_VERSION),
                header,
                (&study.0, study.1),
                &first.study_hash,
                d.shard,
            )
            .map_err(|r| refuse(r.into()))?;
        let expect: Vec<usize> = (0..candidates.len())
            .filter(|&i| d.shard.holds(i))
            .collect();
        let got: Vec<usize> = d.entries.iter().map(|e| e.index).collect();
        let count = (d.candidates != candidates.len()).then(|| {
            crate::sweep::parts::Refusal::expected(format!(
                "the study's {} candidates (found candidates = {})",
                candidates.len(),
                d.candidates
            ))
        });
        count
            .map_or(Ok(()), Err)
            .and_then(|()| check_items("part", "candidates", d.shard, &expect, &got))
            .map_err(|r| refuse(r.into()))?;
        // Every entry's candidate is the study's candidate at its index.
        if let Some(e) = d
            .entries
            .iter()
            .find(|e| e.candidate != candidates[e.index])
        {
            return Err(refuse(format!(
                "entries on the study's candidates: entry {} has {:?}, the study's candidate {} is {:?}",
                e.index, e.candidate, e.index, candidates[e.index]
            )));
        }
        check_hash(
            "entries",
            &d.results_hash,
            &results_hash(d.shard, &d.entries),
        )
        .map_err(|r| refuse(r.into()))?;
    }
    parts.complete(docs.len())?;
    let mut entries: Vec<Entry> = docs
        .iter()
        .flat_map(|(_, d)| d.entries.iter().cloned())
        .collect();
    entries.sort_by_key(|e| e.index);
    Ok(with_entries(&first.study, Shard::WHOLE, entries))
}
