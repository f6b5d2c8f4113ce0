//! The two-parameter grid: a [`Study`] over the plane (p1, p2), its parts, its documents and the
//! merge of the parts.

use super::{build, classify_cells, classify_row, CellResult, ClassifySettings, SettingsError};
use crate::model::{ModelConfig, System};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `format` field of a map document.
pub const MAP_FORMAT: &str = "vibroimpact-map";
/// The `version` of the map document layout (2: `results_hash` added; 3: a failed cell holds a
/// `failure {kind, message}` instead of a `reason` string).
pub const MAP_VERSION: u32 = 3;

/// One parameter axis: `steps` values from `from` to `to`, both included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The parameter: `omega` or a numeric model key (`sdof.beta`, `contact.gap1`, ...); the
    /// closure given to [`run_grid`] interprets it.
    pub name: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values, 1..=100000.
    pub steps: usize,
}

impl Axis {
    /// Value `i`: `from + (to - from) i / (steps - 1)` (`from` when `steps = 1`): the one
    /// sweep formula, [`crate::sweep::value`] (a diagram's values and a map's are the same
    /// numbers).
    pub fn value(&self, i: usize) -> f64 {
        crate::sweep::value(self.from, self.to, self.steps, i)
    }

    fn validate(&self, which: &str) -> Result<(), GridError> {
        if !(self.from.is_finite() && self.to.is_finite()) {
            return Err(GridError::Invalid {
                field: format!("{which}.from/to"),
                value: format!("{} .. {}", self.from, self.to),
                allowed: "finite numbers".into(),
            });
        }
        if self.steps == 0 || self.steps > 100_000 {
            return Err(GridError::Invalid {
                field: format!("{which}.steps"),
                value: self.steps.to_string(),
                allowed: "1..=100000".into(),
            });
        }
        if self.name.is_empty() {
            return Err(GridError::Invalid {
                field: format!("{which}.name"),
                value: "\"\"".into(),
                allowed: "omega or a numeric model key".into(),
            });
        }
        Ok(())
    }
}

/// A two-parameter study: everything that determines its cells' results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// The first parameter, varied along each row (and followed along when `follow`).
    pub p1: Axis,
    /// The second parameter, one row per value.
    pub p2: Axis,
    /// The forcing frequency when neither parameter is omega (recorded for the hash; the
    /// closure applies it).
    pub omega: Option<f64>,
    /// Start each cell of a row from the final state of the previous cell (the first from rest).
    pub follow: bool,
    /// The classification settings.
    pub settings: ClassifySettings,
    /// The base model the closure varies.
    pub model: ModelConfig,
}

impl Study {
    /// Number of cells, `p1.steps * p2.steps`.
    pub fn cells(&self) -> usize {
        self.p1.steps * self.p2.steps
    }

    /// The study hash: FNV-1a (64 bit) of the JSON text of (format, version, program version,
    /// study), as 16 hex digits. Two documents with the same hash come from the same study run
    /// by the same program version.
    pub fn hash(&self) -> String {
        let text =
            serde_json::to_string(&(MAP_FORMAT, MAP_VERSION, program(), self)).unwrap_or_default();
        crate::sweep::parts::fnv1a_hex(&text)
    }
}

fn program() -> String {
    format!("vibroimpact {}", env!("CARGO_PKG_VERSION"))
}

/// How a study is cut into parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShardBy {
    /// Part `k` of `n` holds the rows `j` (p2 index) with `j mod n = k - 1` (default; works
    /// with `follow`).
    #[default]
    Rows,
    /// Part `k` of `n` holds the cells `c = j * p1.steps + i` with `c mod n = k - 1` (finer
    /// balance; not with `follow`, which needs a row's previous cell).
    Cells,
}

/// Part `k` of `n` of a study (1-based): the one shard type of the crate
/// ([`crate::sweep::Shard`], `{"k": K, "n": N}` in every document).
pub type Part = crate::sweep::Shard;

/// Parse `K/N` (`1 <= K <= N <= 10000`) into a [`Part`].
///
/// # Errors
/// [`GridError::Invalid`] with field `shard`.
pub fn parse_part(s: &str) -> Result<Part, GridError> {
    Part::parse(s).ok_or_else(|| GridError::Invalid {
        field: "shard".into(),
        value: format!("`{s}`"),
        allowed: "K/N with integers 1 <= K <= N <= 10000".into(),
    })
}

/// One cell of a map document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cell {
    /// Cell index `j * p1.steps + i`.
    pub index: usize,
    /// Index along p1.
    pub i: usize,
    /// Index along p2.
    pub j: usize,
    /// Value of p1.
    pub p1: f64,
    /// Value of p2.
    pub p2: f64,
    /// The classification.
    pub result: CellResult,
}

/// A map document: one part of a study, or (`shard` 1/1) the whole study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapDoc {
    /// [`MAP_FORMAT`].
    pub format: String,
    /// [`MAP_VERSION`].
    pub version: u32,
    /// `vibroimpact <crate version>`.
    pub program: String,
    /// [`Study::hash`].
    pub study_hash: String,
    /// The study.
    pub study: Study,
    /// Which part (1/1 for a whole study).
    pub shard: Part,
    /// How the study was cut (`rows` for a whole study).
    pub by: ShardBy,
    /// Content hash of `(shard, cells)` ([`crate::sweep::parts::results_hash`]): [`merge`]
    /// refuses a part whose cells were edited after they were computed.
    pub results_hash: String,
    /// The part's cells in index order.
    pub cells: Vec<Cell>,
}

impl MapDoc {
    /// The document of part `shard` (cut by `by`) of `study` holding `cells`.
    pub fn new(study: &Study, shard: Part, by: ShardBy, cells: Vec<Cell>) -> MapDoc {
        MapDoc {
            format: MAP_FORMAT.into(),
            version: MAP_VERSION,
            program: program(),
            study_hash: study.hash(),
            study: study.clone(),
            shard,
            by,
            results_hash: crate::sweep::parts::results_hash(shard, &cells),
            cells,
        }
    }
}

/// Errors of the grid and of the merge.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A setting out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// A field of the study or an option out of range.
    #[error("invalid value {value} for `{field}`: allowed {allowed}")]
    Invalid {
        /// The field.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The part documents cannot be merged.
    #[error("merge: {file}: expected {expected}")]
    Merge {
        /// The offending file (or a summary of the set).
        file: String,
        /// What was expected of it.
        expected: String,
    },
}

/// The indices of the cells a part holds, in index order.
pub fn part_cells(study: &Study, part: Part, by: ShardBy) -> Vec<usize> {
    let n1 = study.p1.steps;
    (0..study.cells())
        .filter(|&c| match by {
            ShardBy::Rows => part.holds(c / n1),
            ShardBy::Cells => part.holds(c),
        })
        .collect()
}

/// Run part `part` of `study`, cut by `by`. `cell_model(p1, p2)` gives the model and forcing
/// frequency of the cell at (p1, p2) (the scene layer builds it from the parameter keys); an
/// error there is kept as the cell's [`super::Attractor::Failed`]. Rows (and, without `follow`,
/// cells) run in parallel on `threads` worker threads (default: rayon's global pool); the
/// document does not depend on the thread count. `progress` is called once per cell done.
///
/// # Errors
/// [`GridError`] for bad settings, axes, part or thread count, and for `follow` with
/// [`ShardBy::Cells`].
pub fn run_grid<F, E>(
    study: &Study,
    part: Part,
    by: ShardBy,
    threads: Option<usize>,
    cell_model: &F,
    progress: &(dyn Fn() + Sync),
) -> Result<MapDoc, GridError>
where
    F: Fn(f64, f64) -> Result<(ModelConfig, f64), E> + Sync,
    E: Into<crate::Error>,
{
    study.settings.validate()?;
    study.p1.validate("p1")?;
    study.p2.validate("p2")?;
    if study.cells() > 10_000_000 {
        return Err(GridError::Invalid {
            field: "p1.steps * p2.steps".into(),
            value: study.cells().to_string(),
            allowed: "at most 1e7 cells".into(),
        });
    }
    if part.k == 0 || part.k > part.n || part.n > 10_000 {
        return Err(GridError::Invalid {
            field: "shard".into(),
            value: format!("{}/{}", part.k, part.n),
            allowed: "K/N with 1 <= K <= N <= 10000".into(),
        });
    }
    if study.follow && by == ShardBy::Cells && part.n > 1 {
        return Err(GridError::Invalid {
            field: "by".into(),
            value: "cells".into(),
            allowed: "rows when following along p1 (a cell starts from its row's previous cell)"
                .into(),
        });
    }
    let by = if part.n == 1 { ShardBy::Rows } else { by };
    let n1 = study.p1.steps;
    let held = part_cells(study, part, by);
    let make = |c: usize| -> Result<(System, f64), crate::Error> {
        let (cfg, omega) =
            cell_model(study.p1.value(c % n1), study.p2.value(c / n1)).map_err(Into::into)?;
        Ok((build(&cfg)?, omega))
    };
    let s = &study.settings;
    let compute = || -> Vec<CellResult> {
        if study.follow {
            // Rows in parallel, each row's cells in order.
            let mut rows: Vec<Vec<usize>> = Vec::new();
            for &c in &held {
                match rows.last_mut() {
                    Some(r) if r[0] / n1 == c / n1 => r.push(c),
                    _ => rows.push(vec![c]),
                }
            }
            rows.par_iter()
                .map(|row| {
                    // The system is rebuilt only when the model changes along the row
                    // (an omega row keeps one system).
                    let last: std::cell::RefCell<Option<(ModelConfig, System)>> =
                        std::cell::RefCell::new(None);
                    let r = classify_row(row, true, s, |c| {
                        let (cfg, omega) =
                            cell_model(study.p1.value(c % n1), study.p2.value(c / n1))
                                .map_err(Into::into)?;
                        let mut l = last.borrow_mut();
                        if let Some((c0, sys)) = l.as_ref() {
                            if *c0 == cfg {
                                progress();
                                return Ok((sys.clone(), omega));
                            }
                        }
                        let sys = build(&cfg)?;
                        *l = Some((cfg, sys.clone()));
                        progress();
                        Ok((sys, omega))
                    });
                    r
                })
                .flatten()
                .collect()
        } else {
            classify_cells(&held, s, |c| {
                let r = make(c);
                progress();
                r
            })
        }
    };
    let results = match threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| GridError::Invalid {
                field: "threads".into(),
                value: t.to_string(),
                allowed: format!("a thread count the system can start ({e})"),
            })?
            .install(compute),
        None => compute(),
    };
    let cells = held
        .iter()
        .zip(results)
        .map(|(&c, result)| Cell {
            index: c,
            i: c % n1,
            j: c / n1,
            p1: study.p1.value(c % n1),
            p2: study.p2.value(c / n1),
            result,
        })
        .collect();
    Ok(MapDoc::new(study, part, by, cells))
}

/// Join the part documents of one study (in any order) into the whole study's document, equal
/// to (and serialized byte for byte as) the unsharded run's.
///
/// Checks, naming the file: each is a map document of this version, its hash matches its study
/// and the first document's (same study, model and program version), all are parts `K/N` of
/// the same `N` cut the same way, each `K` appears once, each holds exactly its cells, and no
/// part is missing. `docs` pairs each document with its file name.
///
/// # Errors
/// [`GridError::Merge`].
pub fn merge(docs: &[(String, MapDoc)]) -> Result<MapDoc, GridError> {
    use crate::sweep::parts::{check_hash, check_items, results_hash, Parts};
    let bad = |file: &str, expected: String| GridError::Merge {
        file: file.into(),
        expected,
    };
    let Some((name0, first)) = docs.first() else {
        return Err(bad("(no files)", "one or more map documents".into()));
    };
    let mut parts = Parts::new("part", name0, first.shard.n);
    for (name, d) in docs {
        let refuse = |e: String| bad(name, e);
        if d.format != MAP_FORMAT || d.version != MAP_VERSION {
            return Err(refuse(format!(
                "a {MAP_FORMAT} document of version {MAP_VERSION} (found {} version {})",
                d.format, d.version
            )));
        }
        if d.study.hash() != d.study_hash || d.program != program() {
            return Err(refuse(format!(
                "a document written by {} whose study_hash matches its study (found {} from {}, recomputed {})",
                program(),
                d.study_hash,
                d.program,
                d.study.hash()
            )));
        }
        if d.study_hash != first.study_hash || d.study != first.study {
            return Err(refuse(format!(
                "a part of the same study as {name0} (study hash {}, found {})",
                first.study_hash, d.study_hash
            )));
        }
        let how = format!(" cut by {:?}", first.by);
        if d.by != first.by {
            return Err(refuse(format!(
                "a part K/{}{how} like {name0} (found {}/{} by {:?})",
                first.shard.n, d.shard.k, d.shard.n, d.by
            )));
        }
        parts
            .admit(name, d.shard, &how)
            .map_err(|r| refuse(r.into()))?;
        let expect = part_cells(&d.study, d.shard, d.by);
        let got: Vec<usize> = d.cells.iter().map(|c| c.index).collect();
        check_items("part", "cells", d.shard, &expect, &got).map_err(|r| refuse(r.into()))?;
        // Every cell on the study's grid, to the bit (an edited parameter value is refused).
        let (a1, a2, n1) = (&d.study.p1, &d.study.p2, d.study.p1.steps);
        if let Some(c) = d.cells.iter().find(|c| {
            c.i != c.index % n1
                || c.j != c.index / n1
                || c.p1.to_bits() != a1.value(c.index % n1).to_bits()
                || c.p2.to_bits() != a2.value(c.index / n1).to_bits()
        }) {
            return Err(refuse(format!(
                "cells on the study's grid: cell {} has (i, j) = ({}, {}), ({}, {}) = ({:e}, {:e}); the grid's are ({}, {}), ({:e}, {:e})",
                c.index,
                c.i,
                c.j,
                a1.name,
                a2.name,
                c.p1,
                c.p2,
                c.index % n1,
                c.index / n1,
                a1.value(c.index % n1),
                a2.value(c.index / n1)
            )));
        }
        check_hash("cells", &d.results_hash, &results_hash(d.shard, &d.cells))
            .map_err(|r| refuse(r.into()))?;
    }
    parts.complete(docs.len()).map_err(|(f, e)| bad(&f, e))?;
    let mut cells: Vec<Cell> = docs
        .iter()
        .flat_map(|(_, d)| d.cells.iter().cloned())
        .collect();
    cells.sort_by_key(|c| c.index);
    Ok(MapDoc::new(&first.study, Part::WHOLE, ShardBy::Rows, cells))
}
