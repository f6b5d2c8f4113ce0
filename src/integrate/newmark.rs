//! The paper's integrator: Newmark's average-acceleration scheme (beta = 1/4, gamma = 1/2) with a
//! fixed step `dtau`, cut so that a step lands on each contact switch (the paper's "effective
//! time-stepping algorithm", Section 4).
//!
//! ```text
//! x_{n+1} = x_n + h v_n + h^2/4 (a_n + a_{n+1}),   v_{n+1} = v_n + h/2 (a_n + a_{n+1}),
//! M a_{n+1} + C_s v_{n+1} + K_s x_{n+1} = f cos(omega tau_{n+1}) + g_s e_c,
//! ```
//!
//! solved for `D = x_{n+1} - x_n` from `K_eff D = r`, `K_eff = K_s + (2/h) C_s + (4/h^2) M`,
//! `r = f_{n+1} + g_s e_c - K_s x_n + M (4/h v_n + a_n) + C_s v_n`, with `K_s`, `C_s` the
//! stiffness and damping of contact state `s` ([`System::stiffness_in`],
//! [`System::damping_in`]; `C_s = C` unless the contact dashpot is on). A step that would change the
//! contact state is replaced by the step of length `theta h` that ends on the threshold
//! (`theta` by the Illinois variant of regula falsi on `x_c(theta h) - threshold`).
//!
//! Within one contact state the scheme satisfies the discrete energy balance
//! `Delta(v^T M v / 2 + x^T K x / 2 + contact energy) = Delta x^T (f_n + f_{n+1}) / 2 - h vbar^T C_s vbar`
//! exactly (vbar = (v_n + v_{n+1}) / 2; the contact dashpot's dissipation is part of
//! `C_s`); [`NewmarkIntegrator::last_energy`] reports its terms. A step begins with the
//! acceleration of its own state's equation of motion, so the acceleration jump of the
//! dashpot at a switch needs no special treatment.

use super::{check_omega, Event, IntegrateError, Integrator, State, Step, Time};
use crate::model::{ContactState, ModelError, System};
use nalgebra::{DMatrix, DVector};

/// The terms of the discrete energy balance of the last Newmark step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepEnergy {
    /// Energy `v^T M v / 2 + x^T K x / 2 + k_c d^2 / 2` before the step.
    pub before: f64,
    /// The same after the step.
    pub after: f64,
    /// Work of the harmonic force, `Delta x^T (f_n + f_{n+1}) / 2`.
    pub work: f64,
    /// Damping dissipation `h vbar^T C_s vbar` (`C_s` the damping of the step's contact state,
    /// the contact dashpot included when it is on).
    pub dissipation: f64,
    /// Round-off magnitude of the balance (for a relative tolerance: `|residual()|` is a few
    /// `eps * scale`). The sum of `|before|, |after|, |work|, |dissipation|` plus, at both ends
    /// of the step, the magnitudes of the state terms: `|x|^T (|K_s| |x| + |f|)`,
    /// `|v|^T |M| |v|` and `|g_s| |x_c|`. The state terms carry the round-off of
    /// `x_{n+1} = x_n + D` (rounded to `eps |x|`, while `v_{n+1}` is formed from the unrounded
    /// `D`), which leaves about `eps |x| |K x - f|` in the balance; without them a large force on
    /// a small state gives `|residual| / scale` without bound (tests/newmark.rs,
    /// `energy_balance_with_large_force_and_small_state`).
    pub scale: f64,
}

impl StepEnergy {
    /// `after - before - work + dissipation`: zero up to round-off.
    pub fn residual(&self) -> f64 {
        self.after - self.before - self.work + self.dissipation
    }
}

/// Newmark average-acceleration integrator with step cutting at contact switches.
#[derive(Debug, Clone)]
pub struct NewmarkIntegrator {
    sys: System,
    omega: f64,
    t_period: f64,
    h: f64,
    minv: DMatrix<f64>,
    /// `K_eff^-1` of each contact state at the nominal step.
    keff_inv: [DMatrix<f64>; 3],
    k_state: [DMatrix<f64>; 3],
    /// Damping matrix `C_s` of each contact state.
    c_state: [DMatrix<f64>; 3],
    /// Energy terms of the last step, if recording is on.
    last: Option<StepEnergy>,
    record_energy: bool,
    /// The load as a sampled signal ([`NewmarkIntegrator::with_signal`]) and the tau of the
    /// current step's period start (set by `step`).
    signal: Option<(std::sync::Arc<super::signal::Signal>, f64)>,
}

struct Trial {
    x: DVector<f64>,
    v: DVector<f64>,
}

impl NewmarkIntegrator {
    /// Prepare the integrator of `sys` at forcing frequency `omega` with fixed step `dtau`.
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] for `omega` or `dtau` not finite and positive;
    /// [`IntegrateError::Model`] if `K_eff` or `M` is singular.
    pub fn new(sys: &System, omega: f64, dtau: f64) -> Result<NewmarkIntegrator, IntegrateError> {
        check_omega(omega)?;
        if !(dtau.is_finite() && dtau > 0.0) {
            return Err(IntegrateError::InvalidParameter {
                key: "dt".into(),
                value: dtau.to_string(),
                allowed: "a finite number > 0".into(),
            });
        }
        let minv = sys
            .mass
            .clone()
            .try_inverse()
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let k_state = ContactState::ALL.map(|s| sys.stiffness_in(s));
        let c_state = ContactState::ALL.map(|s| sys.damping_in(s));
        let mut keff_inv = Vec::with_capacity(3);
        for (k, c) in k_state.iter().zip(&c_state) {
            keff_inv.push(
                keff(sys, k, c, dtau)
                    .try_inverse()
                    .ok_or_else(|| ModelError::Linalg("K_eff is singular".into()))?,
            );
        }
        let keff_inv: [DMatrix<f64>; 3] = keff_inv
            .try_into()
            .map_err(|_| ModelError::Linalg("internal".into()))?;
        Ok(NewmarkIntegrator {
            sys: sys.clone(),
            omega,
            t_period: std::f64::consts::TAU / omega,
            h: dtau,
            minv,
            keff_inv,
            k_state,
            c_state,
            last: None,
            record_energy: false,
            signal: None,
        })
    }

    /// Turn recording of the per-step energy balance on or off (off by default).
    pub fn record_energy(&mut self, on: bool) {
        self.record_energy = on;
        if !on {
            self.last = None;
        }
    }

    /// The energy terms of the last step (when recording is on).
    pub fn last_energy(&self) -> Option<StepEnergy> {
        self.last
    }

    /// The nominal step dtau.
    pub fn dtau(&self) -> f64 {
        self.h
    }

    fn force_at(&self, phase: f64) -> DVector<f64> {
        if let Some((sig, tau_period)) = &self.signal {
            return &self.sys.force * sig.value(tau_period + phase);
        }
        &self.sys.force * (self.omega * phase).cos()
    }

    /// Replace the harmonic load `f cos(omega tau)` by `f s(tau)`, the sampled signal with
    /// first-order hold of [`super::signal`] (the same load the exact integrator takes). The
    /// steps do not stop at the sample times.
    pub fn with_signal(mut self, signal: std::sync::Arc<super::signal::Signal>) -> Self {
        self.signal = Some((signal, 0.0));
        self
    }

    /// Acceleration from the equation of motion in contact state `st`.
    fn accel(
        &self,
        st: ContactState,
        x: &DVector<f64>,
        v: &DVector<f64>,
        phase: f64,
    ) -> DVector<f64> {
        let mut rhs =
            self.force_at(phase) - &self.k_state[st.index()] * x - &self.c_state[st.index()] * v;
        rhs[self.sys.contact.dof] += self.sys.contact_load(st);
        &self.minv * rhs
    }

    /// One Newmark step of length `h` from `(x, v)` at `phase` in state `st`.
    fn trial(
        &self,
        st: ContactState,
        x: &DVector<f64>,
        v: &DVector<f64>,
        phase: f64,
        h: f64,
    ) -> Trial {
        let a = self.accel(st, x, v, phase);
        let ks = &self.k_state[st.index()];
        let cs = &self.c_state[st.index()];
        let mut r =
            self.force_at(phase + h) - ks * x + &self.sys.mass * (v * (4.0 / h) + &a) + cs * v;
        r[self.sys.contact.dof] += self.sys.contact_load(st);
        let d = if h == self.h {
            &self.keff_inv[st.index()] * r
        } else {
            keff(&self.sys, ks, cs, h)
                .lu()
                .solve(&r)
                .unwrap_or_else(|| DVector::from_element(x.len(), f64::NAN))
        };
        let vn = &d * (2.0 / h) - v;
        Trial { x: x + d, v: vn }
    }

    fn energy_terms(
        &self,
        st: ContactState,
        x0: &DVector<f64>,
        v0: &DVector<f64>,
        t: &Trial,
        phase: f64,
        h: f64,
    ) -> StepEnergy {
        let before = self.sys.energy(x0, v0);
        let after = self.sys.energy(&t.x, &t.v);
        let dx = &t.x - x0;
        let fbar = (self.force_at(phase) + self.force_at(phase + h)) * 0.5;
        let work = dx.dot(&fbar);
        let vbar = (v0 + &t.v) * 0.5;
        let dissipation = h * vbar.dot(&(&self.c_state[st.index()] * &vbar));
        let ks = &self.k_state[st.index()];
        let (dof, gs) = (self.sys.contact.dof, self.sys.contact_load(st).abs());
        let mut scale = before.abs() + after.abs() + work.abs() + dissipation.abs();
        for (x, v) in [(x0, v0), (&t.x, &t.v)] {
            // |x|^T (|K_s| |x| + |f|) + |v|^T |M| |v| + |g_s| |x_c|: round-off of the state terms.
            scale += abs_form(ks, x, x)
                + x.iter()
                    .zip(self.sys.force.iter())
                    .map(|(a, f)| (a * f).abs())
                    .sum::<f64>();
            scale += abs_form(&self.sys.mass, v, v) + gs * x[dof].abs();
        }
        StepEnergy {
            before,
            after,
            work,
            dissipation,
            scale,
        }
    }
}

/// `sum_i |a_i| sum_j |m_ij| |b_j|`.
fn abs_form(m: &DMatrix<f64>, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    let n = a.len();
    (0..n)
        .map(|i| a[i].abs() * (0..n).map(|j| m[(i, j)].abs() * b[j].abs()).sum::<f64>())
        .sum()
}

fn keff(sys: &System, ks: &DMatrix<f64>, cs: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    ks + cs * (2.0 / h) + &sys.mass * (4.0 / (h * h))
}

impl Integrator for NewmarkIntegrator {
    fn system(&self) -> &System {
        &self.sys
    }

    fn omega(&self) -> f64 {
        self.omega
    }

    fn step(&mut self, state: &mut State, until: Time) -> Result<Step, IntegrateError> {
        // The SSE/AVX transition penalty the exact integrator pays after a faer
        // eigendecomposition hits Newmark's libm `cos` and nalgebra loops too (measured 1.32x
        // at 8 elements, `docs/performance.md`); values unchanged.
        super::exact::clear_upper_vector_state();
        let remaining = state.time.until(until, self.t_period);
        if remaining <= 0.0 {
            return Ok(Step::Reached);
        }
        // Land exactly on `until` when the remaining time is (within round-off) one step or less.
        let reaches = remaining <= self.h * (1.0 + 1e-12);
        let h = if reaches { remaining } else { self.h };
        let n = self.sys.ndof();
        let x0 = state.y.rows(0, n).into_owned();
        let v0 = state.y.rows(n, n).into_owned();
        let phase = state.time.phase;
        if let Some((_, tau_period)) = self.signal.as_mut() {
            *tau_period = state.time.period as f64 * self.t_period;
        }
        let st = state.contact;
        let c = &self.sys.contact;
        let (gap1, gap2, dof) = (c.gap1, c.gap2, c.dof);
        let t = self.trial(st, &x0, &v0, phase, h);
        if !t.x.iter().chain(t.v.iter()).all(|z| z.is_finite()) {
            return Err(IntegrateError::NonFinite {
                tau: state.time.tau(self.t_period),
            });
        }
        let new_state = ContactState::of_displacement(t.x[dof], gap1, gap2);
        if new_state == st {
            if self.record_energy {
                self.last = Some(self.energy_terms(st, &x0, &v0, &t, phase, h));
            }
            state.y.rows_mut(0, n).copy_from(&t.x);
            state.y.rows_mut(n, n).copy_from(&t.v);
            if reaches {
                state.time = until;
                return Ok(Step::Reached);
            }
            state.time = state.time.add(h, self.t_period);
            return Ok(Step::Internal);
        }
        // A switch within the step: which threshold, and the cut step landing on it.
        let (thr, target) = match (st, new_state) {
            (ContactState::Free, s) => (
                if s == ContactState::Site1 {
                    gap1
                } else {
                    -gap2
                },
                s,
            ),
            (ContactState::Site1, _) => (gap1, ContactState::Free),
            (ContactState::Site2, _) => (-gap2, ContactState::Free),
        };
        let g = |theta: f64| self.trial(st, &x0, &v0, phase, theta * h).x[dof] - thr;
        let (mut a, mut b) = (0.0, 1.0);
        let (mut ga, mut gb) = (x0[dof] - thr, t.x[dof] - thr);
        let mut side = 0i8;
        let mut theta = 1.0;
        // Illinois regula falsi to a root in theta; 100 iterations are far more than the
        // superlinear method needs for round-off (typically < 10).
        for _ in 0..100 {
            theta = (a * gb - b * ga) / (gb - ga);
            if !(theta > a && theta < b) {
                theta = 0.5 * (a + b);
            }
            let gt = g(theta);
            if gt == 0.0 || (b - a) < 4.0 * f64::EPSILON {
                break;
            }
            if gt.signum() == gb.signum() {
                b = theta;
                gb = gt;
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            } else {
                a = theta;
                ga = gt;
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            }
            if gt.abs() <= 4.0 * f64::EPSILON * thr.abs() {
                break;
            }
        }
        let hc = theta * h;
        let mut tc = self.trial(st, &x0, &v0, phase, hc);
        if self.record_energy {
            self.last = Some(self.energy_terms(st, &x0, &v0, &tc, phase, hc));
        }
        tc.x[dof] = thr;
        state.y.rows_mut(0, n).copy_from(&tc.x);
        state.y.rows_mut(n, n).copy_from(&tc.v);
        state.time = state.time.add(hc, self.t_period);
        state.contact = target;
        Ok(Step::Contact(Event::switch(
            st,
            target,
            state.time,
            self.t_period,
            thr,
            tc.v[dof],
        )))
    }
}
