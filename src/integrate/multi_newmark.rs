//! Newmark's average-acceleration scheme (beta = 1/4, gamma = 1/2, the scheme of
//! [`super::newmark`]) for a rod on several supports ([`Supported`], issue 14): the contact model
//! of [`super::multi::MultiExact`] (per-face springs and dashpots, a [`FaceSet`] state) with a
//! fixed step `dtau` cut so that a step lands on each face's crossing.
//!
//! ```text
//! x_{n+1} = x_n + h v_n + h^2/4 (a_n + a_{n+1}),   v_{n+1} = v_n + h/2 (a_n + a_{n+1}),
//! M a_{n+1} + C_s v_{n+1} + K_s x_{n+1} = f(tau_{n+1}) + g_s,
//! ```
//!
//! with `K_s`, `C_s`, `g_s` the stiffness, damping and constant contact load of the face set `s`
//! ([`Supported::stiffness_in`], [`Supported::damping_in`], [`Supported::contact_load`]) and
//! `f(tau) = force cos(omega tau) + force_sin sin(omega tau) + omega^2 base cos(omega tau)` (the
//! phased loads and the base excitation of [`Supported`]). `K_eff^-1` of each visited state at
//! the nominal step is built on the state's first entry and cached.
//!
//! A step that takes a face across its threshold (`g < 0` at the step's end, `g` the switch
//! function of [`super::multi`]: `x_d - g_face` or `g_face - x_d`, `>= 0` on the current side)
//! is replaced by the step of length `theta h` ending on the earliest such crossing (`theta` by
//! the Illinois variant of regula falsi per crossing face, as [`super::newmark`]); the site's
//! displacement is pinned on the threshold and the face toggled. Other faces within round-off
//! of their threshold at the cut and moving across are toggled at the same instant.
//!
//! Within one state the scheme satisfies the discrete energy balance of [`super::newmark`]:
//! `Delta(v^T M v / 2 + x^T K x / 2 + sum_engaged k (x_d -+ g)^2 / 2) = Delta x^T (f_n + f_{n+1}) / 2
//! - h vbar^T C_s vbar` (the faces' dashpots are part of `C_s`), reported per step by
//! [`MultiNewmark::last_energy`]. Second order in `dtau` against the exact integrator:
//! `tests/supports_newmark.rs`.

use super::multi::{FaceEvent, MultiState};
use super::newmark::StepEnergy;
use super::{check_omega, EventKind, IntegrateError};
use crate::model::supports::{FaceSet, Side, Site, Supported};
use crate::model::ModelError;
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// What one [`MultiNewmark::step`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NewmarkStep {
    /// A full step inside one contact state.
    Internal,
    /// A cut step ending on one or more face switches ([`MultiNewmark::events`]).
    Contact,
    /// The requested time was reached exactly.
    Reached,
}

/// The matrices of one face set.
#[derive(Debug, Clone)]
struct StateMats {
    k: DMatrix<f64>,
    c: DMatrix<f64>,
    g: DVector<f64>,
    keff_inv: DMatrix<f64>,
}

/// Newmark average-acceleration integrator of a [`Supported`] system with step cutting at
/// every face crossing (module docs).
#[derive(Debug, Clone)]
pub struct MultiNewmark {
    sup: Supported,
    omega: f64,
    t_period: f64,
    h: f64,
    minv: DMatrix<f64>,
    mats: HashMap<FaceSet, StateMats>,
    events: Vec<FaceEvent>,
    last: Option<StepEnergy>,
    record_energy: bool,
}

struct Trial {
    x: DVector<f64>,
    v: DVector<f64>,
}

/// The switch function of face `side` of `site` in state `st` (engaged: `>= 0` while it stays
/// engaged; not engaged: `>= 0` while it stays open), with the threshold it crosses at zero.
fn switch_fn(site: &Site, j: usize, side: Side, st: FaceSet, xd: f64) -> Option<(f64, f64)> {
    let f = site.face(side)?;
    let thr = match side {
        Side::Pos => f.gap,
        Side::Neg => -f.gap,
    };
    // Positive face: engaged while x > thr; negative face: engaged while x < thr.
    let inside = match side {
        Side::Pos => xd - thr,
        Side::Neg => thr - xd,
    };
    Some((if st.engaged(j, side) { inside } else { -inside }, thr))
}

impl MultiNewmark {
    /// Prepare the integrator of `sup` at `omega` with the fixed step `dtau`.
    ///
    /// # Errors
    /// [`IntegrateError::InvalidParameter`] for `omega` or `dtau` not finite and positive;
    /// [`IntegrateError::Model`] for bad sites or a singular `M`.
    pub fn new(sup: &Supported, omega: f64, dtau: f64) -> Result<MultiNewmark, IntegrateError> {
        check_omega(omega)?;
        if !(dtau.is_finite() && dtau > 0.0) {
            return Err(IntegrateError::InvalidParameter {
                key: "dt".into(),
                value: dtau.to_string(),
                allowed: "a finite number > 0".into(),
            });
        }
        sup.check()?;
        let minv = sup
            .sys
            .mass
            .clone()
            .try_inverse()
            .ok_or_else(|| ModelError::Linalg("mass matrix is singular".into()))?;
        Ok(MultiNewmark {
            sup: sup.clone(),
            omega,
            t_period: std::f64::consts::TAU / omega,
            h: dtau,
            minv,
            mats: HashMap::new(),
            events: Vec::new(),
            last: None,
            record_energy: false,
        })
    }

    /// The system integrated.
    pub fn system(&self) -> &Supported {
        &self.sup
    }

    /// The forcing frequency.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The forcing period `2 pi / omega`.
    pub fn period(&self) -> f64 {
        self.t_period
    }

    /// The nominal step dtau.
    pub fn dtau(&self) -> f64 {
        self.h
    }

    /// The switches of the last [`NewmarkStep::Contact`] (the earliest crossing first).
    pub fn events(&self) -> &[FaceEvent] {
        &self.events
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

    fn ensure(&mut self, s: FaceSet) -> Result<(), IntegrateError> {
        if self.mats.contains_key(&s) {
            return Ok(());
        }
        let k = self.sup.stiffness_in(s);
        let c = self.sup.damping_in(s);
        let keff_inv = keff(&self.sup.sys.mass, &k, &c, self.h)
            .try_inverse()
            .ok_or_else(|| ModelError::Linalg("K_eff is singular".into()))?;
        let g = self.sup.contact_load(s);
        self.mats.insert(s, StateMats { k, c, g, keff_inv });
        Ok(())
    }

    /// The load at `phase` within a period.
    fn force_at(&self, phase: f64) -> DVector<f64> {
        let (sn, cs) = (self.omega * phase).sin_cos();
        let w2 = self.omega * self.omega;
        let s = &self.sup;
        DVector::from_fn(s.ndof(), |i, _| {
            (s.sys.force[i] + w2 * s.base[i]) * cs + s.force_sin[i] * sn
        })
    }

    fn trial(&self, st: FaceSet, x: &DVector<f64>, v: &DVector<f64>, phase: f64, h: f64) -> Trial {
        let m = &self.mats[&st];
        let a = &self.minv * (self.force_at(phase) + &m.g - &m.k * x - &m.c * v);
        let r = self.force_at(phase + h) + &m.g - &m.k * x
            + &self.sup.sys.mass * (v * (4.0 / h) + &a)
            + &m.c * v;
        let d = if h == self.h {
            &m.keff_inv * r
        } else {
            keff(&self.sup.sys.mass, &m.k, &m.c, h)
                .lu()
                .solve(&r)
                .unwrap_or_else(|| DVector::from_element(x.len(), f64::NAN))
        };
        let vn = &d * (2.0 / h) - v;
        Trial { x: x + d, v: vn }
    }

    /// `v^T M v / 2 + x^T K x / 2 + sum k (x_d -+ g)^2 / 2` over the faces engaged in `st`.
    fn energy(&self, st: FaceSet, x: &DVector<f64>, v: &DVector<f64>) -> f64 {
        let s = &self.sup.sys;
        let mut e = 0.5 * v.dot(&(&s.mass * v)) + 0.5 * x.dot(&(&s.stiffness * x));
        for (i, side, f) in self.sup.engaged(st) {
            let xd = x[self.sup.sites[i].dof];
            let d = match side {
                Side::Pos => xd - f.gap,
                Side::Neg => xd + f.gap,
            };
            e += 0.5 * f.stiffness * d * d;
        }
        e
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
        let before = self.energy(st, x0, v0);
        let after = self.energy(st, &t.x, &t.v);
        let (f0, f1) = (self.force_at(phase), self.force_at(phase + h));
        let work = (&t.x - x0).dot(&((&f0 + &f1) * 0.5));
        let vbar = (v0 + &t.v) * 0.5;
        let dissipation = h * vbar.dot(&(&m.c * &vbar));
        let mut scale = before.abs() + after.abs() + work.abs() + dissipation.abs();
        for (x, v, f) in [(x0, v0, &f0), (&t.x, &t.v, &f1)] {
            // The round-off of the state terms, as `newmark::StepEnergy::scale`.
            scale += abs_form(&m.k, x, x)
                + x.iter()
                    .zip(f.iter())
                    .map(|(a, b)| (a * b).abs())
                    .sum::<f64>()
                + abs_form(&self.sup.sys.mass, v, v)
                + x.iter()
                    .zip(m.g.iter())
                    .map(|(a, b)| (a * b).abs())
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

    /// Advance `state` by one step (or less) towards `until`: stop at the first face crossing
    /// (with the simultaneous ones, [`MultiNewmark::events`]) or at `until`.
    ///
    /// # Errors
    /// [`IntegrateError::NonFinite`]; [`IntegrateError::Model`] if a new state's `K_eff` is
    /// singular.
    pub fn step(
        &mut self,
        state: &mut MultiState,
        until: Time,
    ) -> Result<NewmarkStep, IntegrateError> {
        self.events.clear();
        let remaining = state.time.until(until, self.t_period);
        if remaining <= 0.0 {
            return Ok(NewmarkStep::Reached);
        }
        let reaches = remaining <= self.h * (1.0 + 1e-12);
        let h = if reaches { remaining } else { self.h };
        let n = self.sup.ndof();
        let st = state.faces;
        self.ensure(st)?;
        let x0 = state.y.rows(0, n).into_owned();
        let v0 = state.y.rows(n, n).into_owned();
        let phase = state.time.phase;
        let t = self.trial(st, &x0, &v0, phase, h);
        if !t.x.iter().chain(t.v.iter()).all(|z| z.is_finite()) {
            return Err(IntegrateError::NonFinite {
                tau: state.time.tau(self.t_period),
            });
        }
        // The faces crossed by the full step, each with its cut theta.
        let mut best: Option<(f64, usize, Side, f64)> = None;
        for (j, site) in self.sup.sites.iter().enumerate() {
            let d = site.dof;
            for side in [Side::Pos, Side::Neg] {
                let Some((g1, thr)) = switch_fn(site, j, side, st, t.x[d]) else {
                    continue;
                };
                if g1 >= 0.0 {
                    continue;
                }
                let (g0, _) = switch_fn(site, j, side, st, x0[d]).expect("present");
                let theta = self.cut(st, &x0, &v0, phase, h, d, thr, g0.max(0.0), g1, |x| {
                    switch_fn(site, j, side, st, x).expect("present").0
                });
                if best.is_none_or(|b| theta < b.0) {
                    best = Some((theta, j, side, thr));
                }
            }
        }
        let Some((theta, j0, side0, _)) = best else {
            if self.record_energy {
                self.last = Some(self.energy_terms(st, &x0, &v0, &t, phase, h));
            }
            state.y.rows_mut(0, n).copy_from(&t.x);
            state.y.rows_mut(n, n).copy_from(&t.v);
            if reaches {
                state.time = until;
                return Ok(NewmarkStep::Reached);
            }
            state.time = state.time.add(h, self.t_period);
            return Ok(NewmarkStep::Internal);
        };
        let hc = theta * h;
        let mut tc = self.trial(st, &x0, &v0, phase, hc);
        if self.record_energy {
            self.last = Some(self.energy_terms(st, &x0, &v0, &tc, phase, hc));
        }
        state.time = state.time.add(hc, self.t_period);
        let tau = state.time.tau(self.t_period);
        let mut to = st;
        let sites = self.sup.sites.clone();
        for (j, site) in sites.iter().enumerate() {
            let d = site.dof;
            for side in [Side::Pos, Side::Neg] {
                let Some((g, thr)) = switch_fn(site, j, side, st, tc.x[d]) else {
                    continue;
                };
                // The earliest crossing, and every other face at its round-off level moving
                // across (simultaneous crossings).
                let sigma = if st.engaged(j, side) == (side == Side::Pos) {
                    1.0
                } else {
                    -1.0
                };
                let moving_across = sigma * tc.v[d] < 0.0;
                let tol = 4.0 * f64::EPSILON * (thr.abs() + tc.x[d].abs()).max(1e-300);
                if (j, side) == (j0, side0) || (g.abs() <= tol && moving_across) {
                    tc.x[d] = thr;
                    self.events.push(FaceEvent {
                        time: state.time,
                        tau,
                        site: j,
                        side,
                        kind: if st.engaged(j, side) {
                            EventKind::Leave
                        } else {
                            EventKind::Enter
                        },
                        x: thr,
                        v: tc.v[d],
                    });
                    to = to.toggled(j, side);
                }
            }
        }
        state.y.rows_mut(0, n).copy_from(&tc.x);
        state.y.rows_mut(n, n).copy_from(&tc.v);
        state.faces = to;
        Ok(NewmarkStep::Contact)
    }

    /// The fraction `theta` of the step `h` at which the switch function `gf` of the site dof
    /// `d` reaches zero (`ga >= 0` at the start, `gb < 0` at the end): Illinois regula falsi,
    /// as [`super::newmark`].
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
        gf: impl Fn(f64) -> f64,
    ) -> f64 {
        let g = |theta: f64| gf(self.trial(st, x0, v0, phase, theta * h).x[d]);
        let (mut a, mut b) = (0.0, 1.0);
        let mut side = 0i8;
        let mut theta = 1.0;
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
            if gt.abs() <= 4.0 * f64::EPSILON * thr.abs().max(f64::MIN_POSITIVE) {
                break;
            }
        }
        theta
    }
}

use super::Time;

/// `sum_i |a_i| sum_j |m_ij| |b_j|`.
fn abs_form(m: &DMatrix<f64>, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    let n = a.len();
    (0..n)
        .map(|i| a[i].abs() * (0..n).map(|j| m[(i, j)].abs() * b[j].abs()).sum::<f64>())
        .sum()
}

fn keff(mass: &DMatrix<f64>, ks: &DMatrix<f64>, cs: &DMatrix<f64>, h: f64) -> DMatrix<f64> {
    ks + cs * (2.0 / h) + mass * (4.0 / (h * h))
}
