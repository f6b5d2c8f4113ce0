//! The figure tasks of the paper's Section 6.1: brute-force bifurcation diagrams (Figs. 2a, 2b),
//! trajectories of the contact node (phase portraits Figs. 3, 4, 11, 16; time histories Fig. 5;
//! stroboscopic point clouds Fig. 10) and the displacement power spectral density (Fig. 6).
//!
//! - [`DiagramTask`] / [`run_diagram`]: for each parameter value, the Poincaré map is iterated
//!   `transient` times and the next `keep` section points are kept (impact velocity `v` on Sigma,
//!   eq. 2; contact-node `x` and `v` on Sigma_t, eq. 14). Parallel over parameter values (rayon),
//!   shardable (`K/N`, interleaved), output order independent of the thread count.
//!   [`merge_diagrams`] joins shards into the document of the unsharded sweep.
//! - [`TrajectoryTask`] / [`run_trajectory`]: contact-node `x(tau)`, `v(tau)` sampled on a grid
//!   plus every contact switch (so the corners of the phase portrait are exact).
//! - [`PsdTask`] / [`run_psd`] and [`psd`]: Hann-windowed one-sided periodogram, power per unit
//!   of dimensionless angular frequency (the unit of omega), Parseval-checked.

use super::orbits::StateReport;
use super::tasks::{initial_state_for, InitialState};
use super::SceneError;
use crate::continuation::{with_param, Param};
use crate::integrate::{exact::ExactIntegrator, run_until, Integrator, State, Time};
use crate::model::{ContactState, ModelConfig, System};
use crate::plot::{Figure, Series, Style};
use crate::poincare::{PoincareMap, SectionKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `format` tag of a diagram data document.
pub const DIAGRAM_FORMAT: &str = "vibroimpact-diagram";
/// The version of the diagram data document.
pub const DIAGRAM_VERSION: u32 = 1;
/// Relative tolerance of the period detector (see [`detect_period`]).
pub const PERIOD_TOL: f64 = 1e-6;

fn bad(key: &str, value: impl ToString, allowed: impl Into<String>) -> SceneError {
    SceneError::invalid(key, value.to_string(), allowed)
}

fn check_positive(key: &str, w: f64) -> Result<(), SceneError> {
    if w.is_finite() && w > 0.0 {
        Ok(())
    } else {
        Err(bad(key, w, "a finite number > 0"))
    }
}

/// Check `param` is `omega` or a model key, and that the parameter can be applied at `values`.
fn check_param(
    cfg: Option<&ModelConfig>,
    param: &str,
    omega: Option<f64>,
    values: &[(&str, f64)],
) -> Result<(), SceneError> {
    for &(k, v) in values {
        if !v.is_finite() {
            return Err(bad(k, v, "a finite number"));
        }
    }
    if param == "omega" {
        for &(k, v) in values {
            check_positive(k, v)?;
        }
        return Ok(());
    }
    if !super::valid_keys().iter().any(|k| k == param) {
        return Err(SceneError::UnknownKey {
            key: param.into(),
            valid: super::valid_keys(),
        });
    }
    match omega {
        Some(w) => check_positive("omega", w)?,
        None => {
            return Err(bad(
                "omega",
                "missing",
                format!("a forcing frequency > 0 (needed when param = {param})"),
            ))
        }
    }
    if let Some(cfg) = cfg {
        let p = Param::parse(param)?;
        for &(k, v) in values {
            with_param(cfg, omega.unwrap_or(1.0), &p, v).map_err(|e| {
                bad(
                    k,
                    v,
                    format!("a value of `{param}` the model accepts ({e})"),
                )
            })?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Diagram
// ---------------------------------------------------------------------------------------------

/// One of `n` interleaved parts of a sweep: shard `k` (1-based) holds the parameter indices
/// `i` with `i mod n = k - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// Which part, `1..=n`.
    pub k: usize,
    /// Number of parts, `1..=10000`.
    pub n: usize,
}

impl Shard {
    /// The whole sweep.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Parse `K/N`.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] for `shard` unless `1 <= K <= N <= 10000`.
    pub fn parse(s: &str) -> Result<Shard, SceneError> {
        let err = || {
            bad(
                "shard",
                format!("`{s}`"),
                "K/N with integers 1 <= K <= N <= 10000",
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let k: usize = k.trim().parse().map_err(|_| err())?;
        let n: usize = n.trim().parse().map_err(|_| err())?;
        if k == 0 || n == 0 || k > n || n > 10_000 {
            return Err(err());
        }
        Ok(Shard { k, n })
    }

    /// True when parameter index `i` belongs to this shard.
    pub fn holds(&self, i: usize) -> bool {
        i % self.n == self.k - 1
    }
}

fn default_param() -> String {
    "omega".into()
}
fn default_diagram_transient() -> usize {
    800
}
fn default_keep() -> usize {
    200
}

/// `diagram`: a brute-force bifurcation diagram (paper Fig. 2: "for each omega, 200 consecutive
/// impact velocities ... the last of 1000 iterates of the return map, eq. (3)").
///
/// The parameter values are `p_i = from + (to - from) i / (steps - 1)`, `i = 0..steps`
/// (`p_0 = from` for `steps = 1`). For each, the start state (from rest, or with `follow` the
/// final state of the previous value of the same shard; `initial` replaces rest for the first
/// value) is moved onto the section, the map is applied `transient` times, then `keep` more
/// times, each image kept.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramTask {
    /// `omega` (default) or a numeric model key (`contact.gap1`, `sdof.beta`, `force.amplitude`,
    /// ...), applied as by [`with_param`].
    #[serde(default = "default_param")]
    pub param: String,
    /// First parameter value.
    pub from: f64,
    /// Last parameter value (may be below `from`).
    pub to: f64,
    /// Number of parameter values, `1..=1000000`.
    pub steps: usize,
    /// Forcing frequency when `param` is not omega (required then).
    #[serde(default)]
    pub omega: Option<f64>,
    /// Map iterates discarded per value (default 800), `0..=10000000`.
    #[serde(default = "default_diagram_transient")]
    pub transient: usize,
    /// Map iterates kept per value (default 200), `1..=100000`.
    #[serde(default = "default_keep")]
    pub keep: usize,
    /// Section: `impact` (Sigma, default, keeps `v`) or `time` (Sigma_t, keeps `x` and `v`).
    #[serde(default)]
    pub section: SectionKind,
    /// Start each value from the previous value's final state (sequential within a shard)
    /// instead of from rest (default false).
    #[serde(default)]
    pub follow: bool,
    /// Start state instead of rest (default `None`: from rest), the form of the `initial` of
    /// `continue`, `orbit`, `simulate` (the `final` state of a `trajectory` or `simulate` report
    /// works), read at the forcing frequency of the first value. Without `follow` it is used
    /// for the first value `p_0` only (the other values start from rest); with `follow` it
    /// starts the sequence of each shard (the whole sweep: `p_0`), so a sweep can start on a
    /// chosen branch where the first value has several attractors. Part of the sweep's identity
    /// (`merge` checks it).
    #[serde(default)]
    pub initial: Option<InitialState>,
    /// Compute only this shard, `"K/N"` (default: the whole sweep).
    #[serde(default)]
    pub shard: Option<String>,
    /// Worker threads (default: rayon's default, one per core), `1..=1024`. Does not change
    /// the output.
    #[serde(default)]
    pub threads: Option<usize>,
    /// Write the data document (JSON, the shard format of [`merge_diagrams`]) here.
    #[serde(default)]
    pub out: Option<String>,
    /// Write the kept points as CSV here.
    #[serde(default)]
    pub csv: Option<String>,
    /// Write the figure (SVG) here.
    #[serde(default)]
    pub svg: Option<String>,
}

impl DiagramTask {
    /// Check the task's values (without a model: the parameter range is checked against the
    /// model by [`DiagramTask::validate_for`]).
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field and its allowed range.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_inner(None)
    }

    /// Check the task's values and that the model accepts the parameter at `from` and `to`.
    ///
    /// # Errors
    /// As [`DiagramTask::validate`].
    pub fn validate_for(&self, cfg: &ModelConfig) -> Result<(), SceneError> {
        self.validate_inner(Some(cfg))
    }

    fn validate_inner(&self, cfg: Option<&ModelConfig>) -> Result<(), SceneError> {
        if !(1..=1_000_000).contains(&self.steps) {
            return Err(bad("steps", self.steps, "an integer in 1..=1000000"));
        }
        check_param(
            cfg,
            &self.param,
            self.omega,
            &[("from", self.from), ("to", self.to)],
        )?;
        if self.steps > 1 && self.to == self.from {
            return Err(bad("to", self.to, "a number != from when steps > 1"));
        }
        if self.transient > 10_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=10000000",
            ));
        }
        if !(1..=100_000).contains(&self.keep) {
            return Err(bad("keep", self.keep, "an integer in 1..=100000"));
        }
        if let Some(s) = &self.shard {
            Shard::parse(s)?;
        }
        if let Some(t) = self.threads {
            if !(1..=1024).contains(&t) {
                return Err(bad("threads", t, "an integer in 1..=1024"));
            }
        }
        Ok(())
    }

    /// The shard to compute.
    ///
    /// # Errors
    /// As [`Shard::parse`].
    pub fn shard(&self) -> Result<Shard, SceneError> {
        self.shard
            .as_deref()
            .map(Shard::parse)
            .transpose()
            .map(|s| s.unwrap_or(Shard::WHOLE))
    }

    /// Parameter value `i`.
    pub fn value(&self, i: usize) -> f64 {
        if self.steps <= 1 {
            self.from
        } else {
            self.from + (self.to - self.from) * (i as f64) / ((self.steps - 1) as f64)
        }
    }
}

/// What identifies a sweep: shards of one sweep carry equal `SweepMeta`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepMeta {
    /// The parameter.
    pub param: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values.
    pub steps: usize,
    /// Forcing frequency when the parameter is not omega.
    pub omega: Option<f64>,
    /// Section.
    pub section: SectionKind,
    /// Discarded iterates per value.
    pub transient: usize,
    /// Kept iterates per value.
    pub keep: usize,
    /// Follow mode (start from the previous value's state).
    pub follow: bool,
    /// The start state of the first value, if not rest (absent from documents without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialState>,
    /// FNV-1a 64-bit hash (hex) of the model's canonical JSON ([`model_hash`]).
    pub model_hash: String,
    /// The model.
    pub model: ModelConfig,
}

/// Periodicity of the kept section points found by [`detect_period`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Periodicity {
    /// Smallest `p` with `point[i] = point[i - p]` for all kept `i >= p` (to [`PERIOD_TOL`]):
    /// impacts on Sigma per cycle, or forcing periods on Sigma_t.
    pub iterates: usize,
    /// Forcing periods the cycle spans (`= iterates` on Sigma_t).
    pub forcing_periods: u64,
}

/// The kept section points of one parameter value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramPoint {
    /// Index `i` of the value in the sweep.
    pub index: usize,
    /// The parameter value `p_i`.
    pub param: f64,
    /// Kept contact-node velocities: impact velocities on Sigma, or `v_c` on Sigma_t.
    pub v: Vec<f64>,
    /// Kept contact-node displacements on Sigma_t (empty on Sigma, where `x = x1`).
    #[serde(default)]
    pub x: Vec<f64>,
    /// The period found in the kept points, if any.
    pub period: Option<Periodicity>,
    /// Why the points are missing or fewer than `keep` (e.g. no impact within 1000 periods).
    pub note: Option<String>,
}

/// A diagram data document: the `--out` file of `diagram`, the input and output of `merge`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramDoc {
    /// Always [`DIAGRAM_FORMAT`].
    pub format: String,
    /// Always [`DIAGRAM_VERSION`].
    pub version: u32,
    /// The sweep.
    pub sweep: SweepMeta,
    /// Which part of the sweep the points are (`1/1` for a whole or merged sweep).
    pub shard: Shard,
    /// The points, by increasing index.
    pub points: Vec<DiagramPoint>,
}

/// FNV-1a 64-bit hash of the model's canonical JSON (serde field order), as 16 hex digits.
pub fn model_hash(cfg: &ModelConfig) -> String {
    let text = serde_json::to_string(cfg).unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The smallest period `p <= len / 2` of the kept points: `|v_i - v_{i-p}| <= tol * max|v|`
/// (and likewise for `x` when given) for every `i >= p`; the forcing periods of the cycle from
/// the section times `taus` and the forcing period `t_period`. `None` if no such `p`.
pub fn detect_period(
    v: &[f64],
    x: &[f64],
    taus: &[f64],
    t_period: f64,
    tol: f64,
) -> Option<Periodicity> {
    let len = v.len();
    let scale = |s: &[f64]| {
        s.iter()
            .fold(0.0f64, |m, a| m.max(a.abs()))
            .max(f64::MIN_POSITIVE)
    };
    let (sv, sx) = (scale(v), scale(x));
    let close = |s: &[f64], sc: f64, i: usize, p: usize| (s[i] - s[i - p]).abs() <= tol * sc;
    (1..=len / 2)
        .find(|&p| (p..len).all(|i| close(v, sv, i, p) && (x.is_empty() || close(x, sx, i, p))))
        .map(|p| {
            let n = if taus.len() == len && len > p {
                ((taus[len - 1] - taus[len - 1 - p]) / t_period)
                    .round()
                    .max(0.0) as u64
            } else {
                p as u64
            };
            Periodicity {
                iterates: p,
                forcing_periods: n,
            }
        })
}

/// Move a state of a neighbouring parameter value to the model `sys` at forcing period
/// `tp_new`: the forcing phase angle is kept (`phase * tp_new / tp_old`), the period index
/// reset to 0, the contact state recomputed (kept when the state lies on Sigma of `sys`).
fn rebase(sys: &System, mut s: State, tp_old: f64, tp_new: f64) -> State {
    let mut phase = s.time.phase * (tp_new / tp_old);
    let mut period = 0;
    if phase.partial_cmp(&tp_new) != Some(std::cmp::Ordering::Less) {
        phase = 0.0;
        period = 1;
    }
    s.time = Time { period, phase };
    let c = &sys.contact;
    let xc = s.y[c.dof];
    let on_sigma = s.contact == ContactState::Site1 && xc == c.gap1;
    if !on_sigma {
        s.contact = ContactState::of_displacement(xc, c.gap1, c.gap2);
    }
    s
}

/// Compute the kept points of one parameter value. Returns the point and the final state with
/// its forcing period (for `follow`).
fn sweep_point(
    cfg: &ModelConfig,
    base: Option<&System>,
    t: &DiagramTask,
    param: &Param,
    i: usize,
    start: Option<(State, f64)>,
) -> (DiagramPoint, Option<(State, f64)>) {
    let value = t.value(i);
    let mut point = DiagramPoint {
        index: i,
        param: value,
        v: Vec::new(),
        x: Vec::new(),
        period: None,
        note: None,
    };
    let omega = t.omega.unwrap_or(value);
    let built;
    let (sys, w) = match (base, with_param(cfg, omega, param, value)) {
        (Some(s), Ok((_, w))) => (s, w),
        (None, Ok((c, w))) => match c.build() {
            Ok(s) => {
                built = s;
                (&built, w)
            }
            Err(e) => {
                point.note = Some(e.to_string());
                return (point, start);
            }
        },
        (_, Err(e)) => {
            point.note = Some(e.to_string());
            return (point, start);
        }
    };
    let mut map = match PoincareMap::new(sys, w, t.section) {
        Ok(m) => m,
        Err(e) => {
            point.note = Some(e.to_string());
            return (point, start);
        }
    };
    let tp = map.period();
    let mut st = match start {
        Some((s, tp_old)) => rebase(sys, s, tp_old, tp),
        None => State::at_rest(sys),
    };
    let (c, n) = (sys.contact.dof, sys.ndof());
    let mut taus = Vec::with_capacity(t.keep);
    point.v.reserve_exact(t.keep);
    if t.section == SectionKind::Stroboscopic {
        point.x.reserve_exact(t.keep);
    }
    let mut run = || -> Result<(), crate::poincare::PoincareError> {
        map.to_section(&mut st)?;
        map.iterate(&mut st, t.transient, false, |_| {})?;
        for _ in 0..t.keep {
            map.iterate(&mut st, 1, false, |_| {})?;
            point.v.push(st.y[n + c]);
            if t.section == SectionKind::Stroboscopic {
                point.x.push(st.y[c]);
            }
            taus.push(st.time.tau(tp));
        }
        Ok(())
    };
    if let Err(e) = run() {
        point.note = Some(e.to_string());
    }
    if point.note.is_none() {
        point.period = detect_period(&point.v, &point.x, &taus, tp, PERIOD_TOL);
    }
    (point, Some((st, tp)))
}

/// Run the `diagram` task (the shard it names), calling `progress` once per parameter value
/// done (from worker threads).
///
/// # Errors
/// Bad input ([`SceneError`]); failures at single parameter values are not errors but notes
/// on their points.
pub fn run_diagram(
    cfg: &ModelConfig,
    t: &DiagramTask,
    progress: &(dyn Fn() + Sync),
) -> Result<DiagramDoc, crate::Error> {
    t.validate_for(cfg)?;
    let shard = t.shard()?;
    let param = Param::parse(&t.param)?;
    // The system does not depend on omega: build it once for an omega sweep.
    let base = if param == Param::Omega {
        Some(cfg.build()?)
    } else {
        None
    };
    let indices: Vec<usize> = (0..t.steps).filter(|&i| shard.holds(i)).collect();
    // The checked start state of the first value (bad input is an error, not a note).
    let start = match &t.initial {
        None => None,
        Some(init) => {
            let omega = t.omega.unwrap_or(t.value(0));
            let built;
            let sys0 = match &base {
                Some(s) => s,
                None => {
                    built = with_param(cfg, omega, &param, t.value(0))?.0.build()?;
                    &built
                }
            };
            let st = initial_state_for(cfg, sys0, omega, Some(init))?;
            Some((st, std::f64::consts::TAU / omega))
        }
    };
    let compute = || -> Vec<DiagramPoint> {
        if t.follow {
            let mut state = start.clone();
            let mut out = Vec::with_capacity(indices.len());
            for &i in &indices {
                let (p, s) = sweep_point(cfg, base.as_ref(), t, &param, i, state.take());
                state = s;
                out.push(p);
                progress();
            }
            out
        } else {
            indices
                .par_iter()
                .map(|&i| {
                    let s0 = if i == 0 { start.clone() } else { None };
                    let p = sweep_point(cfg, base.as_ref(), t, &param, i, s0).0;
                    progress();
                    p
                })
                .collect()
        }
    };
    let points = match t.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| {
                bad(
                    "threads",
                    n,
                    format!("a thread count the system can start ({e})"),
                )
            })?
            .install(compute),
        None => compute(),
    };
    Ok(DiagramDoc {
        format: DIAGRAM_FORMAT.into(),
        version: DIAGRAM_VERSION,
        sweep: sweep_meta(cfg, t),
        shard,
        points,
    })
}

/// The [`SweepMeta`] of a task on a model.
pub fn sweep_meta(cfg: &ModelConfig, t: &DiagramTask) -> SweepMeta {
    SweepMeta {
        param: t.param.clone(),
        from: t.from,
        to: t.to,
        steps: t.steps,
        omega: if t.param == "omega" { None } else { t.omega },
        section: t.section,
        transient: t.transient,
        keep: t.keep,
        follow: t.follow,
        initial: t.initial.clone(),
        model_hash: model_hash(cfg),
        model: *cfg,
    }
}

/// Join the shards of one sweep into the document of the whole sweep (shard `1/1`).
///
/// Checks that every document is a diagram document of the same sweep ([`SweepMeta`] equal,
/// model hash included), that they are parts of the same `N`, that each `K` in `1..=N` appears
/// exactly once and that each holds exactly its indices. `docs` pairs each document with its
/// file name (for messages). Without `follow` the result is bit for bit the unsharded sweep's.
///
/// # Errors
/// [`SceneError::InvalidValue`] with key `merge` naming the file and what is wrong.
pub fn merge_diagrams(docs: &[(String, DiagramDoc)]) -> Result<DiagramDoc, SceneError> {
    let Some((name0, first)) = docs.first() else {
        return Err(bad("merge", "no files", "one or more diagram documents"));
    };
    let n = first.shard.n;
    let mut seen = vec![None::<&str>; n];
    for (name, d) in docs {
        if d.format != DIAGRAM_FORMAT || d.version != DIAGRAM_VERSION {
            return Err(bad(
                "merge",
                name,
                format!("a {DIAGRAM_FORMAT} document of version {DIAGRAM_VERSION}"),
            ));
        }
        if d.sweep != first.sweep {
            return Err(bad("merge", name, format!("a shard of the same sweep as {name0} (param, range, steps, section, transient, keep, follow and model hash {} must agree)", first.sweep.model_hash)));
        }
        if d.shard.n != n || d.shard.k == 0 || d.shard.k > n {
            return Err(bad(
                "merge",
                name,
                format!(
                    "a shard K/{n} like {name0} (found {}/{})",
                    d.shard.k, d.shard.n
                ),
            ));
        }
        if let Some(other) = seen[d.shard.k - 1] {
            return Err(bad(
                "merge",
                name,
                format!("shard {}/{n} only once (also in {other})", d.shard.k),
            ));
        }
        seen[d.shard.k - 1] = Some(name);
        let expect: Vec<usize> = (0..first.sweep.steps)
            .filter(|&i| d.shard.holds(i))
            .collect();
        let got: Vec<usize> = d.points.iter().map(|p| p.index).collect();
        if got != expect {
            return Err(bad(
                "merge",
                name,
                format!(
                    "the {} points of shard {}/{n} in index order (found {})",
                    expect.len(),
                    d.shard.k,
                    got.len()
                ),
            ));
        }
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| format!("{}/{n}", k + 1))
        .collect();
    if !missing.is_empty() {
        return Err(bad(
            "merge",
            format!("{} file(s)", docs.len()),
            format!("all {n} shards (missing {})", missing.join(", ")),
        ));
    }
    let mut points: Vec<DiagramPoint> = docs
        .iter()
        .flat_map(|(_, d)| d.points.iter().cloned())
        .collect();
    points.sort_by_key(|p| p.index);
    Ok(DiagramDoc {
        format: DIAGRAM_FORMAT.into(),
        version: DIAGRAM_VERSION,
        sweep: first.sweep.clone(),
        shard: Shard::WHOLE,
        points,
    })
}

/// A run of consecutive parameter values whose kept points are periodic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// First parameter value of the run.
    pub from: f64,
    /// Last parameter value of the run.
    pub to: f64,
    /// Number of values in the run.
    pub count: usize,
    /// The distinct periods met, `(iterates, forcing periods)`, by first appearance.
    pub periods: Vec<(usize, u64)>,
}

/// The periodic windows of a whole sweep: maximal runs of consecutive indices with a period,
/// at least `min_count` values long.
pub fn periodic_windows(doc: &DiagramDoc, min_count: usize) -> Vec<Window> {
    let mut out: Vec<Window> = Vec::new();
    let mut last: Option<usize> = None;
    for p in &doc.points {
        match p.period {
            Some(per) => {
                let key = (per.iterates, per.forcing_periods);
                match (out.last_mut(), last) {
                    (Some(w), Some(l)) if l + doc.shard.n == p.index => {
                        w.to = p.param;
                        w.count += 1;
                        if !w.periods.contains(&key) {
                            w.periods.push(key);
                        }
                    }
                    _ => out.push(Window {
                        from: p.param,
                        to: p.param,
                        count: 1,
                        periods: vec![key],
                    }),
                }
                last = Some(p.index);
            }
            None => last = None,
        }
    }
    out.retain(|w| w.count >= min_count.max(1));
    out
}

/// CSV of the kept points: `index,param,iterate,v` (Sigma) or `index,param,iterate,x,v`
/// (Sigma_t), shortest round-trip decimal numbers.
pub fn diagram_csv(doc: &DiagramDoc) -> String {
    use std::fmt::Write;
    let time = doc.sweep.section == SectionKind::Stroboscopic;
    let mut s = String::from(if time {
        "index,param,iterate,x,v\n"
    } else {
        "index,param,iterate,v\n"
    });
    for p in &doc.points {
        for (j, v) in p.v.iter().enumerate() {
            let _ = match p.x.get(j) {
                Some(x) if time => writeln!(s, "{},{},{},{},{}", p.index, p.param, j, x, v),
                _ => writeln!(s, "{},{},{},{}", p.index, p.param, j, v),
            };
        }
    }
    s
}

/// The diagram figure: every kept `v` against the parameter (Fig. 2).
pub fn diagram_figure(doc: &DiagramDoc) -> Figure {
    let pts: Vec<(f64, f64)> = doc
        .points
        .iter()
        .flat_map(|p| p.v.iter().map(move |&v| (p.param, v)))
        .collect();
    let sw = &doc.sweep;
    let (sec, ylabel) = match sw.section {
        SectionKind::Impact => ("impact section Sigma", "v (impact velocity at x = +x1)"),
        SectionKind::Stroboscopic => (
            "time section Sigma_t",
            "v (contact-node velocity on Sigma_t)",
        ),
    };
    let mut title = format!(
        "{} vs {}: last {} of {} iterates ({sec})",
        if sw.section == SectionKind::Impact {
            "Impact velocity"
        } else {
            "Velocity"
        },
        sw.param,
        sw.keep,
        sw.keep + sw.transient
    );
    if doc.shard != Shard::WHOLE {
        title.push_str(&format!(", shard {}/{}", doc.shard.k, doc.shard.n));
    }
    Figure::new(
        title,
        sw.param.clone(),
        ylabel,
        vec![Series {
            points: pts,
            style: Style::Points,
            color: 0,
            label: String::new(),
        }],
    )
}

// ---------------------------------------------------------------------------------------------
// Trajectory
// ---------------------------------------------------------------------------------------------

/// What a trajectory figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// Phase portrait: `v` against `x` of the contact node (Figs. 3, 4, 11, 16).
    #[default]
    Phase,
    /// Time history: `x` against `tau` (Fig. 5).
    Time,
}

fn default_spp() -> u32 {
    200
}
fn default_follow_steps() -> usize {
    20
}

/// `trajectory`: the contact node's `x` and `v` over `periods` forcing periods after a
/// transient of `transient` periods from rest, for one or several curves (omegas, or values of
/// a model key at one omega).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryTask {
    /// Forcing frequencies, one curve each (or exactly one when `values` is given).
    pub omega: Vec<f64>,
    /// A model key varied between curves (with `values`), e.g. `contact.gap1` (Fig. 16).
    #[serde(default)]
    pub param: Option<String>,
    /// Values of `param`, one curve each.
    #[serde(default)]
    pub values: Vec<f64>,
    /// Forcing periods recorded, `1..=1000000`.
    pub periods: u64,
    /// Forcing periods discarded first (default 0), `0..=100000000`.
    #[serde(default)]
    pub transient: u64,
    /// Samples per forcing period (default 200), `1..=100000`; every contact switch is added.
    #[serde(default = "default_spp")]
    pub samples_per_period: u32,
    /// Record only the stroboscopic points `tau = 0 mod T` (Sigma_t, Fig. 10), drawn as circles.
    #[serde(default)]
    pub strobe: bool,
    /// Phase portrait (default) or time history.
    #[serde(default)]
    pub plot: PlotKind,
    /// Axis ranges `[h0, h1, v0, v1]`: `x0, x1, v0, v1` of a phase portrait (zoom, Fig. 4),
    /// `tau0, tau1, x0, x1` of a time history. The CSV holds all points.
    #[serde(default)]
    pub window: Option<[f64; 4]>,
    /// Reach the attractor by a ramp in omega (default `None`: from rest at omega): start from
    /// rest at `follow_from`, integrate `transient` periods at each of `follow_steps` omegas
    /// evenly from `follow_from` to the curve's omega, each from the previous final state (the
    /// forcing phase angle kept). Selects the branch a slow sweep follows where attractors
    /// coexist (the period-one branch of the default beam in 6.42-6.5112, up to its cyclic
    /// fold, where from rest the motion falls on a chaotic attractor). Not with `param`.
    #[serde(default)]
    pub follow_from: Option<f64>,
    /// Number of omegas of the ramp, `2..=10000` (default 20).
    #[serde(default = "default_follow_steps")]
    pub follow_steps: usize,
    /// Draw the mirror image `x -> -x, v -> -v` (the mirror orbit, Fig. 11b; exact by the
    /// symmetry of the two-sided stops when `gap1 = gap2`) instead of the computed curve.
    #[serde(default)]
    pub mirror: bool,
    /// Write the points (`curve,omega,value,tau,x,v`) here.
    #[serde(default)]
    pub csv: Option<String>,
    /// Write the figure here.
    #[serde(default)]
    pub svg: Option<String>,
}

impl TrajectoryTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_inner(None)
    }

    /// Check the task's values and that the model accepts every value of `param`.
    ///
    /// # Errors
    /// As [`TrajectoryTask::validate`].
    pub fn validate_for(&self, cfg: &ModelConfig) -> Result<(), SceneError> {
        self.validate_inner(Some(cfg))
    }

    fn validate_inner(&self, cfg: Option<&ModelConfig>) -> Result<(), SceneError> {
        if self.omega.is_empty() || self.omega.len() > 16 {
            return Err(bad(
                "omega",
                format!("{} value(s)", self.omega.len()),
                "1 to 16 forcing frequencies",
            ));
        }
        for &w in &self.omega {
            check_positive("omega", w)?;
        }
        match &self.param {
            Some(p) => {
                if self.omega.len() != 1 {
                    return Err(bad(
                        "omega",
                        format!("{} value(s)", self.omega.len()),
                        "exactly one forcing frequency when param is given",
                    ));
                }
                if self.values.is_empty() || self.values.len() > 16 {
                    return Err(bad(
                        "values",
                        format!("{} value(s)", self.values.len()),
                        format!("1 to 16 values of {p}"),
                    ));
                }
                if p == "omega" {
                    return Err(bad(
                        "param",
                        p,
                        "a model key (give several omegas with omega instead)",
                    ));
                }
                let vals: Vec<(&str, f64)> = self.values.iter().map(|&v| ("values", v)).collect();
                check_param(cfg, p, Some(self.omega[0]), &vals)?;
            }
            None => {
                if !self.values.is_empty() {
                    return Err(bad(
                        "values",
                        format!("{} value(s)", self.values.len()),
                        "none unless param is given",
                    ));
                }
            }
        }
        if !(1..=1_000_000).contains(&self.periods) {
            return Err(bad("periods", self.periods, "an integer in 1..=1000000"));
        }
        if self.transient > 100_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=100000000",
            ));
        }
        if !(1..=100_000).contains(&self.samples_per_period) {
            return Err(bad(
                "samples_per_period",
                self.samples_per_period,
                "an integer in 1..=100000",
            ));
        }
        if !self.strobe && self.periods * self.samples_per_period as u64 > 20_000_000 {
            return Err(bad("periods", self.periods, format!("at most 2e7 samples: periods * samples_per_period <= 20000000 (samples_per_period = {})", self.samples_per_period)));
        }
        if let Some(w0) = self.follow_from {
            check_positive("follow_from", w0)?;
            if self.param.is_some() {
                return Err(bad(
                    "follow_from",
                    w0,
                    "absent when param is given (the ramp is in omega)",
                ));
            }
        }
        if !(2..=10_000).contains(&self.follow_steps) {
            return Err(bad(
                "follow_steps",
                self.follow_steps,
                "an integer in 2..=10000",
            ));
        }
        if let Some(w) = self.window {
            if !(w.iter().all(|z| z.is_finite()) && w[1] > w[0] && w[3] > w[2]) {
                return Err(bad(
                    "window",
                    format!("{},{},{},{}", w[0], w[1], w[2], w[3]),
                    "four finite numbers h0,h1,v0,v1 with h0 < h1 and v0 < v1",
                ));
            }
        }
        Ok(())
    }
}

/// One curve of a trajectory.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Forcing frequency.
    pub omega: f64,
    /// The value of the varied model key, if any.
    pub value: Option<f64>,
    /// Legend label.
    pub label: String,
    /// Sample times tau.
    pub tau: Vec<f64>,
    /// Contact-node displacement `x_c` (units of X0).
    pub x: Vec<f64>,
    /// Contact-node velocity `v_c = dx_c / dtau`.
    pub v: Vec<f64>,
    /// Impact velocities on Sigma (site 1) over the recorded periods.
    pub section_velocities: Vec<f64>,
    /// The state at the end (usable as an `initial` state of `orbit`, `continue`, `simulate`;
    /// not mirrored).
    pub final_state: StateReport,
}

/// Report of the `trajectory` task.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectoryReport {
    /// The curves (points not serialized; see the CSV).
    pub curves: Vec<CurveSummary>,
    /// The full curves (not serialized).
    #[serde(skip)]
    pub data: Vec<Curve>,
    /// SVG text (written by the caller).
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text (written by the caller).
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Summary of one curve in the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct CurveSummary {
    /// Forcing frequency.
    pub omega: f64,
    /// Value of the varied key.
    pub value: Option<f64>,
    /// Number of points.
    pub points: usize,
    /// Range of `x`.
    pub x_range: [f64; 2],
    /// Range of `v`.
    pub v_range: [f64; 2],
    /// Distinct impact velocities on Sigma (rounded to 1e-6 relative), at most 16.
    pub section_velocities: Vec<f64>,
    /// Impacts on Sigma over the recorded periods.
    pub impacts: usize,
    /// The state at the end of the curve (an `initial` state for `orbit`, `continue`,
    /// `simulate`: e.g. the period-one orbit past the point where from rest falls on chaos).
    #[serde(rename = "final")]
    pub final_state: StateReport,
}

/// Integrate one curve: transient, then samples (or stroboscopic points) and every switch.
/// `(tau, x, v, impact velocities on Sigma, final state)` of one curve.
type CurveData = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, StateReport);

fn trajectory_curve(
    cfg: &ModelConfig,
    omega: f64,
    t: &TrajectoryTask,
) -> Result<CurveData, crate::Error> {
    let sys = cfg.build()?;
    let mut integ = ExactIntegrator::new(&sys, omega)?;
    let tp = integ.period();
    let mut st = initial_state_for(cfg, &sys, omega, None)?;
    let (c, n) = (sys.contact.dof, sys.ndof());
    if let Some(w0) = t.follow_from {
        let steps = t.follow_steps.max(2);
        let mut tp_old = std::f64::consts::TAU / w0;
        for j in 0..steps - 1 {
            let wj = w0 + (omega - w0) * j as f64 / (steps - 1) as f64;
            let mut ig = ExactIntegrator::new(&sys, wj)?;
            st = rebase(&sys, st, tp_old, ig.period());
            let until = Time::period_start(st.time.period + t.transient);
            run_until(&mut ig, &mut st, until, |_, _| {})?;
            tp_old = ig.period();
        }
        st = rebase(&sys, st, tp_old, tp);
    }
    let until = Time::period_start(st.time.period + t.transient);
    run_until(&mut integ, &mut st, until, |_, _| {})?;
    let base = st.time.period;
    let cap = if t.strobe {
        t.periods as usize + 1
    } else {
        (t.periods * t.samples_per_period as u64) as usize + 1
    };
    let (mut tau, mut x, mut v, mut sec) = (
        Vec::with_capacity(cap),
        Vec::with_capacity(cap),
        Vec::with_capacity(cap),
        Vec::new(),
    );
    let push = |s: &State, tau: &mut Vec<f64>, x: &mut Vec<f64>, v: &mut Vec<f64>| {
        tau.push(s.time.tau(tp));
        x.push(s.y[c]);
        v.push(s.y[n + c]);
    };
    push(&st, &mut tau, &mut x, &mut v);
    let m = if t.strobe {
        1
    } else {
        t.samples_per_period as u64
    };
    for target in crate::integrate::sample_times(base, t.periods, m, tp) {
        if target <= st.time {
            continue;
        }
        run_until(&mut integ, &mut st, target, |e, s| {
            // Impacts on Sigma of the curve drawn: of the mirror image, the site-2 impacts.
            let on_sigma = if t.mirror {
                e.site == 2 && e.kind == crate::integrate::EventKind::Enter
            } else {
                e.is_impact_section()
            };
            if on_sigma {
                sec.push(if t.mirror { -e.v } else { e.v });
            }
            if !t.strobe {
                push(s, &mut tau, &mut x, &mut v);
            }
        })?;
        push(&st, &mut tau, &mut x, &mut v);
    }
    if t.mirror {
        x.iter_mut().for_each(|z| *z = -*z);
        v.iter_mut().for_each(|z| *z = -*z);
    }
    Ok((tau, x, v, sec, StateReport::of(&st, tp)))
}

fn range(s: &[f64]) -> [f64; 2] {
    s.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |r, &a| {
        [r[0].min(a), r[1].max(a)]
    })
}

fn distinct(vals: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &v in vals {
        if !out
            .iter()
            .any(|&u| (u - v).abs() <= 1e-6 * u.abs().max(v.abs()).max(1e-12))
        {
            out.push(v);
            if out.len() >= 16 {
                break;
            }
        }
    }
    out
}

/// Run the `trajectory` task; curves are computed in parallel (one thread each).
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_trajectory(
    cfg: &ModelConfig,
    t: &TrajectoryTask,
) -> Result<TrajectoryReport, crate::Error> {
    t.validate_for(cfg)?;
    let specs: Vec<(ModelConfig, f64, Option<f64>, String)> = match &t.param {
        Some(p) => {
            let par = Param::parse(p)?;
            t.values
                .iter()
                .map(|&val| {
                    with_param(cfg, t.omega[0], &par, val)
                        .map(|(c, w)| (c, w, Some(val), format!("{p} = {val}")))
                })
                .collect::<Result<_, _>>()?
        }
        None => t
            .omega
            .iter()
            .map(|&w| (*cfg, w, None, format!("omega = {w}")))
            .collect(),
    };
    let data: Vec<Curve> = specs
        .par_iter()
        .map(|(c, w, val, label)| {
            trajectory_curve(c, *w, t).map(|(tau, x, v, sec, fin)| Curve {
                omega: *w,
                value: *val,
                label: label.clone(),
                tau,
                x,
                v,
                section_velocities: sec,
                final_state: fin,
            })
        })
        .collect::<Result<_, _>>()?;
    let curves = data
        .iter()
        .map(|cv| CurveSummary {
            omega: cv.omega,
            value: cv.value,
            points: cv.x.len(),
            x_range: range(&cv.x),
            v_range: range(&cv.v),
            section_velocities: distinct(&cv.section_velocities),
            impacts: cv.section_velocities.len(),
            final_state: cv.final_state.clone(),
        })
        .collect();
    let svg = match &t.svg {
        Some(_) => Some(
            crate::plot::render_svg(&trajectory_figure(&data, t)).map_err(|e| SceneError::Io {
                path: "svg".into(),
                message: e,
            })?,
        ),
        None => None,
    };
    let csv = t.csv.as_ref().map(|_| trajectory_csv(&data));
    Ok(TrajectoryReport {
        curves,
        data,
        svg,
        csv,
    })
}

/// CSV of the curves: `curve,omega,value,tau,x,v` (value empty when no key is varied).
pub fn trajectory_csv(data: &[Curve]) -> String {
    use std::fmt::Write;
    let mut s = String::from("curve,omega,value,tau,x,v\n");
    for (i, cv) in data.iter().enumerate() {
        let val = cv.value.map(|v| v.to_string()).unwrap_or_default();
        for j in 0..cv.x.len() {
            let _ = writeln!(
                s,
                "{i},{},{val},{:.12},{:.12e},{:.12e}",
                cv.omega, cv.tau[j], cv.x[j], cv.v[j]
            );
        }
    }
    s
}

/// Line styles of successive curves: the paper's solid, dotted, broken.
pub const CURVE_STYLES: [Style; 3] = [Style::Solid, Style::Dotted, Style::Dashed];

/// The trajectory figure: phase portrait, time history or stroboscopic cloud.
pub fn trajectory_figure(data: &[Curve], t: &TrajectoryTask) -> Figure {
    let series = data
        .iter()
        .enumerate()
        .map(|(i, cv)| {
            let points: Vec<(f64, f64)> = match t.plot {
                PlotKind::Phase => cv.x.iter().zip(&cv.v).map(|(&x, &v)| (x, v)).collect(),
                PlotKind::Time => cv.tau.iter().zip(&cv.x).map(|(&a, &x)| (a, x)).collect(),
            };
            let style = if t.strobe {
                Style::Circles
            } else {
                CURVE_STYLES[i % 3]
            };
            let color = if t.strobe { i % 5 } else { (i / 3) % 5 };
            let label = if data.len() > 1 {
                cv.label.clone()
            } else {
                String::new()
            };
            Series {
                points,
                style,
                color,
                label,
            }
        })
        .collect();
    let what = match (t.strobe, t.plot) {
        (true, PlotKind::Phase) => {
            format!("Stroboscopic points on Sigma_t ({} periods)", t.periods)
        }
        (true, PlotKind::Time) => "Contact-node x on Sigma_t vs tau".to_string(),
        (false, PlotKind::Phase) => "Phase portrait of the contact node".to_string(),
        (false, PlotKind::Time) => "Contact-node displacement vs time".to_string(),
    };
    let labels: Vec<&str> = data.iter().map(|c| c.label.as_str()).collect();
    let mut title = format!("{what}, {}", labels.join(", "));
    if t.mirror {
        title.push_str(" (mirror image)");
    }
    let (xl, yl) = match t.plot {
        PlotKind::Phase => (
            "x (contact-node displacement, units of X0)",
            "v (contact-node velocity dx/dtau)",
        ),
        PlotKind::Time => (
            "tau (dimensionless time omega0 t)",
            "x (contact-node displacement, units of X0)",
        ),
    };
    let mut f = Figure::new(title, xl, yl, series);
    if let Some(w) = t.window {
        f.x_range = Some((w[0], w[1]));
        f.y_range = Some((w[2], w[3]));
    }
    f
}

// ---------------------------------------------------------------------------------------------
// PSD
// ---------------------------------------------------------------------------------------------

/// A one-sided power spectral density.
#[derive(Debug, Clone, Serialize)]
pub struct Psd {
    /// Dimensionless angular frequencies `nu_k = 2 pi k / (N dtau)`, `k = 0..=N/2`, in units of
    /// omega0 (the forcing appears at `nu = omega`).
    pub frequency: Vec<f64>,
    /// Power per unit of `nu` (units of X0^2 per unit of dimensionless angular frequency).
    pub power: Vec<f64>,
    /// Bin width `dnu = 2 pi / (N dtau)`.
    pub dnu: f64,
    /// Mean square of the windowed, mean-removed signal, `sum (w x)^2 / sum w^2`.
    pub mean_square: f64,
    /// `sum_k power_k dnu`: equals `mean_square` to round-off (Parseval).
    pub integrated: f64,
    /// The removed mean of the signal.
    pub mean: f64,
}

/// Displacement PSD of samples `x` spaced `dtau`: mean removed, Hann window
/// `w_n = sin^2(pi n / N)` (periodic form), real FFT `X_k`, one-sided
/// `P_k = s_k dtau |X_k|^2 / (2 pi sum w^2)`, `s_k = 2` except `s_0 = s_{N/2} = 1`.
/// With this normalization `sum_k P_k dnu = sum (w x)^2 / sum w^2` exactly (Parseval), which for
/// a sine of amplitude A spread over its peak bins gives the power A^2 / 2.
///
/// # Errors
/// [`SceneError::InvalidValue`] for fewer than 4 samples, non-finite samples or `dtau <= 0`.
pub fn psd(x: &[f64], dtau: f64) -> Result<Psd, SceneError> {
    let n = x.len();
    if n < 4 {
        return Err(bad("samples", n, "at least 4 samples"));
    }
    if !(dtau.is_finite() && dtau > 0.0) {
        return Err(bad("dtau", dtau, "a finite number > 0"));
    }
    if x.iter().any(|z| !z.is_finite()) {
        return Err(bad("samples", "non-finite", "finite samples"));
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|i| (std::f64::consts::PI * i as f64 / n as f64).sin().powi(2))
        .collect();
    let sw2: f64 = w.iter().map(|a| a * a).sum();
    let mut input: Vec<f64> = x.iter().zip(&w).map(|(a, b)| (a - mean) * b).collect();
    let msq = input.iter().map(|a| a * a).sum::<f64>() / sw2;
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(n);
    let mut spec = r2c.make_output_vec();
    r2c.process(&mut input, &mut spec)
        .map_err(|e| bad("samples", n, format!("a length the FFT accepts ({e})")))?;
    let dnu = std::f64::consts::TAU / (n as f64 * dtau);
    let c = dtau / (std::f64::consts::TAU * sw2);
    let power: Vec<f64> = spec
        .iter()
        .enumerate()
        .map(|(k, z)| {
            // One-sided: the bins k and N - k are folded, except k = 0 and (even N) k = N/2.
            let s = if k == 0 || (n % 2 == 0 && k == n / 2) {
                1.0
            } else {
                2.0
            };
            s * c * z.norm_sqr()
        })
        .collect();
    let integrated = power.iter().sum::<f64>() * dnu;
    let frequency = (0..power.len()).map(|k| k as f64 * dnu).collect();
    Ok(Psd {
        frequency,
        power,
        dnu,
        mean_square: msq,
        integrated,
        mean,
    })
}

fn default_psd_spp() -> u32 {
    64
}
fn default_psd_transient() -> u64 {
    500
}

/// `psd`: the displacement PSD of the contact node at `omega` over `periods` periods after a
/// transient (Fig. 6).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PsdTask {
    /// Forcing frequency (> 0).
    pub omega: f64,
    /// Forcing periods analysed, `4..=1000000`.
    pub periods: u64,
    /// Forcing periods discarded first (default 500).
    #[serde(default = "default_psd_transient")]
    pub transient: u64,
    /// Samples per forcing period (default 64, Nyquist frequency `samples_per_period * omega / 2`),
    /// `2..=4096`.
    #[serde(default = "default_psd_spp")]
    pub samples_per_period: u32,
    /// Upper end of the plotted frequency axis (default 10 omega; the CSV has all bins).
    #[serde(default)]
    pub max_frequency: Option<f64>,
    /// Write `frequency,psd` here.
    #[serde(default)]
    pub csv: Option<String>,
    /// Write the figure (log PSD axis) here.
    #[serde(default)]
    pub svg: Option<String>,
}

impl PsdTask {
    /// Check the task's values.
    ///
    /// # Errors
    /// [`SceneError::InvalidValue`] naming the field.
    pub fn validate(&self) -> Result<(), SceneError> {
        check_positive("omega", self.omega)?;
        if !(4..=1_000_000).contains(&self.periods) {
            return Err(bad("periods", self.periods, "an integer in 4..=1000000"));
        }
        if self.transient > 100_000_000 {
            return Err(bad(
                "transient",
                self.transient,
                "an integer in 0..=100000000",
            ));
        }
        if !(2..=4096).contains(&self.samples_per_period) {
            return Err(bad(
                "samples_per_period",
                self.samples_per_period,
                "an integer in 2..=4096",
            ));
        }
        if self.periods * self.samples_per_period as u64 > 50_000_000 {
            return Err(bad(
                "periods",
                self.periods,
                "at most 5e7 samples (periods * samples_per_period)",
            ));
        }
        if let Some(f) = self.max_frequency {
            check_positive("max_frequency", f)?;
        }
        Ok(())
    }
}

/// A local maximum of the PSD.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Peak {
    /// Frequency (units of omega0).
    pub frequency: f64,
    /// Frequency over omega (harmonic number for a periodic response).
    pub over_omega: f64,
    /// PSD value at the peak.
    pub power: f64,
}

/// Report of the `psd` task.
#[derive(Debug, Clone, Serialize)]
pub struct PsdReport {
    /// Forcing frequency.
    pub omega: f64,
    /// Number of samples N.
    pub samples: usize,
    /// Sample spacing in tau (`T / samples_per_period`).
    pub dtau: f64,
    /// Frequency resolution `dnu = omega / periods`.
    pub dnu: f64,
    /// Window.
    pub window: &'static str,
    /// Removed mean of `x_c`.
    pub mean: f64,
    /// Mean square of the windowed signal.
    pub mean_square: f64,
    /// `sum PSD dnu` (Parseval: equals `mean_square`).
    pub integrated: f64,
    /// The ten largest local maxima, by decreasing power.
    pub peaks: Vec<Peak>,
    /// The spectrum (not serialized; see the CSV).
    #[serde(skip)]
    pub spectrum: Option<Psd>,
    /// SVG text.
    #[serde(skip)]
    pub svg: Option<String>,
    /// CSV text.
    #[serde(skip)]
    pub csv: Option<String>,
}

/// Run the `psd` task.
///
/// # Errors
/// Bad input or an integration failure.
pub fn run_psd(cfg: &ModelConfig, t: &PsdTask) -> Result<PsdReport, crate::Error> {
    t.validate()?;
    let sys = cfg.build()?;
    let mut integ = ExactIntegrator::new(&sys, t.omega)?;
    let tp = integ.period();
    let mut st = State::at_rest(&sys);
    let c = sys.contact.dof;
    run_until(
        &mut integ,
        &mut st,
        Time::period_start(t.transient),
        |_, _| {},
    )?;
    let m = t.samples_per_period as u64;
    let mut x = Vec::with_capacity((t.periods * m) as usize);
    for k in t.transient..t.transient + t.periods {
        for j in 0..m {
            let target = Time {
                period: k,
                phase: tp * j as f64 / m as f64,
            };
            if target > st.time {
                run_until(&mut integ, &mut st, target, |_, _| {})?;
            }
            x.push(st.y[c]);
        }
    }
    let dtau = tp / m as f64;
    let p = psd(&x, dtau)?;
    let mut peaks: Vec<Peak> = (1..p.power.len() - 1)
        .filter(|&k| p.power[k] > p.power[k - 1] && p.power[k] >= p.power[k + 1])
        .map(|k| Peak {
            frequency: p.frequency[k],
            over_omega: p.frequency[k] / t.omega,
            power: p.power[k],
        })
        .collect();
    peaks.sort_by(|a, b| b.power.total_cmp(&a.power));
    peaks.truncate(10);
    let svg = match &t.svg {
        Some(_) => {
            Some(
                crate::plot::render_svg(&psd_figure(&p, t)).map_err(|e| SceneError::Io {
                    path: "svg".into(),
                    message: e,
                })?,
            )
        }
        None => None,
    };
    let csv = t.csv.as_ref().map(|_| {
        use std::fmt::Write;
        let mut s = String::from("frequency,psd\n");
        for (f, q) in p.frequency.iter().zip(&p.power) {
            let _ = writeln!(s, "{f:.10e},{q:.10e}");
        }
        s
    });
    Ok(PsdReport {
        omega: t.omega,
        samples: x.len(),
        dtau,
        dnu: p.dnu,
        window: "hann",
        mean: p.mean,
        mean_square: p.mean_square,
        integrated: p.integrated,
        peaks,
        spectrum: Some(p),
        svg,
        csv,
    })
}

/// The PSD figure: log PSD against frequency in units of omega0 (Fig. 6).
pub fn psd_figure(p: &Psd, t: &PsdTask) -> Figure {
    let fmax = t.max_frequency.unwrap_or(10.0 * t.omega);
    let pts: Vec<(f64, f64)> = p
        .frequency
        .iter()
        .zip(&p.power)
        .filter(|(f, _)| **f > 0.0 && **f <= fmax)
        .map(|(&f, &q)| (f, q))
        .collect();
    let mut fig = Figure::new(
        format!(
            "Displacement PSD of the contact node, omega = {} ({} periods, Hann window)",
            t.omega, t.periods
        ),
        "frequency / omega0 (dimensionless angular frequency, like omega)",
        "PSD of x (X0^2 per unit frequency)",
        vec![Series {
            points: pts,
            style: Style::Solid,
            color: 0,
            label: String::new(),
        }],
    );
    fig.log_y = true;
    fig.x_range = Some((0.0, fmax));
    fig
}
