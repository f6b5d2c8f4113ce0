//! The continuation engine: predictor, the shared Newton corrector, the branch guard with step
//! control, and the location of the test functions' sign changes.

use super::testfn::{self, half_map, strobe_point};
use super::{
    mults, with_param, Bifurcation, BifurcationKind, BranchPoint, ContinuationError,
    ContinuationSettings,
};
use crate::integrate::State;
use crate::model::ModelConfig;
use crate::orbit::{newton, newton_with, solve_with_periods, Globalization, NewtonSettings, Orbit};
use crate::poincare::{PoincareMap, Section, SectionKind};
pub use crate::stop::{GuardFailure, Stop};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::locate::{accept_segment, sb_ahead, symmetric_step};

/// Largest distance, in step lengths `h`, between the pseudo-arclength prediction and the
/// corrected point, in the step's own metric `sqrt(w |u - u_pred|^2 + (p - p_pred)^2)`; a
/// farther point is rejected ([`GuardFailure::CorrectorJump`]) and the step halved.
///
/// Where 4 comes from: on a smooth branch the corrected point lies `O(kappa h^2)` from the
/// prediction (`kappa` the branch's curvature), under `h` whenever the secant predictor is any
/// good. Measured on the default beam's golden branch (`tests/golden/beam.rs`, from 6.0, step
/// 0.004; docs/continuation.md): every accepted step moved 1.03 to 2.12 step lengths, the
/// largest across the corner of the 1 -> 2 impacts change at 6.5085, and the jumps past the
/// fold at 6.5112 moved 25, 51 and 104. 4 is twice the largest smooth move and six times
/// below the smallest jump.
pub const CORRECTOR_JUMP: f64 = 4.0;

/// A computed branch.
#[derive(Debug, Clone, Serialize)]
pub struct Branch {
    /// The parameter name.
    pub param_name: String,
    /// The points, in continuation order.
    pub points: Vec<BranchPoint>,
    /// The located events.
    pub bifurcations: Vec<Bifurcation>,
    /// Why the branch ended before `to`, if it did.
    pub stopped: Option<Stop>,
    /// Steps rejected by the guard (each followed by a halving).
    pub rejected_steps: usize,
}

pub(crate) struct Solver<'a> {
    pub cfg: &'a ModelConfig,
    pub omega: f64,
    pub s: &'a ContinuationSettings,
}

impl Solver<'_> {
    pub fn map_at(&self, p: f64) -> Result<PoincareMap, ContinuationError> {
        let (c, w) = with_param(self.cfg, self.omega, &self.s.param, p)?;
        let sys = c.build()?;
        let section = Section::of(self.s.section, self.s.face, &sys)?;
        Ok(PoincareMap::on(&sys, w, section)?)
    }

    /// The map of the stroboscopic section at `p` (for the half-period map).
    pub fn strobe_map_at(&self, p: f64) -> Result<PoincareMap, ContinuationError> {
        let (c, w) = with_param(self.cfg, self.omega, &self.s.param, p)?;
        let sys = c.build()?;
        Ok(PoincareMap::new(&sys, w, SectionKind::Stroboscopic)?)
    }

    /// Newton at parameter `p` from coordinates `u` (k, n fixed).
    pub fn correct(&self, p: f64, u: &DVector<f64>, kn: (usize, u64)) -> Option<BranchPoint> {
        let mut map = self.map_at(p).ok()?;
        // Period label 1, so that a phase slightly below 0 (a neighbour's phase at a new omega)
        // still maps to a valid time.
        let guess = map.state_from(u, 1)?;
        let (o, info) = solve_with_periods(&mut map, &guess, kn.0, kn.1, &self.s.newton).ok()?;
        point(&mut map, p, &o, info.iterations)
    }

    /// Newton at `p` from a state.
    pub fn correct_state(&self, p: f64, g: &State, kn: (usize, u64)) -> Option<BranchPoint> {
        let mut map = self.map_at(p).ok()?;
        let mut g = g.clone();
        map.to_section(&mut g).ok()?;
        let (o, info) = solve_with_periods(&mut map, &g, kn.0, kn.1, &self.s.newton).ok()?;
        point(&mut map, p, &o, info.iterations)
    }

    /// Residual `F(u, p)` for the arclength corrector.
    fn residual(
        &self,
        p: f64,
        u: &DVector<f64>,
        kn: (usize, u64),
        jac: bool,
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        let mut map = self.map_at(p).ok()?;
        let st0 = map.state_from(u, 1)?;
        let mut st = st0.clone();
        let j = map.iterate(&mut st, kn.0, jac, |_| {}).ok()?;
        let mut f = map.coords(&st) - u;
        if map.kind() == SectionKind::Impact {
            let tp = map.period();
            f[0] = st0.time.until(st.time, tp) - kn.1 as f64 * tp;
        }
        if !f.iter().all(|z| z.is_finite()) {
            return None;
        }
        Some((f, j.map(|j| j.jacobian)))
    }

    /// Pseudo-arclength corrector from the prediction `(u, p)` with tangent `(tu, tp)` in the
    /// weighted metric `w |du|^2 + dp^2`: the shared [`newton_with`] (full steps, step 1e-10
    /// and residual 1e-9 relative, as this corrector had before the sharing) on the bordered system
    /// `[F(u, p); w tu . (u - up) + tp (p - pp)] = 0`, `dF/du` analytic, `dF/dp` by central
    /// differences (step `1e-6 max(|p|, 1e-3)`).
    pub fn correct_arclength(
        &self,
        zp: (&DVector<f64>, f64),
        t: (&DVector<f64>, f64),
        kn: (usize, u64),
        w: f64,
    ) -> Option<(DVector<f64>, f64)> {
        let dim = zp.0.len();
        let mut z0 = DVector::zeros(dim + 1);
        z0.rows_mut(0, dim).copy_from(zp.0);
        z0[dim] = zp.1;
        let eval = |z: &DVector<f64>, jac: bool| -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
            let u = z.rows(0, dim).into_owned();
            let p = z[dim];
            let (f, j) = self.residual(p, &u, kn, jac)?;
            let mut r = DVector::zeros(dim + 1);
            r.rows_mut(0, dim).copy_from(&f);
            r[dim] = w * (&u - zp.0).dot(t.0) + (p - zp.1) * t.1;
            let a = if jac {
                let j = j?;
                let hp = 1e-6 * p.abs().max(1e-3);
                let (fp, _) = self.residual(p + hp, &u, kn, false)?;
                let (fm, _) = self.residual(p - hp, &u, kn, false)?;
                let fpar = (fp - fm) / (2.0 * hp);
                let mut a = DMatrix::zeros(dim + 1, dim + 1);
                for rr in 0..dim {
                    for c in 0..dim {
                        a[(rr, c)] = j[(rr, c)] - if rr == c { 1.0 } else { 0.0 };
                    }
                    a[(rr, dim)] = fpar[rr];
                }
                for c in 0..dim {
                    a[(dim, c)] = w * t.0[c];
                }
                a[(dim, dim)] = t.1;
                Some(a)
            } else {
                None
            };
            Some((r, a))
        };
        let root = newton_with(
            eval,
            |a, n| a.unwrap_or_else(|| DMatrix::identity(n, n)),
            z0,
            &self.s.newton,
            Globalization::FullStep {
                step_tol: 1e-10,
                residual_tol: 1e-9,
            },
        )
        .ok()?;
        Some((root.u.rows(0, dim).into_owned(), root.u[dim]))
    }

    /// Newton on the symmetric orbit's equation `G(y) = y` (stroboscopic section, `n` odd) at
    /// `p` from `y`: regular at a symmetry breaking (`DG - I` is singular only at a symmetric
    /// fold). Returns the fixed point and `det(DG + I)`.
    pub fn symmetric_at(&self, p: f64, y: &DVector<f64>, n: u64) -> Option<(DVector<f64>, f64)> {
        let mut map = self.strobe_map_at(p).ok()?;
        let integ = map.integrator();
        let root = newton(
            |y, jac| {
                let (g, dg) = half_map(integ, y, 1, n, jac).ok()?;
                Some((g - y, dg))
            },
            |j, m| j.unwrap_or_else(|| DMatrix::identity(m, m)) - DMatrix::identity(m, m),
            y.clone(),
            &NewtonSettings::default(),
        )
        .ok()?;
        let dg = root.jac?;
        Some((root.u, testfn::det_shift(&dg, 1.0)))
    }

    /// The stroboscopic point of a branch point (the start of the period after its start).
    pub fn strobe_of(&self, b: &BranchPoint) -> Option<DVector<f64>> {
        let mut map = self.map_at(b.param).ok()?;
        let st = strobe_point(map.integrator(), b.start.as_ref()?).ok()?;
        Some(st.y)
    }
}

/// The branch point of a converged orbit, with its test functions.
pub(crate) fn point(
    map: &mut PoincareMap,
    p: f64,
    o: &Orbit,
    iterations: usize,
) -> Option<BranchPoint> {
    let tests = testfn::evaluate(
        map.integrator(),
        &o.jacobian,
        &o.multipliers,
        &o.start,
        o.periods,
        o.symmetric,
    )
    .ok()?;
    let half_period_distance = if o.k % 2 == 0 && o.periods % 2 == 0 {
        let mut st = o.start.clone();
        map.iterate(&mut st, o.k / 2, false, |_| {}).ok()?;
        let d = map.coords(&st) - &o.coords;
        let d0 = if map.kind() == SectionKind::Impact {
            // Phase row: compare modulo the period.
            let tp = map.period();
            let x = d[0].rem_euclid(tp);
            x.min(tp - x)
        } else {
            d[0].abs()
        };
        let rest = d.rows(1, d.len() - 1).amax();
        Some(d0.max(rest) / o.coords.amax().max(1.0))
    } else {
        None
    };
    Some(BranchPoint {
        param: p,
        half_period_distance,
        section_velocities: o.section_velocities.clone(),
        site2_velocities: o.mirror_velocities.clone(),
        impacts: o.impacts(),
        face_impacts: map.system().faces().map(|f| (f, o.impacts_on(f))).collect(),
        stable: o.stable(),
        symmetric: o.symmetric,
        multipliers: mults(&o.multipliers),
        iterations,
        tests,
        coords: o.coords.clone(),
        start: Some(o.start.clone()),
        kn: (o.k, o.periods),
    })
}

/// Continue the orbit through `guess` (a state near the orbit at `settings.from`) from `from` to
/// `to`. The model parameter of `settings.param` is overwritten at each step. Only this branch
/// is followed (for switching see [`super::run_tree`]).
///
/// # Errors
/// [`ContinuationError::Start`] if no orbit is found at `from`; bad parameters.
pub fn continue_branch(
    cfg: &ModelConfig,
    omega: f64,
    guess: &State,
    settings: &ContinuationSettings,
) -> Result<Branch, ContinuationError> {
    settings.validate()?;
    let sv = Solver {
        cfg,
        omega,
        s: settings,
    };
    let first = start_point(&sv, guess)?;
    Ok(follow(&sv, first, None))
}

pub(crate) fn start_point(sv: &Solver, guess: &State) -> Result<BranchPoint, ContinuationError> {
    let mut map = sv.map_at(sv.s.from)?;
    let (o0, info) = crate::orbit::solve(&mut map, guess, sv.s.k, &sv.s.newton)
        .map_err(ContinuationError::Start)?;
    point(&mut map, sv.s.from, &o0, info.iterations).ok_or(ContinuationError::Start(
        crate::orbit::OrbitError::NewtonDiverged {
            iterations: info.iterations,
            residual: f64::NAN,
        },
    ))
}

/// The weighted secant metric's norm of `b - a`.
pub(crate) fn dist(a: &BranchPoint, b: &BranchPoint, w: f64) -> f64 {
    let dp = b.param - a.param;
    (w * (&b.coords - &a.coords).norm_squared() + dp * dp).sqrt()
}

fn cos_angle(a0: &BranchPoint, a: &BranchPoint, b: &BranchPoint, w: f64) -> f64 {
    let (d1, d2) = (&a.coords - &a0.coords, &b.coords - &a.coords);
    let (p1, p2) = (a.param - a0.param, b.param - a.param);
    let dot = w * d1.dot(&d2) + p1 * p2;
    let n = dist(a0, a, w) * dist(a, b, w);
    if n == 0.0 {
        1.0
    } else {
        dot / n
    }
}

/// The second point of the first secant (arclength mode): the corrected point at the first of
/// 16 halvings of the step from `f` in direction `dir` that the branch guard accepts.
fn second_point(sv: &Solver, f: &BranchPoint, dir: f64) -> Option<BranchPoint> {
    let s = sv.s;
    (0..16).find_map(|i| {
        let b = sv.correct(f.param + dir * s.step / 2f64.powi(i), &f.coords, f.kn)?;
        (!s.guard.enabled || same_branch(s, f, &b).is_ok()).then_some(b)
    })
}

/// Follow the branch from `first` (and `second`, a second point giving the first secant in
/// arclength mode) to `settings.to`.
pub(crate) fn follow(sv: &Solver, first: BranchPoint, second: Option<BranchPoint>) -> Branch {
    let s = sv.s;
    let dir = (s.to - s.from).signum();
    let (lo, hi) = (s.from.min(s.to), s.from.max(s.to));
    let span = (s.to - s.from).abs();
    let w = 1.0 / first.coords.norm_squared().max(1.0);
    let cos_max = s.guard.max_angle_deg.to_radians().cos();
    let mut points = vec![first];
    let mut bifs = Vec::new();
    let mut stopped = None;
    let mut rejected = 0;
    let mut h = s.step;
    if s.arclength {
        let second = second.or_else(|| second_point(sv, &points[0], dir));
        let Some(p1) = second else {
            return Branch {
                param_name: s.param.name().to_string(),
                points,
                bifurcations: bifs,
                stopped: Some(Stop::NoSecant),
                rejected_steps: 0,
            };
        };
        let a = points[0].clone();
        accept_segment(sv, &a, &p1, 0, w, &mut bifs);
        points.push(p1);
    }
    let (h_min, h_max, grow) = if s.arclength {
        (1e-6 * s.step, 20.0 * s.step, 1.3)
    } else {
        (s.step / 64.0, s.step, 1.5)
    };
    'outer: while points.len() < s.max_points {
        let n = points.len();
        let last = points[n - 1].clone();
        crate::files::progress::report((last.param - s.from) / (s.to - s.from));
        let predicted = if s.arclength {
            arclength_step(sv, &points[n - 2], &last, h, w, (lo, hi))
        } else {
            sequential_step(sv, &last, h, dir, span)
        };
        let (cand, at_end) = match predicted {
            Predicted::Candidate(c, at_end) => (*c, at_end),
            Predicted::Done => break 'outer,
            Predicted::Degenerate => {
                stopped = Some(Stop::StepTooSmall {
                    param: last.param,
                    failure: GuardFailure::NewtonFailed,
                });
                break;
            }
        };
        let verdict = cand.and_then(|b| {
            if s.guard.enabled {
                same_branch(s, &last, &b)?;
                if n >= 2 && cos_angle(&points[n - 2], &last, &b, w) < cos_max {
                    return Err(GuardFailure::SecantAngle);
                }
            }
            Ok(b)
        });
        let verdict = verdict.and_then(|b| {
            let k = bifs.len();
            if accept_segment(sv, &last, &b, n - 1, w, &mut bifs) || !s.guard.enabled {
                Ok(b)
            } else {
                bifs.truncate(k);
                Err(GuardFailure::ImpactsJumped)
            }
        });
        match verdict {
            Ok(b) => {
                points.push(b);
                h = (h * grow).min(h_max);
                if at_end {
                    break;
                }
            }
            Err(f) => {
                rejected += 1;
                if h * 0.5 >= h_min * (1.0 - 1e-12) && !at_end {
                    h *= 0.5;
                    continue;
                }
                // At the step floor. A symmetric branch near its symmetry breaking (where
                // Newton on P^k is nearly singular): one step by the symmetric orbit's equation
                // G(y) = y, regular there, then verified by Newton on P^k from its root.
                if last.symmetric && last.tests.symmetry_breaking.is_some() && !at_end {
                    let d = if s.arclength {
                        (last.param - points[n - 2].param).signum()
                    } else {
                        dir
                    };
                    let p = last.param + d * (s.step / 64.0);
                    if (lo..=hi).contains(&p) {
                        if let Some(b) = symmetric_step(sv, &last, p) {
                            if accept_segment(sv, &last, &b, n - 1, w, &mut bifs) {
                                points.push(b);
                                continue;
                            }
                        }
                    }
                }
                // An asymmetric branch that cannot go on may end on the
                // symmetric branch: look for the symmetry breaking just ahead.
                if last.tests.defect.is_some() {
                    let d = if s.arclength {
                        (last.param - points[n - 2].param).signum()
                    } else {
                        dir
                    };
                    let reach = (h.max(h_min) * 4.0).max(s.step);
                    if let Some(bf) = sb_ahead(sv, &last, n - 1, d, reach) {
                        let param = bf.param;
                        // The same point may already be located by the defect's sign change on
                        // the last segment: report it once (both are bisected to 1e-9).
                        let known = bifs.iter().any(|b: &Bifurcation| {
                            b.kind == BifurcationKind::SymmetryBreaking
                                && (b.param - param).abs() <= 1e-8
                        });
                        if !known {
                            bifs.push(bf);
                        }
                        stopped = Some(Stop::MetSymmetricBranch { param });
                        break;
                    }
                }
                stopped = Some(Stop::StepTooSmall {
                    param: last.param,
                    failure: f,
                });
                break;
            }
        }
    }
    if stopped.is_none() && points.len() >= s.max_points {
        stopped = Some(Stop::MaxPoints);
    }
    Branch {
        param_name: s.param.name().to_string(),
        points,
        bifurcations: bifs,
        stopped,
        rejected_steps: rejected,
    }
}

/// What one predictor-corrector step proposes.
enum Predicted {
    /// A corrected point (or why the correction failed), and whether it lands on an end of the
    /// range.
    Candidate(Box<Result<BranchPoint, GuardFailure>>, bool),
    /// The range is done.
    Done,
    /// The secant has zero length (two equal points): no direction to go on.
    Degenerate,
}

/// One pseudo-arclength step of length `h` along the secant from `a` to `last` (coordinates
/// weighted by `w`), corrected; past an end of `range` it lands on that end by a plain
/// correction from the linear interpolation between `last` and the corrected point.
fn arclength_step(
    sv: &Solver,
    a: &BranchPoint,
    last: &BranchPoint,
    h: f64,
    w: f64,
    (lo, hi): (f64, f64),
) -> Predicted {
    let du = &last.coords - &a.coords;
    let dp = last.param - a.param;
    let norm = (w * du.norm_squared() + dp * dp).sqrt();
    if norm == 0.0 {
        return Predicted::Degenerate;
    }
    let (tu, tp) = (du / norm, dp / norm);
    let up = &last.coords + &tu * h;
    let pp = last.param + tp * h;
    let corrected = sv.correct_arclength((&up, pp), (&tu, tp), last.kn, w);
    if let Some((u, p)) = &corrected {
        let moved = (w * (u - &up).norm_squared() + (p - pp).powi(2)).sqrt();
        if moved > CORRECTOR_JUMP * h {
            return Predicted::Candidate(Box::new(Err(GuardFailure::CorrectorJump)), false);
        }
    }
    match corrected {
        Some((u, p)) if !(lo - 1e-12..=hi + 1e-12).contains(&p) => {
            let end = if p > hi { hi } else { lo };
            if (end - last.param).abs() > 1e-12
                && (end - last.param).signum() == (p - last.param).signum()
            {
                let f = (end - last.param) / (p - last.param);
                let ue = &last.coords + (&u - &last.coords) * f;
                let c = sv
                    .correct(end, &ue, last.kn)
                    .ok_or(GuardFailure::NewtonFailed);
                Predicted::Candidate(Box::new(c), true)
            } else {
                Predicted::Done
            }
        }
        Some((u, p)) => Predicted::Candidate(
            Box::new(sv.correct(p, &u, last.kn).ok_or(GuardFailure::NewtonFailed)),
            false,
        ),
        None => Predicted::Candidate(Box::new(Err(GuardFailure::NewtonFailed)), false),
    }
}

/// One sequential step (the paper's Section 4.2): the next parameter value `h` further in
/// direction `dir` (the last one exactly `s.to`), corrected from the last point; on Sigma with
/// the neighbouring impact counts too if the count changed (paper 6.1.1).
fn sequential_step(sv: &Solver, last: &BranchPoint, h: f64, dir: f64, span: f64) -> Predicted {
    let s = sv.s;
    let done = (last.param - s.from).abs();
    if done >= span * (1.0 - 1e-12) {
        return Predicted::Done;
    }
    let p = if done + h >= span * (1.0 - 1e-9) {
        s.to
    } else {
        last.param + dir * h
    };
    let c = sv
        .correct(p, &last.coords, last.kn)
        .or_else(|| {
            if s.section != SectionKind::Impact {
                return None;
            }
            [last.kn.0 + 1, last.kn.0.saturating_sub(1)]
                .into_iter()
                .filter(|&k| k >= 1)
                .find_map(|k| sv.correct(p, &last.coords, (k, last.kn.1)))
        })
        .ok_or(GuardFailure::NewtonFailed);
    Predicted::Candidate(Box::new(c), false)
}

/// The guard's point checks (all but the secant angle): Newton iterations, symmetry, no
/// collapse of the symmetry defect or of the distance to the half-period orbit.
fn same_branch(
    s: &ContinuationSettings,
    last: &BranchPoint,
    b: &BranchPoint,
) -> Result<(), GuardFailure> {
    if b.iterations > s.guard.max_iterations {
        return Err(GuardFailure::SlowNewton);
    }
    if b.symmetric != last.symmetric {
        return Err(GuardFailure::SymmetryChanged);
    }
    if let (Some(da), Some(db)) = (last.half_period_distance, b.half_period_distance) {
        if db < 1e-3 * da || db < 1e-9 {
            return Err(GuardFailure::PeriodHalved);
        }
    }
    // An asymmetric point whose symmetry defect collapsed by more than 1e3 in one step landed
    // on (within Newton's round-off stall of) the symmetric orbit.
    if let (Some(da), Some(db)) = (&last.tests.defect, &b.tests.defect) {
        if db.norm() < 1e-3 * da.norm() {
            return Err(GuardFailure::SymmetryChanged);
        }
    }
    Ok(())
}
