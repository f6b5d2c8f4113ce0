//! Classification of the attractor reached in one cell of a parameter plane, and the
//! two-parameter grid driver behind a period map (`docs/cluster.md`).
//!
//! One cell is a model and a forcing frequency. From a start state (rest, or the final state of
//! the previous cell of the same row when following), the stroboscopic map `P` (Sigma_t, eq. 14)
//! is applied `transient` times, then `iterates` more points `u_0 .. u_{m-1}` are recorded and
//! the attractor is labelled ([`Attractor`]):
//!
//! 1. **Non-impacting** if no contact switch happens in the recorded iterates (the motion is the
//!    linear forced response; the paper's "no impact" region below the grazing curve).
//! 2. **Period k**: the smallest `k <= max_period` with `|u_{i+k} - u_i|_inf <= tol * scale` for
//!    every recorded `i` (`scale = max(1, max |u_i|_inf)`), **confirmed by the multiplier test**:
//!    Newton ([`crate::orbit::solve`]) from the last point gives the fixed point `u*` of `P^k`
//!    and its multipliers; it must be stable (spectral radius `rho < 1`) and the last point must
//!    lie within `tol * scale` of it. A slowly converging focus (`rho` near 1, as the foci of
//!    the s.d.o.f. at omega 4.4, `rho = 0.9929` per impact) can have successive differences below
//!    `tol` while still `|u - u*| ~ |P^k u - u| / (1 - rho)` away; the test catches it, the
//!    iteration is extended (up to `extend` more rounds of `iterates`), and a cell that still
//!    fails is [`Attractor::Undecided`] with the reason. The same test runs when no `k` closes:
//!    Newton for the `k` with the smallest end residual; a stable orbit within 10 % of the scale
//!    means the iterates are still converging (a focus whose `lambda = ln rho` would otherwise
//!    pass for the zero exponent of a torus), and the iteration is extended by the periods the
//!    contraction needs, `ln(tol / 2 / distance) / ln(rho)`, within the same budget.
//! 3. Otherwise the largest Lyapunov exponent `lambda` of `P` (per forcing period, Benettin on
//!    the analytic Jacobian, [`crate::poincare::largest_lyapunov`]) over `lyapunov_iterates`
//!    from the last point, with the uncertainty `sigma = |lambda - lambda_first_half|` (half the
//!    difference between the exponents of the two halves of the run):
//!    **chaotic** if `lambda - 2 sigma > lyapunov_zero`, **quasi-periodic** if
//!    `|lambda| <= lyapunov_zero + 2 sigma` with `sigma <= lyapunov_zero` (a resolved zero),
//!    and **undecided** otherwise: `lambda` clearly negative (a periodic attractor of period
//!    above `max_period`, or not yet converged) or not resolved (a short, noisy estimate, as
//!    on a long chaotic transient).
//! 4. **Failed** if the integration or the map fails (the reason is kept); **escape** if a state
//!    becomes non-finite or exceeds `escape` (in units of the gap X0).
//!
//! The grid ([`run_grid`]) varies a first parameter along the rows and a second one across them;
//! following (`follow`) starts each cell of a row from the final state of the previous cell of
//! the same row, as `diagram --follow` does. Rows run in parallel (rayon); the cells' results do
//! not depend on the thread count. A study is split into `N` parts by rows or (without
//! following) by cells, and [`merge`] joins the part documents into a document byte-identical to
//! the one of the unsharded run, after checking that they belong to one study (a hash of the
//! study, model and program version) and that no part is missing or repeated.

use crate::integrate::{State, Time};
use crate::model::{ModelConfig, System};
use crate::orbit::{solve, NewtonSettings, Orbit};
use crate::poincare::{largest_lyapunov, PoincareMap, SectionKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod grid;
pub use grid::{
    merge, parse_part, part_cells, run_grid, Axis, Cell, GridError, MapDoc, Part, ShardBy, Study,
    MAP_FORMAT, MAP_VERSION,
};

/// Settings of the classification of one cell (defaults in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifySettings {
    /// Map iterates (forcing periods) discarded before recording (1000).
    pub transient: usize,
    /// Map iterates recorded and tested for a period (200; at least `2 max_period`).
    pub iterates: usize,
    /// Largest period tested, in forcing periods (16).
    pub max_period: usize,
    /// Closure tolerance of the period test and of the distance to Newton's fixed point,
    /// relative to `max(1, max |u|_inf)` (1e-6: far above the round-off of the exact
    /// integrator, ~1e-12 after thousands of periods, `docs/validation.md`; far below the
    /// distance between distinct points of a period-k cycle, which is O(1) in gap units).
    pub tol: f64,
    /// Extra map iterates allowed, in units of `iterates`, when the multiplier test finds the
    /// last point converging to a stable orbit but not yet within `tol` of it (a slowly
    /// converging focus) (10).
    pub extend: usize,
    /// Map iterates of the Lyapunov estimate (400).
    pub lyapunov_iterates: usize,
    /// Exponents with `|lambda| <= lyapunov_zero` per forcing period count as zero (0.01: the
    /// finite-time estimate of a zero exponent over 400 iterates scatters by O(1/400)).
    pub lyapunov_zero: f64,
    /// A state with `|y|_inf` above this (gap units) is an escape (1e6).
    pub escape: f64,
    /// Also compute the mean work-rates `(<w>_1, <w>_2)` (eq. 9, units `k_c X0^2` per tau) of
    /// every periodic cell over one period of its orbit ([`crate::wear::orbit_work`]) (false;
    /// absent from documents when false).
    #[serde(skip_serializing_if = "is_false")]
    pub work_rate: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl Default for ClassifySettings {
    fn default() -> Self {
        ClassifySettings {
            transient: 1000,
            iterates: 200,
            max_period: 16,
            tol: 1e-6,
            extend: 10,
            lyapunov_iterates: 400,
            lyapunov_zero: 0.01,
            escape: 1e6,
            work_rate: false,
        }
    }
}

/// Errors of bad settings (the field and the allowed range).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid value {value} for `{field}`: allowed {allowed}")]
pub struct SettingsError {
    /// The field.
    pub field: String,
    /// The value given.
    pub value: String,
    /// The allowed range.
    pub allowed: String,
}

impl ClassifySettings {
    /// Check every field's range.
    ///
    /// # Errors
    /// [`SettingsError`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let e = |f: &str, v: String, a: &str| {
            Err(SettingsError {
                field: f.into(),
                value: v,
                allowed: a.into(),
            })
        };
        if self.max_period == 0 || self.max_period > 1000 {
            return e("max_period", self.max_period.to_string(), "1..=1000");
        }
        if self.iterates < 2 * self.max_period || self.iterates > 10_000_000 {
            // The lower end as a number: "2 max_period" did not say what max_period is.
            let allowed = format!(
                "an integer in {}..=1e7 (at least 2 max_period, max_period = {})",
                2 * self.max_period,
                self.max_period
            );
            return e("iterates", self.iterates.to_string(), &allowed);
        }
        if self.transient > 100_000_000 {
            return e("transient", self.transient.to_string(), "0..=1e8");
        }
        if !(self.tol > 0.0 && self.tol < 1.0) {
            return e("tol", self.tol.to_string(), "(0, 1)");
        }
        if self.extend > 1000 {
            return e("extend", self.extend.to_string(), "0..=1000");
        }
        if self.lyapunov_iterates < 2 || self.lyapunov_iterates > 10_000_000 {
            return e(
                "lyapunov_iterates",
                self.lyapunov_iterates.to_string(),
                "2..=1e7",
            );
        }
        if !(self.lyapunov_zero >= 0.0 && self.lyapunov_zero.is_finite()) {
            return e("lyapunov_zero", self.lyapunov_zero.to_string(), ">= 0");
        }
        if !(self.escape > 0.0) {
            return e("escape", self.escape.to_string(), "> 0");
        }
        Ok(())
    }
}

/// The attractor reached in a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "class", rename_all = "snake_case", deny_unknown_fields)]
pub enum Attractor {
    /// No contact switch in the recorded iterates: the linear forced response.
    NonImpacting,
    /// A stable periodic orbit of `k` forcing periods (the smallest such `k`).
    Periodic {
        /// Period in forcing periods.
        k: usize,
        /// Spectral radius of `DP^k` at Newton's fixed point (< 1).
        rho: f64,
        /// True if the orbit is its own mirror image (`x -> -x`, `tau -> tau + T/2`).
        symmetric: bool,
        /// Distance of the last recorded point to the fixed point, relative to the scale.
        distance: f64,
    },
    /// No period up to `max_period` and a zero largest Lyapunov exponent (within the
    /// threshold and its uncertainty, the uncertainty itself below the threshold): motion on a
    /// torus.
    QuasiPeriodic {
        /// Largest Lyapunov exponent per forcing period.
        lyapunov: f64,
        /// Its uncertainty (half the difference of the two halves' exponents).
        sigma: f64,
    },
    /// A positive largest Lyapunov exponent, `lambda - 2 sigma > lyapunov_zero`.
    Chaotic {
        /// Largest Lyapunov exponent per forcing period.
        lyapunov: f64,
        /// Its uncertainty (half the difference of the two halves' exponents).
        sigma: f64,
    },
    /// The state left every bound (`|y|_inf > escape`) or became non-finite.
    Escape,
    /// No label could be given; `reason` says why.
    Undecided {
        /// Why (for example a slowly converging focus, or a negative exponent without a period).
        reason: String,
    },
    /// The model could not be built, or the integration or map failed.
    Failed {
        /// The error: its class (bad input or numerical) and message.
        failure: crate::stop::Failure,
    },
}

impl Attractor {
    /// A short label: `non_impacting`, `period-3`, `quasi_periodic`, `chaotic`, `escape`,
    /// `undecided`, `failed`.
    pub fn label(&self) -> String {
        match self {
            Attractor::NonImpacting => "non_impacting".into(),
            Attractor::Periodic { k, .. } => format!("period-{k}"),
            Attractor::QuasiPeriodic { .. } => "quasi_periodic".into(),
            Attractor::Chaotic { .. } => "chaotic".into(),
            Attractor::Escape => "escape".into(),
            Attractor::Undecided { .. } => "undecided".into(),
            Attractor::Failed { .. } => "failed".into(),
        }
    }
}

/// The result of one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellResult {
    /// The attractor.
    pub attractor: Attractor,
    /// Impacts on the reference face (the paper's site 1, entering) per forcing period over the
    /// recorded iterates.
    pub impacts_per_period: f64,
    /// Largest |impact velocity| (any face) over the recorded iterates, gap units (0 if none).
    pub max_impact_velocity: f64,
    /// Map iterates done in all (transient, recorded, extensions; not the Lyapunov run).
    pub map_iterates: usize,
    /// Mean work-rates per face (eq. 9, `k X0^2` per tau; `[<w>_1, <w>_2]` for the paper's rod)
    /// over one period of the orbit, for a periodic cell when [`ClassifySettings::work_rate`] is
    /// set (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work_rate: Option<Vec<f64>>,
}

/// Move a state of a neighbouring cell onto the stroboscopic section of `sys` at period 0: on
/// Sigma_t the phase is 0, so only the contact state is recomputed from the displacement.
pub fn rebase(sys: &System, mut s: State) -> State {
    s.time = Time::period_start(0);
    s.faces = sys.faces_of(&s.y.as_slice()[..sys.ndof()]);
    s
}

fn failed(e: impl Into<crate::Error>) -> CellResult {
    CellResult {
        attractor: Attractor::Failed {
            failure: crate::stop::Failure::of(&e.into()),
        },
        impacts_per_period: 0.0,
        max_impact_velocity: 0.0,
        map_iterates: 0,
        work_rate: None,
    }
}

/// Classify the attractor reached from `start` (rest if `None`; any state is first moved to a
/// period start) for `sys` at forcing frequency `omega`. Returns the result and the final state
/// (on Sigma_t, for following), `None` after a failure or escape.
///
/// Failures of the integration are results ([`Attractor::Failed`]), not errors: a map over a
/// plane meets them in some cells.
pub fn classify_cell(
    sys: &System,
    omega: f64,
    start: Option<State>,
    s: &ClassifySettings,
) -> (CellResult, Option<State>) {
    classify_with_orbit(sys, omega, start, s, &mut None)
}

/// As [`classify_cell`], and for a periodic result also the orbit: its start state on
/// Sigma_t at a period start, its minimal period `k` (the result's) and its `k` points (the
/// section coordinates of `P^0 .. P^(k-1)` of the start), so that the cells reaching one orbit
/// can be told from those reaching another (the `basin` task).
pub fn classify_cell_orbit(
    sys: &System,
    omega: f64,
    start: Option<State>,
    s: &ClassifySettings,
) -> (CellResult, Option<State>, Option<Vec<Vec<f64>>>) {
    let mut orbit = None;
    let (r, st) = classify_with_orbit(sys, omega, start, s, &mut orbit);
    let points = match (&r.attractor, orbit) {
        (Attractor::Periodic { k, .. }, Some(o)) => {
            PoincareMap::new(sys, omega, SectionKind::Stroboscopic)
                .ok()
                .and_then(|mut map| {
                    let mut x = o.start.clone();
                    let mut pts = vec![map.coords(&x).iter().copied().collect::<Vec<f64>>()];
                    for _ in 1..*k {
                        map.iterate(&mut x, 1, false, |_| {}).ok()?;
                        pts.push(map.coords(&x).iter().copied().collect());
                    }
                    Some(pts)
                })
        }
        _ => None,
    };
    (r, st, points)
}

fn classify_with_orbit(
    sys: &System,
    omega: f64,
    start: Option<State>,
    s: &ClassifySettings,
    keep: &mut Option<Orbit>,
) -> (CellResult, Option<State>) {
    let mut map = match PoincareMap::new(sys, omega, SectionKind::Stroboscopic) {
        Ok(m) => m,
        Err(e) => return (failed(e), None),
    };
    let mut st = start
        .map(|x| rebase(sys, x))
        .unwrap_or_else(|| State::at_rest(sys));
    let mut done = match transient(&mut map, &mut st, s) {
        Ok(n) => n,
        Err(r) => return (r, None),
    };
    let mut extra = 0usize;
    loop {
        // Record `iterates` points and the impacts among them.
        let mut pts = Vec::with_capacity(s.iterates + 1);
        let (mut impacts, mut switches, mut vmax) = (0usize, 0usize, 0.0f64);
        let reference = sys.reference_face();
        pts.push(st.y.clone());
        for _ in 0..s.iterates {
            let r = map.iterate(&mut st, 1, false, |e| {
                switches += 1;
                if e.kind == crate::integrate::EventKind::Enter {
                    vmax = vmax.max(e.v.abs());
                    if e.face == reference {
                        impacts += 1;
                    }
                }
            });
            if let Err(e) = r {
                return (failed(e), None);
            }
            done += 1;
            if escaped(&st, s) {
                return (escape(vmax, done), None);
            }
            pts.push(st.y.clone());
        }
        let result = |attractor| CellResult {
            attractor,
            impacts_per_period: impacts as f64 / s.iterates as f64,
            max_impact_velocity: vmax,
            map_iterates: done,
            work_rate: None,
        };
        if switches == 0 {
            return (result(Attractor::NonImpacting), Some(st));
        }
        let scale = pts.iter().map(|p| p.amax()).fold(1.0f64, f64::max);
        let m = pts.len();
        let closure = |k: usize| {
            (0..m - k)
                .map(|i| (&pts[i + k] - &pts[i]).amax())
                .fold(0.0f64, f64::max)
        };
        let period = (1..=s.max_period).find(|&k| closure(k) <= s.tol * scale);
        // The candidate period: the closure's, else the k with the smallest end residual
        // |u_{m-1} - u_{m-1-k}| (a converging focus or cycle not yet within tol).
        let candidate = period.unwrap_or_else(|| {
            (1..=s.max_period)
                .map(|k| (k, (&pts[m - 1] - &pts[m - 1 - k]).amax()))
                .fold((1, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
                .0
        });
        // The multiplier test: Newton's fixed point of P^k from the last point.
        // Newton to 1e-3 tol: far inside the distance test's tol, and reachable for long
        // periods (at 1e-11, the default, a period-5 orbit stalled at 5.9e-10 in the probe).
        let newton = NewtonSettings {
            tol: 1e-3 * s.tol,
            ..NewtonSettings::default()
        };
        let budget = s.extend * s.iterates;
        match solve(&mut map, &st, candidate, &newton) {
            Ok((orbit, _)) if orbit.spectral_radius() < 1.0 => {
                let k = orbit.k;
                let rho = orbit.spectral_radius();
                let distance = (&orbit.coords - map.coords(&st)).amax() / scale;
                if period.is_some() && distance <= s.tol {
                    // Minimality: a converging focus can close first at a k where its rotation
                    // is near a multiple of 2 pi, so the fixed point of P^k may be one of P^d,
                    // d | k. The smallest such d is the period; DP^k = (DP^d)^(k/d), so the
                    // spectral radius of P^d is rho^(d/k).
                    let (k, rho) = minimal_period(&mut map, &orbit, s.tol * scale);
                    *keep = Some(orbit.clone());
                    let mut r = result(Attractor::Periodic {
                        k,
                        rho,
                        symmetric: orbit.symmetric,
                        distance,
                    });
                    if s.work_rate {
                        // Over the whole P^k orbit (k/d repeats of the minimal one): the same mean.
                        match crate::wear::orbit_work(&mut map, &orbit) {
                            Ok(w) => r.work_rate = Some(w.rates()),
                            Err(e) => return (failed(e), None),
                        }
                    }
                    return (r, Some(st));
                }
                // Converging to the stable orbit (within 10 % of the scale: inside the linear
                // neighbourhood where |u - u*| shrinks like rho^n): iterate the periods the
                // contraction needs, ln(tol / 2 / distance) / ln(rho), within the budget.
                if period.is_some() || distance <= 0.1 {
                    let need = ((0.5 * s.tol / distance).ln() / rho.ln()).ceil().max(1.0);
                    let left = budget - extra;
                    if left == 0 {
                        let reason = format!(
                            "slowly converging to a stable period-{k} orbit (rho = {rho:.6}): still {distance:.2e} away after {done} periods, needs about {need} more"
                        );
                        return (result(Attractor::Undecided { reason }), Some(st));
                    }
                    let n = (need as usize).min(left).max(1);
                    if let Err(e) = map.iterate(&mut st, n, false, |_| {}) {
                        return (failed(e), None);
                    }
                    extra += n;
                    done += n;
                    continue;
                }
            }
            Ok((orbit, _)) if period.is_some() => {
                let reason = format!(
                    "period {} by closure but Newton's orbit is unstable (rho = {:.6})",
                    candidate,
                    orbit.spectral_radius()
                );
                return (result(Attractor::Undecided { reason }), Some(st));
            }
            Err(e) if period.is_some() => {
                let reason = format!("period {candidate} by closure but Newton failed: {e}");
                return (result(Attractor::Undecided { reason }), Some(st));
            }
            _ => {}
        }
        // No period: the largest Lyapunov exponent decides.
        let attractor = match largest_lyapunov(&mut map, &st, 0, s.lyapunov_iterates) {
            Ok(est) => by_lyapunov(est.exponent, (est.exponent - est.first_half).abs(), s),
            Err(e) => return (failed(e), None),
        };
        // The Lyapunov run moved a copy; the returned state is the last recorded one.
        return (result(attractor), Some(st));
    }
}

/// Classify the cells of one row in order, each from the previous final state when `follow`
/// (the first from rest), else each from rest. `cell(i)` builds cell `i`'s system and omega.
pub(crate) fn classify_row<F>(
    cells: &[usize],
    follow: bool,
    s: &ClassifySettings,
    cell: F,
) -> Vec<CellResult>
where
    F: Fn(usize) -> Result<(System, f64), crate::Error>,
{
    let mut state: Option<State> = None;
    let mut out = Vec::with_capacity(cells.len());
    for &i in cells {
        let (r, next) = match cell(i) {
            Ok((sys, omega)) => {
                let start = if follow { state.take() } else { None };
                classify_cell(&sys, omega, start, s)
            }
            Err(e) => (failed(e), None),
        };
        state = next;
        out.push(r);
    }
    out
}

/// Classify cells independently (from rest), in parallel, results in the order of `cells`.
pub(crate) fn classify_cells<F>(cells: &[usize], s: &ClassifySettings, cell: F) -> Vec<CellResult>
where
    F: Fn(usize) -> Result<(System, f64), crate::Error> + Sync,
{
    cells
        .par_iter()
        .map(|&i| {
            crate::cancel::point();
            match cell(i) {
                Ok((sys, omega)) => classify_cell(&sys, omega, None, s).0,
                Err(e) => failed(e),
            }
        })
        .collect()
}

/// Build the system of a cell from a model (the error is kept in the cell's result).
pub(crate) fn build(cfg: &ModelConfig) -> Result<System, crate::Error> {
    Ok(cfg.build()?)
}

/// A cell without a period: the class its largest Lyapunov exponent `lambda` (uncertainty
/// `sigma`, the gap to the first half's estimate) gives under [`ClassifySettings::lyapunov_zero`].
fn by_lyapunov(lambda: f64, sigma: f64, s: &ClassifySettings) -> Attractor {
    if !lambda.is_finite() {
        Attractor::Undecided {
            reason: format!("non-finite Lyapunov exponent ({lambda})"),
        }
    } else if lambda - 2.0 * sigma > s.lyapunov_zero {
        Attractor::Chaotic {
            lyapunov: lambda,
            sigma,
        }
    } else if lambda.abs() <= s.lyapunov_zero + 2.0 * sigma && sigma <= s.lyapunov_zero {
        Attractor::QuasiPeriodic {
            lyapunov: lambda,
            sigma,
        }
    } else if lambda < 0.0 {
        Attractor::Undecided {
            reason: format!(
                "no period up to {} but a negative Lyapunov exponent {lambda:.4} +- {sigma:.4} per period (longer period or slow convergence)",
                s.max_period
            ),
        }
    } else {
        Attractor::Undecided {
            reason: format!(
                "Lyapunov exponent {lambda:.4} +- {sigma:.4} per period: not resolved (uncertainty above {} or exponent not beyond it)",
                s.lyapunov_zero
            ),
        }
    }
}

/// The minimal period of a stable fixed point of `P^k`: a converging focus can close first at a
/// k where its rotation is near a multiple of 2 pi, so the fixed point of `P^k` may be one of
/// `P^d`, `d | k`. The smallest such d (the orbit's start mapped d times within `tol` of itself)
/// is the period; `DP^k = (DP^d)^(k/d)`, so the spectral radius of `P^d` is `rho^(d/k)`.
fn minimal_period(map: &mut PoincareMap, orbit: &Orbit, tol: f64) -> (usize, f64) {
    let (k, rho) = (orbit.k, orbit.spectral_radius());
    for d in (1..k).filter(|d| k % d == 0) {
        let mut x = orbit.start.clone();
        if map.iterate(&mut x, d, false, |_| {}).is_ok()
            && (map.coords(&x) - &orbit.coords).amax() <= tol
        {
            return (d, rho.powf(d as f64 / k as f64));
        }
    }
    (k, rho)
}

/// The result of a cell whose state left the bounded range ([`ClassifySettings::escape`]).
fn escape(max_impact_velocity: f64, map_iterates: usize) -> CellResult {
    CellResult {
        attractor: Attractor::Escape,
        impacts_per_period: 0.0,
        max_impact_velocity,
        map_iterates,
        work_rate: None,
    }
}

/// Whether `st` left the bounded range: a non-finite or a larger than
/// [`ClassifySettings::escape`] component.
fn escaped(st: &State, s: &ClassifySettings) -> bool {
    st.y.iter().any(|v| !v.is_finite() || v.abs() > s.escape)
}

/// The transient of a cell, in chunks of 100 periods so that an escape stops it early: the
/// periods done, or the cell's result if it escaped or the map failed.
fn transient(
    map: &mut PoincareMap,
    st: &mut State,
    s: &ClassifySettings,
) -> Result<usize, CellResult> {
    let mut done = 0usize;
    let mut left = s.transient;
    while left > 0 {
        let step = left.min(100);
        map.iterate(st, step, false, |_| {}).map_err(failed)?;
        done += step;
        left -= step;
        if escaped(st, s) {
            return Err(escape(0.0, done));
        }
    }
    Ok(done)
}
