//! `continue`: a branch of periodic orbits continued in a parameter (sequential or
//! pseudo-arclength), with its bifurcations, work-rates, CSV and figure (`vibroimpact continue`).
//! Any model, any numeric model key (a face's gap `contacts.K.gap_pos`, a load's amplitude, ...),
//! on Sigma_t or the impact section of any face.

use super::checks::{check_k, check_omega_range, check_positive as check_omega};
use super::initial::{initial_state_for, InitialState};
use super::report::{line, Outputs, Report, Run};
use super::SceneError;
use crate::continuation::{
    continue_branch, run_tree, Branch, BranchTree, ContinuationSettings, Param,
};
use crate::model::ModelConfig;
use crate::orbit::{solve, transient_guess, NewtonSettings};
use crate::plot::{Figure, Series, Style};
use crate::poincare::{PoincareMap, Section, SectionKind};
use serde::{Deserialize, Serialize};

fn default_k() -> usize {
    1
}
fn default_transient() -> usize {
    300
}
fn default_true() -> bool {
    true
}

/// `continue`: a branch of periodic orbits in a parameter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(deny_unknown_fields)]
pub struct ContinueTask {
    /// omega, or a numeric model key (contact.gap1, sdof.beta, ...).
    #[cfg_attr(feature = "cli", arg(long, default_value = "omega"))]
    pub param: String,
    /// Start value of the parameter.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub from: f64,
    /// End value.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub to: f64,
    /// Parameter step (sequential) or initial arclength step (default |to - from| / 100).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub step: Option<f64>,
    /// Forcing frequency when --param is not omega.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub omega: Option<f64>,
    /// Section: impact or time.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value_t))]
    pub section: SectionKind,
    /// Impact section on this face, `K+` or `K-` (site K of `contacts.K`, from 0; default: site
    /// 0's positive face, the paper's Sigma).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub face: Option<String>,
    /// Map iterates k of the fixed point.
    #[serde(default = "default_k")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_k()))]
    pub period: usize,
    /// Pseudo-arclength continuation (passes folds, traces unstable parts) instead of
    /// sequential.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub arclength: bool,
    /// Map iterates of the transient that gives the first guess, 0..=1e7.
    #[serde(default = "default_transient")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = default_transient()))]
    pub transient: usize,
    /// Start state of the transient (default: from rest; the command line reads it from the
    /// `--initial` file).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub initial: Option<InitialState>,
    /// Locate bifurcations to 1e-9 (default true; the command line's `--no-locate` clears it).
    #[serde(default = "default_true")]
    #[cfg_attr(
        feature = "cli",
        arg(
            long = "no-locate",
            action = clap::ArgAction::SetFalse,
            help = "Do not locate bifurcations"
        )
    )]
    pub locate: bool,
    /// Write the branch figure (SVG).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub svg: Option<String>,
    /// Write the branch points (CSV: param, stable, impacts, v...).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub csv: Option<String>,
    /// Add the work-rates (eq. 9) of each point, per face (`<w>_1`, `<w>_2` for the paper's rod;
    /// Fig. 12).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub work_rate: bool,
    /// Start on the asymmetric branch (branch switching at the symmetric orbit found at --from).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub asymmetric: bool,
    /// Branch-switching depth 0..8: follow what is born at each located symmetry breaking,
    /// flip or fold, recursively; the report gets the tree of branches (docs/continuation.md,
    /// "Branch switching").
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, default_value_t))]
    pub switch: usize,
    /// Start on entry N of the census at --from (`orbit --search` with the same section and
    /// period lists it) instead of the transient's end; without it, a census is run only when
    /// Newton does not converge from the transient's end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N"))]
    pub orbit: Option<usize>,
    /// Window starts of that census, 1..=4096.
    #[serde(default = "super::census::default_starts")]
    #[cfg_attr(feature = "cli", arg(long, default_value_t = super::census::default_starts()))]
    pub starts: usize,
}

impl ContinueTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad = |key: &str, v: String, allowed: &str| SceneError::invalid(key, v, allowed);
        super::checks::check_transient(self.transient)?;
        if !self.from.is_finite() {
            return Err(bad("from", self.from.to_string(), "a finite number"));
        }
        if !self.to.is_finite() || self.to == self.from {
            return Err(bad("to", self.to.to_string(), "a finite number != from"));
        }
        if let Some(h) = self.step {
            if !(h.is_finite() && h > 0.0) {
                return Err(bad("step", h.to_string(), "a finite number > 0"));
            }
            if (self.to - self.from).abs() / h > 1e6 {
                return Err(bad("step", h.to_string(), "at least |to - from| / 1e6"));
            }
        }
        if let (true, Some(w)) = (self.param == "omega", self.omega) {
            return Err(bad(
                "omega",
                w.to_string(),
                "absent when param = omega (the continued forcing frequency starts at from)",
            ));
        }
        if self.switch > 0 && !self.locate {
            return Err(bad(
                "switch",
                self.switch.to_string(),
                "0 with --no-locate (locate = false): branches are switched at located bifurcations",
            ));
        }
        if self.switch > 0 && self.csv.is_some() {
            return Err(bad(
                "csv",
                "given".into(),
                "absent when switch > 0: the CSV holds one branch, the tree of branches is in the --json report",
            ));
        }
        if self.param == "omega" {
            for (k, v) in [("from", self.from), ("to", self.to)] {
                check_omega(k, v)?;
                check_omega_range(k, v)?;
            }
        } else {
            match self.omega {
                Some(w) => {
                    check_omega("omega", w)?;
                    check_omega_range("omega", w)?;
                }
                None => {
                    return Err(bad(
                        "omega",
                        "missing".into(),
                        &format!(
                            "a forcing frequency > 0 (needed when param = {})",
                            self.param
                        ),
                    ))
                }
            }
            // A model key (the indexed `contacts.K.*`, `loads.K.*` included).
            Param::parse(&self.param)?;
        }
        if self.switch > 8 {
            return Err(bad("switch", self.switch.to_string(), "0 .. 8"));
        }
        super::census::check_census_of(self.orbit, self.starts, self.transient)?;
        check_k(self.period)
    }
}

/// Report of the `continue` task.
#[derive(Debug, Clone, Serialize)]
pub struct ContinueReport {
    /// The branch with its points and bifurcations.
    #[serde(flatten)]
    pub branch: Branch,
    /// The section.
    pub section: SectionKind,
    /// Work-rates of each point per face (`[<w>_1, <w>_2]` for the paper's rod), when asked
    /// (`--work-rate`).
    pub work_rates: Option<Vec<Vec<f64>>>,
    /// The tree of branches when `switch > 0` (absent otherwise); its branch 0 is the branch
    /// above.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tree: Option<BranchTree>,
    /// SVG text of the figure (written by the caller, not serialized).
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text of the points (written by the caller, not serialized).
    #[serde(skip)]
    pub csv: Option<String>,
    /// The census entry the branch started on, when not from the transient (absent
    /// otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub census_start: Option<super::census::CensusStart>,
}

/// Run the `continue` task.
///
/// # Errors
/// Bad input, no orbit at the start, or a failed figure.
pub fn run_continue(cfg: &ModelConfig, t: &ContinueTask) -> Result<ContinueReport, crate::Error> {
    t.validate()?;
    let param = Param::parse(&t.param)?;
    super::checks::check_swept_read(cfg, "param", &param)?;
    let omega = t.omega.unwrap_or(t.from);
    // Both ends in the key's range (the start alone was checked, a branch past the end failed).
    crate::continuation::with_param(cfg, omega, &param, t.to).map_err(|e| {
        let allowed = format!("a value of `{}` the model accepts ({e})", t.param);
        SceneError::invalid("to", crate::model::validate::show(t.to), allowed)
    })?;
    let (c0, w0) = crate::continuation::with_param(cfg, omega, &param, t.from)?;
    let sys = c0.build()?;
    let face = super::checks::face_of(&sys, t.face.as_deref())?;
    if t.asymmetric {
        super::checks::require_mirror(&sys, "asymmetric")?;
    }
    let section = Section::of(t.section, face, &sys)?;
    let mut map = PoincareMap::on(&sys, w0, section)?;
    let start = initial_state_for(&c0, &sys, w0, t.initial.as_ref())?;
    let census = super::census::settings(t.period, t.starts, t.transient);
    let guess = transient_guess(&mut map, &start, t.transient)?;
    let (mut guess, mut census_start) =
        super::census::chosen_start(&mut map, &start, guess, t.orbit, &census)?;
    if t.asymmetric {
        let newton = NewtonSettings::default();
        let o = match solve(&mut map, &guess, t.period, &newton) {
            Ok((o, _)) => o,
            Err(e) if t.orbit.is_none() => {
                let (st, cs) =
                    super::census::fallback(&mut map, &start, t.period, &census)?.map_err(|_| e)?;
                census_start = Some(cs);
                solve(&mut map, &st, t.period, &newton)?.0
            }
            Err(e) => return Err(e.into()),
        };
        if o.symmetric {
            guess = crate::orbit::switch_to_asymmetric(
                &mut map,
                &o,
                &[1e-3, 1e-2, 3e-2, 0.1, 0.3],
                &newton,
            )?
            .start;
        }
    }
    let mut s = ContinuationSettings::new(
        param,
        t.from,
        t.to,
        t.step.unwrap_or((t.to - t.from).abs() / 100.0),
        t.section,
    );
    s.face = face;
    s.k = t.period;
    s.arclength = t.arclength;
    s.locate = t.locate;
    s.switch = t.switch;
    // No orbit at the start is a numerical failure (exit 3) that says what was tried and what
    // to do next; a setting or model value out of range stays bad input under its own name.
    let no_orbit = |cause: crate::orbit::OrbitError, census: Option<String>| -> crate::Error {
        crate::continuation::ContinuationError::NotFound {
            what: format!(
                "period-{} orbit at the start of the branch ({} = {})",
                t.period, t.param, t.from
            ),
            cause: format!(
                "{cause}; Newton started from the state after {} map iterates from {}{} \
                 (the motion may not have settled there: try a longer --transient, an \
                 --initial state on the orbit, or `orbit --search`, `lyapunov` and `basin` at \
                 this value to see where the motion goes)",
                t.transient,
                if t.initial.is_some() {
                    "the initial state"
                } else {
                    "rest"
                },
                census.map_or(String::new(), |c| format!("; {c}"))
            ),
        }
        .into()
    };
    let no_start = |e: crate::continuation::ContinuationError| -> crate::Error {
        match e {
            crate::continuation::ContinuationError::Start(cause) => no_orbit(cause, None),
            e => e.into(),
        }
    };
    let follow = |g: &crate::simulation::State| {
        if t.switch > 0 {
            run_tree(cfg, omega, g, &s).map(|tree| (tree.branches[0].branch.clone(), Some(tree)))
        } else {
            continue_branch(cfg, omega, g, &s).map(|b| (b, None))
        }
    };
    let (branch, tree) = match follow(&guess) {
        // Newton did not converge from the transient's end: start on the census instead.
        Err(crate::continuation::ContinuationError::Start(cause)) if census_start.is_none() => {
            match super::census::fallback(&mut map, &start, t.period, &census)? {
                Ok((st, cs)) => {
                    census_start = Some(cs);
                    follow(&st).map_err(no_start)?
                }
                Err(found) => return Err(no_orbit(cause, Some(found))),
            }
        }
        r => r.map_err(no_start)?,
    };
    let svg = match &t.svg {
        Some(_) => Some(
            crate::plot::render_svg(&match &tree {
                Some(tr) => tree_figure(tr, t.section),
                None => branch_figure(&branch, t.section),
            })
            .map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e.to_string(),
            })?,
        ),
        None => None,
    };
    let work_rates = if t.work_rate {
        Some(point_work_rates(cfg, omega, t, face, &branch)?)
    } else {
        None
    };
    let csv = t.csv.as_ref().map(|_| branch_csv(&branch));
    Ok(ContinueReport {
        branch,
        tree,
        section: t.section,
        work_rates,
        svg,
        csv,
        census_start,
    })
}

/// The work-rates (eq. 9) per face of every point of `branch` (`continue --work-rate`).
fn point_work_rates(
    cfg: &ModelConfig,
    omega: f64,
    t: &ContinueTask,
    face: Option<crate::model::FaceId>,
    branch: &Branch,
) -> Result<Vec<Vec<f64>>, crate::Error> {
    let mut out = Vec::with_capacity(branch.points.len());
    for p in &branch.points {
        let (c, w) =
            crate::continuation::with_param(cfg, omega, &Param::parse(&t.param)?, p.param)?;
        let sys = c.build()?;
        let mut map = PoincareMap::on(&sys, w, Section::of(t.section, face, &sys)?)?;
        let start = p.start.clone().ok_or_else(|| {
            SceneError::invalid("work_rate", p.param, "a branch point with its orbit")
        })?;
        let mut st = start.clone();
        let until = if st.time.phase == 0.0 {
            crate::simulation::Time::period_start(st.time.period + p.kn.1)
        } else {
            st.time.add(p.kn.1 as f64 * map.period(), map.period())
        };
        let wk = crate::wear::work_until(map.integrator(), &mut st, until)?;
        out.push(wk.rates());
    }
    Ok(out)
}

/// CSV of a branch: `param,stable,symmetric,impacts,spectral_radius,v1,v2,...`.
pub fn branch_csv(b: &Branch) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "{},stable,symmetric,impacts,spectral_radius,section_velocities\n",
        b.param_name
    );
    for p in &b.points {
        let vs: Vec<String> = p
            .section_velocities
            .iter()
            .map(|v| format!("{v:.10e}"))
            .collect();
        let _ = writeln!(
            s,
            "{:.12},{},{},{},{:.8},{}",
            p.param,
            p.stable,
            p.symmetric,
            p.impacts,
            crate::continuation::spectral_radius(&p.multipliers),
            vs.join(";")
        );
    }
    s
}

/// The branch figure: section velocities against the parameter, stable solid, unstable dashed,
/// bifurcations marked (Figs. 7, 12, 17).
pub fn branch_figure(b: &Branch, section: SectionKind) -> Figure {
    let mut series = Vec::new();
    // Split into runs of equal stability and impact count; one line per velocity index.
    let mut i = 0;
    while i < b.points.len() {
        let (st, imp) = (b.points[i].stable, b.points[i].impacts);
        let mut j = i;
        while j + 1 < b.points.len()
            && b.points[j + 1].stable == st
            && b.points[j + 1].impacts == imp
        {
            j += 1;
        }
        let hi = (j + 1).min(b.points.len() - 1);
        // Velocities sorted in decreasing order, so that line v joins the v-th largest impact.
        let sorted = |p: &crate::continuation::BranchPoint| {
            let mut s = p.section_velocities.clone();
            s.sort_by(|a, b| b.total_cmp(a));
            s
        };
        for v in 0..imp {
            let pts: Vec<(f64, f64)> = b.points[i..=hi]
                .iter()
                .filter_map(|p| sorted(p).get(v).map(|&y| (p.param, y)))
                .collect();
            series.push(Series {
                points: pts,
                style: if st { Style::Solid } else { Style::Dashed },
                color: 0,
                label: String::new(),
            });
        }
        i = j + 1;
    }
    let marks: Vec<(f64, f64)> = b
        .bifurcations
        .iter()
        .filter_map(|bf| {
            let near = b.points.iter().min_by(|x, y| {
                (x.param - bf.param)
                    .abs()
                    .total_cmp(&(y.param - bf.param).abs())
            })?;
            near.section_velocities
                .iter()
                .copied()
                .reduce(f64::max)
                .map(|v| (bf.param, v))
        })
        .collect();
    series.push(Series {
        points: marks,
        style: Style::Markers,
        color: 1,
        label: "bifurcation".into(),
    });
    let sec = match section {
        SectionKind::Impact => "impact section",
        SectionKind::Stroboscopic => "orbits solved on the time section",
    };
    Figure::new(
        format!(
            "Periodic orbits vs {} ({sec}; solid stable, dashed unstable)",
            b.param_name
        ),
        b.param_name.clone(),
        "v (impact velocity at x = +x1)",
        series,
    )
}

/// The tree figure: every branch of a [`BranchTree`] as in [`branch_figure`] (stable solid,
/// unstable dashed), one colour per depth, one legend entry per branch (`#id origin, n
/// periods`), located points marked.
pub fn tree_figure(t: &BranchTree, section: SectionKind) -> Figure {
    const COLORS: [usize; 4] = [0, 2, 4, 3];
    let mut series = Vec::new();
    let mut marks = Vec::new();
    for node in &t.branches {
        let f = branch_figure(&node.branch, section);
        let mut first = true;
        for mut s in f.series {
            if s.style == Style::Markers {
                marks.extend(s.points);
                continue;
            }
            s.color = COLORS[node.depth % COLORS.len()];
            if first && !s.points.is_empty() {
                s.label = format!(
                    "#{} {} (n = {})",
                    node.id,
                    serde_json::to_value(node.origin)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    node.kn.1
                );
                first = false;
            }
            series.push(s);
        }
    }
    series.push(Series {
        points: marks,
        style: Style::Markers,
        color: 1,
        label: "located point".into(),
    });
    let sec = match section {
        SectionKind::Impact => "impact section",
        SectionKind::Stroboscopic => "orbits solved on the time section",
    };
    Figure::new(
        format!(
            "Tree of branches vs {} ({sec}; solid stable, dashed unstable)",
            t.param_name
        ),
        t.param_name.clone(),
        "v (impact velocity at x = +x1)",
        series,
    )
}

fn kind_name<T: Serialize>(k: &T) -> String {
    serde_json::to_value(k)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The `continue` report with the range it was asked for (the text names it).
struct ContinueRun {
    r: ContinueReport,
    from: f64,
    to: f64,
}

impl Report for ContinueRun {
    fn text(&self) -> String {
        let (r, task) = (&self.r, self);
        let mut out = String::new();
        let b = &r.branch;
        if let Some(cs) = &r.census_start {
            line!(out, "{}", cs.text());
        }
        line!(
            out,
            "{} points in {} = [{}, {}]",
            b.points.len(),
            b.param_name,
            task.from,
            task.to
        );
        if let Some(s) = &b.stopped {
            line!(out, "branch ended: {s}");
        }
        for bf in &b.bifurcations {
            let rho = crate::continuation::spectral_radius(&bf.multipliers);
            let extra = match (bf.angle, bf.impacts, bf.face) {
                (Some(a), _, _) => format!(", angle {a:.6} rad"),
                (_, Some((a, c)), Some(f)) => format!(", impacts {a} -> {c} on face {f}"),
                (_, Some((a, c)), None) => format!(", impacts {a} -> {c}"),
                _ => String::new(),
            };
            line!(
                out,
                "{:<20} at {} = {:.9} (largest |multiplier| {:.6}{})",
                serde_json::to_value(bf.kind)
                    .unwrap_or_default()
                    .as_str()
                    .unwrap_or(""),
                b.param_name,
                bf.param,
                rho,
                extra
            );
        }
        if let Some(tree) = &r.tree {
            line!(out, "tree of branches: {} branches", tree.branches.len());
            for node in &tree.branches {
                let born = match (&node.parent, &node.born_at) {
                    (Some(p), Some(at)) => format!(
                        ", born on #{p} at {} {} = {:.9}",
                        kind_name(&at.kind),
                        tree.param_name,
                        at.param
                    ),
                    _ => String::new(),
                };
                let (lo, hi) = node
                    .branch
                    .points
                    .iter()
                    .fold((f64::MAX, f64::MIN), |a, p| {
                        (a.0.min(p.param), a.1.max(p.param))
                    });
                line!(
                    out,
                    "#{} {} (depth {}, {} periods{born}): {} points in [{lo:.6}, {hi:.6}]",
                    node.id,
                    kind_name(&node.origin),
                    node.depth,
                    node.kn.1,
                    node.branch.points.len()
                );
                if let Some(st) = &node.branch.stopped {
                    line!(out, "    ended: {st}");
                }
                for bf in &node.branch.bifurcations {
                    line!(
                        out,
                        "    {:<20} at {} = {:.9}",
                        kind_name(&bf.kind),
                        tree.param_name,
                        bf.param
                    );
                }
            }
            // The period-doubling chain from the start: each branch's first flip and the
            // period-doubled child born there; ratios of successive intervals beside the
            // universal constants (dissipative 4.6692, area-preserving 8.7210).
            let mut flips = Vec::new();
            let mut id = 0;
            while let Some((j, f)) = tree.branches[id]
                .branch
                .bifurcations
                .iter()
                .enumerate()
                .find(|(_, b)| b.kind == crate::continuation::BifurcationKind::Flip)
            {
                flips.push((tree.branches[id].kn.1, f.param));
                match tree.branches.iter().find(|c| {
                    c.parent == Some(id)
                        && c.origin == crate::continuation::BranchOrigin::PeriodDoubled
                        && c.born_at.is_some_and(|b| b.bifurcation == j)
                }) {
                    Some(c) => id = c.id,
                    None => break,
                }
            }
            if flips.len() >= 2 {
                line!(out, "period-doubling cascade:");
                for (n, p) in &flips {
                    line!(
                        out,
                        "    flip of period {n:>3} at {} = {p:.10}",
                        tree.param_name
                    );
                }
                for (i, w) in flips.windows(3).enumerate() {
                    line!(
                        out,
                        "    ratio {}: {:.4} (Feigenbaum: dissipative 4.6692, area-preserving 8.7210)",
                        i + 1,
                        (w[0].1 - w[1].1) / (w[1].1 - w[2].1)
                    );
                }
            }
            for f in &tree.failed_switches {
                line!(
                    out,
                    "no branch started at the {} of #{} at {} = {:.9}",
                    kind_name(&f.at.kind),
                    f.parent,
                    tree.param_name,
                    f.at.param
                );
            }
        }
        out
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(&self.r)
    }
}

/// Run the `continue` task with a progress bar over the parameter range on a terminal (unless
/// `quiet`; the branch follower reports each accepted point, [`crate::files::progress::report`])
/// and prepare its figure and CSV.
///
/// # Errors
/// As [`run_continue`].
pub fn prepare(cfg: &ModelConfig, t: &ContinueTask, quiet: bool) -> Result<Run, crate::Error> {
    let bar = crate::files::progress::Progress::fraction(
        &format!("{} {} -> {}", t.param, t.from, t.to),
        quiet,
    );
    let r = run_continue(cfg, t);
    drop(bar);
    let r = r?;
    let mut out = Outputs::default();
    out.add(t.svg.as_ref(), r.svg.as_ref());
    out.add(t.csv.as_ref(), r.csv.as_ref());
    Ok(Run::new(
        ContinueRun {
            r,
            from: t.from,
            to: t.to,
        },
        out,
    ))
}
