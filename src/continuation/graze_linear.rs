//! The grazing curve of a non-impacting orbit from its closed form (docs/continuation.md,
//! "Grazing of a non-impacting orbit").
//!
//! With no face engaged the motion is linear: its periodic orbit is the steady state
//! `x(tau) = Re(Y e^{i omega tau})`, `(K - omega^2 M + i omega C) Y = F(omega)` (eq. 1 without
//! contact forces; [`System::harmonic_load`]), and the contact dof `d` of face `f` reaches
//! `max_tau (+-x_d) = |Y_d|`. The orbit grazes `f` where `|Y_d(omega)| = g_f` while
//! `|Y_{d'}| <= g_{f'}` at every other face (else the orbit is an impacting one and this is not
//! its grazing; equality: a symmetric model's two faces graze together). So the located point and every point of the curve are roots in omega of
//! `G(omega) = |Y_d(omega)| - g_f` at the current `param2`, found by bracketing (400 samples
//! of the search window for the located point; outward from the secant predictor along the
//! curve) and an Illinois regula falsi to `|d omega| <= 4 eps omega`. Each point is checked
//! against the map: the period-one orbit on Sigma_t solved by Newton from the steady state must
//! be the steady state (to `1e-8` relative, Newton's `1e-11` with room for the conditioning of
//! `DP - I` near resonance); its multipliers and stable side are reported as for every curve.
//! Both sides of a resonance are roots of `G` alike, so a start on either side works.

use super::curve::{CurvePoint, CurveResult, CurveSettings, StableSide};
use super::{with_param, ContinuationError, Param};
use crate::model::{FaceId, ModelConfig, System};
use crate::orbit::{solve_with_periods, NewtonSettings};
use crate::poincare::{PoincareMap, SectionKind};
use nalgebra::{Complex, DMatrix, DVector};

/// The steady-state amplitude `Y = (K - omega^2 M + i omega C)^-1 F(omega)` of `sys` with no
/// face engaged (`None` at an undamped resonance).
pub fn linear_amplitude(sys: &System, omega: f64) -> Option<DVector<Complex<f64>>> {
    let n = sys.ndof();
    let w2 = omega * omega;
    let a = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(
            sys.stiffness[(i, j)] - w2 * sys.mass[(i, j)],
            omega * sys.damping[(i, j)],
        )
    });
    a.lu().solve(&sys.harmonic_load(omega))
}

/// The steady state at a period start (`e^{i omega tau} = 1`): `x = Re Y`, `v = -omega Im Y`.
pub fn linear_state(sys: &System, omega: f64) -> Option<DVector<f64>> {
    let y = linear_amplitude(sys, omega)?;
    let n = sys.ndof();
    Some(DVector::from_fn(2 * n, |i, _| {
        if i < n {
            y[i].re
        } else {
            -omega * y[i - n].im
        }
    }))
}

/// `G(omega) = |Y_d| - g_f` of face `f`, and whether every other face stays untouched
/// (`|Y_{d'}| < g_{f'}`).
fn margin(sys: &System, f: FaceId, omega: f64) -> Option<(f64, bool)> {
    let y = linear_amplitude(sys, omega)?;
    let gf = sys.face(f)?.gap;
    let g = y[sys.dof(f)].norm() - gf;
    // Another face at most touched (a symmetric model's two faces graze together), to 1e-9
    // relative: the root's own round-off with room.
    let others = sys.faces().filter(|&o| o != f).all(|o| {
        sys.face(o)
            .is_some_and(|fc| y[sys.dof(o)].norm() <= fc.gap * (1.0 + 1e-9))
    });
    Some((g, others))
}

/// Whether the steady state of `sys` at `omega` touches no face (every gap positive and above
/// the amplitude of its dof): the closed form applies.
pub fn non_impacting(sys: &System, omega: f64) -> bool {
    let Some(y) = linear_amplitude(sys, omega) else {
        return false;
    };
    sys.faces().all(|f| {
        sys.face(f)
            .is_some_and(|fc| fc.gap > 0.0 && y[sys.dof(f)].norm() < fc.gap)
    })
}

/// The root of `G` in the bracket `[a, b]` (`G(a) G(b) <= 0`) by the Illinois regula falsi, to
/// `|b - a| <= 4 eps max(|a|, |b|)` (at most 200 steps).
fn root(g: &impl Fn(f64) -> Option<f64>, mut a: f64, mut b: f64) -> Option<f64> {
    let (mut ga, mut gb) = (g(a)?, g(b)?);
    if ga == 0.0 {
        return Some(a);
    }
    let mut side = 0;
    for _ in 0..200 {
        if gb == 0.0 || (b - a).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()) {
            return Some(b);
        }
        let c = (a * gb - b * ga) / (gb - ga);
        let c = if c.is_finite() && c > a.min(b) && c < a.max(b) {
            c
        } else {
            0.5 * (a + b)
        };
        let gc = g(c)?;
        if gc.signum() == gb.signum() {
            (b, gb) = (c, gc);
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            (a, ga) = (b, gb);
            (b, gb) = (c, gc);
            side = 1;
        }
    }
    Some(b)
}

/// The roots of `G` of face `f` in `[lo, hi]` (400 samples, each sign change refined) where
/// every other face stays untouched.
fn roots_in(sys: &System, f: FaceId, lo: f64, hi: f64) -> Vec<f64> {
    let g = |w: f64| margin(sys, f, w).map(|m| m.0);
    let n = 400;
    let mut out = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for i in 0..=n {
        let w = lo + (hi - lo) * i as f64 / n as f64;
        let Some(gw) = g(w) else {
            prev = None;
            continue;
        };
        if let Some((wp, gp)) = prev {
            if gp.signum() != gw.signum() || gw == 0.0 {
                if let Some(r) = root(&g, wp, w) {
                    if margin(sys, f, r).is_some_and(|m| m.1) {
                        out.push(r);
                    }
                }
            }
        }
        prev = Some((w, gw));
    }
    out
}

/// The root of `G` nearest `guess`: brackets searched outward from it by steps of `h`,
/// doubling, up to 40 of them.
fn root_near(sys: &System, f: FaceId, guess: f64, h: f64) -> Option<f64> {
    let g = |w: f64| margin(sys, f, w).map(|m| m.0);
    let g0 = g(guess)?;
    if g0 == 0.0 {
        return Some(guess);
    }
    let mut step = h;
    let (mut lo, mut hi) = (guess, guess);
    for _ in 0..40 {
        let (nlo, nhi) = ((lo - step).max(guess * 1e-3), hi + step);
        for (a, b) in [(nlo, lo), (hi, nhi)] {
            if let (Some(ga), Some(gb)) = (g(a), g(b)) {
                if ga.signum() != gb.signum() {
                    return root(&g, a, b);
                }
            }
        }
        (lo, hi) = (nlo, nhi);
        step *= 2.0;
    }
    None
}

/// The orbit at `(omega, sys)` from the steady state: its multipliers and whether Newton kept
/// it (the steady state is the orbit, to 1e-8 relative).
fn orbit_at(sys: &System, omega: f64, newton: &NewtonSettings) -> Option<(Vec<[f64; 2]>, bool)> {
    let y = linear_state(sys, omega)?;
    let mut map = PoincareMap::new(sys, omega, SectionKind::Stroboscopic).ok()?;
    let st = map.state_from(&y, 1)?;
    let (o, _) = solve_with_periods(&mut map, &st, 1, 1, newton).ok()?;
    let kept = (&o.coords - &y).amax() <= 1e-8 * y.amax().max(1.0);
    Some((o.multipliers.iter().map(|m| [m.re, m.im]).collect(), kept))
}

/// The curve point at `(omega, p2)`, `None` when the map does not confirm the steady state.
fn point(sys: &System, omega: f64, p2: f64, newton: &NewtonSettings) -> Option<CurvePoint> {
    let (multipliers, kept) = orbit_at(sys, omega, newton)?;
    if !kept {
        return None;
    }
    let delta = 1e-6 * omega.abs().max(1.0);
    let stable =
        |w: f64| orbit_at(sys, w, newton).is_some_and(|(m, _)| super::spectral_radius(&m) < 1.0);
    let stable_side = match (stable(omega - delta), stable(omega + delta)) {
        (true, true) => StableSide::Both,
        (true, false) => StableSide::Below,
        (false, true) => StableSide::Above,
        (false, false) => StableSide::Neither,
    };
    Some(CurvePoint {
        param: omega,
        param2: p2,
        multipliers,
        stable_side,
    })
}

/// The located grazing of the non-impacting orbit nearest `start` within `start +- search`
/// at `param2 = settings.from2` (the steady state at `start` itself may impact: the grazing is
/// where it stops doing so), or `None` when there is none in the window or a face is engaged
/// at rest (a gap <= 0: no non-impacting orbit).
///
/// # Errors
/// [`ContinuationError::Model`] for a model value out of range.
pub fn locate(
    cfg: &ModelConfig,
    start: f64,
    search: f64,
    settings: &CurveSettings,
) -> Result<Option<f64>, ContinuationError> {
    let (c, _) = with_param(cfg, start, &settings.param2, settings.from2)?;
    let sys = c.build()?;
    if settings.param != Param::Omega
        || sys
            .faces()
            .any(|f| sys.face(f).is_none_or(|fc| fc.gap <= 0.0))
    {
        return Ok(None);
    }
    let roots = roots_in(
        &sys,
        settings.face,
        (start - search).max(1e-4),
        start + search,
    );
    Ok(roots
        .into_iter()
        .min_by(|a, b| (a - start).abs().total_cmp(&(b - start).abs())))
}

/// The grazing curve of the non-impacting orbit from the located `omega0` at `from2` (see the
/// module doc), stepped by `step2` to `to2` with a secant predictor in omega.
///
/// # Errors
/// [`ContinuationError::Model`] for a `param2` value out of the model's range.
pub fn grazing_curve(
    cfg: &ModelConfig,
    omega0: f64,
    settings: &CurveSettings,
) -> Result<CurveResult, ContinuationError> {
    let s = settings;
    let mut out = CurveResult {
        kind: super::CurveKind::Grazing,
        param: s.param.name().to_string(),
        param2: s.param2.name().to_string(),
        points: Vec::new(),
        events: Vec::new(),
        stopped: None,
    };
    let dir = (s.to2 - s.from2).signum();
    let span = (s.to2 - s.from2).abs();
    let steps = (span / s.step2).ceil().max(1.0) as usize;
    let mut hist: Vec<(f64, f64)> = Vec::new();
    for i in 0..=steps.min(s.max_points.saturating_sub(1)) {
        let q = if i == steps {
            s.to2
        } else {
            s.from2 + dir * s.step2 * i as f64
        };
        let (c, _) = with_param(cfg, omega0, &s.param2, q)?;
        let sys = c.build()?;
        let w = match hist.as_slice() {
            [] => Some(omega0),
            [.., (q0, w0), (q1, w1)] => {
                let pred = w1 + (w1 - w0) * (q - q1) / (q1 - q0);
                root_near(&sys, s.face, pred, 1e-3 * (w1 - w0).abs().max(1e-6 * w1))
            }
            [(_, w1)] => root_near(&sys, s.face, *w1, 1e-4 * w1.abs().max(1e-3)),
        };
        let pt = w
            .filter(|&w| margin(&sys, s.face, w).is_some_and(|m| m.1))
            .and_then(|w| point(&sys, w, q, &s.newton));
        let Some(pt) = pt else {
            out.stopped = Some(crate::stop::Stop::NewtonFailed {
                param2: hist.last().map_or(s.from2, |h| h.0),
            });
            return Ok(out);
        };
        hist.push((q, pt.param));
        out.points.push(pt);
    }
    if steps + 1 > s.max_points {
        out.stopped = Some(crate::stop::Stop::MaxPoints);
    }
    Ok(out)
}
