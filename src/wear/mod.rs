//! Impact work-rate, wear-driven gap evolution and lifetime (paper Section 5, eqs. 6-13, and
//! Section 6.2), per face of every site.
//!
//! # Work-rate (eqs. 8-9)
//! `dw_f = p |v_d| dtau` with `w = W / (k X0^2)`: on a contact phase of face `f` (site dof `d`,
//! threshold `+g` or `-g`) the penetration `p = |x_d -+ g| >= 0` obeys `|v_d| dtau = |dp|`, so on
//! every stretch where `v_d` keeps its sign `int p |v_d| dtau = |p_b^2 - p_a^2| / 2` exactly (the
//! elastic energy stored or returned, over `k X0^2`). The work of a contact phase is therefore the
//! sum of `|Delta p^2| / 2` over the stretches between the turning points (zeros of `v_d`), which
//! are located as roots of the closed-form `v_d(s)` of the piece by the same curvature-bounded
//! safe step as the contact switches ([`crate::integrate::exact`]): no quadrature, error at
//! round-off. A phase with one turning point gives `p_max^2`. A face with a dashpot: the energy it
//! dissipates (`c v_d^2` integrated over the phase) is not wear work; the work-rate stays the
//! elastic impact work above, computed the same way. `<w>_f = w_f / (tau_m - tau_0)` over one
//! orbit period (eq. 9). For the paper's rod the faces `0+`, `0-` are its sites 1 and 2.
//!
//! # Gap evolution (eqs. 10-13): `evolution`

mod evolution;

pub use evolution::{
    gap_evolution, lifetime, time_at, wear_evolution, Lifetime, PhaseOrbit, WearError, WearPath,
    WearSettings, WearStep, WearStop,
};

use crate::integrate::series::{sign_changes, ModalTerms, SeriesProbe};
use crate::integrate::{
    exact::{ExactIntegrator, StateTable},
    EventKind, IntegrateError, Integrator, State, Step, Time,
};
use crate::model::{FaceId, System};
use crate::orbit::Orbit;
use crate::poincare::PoincareMap;
use nalgebra::Complex;
use serde::Serialize;

type C64 = Complex<f64>;

/// The displacement of one dof over one piece as a closed-form sum,
/// `x_d(s) = c0 + Re(h e^{i omega (phase0 + s)}) + sum_k Re(w_k e^{lambda_k s})`
/// (the folded weights of conjugate pairs included in `w_k`).
#[derive(Debug, Clone)]
pub struct ContactSeries {
    omega: f64,
    phase0: f64,
    c0: f64,
    h: C64,
    terms: ModalTerms,
}

impl ContactSeries {
    /// The series of the piece that starts at `state` (in its contact state) for `integ`, at
    /// the dof of site `site`.
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the contact state's table (built on first use) fails.
    pub fn of_piece(
        integ: &mut ExactIntegrator,
        state: &State,
        site: usize,
    ) -> Result<ContactSeries, IntegrateError> {
        let d = integ.system().sites[site].dof;
        Ok(ContactSeries::of_dofs(integ, state, &[d])?.remove(0))
    }

    /// The series of the piece that starts at `state` at each of `dofs` (the modal start
    /// `V^-1 (y - y_p)` computed once).
    ///
    /// # Errors
    /// As [`ContactSeries::of_piece`].
    pub fn of_dofs(
        integ: &mut ExactIntegrator,
        state: &State,
        dofs: &[usize],
    ) -> Result<Vec<ContactSeries>, IntegrateError> {
        let omega = integ.omega();
        let tab = integ.table(state.faces)?;
        // `r = y - y_p`, then `z = V^-1 r` as the integrator's piece start forms it.
        let mut r = state.y.clone();
        tab.particular(omega * state.time.phase, &mut r);
        r.zip_apply(&state.y, |p, y| *p = y - *p);
        let z = tab.modal_start_of(r.as_slice());
        Ok(ContactSeries::with_start(omega, tab, state, dofs, &z))
    }

    /// The series at each of `dofs` of the piece that starts at `state` in table `tab`, from
    /// its modal coordinates `z`.
    fn with_start(
        omega: f64,
        tab: &StateTable,
        state: &State,
        dofs: &[usize],
        z: &[C64],
    ) -> Vec<ContactSeries> {
        dofs.iter()
            .map(|&d| ContactSeries {
                omega,
                phase0: state.time.phase,
                c0: tab.y_const[d],
                h: tab.y_harm[d],
                terms: ModalTerms::new(
                    (0..tab.lambda.len())
                        .map(|k| (tab.vcol(d, k) * z[k] * tab.weight()[k], tab.lambda[k]))
                        .collect(),
                ),
            })
            .collect()
    }

    /// The series at each of `dofs` of the piece the last step of `integ` integrated from
    /// `start`, from the modal coordinates the step formed (bit for bit those
    /// [`ContactSeries::of_dofs`] would form); formed anew when the step started no piece, ran
    /// under a signal, or its table has left the bound.
    fn of_last_piece(
        integ: &mut ExactIntegrator,
        start: &State,
        dofs: &[usize],
        started: bool,
    ) -> Result<Vec<ContactSeries>, IntegrateError> {
        if started && integ.signal_load().is_none() {
            if let Some(tab) = integ.table_of(start.faces) {
                let z = integ.last_piece_start(tab.lambda.len());
                return Ok(ContactSeries::with_start(
                    integ.omega(),
                    tab,
                    start,
                    dofs,
                    z,
                ));
            }
        }
        ContactSeries::of_dofs(integ, start, dofs)
    }

    /// The `m`-th derivative of `x_c` at local time `s` (m = 0: `x_c`, 1: `v_c`, 2: `a_c`).
    pub fn derivative(&self, s: f64, m: i32) -> f64 {
        self.terms.derivative(self.harmonic(s, m), s, m)
    }

    /// The particular part's `m`-th derivative at `s`: `c0 + Re(h e^{i omega (phase0 + s)})`.
    fn harmonic(&self, s: f64, m: i32) -> f64 {
        let iw = C64::new(0.0, self.omega);
        let e = C64::from_polar(1.0, self.omega * (self.phase0 + s));
        (self.h * iw.powi(m) * e).re + if m == 0 { self.c0 } else { 0.0 }
    }

    /// The particular part's bound on `|x_c^(m)|`: `omega^m |h|`, plus `|c0|` for `m = 0`.
    fn harmonic_bound(&self, m: i32) -> f64 {
        self.omega.powi(m) * self.h.norm() + if m == 0 { self.c0.abs() } else { 0.0 }
    }

    /// A bound on `|x_c^(m)|` on `[s, inf)`: `omega^m |h| + sum |w_k| |lambda_k|^m e^{Re lambda_k s}`
    /// (every `Re lambda_k <= 0`), plus `|c0|` for `m = 0`.
    pub fn bound(&self, s: f64, m: i32) -> f64 {
        self.terms.bound(self.harmonic_bound(m), s, m)
    }

    /// All sign changes of `x_c^(m)` in `(0, s_end)`, in order: safe steps that keep
    /// `|f| + f' u sign(f) - M u^2 / 2 > 0` (`M` the bound of `|x_c^(m+2)|`), so that no root is
    /// stepped over, and one Newton step once `|f|` is at its round-off level
    /// (`integrate::series::sign_changes`, one pass over the terms per probe).
    pub fn roots(&self, m: i32, s_end: f64) -> Vec<f64> {
        sign_changes(s_end, |s| {
            self.terms.probe(
                s,
                m,
                SeriesProbe {
                    f: self.harmonic(s, m),
                    slope: self.harmonic(s, m + 1),
                    curv: self.harmonic_bound(m + 2),
                    scale: self.harmonic_bound(m),
                },
            )
        })
    }
}

/// Work `int p |v_d| dtau` (eq. 8, units `k X0^2`) of a face engaged on the piece of `series`
/// on `[0, s_end]`, with threshold `thr` (`+g` or `-g`).
pub fn piece_work(series: &ContactSeries, thr: f64, s_end: f64) -> f64 {
    if s_end <= 0.0 {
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

/// Work done at each face over a stretch of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Work {
    /// The faces of the model, in [`System::faces`] order.
    pub faces: Vec<FaceId>,
    /// Per face: the work `w_f` (eq. 8; units `k_f X0^2`).
    pub work: Vec<f64>,
    /// Per face: contact phases begun (impacts) during the stretch.
    pub contacts: Vec<usize>,
    /// Duration in tau.
    pub duration: f64,
}

impl Work {
    /// No work yet, on the faces of `sys`.
    pub fn on(sys: &System) -> Work {
        let faces: Vec<FaceId> = sys.faces().collect();
        Work {
            work: vec![0.0; faces.len()],
            contacts: vec![0; faces.len()],
            faces,
            duration: 0.0,
        }
    }

    fn slot(&self, f: FaceId) -> Option<usize> {
        self.faces.iter().position(|&g| g == f)
    }

    /// Time-averaged work-rates `<w>_f` per face (eq. 9), in [`Work::faces`] order.
    pub fn rates(&self) -> Vec<f64> {
        self.work.iter().map(|w| w / self.duration).collect()
    }

    /// The work-rate `<w>_f` of face `f` (0 for a face the model does not have).
    pub fn rate(&self, f: FaceId) -> f64 {
        self.slot(f).map_or(0.0, |i| self.work[i] / self.duration)
    }

    /// The paper's `(<w>_1, <w>_2)`: the work-rates of site 0's faces `0+` and `0-`.
    pub fn paper_rates(&self) -> (f64, f64) {
        (
            self.rate(FaceId::PAPER_SITE1),
            self.rate(FaceId::PAPER_SITE2),
        )
    }

    /// Impacts on face `f` during the stretch.
    pub fn contacts_on(&self, f: FaceId) -> usize {
        self.slot(f).map_or(0, |i| self.contacts[i])
    }

    fn add(&mut self, other: &Work) {
        for (a, b) in self.work.iter_mut().zip(&other.work) {
            *a += b;
        }
        for (a, b) in self.contacts.iter_mut().zip(&other.contacts) {
            *a += b;
        }
        self.duration += other.duration;
    }
}

/// Advance `state` to `until` with `integ`, adding up the work at each face (eq. 9 numerator).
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
    let sys = integ.system().clone();
    let mut w = Work::on(&sys);
    let mut engaged: Vec<(usize, f64, usize)> = Vec::new();
    let mut dofs: Vec<usize> = Vec::new();
    loop {
        engaged.clear();
        dofs.clear();
        for f in state.faces.faces() {
            if let Some(i) = w.slot(f) {
                engaged.push((i, sys.threshold(f), sys.dof(f)));
                dofs.push(sys.dof(f));
            }
        }
        // The series of an engaged piece from the modal start its step forms (one `O(n r)`
        // product a piece instead of two).
        let before = (!engaged.is_empty()).then(|| state.clone());
        let pieces = integ.counters.pieces;
        let start = state.time;
        let step = integ.step(state, until)?;
        if let Some(before) = &before {
            let started = integ.counters.pieces == pieces + 1;
            let series = ContactSeries::of_last_piece(integ, before, &dofs, started)?;
            let len = start.until(state.time, tp);
            for (&(i, thr, _), ser) in engaged.iter().zip(&series) {
                w.work[i] += piece_work(ser, thr, len);
            }
        }
        match step {
            Step::Reached => break,
            Step::Contact(e) => {
                let evs = integ.events();
                let list: &[crate::integrate::Event] = if evs.is_empty() {
                    std::slice::from_ref(&e)
                } else {
                    evs
                };
                for ev in list {
                    if ev.kind == EventKind::Enter {
                        if let Some(i) = w.slot(ev.face) {
                            w.contacts[i] += 1;
                        }
                    }
                }
            }
            Step::Internal => {}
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
    /// The faces of the model, in [`System::faces`] order.
    pub faces: Vec<FaceId>,
    /// `<w>_f` per face over the whole run.
    pub rates: Vec<f64>,
    /// The estimates after each doubling of the horizon (periods, `<w>_f` per face): their
    /// change shows the convergence of the average.
    pub history: Vec<(u64, Vec<f64>)>,
    /// Relative change of the summed work-rate between the first and the second half of the run.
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
    let mut total = Work::on(integ.system());
    let mut half = total.clone();
    let mut history = Vec::new();
    for cp in checkpoints {
        let w = work_until(integ, state, Time::period_start(p0 + cp))?;
        total.add(&w);
        if cp.is_power_of_two() || cp == periods {
            history.push((cp, total.rates()));
        }
        if cp == periods / 2 {
            half = total.clone();
        }
    }
    let sum = |w: &Work| w.rates().iter().sum::<f64>();
    let second = Work {
        work: total
            .work
            .iter()
            .zip(&half.work)
            .map(|(a, b)| a - b)
            .collect(),
        contacts: vec![0; total.faces.len()],
        duration: total.duration - half.duration,
        faces: total.faces.clone(),
    };
    let half_change = (sum(&second) - sum(&half)).abs() / sum(&total).abs().max(f64::MIN_POSITIVE);
    Ok(RunningWorkRate {
        periods,
        faces: total.faces.clone(),
        rates: total.rates(),
        history,
        half_change,
    })
}

/// Work done over one period of a periodic orbit, from its fixed point: `rates()` gives
/// `<w>_f` of eq. (9) with `tau_m - tau_0` the orbit period `n T`.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelConfig;

    /// [`work_until`] takes each engaged piece's modal start from its step; the work of the
    /// series formed before each step (`ContactSeries::of_dofs`, the integrator's kernel again)
    /// is the same to the bit, on a 16-element rod with three sites (`2n = 68`: the real basis
    /// and the balanced decomposition).
    #[test]
    fn the_series_from_the_steps_modal_start_is_the_series_formed_again() {
        let mut cfg = ModelConfig::default();
        cfg.beam.elements = 16;
        cfg.contact.node = 16;
        let site = |node| crate::model::SiteConfig {
            node: Some(node),
            ..crate::model::SiteConfig::default()
        };
        cfg.contacts = vec![crate::model::SiteConfig::default(), site(6), site(11)];
        let sys = cfg.build().unwrap();
        let until = Time::period_start(30);
        let mut integ = ExactIntegrator::new(&sys, 6.5).unwrap();
        let mut st = State::at_rest(&sys);
        let fast = work_until(&mut integ, &mut st, until).unwrap();
        // The same run, each engaged piece's series formed before its step.
        let mut integ = ExactIntegrator::new(&sys, 6.5).unwrap();
        let mut st = State::at_rest(&sys);
        let mut work = vec![0.0; fast.work.len()];
        let tp = integ.period();
        loop {
            let faces: Vec<FaceId> = st.faces.faces().collect();
            let dofs: Vec<usize> = faces.iter().map(|&f| sys.dof(f)).collect();
            let series = ContactSeries::of_dofs(&mut integ, &st, &dofs).unwrap();
            let start = st.time;
            let step = integ.step(&mut st, until).unwrap();
            let len = start.until(st.time, tp);
            for (&f, ser) in faces.iter().zip(&series) {
                work[fast.slot(f).unwrap()] += piece_work(ser, sys.threshold(f), len);
            }
            if step == Step::Reached {
                break;
            }
        }
        assert!(
            fast.work.iter().filter(|w| **w > 0.0).count() >= 4,
            "{:?}",
            fast.work
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fast.work), bits(&work));
    }
}
