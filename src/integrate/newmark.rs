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
//! `r = f_{n+1} + g_s - K_s x_n + M (4/h v_n + a_n) + C_s v_n`, with `K_s`, `C_s`, `g_s` the
//! stiffness, damping and constant contact load of contact state `s` (the engaged faces;
//! [`System::stiffness_in`], [`System::damping_in`], [`System::contact_load`]) and
//! `f(tau) = (force + omega^2 base) cos(omega tau) + force_sin sin(omega tau)` (the phased loads
//! and the base excitation of [`System`]). `K_eff^-1` of each visited state at the nominal step
//! is built on the state's first entry and kept. A step that takes a face across its threshold
//! is replaced by the step of length `theta h` that ends on the earliest crossing (`theta` by the
//! Illinois variant of regula falsi on `x_d(theta h) - threshold`); the site is pinned on the
//! threshold and the face toggled, other faces within round-off of theirs and moving across at
//! the same instant.
//!
//! Within one contact state the scheme satisfies the discrete energy balance
//! `Delta(v^T M v / 2 + x^T K x / 2 + contact energy) = Delta x^T (f_n + f_{n+1}) / 2 - h vbar^T C_s vbar`
//! exactly (vbar = (v_n + v_{n+1}) / 2; the faces' dashpots' dissipation is part of
//! `C_s`); [`NewmarkIntegrator::last_energy`] reports its terms. A step begins with the
//! acceleration of its own state's equation of motion, so the acceleration jump of a
//! dashpot at a switch needs no special treatment. Second order in `dtau` against the exact
//! integrator (`tests/integrate/supports_newmark.rs`).
//!
//! For the paper's one-site rod every floating-point operation is that of the one-site scheme
//! this one replaced.

use super::{check_omega, Event, EventKind, IntegrateError, Integrator, State, Step, Time};
use crate::model::{FaceId, FaceSet, ModelError, Side, System};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// The terms of the discrete energy balance of the last Newmark step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepEnergy {
    /// Energy `v^T M v / 2 + x^T K x / 2 + sum k d^2 / 2` (the engaged faces') before the step.
    pub before: f64,
    /// The same after the step.
    pub after: f64,
    /// Work of the harmonic force, `Delta x^T (f_n + f_{n+1}) / 2`.
    pub work: f64,
    /// Damping dissipation `h vbar^T C_s vbar` (`C_s` the damping of the step's contact state,
    /// the faces' dashpots included).
    pub dissipation: f64,
    /// Round-off magnitude of the balance (for a relative tolerance: `|residual()|` is a few
    /// `eps * scale`). The sum of `|before|, |after|, |work|, |dissipation|` plus, at both ends
    /// of the step, the magnitudes of the state terms: `|x|^T (|K_s| |x| + |f|)`,
    /// `|v|^T |M| |v|` and `|g_s|^T |x|`. The state terms carry the round-off of
    /// `x_{n+1} = x_n + D` (rounded to `eps |x|`, while `v_{n+1}` is formed from the unrounded
    /// `D`), which leaves about `eps |x| |K x - f|` in the balance; without them a large force on
    /// a small state gives `|residual| / scale` without bound (tests/integrate/newmark.rs,
    /// `energy_balance_with_large_force_and_small_state`).
    pub scale: f64,
}

impl StepEnergy {
    /// `after - before - work + dissipation`: zero up to round-off.
    pub fn residual(&self) -> f64 {
        self.after - self.before - self.work + self.dissipation
    }
}

/// The matrices of one contact state.
#[derive(Debug, Clone)]
struct StateMats {
    k: DMatrix<f64>,
    c: DMatrix<f64>,
    /// The constant contact load `g_s` (n).
    g: DVector<f64>,
    /// `K_eff^-1` at the nominal step.
    keff_inv: DMatrix<f64>,
}

/// Newmark average-acceleration integrator with step cutting at contact switches.
#[derive(Debug, Clone)]
pub struct NewmarkIntegrator {
    sys: System,
    omega: f64,
    t_period: f64,
    h: f64,
    minv: DMatrix<f64>,
    /// The cosine load `force + omega^2 base` (exactly `force` without base excitation).
    fcos: DVector<f64>,
    /// The sine load `force_sin`, when nonzero.
    fsin: Option<DVector<f64>>,
    /// The matrices of each state entered so far.
    mats: HashMap<FaceSet, StateMats>,
    /// Energy terms of the last step, if recording is on.
    last: Option<StepEnergy>,
    record_energy: bool,
    /// The load as a sampled signal ([`NewmarkIntegrator::with_signal`]), its load vector, and
    /// the tau of the current step's period start (set by `step`).
    signal: Option<(std::sync::Arc<super::signal::Signal>, DVector<f64>, f64)>,
    /// The switches of the last [`Step::Contact`].
    events: Vec<Event>,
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
    /// [`IntegrateError::Model`] for bad sites or a singular `M`.
    pub fn new(sys: &System, omega: f64, dtau: f64) -> Result<NewmarkIntegrator, IntegrateError> {
        check_omega(omega)?;
        if !(dtau.is_finite() && dtau > 0.0) {
            return Err(IntegrateError::InvalidParameter {
                key: "dt".into(),
                value: dtau.to_string(),
                allowed: "a finite number > 0".into(),
            });
        }
        sys.check()?;
        let minv = sys
            .mass
            .clone()
            .try_inverse()
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        let sine = sys.sine_load(omega);
        let fsin = sine.iter().any(|f| *f != 0.0).then_some(sine);
        let mut integ = NewmarkIntegrator {
            sys: sys.clone(),
            omega,
            t_period: std::f64::consts::TAU / omega,
            h: dtau,
            minv,
            fcos: sys.cosine_load(omega),
            fsin,
            mats: HashMap::new(),
            last: None,
            record_energy: false,
            signal: None,
            events: Vec::new(),
        };
        // The free state and each single face, as the one-site scheme built its three states
        // up front (a singular K_eff is found here).
        integ.ensure(FaceSet::FREE)?;
        let faces: Vec<FaceId> = sys.faces().collect();
        for f in faces {
            integ.ensure(FaceSet::FREE.toggled_face(f))?;
        }
        Ok(integ)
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

    fn ensure(&mut self, s: FaceSet) -> Result<(), IntegrateError> {
        if self.mats.contains_key(&s) {
            return Ok(());
        }
        let k = self.sys.stiffness_in(s);
        let c = self.sys.damping_in(s);
        let keff_inv = keff(&self.sys, &k, &c, self.h)
            .try_inverse()
            .ok_or_else(|| ModelError::Linalg("K_eff is singular".into()))?;
        let g = self.sys.contact_load(s);
        self.mats.insert(s, StateMats { k, c, g, keff_inv });
        Ok(())
    }

    fn force_at(&self, phase: f64) -> DVector<f64> {
        if let Some((sig, f, tau_period)) = &self.signal {
            return f * sig.value(tau_period + phase);
        }
        match &self.fsin {
            None => &self.fcos * (self.omega * phase).cos(),
            Some(fs) => {
                let (sn, cs) = (self.omega * phase).sin_cos();
                &self.fcos * cs + fs * sn
            }
        }
    }

    /// Replace the harmonic load by `f s(tau)`, the sampled signal with first-order hold of
    /// [`super::signal`] and its load vector `f` (the same load the exact integrator takes). The
    /// steps do not stop at the sample times.
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] (key `base.fixed_stops`) for a model with the stops
    /// fixed in space and a base amplitude: its base's own loads are the exact integrator's
    /// (`ExactIntegrator::with_signal_and_base`), not built here.
    pub fn with_signal(
        mut self,
        signal: std::sync::Arc<super::signal::Signal>,
    ) -> Result<Self, IntegrateError> {
        if self.sys.base_strain.is_some() {
            return Err(IntegrateError::InvalidParameter {
                key: "base.fixed_stops".into(),
                value: "true".into(),
                allowed: "false for a signal load with Newmark (a moving base with the stops fixed in space: the exact integrator)".into(),
            });
        }
        let f = super::signal::signal_load_vector(&self.sys);
        self.signal = Some((signal, f, 0.0));
        Ok(self)
    }

    /// `rhs + g_s` (the contact load of the engaged faces, added at their dofs).
    fn add_contact_load(&self, st: FaceSet, rhs: &mut DVector<f64>) {
        let g = &self.mats[&st].g;
        if self.sys.constant.is_some() {
            // The constant load is on every dof, not only the engaged faces'.
            *rhs += g;
            return;
        }
        for (i, _, _) in self.sys.engaged(st) {
            let d = self.sys.sites[i].dof;
            rhs[d] += g[d];
        }
    }

    /// Acceleration from the equation of motion in contact state `st`.
    fn accel(&self, st: FaceSet, x: &DVector<f64>, v: &DVector<f64>, phase: f64) -> DVector<f64> {
        let m = &self.mats[&st];
        let mut rhs = self.force_at(phase) - &m.k * x - &m.c * v;
        self.add_contact_load(st, &mut rhs);
        &self.minv * rhs
    }

    /// One Newmark step of length `h` from `(x, v)` at `phase` in state `st`.
    fn trial(&self, st: FaceSet, x: &DVector<f64>, v: &DVector<f64>, phase: f64, h: f64) -> Trial {
        let a = self.accel(st, x, v, phase);
        let m = &self.mats[&st];
        let (ks, cs) = (&m.k, &m.c);
        let mut r =
            self.force_at(phase + h) - ks * x + &self.sys.mass * (v * (4.0 / h) + &a) + cs * v;
        self.add_contact_load(st, &mut r);
        let d = if h == self.h {
            &m.keff_inv * r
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
        st: FaceSet,
        x0: &DVector<f64>,
        v0: &DVector<f64>,
        t: &Trial,
        phase: f64,
        h: f64,
    ) -> StepEnergy {
        let m = &self.mats[&st];
        let before = self.sys.energy(x0, v0);
        let after = self.sys.energy(&t.x, &t.v);
        let dx = &t.x - x0;
        let fbar = (self.force_at(phase) + self.force_at(phase + h)) * 0.5;
        let work = dx.dot(&fbar);
        let vbar = (v0 + &t.v) * 0.5;
        let dissipation = h * vbar.dot(&(&m.c * &vbar));
        let mut scale = before.abs() + after.abs() + work.abs() + dissipation.abs();
        for (x, v) in [(x0, v0), (&t.x, &t.v)] {
            // |x|^T (|K_s| |x| + |f|) + |v|^T |M| |v| + |g_s|^T |x|: round-off of the state terms
            // (`|f|` the load amplitudes, cosine and sine parts).
            let fs = self.fsin.as_ref();
            scale += abs_form(&m.k, x, x)
                + x.iter()
                    .zip(self.fcos.iter())
                    .enumerate()
                    .map(|(i, (a, f))| (a * f).abs() + fs.map_or(0.0, |fs| (a * fs[i]).abs()))
                    .sum::<f64>();
            scale += abs_form(&self.sys.mass, v, v)
                + x.iter()
                    .zip(m.g.iter())
                    .map(|(a, g)| (a * g).abs())
                    .sum::<f64>();
        }
        StepEnergy {
            before,
            after,
            work,
            dissipation,
            scale,
        }
    }

    /// The fraction `theta` of the step `h` at which site dof `d` reaches the threshold `thr`
    /// (`ga = x_d(0) - thr`, `gb = x_d(h) - thr` of opposite signs): Illinois regula falsi.
    #[allow(clippy::too_many_arguments)]
    fn cut(
        &self,
        st: FaceSet,
        x0: &DVector<f64>,
        v0: &DVector<f64>,
        phase: f64,
        h: f64,
        d: usize,
        thr: f64,
        mut ga: f64,
        mut gb: f64,
    ) -> f64 {
        let g = |theta: f64| self.trial(st, x0, v0, phase, theta * h).x[d] - thr;
        let (mut a, mut b) = (0.0, 1.0);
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
        theta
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

/// Whether face `side` of site `j` is crossed between `x0` and `x1` (its site's displacement at
/// the step's ends) in state `st`: a face engaged in `st` is left when `x` comes back to its
/// threshold (`x <= g`, resp. `x >= -g`); a free face is entered beyond it. The threshold.
fn crossed(side: Side, gap: f64, engaged: bool, x1: f64) -> Option<f64> {
    let thr = match side {
        Side::Pos => gap,
        Side::Neg => -gap,
    };
    let inside = match side {
        Side::Pos => x1 > thr,
        Side::Neg => x1 < thr,
    };
    (inside != engaged).then_some(thr)
}

impl Integrator for NewmarkIntegrator {
    fn system(&self) -> &System {
        &self.sys
    }

    fn omega(&self) -> f64 {
        self.omega
    }

    fn events(&self) -> &[Event] {
        &self.events
    }

    fn step(&mut self, state: &mut State, until: Time) -> Result<Step, IntegrateError> {
        // The SSE/AVX transition penalty the exact integrator pays after a faer
        // eigendecomposition hits Newmark's libm `cos` and nalgebra loops too (measured 1.32x
        // at 8 elements, `docs/performance.md`); values unchanged.
        super::exact::clear_upper_vector_state();
        self.events.clear();
        let remaining = state.time.until(until, self.t_period);
        if remaining <= 0.0 {
            return Ok(Step::Reached);
        }
        // Land exactly on `until` when the remaining time is (within round-off) one step or less.
        let reaches = remaining <= self.h * (1.0 + 1e-12);
        let h = if reaches { remaining } else { self.h };
        let n = self.sys.ndof();
        let st = state.faces;
        self.ensure(st)?;
        let x0 = state.y.rows(0, n).into_owned();
        let v0 = state.y.rows(n, n).into_owned();
        let phase = state.time.phase;
        if let Some((_, _, tau_period)) = self.signal.as_mut() {
            *tau_period = state.time.period as f64 * self.t_period;
        }
        let t = self.trial(st, &x0, &v0, phase, h);
        if !t.x.iter().chain(t.v.iter()).all(|z| z.is_finite()) {
            return Err(IntegrateError::NonFinite {
                tau: state.time.tau(self.t_period),
            });
        }
        // The faces crossed by the full step, each with its cut theta; the earliest wins.
        let mut best: Option<(f64, FaceId, f64)> = None;
        for (j, site) in self.sys.sites.iter().enumerate() {
            let d = site.dof;
            for side in [Side::Pos, Side::Neg] {
                let Some(f) = site.face(side) else { continue };
                let Some(thr) = crossed(side, f.gap, st.engaged(j, side), t.x[d]) else {
                    continue;
                };
                let theta = self.cut(st, &x0, &v0, phase, h, d, thr, x0[d] - thr, t.x[d] - thr);
                if best.is_none_or(|b| theta < b.0) {
                    best = Some((theta, FaceId::new(j, side), thr));
                }
            }
        }
        let Some((theta, face0, _)) = best else {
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
        };
        let hc = theta * h;
        let mut tc = self.trial(st, &x0, &v0, phase, hc);
        if self.record_energy {
            self.last = Some(self.energy_terms(st, &x0, &v0, &tc, phase, hc));
        }
        state.time = state.time.add(hc, self.t_period);
        let tau = state.time.tau(self.t_period);
        let mut to = st;
        let mut first = None;
        for (j, site) in self.sys.sites.iter().enumerate() {
            let d = site.dof;
            for side in [Side::Pos, Side::Neg] {
                let Some(f) = site.face(side) else { continue };
                let face = FaceId::new(j, side);
                let engaged = st.engaged(j, side);
                let thr = match side {
                    Side::Pos => f.gap,
                    Side::Neg => -f.gap,
                };
                // The earliest crossing, and every other face at its round-off level moving
                // across (simultaneous crossings).
                let sigma = if engaged == (side == Side::Pos) {
                    1.0
                } else {
                    -1.0
                };
                let moving_across = sigma * tc.v[d] < 0.0;
                let tol = 4.0 * f64::EPSILON * (thr.abs() + tc.x[d].abs()).max(1e-300);
                if face == face0 || ((tc.x[d] - thr).abs() <= tol && moving_across) {
                    tc.x[d] = thr;
                    let e = Event {
                        time: state.time,
                        tau,
                        face,
                        kind: if engaged {
                            EventKind::Leave
                        } else {
                            EventKind::Enter
                        },
                        x: thr,
                        v: tc.v[d],
                    };
                    if face == face0 {
                        first = Some(e);
                    }
                    self.events.push(e);
                    to = to.toggled_face(face);
                }
            }
        }
        // The first crossing's event first.
        if let Some(i) = self.events.iter().position(|e| e.face == face0) {
            self.events[..=i].rotate_right(1);
        }
        state.y.rows_mut(0, n).copy_from(&tc.x);
        state.y.rows_mut(n, n).copy_from(&tc.v);
        state.faces = to;
        let first = first.unwrap_or(self.events[0]);
        Ok(Step::Contact(first))
    }
}
