//! The brute-force parameter sweep behind the bifurcation diagrams (paper Fig. 2, "for each
//! omega, 200 consecutive impact velocities ... the last of 1000 iterates of the return map,
//! eq. (3)") and the calibration's second stage.
//!
//! For each parameter value `p_i = from + (to - from) i / (steps - 1)` the Poincaré map is
//! iterated `transient` times and the next `keep` section points are kept (impact velocity `v`
//! on Sigma, eq. 2; contact-node `x` and `v` on Sigma_t, eq. 14). Parallel over the values
//! (rayon), shardable (`K/N`, interleaved), output independent of the thread count. The period
//! detector ([`detect_period`]) and the periodic windows ([`periodic_windows`]) read the kept
//! points. The scene task that wraps this (settings, data document, merge) is
//! `scene::diagram`.

use crate::continuation::{with_param, Param};
use crate::integrate::{State, Time};
use crate::model::{FaceId, ModelConfig, System};
use crate::poincare::{PoincareMap, Section, SectionKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub mod parts;

/// Relative tolerance of the period detector (see [`detect_period`]).
pub const PERIOD_TOL: f64 = 1e-6;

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

    /// Parse `K/N`; `None` unless `1 <= K <= N <= 10000` (the scene layer turns that into
    /// its error naming `shard`).
    pub fn parse(s: &str) -> Option<Shard> {
        let (k, n) = s.split_once('/')?;
        let k: usize = k.trim().parse().ok()?;
        let n: usize = n.trim().parse().ok()?;
        if k == 0 || n == 0 || k > n || n > 10_000 {
            return None;
        }
        Some(Shard { k, n })
    }

    /// True when parameter index `i` belongs to this shard.
    pub fn holds(&self, i: usize) -> bool {
        i % self.n == self.k - 1
    }
}

/// Parameter value `i` of a sweep of `steps` values over `[from, to]`:
/// `from + (to - from) i / (steps - 1)` (`from` for `steps <= 1`).
pub fn value(from: f64, to: f64, steps: usize, i: usize) -> f64 {
    if steps <= 1 {
        from
    } else {
        from + (to - from) * (i as f64) / ((steps - 1) as f64)
    }
}

/// What one sweep computes (the numerical part of the `diagram` task).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The swept parameter.
    pub param: Param,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values.
    pub steps: usize,
    /// Forcing frequency when the parameter is not omega.
    pub omega: Option<f64>,
    /// Map iterates discarded per value.
    pub transient: usize,
    /// Map iterates kept per value.
    pub keep: usize,
    /// The section.
    pub section: SectionKind,
    /// The face of an impact section, and the site whose dof the kept points record (`None`:
    /// the model's reference face, the paper's site 1).
    pub face: Option<FaceId>,
    /// Start each value from the previous value's final state (sequential within the shard).
    pub follow: bool,
    /// The part of the sweep computed.
    pub shard: Shard,
    /// Worker threads (`None`: rayon's default pool).
    pub threads: Option<usize>,
}

impl Sweep {
    /// Parameter value `i` ([`value`]).
    pub fn value(&self, i: usize) -> f64 {
        value(self.from, self.to, self.steps, i)
    }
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

/// FNV-1a 64-bit hash of the model's canonical JSON (serde field order), as 16 hex digits.
pub fn model_hash(cfg: &ModelConfig) -> String {
    parts::fnv1a_hex(&serde_json::to_string(cfg).unwrap_or_default())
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
/// reset to 0, the contact state recomputed from the displacements, except that an engaged face
/// whose site lies exactly on its threshold stays engaged (the state lies on that face's impact
/// section).
pub fn rebase(sys: &System, mut s: State, tp_old: f64, tp_new: f64) -> State {
    let mut phase = s.time.phase * (tp_new / tp_old);
    let mut period = 0;
    if phase.partial_cmp(&tp_new) != Some(std::cmp::Ordering::Less) {
        phase = 0.0;
        period = 1;
    }
    s.time = Time { period, phase };
    let mut faces = sys.faces_of(&s.y.as_slice()[..sys.ndof()]);
    for f in s.faces.faces() {
        if sys.face(f).is_some() && s.y[sys.dof(f)] == sys.threshold(f) {
            faces = crate::model::FaceSet(faces.0 | f.bit());
        }
    }
    s.faces = faces;
    s
}

/// Compute the kept points of one parameter value. Returns the point and the final state with
/// its forcing period (for `follow`).
fn sweep_point(
    cfg: &ModelConfig,
    base: Option<&System>,
    t: &Sweep,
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
    let mut map =
        match Section::of(t.section, t.face, sys).and_then(|sec| PoincareMap::on(sys, w, sec)) {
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
    let face = t.face.unwrap_or_else(|| sys.reference_face());
    let (c, n) = (sys.sites.get(face.site).map_or(0, |s| s.dof), sys.ndof());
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

/// Run the sweep (the shard it names) on `cfg`, calling `progress` once per parameter value
/// done (from worker threads). `base` is the system when it does not depend on the parameter
/// (an omega sweep: built once), `start` the checked start state of the first value with its
/// forcing period (`None`: from rest).
///
/// # Errors
/// Only when the thread pool of `threads` cannot be started; failures at single parameter
/// values are not errors but notes on their points.
pub fn run(
    cfg: &ModelConfig,
    t: &Sweep,
    base: Option<&System>,
    start: Option<(State, f64)>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<DiagramPoint>, rayon::ThreadPoolBuildError> {
    let indices: Vec<usize> = (0..t.steps).filter(|&i| t.shard.holds(i)).collect();
    let param = &t.param;
    let compute = || -> Vec<DiagramPoint> {
        if t.follow {
            let mut state = start.clone();
            let mut out = Vec::with_capacity(indices.len());
            for &i in &indices {
                let (p, s) = sweep_point(cfg, base, t, param, i, state.take());
                state = s;
                out.push(p);
                progress();
            }
            out
        } else {
            indices
                .par_iter()
                .map(|&i| {
                    crate::cancel::point();
                    let s0 = if i == 0 { start.clone() } else { None };
                    let p = sweep_point(cfg, base, t, param, i, s0).0;
                    progress();
                    p
                })
                .collect()
        }
    };
    match t.threads {
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()?
            .install(compute)),
        None => Ok(compute()),
    }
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
pub fn periodic_windows(points: &[DiagramPoint], stride: usize, min_count: usize) -> Vec<Window> {
    let mut out: Vec<Window> = Vec::new();
    let mut last: Option<usize> = None;
    for p in points {
        match p.period {
            Some(per) => {
                let key = (per.iterates, per.forcing_periods);
                match (out.last_mut(), last) {
                    (Some(w), Some(l)) if l + stride == p.index => {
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

/// The parts no document held, listed as `"K/N, ..."` (`seen[K - 1]` is empty for part `K` of
/// `N = seen.len()`), or `None` when every part is there: the one "missing shard" check of the
/// diagram, map and calibration merges.
pub fn missing_parts<T>(seen: &[Option<T>]) -> Option<String> {
    let n = seen.len();
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| format!("{}/{n}", k + 1))
        .collect();
    (!missing.is_empty()).then(|| missing.join(", "))
}
