//! The Monte Carlo study over load seeds and uncertain model values: what a study computes
//! ([`McStudy`], hashed), its samples ([`run_sample`]: the draw of sample `i`,
//! [`super::montecarlo::draw`], the drawn model, one long run [`super::run::sample_run`] and its
//! statistics), the documents of its parts ([`McDoc`], [`compute_part`]), their merge into the
//! whole ([`merge`]) and the distributions of a whole document ([`summarize`]): the mean
//! work-rate per face and the lifetime to a wear depth with the work-rate held (Archard, eq. 6
//! and 12, [`super::montecarlo::held_lifetime`]), percentiles and histograms. The draws of sample
//! `i` depend on the study seed and `i` only, so a merged document equals the unsharded run's
//! byte for byte (`docs/random.md`).

use super::montecarlo::{draw, held_lifetime, Summary, Uncertain};
use super::stats::Estimate;
use super::Spectrum;
use crate::model::{ModelConfig, ModelKey};
use crate::sweep::Shard;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `format` of a Monte Carlo document.
pub const MONTECARLO_FORMAT: &str = "vibroimpact-montecarlo";
/// The version of the Monte Carlo document.
pub const MONTECARLO_VERSION: u32 = 2;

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
        /// Its class and message.
        failure: crate::stop::Failure,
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
    let outcome = (|| -> Result<Outcome, crate::Error> {
        let mut cfg = study.model.clone();
        for (u, &x) in study.vary.iter().zip(&d.values) {
            let key: ModelKey = u.key.parse()?;
            key.set_f64(&mut cfg, x)?;
        }
        cfg.validate()?;
        let s = super::run::sample_run(
            &cfg,
            &study.spectrum,
            d.load_seed,
            study.batch_factor,
            study.transient_factor,
            study.points_per_period,
            false,
        )?;
        let r = &s.run;
        Ok(Outcome::Done {
            impacts: r.faces.iter().map(|f| f.impacts).collect(),
            work_rate: r.faces.iter().map(|f| f.work_rate).collect(),
            rms_contact: r.rms[s.sys.sites[0].dof].mean,
        })
    })()
    .unwrap_or_else(|e| Outcome::Failed {
        failure: crate::stop::Failure::of(&e),
    });
    McSample {
        index: i,
        load_seed: d.load_seed,
        values: d.values,
        outcome,
    }
}

/// The memory one sample may take at most (640 MiB): its load history and inverse FFT
/// ([`super::SAMPLE_LOAD_BYTES`], 384 MiB) and its integrator's per-state tables
/// ([`crate::integrate::exact::STATE_TABLES_BYTES`], 256 MiB).
pub const SAMPLE_BYTES: usize =
    super::SAMPLE_LOAD_BYTES + crate::integrate::exact::STATE_TABLES_BYTES;

/// The memory of the samples running at once, at most (5 GiB): [`compute_part`] runs at most
/// `MONTECARLO_BYTES / SAMPLE_BYTES` = [`MAX_SAMPLE_WORKERS`] samples at a time.
pub const MONTECARLO_BYTES: usize = 5 << 30;

/// The most samples [`compute_part`] runs at once (8 = [`MONTECARLO_BYTES`] / [`SAMPLE_BYTES`]).
pub const MAX_SAMPLE_WORKERS: usize = MONTECARLO_BYTES / SAMPLE_BYTES;

/// The worker threads of [`compute_part`]: rayon's (`RAYON_NUM_THREADS`, default the cores),
/// at most [`MAX_SAMPLE_WORKERS`], and at most as many samples as [`MONTECARLO_BYTES`] holds
/// with the table bound in force (`integrate::exact::default_table_bytes`, raised by
/// `VIBROIMPACT_TABLE_MIB`) and what the eigendecomposition cache holds beyond its default
/// (it follows the bound, `integrate::exact::eigen_cache_bytes`); one at least.
pub fn sample_workers() -> usize {
    use crate::integrate::exact::{default_table_bytes, eigen_cache_bytes, EIGEN_CACHE_BYTES};
    let sample = super::SAMPLE_LOAD_BYTES + default_table_bytes();
    let extra_cache = eigen_cache_bytes().saturating_sub(EIGEN_CACHE_BYTES);
    let fit = (MONTECARLO_BYTES.saturating_sub(extra_cache) / sample).max(1);
    rayon::current_num_threads().clamp(1, MAX_SAMPLE_WORKERS.min(fit))
}

/// The samples of part `part` of `study`, in index order, in parallel on [`sample_workers`]
/// threads (so within [`MONTECARLO_BYTES`]), with a progress bar over the samples unless
/// `quiet`. The result does not depend on the thread count.
pub fn compute_part(study: &McStudy, part: Shard, quiet: bool) -> McDoc {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(sample_workers())
        .build()
    {
        Ok(pool) => pool.install(|| compute_part_here(study, part, quiet, true)),
        // No thread could be started for the pool: the samples run one after another here.
        Err(_) => compute_part_here(study, part, quiet, false),
    }
}

/// [`compute_part`] on the current rayon pool (`parallel`) or on this thread.
fn compute_part_here(study: &McStudy, part: Shard, quiet: bool, parallel: bool) -> McDoc {
    let idx: Vec<usize> = (0..study.samples).filter(|&i| part.holds(i)).collect();
    let bar = crate::files::progress::Progress::new(idx.len() as u64, "samples", quiet);
    let done = std::sync::atomic::AtomicU64::new(0);
    let one = |&i: &usize| {
        let s = run_sample(study, i);
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        bar.set(n);
        s
    };
    let samples: Vec<McSample> = if parallel {
        idx.par_iter().map(one).collect()
    } else {
        idx.iter().map(one).collect()
    };
    McDoc::new(study, part, samples)
}

/// Join part documents into the document of the whole study: each a Monte Carlo document of
/// the same study (format, version, program, study hash recomputed), each `K` of one `N` once,
/// none missing, each holding exactly its samples in index order, its `results_hash` intact.
///
/// # Errors
/// `(file, what was expected)`.
pub fn merge(docs: &[(String, McDoc)]) -> Result<McDoc, (String, String)> {
    use crate::sweep::parts::{check_hash, check_items, results_hash, Parts};
    let Some((name0, first)) = docs.first() else {
        return Err((
            "(no files)".into(),
            "one or more Monte Carlo documents".into(),
        ));
    };
    let mut parts = Parts::new("part", name0, first.shard.n);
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
                (MONTECARLO_FORMAT, MONTECARLO_VERSION),
                header,
                (&study.0, study.1),
                &first.study_hash,
                d.shard,
            )
            .map_err(|r| refuse(r.into()))?;
        let expect: Vec<usize> = (0..d.study.samples).filter(|&i| d.shard.holds(i)).collect();
        let got: Vec<usize> = d.samples.iter().map(|s| s.index).collect();
        check_items("part", "samples", d.shard, &expect, &got).map_err(|r| refuse(r.into()))?;
        // Each sample's draw is a function of (seed, index): its values and load seed, to the
        // bit, or the sample was edited.
        for s in &d.samples {
            let dr = draw(d.study.seed, s.index, &d.study.vary);
            let same = dr.load_seed == s.load_seed
                && dr.values.len() == s.values.len()
                && dr
                    .values
                    .iter()
                    .zip(&s.values)
                    .all(|(a, b)| a.to_bits() == b.to_bits());
            if !same {
                return Err(refuse(format!(
                    "sample {}'s values and load_seed drawn from (seed {}, index {}): load_seed {}, values {:?} (the document has {}, {:?})",
                    s.index, d.study.seed, s.index, dr.load_seed, dr.values, s.load_seed, s.values
                )));
            }
        }
        check_hash(
            "samples",
            &d.results_hash,
            &results_hash(d.shard, &d.samples),
        )
        .map_err(|r| refuse(r.into()))?;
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
            Outcome::Failed { failure } => Some(failure.message.as_str()),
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
