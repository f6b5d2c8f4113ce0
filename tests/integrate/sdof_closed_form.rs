//! The exact integrator (n = 1) against the closed-form piece solution of the paper's
//! Appendix A (eqs. A.2-A.3, `model::sdof::SdofPiece`).
//!
//! The oracle chains closed-form pieces and finds each contact switch on its own: a scan of the
//! piece on a grid of 1e-3 (each grid cell is checked for a sign change of the distance to the
//! threshold and, through a sign change of the velocity, for an extremum that crosses it: two
//! close crossings near a grazing turning point are found too), then bisection to round-off. It
//! shares no code with the integrator's root search or its eigendecomposition.
//!
//! Tolerance 1e-10 (the required one): both sides locate switches to a few ulps of tau (~1e-14 at
//! tau ~ 300); the closed form evaluates cos(omega tau) at absolute tau, whose argument carries
//! an error of ~eps * omega * tau ~ 1e-13; over a few hundred switches of a damped motion these
//! stay far below 1e-10. Velocities are compared relative to max(1, |v|).

use vibroimpact::integrate::{exact::ExactIntegrator, run_until, EventKind, State, Time};
use vibroimpact::model::sdof::SdofPiece;
use vibroimpact::model::{ContactConfig, FaceSet, ModelConfig, ModelKind, SdofConfig, System};

/// The paper's contact states: free flight, site 1 (face `0+`), site 2 (face `0-`).
const FREE: FaceSet = FaceSet::FREE;
const SITE1: FaceSet = FaceSet(1);
const SITE2: FaceSet = FaceSet(2);

/// The paper's site number of a one-face state (1 or 2).
fn site_of(st: FaceSet) -> u8 {
    st.faces()
        .next()
        .expect("an engaged face")
        .side
        .paper_site()
}

/// The gaps of the s.d.o.f.'s two faces (site 1, site 2).
fn gaps(sys: &System) -> (f64, f64) {
    let site = &sys.sites[0];
    (site.pos.unwrap().gap, site.neg.unwrap().gap)
}

/// The s.d.o.f. system of `s` with the contact `c`.
fn sdof_system(s: SdofConfig, c: ContactConfig) -> System {
    ModelConfig {
        model: ModelKind::Sdof,
        sdof: s,
        contact: c,
        ..ModelConfig::default()
    }
    .build()
    .unwrap()
}

#[derive(Debug, Clone, Copy)]
struct OracleEvent {
    tau: f64,
    site: u8,
    enter: bool,
    x: f64,
    v: f64,
}

/// Distance to the threshold(s) of `st`: positive inside the state.
fn dist(st: FaceSet, x: f64, (gap1, gap2): (f64, f64)) -> [(f64, FaceSet); 2] {
    match st {
        FREE => [(gap1 - x, SITE1), (x + gap2, SITE2)],
        SITE1 => [(x - gap1, FREE), (f64::INFINITY, FREE)],
        SITE2 => [(-gap2 - x, FREE), (f64::INFINITY, FREE)],
        other => panic!("state {} is none of the paper's", other.name()),
    }
}

fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let fa0 = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if f(m).signum() == fa0.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Chain the closed-form pieces from rest up to `tau_end`.
fn oracle(sys: &System, omega: f64, tau_end: f64) -> Vec<OracleEvent> {
    oracle_from(sys, omega, (0.0, 0.0, 0.0, FREE), tau_end, usize::MAX)
}

/// Chain the closed-form pieces from `(tau0, x0, v0, state)` up to `tau_end` or `max_events`.
fn oracle_from(
    sys: &System,
    omega: f64,
    start: (f64, f64, f64, FaceSet),
    tau_end: f64,
    max_events: usize,
) -> Vec<OracleEvent> {
    let mut events = Vec::new();
    let (mut tau0, mut x0, mut v0, mut st) = start;
    let h = 1e-3;
    let c = gaps(sys);
    'pieces: loop {
        let p = SdofPiece::new(sys, omega, st, tau0, x0, v0);
        let mut a = tau0;
        loop {
            let b = (a + h).min(tau_end);
            for which in 0..2 {
                let g = |t: f64| dist(st, p.x(t), c)[which].0;
                if !g(a).is_finite() {
                    continue;
                }
                let (ga, gb) = (g(a).max(0.0), g(b));
                let mut root = None;
                if gb < 0.0 {
                    root = Some(bisect(a, b, |t| if t == a { ga } else { g(t) }));
                } else {
                    // An extremum of x inside the cell may cross the threshold and come back.
                    let (va, vb) = (p.v(a), p.v(b));
                    if va.signum() != vb.signum() && va != 0.0 {
                        let te = bisect(a, b, |t| p.v(t));
                        if g(te) < 0.0 {
                            root = Some(bisect(a, te, |t| if t == a { ga } else { g(t) }));
                        }
                    }
                }
                if let Some(t) = root {
                    let target = dist(st, 0.0, c)[which].1;
                    let (x, v) = (p.x(t), p.v(t));
                    let (site, enter) = match (st, target) {
                        (FREE, s2) => (site_of(s2), true),
                        (s1, _) => (site_of(s1), false),
                    };
                    events.push(OracleEvent {
                        tau: t,
                        site,
                        enter,
                        x,
                        v,
                    });
                    if events.len() >= max_events {
                        break 'pieces;
                    }
                    tau0 = t;
                    x0 = if site == 1 { c.0 } else { -c.1 };
                    v0 = v;
                    st = target;
                    continue 'pieces;
                }
            }
            if b >= tau_end {
                break 'pieces;
            }
            a = b;
        }
    }
    events
}

fn run_ours(
    s: SdofConfig,
    c: ContactConfig,
    omega: f64,
    periods: u64,
) -> Vec<vibroimpact::integrate::Event> {
    let sys = sdof_system(s, c);
    let mut integ = ExactIntegrator::new(&sys, omega).unwrap();
    let mut state = State::at_rest(&sys);
    let mut ours = Vec::new();
    run_until(
        &mut integ,
        &mut state,
        Time::period_start(periods),
        |e, _| ours.push(*e),
    )
    .unwrap();
    assert!(
        !ours.is_empty(),
        "no contact at all (the case tests nothing)"
    );
    ours
}

fn state_after(e: &vibroimpact::integrate::Event) -> FaceSet {
    match (e.paper_site(), e.kind) {
        (1, EventKind::Enter) => SITE1,
        (2, EventKind::Enter) => SITE2,
        _ => FREE,
    }
}

/// Global comparison from rest over `periods` forcing periods: the whole event sequence.
/// Meaningful only where the motion is not chaotic (a chaotic transient amplifies round-off
/// differences of 1e-16 exponentially, and no two computations agree over 100 periods).
fn compare(name: &str, s: SdofConfig, c: ContactConfig, omega: f64, periods: u64) -> usize {
    let ours = run_ours(s, c, omega, periods);
    let tp = std::f64::consts::TAU / omega;
    let theirs = oracle(&sdof_system(s, c), omega, periods as f64 * tp);
    assert_eq!(ours.len(), theirs.len(), "{name}: event counts differ");
    let (mut dt, mut dv) = (0.0f64, 0.0f64);
    for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
        assert_eq!(a.paper_site(), b.site, "{name}: event {k} site");
        assert_eq!(
            a.kind == EventKind::Enter,
            b.enter,
            "{name}: event {k} kind"
        );
        dt = dt.max((a.tau - b.tau).abs());
        dv = dv.max((a.v - b.v).abs() / b.v.abs().max(1.0));
        assert!(
            (a.x - b.x).abs() < 1e-10,
            "{name}: event {k} x {} vs {}",
            a.x,
            b.x
        );
    }
    println!("global    {name:<30} omega {omega:<6} events {:>5}  max|dtau| {dt:.2e}  max|dv|/max(1,|v|) {dv:.2e}", ours.len());
    assert!(dt < 1e-10, "{name}: switch times differ by {dt:e}");
    assert!(dv < 1e-10, "{name}: switch velocities differ by {dv:e}");
    ours.len()
}

/// Piecewise comparison over `periods` forcing periods: from each of our switches the oracle
/// predicts the next one on its own (closed form + its own root search); every switch time and
/// velocity must agree. Valid for chaotic motion too: each piece is compared, not the
/// round-off-amplifying whole.
fn compare_pieces(name: &str, s: SdofConfig, c: ContactConfig, omega: f64, periods: u64) -> usize {
    let ours = run_ours(s, c, omega, periods);
    let sys = sdof_system(s, c);
    let (mut dt, mut dv) = (0.0f64, 0.0f64);
    // The first piece starts from rest.
    let mut start = (0.0, 0.0, 0.0, FREE);
    for (k, a) in ours.iter().enumerate() {
        let next = oracle_from(&sys, omega, start, a.tau + 1.0, 1);
        assert_eq!(
            next.len(),
            1,
            "{name}: oracle finds no switch after event {k}"
        );
        let b = next[0];
        assert_eq!(
            (a.paper_site(), a.kind == EventKind::Enter),
            (b.site, b.enter),
            "{name}: event {k} kind"
        );
        dt = dt.max((a.tau - b.tau).abs());
        dv = dv.max((a.v - b.v).abs() / b.v.abs().max(1.0));
        start = (a.tau, a.x, a.v, state_after(a));
    }
    println!("piecewise {name:<30} omega {omega:<6} events {:>5}  max|dtau| {dt:.2e}  max|dv|/max(1,|v|) {dv:.2e}", ours.len());
    assert!(dt < 1e-10, "{name}: switch times differ by {dt:e}");
    assert!(dv < 1e-10, "{name}: switch velocities differ by {dv:e}");
    ours.len()
}

fn paper() -> SdofConfig {
    SdofConfig::default()
}

#[test]
fn paper_parameters_symmetric_gaps() {
    // The paper's s.d.o.f. at omega = 4.4 has coexisting attractors and a homoclinic tangle
    // (Fig. 19a): its transient from rest is chaotic, so only the piecewise comparison is sound.
    let c = ContactConfig::default();
    for omega in [4.4, 4.6215, 5.0] {
        compare_pieces(&format!("paper, omega {omega}"), paper(), c, omega, 100);
    }
}

#[test]
fn off_paper_parameters() {
    let s = SdofConfig {
        zeta: 0.02,
        w2: 50.0,
        beta: 7.0,
        ..SdofConfig::default()
    };
    // Chaotic at omega = 2.3: the global comparison with the oracle agrees to 5e-12 for the
    // first 80 switches (tau < 48), then the difference grows tenfold per ~10 tau (measured:
    // 1.8e-10 at tau 61, 3.9e-7 at tau 84, O(1) at tau 159): a positive Lyapunov exponent,
    // so only the piecewise comparison is meaningful over 100 periods.
    compare_pieces(
        "zeta .02, w2 50, beta 7",
        s,
        ContactConfig::default(),
        2.3,
        100,
    );
    let s = SdofConfig {
        zeta: 0.01,
        w2: 10.0,
        beta: 3.0,
        ..SdofConfig::default()
    };
    let c = ContactConfig {
        gap1: Some(1.2),
        gap2: Some(0.8),
        ..ContactConfig::default()
    };
    // Sensitive too (the global difference reaches 8e-10 by 100 periods): piecewise only.
    compare_pieces("asymmetric gaps 1.2 / 0.8", s, c, 1.7, 100);
    // With more damping the motion settles on a periodic orbit, and the whole sequence from
    // rest must agree.
    let s = SdofConfig {
        zeta: 0.05,
        w2: 10.0,
        beta: 3.0,
        ..SdofConfig::default()
    };
    compare("asym. gaps, zeta 0.05", s, c, 1.7, 100);
    compare_pieces("asym. gaps, zeta 0.05", s, c, 1.7, 100);
}

#[test]
fn near_grazing() {
    // Free linear response amplitude beta / sqrt((1 - w^2)^2 + (2 zeta w)^2): tune beta so the
    // steady amplitude exceeds the gap by a tiny overshoot; each contact is then a shallow
    // graze whose two crossings lie 2 sqrt(2 overshoot / x'') apart (3e-4 tau for 1e-8).
    let (zeta, omega) = (0.05f64, 0.8f64);
    let amp1 = 1.0 / ((1.0 - omega * omega).powi(2) + (2.0 * zeta * omega).powi(2)).sqrt();
    for overshoot in [1e-4, 1e-6, 1e-8] {
        let s = SdofConfig {
            zeta,
            w2: 132.7414,
            beta: (1.0 + overshoot) / amp1,
            ..SdofConfig::default()
        };
        let name = format!("near grazing ({overshoot:e} overshoot)");
        let n = compare(&name, s, ContactConfig::default(), omega, 100);
        compare_pieces(&name, s, ContactConfig::default(), omega, 100);
        assert!(
            n > 100,
            "the near-grazing case must keep touching: {n} events"
        );
    }
}
