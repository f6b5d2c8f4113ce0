//! `map`: a two-parameter period map around [`crate::classify::run_grid`]: its
//! settings, the data document (the `--out` file, the input of `merge`), its CSV, its figure
//! (the classic period map, with the s.d.o.f. grazing curve and any given curves overlaid) and
//! its text report.

use super::checks::check_param;
use super::report::{check_outputs, line, Outputs, Report, Run};
use super::SceneError;
use crate::classify::{
    parse_part, run_grid, Attractor, Axis, ClassifySettings, MapDoc, Part, ShardBy, Study,
};
use crate::continuation::{with_param, Param};
use crate::model::{ModelConfig, ModelKind};
use crate::plot::{MapFigure, Series, Style};
use serde::{Deserialize, Serialize};

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl std::fmt::Display) -> SceneError {
    SceneError::invalid(key, value, allowed)
}

/// Most values per axis.
pub const MAX_STEPS: usize = 10_000;
/// Most cells of one map (`steps * steps2`).
pub const MAX_CELLS: usize = 1_000_000;

/// What the figure colours (and the CSV's last column holds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[cfg_attr(feature = "cli", value(rename_all = "snake_case"))]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// The class: period k, quasi-periodic, chaotic, non-impacting, ... (default).
    #[default]
    Period,
    /// The largest Lyapunov exponent per forcing period (cells without a period).
    Lyapunov,
    /// Impacts at site 1 per forcing period.
    Impacts,
    /// Mean work-rate `<w>_1 + <w>_2` (eq. 9) of the periodic cells.
    WorkRate,
}

/// A curve drawn over the map (a hook for the two-parameter bifurcation curves of
/// `continue`): `(p1, p2)` points, a line broken at a non-finite point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapCurve {
    /// Legend label.
    pub label: String,
    /// The points `[p1, p2]`.
    pub points: Vec<[f64; 2]>,
}

fn default_param() -> String {
    "omega".into()
}
fn default_transient() -> usize {
    ClassifySettings::default().transient
}
fn default_iterates() -> usize {
    ClassifySettings::default().iterates
}

/// `map`: classify the attractor of every cell of a grid in `(param, param2)`
/// ([`crate::classify`]: period k confirmed by Newton's multipliers, quasi-periodic, chaotic by
/// the largest Lyapunov exponent, non-impacting, escape, undecided with a reason).
///
/// Values `p_i = from + (to - from) i / (steps - 1)` along each row, one row per
/// `param2` value; with `follow` each cell of a row starts from the final state of the
/// previous cell of the row (the first from rest), else every cell from rest.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct MapTask {
    /// First parameter, along the rows (followed with --follow): omega or a numeric model key.
    #[serde(default = "default_param")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_param()))]
    pub param: String,
    /// First value of --param.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub from: f64,
    /// Last value of --param.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub to: f64,
    /// Values of --param (1..=10000).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub steps: usize,
    /// Second parameter, one row per value: omega or a numeric model key (sdof.beta,
    /// contact.gap1, ...), not --param.
    #[cfg_attr(feature = "cli", arg(long))]
    pub param2: String,
    /// First value of --param2.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub from2: f64,
    /// Last value of --param2.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub to2: f64,
    /// Values of --param2 (1..=10000; steps * steps2 <= 1000000).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub steps2: usize,
    /// Forcing frequency when neither parameter is omega.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub omega: Option<f64>,
    /// What the figure colours: period (class), lyapunov, impacts, work_rate (also computes the
    /// work-rates).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub measure: Measure,
    /// Map iterates discarded per cell, 0..=1e8.
    #[serde(default = "default_transient")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_transient(), allow_negative_numbers = true)
    )]
    pub transient: usize,
    /// Map iterates recorded per cell, 2 max_period..=1e7.
    #[serde(default = "default_iterates")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_iterates(), allow_negative_numbers = true)
    )]
    pub iterates: usize,
    /// The other classification settings (`max_period`, `tol`, `extend`, `lyapunov_iterates`,
    /// `lyapunov_zero`, `escape`; defaults of [`ClassifySettings`]); `transient`, `iterates`
    /// and `work_rate` here are replaced by the task's. Not on the command line.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub settings: ClassifySettings,
    /// Start each cell of a row from the previous cell's final state (the first from rest).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub follow: bool,
    /// Compute only the K-th of N parts (rows j with j mod N = K - 1; needs out).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_name = "K/N"))]
    pub shard: Option<String>,
    /// How parts are cut: `rows` (default; `param2` index `j mod N = K - 1`) or `cells`
    /// (flattened index; not with `follow`). Not on the command line (rows).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub by: ShardBy,
    /// Worker threads, 1..=16 (default: one per core, at most 16); the output does not depend on it.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub threads: Option<usize>,
    /// Curves to draw over the figure (default none). Not on the command line.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub curves: Vec<MapCurve>,
    /// Write the data document (JSON; the input of `merge`).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub out: Option<String>,
    /// Write one line per cell (CSV).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Write the figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
}

impl MapTask {
    /// Check the task's values (the model's acceptance of the parameter ranges when `cfg` is
    /// given).
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate_for(&self, cfg: Option<&ModelConfig>) -> Result<(), SceneError> {
        for (k, n) in [("steps", self.steps), ("steps2", self.steps2)] {
            if !(1..=MAX_STEPS).contains(&n) {
                return Err(bad(k, n, format!("an integer in 1..={MAX_STEPS}")));
            }
        }
        let cells = self.steps * self.steps2;
        if cells > MAX_CELLS {
            return Err(bad(
                "steps * steps2",
                cells,
                format!("at most {MAX_CELLS} cells (shard a larger study into several maps)"),
            ));
        }
        if self.param == self.param2 {
            return Err(bad(
                "param2",
                &self.param2,
                format!("a parameter other than param ({})", self.param),
            ));
        }
        let omega_for = |other: &str| {
            if other == "omega" {
                Some(self.from.min(self.to).max(f64::MIN_POSITIVE))
            } else {
                self.omega
            }
        };
        if let (true, Some(w)) = (self.param == "omega" || self.param2 == "omega", self.omega) {
            return Err(bad(
                "omega",
                w,
                "absent when param or param2 = omega (the swept forcing frequency is given by its from and to)",
            ));
        }
        let om1 = if self.param2 == "omega" {
            Some(self.from2)
        } else {
            self.omega
        };
        check_param(
            cfg,
            "param",
            &self.param,
            om1,
            &[("from", self.from), ("to", self.to)],
        )?;
        check_param(
            cfg,
            "param2",
            &self.param2,
            omega_for(&self.param),
            &[("from2", self.from2), ("to2", self.to2)],
        )?;
        if self.steps > 1 && self.to == self.from {
            return Err(bad("to", self.to, "a number != from when steps > 1"));
        }
        if self.steps2 > 1 && self.to2 == self.from2 {
            return Err(bad("to2", self.to2, "a number != from2 when steps2 > 1"));
        }
        self.settings()
            .validate()
            .map_err(|e| bad(&e.field, e.value, e.allowed))?;
        let part = self.part()?;
        if self.follow && self.by == ShardBy::Cells && part.n > 1 {
            return Err(bad(
                "by",
                "cells",
                "rows when following along param (a cell starts from its row's previous cell)",
            ));
        }
        // A part without its own file was printed and dropped (or, from a scene, written over
        // the whole study's `out`): a part is only useful as the input of `merge`.
        if part.n > 1 && self.out.is_none() {
            return Err(bad(
                "out",
                "absent",
                "a file for the part's document when shard is a part K/N with N > 1",
            ));
        }
        if let Some(t) = self.threads {
            if !(1..=super::memory::MAX_WORKERS).contains(&t) {
                return Err(bad("threads", t, super::memory::threads_allowed()));
            }
        }
        for c in &self.curves {
            if c.points.iter().flatten().any(|v| v.is_infinite()) {
                return Err(bad(
                    "curves.points",
                    &c.label,
                    "finite numbers (NaN breaks a line)",
                ));
            }
        }
        Ok(())
    }

    /// Check the task's values without a model.
    ///
    /// # Errors
    /// As [`MapTask::validate_for`].
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_for(None)
    }

    /// The part to compute.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] for `shard` unless `1 <= K <= N <= 10000`.
    pub fn part(&self) -> Result<Part, SceneError> {
        match &self.shard {
            None => Ok(Part::WHOLE),
            Some(s) => parse_part(s).map_err(|_| {
                bad(
                    "shard",
                    format!("`{s}`"),
                    "K/N with integers 1 <= K <= N <= 10000",
                )
            }),
        }
    }

    /// The classification settings of the task.
    pub fn settings(&self) -> ClassifySettings {
        ClassifySettings {
            transient: self.transient,
            iterates: self.iterates,
            work_rate: self.measure == Measure::WorkRate,
            ..self.settings
        }
    }

    /// The study of this task on `cfg` (what the study hash covers).
    pub fn study(&self, cfg: &ModelConfig) -> Study {
        let neither = self.param != "omega" && self.param2 != "omega";
        Study {
            p1: Axis {
                name: self.param.clone(),
                from: self.from,
                to: self.to,
                steps: self.steps,
            },
            p2: Axis {
                name: self.param2.clone(),
                from: self.from2,
                to: self.to2,
                steps: self.steps2,
            },
            omega: if neither { self.omega } else { None },
            follow: self.follow,
            settings: self.settings(),
            model: cfg.clone(),
        }
    }
}

/// Run the `map` task (the part it names), calling `progress` once per cell done.
///
/// # Errors
/// Bad input ([`SceneError`]); failures in single cells are not errors but `failed` cells.
pub fn run_map(
    cfg: &ModelConfig,
    t: &MapTask,
    progress: &(dyn Fn() + Sync),
) -> Result<MapDoc, crate::Error> {
    t.validate_for(Some(cfg))?;
    let (p1, p2) = (Param::parse(&t.param)?, Param::parse(&t.param2)?);
    let study = t.study(cfg);
    let omega0 = t.omega.unwrap_or(1.0);
    let cell = |a: f64, b: f64| -> Result<(ModelConfig, f64), crate::model::ModelError> {
        let (c1, w1) = with_param(cfg, omega0, &p1, a)?;
        with_param(&c1, w1, &p2, b)
    };
    let doc = run_grid(&study, t.part()?, t.by, t.threads, &cell, progress)
        .map_err(|e| SceneError::invalid("map", "study", e.to_string()))?;
    Ok(doc)
}

/// Counts of the cells' labels (`period-1`, `chaotic`, ...), sorted by label.
pub fn class_counts(doc: &MapDoc) -> Vec<(String, usize)> {
    let mut m = std::collections::BTreeMap::<String, usize>::new();
    for c in &doc.cells {
        *m.entry(c.result.attractor.label()).or_default() += 1;
    }
    let mut v: Vec<(String, usize)> = m.into_iter().collect();
    // period-2 before period-10.
    v.sort_by_key(|(l, _)| match l.strip_prefix("period-") {
        Some(k) => (0, k.parse::<usize>().unwrap_or(0), String::new()),
        None => (1, 0, l.clone()),
    });
    v
}

/// CSV of a map document, one line per cell:
/// `index,i,j,p1,p2,class,k,rho,lyapunov,sigma,impacts_per_period,max_impact_velocity,work_rate1,work_rate2,map_iterates`
/// (empty fields where a value does not apply; shortest round-trip decimals).
pub fn map_csv(doc: &MapDoc) -> String {
    use std::fmt::Write;
    let mut s = String::from("index,i,j,p1,p2,class,k,rho,lyapunov,sigma,impacts_per_period,max_impact_velocity,work_rate1,work_rate2,map_iterates\n");
    for c in &doc.cells {
        let r = &c.result;
        let (k, rho, lyap, sigma) = match &r.attractor {
            Attractor::Periodic { k, rho, .. } => {
                (k.to_string(), rho.to_string(), "".into(), "".into())
            }
            Attractor::Chaotic { lyapunov, sigma }
            | Attractor::QuasiPeriodic { lyapunov, sigma } => (
                "".into(),
                "".into(),
                lyapunov.to_string(),
                sigma.to_string(),
            ),
            _ => (String::new(), String::new(), String::new(), String::new()),
        };
        // The first two faces' work-rates (site 1, site 2 of the paper's rod).
        let (w1, w2) = match r.work_rate.as_deref() {
            Some([a, b, ..]) => (a.to_string(), b.to_string()),
            Some([a]) => (a.to_string(), String::new()),
            _ => (String::new(), String::new()),
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{k},{rho},{lyap},{sigma},{},{},{w1},{w2},{}",
            c.index,
            c.i,
            c.j,
            c.p1,
            c.p2,
            r.attractor.label(),
            r.impacts_per_period,
            r.max_impact_velocity,
            r.map_iterates
        );
    }
    s
}

/// The colour of a class label.
fn class_colour(label: &str) -> (u8, u8, u8) {
    const PERIODS: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (188, 189, 34),
        (23, 190, 207),
        (255, 187, 120),
    ];
    match label {
        "non_impacting" => (235, 235, 235),
        "chaotic" => (20, 20, 20),
        "quasi_periodic" => (120, 120, 120),
        "undecided" => (255, 255, 255),
        "escape" => (250, 200, 200),
        "failed" => (255, 0, 255),
        l => match l
            .strip_prefix("period-")
            .and_then(|k| k.parse::<usize>().ok())
        {
            Some(k) if k <= 10 => PERIODS[k - 1],
            _ => (60, 60, 160),
        },
    }
}

/// A continuous measure of a cell for the figure (`None`: drawn as "n/a").
fn measure_of(c: &crate::classify::Cell, m: Measure) -> Option<f64> {
    match m {
        Measure::Period => None,
        Measure::Lyapunov => match c.result.attractor {
            Attractor::Chaotic { lyapunov, .. } | Attractor::QuasiPeriodic { lyapunov, .. } => {
                Some(lyapunov)
            }
            Attractor::Periodic { rho, k, .. } => Some(rho.ln() / k as f64),
            _ => None,
        },
        Measure::Impacts => Some(c.result.impacts_per_period),
        Measure::WorkRate => c.result.work_rate.as_ref().map(|w| w.iter().sum()),
    }
}

/// The s.d.o.f. grazing curve over the figure's omega range, when the map is (omega,
/// `sdof.beta`) of the s.d.o.f.: the linear response of amplitude
/// `beta / sqrt((1 - omega^2)^2 + (2 zeta omega)^2)` (Appendix A) touches the nearer gap
/// `g = min(gap1, gap2)` at `beta = g sqrt((1 - omega^2)^2 + (2 zeta omega)^2)`.
pub fn grazing_curve(study: &Study) -> Option<Vec<[f64; 2]>> {
    let m = &study.model;
    if m.model != ModelKind::Sdof || study.p1.name != "omega" || study.p2.name != "sdof.beta" {
        return None;
    }
    // The nearer of the present faces' gaps (a one-sided stop: its own).
    let g = match (m.contact.gap1, m.contact.gap2) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => return None,
    };
    if !(g > 0.0) || !m.contacts.is_empty() {
        return None;
    }
    let z = m.sdof.zeta;
    let (a, b) = (
        study.p1.from.min(study.p1.to),
        study.p1.from.max(study.p1.to),
    );
    Some(
        (0..=200)
            .map(|i| {
                let w = a + (b - a) * i as f64 / 200.0;
                [
                    w,
                    g * ((1.0 - w * w).powi(2) + (2.0 * z * w).powi(2)).sqrt(),
                ]
            })
            .collect(),
    )
}

/// The map figure of a document: classes (`measure = period`) or eight bins of the measure,
/// with the grazing curve (when it applies) and `curves` overlaid.
pub fn map_figure(doc: &MapDoc, measure: Measure, curves: &[MapCurve]) -> MapFigure {
    let st = &doc.study;
    let step = |a: &Axis| {
        if a.steps > 1 {
            (a.to - a.from).abs() / (a.steps - 1) as f64
        } else {
            1.0
        }
    };
    let (mut classes, mut cells) = (Vec::<(String, (u8, u8, u8))>::new(), Vec::new());
    let vals: Vec<Option<f64>> = doc.cells.iter().map(|c| measure_of(c, measure)).collect();
    let finite: Vec<f64> = vals
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    const BINS: usize = 8;
    for (c, v) in doc.cells.iter().zip(&vals) {
        let label = match (measure, v) {
            (Measure::Period, _) => c.result.attractor.label(),
            (_, Some(v)) if v.is_finite() => {
                let b = if hi > lo {
                    (((v - lo) / (hi - lo)) * BINS as f64)
                        .floor()
                        .min(BINS as f64 - 1.0) as usize
                } else {
                    0
                };
                let w = (hi - lo) / BINS as f64;
                format!("{:.4} .. {:.4}", lo + w * b as f64, lo + w * (b + 1) as f64)
            }
            _ => "n/a".into(),
        };
        let idx = match classes.iter().position(|(l, _)| *l == label) {
            Some(i) => i,
            None => {
                let colour = if measure == Measure::Period || label == "n/a" {
                    if label == "n/a" {
                        (255, 255, 255)
                    } else {
                        class_colour(&label)
                    }
                } else {
                    let t = v
                        .map(|v| if hi > lo { (v - lo) / (hi - lo) } else { 0.0 })
                        .unwrap_or(0.0);
                    // Blue (low) to yellow (high).
                    (
                        (40.0 + 215.0 * t) as u8,
                        (40.0 + 180.0 * t) as u8,
                        (200.0 - 170.0 * t) as u8,
                    )
                };
                classes.push((label, colour));
                classes.len() - 1
            }
        };
        cells.push((c.p1, c.p2, idx));
    }
    // Legend order: periods by k, then the others, by label.
    let mut order: Vec<usize> = (0..classes.len()).collect();
    let key = |l: &str| match l
        .strip_prefix("period-")
        .and_then(|k| k.parse::<usize>().ok())
    {
        Some(k) => (0, k, String::new()),
        None => (1, 0, l.to_string()),
    };
    order.sort_by(|&a, &b| key(&classes[a].0).cmp(&key(&classes[b].0)));
    let mut remap = vec![0; classes.len()];
    for (new, &old) in order.iter().enumerate() {
        remap[old] = new;
    }
    let classes: Vec<_> = order.iter().map(|&i| classes[i].clone()).collect();
    for c in &mut cells {
        c.2 = remap[c.2];
    }
    let counts: Vec<(String, usize)> = classes
        .iter()
        .map(|(l, _)| {
            (
                l.clone(),
                cells.iter().filter(|c| classes[c.2].0 == *l).count(),
            )
        })
        .collect();
    let classes = counts
        .into_iter()
        .zip(classes)
        .map(|((l, n), (_, col))| (format!("{l} ({n})"), col))
        .collect();
    let mut overlays = Vec::new();
    if let Some(g) = grazing_curve(st) {
        overlays.push(Series {
            points: g.iter().map(|p| (p[0], p[1])).collect(),
            style: Style::Solid,
            color: 1,
            label: "grazing (linear response touches the gap)".into(),
        });
    }
    for (i, c) in curves.iter().enumerate() {
        overlays.push(Series {
            points: c.points.iter().map(|p| (p[0], p[1])).collect(),
            style: Style::Solid,
            color: 2 + i % 3,
            label: c.label.clone(),
        });
    }
    let what = match measure {
        Measure::Period => "attractor",
        Measure::Lyapunov => "largest Lyapunov exponent per period",
        Measure::Impacts => "impacts at site 1 per period",
        Measure::WorkRate => "work-rate <w>_1 + <w>_2",
    };
    let mut title = format!(
        "{what} in ({}, {}), {} x {} cells, transient {}{}",
        st.p1.name,
        st.p2.name,
        st.p1.steps,
        st.p2.steps,
        st.settings.transient,
        if st.follow {
            ", followed"
        } else {
            ", from rest"
        }
    );
    if doc.shard != Part::WHOLE {
        title.push_str(&format!(", part {}/{}", doc.shard.k, doc.shard.n));
    }
    MapFigure {
        title,
        xlabel: st.p1.name.clone(),
        ylabel: st.p2.name.clone(),
        cells,
        cell_size: (step(&st.p1), step(&st.p2)),
        classes,
        curves: overlays,
    }
}

/// The figure of a map document as SVG text.
///
/// # Errors
/// [`SceneError::Io`] if plotters fails.
pub fn map_svg(doc: &MapDoc, measure: Measure, curves: &[MapCurve]) -> Result<String, SceneError> {
    crate::plot::render_map_svg(&map_figure(doc, measure, curves)).map_err(|e| SceneError::Io {
        path: "svg".into(),
        message: e.to_string(),
    })
}

/// The text lines of a map's class counts (shared with `merge`).
pub(crate) fn counts_text(doc: &MapDoc) -> String {
    let mut out = String::new();
    let counts: Vec<String> = class_counts(doc)
        .iter()
        .map(|(l, n)| format!("{l} {n}"))
        .collect();
    line!(out, "classes: {}", counts.join(", "));
    out
}

/// A finished map run.
struct MapRun {
    doc: MapDoc,
    elapsed: f64,
}

impl Report for MapRun {
    fn text(&self) -> String {
        let d = &self.doc;
        let st = &d.study;
        let mut out = String::new();
        let n = d.cells.len();
        line!(
            out,
            "{n} cells of ({} in [{}, {}] x {}, {} in [{}, {}] x {}) (part {}/{} by {:?}), transient {} + {} iterates{}: {:.2} s ({:.1} ms per cell)",
            st.p1.name, st.p1.from, st.p1.to, st.p1.steps, st.p2.name, st.p2.from, st.p2.to, st.p2.steps,
            d.shard.k, d.shard.n, d.by, st.settings.transient, st.settings.iterates,
            if st.follow { ", followed" } else { ", from rest" },
            self.elapsed, 1e3 * self.elapsed / (n.max(1) as f64)
        );
        out.push_str(&counts_text(d));
        line!(out, "study hash {}", d.study_hash);
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        let counts: serde_json::Map<String, serde_json::Value> = class_counts(&self.doc)
            .into_iter()
            .map(|(l, n)| (l, n.into()))
            .collect();
        Ok(serde_json::json!({
            "cells": self.doc.cells.len(),
            "shard": self.doc.shard,
            "study_hash": self.doc.study_hash,
            "classes": counts,
        })
        .to_string())
    }
}

fn progress_bar(len: u64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} cells, eta {eta}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// Serialize a map document as its file holds it (compact JSON; what `merge` reproduces).
///
/// # Errors
/// [`SceneError::Io`] if serde fails.
pub fn map_json(doc: &MapDoc) -> Result<String, SceneError> {
    serde_json::to_string(doc).map_err(|e| SceneError::Io {
        path: "json".into(),
        message: e.to_string(),
    })
}

/// Run the `map` task with a progress bar on a terminal (unless `quiet`) and prepare its data
/// document, CSV and figure.
///
/// # Errors
/// As [`run_map`]; an output directory that does not exist, before any work.
pub fn prepare(cfg: &ModelConfig, task: &MapTask, quiet: bool) -> Result<Run, crate::Error> {
    task.validate_for(Some(cfg))?;
    check_outputs(&[
        task.out.as_deref(),
        task.csv.as_deref(),
        task.svg.as_deref(),
    ])?;
    let study = task.study(cfg);
    let count = crate::classify::part_cells(&study, task.part()?, task.by).len();
    let pb = progress_bar(count as u64, quiet);
    let t0 = std::time::Instant::now();
    let doc = run_map(cfg, task, &|| {
        pb.inc(1);
        crate::cancel::tick(pb.position(), count as u64);
    })?;
    let elapsed = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let text = map_json(&doc)?;
    let svg = match &task.svg {
        Some(_) => Some(map_svg(&doc, task.measure, &task.curves)?),
        None => None,
    };
    let csv = task.csv.as_ref().map(|_| map_csv(&doc));
    let mut out = Outputs::default();
    out.add(task.out.as_ref(), Some(&text));
    out.add(task.csv.as_ref(), csv.as_ref());
    out.add(task.svg.as_ref(), svg.as_ref());
    Ok(Run::new(MapRun { doc, elapsed }, out))
}
