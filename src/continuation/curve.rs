//! Two-parameter curves of located points (docs/continuation.md, "Two-parameter curves").
//!
//! A located fold, flip, Neimark-Sacker, symmetry-breaking or grazing point is followed in a
//! second parameter `param2` by the minimally extended system, solved by the shared Newton
//! at each `param2` (sequential in `param2`, secant predictor):
//! - fold / flip / Neimark-Sacker: unknowns `(u, p)`, equations `P^k(u) - u = 0` (with the time
//!   row on Sigma) and the test function `det(J - I)`, `det(J + I)` or the bialternate product;
//! - symmetry breaking: unknowns `(y, p)` on Sigma_t, `G(y) - y = 0` and `det(DG + I) = 0`
//!   (`G = R o P_{nT/2}`: the symmetric orbit's equation is regular at the symmetry breaking);
//! - grazing (also the impact-count change): nested, `g(p) = x_c(tau*) - gap = 0` by the secant
//!   method in `p`, with the orbit `P^n(y) = y` (Sigma_t) re-solved by Newton at every `p` and
//!   `tau*` the extremum of the contact displacement (`v_c = 0`) followed from the located point
//!   (`-x_c` and `gap2` for site 2). `g` is continuous through the tangency (after it the
//!   extremum lies in a contact phase) but only `C^{1/2}`-smooth there with the elastic stops, which
//!   made a finite-difference Newton on `(y, p, tau_g)` stall on wrong roots (measured: up to
//!   3e-2 off the closed form); the nested secant has no such Jacobian.
//!
//! The Jacobian of the fold, flip, Neimark-Sacker and symmetry-breaking systems is by central differences (step `1e-7 max(1, |z_i|)`), which costs `dim + 2`
//! residuals per Newton step and converges linearly with a factor ~1e-7.

use super::testfn::{bialternate_product, det_shift, half_map, strobe_point};
use super::{with_param, BranchPoint, ContinuationError, ContinuationSettings, Param};
use crate::integrate::{run_until, State};
use crate::model::ModelConfig;
use crate::model::{FaceId, System};
use crate::orbit::{eigenvalues, newton, solve_with_periods, NewtonSettings};
use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The kind of point followed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveKind {
    /// Cyclic fold, `det(J - I) = 0`.
    Fold,
    /// Flip, `det(J + I) = 0`.
    Flip,
    /// Neimark-Sacker, bialternate product `= 0`.
    NeimarkSacker,
    /// Symmetry breaking of a symmetric orbit, `det(DG + I) = 0`.
    SymmetryBreaking,
    /// Grazing of a contact (also the impact-count change): `x_c = gap`, `v_c = 0`.
    Grazing,
}

/// Settings of a two-parameter curve (defaults in brackets).
#[derive(Debug, Clone)]
pub struct CurveSettings {
    /// The kind of point.
    pub kind: CurveKind,
    /// The first parameter, solved for (omega).
    pub param: Param,
    /// The second parameter, stepped (`sdof.beta`).
    pub param2: Param,
    /// Start of `param2` (its value at the located point).
    pub from2: f64,
    /// End of `param2`.
    pub to2: f64,
    /// Step in `param2`; halved on a failed Newton down to `step2 / 64` (`|to2 - from2| / 50`).
    pub step2: f64,
    /// The section of the orbit equations for fold, flip and Neimark-Sacker (impact); the
    /// symmetry breaking and grazing systems are always on Sigma_t.
    pub section: SectionKind,
    /// The face of a grazing point (`0+`, the paper's site 1).
    pub face: FaceId,
    /// Maximum number of points (1000).
    pub max_points: usize,
    /// Newton settings (tolerance 1e-11 relative as for orbits).
    pub newton: NewtonSettings,
}

/// The most points of a two-parameter curve (1000, [`CurveSettings::max_points`]'s default;
/// the command line does not change it).
pub const MAX_CURVE_POINTS: usize = 1000;

impl Default for CurveSettings {
    fn default() -> Self {
        CurveSettings {
            kind: CurveKind::Fold,
            param: Param::Omega,
            param2: Param::Model(crate::model::ModelKey::SdofBeta),
            from2: 0.0,
            to2: 1.0,
            step2: 0.02,
            section: SectionKind::Impact,
            face: FaceId::PAPER_SITE1,
            max_points: MAX_CURVE_POINTS,
            newton: NewtonSettings::default(),
        }
    }
}

/// On which side in `param` of a curve point the orbit followed by Newton from it is stable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StableSide {
    /// Stable below (`param - delta`), not above.
    Below,
    /// Stable above.
    Above,
    /// Stable on both sides (e.g. a grazing that changes no multiplier).
    Both,
    /// Stable on neither side.
    Neither,
}

/// One point of a curve.
#[derive(Debug, Clone, Serialize)]
pub struct CurvePoint {
    /// The first parameter (solved).
    pub param: f64,
    /// The second parameter (stepped).
    pub param2: f64,
    /// Multipliers of the orbit `[re, im]`, by decreasing modulus.
    pub multipliers: Vec<[f64; 2]>,
    /// Stability beside the point (`delta = 1e-6 max(1, |param|)`).
    pub stable_side: StableSide,
}

/// A codimension-two annotation: another test function changed sign between two curve points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveEvent {
    /// `fold`, `flip` or `neimark_sacker` (the other test that changed sign).
    pub test: &'static str,
    /// Between this `param2` ...
    pub param2_before: f64,
    /// ... and this one.
    pub param2_after: f64,
}

/// A two-parameter curve.
#[derive(Debug, Clone, Serialize)]
pub struct CurveResult {
    /// Kind of the point followed: the system solved (serialized as `system`, beside the
    /// `kind` a task asked for: `grazing` for an `impact_change`).
    #[serde(rename = "system")]
    pub kind: CurveKind,
    /// Name of the first parameter.
    pub param: String,
    /// Name of the second parameter.
    pub param2: String,
    /// The points, in `param2` order.
    pub points: Vec<CurvePoint>,
    /// Codimension-two annotations met on the way.
    pub events: Vec<CurveEvent>,
    /// Why the curve ended before `to2`.
    pub stopped: Option<crate::stop::Stop>,
}

struct Ctx<'a> {
    cfg: &'a ModelConfig,
    omega: f64,
    s: &'a CurveSettings,
    kn: (usize, u64),
    /// Grazing: the tracked extremum is a maximum of `+-x_c` (a free-flight peak touching the
    /// gap from inside) or a minimum (a dip inside a contact phase touching it from the contact
    /// side: the split of one contact into two, the beam's impact-count change).
    graze_max: std::cell::Cell<bool>,
    /// Grazing: the stability of the located orbit; an orbit solve landing on one of the other
    /// stability is another orbit (near a grazing an unstable impacting orbit coexists, measured
    /// on the s.d.o.f. at beta 0.46: 1.6e-4 off the closed form) and is rejected.
    graze_stable: std::cell::Cell<Option<bool>>,
}

impl Ctx<'_> {
    fn map(&self, p: f64, p2: f64, section: SectionKind) -> Option<PoincareMap> {
        let (c1, w1) = with_param(self.cfg, self.omega, &self.s.param2, p2).ok()?;
        let (c, w) = with_param(&c1, w1, &self.s.param, p).ok()?;
        let sys = c.build().ok()?;
        PoincareMap::new(&sys, w, section).ok()
    }

    fn section(&self) -> SectionKind {
        match self.s.kind {
            CurveKind::Fold | CurveKind::Flip | CurveKind::NeimarkSacker => self.s.section,
            _ => SectionKind::Stroboscopic,
        }
    }

    /// Orbit residual `F(u)` and `DP^k` at `(p, p2)`.
    fn orbit(
        &self,
        map: &mut PoincareMap,
        u: &DVector<f64>,
    ) -> Option<(DVector<f64>, DMatrix<f64>, State)> {
        let st0 = map.state_from(u, 1)?;
        let mut st = st0.clone();
        let j = map.iterate(&mut st, self.kn.0, true, |_| {}).ok()??;
        let mut f = map.coords(&st) - u;
        if map.kind() == SectionKind::Impact {
            let tp = map.period();
            f[0] = st0.time.until(st.time, tp) - self.kn.1 as f64 * tp;
        }
        Some((f, j.jacobian, st0))
    }

    /// The extended residual at `z = (u, p)` of the fold, flip, Neimark-Sacker and
    /// symmetry-breaking systems (see the module doc).
    fn residual(&self, z: &DVector<f64>, p2: f64) -> Option<DVector<f64>> {
        let m = match self.s.kind {
            CurveKind::Grazing => z.len() - 2,
            _ => z.len() - 1,
        };
        let u = z.rows(0, m).into_owned();
        let p = z[m];
        let mut map = self.map(p, p2, self.section())?;
        let mut r = DVector::zeros(z.len());
        match self.s.kind {
            CurveKind::Fold | CurveKind::Flip | CurveKind::NeimarkSacker => {
                let (f, j, _) = self.orbit(&mut map, &u)?;
                r.rows_mut(0, m).copy_from(&f);
                r[m] = match self.s.kind {
                    CurveKind::Fold => det_shift(&j, -1.0),
                    CurveKind::Flip => det_shift(&j, 1.0),
                    _ => bialternate_product(&eigenvalues(&j).ok()?),
                };
            }
            CurveKind::SymmetryBreaking => {
                let (g, dg) = half_map(map.integrator(), &u, 1, self.kn.1, true).ok()?;
                r.rows_mut(0, m).copy_from(&(g - &u));
                r[m] = det_shift(&dg?, 1.0);
            }
            // Solved by the nested secant (`graze_solve`), not by this system.
            CurveKind::Grazing => return None,
        }
        r.iter().all(|x| x.is_finite()).then_some(r)
    }

    fn solve(&self, z0: &DVector<f64>, p2: f64) -> Option<DVector<f64>> {
        let n = z0.len();
        let eval = |z: &DVector<f64>, jac: bool| -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
            let r = self.residual(z, p2)?;
            if !jac {
                return Some((r, None));
            }
            let mut j = DMatrix::zeros(n, n);
            for c in 0..n {
                let h = 1e-7 * z[c].abs().max(1.0);
                let mut zp = z.clone();
                zp[c] += h;
                let mut zm = z.clone();
                zm[c] -= h;
                let col = (self.residual(&zp, p2)? - self.residual(&zm, p2)?) / (2.0 * h);
                j.set_column(c, &col);
            }
            Some((r, Some(j)))
        };
        newton(
            eval,
            |j, d| j.unwrap_or_else(|| DMatrix::identity(d, d)),
            z0.clone(),
            &self.s.newton,
        )
        .ok()
        .map(|r| r.u)
    }

    /// Multipliers at the converged `z`, the signs of the three generic tests, and the stable
    /// side.
    fn describe(&self, z: &DVector<f64>, p2: f64) -> Option<(CurvePoint, [i8; 3])> {
        let m = match self.s.kind {
            CurveKind::Grazing => z.len() - 2,
            _ => z.len() - 1,
        };
        let u = z.rows(0, m).into_owned();
        let p = z[m];
        let sec = self.section();
        let mut map = self.map(p, p2, sec)?;
        let (_, j, st0) = self.orbit(&mut map, &u)?;
        let mu = eigenvalues(&j).ok()?;
        let sg = |x: f64| x.signum() as i8;
        let signs = [
            sg(det_shift(&j, -1.0)),
            sg(det_shift(&j, 1.0)),
            sg(bialternate_product(&mu)),
        ];
        let delta = 1e-6 * p.abs().max(1.0);
        let stable_at = |q: f64| -> Option<bool> {
            let mut mp = self.map(q, p2, sec)?;
            let (o, _) =
                solve_with_periods(&mut mp, &st0, self.kn.0, self.kn.1, &self.s.newton).ok()?;
            Some(o.stable())
        };
        let side = match (stable_at(p - delta), stable_at(p + delta)) {
            (Some(true), Some(true)) => StableSide::Both,
            (Some(true), _) => StableSide::Below,
            (_, Some(true)) => StableSide::Above,
            _ => StableSide::Neither,
        };
        Some((
            CurvePoint {
                param: p,
                param2: p2,
                multipliers: mu.iter().map(|z| [z.re, z.im]).collect(),
                stable_side: side,
            },
            signs,
        ))
    }
}

/// The grazing function at `(p, p2)`: the orbit by Newton from `y` (Sigma_t), then the extremum
/// of the contact displacement nearest `tg` (bracketed on 64 samples of `n T / 8` around it,
/// refined by 60 bisections of `v_c = 0`): `g = +-x_c(tau*) - gap` (0 at the tangency; positive
/// once it is a contact phase). Returns `(g, y, tau*)`.
fn graze_eval(
    ctx: &Ctx,
    p: f64,
    p2: f64,
    y: &DVector<f64>,
    tg: f64,
) -> Option<(f64, DVector<f64>, f64)> {
    let mut map = ctx.map(p, p2, SectionKind::Stroboscopic)?;
    let st = map.state_from(y, 1)?;
    let (o, _) = solve_with_periods(&mut map, &st, ctx.kn.0, ctx.kn.1, &ctx.s.newton).ok()?;
    match ctx.graze_stable.get() {
        None => ctx.graze_stable.set(Some(o.stable())),
        Some(st) if st != o.stable() => return None,
        Some(_) => {}
    }
    let sys = map.system().clone();
    let tp = map.period();
    let span = ctx.kn.1 as f64 * tp;
    let sgn = ctx.s.face.side.sign();
    let gap = sys.face(ctx.s.face)?.gap;
    let d = sys.dof(ctx.s.face);
    let n = sys.ndof();
    let w = span / 16.0;
    let t0 = (tg - w).max(1e-9 * span);
    let t1 = (tg + w).min(span);
    let integ = map.integrator();
    let at = |from: &State,
              dt: f64,
              integ: &mut crate::integrate::exact::ExactIntegrator|
     -> Option<State> {
        let mut s = from.clone();
        let until = s.time.add(dt, tp);
        run_until(integ, &mut s, until, |_, _| {}).ok()?;
        Some(s)
    };
    let mut prev = at(&o.start, t0, integ)?;
    let mut prev_t = t0;
    let mut best: Option<(f64, State, f64)> = None;
    for i in 1..=64 {
        let t = t0 + (t1 - t0) * i as f64 / 64.0;
        let cur = at(&prev, t - prev_t, integ)?;
        let (va, vb) = (sgn * prev.y[n + d], sgn * cur.y[n + d]);
        let hit = if ctx.graze_max.get() {
            va > 0.0 && vb <= 0.0
        } else {
            va < 0.0 && vb >= 0.0
        };
        if hit {
            let d = ((prev_t + t) * 0.5 - tg).abs();
            if best.as_ref().is_none_or(|b| d < (b.0 - tg).abs()) {
                best = Some((prev_t, prev.clone(), t - prev_t));
            }
        }
        prev = cur;
        prev_t = t;
    }
    let (ta, sa, mut len) = best?;
    let (mut lo_s, mut lo_t) = (sa, ta);
    for _ in 0..60 {
        len *= 0.5;
        let m = at(&lo_s, len, integ)?;
        if (sgn * m.y[n + d] > 0.0) == ctx.graze_max.get() {
            lo_s = m;
            lo_t += len;
        }
    }
    let g = sgn * lo_s.y[d] - gap;
    Some((g, o.start.y.clone(), lo_t))
}

/// Solve `g(p) = 0` at fixed `p2` by the secant method from `p` (and `p + 1e-6 max(1, |p|)`),
/// the orbit re-solved at every evaluation; to `|dp| <= 1e-13 max(1, |p|)` (accepted at
/// `1e-11`, with `|g| <= 1e-8 max(1, |y|)`).
fn graze_solve(
    ctx: &Ctx,
    p: f64,
    p2: f64,
    y: &DVector<f64>,
    tg: f64,
) -> Option<(f64, DVector<f64>, f64)> {
    let mut p0 = p;
    let (mut g0, mut y0, mut t0) = graze_eval(ctx, p0, p2, y, tg)?;
    let mut p1 = p + 1e-6 * p.abs().max(1.0);
    let (mut g1, mut y1, mut t1) = graze_eval(ctx, p1, p2, &y0, t0)?;
    for _ in 0..40 {
        if g1 == g0 {
            break;
        }
        let pn = p1 - g1 * (p1 - p0) / (g1 - g0);
        if !pn.is_finite() {
            return None;
        }
        let (gn, yn, tn) = graze_eval(ctx, pn, p2, &y1, t1)?;
        (p0, g0, y0, t0) = (p1, g1, y1, t1);
        (p1, g1, y1, t1) = (pn, gn, yn, tn);
        if (p1 - p0).abs() <= 1e-13 * p1.abs().max(1.0) || g1 == 0.0 {
            break;
        }
    }
    let _ = (&y0, t0);
    // Converged in p; g itself carries the orbit's residual (1e-11 of |y|_inf, velocities ~40
    // on the beam), so the sanity bound on it is 1e-8 of max(1, |y|_inf).
    let converged = (p1 - p0).abs() <= 1e-11 * p1.abs().max(1.0) || g1 == 0.0;
    (converged && g1.abs() <= 1e-8 * y1.amax().max(1.0)).then_some((p1, y1, t1))
}

/// The initial unknowns of the extended system at a located point.
fn initial(ctx: &Ctx, pt: &BranchPoint, p2: f64) -> Option<DVector<f64>> {
    let p = pt.param;
    let start = pt.start.clone()?;
    let u: DVector<f64> = match ctx.s.kind {
        CurveKind::Fold | CurveKind::Flip | CurveKind::NeimarkSacker => {
            let mut map = ctx.map(p, p2, ctx.s.section)?;
            let mut st = start;
            map.to_section(&mut st).ok()?;
            map.coords(&st)
        }
        _ => {
            let mut map = ctx.map(p, p2, SectionKind::Stroboscopic)?;
            let st = strobe_point(map.integrator(), &start).ok()?;
            st.y
        }
    };
    let m = u.len();
    let extra = if ctx.s.kind == CurveKind::Grazing {
        2
    } else {
        1
    };
    let mut z = DVector::zeros(m + extra);
    z.rows_mut(0, m).copy_from(&u);
    z[m] = p;
    if ctx.s.kind == CurveKind::Grazing {
        z[m + 1] = grazing_time(ctx, &u, p, p2)?;
    }
    Some(z)
}

/// The time after the period start of the extremum of the contact displacement nearest the
/// gap (of `x_c` for site 1, `-x_c` for site 2; a maximum or a minimum, recorded in
/// `ctx.graze_max`), sampled at `n T / 512`.
fn grazing_time(ctx: &Ctx, y: &DVector<f64>, p: f64, p2: f64) -> Option<f64> {
    let mut map = ctx.map(p, p2, SectionKind::Stroboscopic)?;
    let sys = map.system().clone();
    let tp = map.period();
    let st0 = map.state_from(y, 1)?;
    let n = 512 * ctx.kn.1 as usize;
    let dt = ctx.kn.1 as f64 * tp / n as f64;
    let sgn = ctx.s.face.side.sign();
    let gap = sys.face(ctx.s.face)?.gap;
    let (d, nd) = (sys.dof(ctx.s.face), sys.ndof());
    let mut st = st0.clone();
    let integ = map.integrator();
    let mut best: Option<(f64, f64, bool)> = None;
    let mut prev_v = sgn * st.y[nd + d];
    for i in 1..=n {
        let t = st0.time.add(i as f64 * dt, tp);
        run_until(integ, &mut st, t, |_, _| {}).ok()?;
        let v = sgn * st.y[nd + d];
        let is_max = prev_v > 0.0 && v <= 0.0;
        let is_min = prev_v < 0.0 && v >= 0.0;
        if is_max || is_min {
            let dist = (sgn * st.y[d] - gap).abs();
            if best.is_none_or(|(bd, _, _)| dist < bd) {
                best = Some((dist, (i as f64 - 0.5) * dt, is_max));
            }
        }
        prev_v = v;
    }
    best.map(|(_, t, is_max)| {
        ctx.graze_max.set(is_max);
        t
    })
}

/// The curve's settings against the model: a finite `param2` interval, a positive `step2`, the
/// grazing curve's face on the model, a mirror-symmetric model for the symmetry-breaking curve.
fn check_settings(sys: &System, settings: &CurveSettings) -> Result<(), ContinuationError> {
    let bad = |key, value: String, allowed| ContinuationError::Setting {
        key,
        value,
        allowed,
    };
    if !(settings.from2.is_finite() && settings.to2.is_finite()) || settings.from2 == settings.to2 {
        return Err(bad(
            "to2",
            settings.to2.to_string(),
            "finite, different from from2",
        ));
    }
    if !(settings.step2.is_finite() && settings.step2 > 0.0) {
        return Err(bad(
            "step2",
            settings.step2.to_string(),
            "a finite number > 0",
        ));
    }
    if settings.kind == CurveKind::Grazing && sys.face(settings.face).is_none() {
        return Err(bad(
            "face",
            settings.face.to_string(),
            "a face of the model",
        ));
    }
    if settings.kind == CurveKind::SymmetryBreaking && !sys.is_mirror_symmetric() {
        return Err(bad(
            "kind",
            "symmetry_breaking".into(),
            "a mirror-symmetric model (every site's two faces equal): the symmetry breaking is a \
             bifurcation of the mirror symmetry",
        ));
    }
    Ok(())
}

/// Follow the located point `pt` (a branch point at `pt.param`, from a branch computed with
/// `param2 = settings.from2`, e.g. [`super::Bifurcation::point`]) in `param2` from `from2` to
/// `to2`.
///
/// # Errors
/// [`ContinuationError::Setting`] for bad settings or a point the system cannot start from.
pub fn run_curve(
    cfg: &ModelConfig,
    omega: f64,
    pt: &BranchPoint,
    settings: &CurveSettings,
) -> Result<CurveResult, ContinuationError> {
    let bad = |key, value: String, allowed| ContinuationError::Setting {
        key,
        value,
        allowed,
    };
    let sys = cfg.build()?;
    check_settings(&sys, settings)?;
    let kn = match settings.kind {
        CurveKind::Fold | CurveKind::Flip | CurveKind::NeimarkSacker => pt.kn,
        _ => (pt.kn.1 as usize, pt.kn.1),
    };
    if settings.kind == CurveKind::SymmetryBreaking && kn.1 % 2 == 0 {
        return Err(bad(
            "kind",
            "symmetry_breaking".into(),
            "a symmetric orbit of an odd number of periods",
        ));
    }
    let ctx = Ctx {
        cfg,
        omega,
        s: settings,
        kn,
        graze_max: std::cell::Cell::new(true),
        graze_stable: std::cell::Cell::new(None),
    };
    let z0 = initial(&ctx, pt, settings.from2).ok_or_else(|| {
        bad(
            "start",
            pt.param.to_string(),
            "a located point whose orbit can be integrated",
        )
    })?;
    let dir = (settings.to2 - settings.from2).signum();
    let span = (settings.to2 - settings.from2).abs();
    let mut out = CurveResult {
        kind: settings.kind,
        param: settings.param.name().to_string(),
        param2: settings.param2.name().to_string(),
        points: Vec::new(),
        events: Vec::new(),
        stopped: None,
    };
    if settings.kind == CurveKind::Grazing {
        return Ok(grazing_curve(&ctx, &z0, out));
    }
    let Some(z) = ctx.solve(&z0, settings.from2) else {
        out.stopped = Some(crate::stop::Stop::NewtonFailed {
            param2: settings.from2,
        });
        return Ok(out);
    };
    let mut zs: Vec<(f64, DVector<f64>)> = vec![(settings.from2, z)];
    let mut signs_prev = None;
    if let Some((cp, sg)) = ctx.describe(&zs[0].1, settings.from2) {
        out.points.push(cp);
        signs_prev = Some(sg);
    }
    let mut h = settings.step2;
    while out.points.len() < settings.max_points {
        let (q, z) = zs.last().cloned().unwrap_or_else(|| unreachable!());
        let done = (q - settings.from2).abs();
        if done >= span * (1.0 - 1e-12) {
            break;
        }
        let q1 = if done + h >= span * (1.0 - 1e-9) {
            settings.to2
        } else {
            q + dir * h
        };
        // Secant predictor in param2.
        let guess = if zs.len() >= 2 {
            let (qa, za) = &zs[zs.len() - 2];
            &z + (&z - za) * ((q1 - q) / (q - qa))
        } else {
            z.clone()
        };
        match ctx.solve(&guess, q1).or_else(|| ctx.solve(&z, q1)) {
            Some(zn) => {
                if let Some((cp, sg)) = ctx.describe(&zn, q1) {
                    if let Some(sp) = signs_prev {
                        for (i, name) in ["fold", "flip", "neimark_sacker"].iter().enumerate() {
                            let own = matches!(
                                (i, settings.kind),
                                (0, CurveKind::Fold)
                                    | (1, CurveKind::Flip)
                                    | (2, CurveKind::NeimarkSacker)
                            );
                            if !own && sp[i] != sg[i] {
                                out.events.push(CurveEvent {
                                    test: name,
                                    param2_before: q,
                                    param2_after: q1,
                                });
                            }
                        }
                    }
                    signs_prev = Some(sg);
                    out.points.push(cp);
                }
                zs.push((q1, zn));
                h = (h * 1.5).min(settings.step2);
            }
            None if h > settings.step2 / 64.0 => h *= 0.5,
            None => {
                out.stopped = Some(crate::stop::Stop::NewtonFailed { param2: q });
                return Ok(out);
            }
        }
    }
    if out.points.len() >= settings.max_points {
        out.stopped = Some(crate::stop::Stop::MaxPoints);
    }
    Ok(out)
}

/// The grazing curve by the nested solve ([`graze_solve`]), sequential in `param2` with a
/// secant predictor in `param`.
fn grazing_curve(ctx: &Ctx, z0: &DVector<f64>, mut out: CurveResult) -> CurveResult {
    let s = ctx.s;
    let m = z0.len() - 2;
    let y0 = z0.rows(0, m).into_owned();
    let (p0, tg0) = (z0[m], z0[m + 1]);
    let dir = (s.to2 - s.from2).signum();
    let span = (s.to2 - s.from2).abs();
    let Some(first) = graze_solve(ctx, p0, s.from2, &y0, tg0) else {
        out.stopped = Some(crate::stop::Stop::NewtonFailed { param2: s.from2 });
        return out;
    };
    let mut pts: Vec<(f64, f64, DVector<f64>, f64)> = vec![(s.from2, first.0, first.1, first.2)];
    let mut h = s.step2;
    while pts.len() < s.max_points {
        let (q, p, y, tg) = pts.last().cloned().unwrap_or_else(|| unreachable!());
        let done = (q - s.from2).abs();
        if done >= span * (1.0 - 1e-12) {
            break;
        }
        let q1 = if done + h >= span * (1.0 - 1e-9) {
            s.to2
        } else {
            q + dir * h
        };
        let pg = if pts.len() >= 2 {
            let (qa, pa, _, _) = &pts[pts.len() - 2];
            p + (p - pa) * (q1 - q) / (q - qa)
        } else {
            p
        };
        match graze_solve(ctx, pg, q1, &y, tg) {
            Some((pn, yn, tn)) => {
                pts.push((q1, pn, yn, tn));
                h = (h * 1.5).min(s.step2);
            }
            None if h > s.step2 / 64.0 => h *= 0.5,
            None => {
                out.stopped = Some(crate::stop::Stop::NewtonFailed { param2: q });
                break;
            }
        }
    }
    for (q, p, y, _) in &pts {
        let mut z = DVector::zeros(m + 2);
        z.rows_mut(0, m).copy_from(y);
        z[m] = *p;
        if let Some((cp, _)) = ctx.describe(&z, *q) {
            out.points.push(cp);
        }
    }
    if out.stopped.is_none() && pts.len() >= s.max_points {
        out.stopped = Some(crate::stop::Stop::MaxPoints);
    }
    out
}

/// The curve from a one-parameter run's located point: `settings.from2` is the value of
/// `param2` in `cfg`.
///
/// # Errors
/// As [`run_curve`].
pub fn curve_from(
    cfg: &ModelConfig,
    omega: f64,
    branch_settings: &ContinuationSettings,
    pt: &BranchPoint,
    settings: &CurveSettings,
) -> Result<CurveResult, ContinuationError> {
    let mut s = settings.clone();
    s.param = branch_settings.param;
    if matches!(
        s.kind,
        CurveKind::Fold | CurveKind::Flip | CurveKind::NeimarkSacker
    ) {
        s.section = branch_settings.section;
    }
    run_curve(cfg, omega, pt, &s)
}
