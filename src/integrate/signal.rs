//! Forcing given as a signal: the load `f s(tau)` with `f` the model's load vector
//! ([`System::force`], the amplitude of the harmonic load) and `s(tau)` a sampled scalar
//! history, samples `s_k = s(k h)` at a fixed step `h` (dimensionless time), linearly
//! interpolated between them (first-order hold). Used in place of `cos(omega tau)` by
//! [`super::exact::ExactIntegrator::with_signal`] and
//! [`super::newmark::NewmarkIntegrator::with_signal`].
//!
//! # The exact piece of a ramp
//! On a sample interval `[tau_k, tau_k+1]` the load is affine in time,
//! `s(tau) = s_k + a_k (tau - tau_k)`, `a_k = (s_k+1 - s_k) / h`, so within one contact state
//! `y' = A_s y + g_s + b s(tau)` (`b = (0, M^-1 f)`) has the particular solution
//!
//! ```text
//! y_p(tau) = -A_s^-1 (g_s + b s(tau)) - A_s^-2 b a_k,
//! ```
//!
//! (check: `y_p' = -A_s^-1 b a_k`, and `A_s y_p + g_s + b s = -g_s - b s - A_s^-1 b a_k + g_s + b s
//! = y_p'`). With `A_s = [[0, I], [-M^-1 K_s, -M^-1 C_s]]` the two solves are explicit:
//! `A_s^-1 b = (-K_s^-1 f, 0)` and `A_s^-2 b = (K_s^-1 C_s K_s^-1 f, -K_s^-1 f)`, so
//!
//! ```text
//! y_p(tau) = y_const + ( q s(tau) - d a_k ,  q a_k ),   q = K_s^-1 f,  d = K_s^-1 C_s q,
//! ```
//!
//! `y_const = -A_s^-1 g_s` the contact pre-load's static part (the same as for the harmonic
//! load). The piece is then, as for the harmonic load, `y(tau0 + u) = y_p(tau0 + u) + V
//! e^{Lambda u} V^-1 (y(tau0) - y_p(tau0))`, with `y_p(tau0 + u) = p0 + p1 u` affine in `u`
//! (`p0 = y_p(tau0)`, `p1 = (q a_k, 0)`): exact up to round-off, like the harmonic piece.
//!
//! # Sample times are internal events
//! `a_k` jumps at every sample time, so a piece ends there: the exact integrator stops at the
//! next sample time inside `until` and returns [`super::Step::Internal`] (not a contact switch,
//! not a section crossing; [`super::run_until`] and [`super::run_to_event`] step over it). The
//! load is continuous in time (first-order hold), so the vector field is continuous across a
//! sample time and the state-transition matrix is continued by the piece products alone (no
//! saltation); the Jacobian logic of [`crate::poincare`] is unchanged.
//!
//! # The switch search still brackets
//! The contact-node displacement of a piece is `x_c(u) = p0_c + p1_c u + sum_j Re(w_j e^{lambda_j
//! u})`. The affine part has zero second derivative, so `|x_c''| <= sum_j |w_j| |lambda_j|^2
//! e^{Re lambda_j u}` — the bound `M` of the harmonic case without its `omega^2 |X_h|` term — and
//! Taylor's theorem with remainder still gives `g(u0 + u) >= g + g' u - M u^2 / 2` on the piece,
//! and the split bound's `g_S` (which keeps the affine part among the "slow" terms) still has
//! `|g_S''| <= M_S`. The affine part enters only the value `x` and the derivative `v` of the
//! probe, and the scale of the root tolerance (`|p0_c| + |p1_c| u`). The bounds hold only on the
//! sample interval, and the piece never extends past it.
//!
//! # A moving base with the stops fixed in space
//! With `base.fixed_stops` and a base amplitude `a` the model is in absolute coordinates
//! (`model::build`'s `attach_base`), where the base `b = a d(tau)` loads the rod through its
//! springs and fixed ends and their dampers: `M X'' + C X' + K X = f s + a K r d + a C r d'`
//! (`f` = [`signal_load_vector`], the inertia at the fixed ends included; the signal `s` is the
//! base acceleration per `a` with the sign of the relative model's load, `d'' = -s`). `d` is
//! sampled on the grid of `s` (linear in between, `BaseMotion`), so on interval `k` the base
//! adds the ramp `a K r (d_k + e_k u)` and the constant `a C r e_k` (`e_k` the slope), whose
//! particular solution is, as above,
//!
//! ```text
//! y_p += ( q_b d(tau) + (h_b - d_b) e_k ,  q_b e_k ),  q_b = K_s^-1 a K r,  d_b = K_s^-1 C_s q_b,
//! h_b = K_s^-1 a C r.
//! ```
//!
//! `d'` jumps at a sample time; the jump is at a fixed time, not at a state's threshold, so the
//! state-transition matrix needs no saltation there, and the piece's affine part still has zero
//! curvature (the switch search's bounds hold). Checked against the harmonic run of the same
//! model (tests/integrate/fixed_stops.rs: `s = omega^2 cos`, `d = cos` sampled, second-order
//! convergence).
//!
//! # Beyond the samples
//! After the last sample `s_{N-1}` the signal is held constant (`a = 0`, no further sample
//! event); before the first one (`tau < 0`) there is no time in this program.

use super::exact::ExactIntegrator;
use super::series::{sign_changes, ModalTerms, SeriesProbe};
use super::{IntegrateError, Integrator, State, Time};
use crate::model::{FaceSet, ModelError, System};
use nalgebra::DVector;
use std::sync::Arc;

/// A sampled scalar load history: `s(k h) = samples[k]`, linear in between, held after the last
/// sample. Multiplies the model's load vector `f` (so `s = cos(omega tau)` sampled reproduces the
/// harmonic load).
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Sample step `h` in dimensionless time `tau` (> 0).
    step: f64,
    /// Samples `s_k`, dimensionless (multiples of the load amplitude), at least two.
    samples: Vec<f64>,
}

impl Signal {
    /// A signal of `samples` at step `step` (dimensionless time).
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] (key `signal.step`) unless `step` is finite and
    /// `> 0`; (key `signal.samples`) for fewer than two samples or a non-finite one.
    pub fn new(step: f64, samples: Vec<f64>) -> Result<Signal, IntegrateError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(IntegrateError::InvalidParameter {
                key: "signal.step".into(),
                value: step.to_string(),
                allowed: "a finite number > 0".into(),
            });
        }
        if samples.len() < 2 {
            return Err(IntegrateError::InvalidParameter {
                key: "signal.samples".into(),
                value: format!("{} samples", samples.len()),
                allowed: "at least 2 samples".into(),
            });
        }
        if let Some(i) = samples.iter().position(|x| !x.is_finite()) {
            return Err(IntegrateError::InvalidParameter {
                key: "signal.samples".into(),
                value: format!("sample {i} = {}", samples[i]),
                allowed: "finite numbers".into(),
            });
        }
        Ok(Signal { step, samples })
    }

    /// `samples[k] = f(k step)` for `k = 0..count`.
    ///
    /// # Errors
    /// As [`Signal::new`].
    pub fn sampled(
        step: f64,
        count: usize,
        f: impl Fn(f64) -> f64,
    ) -> Result<Signal, IntegrateError> {
        Signal::new(step, (0..count).map(|k| f(k as f64 * step)).collect())
    }

    /// The sample step `h`.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The samples.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }

    /// Time of the last sample, `(N - 1) h`.
    pub fn duration(&self) -> f64 {
        (self.samples.len() - 1) as f64 * self.step
    }

    /// The signal at dimensionless time `tau` (first-order hold; `s_0` before 0, the last sample
    /// after the end).
    pub fn value(&self, tau: f64) -> f64 {
        let n = self.samples.len();
        let x = tau / self.step;
        // Also for a NaN time: the first sample.
        if x.is_nan() || x <= 0.0 {
            return self.samples[0];
        }
        let k = x.floor() as usize;
        if k + 1 >= n {
            return self.samples[n - 1];
        }
        let r = x - k as f64;
        self.samples[k] + r * (self.samples[k + 1] - self.samples[k])
    }

    /// The time of sample `k` as a [`Time`] of forcing period `t_period`. A deterministic
    /// function of `k`, so a state put there by the integrator is found again in interval `k`.
    pub fn time_of(&self, k: usize, t_period: f64) -> Time {
        let tau = k as f64 * self.step;
        let p = (tau / t_period).floor().max(0.0);
        let mut phase = tau - p * t_period;
        let mut period = p as u64;
        if phase >= t_period {
            phase -= t_period;
            period += 1;
        }
        Time {
            period,
            phase: phase.max(0.0),
        }
    }

    /// The index `k` of the sample interval `[tau_k, tau_k+1)` holding `time` (the last sample's
    /// index once past the end), robust to round-off: `time_of(k) <= time < time_of(k + 1)`.
    pub fn interval_of(&self, time: Time, t_period: f64) -> usize {
        let last = self.samples.len() - 1;
        let guess = (time.tau(t_period) / self.step).floor();
        let mut k = if guess > 0.0 {
            (guess as usize).min(last)
        } else {
            0
        };
        while k < last && self.time_of(k + 1, t_period) <= time {
            k += 1;
        }
        while k > 0 && self.time_of(k, t_period) > time {
            k -= 1;
        }
        k
    }

    /// The value at `time` in interval `k` (`interval_of(time)`), the interval's start sample
    /// plus the slope times the time since it (the last sample from the end on), and the slope.
    fn value_and_slope_in(&self, k: usize, time: Time, t_period: f64) -> (f64, f64) {
        let a = self.slope(k);
        let v = if k + 1 >= self.samples.len() {
            self.samples[self.samples.len() - 1]
        } else {
            self.samples[k] + a * self.time_of(k, t_period).until(time, t_period)
        };
        (v, a)
    }

    /// Slope `a_k` of interval `k` (0 from the last sample on).
    pub fn slope(&self, k: usize) -> f64 {
        if k + 1 >= self.samples.len() {
            0.0
        } else {
            (self.samples[k + 1] - self.samples[k]) / self.step
        }
    }
}

/// The load vector a signal drives (n): the cosine load `force` plus the base's inertial load
/// `a M r` (module docs); with the stops fixed in space, the model's own force (without the
/// base's pull `a K r`, which the base displacement drives, `BaseMotion`) plus the base's
/// inertia at the fixed ends, `B - a M r`.
pub fn signal_load_vector(sys: &System) -> DVector<f64> {
    let force = sys.base_strain.as_ref().map_or(&sys.force, |b| &b.force);
    if sys.base.iter().all(|b| *b == 0.0) {
        force.clone()
    } else {
        force + &sys.base
    }
}

/// A base moving by `b = a d(tau)` under a signal load with the stops fixed in space
/// (`base.fixed_stops`, docs/supports.md): the model is in absolute coordinates, where the base
/// loads the rod through its springs and fixed ends, `a K r d(tau)`, and their dampers, `a C r
/// d'(tau)` (module docs, "A moving base with the stops fixed in space"). `d` is sampled on the
/// grid of the load signal `s` with `d'' = -s` (`crate::random::synthesize_base`), linear in
/// between, so `d'` is the slope of its interval.
#[derive(Debug, Clone)]
pub(crate) struct BaseMotion {
    pub(crate) signal: Arc<Signal>,
    /// `a K r` (n).
    kr: DVector<f64>,
    /// `a C r` (n).
    cr: DVector<f64>,
    /// `(0, M^-1 a K r)` and `(0, M^-1 a C r)` (2n), for the vector field.
    pub(crate) b_kr: DVector<f64>,
    pub(crate) b_cr: DVector<f64>,
}

/// The ramp's particular-solution vectors of one contact state (module docs): `q = K_s^-1 f`
/// and `d = K_s^-1 C_s q`, built with the state's table; with a moving base ([`BaseMotion`]),
/// those of `a K r` and `K_s^-1 a C r`.
#[derive(Debug, Clone)]
pub(crate) struct SignalTerms {
    q: DVector<f64>,
    d: DVector<f64>,
    base: Option<BaseTerms>,
}

/// `q_b = K_s^-1 a K r`, `d_b = K_s^-1 C_s q_b`, `h_b = K_s^-1 a C r` (module docs).
#[derive(Debug, Clone)]
struct BaseTerms {
    q: DVector<f64>,
    d: DVector<f64>,
    h: DVector<f64>,
}

impl SignalTerms {
    /// The vectors of state `s` for the load vector `f`.
    ///
    /// # Errors
    /// [`ModelError::Linalg`] if `K_s` is singular.
    pub(crate) fn new(
        sys: &System,
        s: FaceSet,
        load: &SignalLoad,
    ) -> Result<SignalTerms, ModelError> {
        let lu = sys.stiffness_in(s).lu();
        let cs = sys.damping_in(s);
        let singular = || ModelError::Linalg("stiffness matrix is singular".into());
        let q = lu.solve(&load.load).ok_or_else(singular)?;
        let d = lu.solve(&(&cs * &q)).ok_or_else(singular)?;
        let base = match &load.base {
            None => None,
            Some(bm) => {
                let q = lu.solve(&bm.kr).ok_or_else(singular)?;
                let d = lu.solve(&(&cs * &q)).ok_or_else(singular)?;
                let h = lu.solve(&bm.cr).ok_or_else(singular)?;
                Some(BaseTerms { q, d, h })
            }
        };
        Ok(SignalTerms { q, d, base })
    }
}

/// The signal load of an [`super::exact::ExactIntegrator`]: the signal, its load vector, and
/// the affine particular solution `p0 + p1 u` of the current piece (the per-state vectors are
/// [`SignalTerms`] in the state tables).
#[derive(Debug, Clone)]
pub(crate) struct SignalLoad {
    pub(crate) signal: Arc<Signal>,
    /// The load vector `f` of `f s(tau)` ([`signal_load_vector`]).
    pub(crate) load: DVector<f64>,
    /// `(0, M^-1 f)` (2n), for the vector field.
    pub(crate) b: DVector<f64>,
    /// The moving base with the stops fixed in space, if the model has one.
    pub(crate) base: Option<BaseMotion>,
    pub(crate) p0: DVector<f64>,
    pub(crate) p1: DVector<f64>,
}

impl SignalLoad {
    /// The signal load of `sys`: `f s(tau)`, and with the stops fixed in space under a base
    /// amplitude the base displacement `base` (`d`, on the grid of `signal`, [`BaseMotion`]).
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] (key `base.fixed_stops`) for a model with the stops
    /// fixed in space and a base amplitude but no `base` (its loads `a K r d + a C r d'` would
    /// be missing), or a `base` the model has no use for; (key `signal.samples`) for a `base`
    /// not on the grid of `signal`; [`IntegrateError::Model`] for a singular mass matrix.
    pub(crate) fn new(
        sys: &System,
        signal: Arc<Signal>,
        base: Option<Arc<Signal>>,
    ) -> Result<SignalLoad, IntegrateError> {
        let n = sys.ndof();
        let lu = sys.mass.clone().lu();
        let first_order = |f: &DVector<f64>| -> Result<DVector<f64>, IntegrateError> {
            let m = lu
                .solve(f)
                .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
            let mut b = DVector::zeros(2 * n);
            b.rows_mut(n, n).copy_from(&m);
            Ok(b)
        };
        let load = signal_load_vector(sys);
        let b = first_order(&load)?;
        let refuse = |allowed: &str| IntegrateError::InvalidParameter {
            key: "base.fixed_stops".into(),
            value: "true".into(),
            allowed: allowed.into(),
        };
        let base = match (&sys.base_strain, base) {
            (None, None) => None,
            (None, Some(_)) => {
                return Err(refuse(
                    "a base displacement only with the stops fixed in space and a base amplitude",
                ))
            }
            (Some(_), None) => {
                return Err(refuse(
                    "a base displacement signal with the load signal (the base loads the rod through its springs and dampers in absolute coordinates)",
                ))
            }
            (Some(bs), Some(d)) => {
                if d.step() != signal.step() || d.samples().len() != signal.samples().len() {
                    return Err(IntegrateError::InvalidParameter {
                        key: "signal.samples".into(),
                        value: format!("{} base samples at step {:e}", d.samples().len(), d.step()),
                        allowed: format!(
                            "the load signal's grid: {} samples at step {:e}",
                            signal.samples().len(),
                            signal.step()
                        ),
                    });
                }
                let cr = -&sys.base_sin;
                Some(BaseMotion {
                    signal: d,
                    b_kr: first_order(&bs.kr)?,
                    b_cr: first_order(&cr)?,
                    kr: bs.kr.clone(),
                    cr,
                })
            }
        };
        Ok(SignalLoad {
            signal,
            load,
            b,
            base,
            p0: DVector::zeros(2 * n),
            p1: DVector::zeros(2 * n),
        })
    }

    /// The load's first-order vector at `tau`: `b s(tau)`, plus `b_kr d(tau) + b_cr d'(tau)`
    /// with a moving base.
    pub(crate) fn vector_at(&self, tau: f64, t_period: f64, time: Time) -> DVector<f64> {
        let mut f = &self.b * self.signal.value(tau);
        if let Some(bm) = &self.base {
            let k = bm.signal.interval_of(time, t_period);
            f += &bm.b_kr * bm.signal.value(tau) + &bm.b_cr * bm.signal.slope(k);
        }
        f
    }

    /// Set the current piece's particular solution for a piece starting at `time` in the state
    /// whose ramp vectors are `terms` and constant part `y_const`.
    pub(crate) fn start(
        &mut self,
        terms: &SignalTerms,
        time: Time,
        t_period: f64,
        y_const: &DVector<f64>,
    ) {
        let (mut p0, mut p1) = (std::mem::take(&mut self.p0), std::mem::take(&mut self.p1));
        self.fill(terms, time, t_period, y_const, &mut p0, &mut p1);
        (self.p0, self.p1) = (p0, p1);
    }

    fn fill(
        &self,
        terms: &SignalTerms,
        time: Time,
        t_period: f64,
        y_const: &DVector<f64>,
        p0: &mut DVector<f64>,
        p1: &mut DVector<f64>,
    ) {
        let sig = &self.signal;
        let k = sig.interval_of(time, t_period);
        let (s0, a) = sig.value_and_slope_in(k, time, t_period);
        let (q, d) = (&terms.q, &terms.d);
        let n = q.len();
        for i in 0..n {
            p0[i] = y_const[i] + q[i] * s0 - d[i] * a;
            p0[n + i] = y_const[n + i] + q[i] * a;
            p1[i] = q[i] * a;
            p1[n + i] = 0.0;
        }
        // A moving base: the ramp `d0 + e u` of `a K r` and the constant `a C r e`.
        if let (Some(bm), Some(bt)) = (&self.base, &terms.base) {
            let (d0, e) = bm.signal.value_and_slope_in(k, time, t_period);
            for i in 0..n {
                p0[i] += bt.q[i] * d0 + (bt.h[i] - bt.d[i]) * e;
                p0[n + i] += bt.q[i] * e;
                p1[i] += bt.q[i] * e;
            }
        }
    }

    /// The current piece's particular solution at local time `u` into `out`.
    pub(crate) fn particular(&self, u: f64, out: &mut DVector<f64>) {
        for i in 0..out.len() {
            out[i] = self.p0[i] + self.p1[i] * u;
        }
    }
}

/// The contact-node displacement of one signal piece in closed form,
/// `x_c(u) = c0 + c1 u + sum_k Re(w_k e^{lambda_k u})` (the folded weights of conjugate pairs
/// included in `w_k`): the signal counterpart of [`crate::wear::ContactSeries`], for the work
/// and the peak penetration of a contact phase under a signal load.
#[derive(Debug, Clone)]
pub struct SignalSeries {
    c0: f64,
    c1: f64,
    terms: ModalTerms,
}

impl SignalSeries {
    /// The series of the piece starting at `state` for the dof of site `site`, when `integ`
    /// carries a signal load (`None` otherwise).
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the state's table cannot be built.
    pub fn of_piece(
        integ: &mut ExactIntegrator,
        state: &State,
        site: usize,
    ) -> Result<Option<SignalSeries>, IntegrateError> {
        Ok(SignalSeries::of_sites(integ, state, &[site])?.map(|mut v| v.remove(0)))
    }

    /// The series of the piece starting at `state` for the dofs of `sites` (in that order), when
    /// `integ` carries a signal load (`None` otherwise): the modal start `V^-1 (y - y_p)` formed
    /// once for all of them.
    ///
    /// # Errors
    /// [`IntegrateError::Model`] if the state's table cannot be built.
    pub fn of_sites(
        integ: &mut ExactIntegrator,
        state: &State,
        sites: &[usize],
    ) -> Result<Option<Vec<SignalSeries>>, IntegrateError> {
        if integ.signal_load().is_none() {
            return Ok(None);
        }
        let t_period = integ.period();
        let n = integ.system().ndof();
        let dofs: Vec<usize> = sites.iter().map(|&j| integ.system().sites[j].dof).collect();
        integ.prepare(state.faces)?;
        let (Some(sl), Some(tab)) = (integ.signal_load(), integ.table_of(state.faces)) else {
            return Ok(None);
        };
        let Some(terms) = tab.signal.as_ref() else {
            return Ok(None);
        };
        let (mut p0, mut p1) = (DVector::zeros(2 * n), DVector::zeros(2 * n));
        sl.fill(terms, state.time, t_period, &tab.y_const, &mut p0, &mut p1);
        let r = &state.y - &p0;
        let z = tab.modal_start_of(r.as_slice());
        Ok(Some(
            sites
                .iter()
                .zip(&dofs)
                .map(|(&j, &c)| SignalSeries {
                    c0: p0[c],
                    c1: p1[c],
                    // `rows[j][k]` is `V[c, k]` (the site's row of the table, the same bits).
                    terms: ModalTerms::new(
                        z.iter()
                            .zip(&tab.rows[j])
                            .zip(tab.weight())
                            .zip(&tab.lambda)
                            .map(|(((zk, vk), wk), lk)| (vk * zk * wk, *lk))
                            .collect(),
                    ),
                })
                .collect(),
        ))
    }

    /// The `m`-th derivative of `x_c` at local time `u`.
    pub fn derivative(&self, u: f64, m: i32) -> f64 {
        self.terms.derivative(self.affine(u, m), u, m)
    }

    /// The affine part's `m`-th derivative at `u`.
    fn affine(&self, u: f64, m: i32) -> f64 {
        match m {
            0 => self.c0 + self.c1 * u,
            1 => self.c1,
            _ => 0.0,
        }
    }

    /// The affine part's bound on `|x_c^(m)|` on `[u, u_end]`: `|c0| + |c1| u_end` for `m = 0`,
    /// `|c1|` for 1, 0 above.
    fn affine_bound(&self, u_end: f64, m: i32) -> f64 {
        match m {
            0 => self.c0.abs() + (self.c1 * u_end).abs(),
            1 => self.c1.abs(),
            _ => 0.0,
        }
    }

    /// All sign changes of `x_c^(m)` in `(0, u_end)`, in order, by the safe step of
    /// [`super::root`]: `|f| + f' u sign(f) - M u^2 / 2` with `M` the bound of `|x_c^(m+2)|`,
    /// the affine part's (`|c0| + |c1| u_end` for `m = 0`, `|c1|` for 1, 0 above) plus `sum |w_k|
    /// |lambda_k|^m e^{Re lambda_k u}` (every `Re lambda_k <= 0`); the same search as
    /// [`crate::wear::ContactSeries::roots`] (`series::sign_changes`, one pass over the terms
    /// per probe).
    pub fn roots(&self, m: i32, u_end: f64) -> Vec<f64> {
        sign_changes(u_end, |u| {
            self.terms.probe(
                u,
                m,
                SeriesProbe {
                    f: self.affine(u, m),
                    slope: self.affine(u, m + 1),
                    curv: self.affine_bound(u_end, m + 2),
                    scale: self.affine_bound(u_end, m),
                },
            )
        })
    }
}
