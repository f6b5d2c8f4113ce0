//! The `calibrate` task: evaluate the paper's bifurcation fingerprint over candidate beam
//! configurations (`crate::calibrate`) and rank them by their distance to the paper.

use super::SceneError;
use crate::calibrate::windows::{second_stage, SecondStage, SweepValue};
use crate::calibrate::{candidates, study, Candidate, Fingerprint, Omega0};
use crate::model::ModelConfig;
use crate::plot::{Figure, Series, Style};
use super::figures::{run_diagram, DiagramTask};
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
    /// the paper's Fig. 2b, followed and from rest, about 20 s per candidate); default 6, 0 skips it.
    #[serde(default = "default_second_stage")]
    pub second_stage: usize,
    /// Write the figure (omega of the 1 -> 2 change and of the loss against force position).
    #[serde(default)]
    pub svg: Option<String>,
}

impl CalibrateTask {
    /// Check the task's values against the model.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self, cfg: &ModelConfig) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: String| SceneError::invalid(key, v, allowed);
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
    let cands: Vec<Candidate> = candidates(
        cfg,
        &t.contact_nodes,
        t.positions_m.as_deref(),
        &t.contact_damping,
    )
    .into_iter()
    .filter(|c| t.omega0.contains(&c.omega0))
    .collect();
    let ranking = study(cfg, &cands, t.scan, progress);
    let second = ranking
        .iter()
        .take(t.second_stage)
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
                    message: e,
                })?,
            )
        }
        None => None,
    };
    Ok(CalibrateReport {
        candidates: cands.len(),
        ranking,
        second,
        seconds: t0.elapsed().as_secs_f64(),
        svg,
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
