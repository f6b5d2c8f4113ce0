//! Wear-driven gap evolution and lifetime (paper eqs. 10-13 and Section 6.2), for every face.
//!
//! The paper wears site 1 and site 2 of its rod: with the gap `x1` of site 1 as the control
//! parameter, `dx2/dx1 = <w>_2 / <w>_1` and the wear time `dT/dx1 = 1 / <w>_1` (eq. 13; `T` is
//! the paper's script-T, which contains the material parameter `k'`). Generalised to every face
//! of every site (Archard's law per face): the gap of face `f` grows as `dg_f / dT = r_f`,
//! `r_f = c_f (k_f / k_ref) <w>_f` (`c_f` the face's relative wear coefficient, default 1; `k_f`
//! its stiffness, `k_ref` the control face's; `<w>_f` in units of `k_f X0^2`). With the control
//! face's gap `g_ref` as the parameter: `dg_f / dg_ref = r_f / r_ref`, `dT / dg_ref = 1 / r_ref`.
//! For the paper's rod (control face `0+`, equal stiffness, `c_f = 1`) these are eq. 13 exactly,
//! operation for operation.
//!
//! Integrated by the classical fourth-order Runge-Kutta method in `g_ref`, each stage solving
//! the periodic orbit on Sigma_t at the stage's gaps by Newton from the last stage's orbit. The
//! gaps are set in the assembled [`System`] (a face's gap enters the model unscaled), so a stage
//! costs an orbit solve, not a model assembly.

use super::{orbit_work, Work};
use crate::integrate::{IntegrateError, State};
use crate::model::{FaceId, System};
use crate::orbit::{solve_with_periods, NewtonSettings, Orbit};
use crate::poincare::{face_name, PoincareMap, SectionKind};
use crate::simulation::{Runner, Schedule};
use serde::Serialize;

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
    /// Newton lost the orbit at the gaps `gaps` (`x1 = .., x2 = ..` for the paper's rod).
    #[error("orbit lost at {gaps}: {source}")]
    OrbitLost {
        /// The gaps, as text.
        gaps: String,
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

/// Why a wear path ended before its target: [`crate::stop::Stop`] (`no_impacts`,
/// `impacts_cease`, `failed`, `unstable`).
pub use crate::stop::Stop as WearStop;

/// Settings of a wear study (defaults in brackets).
#[derive(Debug, Clone)]
pub struct WearSettings {
    /// Forcing frequency omega.
    pub omega: f64,
    /// The control face: its gap is the parameter (eq. 13's `x1`; `0+`, the paper's site 1).
    pub control: FaceId,
    /// Target gap of the control face (the study runs from the model's gap to it).
    pub to: f64,
    /// Runge-Kutta step in the control gap (0.01).
    pub h: f64,
    /// Map iterates of the orbit on Sigma_t, i.e. its period in forcing periods (1).
    pub k: usize,
    /// Stop when the orbit loses stability (true; the paper follows stable branches).
    pub stop_unstable: bool,
    /// Per face of the model ([`System::faces`] order): relative wear coefficients `c_f`
    /// (module docs); empty = all 1.
    pub coeff: Vec<f64>,
    /// Newton settings.
    pub newton: NewtonSettings,
}

/// One point of the wear path.
#[derive(Debug, Clone)]
pub struct WearStep {
    /// The faces of the model, in [`System::faces`] order.
    pub faces: Vec<FaceId>,
    /// Per face: the gap (units of X0).
    pub gaps: Vec<f64>,
    /// Per face: the work-rate `<w>_f` (eq. 9; Fig. 14), units `k_f X0^2` per unit tau.
    pub rates: Vec<f64>,
    /// Per face: impacts per orbit period.
    pub impacts: Vec<usize>,
    /// The control face's gap (the path's parameter).
    pub control: f64,
    /// Wear time `T` (eq. 13, contains `k'`; Fig. 15).
    pub t: f64,
    /// The orbit is stable.
    pub stable: bool,
    /// Largest multiplier modulus.
    pub spectral_radius: f64,
    /// The orbit's start state.
    pub start: State,
}

impl WearStep {
    fn slot(&self, f: FaceId) -> Option<usize> {
        self.faces.iter().position(|&g| g == f)
    }

    /// The gap of face `f` (NaN for a face the model does not have).
    pub fn gap(&self, f: FaceId) -> f64 {
        self.slot(f).map_or(f64::NAN, |i| self.gaps[i])
    }

    /// The work-rate of face `f` (0 for a face the model does not have).
    pub fn rate(&self, f: FaceId) -> f64 {
        self.slot(f).map_or(0.0, |i| self.rates[i])
    }

    /// The impacts per period on face `f`.
    pub fn impacts_on(&self, f: FaceId) -> usize {
        self.slot(f).map_or(0, |i| self.impacts[i])
    }
}

/// The incremental against the linear lifetime for one target.
#[derive(Debug, Clone, Serialize)]
pub struct Lifetime {
    /// Target gap of the control face.
    pub target_gap: f64,
    /// Wear depth `target_gap - g_ref(0)`.
    pub wear_depth: f64,
    /// Wear time by the incremental approach (this study), `None` if the target was not reached.
    pub incremental: Option<f64>,
    /// Linear estimate `Delta g / r_ref^0` (the paper's ref. \[24\]); `None` (absent from
    /// the JSON, was `null` for an infinite estimate) when the start orbit does no work on the
    /// control face (`r_ref^0 = 0`: no impact there, as at omega = 1e4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear: Option<f64>,
    /// `incremental / linear`: > 1 means the linear estimate under-estimates the lifetime.
    pub ratio: Option<f64>,
}

/// The result of a wear study.
#[derive(Debug, Clone)]
pub struct WearPath {
    /// Forcing frequency.
    pub omega: f64,
    /// Step in the control gap.
    pub h: f64,
    /// The control face.
    pub control: FaceId,
    /// The path.
    pub steps: Vec<WearStep>,
    /// Why it ended before the target, if it did.
    pub stopped: Option<WearStop>,
    /// The control gap where impacts at a face ceased, if they did (bisection to 1e-6).
    pub impacts_cease_at: Option<f64>,
}

/// The phase orbit of the control face's site at one gap (Fig. 16).
#[derive(Debug, Clone, Serialize)]
pub struct PhaseOrbit {
    /// The control gap (site 1's for the paper's rod).
    pub x1: f64,
    /// Gap of site 2 there (the control face's mirror face; NaN if the site has none).
    pub x2: f64,
    /// The site's `(x, v)` samples over one orbit period (256 per forcing period).
    pub points: Vec<[f64; 2]>,
}

impl WearPath {
    /// The phase orbit of the control face's site at control gap `x` on the path (the orbit of
    /// the nearest path point, integrated exactly over one period of `sys`, the path's model);
    /// `None` when no point lies within one step `h` of `x` or the integration fails.
    pub fn phase_orbit(&self, sys: &System, x: f64) -> Option<PhaseOrbit> {
        let p = self
            .steps
            .iter()
            .min_by(|a, b| (a.control - x).abs().total_cmp(&(b.control - x).abs()))?;
        if (p.control - x).abs() > self.h {
            return None;
        }
        let mut m = sys.clone();
        for (&f, &g) in p.faces.iter().zip(&p.gaps) {
            if let Some(face) = m.sites[f.site].face_mut(f.side) {
                face.gap = g;
            }
        }
        let mut integ = Runner::exact(&m, self.omega).ok()?;
        let mut st: State = p.start.clone();
        let n = m.ndof();
        let dof = m.dof(self.control);
        let mut points = vec![[st.y[dof], st.y[n + dof]]];
        let end = st.time.period + 1;
        integ
            .sample(
                &mut st,
                end,
                Schedule::PerPeriod(256),
                |_, _| {},
                |s| points.push([s.y[dof], s.y[n + dof]]),
            )
            .ok()?;
        Some(PhaseOrbit {
            x1: p.control,
            x2: p.gap(self.control.mirror()),
            points,
        })
    }
}

/// An orbit at given gaps and its work.
struct Eval {
    rates: Vec<f64>,
    impacts: Vec<usize>,
    orbit: Orbit,
}

struct Evaluator<'a> {
    sys: &'a System,
    faces: Vec<FaceId>,
    s: &'a WearSettings,
    /// The control face's index in `faces`.
    ci: usize,
    /// Each face's stiffness.
    stiff: Vec<f64>,
}

impl Evaluator<'_> {
    /// The right-hand side: (dg_f / dg_ref per face, dT / dg_ref); `None` when the control face
    /// does no work. For the paper's rod r_f = ((1 k) / k) w_f = w_f exactly.
    fn rhs(&self, rates: &[f64]) -> Option<(Vec<f64>, f64)> {
        let ci = self.ci;
        let r = |i: usize| {
            self.s.coeff.get(i).copied().unwrap_or(1.0) * self.stiff[i] / self.stiff[ci] * rates[i]
        };
        let rr = r(ci);
        if !(rr > 0.0) {
            return None;
        }
        Some(((0..self.faces.len()).map(|i| r(i) / rr).collect(), 1.0 / rr))
    }

    /// `g + a d` per face, the control face `+ a` exactly (its derivative is 1).
    fn axpy(&self, g: &[f64], a: f64, d: &[f64]) -> Vec<f64> {
        (0..g.len())
            .map(|i| {
                if i == self.ci {
                    g[i] + a
                } else {
                    g[i] + a * d[i]
                }
            })
            .collect()
    }

    /// One RK4 step of `h` in the control gap from gaps `g` and time `t`, with `k1` the right-hand
    /// side at `g` and `cur` the orbit there: the gaps, time and orbit at the step's end.
    fn rk4_step(
        &self,
        g: &[f64],
        t: f64,
        h: f64,
        k1: &(Vec<f64>, f64),
        cur: &Eval,
    ) -> Result<(Vec<f64>, f64, Eval), WearError> {
        let lost = |g: &[f64]| WearError::OrbitLost {
            gaps: self.gaps_text(g),
            source: crate::orbit::OrbitError::NewtonDiverged {
                iterations: 0,
                residual: f64::NAN,
            },
        };
        let g2 = self.axpy(g, 0.5 * h, &k1.0);
        let e2 = self.at(&g2, &cur.orbit.start)?;
        let k2 = self.rhs(&e2.rates).ok_or_else(|| lost(&g2))?;
        let g3 = self.axpy(g, 0.5 * h, &k2.0);
        let e3 = self.at(&g3, &e2.orbit.start)?;
        let k3 = self.rhs(&e3.rates).ok_or_else(|| lost(&g3))?;
        let g4 = self.axpy(g, h, &k3.0);
        let e4 = self.at(&g4, &e3.orbit.start)?;
        let k4 = self.rhs(&e4.rates).ok_or_else(|| lost(&g4))?;
        // g + h/6 (k1 + 2 k2 + 2 k3 + k4), the control gap g + h exactly.
        let gn: Vec<f64> = (0..g.len())
            .map(|i| {
                if i == self.ci {
                    g[i] + h
                } else {
                    g[i] + h / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i])
                }
            })
            .collect();
        let tn = t + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        let en = self.at(&gn, &e4.orbit.start)?;
        Ok((gn, tn, en))
    }

    /// The control gap where impacts cease inside the step from `g` to `end` (the other gaps on
    /// the line between), by bisection to 1e-6 on `keeps`, starting Newton from `guess`.
    fn locate_cease(
        &self,
        g: &[f64],
        end: &[f64],
        mut guess: State,
        keeps: &impl Fn(&Eval) -> bool,
    ) -> f64 {
        let ci = self.ci;
        let (mut lo, mut hi) = (g[ci], end[ci]);
        let h = end[ci] - g[ci];
        let slopes: Vec<f64> = (0..g.len()).map(|i| (end[i] - g[i]) / h).collect();
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            let gm: Vec<f64> = (0..g.len())
                .map(|i| {
                    if i == ci {
                        mid
                    } else {
                        g[i] + slopes[i] * (mid - g[ci])
                    }
                })
                .collect();
            match self.at(&gm, &guess) {
                Ok(e) if keeps(&e) => {
                    guess = e.orbit.start.clone();
                    lo = mid;
                }
                _ => hi = mid,
            }
            if (hi - lo).abs() < 1e-6 {
                break;
            }
        }
        0.5 * (lo + hi)
    }

    /// The model with every face's gap from `g` ([`Evaluator::faces`] order).
    fn with_gaps(&self, g: &[f64]) -> System {
        let mut m = self.sys.clone();
        for (&f, &x) in self.faces.iter().zip(g) {
            if let Some(face) = m.sites[f.site].face_mut(f.side) {
                face.gap = x;
            }
        }
        m
    }

    /// The gaps as text for messages: `x1 = .., x2 = ..` for the paper's rod, else every face's.
    fn gaps_text(&self, g: &[f64]) -> String {
        if self.sys.paper_form() {
            format!("x1 = {:.6}, x2 = {:.6}", g[0], g[1])
        } else {
            let v: Vec<String> = self
                .faces
                .iter()
                .zip(g)
                .map(|(f, x)| format!("{f} = {x:.6}"))
                .collect();
            format!("gaps {}", v.join(", "))
        }
    }

    fn at(&self, g: &[f64], guess: &State) -> Result<Eval, WearError> {
        let sys = self.with_gaps(g);
        let mut map = PoincareMap::new(&sys, self.s.omega, SectionKind::Stroboscopic)?;
        let gs = State::from_y(&sys, guess.time, guess.y.clone());
        let (o, _) = solve_with_periods(&mut map, &gs, self.s.k, self.s.k as u64, &self.s.newton)
            .map_err(|e| WearError::OrbitLost {
            gaps: self.gaps_text(g),
            source: e,
        })?;
        let w: Work = orbit_work(&mut map, &o)?;
        Ok(Eval {
            rates: w.rates(),
            impacts: w.contacts,
            orbit: o,
        })
    }
}

/// Follow the orbit through `start` (a state near it at the model's gaps) while every face
/// wears, the control face from its gap in `sys` to `s.to` (module docs), by RK4 steps of `s.h`
/// in its gap. The paper's study (eq. 13) is `control = 0+` on the paper's rod.
///
/// Stops early (with the reason in `stopped`) when impacts cease at a face that impacted at the
/// start (located to 1e-6), when Newton loses the orbit (after halving the step four times), or
/// when the orbit becomes unstable (`stop_unstable`).
///
/// # Errors
/// [`WearError::Start`] if no orbit is found at the initial gaps (its cause inside);
/// [`WearError::Model`] naming `face` when the control face is not a face of the model.
pub fn gap_evolution(sys: &System, start: &State, s: &WearSettings) -> Result<WearPath, WearError> {
    let faces: Vec<FaceId> = sys.faces().collect();
    let Some(ci) = faces.iter().position(|&f| f == s.control) else {
        return Err(WearError::Model(
            crate::model::ModelError::InvalidParameter(crate::model::InvalidValue::new(
                "face",
                s.control,
                format!("a face of the model: {}", crate::poincare::face_list(sys)),
            )),
        ));
    };
    let stiff: Vec<f64> = faces
        .iter()
        .map(|&f| sys.face(f).map_or(0.0, |x| x.stiffness))
        .collect();
    let ev = Evaluator {
        sys,
        faces: faces.clone(),
        s,
        ci,
        stiff,
    };
    let g0: Vec<f64> = faces
        .iter()
        .map(|&f| sys.face(f).map_or(0.0, |x| x.gap))
        .collect();
    let e0 = ev.at(&g0, start).map_err(|e| WearError::Start {
        omega: s.omega,
        cause: Box::new(e),
    })?;
    // The faces that impact at the start must keep impacting.
    let impacting: Vec<usize> = (0..faces.len()).filter(|&i| e0.impacts[i] > 0).collect();
    let keeps = |e: &Eval| e.rates[ci] > 0.0 && impacting.iter().all(|&i| e.impacts[i] > 0);
    let mk = |g: &[f64], t: f64, e: &Eval| WearStep {
        faces: faces.clone(),
        gaps: g.to_vec(),
        rates: e.rates.clone(),
        impacts: e.impacts.clone(),
        control: g[ci],
        t,
        stable: e.orbit.stable(),
        spectral_radius: e.orbit.spectral_radius(),
        start: e.orbit.start.clone(),
    };
    let paper = sys.paper_form();
    // The face as a stop names it (`site 2`, `face 1+`).
    let tag = |i: usize| crate::model::FaceTag {
        name: face_name(sys, faces[i]),
        ..crate::model::FaceTag::new(paper, faces[i])
    };
    let at = |x: f64| crate::stop::GapAt::new(paper, s.control, x);
    let mut steps = vec![mk(&g0, 0.0, &e0)];
    let mut stopped = None;
    let mut cease = None;
    let x10 = g0[ci];
    let dir = (s.to - x10).signum();
    let mut cur = e0;
    let (mut g, mut t) = (g0.clone(), 0.0);
    while (s.to - g[ci]) * dir > 1e-12 {
        crate::files::progress::report((g[ci] - x10) / (s.to - x10));
        let Some(k1) = ev.rhs(&cur.rates).filter(|_| cur.impacts[ci] > 0) else {
            stopped = Some(WearStop::NoImpacts {
                face: tag(ci),
                at: at(g[ci]),
            });
            break;
        };
        let mut h = (s.h * dir).abs().min((s.to - g[ci]).abs()) * dir;
        let mut attempt = 0;
        let next = loop {
            match ev.rk4_step(&g, t, h, &k1, &cur) {
                Ok(v) if keeps(&v.2) => break Some((h, v)),
                Ok(v) => {
                    // Impacts ceased inside the step: locate the control gap and stop there.
                    let x_cease = ev.locate_cease(&g, &v.0, cur.orbit.start.clone(), &keeps);
                    cease = Some(x_cease);
                    let e = &v.2;
                    let face = if e.impacts[ci] == 0 || e.rates[ci] <= 0.0 {
                        ci
                    } else {
                        impacting
                            .iter()
                            .copied()
                            .find(|&i| e.impacts[i] == 0)
                            .unwrap_or(ci)
                    };
                    stopped = Some(WearStop::ImpactsCease {
                        face: tag(face),
                        at: at(x_cease),
                    });
                    break None;
                }
                Err(m) => {
                    attempt += 1;
                    if attempt > 4 {
                        stopped = Some(WearStop::Failed {
                            failure: crate::stop::Failure {
                                kind: m.kind(),
                                message: m.to_string(),
                            },
                        });
                        break None;
                    }
                    h *= 0.5;
                }
            }
        };
        let Some((_, (gn, tn, en))) = next else {
            break;
        };
        g = gn;
        t = tn;
        let step = mk(&g, t, &en);
        let unstable = !step.stable;
        steps.push(step);
        cur = en;
        if unstable && s.stop_unstable {
            stopped = Some(WearStop::Unstable {
                at: at(g[ci]),
                spectral_radius: cur.orbit.spectral_radius(),
            });
            break;
        }
    }
    Ok(WearPath {
        omega: s.omega,
        h: s.h,
        control: s.control,
        steps,
        stopped,
        impacts_cease_at: cease,
    })
}

/// The paper's study (eq. 13): [`gap_evolution`] of the model `cfg` with site 1 (`0+`) as the
/// control face.
///
/// # Errors
/// As [`gap_evolution`]; the model's assembly errors.
pub fn wear_evolution(
    cfg: &crate::model::ModelConfig,
    start: &State,
    s: &WearSettings,
) -> Result<WearPath, WearError> {
    let sys = cfg.build()?;
    gap_evolution(&sys, start, s)
}

/// Incremental wear time at control gap `x` on the path by cubic Hermite interpolation of
/// `T(g_ref)` with `dT/dg_ref = 1 / r_ref` at the ends of the step (fourth order, like the RK4
/// path; `r_ref = <w>_ref` for the paper's rod).
pub fn time_at(path: &WearPath, x: f64) -> Option<f64> {
    let s = &path.steps;
    let r = |p: &WearStep| p.rate(path.control);
    for w in s.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (lo, hi) = (a.control.min(b.control), a.control.max(b.control));
        if (lo..=hi).contains(&x) {
            let h = b.control - a.control;
            if h == 0.0 {
                return Some(a.t);
            }
            let u = (x - a.control) / h;
            let (h00, h10, h01, h11) = (
                2.0 * u.powi(3) - 3.0 * u * u + 1.0,
                u.powi(3) - 2.0 * u * u + u,
                -2.0 * u.powi(3) + 3.0 * u * u,
                u.powi(3) - u * u,
            );
            return Some(h00 * a.t + h10 * h / r(a) + h01 * b.t + h11 * h / r(b));
        }
    }
    // The ends of the path (the last step lands on the target up to the rounding of g += h).
    s.iter()
        .find(|f| (f.control - x).abs() <= 1e-9 * x.abs().max(1.0))
        .map(|f| f.t)
}

/// The incremental lifetime to control gap `target` against the linear estimate
/// `Delta tau = Delta g / r_ref^0` (paper Section 6.2.3).
pub fn lifetime(path: &WearPath, target: f64) -> Lifetime {
    let s0 = &path.steps[0];
    let depth = target - s0.control;
    let linear = Some(depth / s0.rate(path.control)).filter(|l| l.is_finite());
    let incremental = time_at(path, target);
    Lifetime {
        target_gap: target,
        wear_depth: depth,
        incremental,
        linear,
        ratio: incremental
            .zip(linear)
            .map(|(t, l)| t / l)
            .filter(|q| q.is_finite()),
    }
}
