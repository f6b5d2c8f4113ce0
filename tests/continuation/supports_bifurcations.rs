//! Bifurcations located by the one continuation engine (pseudo-arclength, test functions,
//! bisection) on two models beyond the paper's rod, each checked against an oracle that does
//! not go through the engine:
//!
//! - the one-sided s.d.o.f. (Appendix A's oscillator with the stop at `-x2` removed,
//!   `contact.gap2 = none`): its period-one branch loses stability in a flip. The located
//!   frequency is checked against a re-location from another step and against the root of
//!   `det(J + I)` from independent Newton solves (`orbit::solve`) around it; the orbits at
//!   `omega_b -+ 1e-5` are stable / unstable through a real multiplier below -1. Every branch
//!   point's orbit is closed by the closed-form piece solution of Appendix A (eqs. A.2-A.3,
//!   `SdofPiece`), chained through contact switches the oracle finds on its own.
//! - the two-site beam (the default beam plus a site at node 2 with gaps 1.5 / 1.5): its
//!   symmetric period-one branch on Sigma_t loses stability in a Neimark-Sacker bifurcation,
//!   checked the same way with the root of `|mu|^2 - 1` of the critical complex pair.

use nalgebra::DMatrix;
use vibroimpact::continuation::{
    continue_branch, Bifurcation, BifurcationKind, Branch, ContinuationSettings, Param,
};
use vibroimpact::integrate::State;
use vibroimpact::model::sdof::SdofPiece;
use vibroimpact::model::{FaceId, FaceSet, ModelConfig, ModelKind, System};
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings, Orbit, ShootInfo};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::scene::apply_sets;

use crate::support::models;
use models::two_site_beam;

/// The distance from the located parameter at which the orbits on either side are solved (the
/// brief's 1e-5): far enough that the critical multiplier has left the unit circle by much more
/// than the eigenvalues' round-off (~1e-10), near enough that nothing else changes.
const SIDE: f64 = 1e-5;

/// The location the engine promises: the bisection closes to `|dp| <= 1e-9`
/// (`Bifurcation::resolved`, docs/continuation.md).
const LOCATED: f64 = 1e-9;

/// Newton settings of the independent solves: the default tolerance 1e-11 lets Newton stop
/// after one step from a close guess with a residual up to `1e-11 max(1, |u|)` (measured
/// 1.2e-9 on the beam, `|u|` ~ 120, at `omega_b +- 1e-6`), which moves the multipliers by
/// ~1e-9; 1e-13 makes it take the next quadratic step (measured residuals 3e-14 on the
/// s.d.o.f., 3e-12 to 8e-12 on the beam), so that the test quantities' round-off over their
/// slope (~9 and ~4 per unit omega) is ~1e-11 in omega.
fn tight() -> NewtonSettings {
    NewtonSettings {
        tol: 1e-13,
        ..NewtonSettings::default()
    }
}

/// The one-sided s.d.o.f.: only face `0+` has a stop.
fn one_sided_sdof() -> ModelConfig {
    let mut cfg = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    apply_sets(&mut cfg, &["contact.gap2=none"]).unwrap();
    cfg
}

/// Newton (`orbit::solve`, one map iterate) at `omega` from `guess`.
fn orbit_at(
    cfg: &ModelConfig,
    omega: f64,
    section: SectionKind,
    guess: &State,
    newton: &NewtonSettings,
) -> (Orbit, ShootInfo) {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, section).unwrap();
    solve(&mut m, guess, 1, newton)
        .unwrap_or_else(|e| panic!("no period-one orbit at omega = {omega}: {e}"))
}

/// The period-one orbit reached from rest at `omega` (300 map iterates, as `vibroimpact
/// continue` starts).
fn from_rest(cfg: &ModelConfig, omega: f64, section: SectionKind) -> Orbit {
    let sys = cfg.build().unwrap();
    let mut m = PoincareMap::new(&sys, omega, section).unwrap();
    let g = transient_guess(&mut m, &State::at_rest(&sys), 300).unwrap();
    orbit_at(cfg, omega, section, &g, &NewtonSettings::default()).0
}

/// Pseudo-arclength continuation in omega.
fn arclength(
    cfg: &ModelConfig,
    start: &State,
    (from, to, step): (f64, f64, f64),
    section: SectionKind,
) -> Branch {
    let mut s = ContinuationSettings::new(Param::Omega, from, to, step, section);
    s.arclength = true;
    continue_branch(cfg, from, start, &s).unwrap()
}

/// The one located point of `kind` on `b`.
fn the_one(b: &Branch, kind: BifurcationKind) -> Bifurcation {
    let found: Vec<&Bifurcation> = b.bifurcations.iter().filter(|x| x.kind == kind).collect();
    assert_eq!(
        found.len(),
        1,
        "one {kind:?} expected: {:?}",
        b.bifurcations
    );
    found[0].clone()
}

/// The root of a smooth test quantity `g` near `omega_b` by one Newton step from `omega_b`
/// with the central-difference slope over `+- SIDE`: `r = omega_b - g(0) / g'`. Its errors:
/// the slope's `O(SIDE^2 g''' / g')` and the step's `O((g(0)/g')^2 g'' / g')`, both far below
/// 1e-12 here (`g(0) / g'` is itself ~1e-10), plus `g`'s round-off over `g'`.
fn newton_root(omega_b: f64, g_minus: f64, g0: f64, g_plus: f64) -> f64 {
    let slope = (g_plus - g_minus) / (2.0 * SIDE);
    omega_b - g0 / slope
}

/// `det(J + I)`: zero where a real multiplier passes -1; smooth in omega also where the two
/// multipliers of the s.d.o.f. collide on the real axis just below the flip (the critical
/// multiplier alone has a square-root branch point there).
fn flip_test(o: &Orbit) -> f64 {
    let n = o.jacobian.nrows();
    (&o.jacobian + DMatrix::identity(n, n)).determinant()
}

/// `|mu|^2 - 1` of the complex pair of largest modulus: zero where the pair crosses the unit
/// circle, smooth while it stays complex.
fn torus_test(o: &Orbit) -> f64 {
    let mu = o
        .multipliers
        .iter()
        .find(|m| m.im != 0.0)
        .expect("a complex pair");
    mu.norm_sqr() - 1.0
}

/// The multipliers outside the unit circle.
fn outside(o: &Orbit) -> Vec<nalgebra::Complex<f64>> {
    o.multipliers
        .iter()
        .copied()
        .filter(|m| m.norm() > 1.0)
        .collect()
}

/// The located point of `kind` on the branch from `first` (`(from, to, step)`), and again with
/// the step `step2`; checks the two agree to `LOCATED` and both are resolved. Returns the first.
fn located_twice(
    cfg: &ModelConfig,
    first: &Orbit,
    (from, to, step): (f64, f64, f64),
    step2: f64,
    section: SectionKind,
    kind: BifurcationKind,
) -> (Branch, Bifurcation) {
    let b = arclength(cfg, &first.start, (from, to, step), section);
    let b2 = arclength(cfg, &first.start, (from, to, step2), section);
    let (x, x2) = (the_one(&b, kind), the_one(&b2, kind));
    println!(
        "{kind:?}: step {step} -> {:.12} (segment {}), step {step2} -> {:.12} (segment {}), difference {:.2e}",
        x.param,
        x.segment,
        x2.param,
        x2.segment,
        (x.param - x2.param).abs()
    );
    assert!(
        x.resolved && x2.resolved,
        "bisection did not close: {x:?} {x2:?}"
    );
    // Each resolved location is the midpoint of a bracket of width <= 1e-9 around the root of
    // the test function; two brackets from different segments (different bisection paths) that
    // both hold the root have midpoints within 1e-9 of each other.
    assert!(
        (x.param - x2.param).abs() <= LOCATED,
        "{kind:?} located at {} with step {step} and {} with step {step2}",
        x.param,
        x2.param
    );
    (b, x)
}

/// The orbits at `omega_b - SIDE`, `omega_b`, `omega_b + SIDE` by tight Newton from the located
/// point's orbit.
fn around(cfg: &ModelConfig, bf: &Bifurcation, section: SectionKind) -> [Orbit; 3] {
    let guess = bf.point.as_ref().unwrap().start.clone().unwrap();
    [-SIDE, 0.0, SIDE].map(|d| {
        let (o, info) = orbit_at(cfg, bf.param + d, section, &guess, &tight());
        println!(
            "  omega_b {d:+.0e}: Newton {} iterations, residual {:.1e}, spectral radius {:.9}",
            info.iterations,
            info.residual,
            o.spectral_radius()
        );
        o
    })
}

/// The orbits at `omega_b -+ SIDE` lie on one smooth branch through `omega_b`: their distances
/// from the orbit at `omega_b` agree to first order (ratio `1 + O(SIDE u'' / u')`). At a fold
/// one side would have no orbit and the other two at `O(sqrt(SIDE))`.
fn assert_one_smooth_branch(o: &[Orbit; 3]) {
    let dm = (&o[0].coords - &o[1].coords).amax();
    let dp = (&o[2].coords - &o[1].coords).amax();
    println!(
        "  distances from the located orbit: {dm:.6e} below, {dp:.6e} above, ratio {:.6}",
        dp / dm
    );
    // 1e-2: the second-order term relative to the first is SIDE |u''| / |u'|; 1e-2 allows
    // |u''| / |u'| up to 1e3 (measured: ratios within 3.2e-5 (s.d.o.f.) and 7.4e-5 (beam) of
    // 1); a fold's two orbits would be at O(sqrt(SIDE)) on one side only.
    assert!((dp / dm - 1.0).abs() < 1e-2, "{dm:e} vs {dp:e}");
}

/// The one-sided s.d.o.f.'s period-one branch on the impact section of its one face, from the
/// attractor at 2.0: the engine locates one flip (2.5152). Located to 1e-9: (1) the bisection
/// closed (`resolved`), (2) a run with another step (0.013 against 0.02: another segment,
/// another bisection path) puts it within 1e-9, (3) the root of `det(J + I)` from independent
/// Newton solves at `omega_b` and `omega_b -+ 1e-5` lies within 1e-9 of it; a location off by
/// more than 1e-9 fails (3) whatever the engine's bracket says. The same solves show the flip:
/// stable below, one real multiplier below -1 above, one smooth branch through the point.
#[test]
fn one_sided_sdof_flip_is_located_to_1e9_and_destabilizes_the_branch() {
    let cfg = one_sided_sdof();
    let sys = cfg.build().unwrap();
    assert!(
        sys.sites[0].pos.is_some() && sys.sites[0].neg.is_none(),
        "one stop only"
    );
    let first = from_rest(&cfg, 2.0, SectionKind::Impact);
    assert!(first.stable(), "the attractor from rest at 2.0");
    let (b, flip) = located_twice(
        &cfg,
        &first,
        (2.0, 3.0, 0.02),
        0.013,
        SectionKind::Impact,
        BifurcationKind::Flip,
    );
    // The engine's branch is stable before the segment of the flip and unstable after it.
    assert!(b.points[..=flip.segment].iter().all(|p| p.stable));
    assert!(b.points[flip.segment + 1..].iter().all(|p| !p.stable));

    let o = around(&cfg, &flip, SectionKind::Impact);
    let g = [flip_test(&o[0]), flip_test(&o[1]), flip_test(&o[2])];
    let r = newton_root(flip.param, g[0], g[1], g[2]);
    println!(
        "  det(J + I): {:.6e}, {:.6e}, {:.6e}; its root {r:.12}, {:.2e} from the located {:.12}",
        g[0],
        g[1],
        g[2],
        r - flip.param,
        flip.param
    );
    // The independent root is good to ~1e-11 (newton_root, tight): a deviation above 1e-9 is
    // the engine's location error.
    assert!(
        (r - flip.param).abs() <= LOCATED,
        "root {r} vs located {}",
        flip.param
    );

    // A flip: below, every multiplier inside the unit circle; above, exactly one outside, real
    // and below -1. The period-one orbit itself goes on (J - I stays regular), so both sides
    // are on the one branch.
    assert!(o[0].stable(), "{:?}", o[0].multipliers);
    let out = outside(&o[2]);
    assert_eq!(out.len(), 1, "{:?}", o[2].multipliers);
    assert!(out[0].im == 0.0 && out[0].re < -1.0, "{:?}", out[0]);
    assert_one_smooth_branch(&o);
}

/// The two-site beam's symmetric period-one branch on Sigma_t from the attractor at 6.0: the
/// engine locates one Neimark-Sacker point (6.0749) in [6.0, 6.2]. Located to 1e-9 as the flip
/// above (steps 0.01 and 0.007; the root of `|mu|^2 - 1` of the critical pair from independent
/// Newton solves); stable below, one complex pair outside the unit circle above, one smooth
/// branch through the point.
#[test]
fn two_site_beam_neimark_sacker_is_located_to_1e9_and_destabilizes_the_branch() {
    let cfg = two_site_beam();
    let sys = cfg.build().unwrap();
    assert_eq!(sys.sites.len(), 2);
    let first = from_rest(&cfg, 6.0, SectionKind::Stroboscopic);
    assert!(
        first.stable() && first.symmetric,
        "the symmetric attractor from rest at 6.0"
    );
    let (b, ns) = located_twice(
        &cfg,
        &first,
        (6.0, 6.2, 0.01),
        0.007,
        SectionKind::Stroboscopic,
        BifurcationKind::NeimarkSacker,
    );
    assert!(b.points[..=ns.segment].iter().all(|p| p.stable));
    assert!(!b.points[ns.segment + 1].stable);

    let o = around(&cfg, &ns, SectionKind::Stroboscopic);
    let g = [torus_test(&o[0]), torus_test(&o[1]), torus_test(&o[2])];
    let r = newton_root(ns.param, g[0], g[1], g[2]);
    println!(
        "  |mu|^2 - 1: {:.6e}, {:.6e}, {:.6e}; its root {r:.12}, {:.2e} from the located {:.12}",
        g[0],
        g[1],
        g[2],
        r - ns.param,
        ns.param
    );
    assert!(
        (r - ns.param).abs() <= LOCATED,
        "root {r} vs located {}",
        ns.param
    );

    // A Neimark-Sacker point: below, all multipliers inside; above, exactly one complex pair
    // outside (a real multiplier would be a fold or a flip).
    assert!(o[0].stable(), "{:?}", o[0].multipliers);
    let out = outside(&o[2]);
    assert_eq!(out.len(), 2, "{:?}", o[2].multipliers);
    assert!(
        out[0].im != 0.0 && (out[0] - out[1].conj()).norm() < 1e-12,
        "{out:?}"
    );
    assert_one_smooth_branch(&o);
}

/// A contact switch found by the closed-form oracle.
#[derive(Debug, Clone, Copy)]
struct Switch {
    tau: f64,
    enter: bool,
    v: f64,
}

/// Bisection of a sign change `f(a) >= 0 > f(b)` to adjacent doubles; returns the point past it.
fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    loop {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            return b;
        }
        if f(m) >= 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
}

/// The closed form of Appendix A chained from an impact on face `0+` at `(tau0, v0)` (`x = g`,
/// the face engaged) until the `impacts`-th next impact on `0+` (or `tau_max`). Each piece is an
/// `SdofPiece`; its end is found by the oracle itself: a scan of the piece's distance to the
/// switching threshold on a grid of 1e-3 (a sign change, or an extremum of `x` inside a cell
/// that dips past the threshold: a shallow touch), then bisection to round-off. Shares nothing
/// with the integrator but the model's numbers.
fn closed_form_orbit(
    sys: &System,
    omega: f64,
    (tau0, v0): (f64, f64),
    impacts: usize,
    tau_max: f64,
) -> Vec<Switch> {
    let gap = sys.sites[0].pos.unwrap().gap;
    let engaged = FaceSet(FaceId::PAPER_SITE1.bit());
    let (mut t0, mut v, mut faces) = (tau0, v0, engaged);
    let mut out = Vec::new();
    let h = 1e-3;
    'piece: while t0 < tau_max {
        let p = SdofPiece::new(sys, omega, faces, t0, gap, v);
        // Positive while the piece's state lasts (the start lies on the threshold).
        let d = |t: f64| {
            if t == t0 {
                0.0
            } else if faces.is_free() {
                gap - p.x(t)
            } else {
                p.x(t) - gap
            }
        };
        let mut a = t0;
        while a < tau_max {
            let b = a + h;
            let mut end = (d(b) < 0.0).then(|| bisect(a, b, d));
            if end.is_none() && p.v(a).signum() != p.v(b).signum() {
                let sa = p.v(a).signum();
                let te = bisect(a, b, |t| if p.v(t).signum() == sa { 1.0 } else { -1.0 });
                if d(te) < 0.0 {
                    end = Some(bisect(a, te, d));
                }
            }
            if let Some(t) = end {
                let enter = faces.is_free();
                v = p.v(t);
                out.push(Switch { tau: t, enter, v });
                faces = if enter { engaged } else { FaceSet::FREE };
                t0 = t;
                if out.iter().filter(|s| s.enter).count() == impacts {
                    break 'piece;
                }
                continue 'piece;
            }
            a = b;
        }
        break;
    }
    out
}

/// Every point of the one-sided s.d.o.f.'s branch (stable and unstable, and the located flip),
/// re-solved by Newton, is closed by the closed form: from the orbit's start the chained pieces
/// come back to the same impact velocity `n T` later through the same switches.
#[test]
fn one_sided_sdof_branch_orbits_close_under_the_closed_form() {
    let cfg = one_sided_sdof();
    let sys = cfg.build().unwrap();
    let face = sys.sites[0].pos.unwrap();
    assert_eq!(
        face.damping, 0.0,
        "eq. (A.1) has an undamped stop (SdofPiece's premise)"
    );
    let first = from_rest(&cfg, 2.0, SectionKind::Impact);
    let b = arclength(&cfg, &first.start, (2.0, 3.0, 0.02), SectionKind::Impact);
    let flip = the_one(&b, BifurcationKind::Flip);
    let mut points: Vec<_> = b.points.iter().collect();
    points.extend(flip.point.as_ref());
    let (mut worst, mut worst_events) = (0.0f64, 0.0f64);
    for p in points {
        let omega = p.param;
        let (o, info) = orbit_at(
            &cfg,
            omega,
            SectionKind::Impact,
            p.start.as_ref().unwrap(),
            &NewtonSettings::default(),
        );
        let tp = std::f64::consts::TAU / omega;
        let v0 = o.start.site_v(&sys, 0);
        // The forcing is T-periodic: start the closed form at the phase (tau in [0, T)), so
        // that its cos(omega tau) is evaluated at small arguments.
        let tau0 = o.start.time.phase;
        let end = tau0 + o.periods as f64 * tp;
        let sw = closed_form_orbit(&sys, omega, (tau0, v0), o.k, end + tp);
        assert_eq!(
            sw.len(),
            o.events.len(),
            "omega {omega}: switches per orbit"
        );
        let last = sw.last().unwrap();
        assert!(last.enter);
        let scale = o.coords.amax().max(1.0);
        let closure = (last.tau - end).abs().max((last.v - v0).abs()) / scale;
        // The integrator's switches, relative to the start, against the oracle's.
        let t_abs = o.start.time.tau(tp);
        let events = sw
            .iter()
            .zip(&o.events)
            .map(|(s, e)| {
                assert_eq!(s.enter, e.kind == vibroimpact::integrate::EventKind::Enter);
                ((s.tau - tau0) - (e.tau - t_abs))
                    .abs()
                    .max((s.v - e.v).abs())
                    / scale
            })
            .fold(0.0, f64::max);
        println!(
            "omega {omega:.9}: stable {:5}, spectral radius {:7.3}, v0 {v0:8.3}, Newton residual {:.1e}, closure {closure:.1e}, switches vs integrator {events:.1e}",
            o.stable(),
            o.spectral_radius(),
            info.residual
        );
        worst = worst.max(closure);
        worst_events = worst_events.max(events);
    }
    println!("worst closure {worst:.2e}, worst switch difference {worst_events:.2e} (relative to max(1, |u|))");
    // 2e-11 relative to max(1, |u|): Newton's acceptance `|P(u) - u| <= 1e-11 max(1, |u|)`
    // (the orbit is a fixed point of the integrator's map to that), plus 1e-11 for the closed
    // form against the integrator: their round-off is ~1e-15 relative per piece (sin, cos, exp
    // at arguments of a few pi), amplified over the period by the map's Jacobian (spectral
    // radius up to 6.1 on this branch) to ~1e-14: three orders of margin (measured: closure
    // 1.9e-15, switches 4.7e-15).
    assert!(worst <= 2e-11, "closure {worst:e}");
    assert!(worst_events <= 2e-11, "switches differ by {worst_events:e}");
}
