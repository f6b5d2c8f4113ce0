//! Continuation of periodic orbits in a parameter (paper Section 4.2), bifurcation detection and
//! location.
//!
//! - Sequential continuation (the paper's): the orbit at `alpha_j` is the Newton guess at
//!   `alpha_{j+1}`.
//! - Pseudo-arclength (`arclength = true`): unknowns `z = (u, alpha)`, secant predictor
//!   `z_pred = z_j + h t_j`, corrector Newton on `[F(u, alpha); t_j . (z - z_pred)] = 0` with
//!   `dF/du` analytic and `dF/dalpha` by central differences. It passes folds, so unstable parts
//!   of a branch are traced (the broken lines of Figs. 7 and 17).
//!
//! Between two branch points the multipliers are compared; a change in the number outside the
//! unit circle is classified (`cyclic_fold`: a real multiplier through +1, `symmetry_breaking`:
//! the same on a mirror-symmetric orbit, `flip`: through -1, `neimark_sacker`: a complex pair,
//! with its angle) and located by bisection along the segment to `1e-9` in the parameter. A
//! change in the number of impacts per period is located likewise and reported as
//! `impact_count_change` when no multiplier leaves the unit circle (paper 6.1.1), else as
//! `grazing`.

use crate::integrate::State;
use crate::model::{ModelConfig, ModelError, ModelKey};
use crate::orbit::{solve_with_periods, NewtonSettings, Orbit, OrbitError};
use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::{Complex, DVector};
use serde::Serialize;

/// The continuation parameter: the forcing frequency, or any numeric model key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    /// omega = Omega / omega0.
    Omega,
    /// A model value by its key (e.g. `contact.gap1`, `sdof.beta`), set by
    /// [`ModelKey::set_f64`].
    Model(ModelKey),
}

impl Param {
    /// Parse `omega` or a model key.
    ///
    /// # Errors
    /// [`ModelError::UnknownKey`] for a name that is neither.
    pub fn parse(s: &str) -> Result<Param, ModelError> {
        if s == "omega" {
            Ok(Param::Omega)
        } else {
            s.parse().map(Param::Model)
        }
    }

    /// The name (`omega` or the key).
    pub fn name(&self) -> &'static str {
        match self {
            Param::Omega => "omega",
            Param::Model(k) => k.name(),
        }
    }
}

/// A model and forcing frequency with the parameter applied, and the model validated.
///
/// # Errors
/// [`ModelError::InvalidParameter`] if the value is not finite or the model refuses it.
pub fn with_param(
    cfg: &ModelConfig,
    omega: f64,
    p: &Param,
    value: f64,
) -> Result<(ModelConfig, f64), ModelError> {
    match p {
        Param::Omega => Ok((*cfg, value)),
        Param::Model(key) => {
            let mut c = *cfg;
            key.set_f64(&mut c, value)?;
            c.validate()?;
            Ok((c, omega))
        }
    }
}

/// Errors of continuation.
#[derive(Debug, thiserror::Error)]
pub enum ContinuationError {
    /// Bad parameter or model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The first orbit could not be found.
    #[error("no periodic orbit at the start of the branch: {0}")]
    Start(OrbitError),
    /// Building the map failed.
    #[error(transparent)]
    Map(#[from] crate::poincare::PoincareError),
}

/// Settings of a continuation run.
#[derive(Debug, Clone)]
pub struct ContinuationSettings {
    /// The parameter.
    pub param: Param,
    /// Start value.
    pub from: f64,
    /// End value.
    pub to: f64,
    /// Step in the parameter (sequential) or initial arclength step (arclength).
    pub step: f64,
    /// Section the orbits are solved on.
    pub section: SectionKind,
    /// Map iterates of the fixed point (impacts per orbit on Sigma, periods on Sigma_t).
    pub k: usize,
    /// Pseudo-arclength instead of sequential continuation.
    pub arclength: bool,
    /// Locate bifurcations by bisection (default true).
    pub locate: bool,
    /// Maximum number of branch points (default 10000).
    pub max_points: usize,
    /// Newton settings.
    pub newton: NewtonSettings,
}

impl ContinuationSettings {
    /// Sequential continuation from `from` to `to` in steps of `step` on `section`.
    pub fn new(param: Param, from: f64, to: f64, step: f64, section: SectionKind) -> Self {
        ContinuationSettings {
            param,
            from,
            to,
            step,
            section,
            k: 1,
            arclength: false,
            locate: true,
            max_points: 10_000,
            newton: NewtonSettings::default(),
        }
    }
}

/// One point of a branch.
#[derive(Debug, Clone, Serialize)]
pub struct BranchPoint {
    /// Parameter value.
    pub param: f64,
    /// Impact velocities on Sigma along one period of the orbit.
    pub section_velocities: Vec<f64>,
    /// Impacts on Sigma per orbit period.
    pub impacts: usize,
    /// Stable (all multipliers inside the unit circle).
    pub stable: bool,
    /// Mirror-symmetric orbit.
    pub symmetric: bool,
    /// Floquet multipliers `[re, im]`, by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Newton iterations of the correction.
    pub iterations: usize,
    /// The stroboscopic or impact-section coordinates (not serialized).
    #[serde(skip)]
    pub coords: DVector<f64>,
    /// The fixed point (not serialized).
    #[serde(skip)]
    pub start: Option<State>,
    /// Map iterates `k` and periods `n` of the fixed point.
    #[serde(skip)]
    pub kn: (usize, u64),
}

/// Kinds of events between two branch points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BifurcationKind {
    /// A real multiplier through +1 (a fold of the branch).
    CyclicFold,
    /// A real multiplier through -1.
    Flip,
    /// A complex pair through the unit circle.
    NeimarkSacker,
    /// A real multiplier through +1 on a mirror-symmetric orbit (pitchfork).
    SymmetryBreaking,
    /// The number of impacts changes together with a loss of smoothness of the map.
    Grazing,
    /// The number of impacts per period changes with no multiplier leaving the unit circle.
    ImpactCountChange,
}

/// A located event.
#[derive(Debug, Clone, Serialize)]
pub struct Bifurcation {
    /// Kind.
    pub kind: BifurcationKind,
    /// Parameter value (located to `1e-9`).
    pub param: f64,
    /// Multipliers at the located point `[re, im]`.
    pub multipliers: Vec<[f64; 2]>,
    /// Angle `arg(mu)` of the critical pair in radians (Neimark-Sacker only).
    pub angle: Option<f64>,
    /// Impacts per period before and after (impact-count changes).
    pub impacts: Option<(usize, usize)>,
}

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
    pub stopped: Option<String>,
}

fn mults(o: &Orbit) -> Vec<[f64; 2]> {
    o.multipliers.iter().map(|m| [m.re, m.im]).collect()
}

/// Counts of multipliers outside the unit circle: (real > 1, real < -1, complex pairs).
fn outside(m: &[[f64; 2]]) -> (usize, usize, usize) {
    let mut c = (0, 0, 0);
    for z in m {
        let r = (z[0] * z[0] + z[1] * z[1]).sqrt();
        if r >= 1.0 {
            if z[1] == 0.0 {
                if z[0] > 0.0 {
                    c.0 += 1
                } else {
                    c.1 += 1
                }
            } else if z[1] > 0.0 {
                c.2 += 1
            }
        }
    }
    c
}

struct Solver<'a> {
    cfg: &'a ModelConfig,
    omega: f64,
    s: &'a ContinuationSettings,
}

impl Solver<'_> {
    fn map_at(&self, p: f64) -> Result<PoincareMap, ContinuationError> {
        let (c, w) = with_param(self.cfg, self.omega, &self.s.param, p)?;
        let sys = c.build()?;
        Ok(PoincareMap::new(&sys, w, self.s.section)?)
    }

    /// Newton at parameter `p` from coordinates `u` (k, n fixed).
    fn correct(&self, p: f64, u: &DVector<f64>, kn: (usize, u64)) -> Option<BranchPoint> {
        let mut map = self.map_at(p).ok()?;
        // Period label 1, so that a phase slightly below 0 (a neighbour's phase at a new omega)
        // still maps to a valid time.
        let guess = map.state_from(u, 1)?;
        let (o, info) = solve_with_periods(&mut map, &guess, kn.0, kn.1, &self.s.newton).ok()?;
        Some(point(p, &o, info.iterations))
    }

    /// Residual `F(u, p)` for the arclength corrector.
    fn residual(
        &self,
        p: f64,
        u: &DVector<f64>,
        kn: (usize, u64),
        jac: bool,
    ) -> Option<(DVector<f64>, Option<nalgebra::DMatrix<f64>>)> {
        let mut map = self.map_at(p).ok()?;
        let st0 = map.state_from(u, 1)?;
        let mut st = st0.clone();
        let j = map.iterate(&mut st, kn.0, jac, |_| {}).ok()?;
        let mut f = map.coords(&st) - u;
        if map.kind() == SectionKind::Impact {
            let tp = map.period();
            f[0] = st0.time.until(st.time, tp) - kn.1 as f64 * tp;
        }
        Some((f, j.map(|j| j.jacobian)))
    }

    /// Pseudo-arclength corrector from the prediction `(u, p)` with tangent `(tu, tp)` in the
    /// weighted metric `w |du|^2 + dp^2`.
    fn correct_arclength(
        &self,
        zp: (&DVector<f64>, f64),
        t: (&DVector<f64>, f64),
        kn: (usize, u64),
        w: f64,
    ) -> Option<(DVector<f64>, f64)> {
        let (mut u, mut p) = (zp.0.clone(), zp.1);
        let dim = u.len();
        for _ in 0..self.s.newton.max_iter {
            let (f, j) = self.residual(p, &u, kn, true)?;
            let j = j?;
            let hp = 1e-6 * p.abs().max(1e-3);
            let (fp, _) = self.residual(p + hp, &u, kn, false)?;
            let (fm, _) = self.residual(p - hp, &u, kn, false)?;
            let fpar = (fp - fm) / (2.0 * hp);
            let mut a = nalgebra::DMatrix::zeros(dim + 1, dim + 1);
            let mut rhs = DVector::zeros(dim + 1);
            for r in 0..dim {
                for c in 0..dim {
                    a[(r, c)] = j[(r, c)] - if r == c { 1.0 } else { 0.0 };
                }
                a[(r, dim)] = fpar[r];
                rhs[r] = -f[r];
            }
            for c in 0..dim {
                a[(dim, c)] = w * t.0[c];
            }
            a[(dim, dim)] = t.1;
            rhs[dim] = -(w * (&u - zp.0).dot(t.0) + (p - zp.1) * t.1);
            let d = a.lu().solve(&rhs)?;
            for c in 0..dim {
                u[c] += d[c];
            }
            p += d[dim];
            let scale = u.amax().max(1.0);
            if d.amax() <= 1e-10 * scale && f.amax() <= 1e-9 * scale {
                return Some((u, p));
            }
        }
        None
    }
}

fn point(p: f64, o: &Orbit, iterations: usize) -> BranchPoint {
    BranchPoint {
        param: p,
        section_velocities: o.section_velocities.clone(),
        impacts: o.impacts(),
        stable: o.stable(),
        symmetric: o.symmetric,
        multipliers: mults(o),
        iterations,
        coords: o.coords.clone(),
        start: Some(o.start.clone()),
        kn: (o.k, o.periods),
    }
}

/// Continue the orbit through `guess` (a state near the orbit at `settings.from`) from `from` to
/// `to`. The model parameter of `settings.param` is overwritten at each step.
///
/// # Errors
/// [`ContinuationError::Start`] if no orbit is found at `from`; bad parameters.
pub fn continue_branch(
    cfg: &ModelConfig,
    omega: f64,
    guess: &State,
    settings: &ContinuationSettings,
) -> Result<Branch, ContinuationError> {
    let sv = Solver {
        cfg,
        omega,
        s: settings,
    };
    let mut map = sv.map_at(settings.from)?;
    let (o0, info) = crate::orbit::solve(&mut map, guess, settings.k, &settings.newton)
        .map_err(ContinuationError::Start)?;
    let mut points = vec![point(settings.from, &o0, info.iterations)];
    let dir = (settings.to - settings.from).signum();
    let mut stopped = None;
    if settings.arclength {
        arclength(&sv, &mut points, dir, &mut stopped);
    } else {
        // Adaptive sequential steps: halve on a failed correction (down to 1/64 of `step`),
        // grow back by 1.5 after a success.
        let mut h = settings.step;
        let span = (settings.to - settings.from).abs();
        while points.len() < settings.max_points {
            let last = points.last().unwrap_or_else(|| unreachable!()).clone();
            let done = (last.param - settings.from).abs();
            if done >= span * (1.0 - 1e-12) {
                break;
            }
            let p = if done + h >= span * (1.0 - 1e-9) {
                settings.to
            } else {
                last.param + dir * h
            };
            let corrected = sv.correct(p, &last.coords, last.kn).or_else(|| {
                // On Sigma the number of impacts per period may have changed: retry with k from
                // the neighbouring counts (paper 6.1.1).
                if settings.section != SectionKind::Impact {
                    return None;
                }
                [last.kn.0 + 1, last.kn.0.saturating_sub(1)]
                    .into_iter()
                    .filter(|&k| k >= 1)
                    .find_map(|k| sv.correct(p, &last.coords, (k, last.kn.1)))
            });
            match corrected {
                Some(bp) => {
                    points.push(bp);
                    h = (h * 1.5).min(settings.step);
                }
                None if h > settings.step / 64.0 => h *= 0.5,
                None => {
                    stopped = Some(format!("Newton failed at {} = {p} (orbit lost: fold, grazing or loss of the impact)", settings.param.name()));
                    break;
                }
            }
        }
    }
    let bifurcations = if settings.locate {
        locate_all(&sv, &points)
    } else {
        Vec::new()
    };
    Ok(Branch {
        param_name: settings.param.name().to_string(),
        points,
        bifurcations,
        stopped,
    })
}

fn arclength(sv: &Solver, points: &mut Vec<BranchPoint>, dir: f64, stopped: &mut Option<String>) {
    let s = sv.s;
    let (lo, hi) = (s.from.min(s.to), s.from.max(s.to));
    let mut h = s.step;
    // First step sequential, to get a secant.
    let first = points[0].clone();
    let Some(p1) = (0..8).find_map(|i| {
        sv.correct(
            first.param + dir * s.step / 2f64.powi(i),
            &first.coords,
            first.kn,
        )
    }) else {
        *stopped = Some("no second point for the secant (8 halvings of the step)".into());
        return;
    };
    points.push(p1);
    // Metric weight: coordinates are measured relative to their size at the start, so that the
    // arclength step is comparable to a parameter step (u ~ 100 would otherwise dominate).
    let w = 1.0 / points[0].coords.norm_squared().max(1.0);
    while points.len() < s.max_points {
        let n = points.len();
        let (a, b) = (&points[n - 2], &points[n - 1]);
        let du = &b.coords - &a.coords;
        let dp = b.param - a.param;
        let norm = (w * du.norm_squared() + dp * dp).sqrt();
        if norm == 0.0 {
            *stopped = Some("zero secant".into());
            return;
        }
        let (tu, tp) = (du / norm, dp / norm);
        let up = &b.coords + &tu * h;
        let pp = b.param + tp * h;
        match sv.correct_arclength((&up, pp), (&tu, tp), b.kn, w) {
            Some((u, p)) => {
                let kn = b.kn;
                if !(lo - 1e-12..=hi + 1e-12).contains(&p) {
                    // Past an end of the range: land on it by a plain correction from the
                    // linear interpolation between the last point and the corrected one.
                    let end = if p > hi { hi } else { lo };
                    if (end - b.param).abs() > 1e-12
                        && (end - b.param).signum() == (p - b.param).signum()
                    {
                        let f = (end - b.param) / (p - b.param);
                        let ue = &b.coords + (&u - &b.coords) * f;
                        if let Some(bp) = sv.correct(end, &ue, kn) {
                            points.push(bp);
                        }
                    }
                    return;
                }
                // Record with its multipliers through a plain Newton at the corrected point.
                match sv.correct(p, &u, kn) {
                    Some(bp) => {
                        points.push(bp);
                        h = (h * 1.3).min(20.0 * s.step);
                    }
                    None => {
                        *stopped = Some(format!("Newton failed at {} = {p}", s.param.name()));
                        return;
                    }
                }
            }
            None => {
                h *= 0.5;
                if h < 1e-6 * s.step {
                    *stopped = Some(format!(
                        "arclength corrector failed near {} = {}",
                        s.param.name(),
                        b.param
                    ));
                    return;
                }
            }
        }
    }
}

/// Bisection along the segment between two branch points on the predicate `pred` (true at
/// `a`): each midpoint is corrected onto the branch by the arclength corrector with the segment
/// as tangent, so the bisection also works across a fold. Stops at `|dp| <= 1e-9` and `|dz|`
/// small, or after 60 halvings.
fn bisect_segment(
    sv: &Solver,
    a: &BranchPoint,
    b: &BranchPoint,
    pred: &dyn Fn(&BranchPoint) -> bool,
) -> Option<(BranchPoint, BranchPoint)> {
    let (mut lo, mut hi) = (a.clone(), b.clone());
    let w = 1.0 / a.coords.norm_squared().max(1.0);
    for _ in 0..60 {
        let du = &hi.coords - &lo.coords;
        let dp = hi.param - lo.param;
        let norm = (w * du.norm_squared() + dp * dp).sqrt();
        if dp.abs() <= 1e-9 && norm <= 1e-7 {
            break;
        }
        let um = (&lo.coords + &hi.coords) * 0.5;
        let pm = 0.5 * (lo.param + hi.param);
        let tu = &du / norm;
        let tp = dp / norm;
        let m = sv
            .correct_arclength((&um, pm), (&tu, tp), lo.kn, w)
            .and_then(|(u, p)| {
                sv.correct(p, &u, lo.kn)
                    .or_else(|| sv.correct(p, &u, hi.kn))
            })
            .or_else(|| sv.correct(pm, &um, lo.kn))?;
        if pred(&m) {
            lo = m;
        } else {
            hi = m;
        }
    }
    Some((lo, hi))
}

fn locate_all(sv: &Solver, pts: &[BranchPoint]) -> Vec<Bifurcation> {
    let mut out = Vec::new();
    let dir = |i: usize| (pts[i + 1].param - pts[i].param).signum();
    for (i, w) in pts.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let (oa, ob) = (outside(&a.multipliers), outside(&b.multipliers));
        // The branch turns in the parameter next to this segment: a fold.
        let turns = (i > 0 && dir(i - 1) != dir(i)) || (i + 2 < pts.len() && dir(i + 1) != dir(i));
        if oa != ob {
            let kind = if oa.0 != ob.0 {
                if (a.symmetric || b.symmetric) && !turns {
                    BifurcationKind::SymmetryBreaking
                } else {
                    BifurcationKind::CyclicFold
                }
            } else if oa.1 != ob.1 {
                BifurcationKind::Flip
            } else {
                BifurcationKind::NeimarkSacker
            };
            let target = oa;
            let pred = move |p: &BranchPoint| outside(&p.multipliers) == target;
            let (lo, hi) = bisect_segment(sv, a, b, &pred).unwrap_or((a.clone(), b.clone()));
            let at = if sv.s.locate { &hi } else { b };
            let angle = (kind == BifurcationKind::NeimarkSacker).then(|| {
                at.multipliers
                    .iter()
                    .filter(|z| z[1] > 0.0)
                    .max_by(|x, y| (x[0].hypot(x[1])).total_cmp(&y[0].hypot(y[1])))
                    .map(|z| z[1].atan2(z[0]))
                    .unwrap_or(0.0)
            });
            out.push(Bifurcation {
                kind,
                param: 0.5 * (lo.param + hi.param),
                multipliers: at.multipliers.clone(),
                angle,
                impacts: None,
            });
        }
        if a.impacts != b.impacts {
            let na = a.impacts;
            let pred = move |p: &BranchPoint| p.impacts == na;
            let (lo, hi) = bisect_segment(sv, a, b, &pred).unwrap_or((a.clone(), b.clone()));
            let inside = |p: &BranchPoint| outside(&p.multipliers) == (0, 0, 0);
            let kind = if inside(&lo) == inside(&hi)
                && outside(&lo.multipliers) == outside(&hi.multipliers)
            {
                BifurcationKind::ImpactCountChange
            } else {
                BifurcationKind::Grazing
            };
            out.push(Bifurcation {
                kind,
                param: 0.5 * (lo.param + hi.param),
                multipliers: hi.multipliers.clone(),
                angle: None,
                impacts: Some((a.impacts, b.impacts)),
            });
        }
    }
    out
}

/// The critical multiplier modulus of a point (for reports).
pub fn spectral_radius(m: &[[f64; 2]]) -> f64 {
    m.iter()
        .map(|z| Complex::new(z[0], z[1]).norm())
        .fold(0.0, f64::max)
}
