//! A rod on several supports on the command line and in scenes (issue 14): the keys of
//! [`SupportsConfig`] read from `--set` and from a scene's `model` object, the routing of a
//! multi-site model to [`MultiExact`] / [`MultiNewmark`] for `simulate`, `trajectory`, `psd` and
//! `export`, and the refusal of every other task ([`super::checks::require_one_site`]).
//!
//! A model is **multi-site** ([`multi_reason`]) when its [`SupportsConfig`] is not empty
//! (`contacts.K.*`, `loads.K.*`, `base.amplitude`, `sdof.w2_1`, `sdof.w2_2`, a zero or negative
//! or `none` `contact.gap1` / `contact.gap2`) or when it is the s.d.o.f. with `contact.damping`
//! (which the one-site s.d.o.f. ignores). Those models, and an unforced model (`sdof.beta = 0`,
//! `force.amplitude = 0`: a free oscillation, accepted at any omega), run through the
//! integrators of several sites; every other model takes the one-site code, unchanged.
//! `docs/supports.md` ("Command line"), keys in `docs/scenes.md` ("Supports").

use super::initial::{initial_state_for, InitialState, StateReport};
use super::psd::PsdTask;
use super::report::{files_error, line, report, Outputs, Report, Run};
use super::simulate::{FinalState, IntegratorKind, SimulateTask, MAX_JSON_PERIODS};
use super::trajectory::{Curve, TrajectoryTask};
use super::{set_value, SceneError, Task};
use crate::files::progress::Progress;
use crate::integrate::multi::{FaceEvent, MultiExact, MultiState, MultiStep};
use crate::integrate::multi_newmark::{MultiNewmark, NewmarkStep};
use crate::integrate::{EventKind, IntegrateError, Time};
use crate::model::supports::{Side, Supported};
use crate::model::supports_config::SupportsConfig;
use crate::model::{ModelConfig, ModelKind};
use serde::Serialize;

/// Apply `KEY=VALUE` overrides in order: a key of [`SupportsConfig`] ([`SupportsConfig::owns`])
/// goes to `sup`, every other to `cfg` ([`set_value`]); `cfg` is validated once at the end and
/// the supports assembled ([`SupportsConfig::build`]) when not empty, so a bad value is refused
/// before any work. Without supports keys this is [`super::apply_sets`].
///
/// # Errors
/// As [`super::apply_sets`]; [`SceneError::InvalidValue`] naming the supports key.
pub fn apply_sets_supported<S: AsRef<str>>(
    cfg: &mut ModelConfig,
    sup: &mut SupportsConfig,
    assignments: &[S],
) -> Result<(), SceneError> {
    let mut c = *cfg;
    let mut s = sup.clone();
    for a in assignments {
        let a = a.as_ref();
        if let Some((k, v)) = a.split_once('=') {
            if SupportsConfig::owns(k.trim(), v.trim()) {
                s.set(k.trim(), v.trim())?;
                continue;
            }
        }
        set_value(&mut c, a)?;
    }
    c.validate()?;
    check_supports(&c, &s)?;
    *cfg = c;
    *sup = s;
    Ok(())
}

/// Assemble the supports of a non-empty `sup` once, to refuse a bad value (node out of range,
/// two sites on one node, a site without faces, ...) before any task runs.
///
/// # Errors
/// [`SceneError::InvalidValue`] naming the key.
pub fn check_supports(cfg: &ModelConfig, sup: &SupportsConfig) -> Result<(), SceneError> {
    if !sup.is_empty() {
        sup.build(cfg)?;
    }
    Ok(())
}

fn gap_raw(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => "none".into(),
        other => other.to_string(),
    }
}

/// Take the supports keys out of a scene's `model` object: `contacts` (a list of site objects,
/// `contacts.K.*`), `loads` (a list of load objects, `loads.K.*` with K from 1), `base`
/// (`{"amplitude": a}`), `sdof.w2_1`, `sdof.w2_2`, and `contact.gap1` / `contact.gap2` when
/// zero, negative, `null` or `"none"`. `None` when the scene has none of them (it is then parsed
/// as before, byte for byte); else the scene's text without them and the configuration.
///
/// # Errors
/// [`SceneError::Malformed`] for a list or object of the wrong shape,
/// [`SceneError::InvalidValue`] for a value out of range.
pub fn split_scene_model(
    text: &str,
    name: &str,
) -> Result<Option<(String, SupportsConfig)>, SceneError> {
    let Ok(mut v) = serde_json::from_str::<serde_json::Value>(text) else {
        return Ok(None);
    };
    let Some(m) = v.get_mut("model").and_then(|m| m.as_object_mut()) else {
        return Ok(None);
    };
    let malformed = |what: &str, e: serde_json::Error| SceneError::Malformed {
        source_name: format!("scene {name}"),
        message: format!("at `model.{what}`: {e}"),
    };
    let mut sup = SupportsConfig::default();
    let mut any = false;
    if let Some(c) = m.remove("contacts") {
        sup.contacts = serde_json::from_value(c).map_err(|e| malformed("contacts", e))?;
        any = true;
    }
    if let Some(l) = m.remove("loads") {
        sup.loads = serde_json::from_value(l).map_err(|e| malformed("loads", e))?;
        any = true;
    }
    if let Some(b) = m.remove("base") {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Base {
            amplitude: f64,
        }
        let b: Base = serde_json::from_value(b).map_err(|e| malformed("base", e))?;
        sup.set("base.amplitude", &b.amplitude.to_string())?;
        any = true;
    }
    if let Some(sd) = m.get_mut("sdof").and_then(|s| s.as_object_mut()) {
        for f in ["w2_1", "w2_2"] {
            if let Some(x) = sd.remove(f) {
                sup.set(&format!("sdof.{f}"), &gap_raw(&x))?;
                any = true;
            }
        }
    }
    if let Some(ct) = m.get_mut("contact").and_then(|s| s.as_object_mut()) {
        for f in ["gap1", "gap2"] {
            let key = format!("contact.{f}");
            let raw = ct.get(f).map(gap_raw);
            if let Some(raw) = raw {
                if SupportsConfig::owns(&key, &raw) {
                    ct.remove(f);
                    sup.set(&key, &raw)?;
                    any = true;
                }
            }
        }
    }
    if !any {
        return Ok(None);
    }
    let text = serde_json::to_string_pretty(&v).map_err(|e| malformed("", e))?;
    Ok(Some((text, sup)))
}

/// The key (and its value) that makes the model multi-site, `None` for the paper's one-site
/// model: the first non-default entry of `sup`, or `contact.damping` on the s.d.o.f.
pub fn multi_reason(cfg: &ModelConfig, sup: &SupportsConfig) -> Option<(String, String)> {
    if let Some(l) = sup.loads.first() {
        return Some(("loads.1.amplitude".into(), l.amplitude.to_string()));
    }
    if sup.base_amplitude != 0.0 {
        return Some(("base.amplitude".into(), sup.base_amplitude.to_string()));
    }
    if let Some(w) = sup.w2_1 {
        return Some(("sdof.w2_1".into(), w.to_string()));
    }
    if let Some(w) = sup.w2_2 {
        return Some(("sdof.w2_2".into(), w.to_string()));
    }
    for (k, s) in sup.contacts.iter().enumerate().rev() {
        let gap = |g: Option<f64>| g.map_or("none".to_string(), |x| x.to_string());
        let fields: [(&str, Option<String>); 8] = [
            ("node", s.node.map(|n| n.to_string())),
            ("gap_pos", s.gap_pos.map(gap)),
            ("gap_neg", s.gap_neg.map(gap)),
            ("stiffness", s.stiffness.map(|x| x.to_string())),
            ("stiffness_pos", s.stiffness_pos.map(|x| x.to_string())),
            ("stiffness_neg", s.stiffness_neg.map(|x| x.to_string())),
            ("dashpot_pos", s.dashpot_pos.map(|x| x.to_string())),
            ("dashpot_neg", s.dashpot_neg.map(|x| x.to_string())),
        ];
        if let Some((f, v)) = fields.into_iter().find_map(|(f, v)| v.map(|v| (f, v))) {
            let key = match (k, f) {
                (0, "gap_pos") => "contact.gap1".to_string(),
                (0, "gap_neg") => "contact.gap2".to_string(),
                _ => format!("contacts.{k}.{f}"),
            };
            return Some((key, v));
        }
    }
    if cfg.model == ModelKind::Sdof && cfg.contact.damping {
        return Some(("contact.damping".into(), "true".into()));
    }
    None
}

/// Whether the model has no load (`sdof.beta = 0`, resp. `force.amplitude = 0`, no extra load,
/// no base excitation): a free oscillation, which the integrators of several sites accept at
/// any omega (no particular solution), where the one-site tables refuse an undamped resonance.
pub fn unforced(cfg: &ModelConfig, sup: &SupportsConfig) -> bool {
    let load0 = match cfg.model {
        ModelKind::Sdof => cfg.sdof.beta,
        ModelKind::Beam => cfg.force.amplitude,
    };
    load0 == 0.0 && sup.loads.iter().all(|l| l.amplitude == 0.0) && sup.base_amplitude == 0.0
}

/// The scene `kind` of a task (`simulate`, `orbit`, ...).
pub fn task_name(task: &Task) -> String {
    serde_json::to_value(task)
        .ok()
        .and_then(|v| v.get("kind").and_then(|k| k.as_str().map(String::from)))
        .unwrap_or_default()
}

/// The one runner with supports: the one-site model (empty `sup`, no reason of
/// [`multi_reason`]) runs [`super::run`] unchanged; a multi-site or unforced model runs
/// `simulate`, `trajectory`, `psd`, `orbit`, `wear` and `continue` through the integrators of
/// several sites; every other task
/// is refused ([`super::checks::require_one_site`]).
///
/// # Errors
/// The task's bad input or numerical failure; the refusal (exit 2).
pub fn run_supported(
    cfg: &ModelConfig,
    sup: &SupportsConfig,
    task: &Task,
    opts: super::RunOptions,
) -> Result<Run, crate::Error> {
    check_supports(cfg, sup)?;
    let multi = multi_reason(cfg, sup).is_some() || unforced(cfg, sup);
    let face = matches!(task, Task::Orbit(t) if t.face.is_some());
    if !multi && !face {
        return super::run(cfg, task, opts);
    }
    match task {
        Task::Orbit(t) => {
            super::supported_orbit::prepare_orbit_multi(cfg, &supported(cfg, sup)?, t)
        }
        Task::Simulate(t) => prepare_simulate(cfg, sup, t, opts.json, opts.quiet),
        Task::Trajectory(t) => prepare_trajectory(cfg, sup, t),
        Task::Psd(t) => prepare_psd(cfg, sup, t),
        Task::Wear(t) => {
            super::supported_wear::prepare_wear_multi(cfg, &supported(cfg, sup)?, t)
        }
        Task::Continue(t) => {
            super::supported_continue::prepare_continue_multi(cfg, &supported(cfg, sup)?, t)
        }
        _ => {
            super::checks::require_one_site(&task_name(task), cfg, sup)?;
            super::run(cfg, task, opts)
        }
    }
}

/// The assembled model: `sup.build(cfg)`.
fn supported(cfg: &ModelConfig, sup: &SupportsConfig) -> Result<Supported, crate::Error> {
    Ok(sup.build(cfg).map_err(SceneError::from)?)
}

/// `site K +` / `site K -`: the face's name in reports.
pub fn face_name(site: usize, side: Side) -> String {
    format!(
        "site {site} {}",
        match side {
            Side::Pos => '+',
            Side::Neg => '-',
        }
    )
}

/// One face switch of a multi-site run, named (`site 1 +`).
#[derive(Debug, Clone, Serialize)]
pub struct MultiEvent {
    /// The face: `site K +` or `site K -`.
    pub face: String,
    /// The switch (tau, site, side, kind, the site's x and v).
    #[serde(flatten)]
    pub event: FaceEvent,
}

/// The exact or the Newmark integrator of several sites.
enum Integ {
    Exact(Box<MultiExact>),
    Newmark(Box<MultiNewmark>),
}

impl Integ {
    fn new(
        sup: &Supported,
        omega: f64,
        kind: IntegratorKind,
        dt: Option<f64>,
    ) -> Result<Integ, IntegrateError> {
        Ok(match kind {
            IntegratorKind::Exact => Integ::Exact(Box::new(MultiExact::new(sup, omega)?)),
            IntegratorKind::Newmark => {
                let tp = std::f64::consts::TAU / omega;
                Integ::Newmark(Box::new(MultiNewmark::new(
                    sup,
                    omega,
                    dt.unwrap_or(tp / 256.0),
                )?))
            }
        })
    }

    /// Advance to `until`, calling `on_event` for every face switch.
    fn advance(
        &mut self,
        st: &mut MultiState,
        until: Time,
        mut on_event: impl FnMut(&FaceEvent),
    ) -> Result<(), IntegrateError> {
        loop {
            let (reached, events) = match self {
                Integ::Exact(m) => (m.step(st, until)? == MultiStep::Reached, m.events()),
                Integ::Newmark(m) => (m.step(st, until)? == NewmarkStep::Reached, m.events()),
            };
            events.iter().for_each(&mut on_event);
            if reached {
                return Ok(());
            }
        }
    }
}

/// The start state: from rest (preloaded faces engaged) or the checked initial state.
pub(crate) fn start(
    cfg: &ModelConfig,
    sup: &Supported,
    omega: f64,
    initial: Option<&InitialState>,
) -> Result<MultiState, SceneError> {
    match initial {
        None => Ok(MultiState::at_rest(sup)),
        Some(_) => {
            let s = initial_state_for(cfg, &sup.sys, omega, initial)?;
            let n = sup.ndof();
            let (x, v): (Vec<f64>, Vec<f64>) = (0..n).map(|i| (s.y[i], s.y[n + i])).unzip();
            Ok(MultiState::new(sup, s.time, &x, &v))
        }
    }
}

/// Report of `simulate` on a multi-site model (`vibroimpact simulate --json`).
#[derive(Debug, Clone, Serialize)]
pub struct MultiSimulateReport {
    /// Forcing frequency omega.
    pub omega: f64,
    /// Forcing period T = 2 pi / omega.
    pub period: f64,
    /// Integrator used.
    pub integrator: IntegratorKind,
    /// The sites: `site K` at dof (`2 node` for the beam, 0 for the s.d.o.f.).
    pub site_dofs: Vec<usize>,
    /// Face switches after the transient (kept with `--json`).
    pub events: Vec<MultiEvent>,
    /// Impacts (engaging switches) after the transient per face, `site K +` / `site K -`.
    pub impacts: Vec<(String, u64)>,
    /// The state at the end.
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// Face switches after the transient.
    #[serde(skip)]
    pub events_count: u64,
    /// The last (up to) 8 switches, for the text report.
    #[serde(skip)]
    pub tail: Vec<MultiEvent>,
}

fn simulate_multi(
    cfg: &ModelConfig,
    sup_cfg: &SupportsConfig,
    t: &SimulateTask,
    keep_events: bool,
    mut csv: Option<&mut dyn std::io::Write>,
    progress: &Progress,
) -> Result<MultiSimulateReport, crate::Error> {
    t.validate()?;
    if keep_events && t.periods - t.transient > MAX_JSON_PERIODS {
        return Err(SceneError::invalid(
            "periods",
            t.periods,
            format!("with --json, periods - transient <= {MAX_JSON_PERIODS} (every contact switch is printed); without --json up to 1e9"),
        )
        .into());
    }
    let sup = supported(cfg, sup_cfg)?;
    let mut st = start(cfg, &sup, t.omega, t.initial.as_ref())?;
    let mut integ = Integ::new(&sup, t.omega, t.integrator, t.dt)?;
    let tp = std::f64::consts::TAU / t.omega;
    let first = st.time.period;
    let keep_from = Time::period_start(first + t.transient);
    let end = Time::period_start(first + t.periods);
    let mut events = Vec::new();
    let mut tail = std::collections::VecDeque::with_capacity(8);
    let mut impacts: Vec<(String, u64)> = Vec::new();
    for (k, s) in sup.sites.iter().enumerate() {
        for side in [Side::Pos, Side::Neg] {
            if s.face(side).is_some() {
                impacts.push((face_name(k, side), 0));
            }
        }
    }
    let mut count = 0u64;
    let mut record = |e: &FaceEvent| {
        if e.time < keep_from {
            return;
        }
        let me = MultiEvent {
            face: face_name(e.site, e.side),
            event: *e,
        };
        if e.kind == EventKind::Enter {
            if let Some(c) = impacts.iter_mut().find(|c| c.0 == me.face) {
                c.1 += 1;
            }
        }
        count += 1;
        if tail.len() == 8 {
            tail.pop_front();
        }
        tail.push_back(me.clone());
        if keep_events {
            events.push(me);
        }
    };
    let n = sup.ndof();
    let row = |w: &mut dyn std::io::Write, s: &MultiState| -> std::io::Result<()> {
        write!(w, "{:.12}", s.time.tau(tp))?;
        for site in &sup.sites {
            write!(w, ",{:.12e},{:.12e}", s.y[site.dof], s.y[n + site.dof])?;
        }
        writeln!(w)
    };
    let csv_err = |e: std::io::Error| -> crate::Error {
        SceneError::Io {
            path: t.csv.clone().unwrap_or_default(),
            message: e.to_string(),
        }
        .into()
    };
    if let Some(w) = csv.as_mut() {
        let mut head = "tau".to_string();
        for k in 0..sup.sites.len() {
            head.push_str(&format!(",x_site{k},v_site{k}"));
        }
        writeln!(w, "{head}").map_err(csv_err)?;
        row(*w, &st).map_err(csv_err)?;
        let m = t.samples_per_period as u64;
        for target in crate::integrate::sample_times(first, t.periods, m, tp) {
            if target <= st.time {
                continue;
            }
            integ.advance(&mut st, target, &mut record)?;
            progress.set(st.time.period - first);
            row(*w, &st).map_err(csv_err)?;
        }
    } else {
        integ.advance(&mut st, end, &mut record)?;
        progress.set(t.periods);
    }
    if !st.y.iter().all(|v| v.is_finite()) {
        return Err(IntegrateError::NonFinite {
            tau: st.time.tau(tp),
        }
        .into());
    }
    let final_state = FinalState {
        tau: st.time.tau(tp),
        period: st.time.period,
        phase: st.time.phase,
        x: st.y.rows(0, n).iter().copied().collect(),
        v: st.y.rows(n, n).iter().copied().collect(),
    };
    Ok(MultiSimulateReport {
        omega: t.omega,
        period: tp,
        integrator: t.integrator,
        site_dofs: sup.sites.iter().map(|s| s.dof).collect(),
        events,
        impacts,
        final_state,
        events_count: count,
        tail: tail.into_iter().collect(),
    })
}

/// Run `simulate` on a multi-site model, keeping every event (the library entry point of the
/// multi-site path; `tests/cli_supports.rs` compares it with [`MultiExact`]).
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_simulate_multi(
    cfg: &ModelConfig,
    sup: &SupportsConfig,
    t: &SimulateTask,
) -> Result<MultiSimulateReport, crate::Error> {
    simulate_multi(cfg, sup, t, true, None, &Progress::new(0, "", true))
}

fn simulate_text(r: &MultiSimulateReport) -> String {
    let mut s = String::new();
    line!(
        s,
        "omega = {}, T = {:.6}, integrator = {:?}, {} site{} (dofs {:?})",
        r.omega,
        r.period,
        r.integrator,
        r.site_dofs.len(),
        if r.site_dofs.len() == 1 { "" } else { "s" },
        r.site_dofs
    );
    let per: Vec<String> = r.impacts.iter().map(|(f, c)| format!("{f}: {c}")).collect();
    line!(
        s,
        "{} contact switches; impacts per face: {}",
        r.events_count,
        per.join(", ")
    );
    for e in &r.tail {
        line!(
            s,
            "  {} {} at tau = {:.9}, v = {:.6}",
            e.face,
            match e.event.kind {
                EventKind::Enter => "enter",
                EventKind::Leave => "leave",
            },
            e.event.tau,
            e.event.v
        );
    }
    let f = &r.final_state;
    line!(
        s,
        "final tau = {:.6}: x = {:?}",
        f.tau,
        f.x.iter()
            .map(|&x| super::report::round6(x))
            .collect::<Vec<_>>()
    );
    s
}
report!(MultiSimulateReport, simulate_text);

/// `simulate` on a multi-site model, with its CSV streamed (as [`super::simulate::prepare`]).
///
/// # Errors
/// As [`run_simulate_multi`], or the CSV file's [`crate::files::FilesError`].
pub fn prepare_simulate(
    cfg: &ModelConfig,
    sup: &SupportsConfig,
    t: &SimulateTask,
    json: bool,
    quiet: bool,
) -> Result<Run, crate::Error> {
    t.validate()?;
    let progress = Progress::new(t.periods, "periods", quiet);
    let Some(path) = &t.csv else {
        let r = simulate_multi(cfg, sup, t, json, None, &progress)?;
        return Ok(Run::new(r, Outputs::default()));
    };
    let mut set = crate::files::OutputSet::new().map_err(files_error)?;
    let file = set.create(path).map_err(files_error)?;
    let r = simulate_multi(cfg, sup, t, json, Some(file), &progress)?;
    Ok(Run::new(r, Outputs::default()).with_streamed(set))
}

/// The dof of `node` (default: site 0's dof) and the site there, if any.
fn observed(
    cfg: &ModelConfig,
    sup: &Supported,
    node: Option<usize>,
) -> Result<(usize, Option<usize>), SceneError> {
    let dof = match node {
        None => sup.sites[0].dof,
        Some(k) => super::checks::node_dof(cfg, k)?,
    };
    Ok((dof, sup.sites.iter().position(|s| s.dof == dof)))
}

/// `trajectory` on a multi-site model: each omega from rest, the transient, then the samples
/// (or stroboscopic points) of the observed node (`node`, default site 0's); the impacts are
/// those on the positive face of the site at that node (site 0 if none).
fn prepare_trajectory(
    cfg: &ModelConfig,
    sup_cfg: &SupportsConfig,
    t: &TrajectoryTask,
) -> Result<Run, crate::Error> {
    t.validate_for(cfg)?;
    for (key, given) in [
        ("param", t.param.is_some()),
        ("follow_from", t.follow_from.is_some()),
        ("mirror", t.mirror),
    ] {
        if given {
            return Err(SceneError::invalid(
                key,
                "given",
                "not with a multi-site model (trajectory of several sites: omega, periods, transient, samples_per_period, strobe, node)",
            )
            .into());
        }
    }
    super::report::check_outputs(&[t.csv.as_deref(), t.svg.as_deref()])?;
    let sup = supported(cfg, sup_cfg)?;
    let (dof, site) = observed(cfg, &sup, t.node)?;
    let site = site.unwrap_or(0);
    let n = sup.ndof();
    let mut data = Vec::new();
    for &w in &t.omega {
        let mut integ = Integ::new(&sup, w, IntegratorKind::Exact, None)?;
        let tp = std::f64::consts::TAU / w;
        let mut st = MultiState::at_rest(&sup);
        integ.advance(&mut st, Time::period_start(t.transient), |_| {})?;
        let (mut tau, mut x, mut v, mut sec) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let push = |s: &MultiState, tau: &mut Vec<f64>, x: &mut Vec<f64>, v: &mut Vec<f64>| {
            tau.push(s.time.tau(tp));
            x.push(s.y[dof]);
            v.push(s.y[n + dof]);
        };
        push(&st, &mut tau, &mut x, &mut v);
        let m = if t.strobe {
            1
        } else {
            t.samples_per_period as u64
        };
        for target in crate::integrate::sample_times(t.transient, t.periods, m, tp) {
            if target <= st.time {
                continue;
            }
            let mut evs = Vec::new();
            integ.advance(&mut st, target, |e| evs.push(*e))?;
            for e in &evs {
                if e.is_impact_on(site, Side::Pos) {
                    sec.push(e.v);
                }
            }
            push(&st, &mut tau, &mut x, &mut v);
        }
        let fin = StateReport {
            tau: st.time.tau(tp),
            period: st.time.period,
            phase: st.time.phase,
            x: st.y.rows(0, n).iter().copied().collect(),
            v: st.y.rows(n, n).iter().copied().collect(),
        };
        data.push(Curve {
            omega: w,
            value: None,
            label: format!("omega = {w}"),
            tau,
            x,
            v,
            section_velocities: sec,
            final_state: fin,
        });
    }
    let r = super::trajectory::report_from_curves(data, t)?;
    let mut out = Outputs::default();
    out.add(t.csv.as_ref(), r.csv.as_ref());
    out.add(t.svg.as_ref(), r.svg.as_ref());
    Ok(Run::new(r, out))
}

/// `psd` on a multi-site model: the displacement PSD of the observed node (`node`, default site
/// 0's), sampled as the one-site `psd`.
fn prepare_psd(
    cfg: &ModelConfig,
    sup_cfg: &SupportsConfig,
    t: &PsdTask,
) -> Result<Run, crate::Error> {
    t.validate()?;
    super::report::check_outputs(&[t.csv.as_deref(), t.svg.as_deref()])?;
    let sup = supported(cfg, sup_cfg)?;
    let (dof, _) = observed(cfg, &sup, t.node)?;
    let mut integ = Integ::new(&sup, t.omega, IntegratorKind::Exact, None)?;
    let tp = std::f64::consts::TAU / t.omega;
    let mut st = MultiState::at_rest(&sup);
    integ.advance(&mut st, Time::period_start(t.transient), |_| {})?;
    let m = t.samples_per_period as u64;
    let mut x = Vec::with_capacity((t.periods * m) as usize);
    for k in t.transient..t.transient + t.periods {
        for j in 0..m {
            let target = Time {
                period: k,
                phase: tp * j as f64 / m as f64,
            };
            if target > st.time {
                integ.advance(&mut st, target, |_| {})?;
            }
            x.push(st.y[dof]);
        }
    }
    let r = super::psd::report_from_samples(&x, tp / m as f64, t)?;
    let mut out = Outputs::default();
    out.add(t.csv.as_ref(), r.csv.as_ref());
    out.add(t.svg.as_ref(), r.svg.as_ref());
    Ok(Run::new(r, out))
}

/// One face in `export`.
#[derive(Debug, Clone, Serialize)]
pub struct ExportFace {
    /// Gap, units of X0 (negative: preload).
    pub gap: f64,
    /// Stiffness, dimensionless.
    pub stiffness: f64,
    /// Dashpot, dimensionless.
    pub damping: f64,
}

/// One site in `export`.
#[derive(Debug, Clone, Serialize)]
pub struct ExportSite {
    /// The site's dof in `x` (0-based).
    pub dof: usize,
    /// The positive face (engaged while `x_d > gap`), or null.
    pub pos: Option<ExportFace>,
    /// The negative face (engaged while `x_d < -gap`), or null.
    pub neg: Option<ExportFace>,
}

/// `export` of a multi-site model: the dimensionless matrices (as
/// [`super::export::ExportReport`]), the loads and every site and face, so another integrator
/// can build the model (`validation/crosscheck/crosscheck.py --multi`).
#[derive(Debug, Clone, Serialize)]
pub struct MultiExportReport {
    /// Number of degrees of freedom `n`.
    pub ndof: usize,
    /// Mass matrix (n x n, rows).
    pub mass: Vec<Vec<f64>>,
    /// Damping matrix without contact (n x n); an engaged face adds its `damping` on its dof's
    /// diagonal.
    pub damping: Vec<Vec<f64>>,
    /// Stiffness matrix without contact (n x n); an engaged face adds its `stiffness`.
    pub stiffness: Vec<Vec<f64>>,
    /// Cosine load: the load is `force cos(omega tau) + force_sin sin(omega tau)
    /// + omega^2 base cos(omega tau)`.
    pub force: Vec<f64>,
    /// Sine load (phased loads).
    pub force_sin: Vec<f64>,
    /// Base excitation load per omega^2.
    pub base: Vec<f64>,
    /// The sites; an engaged positive face adds `-(k (x_d - gap) + c v_d)` on dof `d`, a negative
    /// face `-(k (x_d + gap) + c v_d)`.
    pub sites: Vec<ExportSite>,
    /// omega0 in rad/s.
    pub omega0: f64,
    /// X0 in m.
    pub x0: f64,
}

impl Report for MultiExportReport {
    fn text(&self) -> String {
        format!("{}\n", serde_json::to_string(self).unwrap_or_default())
    }
    fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// `export`: the one-site document ([`super::export::prepare`]) for the paper's model, else
/// [`MultiExportReport`].
///
/// # Errors
/// Bad input.
pub fn prepare_export(cfg: &ModelConfig, sup_cfg: &SupportsConfig) -> Result<Run, crate::Error> {
    if multi_reason(cfg, sup_cfg).is_none() {
        return super::export::prepare(cfg);
    }
    let sup = supported(cfg, sup_cfg)?;
    let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    let face = |f: Option<crate::model::supports::Face>| {
        f.map(|f| ExportFace {
            gap: f.gap,
            stiffness: f.stiffness,
            damping: f.damping,
        })
    };
    let r = MultiExportReport {
        ndof: sup.ndof(),
        mass: rows(&sup.sys.mass),
        damping: rows(&sup.sys.damping),
        stiffness: rows(&sup.sys.stiffness),
        force: sup.sys.force.iter().copied().collect(),
        force_sin: sup.force_sin.iter().copied().collect(),
        base: sup.base.iter().copied().collect(),
        sites: sup
            .sites
            .iter()
            .map(|s| ExportSite {
                dof: s.dof,
                pos: face(s.pos),
                neg: face(s.neg),
            })
            .collect(),
        omega0: sup.sys.omega0,
        x0: sup.sys.x0,
    };
    Ok(Run::new(r, Outputs::default()))
}
