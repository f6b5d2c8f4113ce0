//! Closed forms for the multi-site model, on hand-built s.d.o.f. systems
//! (`M = 1`, `K = 1`, `C = 2 zeta`):
//!
//! - a preloaded face at rest: the static equilibrium `x* = -k p / (1 + k)` inside the preload
//!   (`p` the interference, gap `-p`) is kept with no switch, to round-off; from `x = 0` the
//!   damped motion settles on `x*` without leaving contact;
//! - a one-sided undamped stop (positive face only, gap `g`, stiffness `k`), unforced at
//!   omega = 1 (no "undamped resonance" refusal without load): the free-oscillation period is
//!   the free arc `2 pi - 2 atan2(v_g, g)` plus the contact arc `2 atan2(v_g / w, g / w^2) / w`
//!   (`w^2 = 1 + k`, `v_g` the speed at the gap), to 1e-12;
//! - base excitation of amplitude `a` equals the force `omega^2 a` (same events and states);
//! - two identical, symmetrically coupled oscillators with symmetric loads hit their stops
//!   simultaneously: every switch is a pair of events at one instant, at the times of one
//!   oscillator alone.

use nalgebra::{DMatrix, DVector};
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Event, EventKind, Integrator, State, Step, Time};
use vibroimpact::model::{Face, FaceSet, Side, Site, System};

fn sdof(zeta: f64, beta: f64, pos: Option<Face>, neg: Option<Face>) -> System {
    let sys = System {
        mass: DMatrix::from_element(1, 1, 1.0),
        damping: DMatrix::from_element(1, 1, 2.0 * zeta),
        stiffness: DMatrix::from_element(1, 1, 1.0),
        force: DVector::from_element(1, beta),
        force_sin: DVector::zeros(1),
        base_sin: DVector::zeros(1),
        base: DVector::zeros(1),
        sites: vec![Site { dof: 0, pos, neg }],
        omega0: 1.0,
        x0: 1.0,
        constant: None,
        base_strain: None,
    };
    sys.check().expect("a valid s.d.o.f.");
    sys
}

fn run(m: &mut ExactIntegrator, st: &mut State, periods: u64) -> Vec<Event> {
    let mut ev = Vec::new();
    while let Step::Contact(_) = m.step(st, Time::period_start(periods)).expect("step") {
        ev.extend_from_slice(m.events());
    }
    ev
}

#[test]
fn preloaded_sdof_rests_in_static_equilibrium() {
    let (k, p) = (0.5, 0.2);
    let face = Face {
        gap: -p,
        stiffness: k,
        damping: 0.0,
    };
    let xstar = -k * p / (1.0 + k);
    // At the equilibrium: no switch, no motion (undamped, so nothing would settle a drift).
    let sup = sdof(0.0, 0.0, Some(face), Some(Face { gap: 1.0, ..face }));
    let mut m = ExactIntegrator::new(&sup, 1.0).expect("unforced at omega = 1 is accepted");
    let mut st = State::new(&sup, Time::ZERO, &[xstar], &[0.0]);
    assert!(st.faces.engaged(0, Side::Pos), "x* lies inside the preload");
    let ev = run(&mut m, &mut st, 20);
    assert!(ev.is_empty(), "a preloaded rest switched: {ev:?}");
    // Round-off: the static solution -K_s^-1 g_s of the tables, a few ulps of x*.
    assert!(
        (st.y[0] - xstar).abs() <= 8.0 * f64::EPSILON * xstar.abs(),
        "{} vs {xstar}",
        st.y[0]
    );
    assert!(
        st.y[1].abs() <= 8.0 * f64::EPSILON * xstar.abs(),
        "v = {}",
        st.y[1]
    );
    // From x = 0 (damped): oscillates in [2 x*, 0] > -p... never leaves the preload, settles.
    let sup = sdof(0.05, 0.0, Some(face), None);
    let mut m = ExactIntegrator::new(&sup, 1.0).unwrap();
    let mut st = State::at_rest(&sup);
    assert!(
        st.faces.engaged(0, Side::Pos),
        "at rest inside the preload the face is engaged"
    );
    let ev = run(&mut m, &mut st, 200);
    assert!(ev.is_empty(), "left the preload: {ev:?}");
    // exp(-zeta w t) over 200 periods of 2 pi: far below 1e-12.
    assert!(
        (st.y[0] - xstar).abs() < 1e-12,
        "settled at {} vs {xstar}",
        st.y[0]
    );
}

#[test]
fn one_sided_undamped_free_period_has_its_closed_form() {
    let (g, k, v0) = (0.6, 24.0, 1.5);
    let sup = sdof(
        0.0,
        0.0,
        Some(Face {
            gap: g,
            stiffness: k,
            damping: 0.0,
        }),
        None,
    );
    let mut m = ExactIntegrator::new(&sup, 1.0).expect("unforced at omega = 1");
    let mut st = State::new(&sup, Time::ZERO, &[0.0], &[v0]);
    let ev = run(&mut m, &mut st, 12);
    let enters: Vec<f64> = ev
        .iter()
        .filter(|e| e.kind == EventKind::Enter)
        .map(|e| e.tau)
        .collect();
    assert!(enters.len() >= 6, "{} impacts", enters.len());
    assert!(
        ev.iter().all(|e| e.side() == Side::Pos),
        "only the positive face exists"
    );
    let vg = (v0 * v0 - g * g).sqrt();
    let w = (1.0 + k).sqrt();
    let y0 = g / (1.0 + k); // the gap relative to the contact equilibrium k g / (1 + k)
    let free = std::f64::consts::TAU - 2.0 * vg.atan2(g);
    let contact = 2.0 * (vg / w).atan2(y0) / w;
    let period = free + contact;
    // First impact: x = v0 sin t reaches g.
    assert!(
        (enters[0] - (g / v0).asin()).abs() < 1e-12,
        "first impact {}",
        enters[0]
    );
    for p in enters.windows(2) {
        // Round-off of tau ~ 70 (a few ulps) and of the switch location: 1e-12.
        assert!(
            (p[1] - p[0] - period).abs() < 1e-12,
            "period {} vs {period}",
            p[1] - p[0]
        );
    }
    for e in ev.iter().filter(|e| e.kind == EventKind::Leave) {
        assert!(
            (e.v + vg).abs() < 1e-12,
            "elastic: leaves at -v_g, got {}",
            e.v
        );
    }
}

#[test]
fn base_excitation_equals_the_equivalent_force() {
    let omega = 2.7;
    let a = 0.4;
    let faces = (
        Some(Face {
            gap: 1.0,
            stiffness: 40.0,
            damping: 0.1,
        }),
        Some(Face {
            gap: 0.5,
            stiffness: 90.0,
            damping: 0.0,
        }),
    );
    let mut base = sdof(0.02, 0.0, faces.0, faces.1);
    base.base = DVector::from_element(1, a);
    let force = sdof(0.02, omega * omega * a, faces.0, faces.1);
    let (mut mb, mut mf) = (
        ExactIntegrator::new(&base, omega).unwrap(),
        ExactIntegrator::new(&force, omega).unwrap(),
    );
    let (mut sb, mut sf) = (State::at_rest(&base), State::at_rest(&force));
    let (eb, ef) = (run(&mut mb, &mut sb, 30), run(&mut mf, &mut sf, 30));
    assert!(eb.len() > 10, "{} switches", eb.len());
    assert_eq!(eb, ef, "base excitation and its equivalent force differ");
    assert_eq!(sb, sf);
}

#[test]
fn symmetric_pair_switches_simultaneously() {
    let kappa = 0.3;
    let face = Face {
        gap: 0.8,
        stiffness: 30.0,
        damping: 0.0,
    };
    let pair = System {
        mass: DMatrix::identity(2, 2),
        damping: DMatrix::identity(2, 2) * 0.04,
        stiffness: DMatrix::from_row_slice(2, 2, &[1.0 + kappa, -kappa, -kappa, 1.0 + kappa]),
        force: DVector::from_element(2, 1.3),
        force_sin: DVector::zeros(2),
        base_sin: DVector::zeros(2),
        base: DVector::zeros(2),
        sites: (0..2)
            .map(|d| Site {
                dof: d,
                pos: Some(face),
                neg: Some(face),
            })
            .collect(),
        omega0: 1.0,
        x0: 1.0,
        constant: None,
        base_strain: None,
    };
    pair.check().expect("a valid pair");
    // The symmetric motion x0 = x1 = x is that of one oscillator (the coupling does not act).
    let one = sdof(0.02, 1.3, Some(face), Some(face));
    let omega = 1.1;
    let (mut mp, mut m1) = (
        ExactIntegrator::new(&pair, omega).unwrap(),
        ExactIntegrator::new(&one, omega).unwrap(),
    );
    let (mut sp, mut s1) = (State::at_rest(&pair), State::at_rest(&one));
    let mut n = 0;
    loop {
        let a = mp.step(&mut sp, Time::period_start(20)).unwrap();
        let b = m1.step(&mut s1, Time::period_start(20)).unwrap();
        assert_eq!(
            std::mem::discriminant(&a),
            std::mem::discriminant(&b),
            "outcomes differ after {n} switches: {a:?} vs {b:?}"
        );
        if a == Step::Reached {
            break;
        }
        let (ev, e1) = (mp.events(), m1.events()[0]);
        assert_eq!(ev.len(), 2, "switch {n} not simultaneous: {ev:?}");
        let mut sites: Vec<usize> = ev.iter().map(|e| e.site()).collect();
        sites.sort();
        assert_eq!(sites, [0, 1], "switch {n}: both sites");
        for e in ev {
            assert_eq!((e.side(), e.kind), (e1.side(), e1.kind), "switch {n}");
            // The pair's modal sums differ from the one oscillator's in round-off only:
            // the time to 1e-12 over tau ~ 100.
            assert!(
                (e.tau - e1.tau).abs() < 1e-12,
                "switch {n}: {} vs {}",
                e.tau,
                e1.tau
            );
        }
        let both = |s: Side| FaceSet(FaceSet::bit(0, s) | FaceSet::bit(1, s));
        assert!(
            sp.faces == FaceSet::FREE || sp.faces == both(Side::Pos) || sp.faces == both(Side::Neg)
        );
        n += 1;
    }
    assert!(n > 10, "{n} switches");
}
