//! Periodic orbits: fixed points of `P^k` (eq. 5) by a globally convergent Newton method, their
//! Floquet multipliers, stability and mirror symmetry (paper Sections 3.2 and 4.1).
//!
//! Unknowns are the section's reduced coordinates `u` (see [`crate::poincare`]: Sigma_t or the
//! impact section of any face). The residual is
//! `F(u) = P^k(u) - u` with, on an impact section, the time row `tau^ - tau - 2 pi n / omega`
//! (eq. 5), `n` the
//! number of forcing periods the orbit spans. Newton steps `J p = -F` (`J = DP^k - I`, analytic)
//! are globalized by a backtracking line search on `f = |F|^2 / 2` (Armijo constant 1e-4, quadratic
//! then cubic backtracking bounded to `[0.1, 0.5]` of the previous step, as in the paper's ref. \[30\],
//! Numerical Recipes' `lnsrch`); a trial point off the section (`v_c <= 0`) or without impact is
//! rejected by halving the step.

mod census;
mod start;
pub use census::{census, Census, CensusOrbit, CensusSettings, Origin};
pub use start::{explain_start, transient_guess, LYAPUNOV_PROBE};

use crate::integrate::{run_until, Event, EventKind, IntegrateError, State, Time};
use crate::model::{FaceId, System};
use crate::poincare::{PoincareError, PoincareMap, Section, SectionKind};
use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

/// Errors of the orbit solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrbitError {
    /// The map failed (no impact, integration failure).
    #[error(transparent)]
    Map(#[from] PoincareError),
    /// Newton did not converge.
    #[error("Newton did not converge: {iterations} iterations, residual {residual:.3e}")]
    NewtonDiverged {
        /// Iterations done.
        iterations: usize,
        /// Last residual `|F|_inf`.
        residual: f64,
    },
    /// The Newton matrix `DP^k - I` is singular (a multiplier at exactly +1).
    #[error("singular Newton matrix at iteration {iteration}")]
    Singular {
        /// Iteration.
        iteration: usize,
    },
    /// The eigenvalue solver failed.
    #[error("eigenvalue computation failed")]
    Eigen,
    /// Newton found no orbit from the end of a transient: the failure, with what the start was
    /// ([`explain_start`]).
    #[error("{cause}; Newton started from the state after {transient} map iterates from {}, which is {closure:.2e} (relative) away from closing after {k} iterate(s){}; to reach an orbit: a longer `transient`, an `initial` state on it, or `basin` and `lyapunov` to see where the motion goes", if *.from_rest { "rest" } else { "the initial state" }, .lyapunov.map_or(String::new(), |l| format!(": the motion there is chaotic (largest Lyapunov exponent {l:.3} per iterate over {LYAPUNOV_PROBE} more iterates)")))]
    NoOrbitFromStart {
        /// Newton's failure.
        cause: Box<OrbitError>,
        /// Map iterates of the transient before Newton.
        transient: usize,
        /// The transient started from rest (else from a given state).
        from_rest: bool,
        /// Map iterates of the orbit sought.
        k: usize,
        /// `|P^k x - x|_inf / max(1, |x|_inf)` at the transient's end.
        closure: f64,
        /// The largest Lyapunov exponent from there, when it is positive beyond its own
        /// uncertainty (`lambda - 2 |lambda - lambda_half| > 0.01`).
        lyapunov: Option<f64>,
    },
    /// Branch switching found no asymmetric orbit next to a symmetric one.
    #[error("no asymmetric orbit next to the symmetric one: {reason}")]
    NoAsymmetric {
        /// Why (no real multiplier near +1, or every displaced start converged back).
        reason: String,
    },
}

/// How the Newton matrix `DP^k` is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianKind {
    /// Analytic: products of the pieces' state-transition matrices (default).
    #[default]
    Analytic,
    /// Central finite differences, `2 dim` extra map evaluations (the baseline of the bench;
    /// step `1e-7 max(1, |u_j|)`).
    FiniteDifference,
}

/// Settings of the Newton solver (defaults in brackets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Analytic or finite-difference Jacobian (analytic).
    pub jacobian: JacobianKind,
    /// Converged when `|F|_inf <= tol * max(1, |u|_inf)` (1e-11: a few hundred ulps of the
    /// coordinates, reached in one or two quadratic steps once Newton is close).
    pub tol: f64,
    /// Maximum Newton iterations (50).
    pub max_iter: usize,
    /// Maximum step length relative to `max(|u|_2, dim)` (100, Numerical Recipes' `STPMX`).
    pub max_step: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            jacobian: JacobianKind::Analytic,
            tol: 1e-11,
            max_iter: 50,
            max_step: 100.0,
        }
    }
}

/// Diagnostics of a converged solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShootInfo {
    /// Newton iterations.
    pub iterations: usize,
    /// Final `|F|_inf`.
    pub residual: f64,
}

/// A periodic orbit: a fixed point of `P^k` spanning `periods` forcing periods.
#[derive(Debug, Clone)]
pub struct Orbit {
    /// The section the orbit was solved on.
    pub section: Section,
    /// Map iterates `k` of the fixed point (on Sigma_t equal to `periods`).
    pub k: usize,
    /// Forcing periods `n` the orbit spans (its period is `n T`).
    pub periods: u64,
    /// The fixed point as a state on the section.
    pub start: State,
    /// Its reduced coordinates.
    pub coords: DVector<f64>,
    /// Jacobian of `P^k` at the fixed point.
    pub jacobian: DMatrix<f64>,
    /// Floquet multipliers (eigenvalues of the Jacobian), by decreasing modulus.
    pub multipliers: Vec<Complex<f64>>,
    /// The orbit's reference face: the impact section's face, or on Sigma_t the model's
    /// reference face ([`System::reference_face`], the paper's site 1).
    pub face: FaceId,
    /// Impact velocities on the reference face (the paper's Sigma, site 1 entering) along one
    /// period of the orbit, in time order.
    pub section_velocities: Vec<f64>,
    /// Impact velocities on the reference face's mirror face (the paper's site 2, entering with
    /// `v < 0`) along one period of the orbit.
    pub mirror_velocities: Vec<f64>,
    /// Contact switches along one period of the orbit.
    pub events: Vec<Event>,
    /// True if the orbit is its own mirror image (x -> -x, tau -> tau + T/2); false on a model
    /// that is not mirror symmetric ([`System::is_mirror_symmetric`]).
    pub symmetric: bool,
}

impl Orbit {
    /// Largest multiplier modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.multipliers
            .iter()
            .map(|m| m.norm())
            .fold(0.0, f64::max)
    }

    /// Stable if every multiplier lies inside the unit circle.
    pub fn stable(&self) -> bool {
        self.spectral_radius() < 1.0
    }

    /// Impacts on the reference face per orbit period.
    pub fn impacts(&self) -> usize {
        self.section_velocities.len()
    }

    /// The impact velocities (engaging) on face `f` along one period, in time order.
    pub fn impact_velocities(&self, f: FaceId) -> Vec<f64> {
        self.events
            .iter()
            .filter(|e| e.is_impact_on(f))
            .map(|e| e.v)
            .collect()
    }

    /// The impacts on face `f` per orbit period.
    pub fn impacts_on(&self, f: FaceId) -> usize {
        self.events.iter().filter(|e| e.is_impact_on(f)).count()
    }
}

/// Eigenvalues of a real square matrix (faer), sorted by decreasing modulus.
///
/// # Errors
/// [`OrbitError::Eigen`] if the QR iteration fails.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, OrbitError> {
    let f = faer::Mat::<f64>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let ev = f.eigenvalues().map_err(|_| OrbitError::Eigen)?;
    let mut out: Vec<Complex<f64>> = ev.iter().map(|z| Complex::new(z.re, z.im)).collect();
    out.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Ok(out)
}

/// Residual evaluation: `F(u)` and optionally `DP^k(u)`; `None` when the point is off the
/// section or the map fails at it.
struct Residual<'a> {
    map: &'a mut PoincareMap,
    k: usize,
    periods: u64,
    base_period: u64,
    fd: bool,
    /// The first failure of the map (the cause reported when Newton cannot evaluate its start:
    /// an undamped resonance, no impact within the horizon).
    failure: Option<PoincareError>,
}

impl Residual<'_> {
    fn eval(
        &mut self,
        u: &DVector<f64>,
        jac: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        if jac && self.fd {
            let (f, _) = self.eval_map(u, false)?;
            let dim = u.len();
            let mut j = DMatrix::zeros(dim, dim);
            for c in 0..dim {
                let h = 1e-7 * u[c].abs().max(1.0);
                let mut up = u.clone();
                up[c] += h;
                let mut um = u.clone();
                um[c] -= h;
                let (fp, _) = self.eval_map(&up, false)?;
                let (fm, _) = self.eval_map(&um, false)?;
                // F = P(u) - u, so DP = dF/du + I.
                let col = (fp - fm) / (2.0 * h);
                for r in 0..dim {
                    j[(r, c)] = col[r] + if r == c { 1.0 } else { 0.0 };
                }
            }
            return Some((f, Some(j)));
        }
        self.eval_map(u, jac)
    }

    fn eval_map(
        &mut self,
        u: &DVector<f64>,
        jac: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        let start = self.map.state_from(u, self.base_period)?;
        let mut st = start.clone();
        let j = match self.map.iterate(&mut st, self.k, jac, |_| {}) {
            Ok(j) => j,
            Err(e) => {
                self.failure.get_or_insert(e);
                return None;
            }
        };
        let mut f = self.map.coords(&st) - u;
        if self.map.kind() == SectionKind::Impact {
            let tp = self.map.period();
            f[0] = start.time.until(st.time, tp) - self.periods as f64 * tp;
        }
        if !f.iter().all(|z| z.is_finite()) {
            return None;
        }
        Some((f, j.map(|j| j.jacobian)))
    }
}

fn inf_norm(v: &DVector<f64>) -> f64 {
    v.iter().fold(0.0, |a, z| a.max(z.abs()))
}

/// Solve `P^k(u) = u` (+ `n T` in time on Sigma) from the guess `guess` (a state on the section,
/// or any state: it is first moved onto the section).
///
/// On Sigma_t `k` is the orbit's number of forcing periods; on Sigma it is the number of impacts
/// on site 1 per orbit period, and the number of periods `n` is taken from the guess
/// (`round((tau^ - tau) / T)` after `k` iterates).
///
/// # Errors
/// [`OrbitError::NewtonDiverged`] when the iteration does not converge within `max_iter`, or the
/// line search cannot decrease `|F|`; [`OrbitError::Singular`]; [`OrbitError::Map`].
pub fn solve(
    map: &mut PoincareMap,
    guess: &State,
    k: usize,
    settings: &NewtonSettings,
) -> Result<(Orbit, ShootInfo), OrbitError> {
    let mut g = guess.clone();
    map.to_section(&mut g)?;
    let k = k.max(1);
    let tp = map.period();
    let periods = match map.kind() {
        SectionKind::Stroboscopic => k as u64,
        SectionKind::Impact => {
            let mut st = g.clone();
            map.iterate(&mut st, k, false, |_| {})?;
            (g.time.until(st.time, tp) / tp).round().max(1.0) as u64
        }
    };
    solve_with_periods(map, &g, k, periods, settings)
}

/// The result of [`newton`]: the root, its residual and the last evaluated Jacobian.
#[derive(Debug, Clone)]
pub struct NewtonRoot {
    /// The converged unknowns.
    pub u: DVector<f64>,
    /// The residual `F(u)` there.
    pub f: DVector<f64>,
    /// The Jacobian returned by the residual at `u` (as the residual defines it: for the orbit
    /// solve `DP^k`, for the arclength corrector the bordered matrix).
    pub jac: Option<DMatrix<f64>>,
    /// Newton iterations done.
    pub iterations: usize,
}

/// The globally convergent Newton method of the orbit solve and of the continuation's
/// correctors (the paper's ref. \[30\], Numerical Recipes' `newt`/`lnsrch`), written once.
///
/// `eval(u, jac)` returns `F(u)` and, when `jac`, a matrix from which `newton_matrix` makes the
/// Newton matrix `dF/du` (the orbit solve returns `DP^k` and subtracts `I`; a bordered system
/// returns `dF/du` itself); `None` marks a trial point off the section or a failed map, which
/// the line search rejects by halving. Converged when `|F|_inf <= tol max(1, |u|_inf)`, or
/// stalled at round-off (step below `4 eps |u|` with `|F|` within `1e3 tol`). The step is
/// bounded by `max_step max(|u|_2, dim)`, backtracking on `f = |F|^2 / 2` with Armijo constant
/// 1e-4, quadratic then cubic, each new `lambda` in `[0.1, 0.5]` of the previous one.
///
/// # Errors
/// [`OrbitError::NewtonDiverged`] (no convergence in `max_iter`, line search failed, or `F`
/// not evaluable at the start), [`OrbitError::Singular`] (singular Newton matrix).
pub fn newton(
    eval: impl FnMut(&DVector<f64>, bool) -> Option<(DVector<f64>, Option<DMatrix<f64>>)>,
    newton_matrix: impl Fn(Option<DMatrix<f64>>, usize) -> DMatrix<f64>,
    u0: DVector<f64>,
    settings: &NewtonSettings,
) -> Result<NewtonRoot, OrbitError> {
    newton_with(eval, newton_matrix, u0, settings, Globalization::LineSearch)
}

/// How [`newton_with`] takes its steps and decides convergence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Globalization {
    /// The line search and residual test of [`newton`].
    LineSearch,
    /// Full Newton steps, converged when the step is at most `step_tol max(1, |u|_inf)` and the
    /// residual before it at most `residual_tol max(1, |u|_inf)` (the continuation's
    /// pseudo-arclength corrector: 1e-10 and 1e-9; a line search there changed the default
    /// beam's golden branch sampling).
    FullStep {
        /// Step tolerance (relative).
        step_tol: f64,
        /// Residual tolerance (relative).
        residual_tol: f64,
    },
}

/// The next line-search factor after `lam` failed the sufficient-decrease test with
/// `f(lam) = fv` (`fval = f(0)`, `slope = f'(0)`): the minimiser of the quadratic through them
/// (first backtrack, `prev = None`) or of the cubic through the last two trials
/// (`prev = (lam2, f(lam2))`); the caller clamps it to `[0.1 lam, 0.5 lam]`.
fn backtrack(lam: f64, slope: f64, fv: f64, fval: f64, prev: Option<(f64, f64)>) -> f64 {
    match prev {
        None => -slope / (2.0 * (fv - fval - slope)),
        Some((lam2, f2)) => {
            let r1 = fv - fval - lam * slope;
            let r2 = f2 - fval - lam2 * slope;
            let a = (r1 / (lam * lam) - r2 / (lam2 * lam2)) / (lam - lam2);
            let b = (-lam2 * r1 / (lam * lam) + lam * r2 / (lam2 * lam2)) / (lam - lam2);
            if a == 0.0 {
                -slope / (2.0 * b)
            } else {
                let disc = b * b - 3.0 * a * slope;
                if disc < 0.0 {
                    0.5 * lam
                } else if b <= 0.0 {
                    (-b + disc.sqrt()) / (3.0 * a)
                } else {
                    -slope / (b + disc.sqrt())
                }
            }
        }
    }
}

/// [`newton`] with a choice of [`Globalization`].
///
/// # Errors
/// As [`newton`].
pub fn newton_with(
    mut eval: impl FnMut(&DVector<f64>, bool) -> Option<(DVector<f64>, Option<DMatrix<f64>>)>,
    newton_matrix: impl Fn(Option<DMatrix<f64>>, usize) -> DMatrix<f64>,
    u0: DVector<f64>,
    settings: &NewtonSettings,
    glob: Globalization,
) -> Result<NewtonRoot, OrbitError> {
    if let Globalization::FullStep {
        step_tol,
        residual_tol,
    } = glob
    {
        let mut u = u0;
        for it in 0..settings.max_iter {
            let (f, j) = eval(&u, true).ok_or(OrbitError::NewtonDiverged {
                iterations: it,
                residual: f64::INFINITY,
            })?;
            let a = newton_matrix(j, u.len());
            let d = a
                .lu()
                .solve(&(-&f))
                .ok_or(OrbitError::Singular { iteration: it + 1 })?;
            u += &d;
            let scale = u.amax().max(1.0);
            if d.amax() <= step_tol * scale && f.amax() <= residual_tol * scale {
                return Ok(NewtonRoot {
                    u,
                    f,
                    jac: None,
                    iterations: it + 1,
                });
            }
        }
        return Err(OrbitError::NewtonDiverged {
            iterations: settings.max_iter,
            residual: f64::NAN,
        });
    }
    let mut u = u0;
    let dim = u.len();
    let (mut f, mut jac) = eval(&u, true).ok_or(OrbitError::NewtonDiverged {
        iterations: 0,
        residual: f64::INFINITY,
    })?;
    let mut fval = 0.5 * f.norm_squared();
    let stpmax = settings.max_step * u.norm().max(dim as f64);
    let mut iterations = 0;
    loop {
        let scale = inf_norm(&u).max(1.0);
        if inf_norm(&f) <= settings.tol * scale {
            break;
        }
        if iterations >= settings.max_iter {
            return Err(OrbitError::NewtonDiverged {
                iterations,
                residual: inf_norm(&f),
            });
        }
        iterations += 1;
        let j = newton_matrix(jac.take(), dim);
        let mut p = j.lu().solve(&(-&f)).ok_or(OrbitError::Singular {
            iteration: iterations,
        })?;
        let pn = p.norm();
        if pn > stpmax {
            p *= stpmax / pn;
        }
        // Newton direction of f = |F|^2 / 2: slope = grad f . p = -|F|^2 (before scaling).
        let slope = -f.norm_squared() * (stpmax / pn).min(1.0);
        let mut lam = 1.0;
        let mut prev: Option<(f64, f64)> = None;
        let accepted = loop {
            if lam < 1e-12 {
                break None;
            }
            let trial = &u + &p * lam;
            match eval(&trial, false) {
                None => {
                    prev = None;
                    lam *= 0.5;
                }
                Some((ft, _)) => {
                    let fv = 0.5 * ft.norm_squared();
                    if fv <= fval + 1e-4 * lam * slope {
                        break Some(trial);
                    }
                    let tmp = backtrack(lam, slope, fv, fval, prev);
                    prev = Some((lam, fv));
                    let tmp = if tmp.is_finite() {
                        tmp.min(0.5 * lam)
                    } else {
                        0.5 * lam
                    };
                    lam = tmp.max(0.1 * lam);
                }
            }
        };
        let Some(newu) = accepted else {
            return Err(OrbitError::NewtonDiverged {
                iterations,
                residual: inf_norm(&f),
            });
        };
        let step = inf_norm(&(&newu - &u));
        u = newu;
        let (fn_, jn) = eval(&u, true).ok_or(OrbitError::NewtonDiverged {
            iterations,
            residual: f64::INFINITY,
        })?;
        f = fn_;
        jac = jn;
        fval = 0.5 * f.norm_squared();
        if step <= 4.0 * f64::EPSILON * inf_norm(&u).max(1.0)
            && inf_norm(&f) <= 1e3 * settings.tol * inf_norm(&u).max(1.0)
        {
            // Stalled at round-off.
            break;
        }
    }
    Ok(NewtonRoot {
        u,
        f,
        jac,
        iterations,
    })
}

/// As [`solve`] with the number of forcing periods `n` given (used by continuation, which keeps
/// `n` fixed along a branch).
///
/// # Errors
/// As [`solve`].
pub fn solve_with_periods(
    map: &mut PoincareMap,
    guess_on_section: &State,
    k: usize,
    periods: u64,
    settings: &NewtonSettings,
) -> Result<(Orbit, ShootInfo), OrbitError> {
    let base_period = guess_on_section.time.period;
    let u0 = map.coords(guess_on_section);
    let mut res = Residual {
        map,
        k,
        periods,
        base_period,
        fd: settings.jacobian == JacobianKind::FiniteDifference,
        failure: None,
    };
    let root = newton(
        |u, jac| res.eval(u, jac),
        |j, dim| j.unwrap_or_else(|| DMatrix::identity(dim, dim)) - DMatrix::identity(dim, dim),
        u0,
        settings,
    )
    .map_err(|e| match (e, res.failure.take()) {
        // The start itself could not be mapped: the map's failure is the cause.
        (
            OrbitError::NewtonDiverged {
                iterations: 0,
                residual,
            },
            Some(cause),
        ) if residual.is_infinite() => OrbitError::Map(cause),
        (e, _) => e,
    })?;
    let (u, f, jac, iterations) = (root.u, root.f, root.jac, root.iterations);
    let dim = u.len();
    let residual = inf_norm(&f);
    let jacobian = jac.unwrap_or_else(|| DMatrix::identity(dim, dim));
    let map = res.map;
    let start = map
        .state_from(&u, base_period)
        .ok_or(OrbitError::NewtonDiverged {
            iterations,
            residual,
        })?;
    let orbit = finish(map, start, u, jacobian, k, periods)?;
    Ok((
        orbit,
        ShootInfo {
            iterations,
            residual,
        },
    ))
}

/// Build the [`Orbit`] record at a converged point: multipliers, one pass for its events and
/// section velocities, and the symmetry test.
fn finish(
    map: &mut PoincareMap,
    start: State,
    coords: DVector<f64>,
    jacobian: DMatrix<f64>,
    k: usize,
    periods: u64,
) -> Result<Orbit, OrbitError> {
    let multipliers = eigenvalues(&jacobian)?;
    // Newton's unknowns may hold an unwrapped phase; report the wrapped coordinates.
    let coords = if map.kind() == SectionKind::Impact {
        map.coords(&start)
    } else {
        coords
    };
    let mut st = start.clone();
    let mut events = Vec::new();
    map.iterate(&mut st, k, false, |e| events.push(*e))?;
    let face = map
        .section()
        .face()
        .unwrap_or_else(|| map.system().reference_face());
    let on = |f: FaceId| -> Vec<f64> {
        events
            .iter()
            .filter(|e| e.face == f && e.kind == EventKind::Enter)
            .map(|e| e.v)
            .collect()
    };
    let section_velocities = on(face);
    let mirror_velocities = on(face.mirror());
    let symmetric = is_symmetric(map, &start, periods)?;
    Ok(Orbit {
        section: map.section(),
        k,
        periods,
        start,
        coords,
        jacobian,
        multipliers,
        face,
        section_velocities,
        mirror_velocities,
        events,
        symmetric,
    })
}

/// The stroboscopic points of the orbit through `start` over `periods` periods.
fn strobe_points(
    map: &mut PoincareMap,
    start: &State,
    periods: u64,
) -> Result<Vec<DVector<f64>>, OrbitError> {
    let mut st = start.clone();
    let integ = map.integrator();
    if st.time.phase != 0.0 {
        let next = Time::period_start(st.time.period + 1);
        run_until(integ, &mut st, next, |_, _| {}).map_err(PoincareError::from)?;
    }
    let mut pts = Vec::with_capacity(periods as usize);
    for _ in 0..periods {
        pts.push(st.y.clone());
        let next = Time::period_start(st.time.period + 1);
        run_until(integ, &mut st, next, |_, _| {}).map_err(PoincareError::from)?;
    }
    Ok(pts)
}

/// The refusal of a mirror image on a model that is not mirror symmetric (bad input, key
/// `mirror`).
fn not_symmetric() -> OrbitError {
    OrbitError::Map(PoincareError::Integrate(IntegrateError::InvalidParameter {
        key: "mirror".into(),
        value: "true".into(),
        allowed: "false: the model is not mirror symmetric (a site's two faces differ), so no \
                  orbit has a mirror twin"
            .into(),
    }))
}

/// The mirror image of a state: `-y` half a period later, its faces from `-x`.
///
/// # Errors
/// [`OrbitError::Map`] (key `mirror`) when `sys` is not mirror symmetric: then the image is no
/// solution and is not returned.
pub fn mirror_state(sys: &System, s: &State, t_period: f64) -> Result<State, OrbitError> {
    if !sys.is_mirror_symmetric() {
        return Err(not_symmetric());
    }
    Ok(State::from_y(
        sys,
        s.time.add(0.5 * t_period, t_period),
        -&s.y,
    ))
}

/// True if the orbit through `start` is its own mirror image (false on a model that is not
/// mirror symmetric): the mirror image of its first stroboscopic point, run for half a period,
/// meets one of its stroboscopic points.
fn is_symmetric(map: &mut PoincareMap, start: &State, periods: u64) -> Result<bool, OrbitError> {
    let sys = map.system().clone();
    if !sys.is_mirror_symmetric() {
        return Ok(false);
    }
    let tp = map.period();
    let pts = strobe_points(map, start, periods)?;
    let m0 = State::from_y(
        &sys,
        Time::period_start(start.time.period + 1),
        pts[0].clone(),
    );
    let mut mir = mirror_state(&sys, &m0, tp)?;
    let next = Time::period_start(mir.time.period + 1);
    run_until(map.integrator(), &mut mir, next, |_, _| {}).map_err(PoincareError::from)?;
    let scale = pts.iter().map(|p| p.amax()).fold(1.0, f64::max);
    // 1e-7 relative: the orbit is converged to ~1e-11, the mirror integration adds round-off;
    // asymmetric orbits near a symmetry breaking differ by O(sqrt(distance)) (pitchfork), so a
    // fixed point 1e-7 away would need a parameter within ~1e-14 of the bifurcation.
    Ok(pts.iter().any(|p| (p - &mir.y).amax() <= 1e-7 * scale))
}

/// The mirror orbit's fixed point on the mirror section: the image of `orbit.start` under
/// `x -> -x, tau -> tau + T/2`, moved onto `map`'s section. Produced by symmetry, not searched
/// for.
///
/// # Errors
/// [`OrbitError::Map`] (key `mirror`) when the model is not mirror symmetric (the image would be
/// no solution); [`OrbitError::Map`] if the image does not reach the section.
pub fn mirror_start(map: &mut PoincareMap, orbit: &Orbit) -> Result<State, OrbitError> {
    let sys = map.system().clone();
    let tp = map.period();
    let mut m = mirror_state(&sys, &orbit.start, tp)?;
    map.to_section(&mut m)?;
    Ok(m)
}

/// A real eigenvector of `m` for the real eigenvalue `mu`, by inverse iteration on
/// `m - (mu + 1e-10 max(1, |mu|)) I` (the shift keeps the matrix invertible), normalized to unit
/// length.
pub fn real_eigenvector(m: &DMatrix<f64>, mu: f64) -> Option<DVector<f64>> {
    let n = m.nrows();
    let shift = mu + 1e-10 * mu.abs().max(1.0);
    let lu = (m - DMatrix::identity(n, n) * shift).lu();
    let mut v = DVector::from_fn(n, |i, _| 1.0 + 0.1 * i as f64);
    for _ in 0..8 {
        v = lu.solve(&v)?;
        let nv = v.norm();
        if !(nv.is_finite() && nv > 0.0) {
            return None;
        }
        v /= nv;
    }
    Some(v)
}

/// Branch switching at a symmetric orbit: Newton from the orbit's fixed point displaced along
/// the real eigenvector of its multiplier nearest +1 (the critical direction of a symmetry
/// breaking) by a ladder of distances `d |u|` with `d` in `ladder`, both signs; returns the first
/// converged orbit that is not symmetric.
///
/// # Errors
/// [`OrbitError::NoAsymmetric`] when the orbit has no real positive multiplier or no displaced
/// start converges to an asymmetric orbit.
pub fn switch_to_asymmetric(
    map: &mut PoincareMap,
    orbit: &Orbit,
    ladder: &[f64],
    settings: &NewtonSettings,
) -> Result<Orbit, OrbitError> {
    let mu = orbit
        .multipliers
        .iter()
        .filter(|m| m.im == 0.0 && m.re > 0.0)
        .min_by(|a, b| (a.re - 1.0).abs().total_cmp(&(b.re - 1.0).abs()))
        .map(|m| m.re)
        .ok_or_else(|| OrbitError::NoAsymmetric {
            reason: "the symmetric orbit has no real positive multiplier (no symmetry breaking \
                     direction)"
                .into(),
        })?;
    let v = real_eigenvector(&orbit.jacobian, mu).ok_or(OrbitError::Eigen)?;
    let scale = orbit.coords.amax().max(1.0);
    for &d in ladder {
        for sign in [1.0, -1.0] {
            let u = &orbit.coords + &v * (sign * d * scale);
            let Some(g) = map.state_from(&u, orbit.start.time.period) else {
                continue;
            };
            if let Ok((o, _)) = solve_with_periods(map, &g, orbit.k, orbit.periods, settings) {
                if !o.symmetric {
                    return Ok(o);
                }
            }
        }
    }
    Err(OrbitError::NoAsymmetric {
        reason: format!(
            "Newton from {} displaced starts along the eigenvector of the multiplier {mu:.3e} (distances {:?} of |u|, both signs) converged to none",
            2 * ladder.len(),
            ladder
        ),
    })
}
