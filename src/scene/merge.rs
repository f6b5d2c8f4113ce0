//! `merge`: join the shard documents of one sweep (`diagram --shard K/N --out FILE`) or of one
//! map (`map --shard K/N --out FILE`) into the document of the whole study, dispatching on the
//! documents' `format`.

use super::diagram::{
    diagram_csv, diagram_svg, windows_text, DiagramDoc, DIAGRAM_FORMAT, DIAGRAM_VERSION,
};
use super::memory::MERGE_INPUT_BYTES;
use super::report::{check_outputs, line, Outputs, Report, Run};
use super::{parse_json, SceneError};
use crate::sweep::{periodic_windows, DiagramPoint, Shard};

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

/// Join the shards of one sweep into the document of the whole sweep (shard `1/1`).
///
/// Checks that every document is a diagram document of the same sweep ([`crate::scene::diagram::SweepMeta`] equal,
/// model hash included), that they are parts of the same `N`, that each `K` in `1..=N` appears
/// exactly once and that each holds exactly its indices. `docs` pairs each document with its
/// file name (for messages). Without `follow` the result is bit for bit the unsharded sweep's.
///
/// # Errors
/// [`SceneError::InvalidValue`] with key `merge` naming the file and what is wrong.
pub fn merge_diagrams(docs: &[(String, DiagramDoc)]) -> Result<DiagramDoc, SceneError> {
    use crate::sweep::parts::{check_hash, check_items, results_hash, Parts};
    let Some((name0, first)) = docs.first() else {
        return Err(bad("merge", "no files", "one or more diagram documents"));
    };
    let mut parts = Parts::new("shard", name0, first.shard.n);
    for (name, d) in docs {
        let refuse = |e: String| bad("merge", name, e);
        if d.format != DIAGRAM_FORMAT || d.version != DIAGRAM_VERSION {
            return Err(refuse(format!(
                "a {DIAGRAM_FORMAT} document of version {DIAGRAM_VERSION}"
            )));
        }
        if d.sweep != first.sweep {
            return Err(refuse(format!("a shard of the same sweep as {name0} (param, range, steps, section, transient, keep, follow and model hash {} must agree)", first.sweep.model_hash)));
        }
        // The model the points were computed on: its hash recomputed, so an edited
        // `sweep.model` is refused (as the other kinds recompute their study hash).
        let recomputed = crate::sweep::model_hash(&d.sweep.model);
        if recomputed != d.sweep.model_hash {
            return Err(refuse(format!(
                "`sweep.model` of hash sweep.model_hash = {} (the model's hash is {recomputed}: the model was edited)",
                d.sweep.model_hash
            )));
        }
        parts
            .admit(name, d.shard, "")
            .map_err(|r| refuse(r.into()))?;
        let expect: Vec<usize> = (0..first.sweep.steps)
            .filter(|&i| d.shard.holds(i))
            .collect();
        let got: Vec<usize> = d.points.iter().map(|p| p.index).collect();
        check_items("shard", "points", d.shard, &expect, &got).map_err(|r| refuse(r.into()))?;
        // Every point's parameter must be the sweep's value at its index, to the bit (JSON
        // numbers round-trip exactly): an edited `param` is refused.
        let sw = &first.sweep;
        if let Some(p) = d.points.iter().find(|p| {
            p.param.to_bits() != crate::sweep::value(sw.from, sw.to, sw.steps, p.index).to_bits()
        }) {
            return Err(refuse(format!(
                "points on the sweep: point {} has {} = {:e}, the sweep's value is {:e}",
                p.index,
                sw.param,
                p.param,
                crate::sweep::value(sw.from, sw.to, sw.steps, p.index)
            )));
        }
        if let Some(p) = d
            .points
            .iter()
            .find(|p| p.v.iter().chain(&p.x).any(|z| !z.is_finite()))
        {
            return Err(refuse(format!(
                "finite kept values (point {} has a non-finite one)",
                p.index
            )));
        }
        // The kept values: the content hash written with them.
        check_hash("points", &d.results_hash, &results_hash(d.shard, &d.points))
            .map_err(|r| refuse(r.into()))?;
    }
    parts
        .complete(docs.len())
        .map_err(|(f, e)| bad("merge", f, e))?;
    let mut points: Vec<DiagramPoint> = docs
        .iter()
        .flat_map(|(_, d)| d.points.iter().cloned())
        .collect();
    points.sort_by_key(|p| p.index);
    Ok(DiagramDoc::new(first.sweep.clone(), Shard::WHOLE, points))
}

/// A finished merge: the merged document and the number of shards.
struct MergeRun {
    doc: DiagramDoc,
    shards: usize,
}

impl Report for MergeRun {
    fn text(&self) -> String {
        let (doc, shards) = (&self.doc, self.shards);
        let mut out = String::new();
        line!(
            out,
            "merged {} shard(s): {} values of {} in [{}, {}]",
            shards,
            doc.points.len(),
            doc.sweep.param,
            doc.sweep.from,
            doc.sweep.to
        );
        out.push_str(&windows_text(doc));
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        let doc = &self.doc;
        Ok(serde_json::json!({"shards": self.shards, "points": doc.points.len(), "windows": periodic_windows(&doc.points, doc.shard.n, 1)}).to_string())
    }
}

/// A finished merge of map parts.
struct MapMergeRun {
    doc: crate::classify::MapDoc,
    shards: usize,
}

impl Report for MapMergeRun {
    fn text(&self) -> String {
        let d = &self.doc;
        let mut out = String::new();
        line!(
            out,
            "merged {} part(s): {} cells of ({}, {}), study hash {}",
            self.shards,
            d.cells.len(),
            d.study.p1.name,
            d.study.p2.name,
            d.study_hash
        );
        out.push_str(&super::map::counts_text(d));
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        let counts: serde_json::Map<String, serde_json::Value> =
            super::map::class_counts(&self.doc)
                .into_iter()
                .map(|(l, n)| (l, n.into()))
                .collect();
        Ok(serde_json::json!({"shards": self.shards, "cells": self.doc.cells.len(), "study_hash": self.doc.study_hash, "classes": counts}).to_string())
    }
}

/// Merge map part documents (`texts` pairs each file name with its text).
fn prepare_maps(
    texts: &[(String, String)],
    out: &str,
    csv: Option<&str>,
    svg: Option<&str>,
) -> Result<Run, crate::Error> {
    let mut docs = Vec::new();
    for (f, text) in texts {
        let d: crate::classify::MapDoc = parse_json(text, &format!("map document {f}"))?;
        docs.push((f.clone(), d));
    }
    let doc = crate::classify::merge(&docs).map_err(|e| match e {
        crate::classify::GridError::Merge { file, expected } => bad("merge", file, expected),
        other => bad("merge", "files", other.to_string()),
    })?;
    let text = super::map::map_json(&doc)?;
    let measure = if doc.study.settings.work_rate {
        super::map::Measure::WorkRate
    } else {
        super::map::Measure::Period
    };
    let svg_text = match svg {
        Some(_) => Some(super::map::map_svg(&doc, measure, &[])?),
        None => None,
    };
    let mut outputs = Outputs::default();
    outputs.add(Some(&out.to_string()), Some(&text));
    if let Some(p) = csv {
        outputs.add(Some(&p.to_string()), Some(&super::map::map_csv(&doc)));
    }
    outputs.add(svg.map(String::from).as_ref(), svg_text.as_ref());
    let shards = docs.len();
    Ok(Run::new(MapMergeRun { doc, shards }, outputs))
}

/// A finished merge of calibration parts: the ranking of the whole study.
struct CalibrateMergeRun {
    doc: crate::calibrate::shard::CalibrateDoc,
    shards: usize,
}

impl Report for CalibrateMergeRun {
    fn text(&self) -> String {
        let mut out = String::new();
        line!(
            out,
            "merged {} part(s): {} candidates, study hash {}; nearest to the paper first:",
            self.shards,
            self.doc.entries.len(),
            self.doc.study_hash
        );
        // As the scene writes them: omega0 `equivalent_sdof`, damping on/off, `-` for no value
        // (the Rust debug forms `EquivalentSdof`, `Some(40.59...)`, `None` were printed).
        let o = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |v| v.to_string());
        for (r, e) in self.doc.ranking().iter().enumerate().take(10) {
            let c = &e.candidate;
            let omega0 = serde_json::to_value(c.omega0)
                .map(|v| v.as_str().map_or_else(|| v.to_string(), String::from))
                .unwrap_or_default();
            line!(
                out,
                "  {:2}. distance {:.3}: node {}, x_F {:.4} m, omega0 {}, damping {}, v(6.505) {}, 1->2 at {}, loss at {} ({})",
                r + 1,
                e.distance,
                c.contact_node,
                c.force_position_m,
                omega0,
                if c.contact_damping { "on" } else { "off" },
                o(e.v_6505),
                o(e.omega_12),
                o(e.omega_loss),
                e.loss_kind.as_deref().unwrap_or("none")
            );
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        let ranking: Vec<serde_json::Value> = self
            .doc
            .ranking()
            .iter()
            .map(|e| serde_json::json!({"index": e.index, "candidate": e.candidate, "distance": e.distance}))
            .collect();
        Ok(serde_json::json!({"shards": self.shards, "candidates": self.doc.entries.len(), "study_hash": self.doc.study_hash, "ranking": ranking}).to_string())
    }
}

/// Merge calibration part documents.
fn prepare_calibrations(texts: &[(String, String)], out: &str) -> Result<Run, crate::Error> {
    let mut docs = Vec::new();
    for (f, text) in texts {
        let d: crate::calibrate::shard::CalibrateDoc =
            parse_json(text, &format!("calibration document {f}"))?;
        docs.push((f.clone(), d));
    }
    let doc = crate::calibrate::shard::merge(&docs)
        .map_err(|(file, expected)| bad("merge", file, expected))?;
    let text = serde_json::to_string(&doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })?;
    let mut outputs = Outputs::default();
    outputs.add(Some(&out.to_string()), Some(&text));
    let shards = docs.len();
    Ok(Run::new(CalibrateMergeRun { doc, shards }, outputs))
}

/// A finished merge of basin parts: the whole picture.
struct BasinMergeRun {
    basin: crate::manifold::basin::Basin,
    study_hash: String,
    shards: usize,
}

impl Report for BasinMergeRun {
    fn text(&self) -> String {
        let mut out = String::new();
        line!(
            out,
            "merged {} part(s): {} cells, study hash {}",
            self.shards,
            self.basin.labels.len(),
            self.study_hash
        );
        out.push_str(&super::basin::counts_text(&self.basin));
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        Ok(serde_json::json!({"shards": self.shards, "cells": self.basin.labels.len(), "study_hash": self.study_hash, "attractors": self.basin.attractors, "counts": self.basin.counts, "undecided": self.basin.undecided}).to_string())
    }
}

/// Merge basin part documents; the figure has no stable manifolds (the unsharded `basin`
/// draws them).
fn prepare_basins(
    texts: &[(String, String)],
    out: &str,
    svg: Option<&str>,
) -> Result<Run, crate::Error> {
    use crate::manifold::basin::{merge, BasinDoc};
    let mut docs = Vec::new();
    for (f, text) in texts {
        let d: BasinDoc = parse_json(text, &format!("basin document {f}"))?;
        docs.push((f.clone(), d));
    }
    let doc = merge(&docs).map_err(|(file, expected)| bad("merge", file, expected))?;
    let text = serde_json::to_string(&doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })?;
    let basin = doc.finish();
    let svg_text = match svg {
        Some(_) => {
            let st = &doc.study;
            let cfg = st.model.clone();
            let saddle = nalgebra::DVector::from_vec(st.saddle.to_vec());
            let tp = std::f64::consts::TAU / st.omega;
            Some(
                super::basin::basin_svg(
                    st.omega,
                    &cfg,
                    &basin,
                    &[],
                    &saddle,
                    &st.foci,
                    st.section,
                    tp,
                )
                .map_err(|e| SceneError::Io {
                    path: "svg".into(),
                    message: e.to_string(),
                })?,
            )
        }
        None => None,
    };
    let mut outputs = Outputs::default();
    outputs.add(Some(&out.to_string()), Some(&text));
    outputs.add(svg.map(String::from).as_ref(), svg_text.as_ref());
    let shards = docs.len();
    Ok(Run::new(
        BasinMergeRun {
            basin,
            study_hash: doc.study_hash,
            shards,
        },
        outputs,
    ))
}

/// Merge Monte Carlo part documents: the merged document (`out`), its CSV and its figures
/// (`svg`, a prefix), and the whole study's report.
fn prepare_montecarlos(
    texts: &[(String, String)],
    out: &str,
    csv: Option<&str>,
    svg: Option<&str>,
) -> Result<Run, crate::Error> {
    use super::montecarlo::{whole_outputs, whole_report};
    use crate::random::study::{merge, McDoc};
    check_outputs(
        &super::montecarlo::svg_paths(svg)
            .iter()
            .map(|p| Some(p.as_str()))
            .collect::<Vec<_>>(),
    )?;
    let mut docs = Vec::new();
    for (f, text) in texts {
        let d: McDoc = parse_json(text, &format!("Monte Carlo document {f}"))?;
        docs.push((f.clone(), d));
    }
    let doc = merge(&docs).map_err(|(file, expected)| bad("merge", file, expected))?;
    let r = whole_report(&doc, svg.is_some())?;
    let outputs = whole_outputs(&r, Some(out), csv, svg);
    Ok(Run::new(r, outputs))
}

/// The `format` field of a document's text (`None` if it is not a JSON object with one).
fn format_of(text: &str) -> Option<String> {
    #[derive(serde::Deserialize)]
    struct Head {
        format: Option<String>,
    }
    serde_json::from_str::<Head>(text).ok()?.format
}

/// The refusal of inputs over [`MERGE_INPUT_BYTES`] in all (`f` the file that passed it).
fn too_much(f: &str, total: u64) -> SceneError {
    bad(
        "merge",
        f,
        format!(
            "input documents of at most {} in all (MERGE_INPUT_BYTES, scene::memory; these are {total} bytes): merge fewer or smaller parts",
            super::memory::size(MERGE_INPUT_BYTES)
        ),
    )
}

/// Read the shard documents `files`, merge them and prepare the merged document (`out`), its
/// CSV and its figure.
///
/// # Errors
/// An output directory that does not exist (before reading), a file that cannot be read or is
/// not a diagram document, or shards that do not make one sweep ([`merge_diagrams`]).
pub fn prepare(
    files: &[String],
    out: &str,
    csv: Option<&str>,
    svg: Option<&str>,
) -> Result<Run, crate::Error> {
    check_outputs(&[Some(out), csv, svg])?;
    let mut texts = Vec::new();
    // At most `DOCUMENT_MAX_BYTES` (256 MiB) per shard, `MERGE_INPUT_BYTES` (1 GiB) in all:
    // the sizes summed before any is read, the texts as they are read.
    let sizes = files.iter().filter_map(|f| std::fs::metadata(f).ok());
    let listed: u64 = sizes.filter(|m| m.is_file()).map(|m| m.len()).sum();
    if listed > MERGE_INPUT_BYTES {
        return Err(too_much(&files[files.len() - 1], listed).into());
    }
    let mut total = 0u64;
    for f in files {
        let text = crate::files::read_capped(f, crate::files::DOCUMENT_MAX_BYTES, "document")
            .map_err(super::report::files_error)?;
        total += text.len() as u64;
        if total > MERGE_INPUT_BYTES {
            return Err(too_much(f, total).into());
        }
        texts.push((f.clone(), text));
    }
    // Dispatch on the first document's format; every other must have the same.
    let first = texts.first().and_then(|(_, t)| format_of(t));
    for (f, t) in &texts {
        let this = format_of(t);
        if first.is_some()
            && this != first
            && (this.is_some() || first.as_deref() == Some(crate::classify::MAP_FORMAT))
        {
            return Err(bad(
                "merge",
                f,
                format!(
                    "a document of the same format as {} ({})",
                    texts[0].0,
                    first.as_deref().unwrap_or("unknown")
                ),
            )
            .into());
        }
    }
    // One arm per document format; a new shardable task adds
    // its format here with a `prepare_*` that parses its documents, checks them with
    // `crate::sweep::parts` (same study, each part once, none missing, items on the study,
    // `results_hash`) and builds the merged document with the unsharded run's constructor.
    match first.as_deref() {
        Some(crate::classify::MAP_FORMAT) => return prepare_maps(&texts, out, csv, svg),
        Some(crate::calibrate::shard::CALIBRATE_FORMAT) => {
            if let Some(opt) = csv.map(|_| "--csv").or(svg.map(|_| "--svg")) {
                return Err(bad(opt, "given", "not for calibration documents (only --out)").into());
            }
            return prepare_calibrations(&texts, out);
        }
        Some(crate::random::study::MONTECARLO_FORMAT) => {
            return prepare_montecarlos(&texts, out, csv, svg);
        }
        Some(crate::manifold::basin::BASIN_FORMAT) => {
            if csv.is_some() {
                return Err(bad(
                    "--csv",
                    "given",
                    "not for basin documents (--out and --svg)",
                )
                .into());
            }
            return prepare_basins(&texts, out, svg);
        }
        _ => {}
    }
    let mut docs = Vec::new();
    for (f, text) in &texts {
        let d: DiagramDoc = parse_json(text, &format!("diagram document {f}"))?;
        docs.push((f.clone(), d));
    }
    let doc = merge_diagrams(&docs)?;
    let text = serde_json::to_string(&doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })?;
    let svg_text = match svg {
        Some(_) => Some(diagram_svg(&doc)?),
        None => None,
    };
    let mut outputs = Outputs::default();
    outputs.add(Some(&out.to_string()), Some(&text));
    if let Some(p) = csv {
        outputs.add(Some(&p.to_string()), Some(&diagram_csv(&doc)));
    }
    outputs.add(svg.map(String::from).as_ref(), svg_text.as_ref());
    let shards = docs.len();
    Ok(Run::new(MergeRun { doc, shards }, outputs))
}
