//! A constant load (gravity and a static point load) in the exact integrator: its particular
//! solution against the independent Dormand-Prince 5(4) oracle (`tests/support/multi_dopri.rs`,
//! which adds `System::constant`'s load vector to its own vector field), and the rest state.
//!
//! # `constant_load_matches_dormand_prince`
//! A clamped-free 6-element rod (end condition exact: the clamped dofs removed), gravity
//! `-0.3 m/s^2`, a static load of 0.05 N at node 4, a harmonic 0.1 N at the tip, two sites (tip:
//! gaps 1 and 1.5; node 5: a one-sided stop at gap 0.8), omega 0.8, started at rest (the static
//! equilibrium) and run over `PERIODS` = 4 forcing periods. Both must give the same switch
//! sequence, the first `STRICT_EVENTS` = 20 switch times within `TOL_TAU = 1e-9` (for a
//! crossing speed >= 1, `TOL_TAU / |v|` below), later ones within `TOL_TAU_LATE = 1e-7`, and the same final state to `TOL_Y = 1e-7` relative to its largest component
//! (100 times that after more than 40 switches): the tolerances of `supports_oracle.rs` (the oracle's own event-time error, checked against a
//! second run at 1e-13, is below 1e-12; the exact integrator's grows by the eigendecompositions'
//! round-off restarted at every switch, 1e-10 after tens of switches). At least 6 switches
//! must occur, else the comparison is vacuous. Measured: 76 switches over 4 periods, the worst
//! `|dtau| min(1, |v|)` 2.7e-10. The same rod without its constant load shows the same level
//! (6e-11 to 3e-10): it is the clamped rod's conditioning, not the constant term. On 8 elements
//! the first switch is off by 5e-10 with or without the constant load and a later one by 9e-9
//! (the exact integrator's error grows like eps `(omega_max / omega_min)^2`), so 6 are used.

use crate::support::multi_dopri::{engaged_faces as engaged, Oracle};
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::{End, LoadConfig, ModelConfig, SiteConfig};

const TOL_TAU: f64 = 1e-9;
const TOL_Y: f64 = 1e-7;
/// Switches checked to `TOL_TAU`; later ones to `TOL_TAU_LATE` (module docs).
const STRICT_EVENTS: usize = 20;
const TOL_TAU_LATE: f64 = 1e-7;
const PERIODS: u64 = 4;

fn rod() -> ModelConfig {
    let mut cfg = ModelConfig::default();
    cfg.beam.elements = 6;
    cfg.beam.end0 = End::Clamped;
    cfg.contact.node = 6;
    cfg.contact.gap2 = Some(1.5);
    cfg.force.amplitude = 0.1;
    cfg.force.place_at_node(6);
    cfg.gravity = -0.3;
    cfg.contacts = vec![
        SiteConfig::default(),
        SiteConfig {
            node: Some(5),
            gap_pos: Some(Some(0.8)),
            gap_neg: Some(None),
            ..SiteConfig::default()
        },
    ];
    cfg.loads = vec![LoadConfig {
        node: Some(4),
        static_n: 0.05,
        ..LoadConfig::default()
    }];
    cfg
}

#[test]
fn constant_load_matches_dormand_prince() {
    let sys = rod().build().unwrap();
    let omega = 0.8;
    let mut ex = ExactIntegrator::new(&sys, omega).unwrap();
    let mut st = State::at_rest(&sys);
    if let Some(c) = &sys.constant {
        assert_eq!(st.y.rows(0, sys.ndof()), c.rest);
    }
    let eng0 = engaged(&sys, &st);
    let y0: Vec<f64> = st.y.iter().copied().collect();
    let mut events = Vec::new();
    loop {
        match ex.step(&mut st, Time::period_start(PERIODS)).unwrap() {
            Step::Reached => break,
            Step::Contact(_) => events.extend_from_slice(ex.events()),
            Step::Internal => {}
        }
    }
    let tau_end = PERIODS as f64 * ex.period();
    let (rk, y_rk, eng_rk) = Oracle::new(&sys, omega, 1e-12).run(&y0, &eng0, tau_end);
    let (chk, _, _) = Oracle::new(&sys, omega, 1e-13).run(&y0, &eng0, tau_end);
    assert!(events.len() >= 6, "only {} switches", events.len());
    assert_eq!(events.len(), rk.len(), "switch counts");
    let mut worst = 0.0f64;
    for (i, ((e, r), q)) in events.iter().zip(&rk).zip(&chk).enumerate() {
        assert_eq!(
            (e.site(), e.side(), e.kind),
            (r.site, r.side, r.kind),
            "switch {i}"
        );
        assert!(
            (r.tau - q.tau).abs() < TOL_TAU / 10.0,
            "oracle self error at {i}"
        );
        let cond = 1.0 / r.v.abs().min(1.0);
        let dt = (e.tau - r.tau).abs();
        let tol = if i < STRICT_EVENTS {
            worst = worst.max(dt / cond);
            TOL_TAU
        } else {
            TOL_TAU_LATE
        };
        assert!(dt < tol * cond, "switch {i}: dtau {dt:e}");
    }
    assert_eq!(engaged(&sys, &st), eng_rk);
    let ymax = y_rk.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut dy = 0.0f64;
    for (i, yr) in y_rk.iter().enumerate() {
        dy = dy.max((st.y[i] - yr).abs() / ymax);
    }
    println!("{} switches, worst |dtau| min(1,|v|) of the first {STRICT_EVENTS} {worst:.2e}, final state {dy:.2e}", events.len());
    let tol_y = if events.len() <= 40 {
        TOL_Y
    } else {
        100.0 * TOL_Y
    };
    assert!(dy <= tol_y, "final state differs by {dy:e}");
}

#[test]
fn rest_is_an_equilibrium_without_harmonic_load() {
    // Without the harmonic load the rest state (static equilibrium under gravity and the static
    // load) must stay put: the particular solution's constant part is the rest state itself.
    let mut cfg = rod();
    cfg.force.amplitude = 0.0;
    let sys = cfg.build().unwrap();
    let mut ex = ExactIntegrator::new(&sys, 0.8).unwrap();
    let mut st = State::at_rest(&sys);
    let y0 = st.y.clone();
    while ex.step(&mut st, Time::period_start(3)).unwrap() != Step::Reached {}
    let d = (&st.y - &y0).amax() / y0.amax();
    // Round-off of the modal sum over three periods (eps times the condition of V, ~1e4).
    assert!(d < 1e-10, "drift {d:e}");
}

/// `energy_is_conserved_across_switches`: without damping and harmonic load the total of
/// `System::energies` (kinetic, strain, contact, the constant load's potential) is an invariant
/// of the exact solution. The exact integrator must keep it at every contact switch over 10
/// periods to 1e-10 relative to the largest energy term (round-off of the modal sum, eps times
/// the condition of the eigenvectors ~1e4, restarted at each switch: measured in the test's
/// print: 7.9e-11 over 344 switch steps), with at least 10 switches.
#[test]
fn energy_is_conserved_across_switches() {
    let mut cfg = rod();
    cfg.force.amplitude = 0.0;
    cfg.beam.c_m = 0.0;
    cfg.beam.c_k = 0.0;
    let sys = cfg.build().unwrap();
    let n = sys.ndof();
    let mut st = State::at_rest(&sys);
    // A kick: the rest state plus a velocity growing along the rod.
    let x: Vec<f64> = st.y.rows(0, n).iter().copied().collect();
    let v: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 0.8 * i as f64 } else { 0.0 })
        .collect();
    st = State::new(&sys, Time::ZERO, &x, &v);
    let energy =
        |s: &State| sys.energies(&s.y.rows(0, n).into_owned(), &s.y.rows(n, n).into_owned());
    let e0 = energy(&st);
    let mut ex = ExactIntegrator::new(&sys, 0.8).unwrap();
    let (mut switches, mut worst) = (0usize, 0.0f64);
    loop {
        let step = ex.step(&mut st, Time::period_start(10)).unwrap();
        let e = energy(&st);
        let scale = e.kinetic.abs() + e.strain.abs() + e.contact.abs() + e.load.abs();
        worst = worst.max((e.total - e0.total).abs() / scale);
        match step {
            Step::Reached => break,
            Step::Contact(_) => switches += 1,
            Step::Internal => {}
        }
    }
    println!("{switches} switch steps, worst relative energy change {worst:.2e}");
    assert!(switches >= 10, "only {switches} switches");
    assert!(e0.load != 0.0 && e0.kinetic > 0.0);
    assert!(worst < 1e-10, "energy changed by {worst:e}");
}
