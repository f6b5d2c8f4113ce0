//! Impact work-rate per face and the wear-driven evolution of every face's gap, for a rod on
//! several supports ([`Supported`], issue 14): eqs. 8-9 and 13 of [`super`] per face.
//!
//! # Work-rate per face (eqs. 8-9)
//! On a piece during which face `f` (site dof `d`, threshold `+g` or `-g`) is engaged, its
//! penetration `p = |x_d -+ g|` obeys `|v_d| dtau = |dp|`, so the work
//! `w_f = int p |v_d| dtau` (eq. 8 with the face's threshold; units `k_f X0^2` when multiplied
//! by the face's stiffness) is `|Delta p^2| / 2` summed over the stretches between the turning
//! points of `x_d`, located in the piece's closed form by [`super::ContactSeries::roots`] (the
//! curvature-bounded safe step, no quadrature), exactly as [`super::piece_work`]. A face with a
//! dashpot: its dissipated energy is not wear work (as [`super`]). `<w>_f = w_f / (tau_m -
//! tau_0)` over one orbit period (eq. 9). For one two-sided site built by
//! [`Supported::from_system`] the face works are the one-site `site1` / `site2` works
//! (`tests/supports_orbits.rs`).
//!
//! # Gap evolution (eq. 13 generalised)
//! Archard's law per face: the gap of face `f` grows as `dg_f / dT = r_f`,
//! `r_f = c_f (k_f / k_ref) <w>_f` (`c_f` the face's relative wear coefficient, default 1; `k_f`
//! its stiffness, `k_ref` the control face's; `T` the wear time of eq. 13, which contains the
//! control face's material parameter `k'`). With the control face's gap `g_ref` as the
//! parameter (eq. 13's `x1`): `dg_f / dg_ref = r_f / r_ref`, `dT / dg_ref = 1 / r_ref`,
//! integrated by the classical RK4 in `g_ref`, every stage solving the period-k orbit on
//! Sigma_t at the stage's gaps by Newton from the last stage's orbit, as
//! [`super::wear_evolution`]. For one site with equal stiffness and `c_f = 1` these are eq. 13
//! exactly (`r_1 = <w>_1`, `r_2 = <w>_2`).

use super::{piece_work, ContactSeries, WearError};
use crate::integrate::multi::{MultiExact, MultiState, MultiStep};
use crate::integrate::{EventKind, IntegrateError, Time};
use crate::model::supports::{Side, Supported};
use crate::model::ContactState;
use crate::orbit::multi::{solve_with_periods, MultiOrbit};
use crate::orbit::NewtonSettings;
use crate::poincare::multi::{MultiMap, MultiSection};
use nalgebra::Complex;
use serde::Serialize;

type C64 = Complex<f64>;

/// Work done at every face over a stretch of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct MultiWork {
    /// Per site, `[pos, neg]`: the work `w_f` (eq. 8; 0 for an absent face).
    pub work: Vec<[f64; 2]>,
    /// Per site, `[pos, neg]`: contact phases begun (impacts).
    pub contacts: Vec<[usize; 2]>,
    /// Duration in tau.
    pub duration: f64,
}

impl MultiWork {
    /// Time-averaged work-rates `<w>_f` per site and face (eq. 9).
    pub fn rates(&self) -> Vec<[f64; 2]> {
        self.work
            .iter()
            .map(|w| [w[0] / self.duration, w[1] / self.duration])
            .collect()
    }
}

/// The closed-form displacement of dof `d` over the piece that starts at `state` (the series of
/// [`ContactSeries::of_piece`], for any dof of a multi-site model).
fn series(
    integ: &mut MultiExact,
    state: &MultiState,
    dofs: &[usize],
) -> Result<Vec<ContactSeries>, IntegrateError> {
    let omega = integ.omega();
    let n2 = state.y.len();
    let tab = integ.table(state.faces)?;
    let e = C64::from_polar(1.0, omega * state.time.phase);
    let mut z = Vec::with_capacity(tab.lambda.len());
    for k in 0..tab.lambda.len() {
        let mut acc = C64::new(0.0, 0.0);
        for i in 0..n2 {
            let yp = tab.y_const[i] + (tab.y_harm[i] * e).re;
            acc += tab.vinv[(k, i)] * (state.y[i] - yp);
        }
        z.push(acc);
    }
    Ok(dofs
        .iter()
        .map(|&d| ContactSeries {
            omega,
            phase0: state.time.phase,
            c0: tab.y_const[d],
            h: tab.y_harm[d],
            terms: (0..tab.lambda.len())
                .map(|k| (tab.vcols[(d, k)] * z[k] * tab.weight[k], tab.lambda[k]))
                .collect(),
        })
        .collect())
}

/// Advance `state` to `until`, adding up every face's work (eq. 9's numerator per face).
///
/// # Errors
/// As [`MultiExact::step`].
pub fn work_until(
    integ: &mut MultiExact,
    state: &mut MultiState,
    until: Time,
) -> Result<MultiWork, IntegrateError> {
    let tp = integ.period();
    let t0 = state.time;
    let sup = integ.system().clone();
    let ns = sup.sites.len();
    let mut w = MultiWork {
        work: vec![[0.0; 2]; ns],
        contacts: vec![[0; 2]; ns],
        duration: 0.0,
    };
    loop {
        let engaged: Vec<(usize, Side, f64)> = sup
            .engaged(state.faces)
            .map(|(i, side, f)| (i, side, if side == Side::Pos { f.gap } else { -f.gap }))
            .collect();
        let dofs: Vec<usize> = engaged.iter().map(|(i, _, _)| sup.sites[*i].dof).collect();
        let ser = if engaged.is_empty() {
            Vec::new()
        } else {
            series(integ, state, &dofs)?
        };
        let start = state.time;
        let step = integ.step(state, until)?;
        let len = start.until(state.time, tp);
        for ((i, side, thr), s) in engaged.iter().zip(&ser) {
            // `Site1` only marks the piece as a contact phase for `piece_work`.
            w.work[*i][side.offset()] += piece_work(s, ContactState::Site1, *thr, len);
        }
        match step {
            MultiStep::Reached => break,
            MultiStep::Contact => {
                for e in integ.events() {
                    if e.kind == EventKind::Enter {
                        w.contacts[e.site][e.side.offset()] += 1;
                    }
                }
            }
        }
    }
    w.duration = t0.until(state.time, tp);
    Ok(w)
}

/// Work done at every face over one period of a periodic orbit, from its fixed point:
/// [`MultiWork::rates`] gives `<w>_f` (eq. 9) with `tau_m - tau_0` the orbit period `n T`.
///
/// # Errors
/// As [`MultiExact::step`].
pub fn orbit_work(map: &mut MultiMap, orbit: &MultiOrbit) -> Result<MultiWork, IntegrateError> {
    let tp = map.period();
    let mut st = orbit.start.clone();
    let until = if st.time.phase == 0.0 {
        Time::period_start(st.time.period + orbit.periods)
    } else {
        st.time.add(orbit.periods as f64 * tp, tp)
    };
    work_until(map.integrator(), &mut st, until)
}

/// The work-rates `<w>_f` (eq. 9, per unit tau) of every face along `orbit` of `sup`, per site
/// `[pos, neg]` (0 for an absent face).
///
/// # Errors
/// As [`MultiMap::new`] and [`MultiExact::step`].
pub fn orbit_work_rates(sup: &Supported, orbit: &MultiOrbit) -> Result<Vec<[f64; 2]>, WearError> {
    let mut map = MultiMap::new(sup, orbit.omega, orbit.section)?;
    Ok(orbit_work(&mut map, orbit)?.rates())
}

/// Settings of [`gap_evolution`].
#[derive(Debug, Clone, PartialEq)]
pub struct MultiWearSettings {
    /// The control face (site, side): its gap is the parameter (eq. 13's `x1`).
    pub control: (usize, Side),
    /// The control face's target gap (units of X0).
    pub to: f64,
    /// RK4 step in the control gap (units of X0).
    pub h: f64,
    /// Forcing periods of the orbit on Sigma_t (1).
    pub k: usize,
    /// Per site `[pos, neg]`: relative wear coefficients `c_f` (module docs); empty = all 1.
    pub coeff: Vec<[f64; 2]>,
    /// Newton settings of the orbit solves.
    pub newton: NewtonSettings,
}

/// One point of a multi-face wear path.
#[derive(Debug, Clone, Serialize)]
pub struct MultiWearStep {
    /// Per site `[pos, neg]`: the gaps (absent faces `None`).
    pub gaps: Vec<[Option<f64>; 2]>,
    /// Per site `[pos, neg]`: the work-rates `<w>_f` (eq. 9).
    pub rates: Vec<[f64; 2]>,
    /// Wear time `T` (eq. 13 generalised).
    pub t: f64,
    /// Largest multiplier modulus of the orbit.
    pub spectral_radius: f64,
    /// The orbit's start (not serialized).
    #[serde(skip)]
    pub start: MultiState,
}

/// A multi-face wear path.
#[derive(Debug, Clone, Serialize)]
pub struct MultiWearPath {
    /// The points, the start first.
    pub steps: Vec<MultiWearStep>,
    /// Why it ended before the target, if it did.
    pub stopped: Option<String>,
}

/// The model with every face's gap from `g` (per site `[pos, neg]`).
fn with_gaps(sup: &Supported, g: &[[f64; 2]]) -> Supported {
    let mut s = sup.clone();
    for (site, gg) in s.sites.iter_mut().zip(g) {
        if let Some(f) = site.pos.as_mut() {
            f.gap = gg[0];
        }
        if let Some(f) = site.neg.as_mut() {
            f.gap = gg[1];
        }
    }
    s
}

/// Follow `start` (a period-`s.k` orbit of `sup` on Sigma_t) while every face wears (module
/// docs), by RK4 steps of `s.h` in the control face's gap up to `s.to`. Stops (reason in
/// `stopped`) when the control face no longer works (`r_ref <= 0`) or an orbit solve fails
/// after four halvings of the step.
///
/// # Errors
/// [`WearError::Integrate`] / [`WearError::Map`] when the start's work cannot be computed.
pub fn gap_evolution(
    sup: &Supported,
    start: &MultiOrbit,
    s: &MultiWearSettings,
) -> Result<MultiWearPath, WearError> {
    let ns = sup.sites.len();
    let coeff = |i: usize, j: usize| s.coeff.get(i).map_or(1.0, |c| c[j]);
    let (ci, cs) = (s.control.0, s.control.1.offset());
    let stiff = |i: usize, j: usize| {
        let site = &sup.sites[i];
        let f = if j == 0 { site.pos } else { site.neg };
        f.map_or(0.0, |f| f.stiffness)
    };
    let k_ref = stiff(ci, cs);
    // The face rates r_f and the RHS (dg_f / dg_ref, dT / dg_ref).
    let rhs = |rates: &[[f64; 2]]| -> Option<(Vec<[f64; 2]>, f64)> {
        let r = |i: usize, j: usize| coeff(i, j) * stiff(i, j) / k_ref * rates[i][j];
        let rr = r(ci, cs);
        if !(rr > 0.0) {
            return None;
        }
        Some((
            (0..ns).map(|i| [r(i, 0) / rr, r(i, 1) / rr]).collect(),
            1.0 / rr,
        ))
    };
    let gaps0: Vec<[f64; 2]> = sup
        .sites
        .iter()
        .map(|st| [st.pos.map_or(0.0, |f| f.gap), st.neg.map_or(0.0, |f| f.gap)])
        .collect();
    let eval =
        |g: &[[f64; 2]], guess: &MultiState| -> Result<(MultiOrbit, Vec<[f64; 2]>), WearError> {
            let m = with_gaps(sup, g);
            let mut map = MultiMap::new(&m, start.omega, MultiSection::Stroboscopic)?;
            let mut gs = guess.clone();
            gs.faces = m.faces_of(&gs.y.as_slice()[..m.ndof()]);
            let (o, _) =
                solve_with_periods(&mut map, &gs, s.k, s.k as u64, &s.newton).map_err(|e| {
                    WearError::OrbitLost {
                        x1: g[ci][cs],
                        x2: f64::NAN,
                        source: e,
                    }
                })?;
            let rates = orbit_work(&mut map, &o)?.rates();
            Ok((o, rates))
        };
    let mk = |g: &[[f64; 2]], t: f64, o: &MultiOrbit, rates: Vec<[f64; 2]>| MultiWearStep {
        gaps: sup
            .sites
            .iter()
            .zip(g)
            .map(|(st, gg)| [st.pos.map(|_| gg[0]), st.neg.map(|_| gg[1])])
            .collect(),
        rates,
        t,
        spectral_radius: o.spectral_radius(),
        start: o.start.clone(),
    };
    let mut map = MultiMap::new(sup, start.omega, MultiSection::Stroboscopic)?;
    let rates0 = orbit_work(&mut map, start)?.rates();
    let mut steps = vec![mk(&gaps0, 0.0, start, rates0.clone())];
    let (mut g, mut t, mut cur, mut rates) = (gaps0, 0.0, start.clone(), rates0);
    let dir = (s.to - g[ci][cs]).signum();
    let mut stopped = None;
    let axpy = |g: &[[f64; 2]], a: f64, d: &[[f64; 2]]| -> Vec<[f64; 2]> {
        g.iter()
            .zip(d)
            .map(|(x, y)| [x[0] + a * y[0], x[1] + a * y[1]])
            .collect()
    };
    while (s.to - g[ci][cs]) * dir > 1e-12 {
        let Some(k1) = rhs(&rates) else {
            stopped = Some(format!(
                "the control face does no work at gap {}",
                g[ci][cs]
            ));
            break;
        };
        let mut h = s.h.abs().min((s.to - g[ci][cs]).abs()) * dir;
        let mut attempt = 0;
        let next = loop {
            let stage = || -> Result<_, WearError> {
                let lost = |g: f64| WearError::OrbitLost {
                    x1: g,
                    x2: f64::NAN,
                    source: crate::orbit::OrbitError::NewtonDiverged {
                        iterations: 0,
                        residual: f64::NAN,
                    },
                };
                let g2 = axpy(&g, 0.5 * h, &k1.0);
                let (o2, r2) = eval(&g2, &cur.start)?;
                let k2 = rhs(&r2).ok_or_else(|| lost(g2[ci][cs]))?;
                let g3 = axpy(&g, 0.5 * h, &k2.0);
                let (o3, r3) = eval(&g3, &o2.start)?;
                let k3 = rhs(&r3).ok_or_else(|| lost(g3[ci][cs]))?;
                let g4 = axpy(&g, h, &k3.0);
                let (o4, r4) = eval(&g4, &o3.start)?;
                let k4 = rhs(&r4).ok_or_else(|| lost(g4[ci][cs]))?;
                let d: Vec<[f64; 2]> = (0..ns)
                    .map(|i| {
                        let c = |j: usize| {
                            (k1.0[i][j] + 2.0 * k2.0[i][j] + 2.0 * k3.0[i][j] + k4.0[i][j]) / 6.0
                        };
                        [c(0), c(1)]
                    })
                    .collect();
                let mut gn = axpy(&g, h, &d);
                // The control gap exactly (its derivative is 1).
                gn[ci][cs] = g[ci][cs] + h;
                let tn = t + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
                let (on, rn) = eval(&gn, &o4.start)?;
                Ok((gn, tn, on, rn))
            };
            match stage() {
                Ok(v) => break Some(v),
                Err(e) => {
                    attempt += 1;
                    if attempt > 4 {
                        stopped = Some(e.to_string());
                        break None;
                    }
                    h *= 0.5;
                }
            }
        };
        let Some((gn, tn, on, rn)) = next else { break };
        steps.push(mk(&gn, tn, &on, rn.clone()));
        (g, t, cur, rates) = (gn, tn, on, rn);
    }
    Ok(MultiWearPath { steps, stopped })
}
