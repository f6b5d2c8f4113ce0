//! `continue` on a multi-site model (issue 14): the start orbit at `from` found as `orbit` finds
//! it ([`super::supported_orbit::run_orbit_multi`]), continued by the natural-parameter engine
//! of [`crate::continuation::multi`] in omega or in a face's gap, with its multipliers, the
//! impacts (and, with `work_rate`, the work-rate, eq. 9) of every face at every point and the
//! bifurcations bracketed between two points.
//!
//! `param`: `omega`, `contacts.K.gap_pos` / `contacts.K.gap_neg` (the face's gap, units of X0),
//! or `contact.gap1` / `contact.gap2` (site 0's faces). `section`: `time` (Sigma_t) or `impact`
//! (site 0's positive face, or its negative one when it has none, as `orbit` without `face`).
//! Keys of [`ContinueTask`] the natural-parameter engine does not do are refused with exit 2
//! naming the key: `arclength`, `switch`, `asymmetric`, `svg`. `locate` (default true) cannot
//! locate here: the bifurcations are always the brackets of the engine, and the report says so
//! (`located: false`). Reached through [`super::supported::run_supported`].

use super::checks::{check_k, check_positive, check_transient};
use super::continuation::ContinueTask;
use super::report::{line, Outputs, Report, Run};
use super::supported::{face_name, start};
use super::SceneError;
use crate::continuation::multi::{
    at_param, continue_orbit, MultiBifurcation, MultiContinuation, MultiParam,
};
use crate::model::supports::{Side, Supported};
use crate::model::ModelConfig;
use crate::orbit::multi::solve_on;
use crate::orbit::NewtonSettings;
use crate::poincare::multi::{MultiMap, MultiSection};
use crate::poincare::SectionKind;
use serde::Serialize;

/// One face at one branch point.
#[derive(Debug, Clone, Serialize)]
pub struct PointFace {
    /// `site K +` / `site K -`.
    pub face: String,
    /// Impacts per orbit period.
    pub impacts: usize,
    /// Their velocities (time order).
    pub velocities: Vec<f64>,
    /// Work-rate `<w>_f` (eq. 9), with `work_rate` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work_rate: Option<f64>,
}

/// One point of the branch.
#[derive(Debug, Clone, Serialize)]
pub struct MultiPointReport {
    /// Parameter value.
    pub param: f64,
    /// Every multiplier inside the unit circle.
    pub stable: bool,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// Floquet multipliers `[re, im]`, by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Every face of the model.
    pub faces: Vec<PointFace>,
}

/// Report of `continue` on a multi-site model (`vibroimpact continue --json`).
#[derive(Debug, Clone, Serialize)]
pub struct MultiContinueReport {
    /// The parameter key as given.
    pub param: String,
    /// The forcing frequency (the start's, for param omega).
    pub omega: f64,
    /// `time` or `impact:K+` / `impact:K-`.
    pub section: String,
    /// Map iterates `k` of the orbit.
    pub k: usize,
    /// Forcing periods it spans.
    pub periods: u64,
    /// Always false: the bifurcations are bracketed between two points, not located.
    pub located: bool,
    /// The points, the start first.
    pub points: Vec<MultiPointReport>,
    /// The bracketed bifurcations.
    pub bifurcations: Vec<MultiBifurcation>,
    /// Why the branch ended before `to`.
    pub stopped: Option<String>,
    /// CSV text (not serialized).
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Parse `param` against `sup` (module docs).
fn parse_param(raw: &str, sup: &Supported) -> Result<MultiParam, SceneError> {
    let allowed = "omega, contacts.K.gap_pos, contacts.K.gap_neg (a face of the model), contact.gap1, contact.gap2";
    let (site, side) = match raw {
        "omega" => return Ok(MultiParam::Omega),
        "contact.gap1" => (0, Side::Pos),
        "contact.gap2" => (0, Side::Neg),
        _ => {
            let parts: Vec<&str> = raw.split('.').collect();
            match parts.as_slice() {
                ["contacts", k, f] => {
                    let k: usize = k
                        .parse()
                        .map_err(|_| SceneError::invalid("param", raw, allowed))?;
                    let side = match *f {
                        "gap_pos" => Side::Pos,
                        "gap_neg" => Side::Neg,
                        _ => return Err(SceneError::invalid("param", raw, allowed)),
                    };
                    (k, side)
                }
                _ => return Err(SceneError::invalid("param", raw, allowed)),
            }
        }
    };
    match sup.sites.get(site) {
        Some(s) if s.face(side).is_some() => Ok(MultiParam::Gap {
            site,
            side: Some(side),
        }),
        _ => Err(SceneError::invalid("param", raw, allowed)),
    }
}

/// Check the values of `t` and refuse the keys this path does not do (module docs).
fn check(t: &ContinueTask) -> Result<(), SceneError> {
    let bad = |key: &str, v: String, allowed: &str| SceneError::invalid(key, v, allowed);
    check_transient(t.transient)?;
    let why = "not with the natural-parameter continuation of a multi-site model (docs/supports.md, \"continue on several supports\")";
    if t.arclength {
        return Err(SceneError::invalid(
            "arclength",
            true,
            format!("false: {why}"),
        ));
    }
    if t.switch != 0 {
        return Err(SceneError::invalid("switch", t.switch, format!("0: {why}")));
    }
    if t.asymmetric {
        return Err(SceneError::invalid(
            "asymmetric",
            true,
            format!("false: {why}"),
        ));
    }
    if let Some(s) = &t.svg {
        return Err(SceneError::invalid("svg", s, format!("none: {why}")));
    }
    if !t.from.is_finite() {
        return Err(bad("from", t.from.to_string(), "a finite number"));
    }
    if !t.to.is_finite() || t.to == t.from {
        return Err(bad("to", t.to.to_string(), "a finite number != from"));
    }
    if let Some(h) = t.step {
        if !(h.is_finite() && h > 0.0) {
            return Err(bad("step", h.to_string(), "a finite number > 0"));
        }
        if (t.to - t.from).abs() / h > 1e6 {
            return Err(bad("step", h.to_string(), "at least |to - from| / 1e6"));
        }
    }
    if t.param == "omega" {
        check_positive("from", t.from)?;
        check_positive("to", t.to)?;
    } else {
        match t.omega {
            Some(w) => check_positive("omega", w)?,
            None => {
                return Err(bad(
                    "omega",
                    "missing".into(),
                    &format!("a forcing frequency > 0 (needed when param = {})", t.param),
                ))
            }
        }
    }
    check_k(t.period)
}

/// Run `continue` on `sup` (assembled from `cfg` and the supports keys).
///
/// # Errors
/// Bad input (the refused keys, `param`, the values); no orbit at `from`; a work-rate.
pub fn run_continue_multi(
    cfg: &ModelConfig,
    sup: &Supported,
    t: &ContinueTask,
) -> Result<MultiContinueReport, crate::Error> {
    check(t)?;
    let param = parse_param(&t.param, sup)?;
    let omega = t.omega.unwrap_or(t.from);
    let (m0, w0) = at_param(sup, omega, param, t.from).map_err(|e| {
        SceneError::invalid("from", t.from, format!("a value of `{}` ({e})", t.param))
    })?;
    let s0 = &m0.sites[0];
    let section = match t.section {
        SectionKind::Stroboscopic => MultiSection::Stroboscopic,
        SectionKind::Impact => MultiSection::Impact {
            site: 0,
            side: if s0.pos.is_some() {
                Side::Pos
            } else {
                Side::Neg
            },
        },
    };
    let mut map = MultiMap::new(&m0, w0, section)?;
    let mut g = start(cfg, &m0, w0, t.initial.as_ref())?;
    map.to_section(&mut g)?;
    map.iterate(&mut g, t.transient, false, |_| {})?;
    let (o, _) = solve_on(&mut map, &g, t.period, &NewtonSettings::default()).map_err(|e| {
        SceneError::invalid(
            "from",
            t.from,
            format!("a parameter value with a periodic orbit ({e})"),
        )
    })?;
    let settings =
        MultiContinuation::new(param, t.to, t.step.unwrap_or((t.to - t.from).abs() / 100.0));
    let branch = continue_orbit(&m0, &o, &settings);
    let mut points = Vec::with_capacity(branch.points.len());
    for p in &branch.points {
        let (m, _) = at_param(&m0, w0, param, p.param)?;
        let rates = if t.work_rate {
            Some(crate::wear::multi::orbit_work_rates(&m, &p.orbit)?)
        } else {
            None
        };
        let mut faces = Vec::new();
        for (k, site) in m.sites.iter().enumerate() {
            for side in [Side::Pos, Side::Neg] {
                if site.face(side).is_some() {
                    let v = p.orbit.impact_velocities(k, side);
                    faces.push(PointFace {
                        face: face_name(k, side),
                        impacts: v.len(),
                        velocities: v,
                        work_rate: rates.as_ref().map(|r| r[k][side.offset()]),
                    });
                }
            }
        }
        points.push(MultiPointReport {
            param: p.param,
            stable: p.orbit.stable(),
            spectral_radius: p.orbit.spectral_radius(),
            multipliers: p.orbit.multipliers.iter().map(|m| [m.re, m.im]).collect(),
            faces,
        });
    }
    let csv = t.csv.as_ref().map(|_| {
        let mut s = String::new();
        let names: Vec<String> = points
            .first()
            .map(|p| p.faces.iter().map(|f| f.face.clone()).collect())
            .unwrap_or_default();
        let mut head = vec![t.param.clone(), "stable".into(), "spectral_radius".into()];
        head.extend(names.iter().map(|n| format!("impacts {n}")));
        if t.work_rate {
            head.extend(names.iter().map(|n| format!("w {n}")));
        }
        s.push_str(&head.join(","));
        s.push('\n');
        for p in &points {
            let mut row = vec![
                format!("{:.12}", p.param),
                p.stable.to_string(),
                format!("{:.8}", p.spectral_radius),
            ];
            row.extend(p.faces.iter().map(|f| f.impacts.to_string()));
            if t.work_rate {
                row.extend(
                    p.faces
                        .iter()
                        .map(|f| format!("{:.10e}", f.work_rate.unwrap_or(f64::NAN))),
                );
            }
            s.push_str(&row.join(","));
            s.push('\n');
        }
        s
    });
    Ok(MultiContinueReport {
        param: t.param.clone(),
        omega: w0,
        section: section.label(),
        k: o.k,
        periods: o.periods,
        located: false,
        points,
        bifurcations: branch.bifurcations,
        stopped: branch.stopped,
        csv,
    })
}

impl Report for MultiContinueReport {
    fn text(&self) -> String {
        let mut out = String::new();
        line!(
            out,
            "branch in {} on {} ({} map iterate(s), {} forcing period(s)){}: {} points",
            self.param,
            self.section,
            self.k,
            self.periods,
            if self.param == "omega" {
                String::new()
            } else {
                format!(" at omega = {}", self.omega)
            },
            self.points.len()
        );
        let names: Vec<String> = self
            .points
            .first()
            .map(|p| {
                p.faces
                    .iter()
                    .map(|f| f.face.replace("site ", "").replace(" ", ""))
                    .collect()
            })
            .unwrap_or_default();
        let wr = self
            .points
            .first()
            .is_some_and(|p| p.faces.iter().any(|f| f.work_rate.is_some()));
        let mut head = format!("{:>12} {:>8} {:>10}", self.param, "stable", "|mu|max");
        for n in &names {
            head.push_str(&format!(" {:>6}", format!("n {n}")));
        }
        if wr {
            for n in &names {
                head.push_str(&format!(" {:>12}", format!("<w> {n}")));
            }
        }
        line!(out, "{head}");
        for p in &self.points {
            let mut row = format!(
                "{:>12.6} {:>8} {:>10.6}",
                p.param, p.stable, p.spectral_radius
            );
            for f in &p.faces {
                row.push_str(&format!(" {:>6}", f.impacts));
            }
            if wr {
                for f in &p.faces {
                    row.push_str(&format!(" {:>12.5e}", f.work_rate.unwrap_or(f64::NAN)));
                }
            }
            line!(out, "{row}");
        }
        for b in &self.bifurcations {
            let kind = serde_json::to_value(b.kind)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default();
            line!(
                out,
                "bifurcation {kind} between {} = {} and {} (bracketed, not located)",
                self.param,
                b.from,
                b.to
            );
        }
        if let Some(s) = &self.stopped {
            line!(out, "stopped: {s}");
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// `continue` on a multi-site model: the report and the CSV file (`csv`).
///
/// # Errors
/// As [`run_continue_multi`].
pub fn prepare_continue_multi(
    cfg: &ModelConfig,
    sup: &Supported,
    t: &ContinueTask,
) -> Result<Run, crate::Error> {
    let r = run_continue_multi(cfg, sup, t)?;
    let mut out = Outputs::default();
    out.add(t.csv.as_ref(), r.csv.as_ref());
    Ok(Run::new(r, out))
}
