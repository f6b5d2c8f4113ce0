//! The `calibrate` task: evaluate the paper's bifurcation fingerprint over candidate beam
//! configurations (`crate::calibrate`) and rank them by their distance to the paper.

use super::diagram::{run_diagram, DiagramTask};
use super::report::{line, Outputs, Report, Run};
use super::SceneError;
use crate::calibrate::windows::{second_stage, SecondStage, SweepValue};
use crate::calibrate::{Candidate, Fingerprint, Omega0};
use crate::model::ModelConfig;
use crate::plot::{Figure, Series, Style};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

fn default_nodes() -> Vec<usize> {
    vec![2, 3, 4]
}
fn default_omega0() -> Vec<Omega0> {
    vec![Omega0::FeFundamental, Omega0::EquivalentSdof]
}
fn default_scan() -> (f64, f64) {
    (6.0, 7.2)
}
fn default_contact_damping() -> Vec<bool> {
    vec![false]
}
fn default_second_stage() -> usize {
    6
}

/// The most candidates a `calibrate` study evaluates (10000): the default grid is 276, each
/// candidate a continuation of about 0.4 s of CPU (docs/performance.md), so the cap is about an
/// hour on two cores; a larger grid is refused before any work (shard a study of the cap
/// instead of raising it).
pub const MAX_CANDIDATES: usize = 10_000;

/// The most candidates given the second stage (100): about 20 s each, so at most about 35 min.
pub const MAX_SECOND_STAGE: usize = 100;

/// `calibrate`: the candidate grid and the scan range of the continuation.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrateTask {
    /// Contact nodes to try (default [2, 3, 4]).
    #[serde(default = "default_nodes")]
    pub contact_nodes: Vec<usize>,
    /// Force positions in m (default: every node and every element midpoint).
    #[serde(default)]
    pub positions_m: Option<Vec<f64>>,
    /// omega0 definitions (default both).
    #[serde(default = "default_omega0")]
    pub omega0: Vec<Omega0>,
    /// Contact damping switches to try (`contact.damping` of each candidate): default `[false]`
    /// (undamped contact only); `[false, true]` doubles the candidates with and without the
    /// dashpot `c_k k_c` on the engaged contact spring.
    #[serde(default = "default_contact_damping")]
    pub contact_damping: Vec<bool>,
    /// Range of omega of the period-one branch continuation (default [6.0, 7.2]).
    #[serde(default = "default_scan")]
    pub scan: (f64, f64),
    /// How many of the best candidates get the second stage (`crate::calibrate::windows`: a
    /// sweep of the impact map over [5.75, 8.2], 491 values, 800 + 200 iterates each as
    /// the paper's Fig. 2b, followed and from rest, about 20 s per candidate); default 6, 0 skips it,
    /// at most [`MAX_SECOND_STAGE`].
    #[serde(default = "default_second_stage")]
    pub second_stage: usize,
    /// Write the figure (omega of the 1 -> 2 change and of the loss against force position).
    #[serde(default)]
    pub svg: Option<String>,
    /// Evaluate only part `"K/N"` of the candidates (those `i` with `i mod N = K - 1`; default:
    /// all). A part skips the second stage (it needs the whole ranking) and needs `out`.
    #[serde(default)]
    pub shard: Option<String>,
    /// Write the calibration document (JSON, [`crate::calibrate::shard::CalibrateDoc`]; the
    /// input of `merge`).
    #[serde(default)]
    pub out: Option<String>,
}

impl CalibrateTask {
    /// The study this task runs on `cfg`.
    pub fn study(&self, cfg: &ModelConfig) -> crate::calibrate::shard::CalibrateStudy {
        crate::calibrate::shard::CalibrateStudy {
            contact_nodes: self.contact_nodes.clone(),
            positions_m: self.positions_m.clone(),
            omega0: self.omega0.clone(),
            contact_damping: self.contact_damping.clone(),
            scan: self.scan,
            model: cfg.clone(),
        }
    }

    /// The part to evaluate.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] for `shard`.
    pub fn part(&self) -> Result<crate::sweep::Shard, SceneError> {
        match &self.shard {
            None => Ok(crate::sweep::Shard::WHOLE),
            Some(s) => super::diagram::parse_shard(s),
        }
    }
}

impl CalibrateTask {
    /// Check the task's values against the model.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self, cfg: &ModelConfig) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: String| SceneError::invalid(key, v, allowed);
        // An s.d.o.f. has no contact node nor force position to vary: its candidates were all the
        // same oscillator, ranked as if they differed.
        if cfg.model == crate::model::ModelKind::Sdof {
            return Err(bad(
                "model",
                "sdof".into(),
                "beam (calibrate varies a beam's contact node, force position and omega0 definition)".into(),
            ));
        }
        // Empty lists ran "0 candidates" and a numeric omega0 was dropped silently.
        if self.contact_nodes.is_empty() {
            return Err(bad(
                "contact_nodes",
                "[]".into(),
                "a non-empty list of nodes".into(),
            ));
        }
        if self.positions_m.as_ref().is_some_and(|p| p.is_empty()) {
            return Err(bad(
                "positions_m",
                "[]".into(),
                "a non-empty list of positions in m, or absent (every node and midpoint)".into(),
            ));
        }
        if self.omega0.is_empty() {
            return Err(bad(
                "omega0",
                "[]".into(),
                "a non-empty list of \"fe_fundamental\" and/or \"equivalent_sdof\"".into(),
            ));
        }
        if let Some(Omega0::RadPerS(w)) =
            self.omega0.iter().find(|w| matches!(w, Omega0::RadPerS(_)))
        {
            return Err(bad(
                "omega0",
                w.to_string(),
                "\"fe_fundamental\" and/or \"equivalent_sdof\" (the study compares the two definitions; a number in rad/s is not a candidate)".into(),
            ));
        }
        if let Some(n) = self.contact_nodes.iter().find(|n| **n > cfg.beam.elements) {
            return Err(bad(
                "contact_nodes",
                n.to_string(),
                format!("nodes in 0..={}", cfg.beam.elements),
            ));
        }
        if let Some(p) = self
            .positions_m
            .iter()
            .flatten()
            .find(|p| !(p.is_finite() && (0.0..=cfg.beam.length).contains(*p)))
        {
            return Err(bad(
                "positions_m",
                p.to_string(),
                format!("positions in [0, {}] m", cfg.beam.length),
            ));
        }
        // The grid: 100000 positions ran without end.
        let positions = self
            .positions_m
            .as_ref()
            .map_or(2 * cfg.beam.elements, Vec::len);
        let mut damping = self.contact_damping.clone();
        damping.sort_unstable();
        damping.dedup();
        let count = self
            .contact_nodes
            .len()
            .saturating_mul(positions)
            .saturating_mul(2 * damping.len());
        if count > MAX_CANDIDATES {
            return Err(bad(
                "positions_m",
                format!("{positions} positions"),
                format!(
                    "at most {MAX_CANDIDATES} candidates: contact_nodes ({}) x positions_m ({positions}) x 2 omega0 x contact_damping ({}) = {count}",
                    self.contact_nodes.len(),
                    damping.len()
                ),
            ));
        }
        if self.second_stage > MAX_SECOND_STAGE {
            return Err(bad(
                "second_stage",
                self.second_stage.to_string(),
                format!("an integer in 0..={MAX_SECOND_STAGE} (about 20 s of CPU per candidate)"),
            ));
        }
        // A part without its own file was printed and dropped: it is the input of `merge`.
        if self.part()?.n > 1 && self.out.is_none() {
            return Err(bad(
                "out",
                "absent".into(),
                "a file for the part's document when shard is a part K/N with N > 1".into(),
            ));
        }
        if self.contact_damping.is_empty() {
            return Err(bad(
                "contact_damping",
                "[]".into(),
                "a non-empty list of false and/or true".into(),
            ));
        }
        if !(self.scan.0.is_finite() && self.scan.0 > 0.0 && self.scan.1 > self.scan.0) {
            return Err(bad(
                "scan",
                format!("{:?}", self.scan),
                "0 < from < to".into(),
            ));
        }
        // The scan is in omega: each end in the integrator's range (past it the candidates
        // failed one by one and a distance was still ranked).
        for w in [self.scan.0, self.scan.1] {
            super::checks::check_omega_range("scan", w)?;
        }
        Ok(())
    }
}

/// Report of the `calibrate` task.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrateReport {
    /// Candidates evaluated.
    pub candidates: usize,
    /// Fingerprints, nearest to the paper first.
    pub ranking: Vec<Fingerprint>,
    /// The second stage of the first `second_stage` candidates of the ranking, in rank order.
    pub second: Vec<(Candidate, SecondStage)>,
    /// Wall time, s.
    pub seconds: f64,
    /// SVG text (not serialized).
    #[serde(skip)]
    pub svg: Option<String>,
    /// The calibration document (not serialized; written to `out`).
    #[serde(skip)]
    pub doc: Option<String>,
}

/// Run the study.
///
/// # Errors
/// Bad input.
pub fn run_calibrate(
    cfg: &ModelConfig,
    t: &CalibrateTask,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<CalibrateReport, crate::Error> {
    t.validate(cfg)?;
    let t0 = std::time::Instant::now();
    let part = t.part()?;
    let st = t.study(cfg);
    let fps = crate::calibrate::shard::evaluate_part(&st, part, progress);
    let doc = match &t.out {
        Some(_) => Some(
            serde_json::to_string(&crate::calibrate::shard::document(&st, part, &fps)).map_err(
                |e| SceneError::Io {
                    path: "json".into(),
                    message: e.to_string(),
                },
            )?,
        ),
        None => None,
    };
    // The stable sort of the candidate-ordered fingerprints: `study`'s ranking.
    let mut ranking: Vec<Fingerprint> = fps.into_iter().map(|(_, f)| f).collect();
    ranking.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    let n_cands = ranking.len();
    let second_n = if part == crate::sweep::Shard::WHOLE {
        t.second_stage
    } else {
        0
    };
    let second = ranking
        .iter()
        .take(second_n)
        .map(|f| f.candidate)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|c| sweep(cfg, c).map(|v| (c, second_stage(&v))))
        .collect::<Result<Vec<_>, _>>()?;
    let svg = match &t.svg {
        Some(_) => {
            Some(
                crate::plot::render_svg(&figure(&ranking)).map_err(|e| SceneError::Io {
                    path: "svg".into(),
                    message: e.to_string(),
                })?,
            )
        }
        None => None,
    };
    Ok(CalibrateReport {
        candidates: n_cands,
        ranking,
        second,
        seconds: t0.elapsed().as_secs_f64(),
        svg,
        doc,
    })
}

/// The second stage's sweep of one candidate over [5.75, 8.2] in steps of 0.005 (the paper's
/// Fig. 2b range), 800 + 200 impact-map iterates per value, twice: followed upward (so that the
/// period-one branch below the fold is the one swept, as the paper's sequence needs) and from
/// rest. Inside the chaotic range either sweep alone misses windows whose basins it does not
/// enter (measured on the default: the followed sweep alone found [6.97, 7.065], a transient
/// of 400 instead [7.32, 7.375]); a value counts as periodic if either sweep finds it periodic
/// (the followed sweep's periodicity first).
fn sweep(base: &ModelConfig, c: Candidate) -> Result<Vec<SweepValue>, crate::Error> {
    let cfg = c.model(base);
    let run = |follow: bool| -> Result<Vec<SweepValue>, crate::Error> {
        // Through serde, so that the task's other fields take their documented defaults.
        let t: DiagramTask = serde_json::from_value(serde_json::json!({
            "from": 5.75, "to": 8.2, "steps": 491, "transient": 800, "keep": 200,
            "follow": follow, "threads": 1,
        }))
        .map_err(|e| SceneError::Malformed {
            source_name: "calibrate second stage".into(),
            message: e.to_string(),
        })?;
        let d = run_diagram(&cfg, &t, &|| {})?;
        Ok(d.points
            .iter()
            .map(|p| (p.param, p.period.map(|q| (q.iterates, q.forcing_periods))))
            .collect())
    };
    let followed = run(true)?;
    let rest = run(false)?;
    Ok(followed
        .into_iter()
        .zip(rest)
        .map(|(f, r)| (f.0, f.1.or(r.1)))
        .collect())
}

fn figure(r: &[Fingerprint]) -> Figure {
    let mut series = Vec::new();
    // Undamped contact in colours 1 and 2 (as before the option existed); the damped contact's
    // series, only when such candidates were evaluated, in colours 4 and 0 (3 is the paper line).
    let damped = r.iter().any(|f| f.candidate.contact_damping);
    let variants: &[(bool, [usize; 2], &str)] = if damped {
        &[(false, [1, 2], ""), (true, [4, 0], ", contact damped")]
    } else {
        &[(false, [1, 2], "")]
    };
    for &(d, colors, suffix) in variants {
        for (w0, color, label) in [
            (
                Omega0::FeFundamental,
                colors[0],
                "omega_12, node 3, omega0 FE",
            ),
            (
                Omega0::EquivalentSdof,
                colors[1],
                "omega_12, node 3, omega0 = sqrt(k1/m)",
            ),
        ] {
            let mut pts: Vec<(f64, f64)> = r
                .iter()
                .filter(|f| {
                    f.candidate.contact_node == 3
                        && f.candidate.omega0 == w0
                        && f.candidate.contact_damping == d
                })
                .filter_map(|f| f.omega_12.map(|w| (f.candidate.force_position_m, w)))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            series.push(Series {
                points: pts,
                style: Style::Markers,
                color,
                label: format!("{label}{suffix}"),
            });
        }
    }
    series.push(Series {
        points: vec![(0.0, 6.508), (0.64, 6.508)],
        style: Style::Dashed,
        color: 3,
        label: "paper 6.508".into(),
    });
    Figure {
        x_range: None,
        y_range: None,
        log_y: false,
        title: "Calibration: omega of the 1 -> 2 impact change vs force position".into(),
        xlabel: "force position (m from the supported end)".into(),
        ylabel: "omega_12".into(),
        series,
    }
}

fn text(r: &CalibrateReport) -> String {
    let mut out = String::new();
    line!(out, "{} candidates in {:.1} s; paper: v(6.505) ~ 42, 1 -> 2 impacts at 6.508, cyclic fold at 6.5131, chaos at 6.515 (lambda > 0)", r.candidates, r.seconds);
    line!(
        out,
        "{:>4} {:>6} {:>15} {:>7} {:>8} {:>10} {:>10} {:>13} {:>8} {:>8}",
        "node",
        "x_F(m)",
        "omega0",
        "c_damp",
        "v(6.505)",
        "omega_12",
        "omega_loss",
        "kind",
        "lambda",
        "distance"
    );
    for f in &r.ranking {
        let o =
            |x: Option<f64>, d: usize| x.map(|v| format!("{v:.d$}")).unwrap_or_else(|| "-".into());
        let kind = f
            .loss_kind
            .map(|k| {
                serde_json::to_value(k)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            })
            .unwrap_or_else(|| "-".into());
        line!(
            out,
            "{:>4} {:>6.3} {:>15} {:>7} {:>8} {:>10} {:>10} {:>13} {:>8} {:>8.2}",
            f.candidate.contact_node,
            f.candidate.force_position_m,
            format!("{:.3} rad/s", f.omega0_rad_s),
            if f.candidate.contact_damping {
                "on"
            } else {
                "off"
            },
            o(f.v_6505, 2),
            o(f.omega_12, 5),
            o(f.omega_loss, 5),
            kind,
            o(f.lyapunov_6515, 3),
            f.distance
        );
    }
    if !r.second.is_empty() {
        line!(out, "second stage (follow sweep of [5.75, 8.2]; paper windows [6.68, 6.84], [7.258, 7.342], [7.65, 7.95]; period 3 at 7.3; period 7 with 8 impacts, Neimark-Sacker 7.72125):");
        for (c, s) in &r.second {
            let m = |k: crate::calibrate::windows::Mark| {
                serde_json::to_value(k)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            };
            let wins: Vec<String> = s
                .matches
                .iter()
                .map(|w| match &w.ours {
                    Some(o) => format!(
                        "[{:.3}, {:.3}] J={:.2} {}",
                        o.from,
                        o.to,
                        w.jaccard,
                        m(w.mark)
                    ),
                    None => format!("none {}", m(w.mark)),
                })
                .collect();
            line!(
        out,
                "  node {} x_F {:.3} m, {}, damping {}: windows {}; at 7.3 {:?} {}; period 7 {:?} {} (lower edge {:?})",
                c.contact_node,
                c.force_position_m,
                match c.omega0 {
                    crate::model::Omega0::FeFundamental => "omega0 FE",
                    crate::model::Omega0::EquivalentSdof => "omega0 sqrt(k1/m)",
                    crate::model::Omega0::RadPerS(_) => "omega0 given",
                },
                if c.contact_damping { "on" } else { "off" },
                wins.join(" | "),
                s.at_7_3,
                m(s.period_three),
                s.period_seven_at,
                m(s.period_seven),
                s.period_seven_lower_edge
            );
        }
    }
    out
}

impl Report for CalibrateReport {
    fn text(&self) -> String {
        text(self)
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// Run the calibration study with progress lines on a terminal's stderr (unless `quiet`) and
/// prepare its figure.
///
/// # Errors
/// As [`run_calibrate`].
pub fn prepare(cfg: &ModelConfig, task: &CalibrateTask, quiet: bool) -> Result<Run, crate::Error> {
    use std::io::IsTerminal;
    let show = !quiet && std::io::stderr().is_terminal();
    let progress = move |k: usize, n: usize| {
        crate::cancel::tick(k as u64, n as u64);
        if show {
            let _ = std::io::Write::write_fmt(
                &mut std::io::stderr(),
                format_args!("\rcalibrate: {k}/{n} candidates"),
            );
        }
    };
    let r = run_calibrate(cfg, task, &progress)?;
    if show {
        let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("\n"));
    }
    let mut out = Outputs::default();
    out.add(task.out.as_ref(), r.doc.as_ref());
    out.add(task.svg.as_ref(), r.svg.as_ref());
    Ok(Run::new(r, out))
}
