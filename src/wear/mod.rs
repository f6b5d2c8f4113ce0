//! Impact work-rate, wear-driven gap evolution and lifetime (paper Section 5, eqs. 6-13, and
//! Section 6.2).
//!
//! # Work-rate (eqs. 8-9)
//! `dw_i = [|x| - x_i]^+ |v| dtau` with `w = W / (k_c X0^2)`: on a contact phase of site `i` the
//! penetration `d = |x_c| - x_i >= 0` obeys `|v| dtau = |dd|`, so on every stretch where `v` keeps
//! its sign `int d |v| dtau = |d_b^2 - d_a^2| / 2` exactly (the elastic energy stored or returned,
//! over `k_c X0^2`). The work of a contact phase is therefore the sum of `|Delta d^2| / 2` over
//! the stretches between the turning points (zeros of `v_c`), which are located as roots of the
//! closed-form `v_c(s)` of the piece by the same curvature-bounded safe step as the contact
//! switches ([`crate::integrate::exact`]): no quadrature, error at round-off. A phase with one
//! turning point gives `d_max^2`. With `contact.damping` on, the energy the contact dashpot
//! dissipates (`c_d v_c^2` integrated over the phase) is not wear work: the work-rate stays the
//! elastic impact work above, computed the same way.
//!
//! # Gap evolution (eqs. 10-13)
//! With the gap `x1` of site 1 as the control parameter, `dx2/dx1 = <w>_2 / <w>_1` and the wear
//! time `dT/dx1 = 1 / <w>_1` (eq. 13; `T` is the paper's script-T, which contains the material
//! parameter `k'`), integrated by the classical fourth-order Runge-Kutta method in `x1`, each
//! stage solving the periodic orbit at the stage's gaps by Newton from the last orbit. The error
//! is estimated by step doubling (the same path at `h/2`, Richardson).

pub mod multi;

use crate::integrate::root::{safe_step, Found, RootFinder, Switch};
use crate::integrate::{exact::ExactIntegrator, IntegrateError, Integrator, State, Step, Time};
use crate::model::ContactState;
use nalgebra::Complex;
use serde::Serialize;

type C64 = Complex<f64>;

/// The contact-node displacement of one piece as a closed-form sum,
/// `x_c(s) = c0 + Re(h e^{i omega (phase0 + s)}) + sum_k Re(w_k e^{lambda_k s})`
/// (the folded weights of conjugate pairs included in `w_k`).
#[derive(Debug, Clone)]
pub struct ContactSeries {
    omega: f64,
    phase0: f64,
    c0: f64,
    h: C64,
    terms: Vec<(C64, C64)>,
}

impl ContactSeries {
    /// The series of the piece that starts at `state` (in its contact state) for `integ`.
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the contact state's eigendecomposition (built lazily on
    /// first use) fails.
    pub fn of_piece(integ: &ExactIntegrator, state: &State) -> Result<ContactSeries, IntegrateError> {
        let sys = integ.system();
        let n = sys.ndof();
        let c = sys.contact.dof;
        let omega = integ.omega();
        let tab = integ.try_table(state.contact)?;
        let e = C64::from_polar(1.0, omega * state.time.phase);
        let mut terms = Vec::with_capacity(tab.lambda.len());
        for k in 0..tab.lambda.len() {
            let mut z = C64::new(0.0, 0.0);
            for i in 0..2 * n {
                let yp = tab.y_const[i] + (tab.y_harm[i] * e).re;
                z += tab.vinv[(k, i)] * (state.y[i] - yp);
            }
            terms.push((tab.vcols[(c, k)] * z * tab.weight[k], tab.lambda[k]));
        }
        Ok(ContactSeries {
            omega,
            phase0: state.time.phase,
            c0: tab.y_const[c],
            h: tab.y_harm[c],
            terms,
        })
    }

    /// The `m`-th derivative of `x_c` at local time `s` (m = 0: `x_c`, 1: `v_c`, 2: `a_c`).
    pub fn derivative(&self, s: f64, m: i32) -> f64 {
        let iw = C64::new(0.0, self.omega);
        let e = C64::from_polar(1.0, self.omega * (self.phase0 + s));
        let mut x = (self.h * iw.powi(m) * e).re + if m == 0 { self.c0 } else { 0.0 };
        for (w, l) in &self.terms {
            x += (w * l.powi(m) * (l * s).exp()).re;
        }
        x
    }

    /// A bound on `|x_c^(m)|` on `[s, inf)`: `omega^m |h| + sum |w_k| |lambda_k|^m e^{Re lambda_k s}`
    /// (every `Re lambda_k <= 0`), plus `|c0|` for `m = 0`.
    pub fn bound(&self, s: f64, m: i32) -> f64 {
        let mut b = self.omega.powi(m) * self.h.norm() + if m == 0 { self.c0.abs() } else { 0.0 };
        for (w, l) in &self.terms {
            b += w.norm() * l.norm().powi(m) * (l.re.min(0.0) * s).exp();
        }
        b
    }

    /// All sign changes of `x_c^(m)` in `(0, s_end)`, in order: safe steps that keep
    /// `|f| + f' u sign(f) - M u^2 / 2 > 0` (`M` the bound of `|x_c^(m+2)|`), so that no root is
    /// stepped over, and one Newton step once `|f|` is at its round-off level.
    pub fn roots(&self, m: i32, s_end: f64) -> Vec<f64> {
        let mut out = Vec::new();
        let h_min = 8.0 * f64::EPSILON * (1.0 + s_end.abs());
        let mut s = 0.0;
        // The sign of f on the current root-free stretch: fixed until a root is recorded, so a
        // step that lands a rounding error past a root is caught (g < 0) instead of silently
        // changing sides.
        let f0 = self.derivative(0.0, m);
        let mut sg = if f0 > 0.0 || (f0 == 0.0 && self.derivative(0.0, m + 1) >= 0.0) {
            1.0
        } else {
            -1.0
        };
        let mut fresh = false;
        let finder = RootFinder {
            h_min,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
        };
        loop {
            let found = finder.first_root(s, s_end, |s| {
                let f = self.derivative(s, m);
                let mut g = sg * f;
                let d = sg * self.derivative(s, m + 1);
                let curv = self.bound(s, m + 2);
                let tol = 16.0 * f64::EPSILON * self.bound(s, m);
                let mut land = None;
                if fresh {
                    // Just past a recorded root: f is at its round-off level there, whatever its
                    // sign.
                    fresh = false;
                    if g.abs() <= tol {
                        g = 0.0;
                    }
                } else if g < 0.0 || (g <= tol && d < 0.0) {
                    land = Some(g.max(0.0) / -d.min(-f64::MIN_POSITIVE));
                }
                Ok::<_, std::convert::Infallible>([Some(Switch {
                    g,
                    d,
                    safe: safe_step(g.max(0.0), d, curv),
                    land,
                    target: (),
                })])
            });
            match found {
                Ok(Found::Root { s: r, .. }) if r < s_end => {
                    out.push(r);
                    s = r;
                    sg = -sg;
                    fresh = true;
                }
                _ => break,
            }
        }
        out
    }
}

/// Work `int [|x_c| - x_i]^+ |v_c| dtau` (eq. 8, units `k_c X0^2`) of the piece of `series` on
/// `[0, s_end]` in contact state `state` with threshold `thr` (`x1` or `-x2`).
pub fn piece_work(series: &ContactSeries, state: ContactState, thr: f64, s_end: f64) -> f64 {
    if state == ContactState::Free || s_end <= 0.0 {
        return 0.0;
    }
    let pen = |s: f64| (series.derivative(s, 0) - thr).abs();
    let mut w = 0.0;
    let mut prev = pen(0.0);
    for r in series.roots(1, s_end) {
        let d = pen(r);
        w += 0.5 * (d * d - prev * prev).abs();
        prev = d;
    }
    let d = pen(s_end);
    w + 0.5 * (d * d - prev * prev).abs()
}

/// Work done at each site over a stretch of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Work {
    /// Work at site 1 (units `k_c X0^2`).
    pub site1: f64,
    /// Work at site 2.
    pub site2: f64,
    /// Duration in tau.
    pub duration: f64,
    /// Contact phases begun at site 1 / site 2 during the stretch.
    pub contacts: (usize, usize),
}

impl Work {
    /// Time-averaged work-rates `(<w>_1, <w>_2)` (eq. 9).
    pub fn rates(&self) -> (f64, f64) {
        (self.site1 / self.duration, self.site2 / self.duration)
    }
}

/// Advance `state` to `until` with `integ`, adding up the work at each site (eq. 9 numerator).
///
/// # Errors
/// As [`Integrator::step`].
pub fn work_until(
    integ: &mut ExactIntegrator,
    state: &mut State,
    until: Time,
) -> Result<Work, IntegrateError> {
    let tp = integ.period();
    let t0 = state.time;
    let (gap1, gap2) = (integ.system().contact.gap1, integ.system().contact.gap2);
    let mut w = Work::default();
    loop {
        let st = state.contact;
        let series = match st {
            ContactState::Free => None,
            _ => Some(ContactSeries::of_piece(integ, state)?),
        };
        let start = state.time;
        let step = integ.step(state, until)?;
        if let Some(series) = series {
            let len = start.until(state.time, tp);
            let thr = if st == ContactState::Site1 {
                gap1
            } else {
                -gap2
            };
            let e = piece_work(&series, st, thr, len);
            if st == ContactState::Site1 {
                w.site1 += e;
            } else {
                w.site2 += e;
            }
        }
        match step {
            Step::Reached => break,
            Step::Contact(e) if e.kind == crate::integrate::EventKind::Enter => {
                if e.site == 1 {
                    w.contacts.0 += 1
                } else {
                    w.contacts.1 += 1
                }
            }
            _ => {}
        }
    }
    w.duration = t0.until(state.time, tp);
    Ok(w)
}

/// A running work-rate estimate of a long (transient or chaotic) run.
#[derive(Debug, Clone, Serialize)]
pub struct RunningWorkRate {
    /// Forcing periods averaged over.
    pub periods: u64,
    /// `<w>_1`, `<w>_2` over the whole run.
    pub rates: (f64, f64),
    /// The estimates after each doubling of the horizon (periods, w1, w2): their change shows
    /// the convergence of the average.
    pub history: Vec<(u64, f64, f64)>,
    /// Relative change of `<w>_1 + <w>_2` between the first and the second half of the run.
    pub half_change: f64,
}

/// Average the work-rates over `periods` forcing periods starting at the next period start
/// after `state`, reporting the running estimate at each doubling of the horizon and the change
/// between the two halves of the run.
///
/// # Errors
/// As [`Integrator::step`].
pub fn running_work_rate(
    integ: &mut ExactIntegrator,
    state: &mut State,
    periods: u64,
) -> Result<RunningWorkRate, IntegrateError> {
    let p0 = if state.time.phase == 0.0 {
        state.time.period
    } else {
        state.time.period + 1
    };
    work_until(integ, state, Time::period_start(p0))?;
    let periods = periods.max(2);
    let mut checkpoints: Vec<u64> = std::iter::successors(Some(1u64), |k| k.checked_mul(2))
        .take_while(|&k| k < periods)
        .collect();
    checkpoints.push(periods / 2);
    checkpoints.push(periods);
    checkpoints.sort_unstable();
    checkpoints.dedup();
    let (mut total, mut half) = (Work::default(), Work::default());
    let mut history = Vec::new();
    for cp in checkpoints {
        let w = work_until(integ, state, Time::period_start(p0 + cp))?;
        total.site1 += w.site1;
        total.site2 += w.site2;
        total.duration += w.duration;
        if cp.is_power_of_two() || cp == periods {
            let (a, b) = total.rates();
            history.push((cp, a, b));
        }
        if cp == periods / 2 {
            half = total;
        }
    }
    let (a, b) = total.rates();
    let (ha, hb) = half.rates();
    let second = Work {
        site1: total.site1 - half.site1,
        site2: total.site2 - half.site2,
        duration: total.duration - half.duration,
        contacts: (0, 0),
    };
    let (sa, sb) = second.rates();
    let half_change = ((sa + sb) - (ha + hb)).abs() / (a + b).abs().max(f64::MIN_POSITIVE);
    Ok(RunningWorkRate {
        periods,
        rates: (a, b),
        history,
        half_change,
    })
}

/// Work done over one period of a periodic orbit, from its fixed point: `rates()` gives
/// `(<w>_1, <w>_2)` of eq. (9) with `tau_m - tau_0` the orbit period `n T`.
///
/// # Errors
/// As [`Integrator::step`].
pub fn orbit_work(map: &mut PoincareMap, orbit: &Orbit) -> Result<Work, IntegrateError> {
    let tp = map.period();
    let mut st = orbit.start.clone();
    let until = st.time.add(orbit.periods as f64 * tp, tp);
    let until = if st.time.phase == 0.0 {
        Time::period_start(st.time.period + orbit.periods)
    } else {
        until
    };
    work_until(map.integrator(), &mut st, until)
}

use crate::model::ModelConfig;
use crate::orbit::{solve_with_periods, NewtonSettings, Orbit};
use crate::poincare::{PoincareMap, SectionKind};

/// Errors of the wear study.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WearError {
    /// A model along the path could not be built (a gap out of range).
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// No periodic orbit at the initial gaps, so the study cannot start. Printed in the words
    /// the `wear` task has always used for it (an `omega` with no orbit to follow); a numerical
    /// outcome at a valid input ([`crate::ErrorKind::Numerical`]).
    #[error("invalid value {omega} for `omega`: allowed a frequency with a periodic orbit to follow (no periodic orbit to start the wear study from: {cause})")]
    Start {
        /// The forcing frequency.
        omega: f64,
        /// Why the orbit at the initial gaps was not found.
        cause: Box<WearError>,
    },
    /// Newton lost the orbit at gaps `(x1, x2)`.
    #[error("orbit lost at x1 = {x1:.6}, x2 = {x2:.6}: {source}")]
    OrbitLost {
        /// Gap of site 1.
        x1: f64,
        /// Gap of site 2.
        x2: f64,
        /// Newton's failure.
        source: crate::orbit::OrbitError,
    },
    /// An integration failed.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// A map could not be built.
    #[error(transparent)]
    Map(#[from] crate::poincare::PoincareError),
}

/// Why a wear path ended before its target (argmin's `TerminationReason`): printed and
/// serialized as the sentence it stands for (`"impacts cease at site 2 at x1 = 2.345678"`).
#[derive(Debug, Clone, PartialEq)]
pub enum WearStop {
    /// `<w>_1 <= 0` or no impact at site 1 on the orbit at `x1`.
    NoImpactsAtSite1 {
        /// Gap of site 1.
        x1: f64,
    },
    /// Impacts at `site` ceased inside a step; `x1` located by bisection to 1e-6.
    ImpactsCease {
        /// The site (1 or 2).
        site: u8,
        /// Gap of site 1 where they cease.
        x1: f64,
    },
    /// The orbit was lost: the RK4 step failed after four halvings.
    Failed(WearError),
    /// The orbit became unstable (and the settings stop there).
    Unstable {
        /// Gap of site 1.
        x1: f64,
        /// Largest multiplier modulus.
        spectral_radius: f64,
    },
}

impl std::fmt::Display for WearStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WearStop::NoImpactsAtSite1 { x1 } => write!(f, "no impacts at site 1 at x1 = {x1:.6}"),
            WearStop::ImpactsCease { site, x1 } => {
                write!(f, "impacts cease at site {site} at x1 = {x1:.6}")
            }
            WearStop::Failed(e) => write!(f, "{e}"),
            WearStop::Unstable {
                x1,
                spectral_radius,
            } => write!(
                f,
                "orbit unstable at x1 = {x1:.6} (largest |multiplier| {spectral_radius:.6})"
            ),
        }
    }
}

impl Serialize for WearStop {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Settings of a wear study (defaults in brackets).
#[derive(Debug, Clone, Copy)]
pub struct WearSettings {
    /// Forcing frequency omega.
    pub omega: f64,
    /// Target gap of site 1 (the study runs from the model's `contact.gap1` to it).
    pub x1_to: f64,
    /// Runge-Kutta step in `x1` (0.01).
    pub h: f64,
    /// Map iterates of the orbit on Sigma_t, i.e. its period in forcing periods (1).
    pub k: usize,
    /// Stop when the orbit loses stability (true; the paper follows stable branches).
    pub stop_unstable: bool,
    /// Newton settings.
    pub newton: NewtonSettings,
}

/// One point of the wear path.
#[derive(Debug, Clone, Serialize)]
pub struct WearStep {
    /// Gap of site 1 (control parameter, units of X0).
    pub x1: f64,
    /// Gap of site 2 (eq. 13).
    pub x2: f64,
    /// `x2 / x1` (Fig. 13).
    pub ratio: f64,
    /// `<w>_1` (Fig. 14), units `k_c X0^2` per unit tau.
    pub w1: f64,
    /// `<w>_2`.
    pub w2: f64,
    /// Wear time `T` (eq. 13, contains `k'`; Fig. 15).
    pub t: f64,
    /// The orbit is stable.
    pub stable: bool,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// Impacts on site 1 and site 2 per orbit period.
    pub impacts: (usize, usize),
    /// The orbit's start state (not serialized).
    #[serde(skip)]
    pub start: State,
}

/// The incremental against the linear lifetime for one target.
#[derive(Debug, Clone, Serialize)]
pub struct Lifetime {
    /// Target gap of site 1.
    pub target_gap: f64,
    /// Wear depth `target_gap - x1(0)`.
    pub wear_depth: f64,
    /// Wear time by the incremental approach (this study), `None` if the target was not reached.
    pub incremental: Option<f64>,
    /// Linear estimate `Delta x / <w>_1^0` (the paper's ref. [24]).
    pub linear: f64,
    /// `incremental / linear`: > 1 means the linear estimate under-estimates the lifetime.
    pub ratio: Option<f64>,
}

/// The result of a wear study.
#[derive(Debug, Clone, Serialize)]
pub struct WearPath {
    /// Forcing frequency.
    pub omega: f64,
    /// Step in `x1`.
    pub h: f64,
    /// The path.
    pub steps: Vec<WearStep>,
    /// Why it ended before the target, if it did.
    pub stopped: Option<WearStop>,
    /// The gap `x1` where impacts at a site ceased, if they did (located by bisection to 1e-6).
    pub impacts_cease_at: Option<f64>,
}

struct Evaluator<'a> {
    cfg: &'a ModelConfig,
    s: &'a WearSettings,
}

struct Eval {
    w1: f64,
    w2: f64,
    orbit: Orbit,
    impacts: (usize, usize),
}

impl Evaluator<'_> {
    fn at(&self, x1: f64, x2: f64, guess: &State) -> Result<Eval, WearError> {
        let mut c = *self.cfg;
        c.contact.gap1 = x1;
        c.contact.gap2 = x2;
        let sys = c.build()?;
        let mut map = PoincareMap::new(&sys, self.s.omega, SectionKind::Stroboscopic)?;
        let mut g = guess.clone();
        g.contact = ContactState::of_displacement(g.y[sys.contact.dof], x1, x2);
        let (o, _) = solve_with_periods(&mut map, &g, self.s.k, self.s.k as u64, &self.s.newton)
            .map_err(|e| WearError::OrbitLost { x1, x2, source: e })?;
        let w = orbit_work(&mut map, &o)?;
        let (w1, w2) = w.rates();
        Ok(Eval {
            w1,
            w2,
            impacts: w.contacts,
            orbit: o,
        })
    }
}

/// Follow the orbit through `start` (a state near it at the model's gaps) while site 1 wears
/// from `cfg.contact.gap1` to `s.x1_to` (eq. 13), by RK4 steps of `s.h` in `x1`.
///
/// Stops early (with the reason in `stopped`) when impacts cease at a site (located to 1e-6),
/// when Newton loses the orbit (after halving the step four times), or when the orbit becomes
/// unstable (`stop_unstable`).
///
/// # Errors
/// [`WearError::Start`] if no orbit is found at the initial gaps (its cause inside).
pub fn wear_evolution(
    cfg: &ModelConfig,
    start: &State,
    s: &WearSettings,
) -> Result<WearPath, WearError> {
    let ev = Evaluator { cfg, s };
    let (x10, x20) = (cfg.contact.gap1, cfg.contact.gap2);
    let e0 = ev.at(x10, x20, start).map_err(|e| WearError::Start {
        omega: s.omega,
        cause: Box::new(e),
    })?;
    let mk = |x1: f64, x2: f64, t: f64, e: &Eval| WearStep {
        x1,
        x2,
        ratio: x2 / x1,
        w1: e.w1,
        w2: e.w2,
        t,
        stable: e.orbit.stable(),
        spectral_radius: e.orbit.spectral_radius(),
        impacts: e.impacts,
        start: e.orbit.start.clone(),
    };
    let mut steps = vec![mk(x10, x20, 0.0, &e0)];
    let mut stopped = None;
    let mut cease = None;
    let dir = (s.x1_to - x10).signum();
    let f = |e: &Eval| (e.w2 / e.w1, 1.0 / e.w1);
    let mut cur = e0;
    let (mut x1, mut x2, mut t) = (x10, x20, 0.0);
    while (s.x1_to - x1) * dir > 1e-12 {
        crate::files::progress::report((x1 - x10) / (s.x1_to - x10));
        if cur.w1 <= 0.0 || cur.impacts.0 == 0 {
            stopped = Some(WearStop::NoImpactsAtSite1 { x1 });
            break;
        }
        let mut h = (s.h * dir).abs().min((s.x1_to - x1).abs()) * dir;
        let mut attempt = 0;
        let next = loop {
            let g = cur.orbit.start.clone();
            let k1 = f(&cur);
            let st2 = ev.at(x1 + 0.5 * h, x2 + 0.5 * h * k1.0, &g);
            let r = st2.and_then(|e2| {
                let k2 = f(&e2);
                ev.at(x1 + 0.5 * h, x2 + 0.5 * h * k2.0, &e2.orbit.start)
                    .and_then(|e3| {
                        let k3 = f(&e3);
                        ev.at(x1 + h, x2 + h * k3.0, &e3.orbit.start)
                            .and_then(|e4| {
                                let k4 = f(&e4);
                                let nx2 = x2 + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                                let nt = t + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
                                ev.at(x1 + h, nx2, &e4.orbit.start).map(|en| (nx2, nt, en))
                            })
                    })
            });
            match r {
                Ok(v) if v.2.w1 > 0.0 && v.2.impacts.0 > 0 && v.2.impacts.1 > 0 => {
                    break Some((h, v))
                }
                Ok(v) => {
                    // Impacts ceased inside the step: locate the gap by bisection (x2 frozen at
                    // its linear prediction) and stop there.
                    let (mut lo, mut hi) = (x1, x1 + h);
                    let slope = (v.0 - x2) / h;
                    let mut guess = cur.orbit.start.clone();
                    for _ in 0..40 {
                        let mid = 0.5 * (lo + hi);
                        match ev.at(mid, x2 + slope * (mid - x1), &guess) {
                            Ok(e) if e.impacts.0 > 0 && e.impacts.1 > 0 && e.w1 > 0.0 => {
                                guess = e.orbit.start.clone();
                                lo = mid;
                            }
                            _ => hi = mid,
                        }
                        if (hi - lo).abs() < 1e-6 {
                            break;
                        }
                    }
                    cease = Some(0.5 * (lo + hi));
                    let site = if v.2.impacts.0 == 0 || v.2.w1 <= 0.0 {
                        1
                    } else {
                        2
                    };
                    stopped = Some(WearStop::ImpactsCease {
                        site,
                        x1: 0.5 * (lo + hi),
                    });
                    break None;
                }
                Err(m) => {
                    attempt += 1;
                    if attempt > 4 {
                        stopped = Some(WearStop::Failed(m));
                        break None;
                    }
                    h *= 0.5;
                }
            }
        };
        let Some((h, (nx2, nt, en))) = next else {
            break;
        };
        x1 += h;
        x2 = nx2;
        t = nt;
        let step = mk(x1, x2, t, &en);
        let unstable = !step.stable;
        steps.push(step);
        cur = en;
        if unstable && s.stop_unstable {
            stopped = Some(WearStop::Unstable {
                x1,
                spectral_radius: cur.orbit.spectral_radius(),
            });
            break;
        }
    }
    Ok(WearPath {
        omega: s.omega,
        h: s.h,
        steps,
        stopped,
        impacts_cease_at: cease,
    })
}

/// Incremental wear time at `x1` on the path by cubic Hermite interpolation of `T(x1)` with
/// `dT/dx1 = 1 / <w>_1` at the ends of the step (fourth order, like the RK4 path).
pub fn time_at(path: &WearPath, x1: f64) -> Option<f64> {
    let s = &path.steps;
    for w in s.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (lo, hi) = (a.x1.min(b.x1), a.x1.max(b.x1));
        if (lo..=hi).contains(&x1) {
            let h = b.x1 - a.x1;
            if h == 0.0 {
                return Some(a.t);
            }
            let u = (x1 - a.x1) / h;
            let (h00, h10, h01, h11) = (
                2.0 * u.powi(3) - 3.0 * u * u + 1.0,
                u.powi(3) - 2.0 * u * u + u,
                -2.0 * u.powi(3) + 3.0 * u * u,
                u.powi(3) - u * u,
            );
            return Some(h00 * a.t + h10 * h / a.w1 + h01 * b.t + h11 * h / b.w1);
        }
    }
    // The ends of the path (the last step lands on the target up to the rounding of x1 += h).
    s.iter()
        .find(|f| (f.x1 - x1).abs() <= 1e-9 * x1.abs().max(1.0))
        .map(|f| f.t)
}

/// The incremental lifetime to gap `target` against the linear estimate
/// `Delta tau = Delta x / <w>_1^0` (paper Section 6.2.3).
pub fn lifetime(path: &WearPath, target: f64) -> Lifetime {
    let s0 = &path.steps[0];
    let depth = target - s0.x1;
    let linear = depth / s0.w1;
    let incremental = time_at(path, target);
    Lifetime {
        target_gap: target,
        wear_depth: depth,
        incremental,
        linear,
        ratio: incremental.map(|t| t / linear),
    }
}
