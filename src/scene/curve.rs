//! `curve`: a located fold, flip, Neimark-Sacker, symmetry-breaking, grazing or impact-count
//! change followed in a second parameter (`vibroimpact curve`, docs/scenes.md "curve").
//!
//! The start point: at `param2 = from2` the orbit at `start` is found (transient from rest or
//! `initial`, then Newton on Sigma_t), continued by pseudo-arclength on Sigma_t in omega from
//! `start` up to `start + search` and down to `start - search`; the located point of the kind
//! nearest to `start` is followed by [`crate::continuation::run_curve`].

use super::checks::check_positive;
use super::initial::{initial_state_for, InitialState};
use super::report::{line, Outputs, Report, Run};
use super::SceneError;
use crate::continuation::{
    continue_branch, run_curve, spectral_radius, Bifurcation, BifurcationKind,
    ContinuationSettings, CurveKind, CurveResult, CurveSettings, Param,
};
use crate::model::ModelConfig;
use crate::orbit::{solve, transient_guess, NewtonSettings};
use crate::plot::{Figure, Series, Style};
use crate::poincare::{PoincareMap, SectionKind};
use serde::{Deserialize, Serialize};

/// The kind of point a `curve` task follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[cfg_attr(feature = "cli", value(rename_all = "snake_case"))]
#[serde(rename_all = "snake_case")]
pub enum CurveTaskKind {
    /// Cyclic fold (`cyclic_fold` of `continue`).
    Fold,
    /// Flip (period doubling).
    Flip,
    /// Neimark-Sacker.
    NeimarkSacker,
    /// Symmetry breaking of a symmetric orbit.
    SymmetryBreaking,
    /// Grazing (or an impact-count change: the located point nearest to `start` of either).
    Grazing,
    /// Impact-count change (followed by the grazing system: the contact's extremum at the gap).
    ImpactChange,
}

impl CurveTaskKind {
    fn matches(self, k: BifurcationKind) -> bool {
        use BifurcationKind as B;
        match self {
            CurveTaskKind::Fold => k == B::CyclicFold,
            CurveTaskKind::Flip => k == B::Flip,
            CurveTaskKind::NeimarkSacker => k == B::NeimarkSacker,
            CurveTaskKind::SymmetryBreaking => k == B::SymmetryBreaking,
            CurveTaskKind::Grazing => k == B::Grazing || k == B::ImpactCountChange,
            CurveTaskKind::ImpactChange => k == B::ImpactCountChange,
        }
    }
    fn system(self) -> CurveKind {
        match self {
            CurveTaskKind::Fold => CurveKind::Fold,
            CurveTaskKind::Flip => CurveKind::Flip,
            CurveTaskKind::NeimarkSacker => CurveKind::NeimarkSacker,
            CurveTaskKind::SymmetryBreaking => CurveKind::SymmetryBreaking,
            CurveTaskKind::Grazing | CurveTaskKind::ImpactChange => CurveKind::Grazing,
        }
    }
}

fn default_search() -> f64 {
    0.25
}
fn default_transient() -> usize {
    3000
}
fn default_site() -> u8 {
    1
}
fn default_steps() -> usize {
    50
}

/// `curve`: a located point followed in a second parameter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct CurveTask {
    /// The kind of point followed.
    #[serde(rename = "curve")]
    #[cfg_attr(feature = "cli", arg(long = "kind", value_enum, value_name = "KIND"))]
    pub curve_kind: CurveTaskKind,
    /// The first parameter, solved for (omega only).
    #[cfg_attr(feature = "cli", arg(long, default_value = "omega"))]
    pub param: String,
    /// The second parameter: a numeric model key (sdof.beta, contact.gap1, ...).
    #[cfg_attr(feature = "cli", arg(long))]
    pub param2: String,
    /// Start value of param2 (the model is set to it).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub from2: f64,
    /// End value of param2 (!= from2).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub to2: f64,
    /// Forcing frequency the point is searched from: continued in omega up and down by
    /// --search, the located point of the kind nearest to it is followed.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub start: f64,
    /// Half-width in omega of the search around --start.
    #[serde(default = "default_search")]
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = default_search(), allow_negative_numbers = true)
    )]
    pub search: f64,
    /// Arclength step of the search (default search / 50).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub search_step: Option<f64>,
    /// Number of steps in param2 (ignored with --step).
    #[serde(default = "default_steps")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_steps()))]
    pub steps: usize,
    /// Step in param2 (default |to2 - from2| / steps).
    #[serde(default)]
    #[cfg_attr(
        feature = "cli",
        arg(long = "step", value_name = "STEP", allow_negative_numbers = true)
    )]
    pub step2: Option<f64>,
    /// Contact site of a grazing point (1 or 2).
    #[serde(default = "default_site")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_site()))]
    pub site: u8,
    /// The face of a grazing point, `K+` or `K-` (overrides --site).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub face: Option<String>,
    /// Map iterates (periods) of the transient that gives the first guess, 0..=1e7.
    #[serde(default = "default_transient")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_transient()))]
    pub transient: usize,
    /// Start state of the transient (default: from rest; the command line reads it from the
    /// `--initial` file).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
    /// Write the curve figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Search from entry N of the census at --start on Sigma_t (`orbit --search --section
    /// time` lists it) instead of the transient's end; without it, a census is run only when
    /// Newton does not converge from the transient's end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub orbit: Option<usize>,
    /// Window starts of that census, 1..=4096.
    #[serde(default = "super::census::default_starts")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = super::census::default_starts()))]
    pub starts: usize,
}

impl CurveTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field, [`SceneError::UnknownKey`] for `param2`.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: &str| SceneError::invalid(key, v, allowed);
        if self.param != "omega" {
            return Err(bad("param", self.param.clone(), "omega"));
        }
        super::checks::check_transient(self.transient)?;
        let key: crate::model::ModelKey = self.param2.parse()?;
        if key.get_f64(&ModelConfig::default()).is_none() {
            return Err(bad(
                "param2",
                self.param2.clone(),
                "a numeric model key (sdof.beta, contact.gap1, ...)",
            ));
        }
        if !self.from2.is_finite() {
            return Err(bad("from2", self.from2.to_string(), "a finite number"));
        }
        if !self.to2.is_finite() || self.to2 == self.from2 {
            return Err(bad("to2", self.to2.to_string(), "a finite number != from2"));
        }
        check_positive("start", self.start)?;
        super::checks::check_omega_range("start", self.start)?;
        check_positive("search", self.search)?;
        if self.search >= self.start {
            return Err(bad(
                "search",
                self.search.to_string(),
                "a number > 0 and < start",
            ));
        }
        if let Some(h) = self.search_step {
            check_positive("search_step", h)?;
            if self.search / h > 1e5 {
                return Err(bad("search_step", h.to_string(), "at least search / 1e5"));
            }
        }
        if !(1..=1000).contains(&self.steps) {
            return Err(bad(
                "steps",
                self.steps.to_string(),
                "an integer in 1..=1000",
            ));
        }
        if let Some(h) = self.step2 {
            check_positive("step2", h)?;
            if (self.to2 - self.from2).abs() / h > 1000.0 {
                return Err(bad("step2", h.to_string(), "at least |to2 - from2| / 1000"));
            }
        }
        if self.site != 1 && self.site != 2 {
            return Err(bad("site", self.site.to_string(), "1 or 2"));
        }
        super::census::check_census_of(self.orbit, self.starts, self.transient)
    }
}

/// Report of the `curve` task.
#[derive(Debug, Clone, Serialize)]
pub struct CurveReport {
    /// The kind asked for.
    pub kind: CurveTaskKind,
    /// The curve (its `system` is the system solved: `grazing` for `impact_change`).
    #[serde(flatten)]
    pub curve: CurveResult,
    /// The located point the curve starts from (parameter, kind) at `param2 = from2`.
    pub located: Bifurcation,
    /// The census entry the search started on, when not from the transient (absent
    /// otherwise).
    #[serde(rename = "census_start", skip_serializing_if = "Option::is_none")]
    pub start_orbit: Option<super::census::CensusStart>,
    /// SVG text (written by the caller).
    #[serde(skip)]
    pub svg: Option<String>,
}

/// The numerical failure "no point of this kind near start".
fn not_found(t: &CurveTask, why: String) -> crate::Error {
    crate::continuation::ContinuationError::NotFound {
        what: format!(
            "{} point within start {} +- {} in omega",
            serde_json::to_value(t.curve_kind)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
            t.start,
            t.search
        ),
        cause: why,
    }
    .into()
}

/// The curve of a grazing (or impact-count change) of the non-impacting orbit, when the
/// steady state at `start` touches no face: located and followed in closed form
/// ([`crate::continuation::graze_linear`]); `None` otherwise (the orbit at `start` impacts, or
/// a census entry was asked for).
fn linear_grazing(
    c0: &ModelConfig,
    t: &CurveTask,
    cs: &CurveSettings,
) -> Result<Option<CurveReport>, crate::Error> {
    use crate::continuation::graze_linear;
    if !matches!(
        t.curve_kind,
        CurveTaskKind::Grazing | CurveTaskKind::ImpactChange
    ) || t.orbit.is_some()
    {
        return Ok(None);
    }
    let Some(w) = graze_linear::locate(c0, t.start, t.search, cs)? else {
        return Ok(None);
    };
    let curve = graze_linear::grazing_curve(c0, w, cs)?;
    let Some(first) = curve.points.first() else {
        return Err(not_found(
            t,
            format!(
                "the steady state grazes at omega = {w}, but the map does not confirm the orbit there"
            ),
        ));
    };
    let sys = c0.build()?;
    let located = Bifurcation {
        kind: BifurcationKind::ImpactCountChange,
        param: w,
        resolved: true,
        multipliers: first.multipliers.clone(),
        angle: None,
        impacts: Some((0, 1)),
        face: (!sys.paper_form()).then_some(cs.face),
        segment: 0,
        from_asymmetric: false,
        point: None,
    };
    let svg = curve_svg(t, &curve)?;
    Ok(Some(CurveReport {
        kind: t.curve_kind,
        curve,
        located,
        start_orbit: None,
        svg,
    }))
}

/// Run the `curve` task.
///
/// # Errors
/// Bad input, no point of the kind near `start`, or a failed figure.
pub fn run_curve_task(cfg: &ModelConfig, t: &CurveTask) -> Result<CurveReport, crate::Error> {
    t.validate()?;
    let param2 = Param::parse(&t.param2)?;
    super::checks::check_swept_read(cfg, "param2", &param2)?;
    crate::continuation::with_param(cfg, t.start, &param2, t.to2).map_err(|e| {
        let allowed = format!("a value of `{}` the model accepts ({e})", t.param2);
        SceneError::invalid("to2", crate::model::validate::show(t.to2), allowed)
    })?;
    let (c0, _) = crate::continuation::with_param(cfg, t.start, &param2, t.from2)?;
    let sys = c0.build()?;
    if matches!(t.curve_kind, CurveTaskKind::SymmetryBreaking) && !sys.is_mirror_symmetric() {
        return Err(SceneError::invalid(
            "kind",
            "symmetry_breaking",
            "a kind other than symmetry_breaking: the model is not mirror symmetric (a site's two faces differ), so it has no symmetric orbit to break",
        )
        .into());
    }
    let face = match super::checks::face_of(&sys, t.face.as_deref())? {
        Some(f) => f,
        None if t.site == 2 => crate::model::FaceId::PAPER_SITE2,
        None => crate::model::FaceId::PAPER_SITE1,
    };
    let span = (t.to2 - t.from2).abs();
    let cs = CurveSettings {
        kind: t.curve_kind.system(),
        param: Param::Omega,
        param2,
        from2: t.from2,
        to2: t.to2,
        step2: t.step2.unwrap_or(span / t.steps as f64),
        section: SectionKind::Stroboscopic,
        face,
        ..CurveSettings::default()
    };
    if let Some(r) = linear_grazing(&c0, t, &cs)? {
        return Ok(r);
    }
    let mut map = PoincareMap::new(&sys, t.start, SectionKind::Stroboscopic)?;
    let rest = initial_state_for(&c0, &sys, t.start, t.initial.as_ref())?;
    let census = super::census::settings(1, t.starts, t.transient);
    let guess = transient_guess(&mut map, &rest, t.transient)?;
    let (guess, mut census_start) =
        super::census::chosen_start(&mut map, &rest, guess, t.orbit, &census)?;
    // The symmetry breaking is a bifurcation of a symmetric orbit: an asymmetric orbit from
    // the transient is no start for it, a symmetric census orbit is.
    let symmetric_kind = t.curve_kind == CurveTaskKind::SymmetryBreaking;
    let solved = solve(&mut map, &guess, 1, &NewtonSettings::default()).and_then(|(o, i)| {
        if symmetric_kind && !o.symmetric && census_start.is_none() {
            Err(crate::orbit::OrbitError::NoAsymmetric {
                reason: "the orbit from the transient is asymmetric".into(),
            })
        } else {
            Ok((o, i))
        }
    });
    let o = match solved {
        Ok((o, _)) => o,
        Err(e) if census_start.is_none() => {
            match super::census::fallback_where(&mut map, &rest, 1, &census, |o| {
                !symmetric_kind || o.symmetric
            })? {
                Ok((st, cs)) => {
                    census_start = Some(cs);
                    solve(&mut map, &st, 1, &NewtonSettings::default())?.0
                }
                Err(found) => {
                    return Err(not_found(
                        t,
                        format!("no period-one orbit at start: {e}; {found}"),
                    ))
                }
            }
        }
        Err(e) => return Err(not_found(t, format!("no period-one orbit at start: {e}"))),
    };
    let h = t.search_step.unwrap_or(t.search / 50.0);
    let mut found: Vec<Bifurcation> = Vec::new();
    let mut last_err = None;
    for to in [t.start + t.search, t.start - t.search] {
        let mut s =
            ContinuationSettings::new(Param::Omega, t.start, to, h, SectionKind::Stroboscopic);
        s.arclength = true;
        match continue_branch(&c0, t.start, &o.start, &s) {
            Ok(b) => found.extend(
                b.bifurcations
                    .into_iter()
                    .filter(|x| t.curve_kind.matches(x.kind) && x.point.is_some()),
            ),
            Err(e) => last_err = Some(e.to_string()),
        }
    }
    let Some(at) = found.into_iter().min_by(|a, b| {
        (a.param - t.start)
            .abs()
            .total_cmp(&(b.param - t.start).abs())
    }) else {
        return Err(not_found(
            t,
            last_err.unwrap_or_else(|| "none located on the branch through start".into()),
        ));
    };
    let pt = at
        .point
        .as_ref()
        .ok_or_else(|| not_found(t, "no orbit at the point".into()))?;
    let curve = run_curve(&c0, t.start, pt, &cs)
        .map_err(|e| not_found(t, format!("the curve cannot start there: {e}")))?;
    let svg = curve_svg(t, &curve)?;
    let mut located = at;
    located.point = None;
    Ok(CurveReport {
        kind: t.curve_kind,
        curve,
        located,
        start_orbit: census_start,
        svg,
    })
}

/// The curve's SVG when the task asks for one.
fn curve_svg(t: &CurveTask, curve: &CurveResult) -> Result<Option<String>, crate::Error> {
    let Some(_) = &t.svg else {
        return Ok(None);
    };
    let svg = crate::plot::render_svg(&curve_figure(curve)).map_err(|e| SceneError::Io {
        path: "svg".into(),
        message: e.to_string(),
    })?;
    Ok(Some(svg))
}

/// The curve figure: `param2` against `param`, solid, the points marked.
pub fn curve_figure(c: &CurveResult) -> Figure {
    let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.param, p.param2)).collect();
    let name = serde_json::to_value(c.kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    Figure::new(
        format!("{name} curve in ({}, {})", c.param, c.param2),
        c.param.clone(),
        c.param2.clone(),
        vec![
            Series {
                points: pts.clone(),
                style: Style::Solid,
                color: 0,
                label: name,
            },
            Series {
                points: pts,
                style: Style::Markers,
                color: 1,
                label: String::new(),
            },
        ],
    )
}

struct CurveRun(CurveReport);

impl Report for CurveRun {
    fn text(&self) -> String {
        let r = &self.0;
        let c = &r.curve;
        let mut out = String::new();
        if let Some(cs) = &r.start_orbit {
            line!(out, "{}", cs.text());
        }
        line!(
            out,
            "located at {} = {}: {} = {:.10}",
            c.param2,
            c.points.first().map_or(f64::NAN, |p| p.param2),
            c.param,
            r.located.param
        );
        line!(out, "{} points", c.points.len());
        for p in &c.points {
            line!(
                out,
                "  {} {:.10}  {} {:.10}  largest |multiplier| {:.6}  stable {:?}",
                c.param2,
                p.param2,
                c.param,
                p.param,
                spectral_radius(&p.multipliers),
                p.stable_side
            );
        }
        for e in &c.events {
            line!(
                out,
                "{} test changes sign between {} = {} and {}",
                e.test,
                c.param2,
                e.param2_before,
                e.param2_after
            );
        }
        if let Some(s) = &c.stopped {
            line!(out, "curve ended: {s:?}");
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(&self.0)
    }
}

/// Run the `curve` task and prepare its figure.
///
/// # Errors
/// As [`run_curve_task`].
pub fn prepare(cfg: &ModelConfig, t: &CurveTask) -> Result<Run, crate::Error> {
    let r = run_curve_task(cfg, t)?;
    let mut out = Outputs::default();
    out.add(t.svg.as_ref(), r.svg.as_ref());
    Ok(Run::new(CurveRun(r), out))
}
