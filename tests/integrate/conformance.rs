//! The `Integrator` contract, checked once for every integrator (one conformance test run over
//! both integrators), on the paper's s.d.o.f. (Appendix A), on the default beam, and on the
//! two-span beam (8 elements, sites at node 4 and node 8: two sites, four faces):
//!
//! 1. `run_until` ends exactly at the requested time, with `Step::Reached`;
//! 2. the events are strictly ordered in time, each lies on its threshold (`|x| = gap` to the
//!    root tolerance: both integrators locate the switch, Newmark by cutting its step), enter and
//!    leave alternate per face (and a face enters only while its site's other face is released,
//!    the gaps summing to more than zero), and the state's engaged faces after the last event
//!    are the ones the events announced;
//! 3. running to `T/2` and then to `T` gives the same switches as one run to `T` (the exact
//!    integrator to round-off; Newmark's steps are cut at `T/2`, so to its own error);
//! 4. the switch sequence is the exact integrator's, and Newmark's switch times converge to it at
//!    second order (the error ratio of steps `h` and `h/2` is 4 within 20 %: the order of the
//!    average-acceleration rule, `docs/validation.md`);
//! 5. a forcing frequency that is not a positive finite number is an error of the constructor,
//!    never a panic.

use vibroimpact::integrate::{
    exact::ExactIntegrator, newmark::NewmarkIntegrator, run_until, Event, EventKind, Integrator,
    State, Time,
};
use vibroimpact::model::{FaceSet, ModelConfig, ModelKind, System};

const PERIODS: u64 = 6;

fn sdof() -> System {
    ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    }
    .build()
    .unwrap()
}

fn beam() -> System {
    ModelConfig::default().build().unwrap()
}

/// The two-span beam: 8 elements, site 0 at node 4 (mid-length), site 1 at node 8 (the free
/// end), both with gaps 1 and the default stiffness.
fn two_span() -> System {
    let mut cfg = ModelConfig::default();
    vibroimpact::scene::apply_sets(
        &mut cfg,
        &["beam.elements=8", "contact.node=4", "contacts.1.node=8"],
    )
    .unwrap();
    cfg.build().unwrap()
}

/// Run `integ` from `state` to `until`, collecting the switches; assert the run ends exactly
/// at `until`.
fn run<I: Integrator>(integ: &mut I, state: &mut State, until: Time) -> Vec<Event> {
    let mut ev = Vec::new();
    run_until(integ, state, until, |e, _| ev.push(*e)).expect("integration");
    assert_eq!(
        state.time, until,
        "run_until must end exactly at the requested time"
    );
    ev
}

/// Contract items 1-3 for one integrator; returns its switches over `PERIODS` periods.
fn contract<I: Integrator>(
    sys: &System,
    make: impl Fn() -> I,
    tol_x: f64,
    tol_split: f64,
) -> Vec<Event> {
    let mut integ = make();
    let mut state = State::at_rest(sys);
    let end = Time::period_start(PERIODS);
    let ev = run(&mut integ, &mut state, end);
    assert!(
        ev.len() >= 4,
        "the case must impact (got {} switches)",
        ev.len()
    );
    assert!(
        sys.sites.iter().all(|s| !s.overlaps()),
        "the cases have no preload: a site engages one face at a time"
    );
    let mut contact = FaceSet::FREE;
    for (i, e) in ev.iter().enumerate() {
        if i > 0 {
            assert!(
                e.tau > ev[i - 1].tau,
                "switch {i} not after switch {}",
                i - 1
            );
        }
        // The face's threshold: +gap for a positive face (the paper's site 1), -gap for a
        // negative one.
        let gap = sys.threshold(e.face);
        assert!(
            (e.x - gap).abs() <= tol_x * gap.abs(),
            "switch {i} at x = {} off its threshold {gap}",
            e.x
        );
        match e.kind {
            EventKind::Enter => {
                assert!(
                    !contact.engaged(e.site(), e.side())
                        && !contact.engaged(e.site(), e.side().other()),
                    "switch {i}: enter on face {} while its site is engaged ({})",
                    e.face,
                    contact.name()
                );
            }
            EventKind::Leave => {
                assert!(
                    contact.contains(e.face),
                    "switch {i}: leave of face {} not engaged ({})",
                    e.face,
                    contact.name()
                );
            }
        }
        contact = contact.toggled_face(e.face);
    }
    assert_eq!(
        state.faces, contact,
        "final contact state differs from the events"
    );

    // Split at the half period index: the same switches.
    let mut integ = make();
    let mut s2 = State::at_rest(sys);
    let mut ev2 = run(&mut integ, &mut s2, Time::period_start(PERIODS / 2));
    ev2.extend(run(&mut integ, &mut s2, end));
    assert_eq!(
        ev.len(),
        ev2.len(),
        "a split run finds another number of switches"
    );
    for (a, b) in ev.iter().zip(&ev2) {
        assert_eq!((a.face, a.kind), (b.face, b.kind));
        assert!(
            (a.tau - b.tau).abs() <= tol_split,
            "split run: switch at {} vs {}",
            a.tau,
            b.tau
        );
    }
    ev
}

fn max_dtau(a: &[Event], b: &[Event]) -> f64 {
    assert_eq!(a.len(), b.len(), "switch counts differ");
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            assert_eq!(
                (x.face, x.kind),
                (y.face, y.kind),
                "switch sequences differ"
            );
            (x.tau - y.tau).abs()
        })
        .fold(0.0, f64::max)
}

fn conformance(sys: &System, omega: f64) {
    let tp = std::f64::consts::TAU / omega;
    // Exact: threshold to the root tolerance (16 eps relative), split run to round-off of the
    // phase (1e-12 on tau ~ 10).
    let exact = contract(
        sys,
        || ExactIntegrator::new(sys, omega).unwrap(),
        1e-12,
        1e-12,
    );
    // Newmark at T/2000 and T/4000: cut steps land on the threshold to its root tolerance; the
    // split run re-cuts the step sequence at T/2, a difference of Newmark's own error
    // (~(omega h)^2 / 12 relative on tau ~ 10: 1e-5 at h = T/2000).
    let h = tp / 2000.0;
    let nm1 = contract(
        sys,
        || NewmarkIntegrator::new(sys, omega, h).unwrap(),
        1e-9,
        1e-4,
    );
    let nm2 = contract(
        sys,
        || NewmarkIntegrator::new(sys, omega, h / 2.0).unwrap(),
        1e-9,
        1e-4,
    );
    let (e1, e2) = (max_dtau(&exact, &nm1), max_dtau(&exact, &nm2));
    let ratio = e1 / e2;
    println!("omega {omega}: Newmark switch-time error {e1:e} (h) {e2:e} (h/2), ratio {ratio:.3}");
    assert!(
        (3.2..=4.8).contains(&ratio),
        "Newmark must converge at second order to the exact switches: ratio {ratio}"
    );

    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            ExactIntegrator::new(sys, bad).is_err(),
            "exact accepted omega {bad}"
        );
        assert!(
            NewmarkIntegrator::new(sys, bad, h).is_err(),
            "Newmark accepted omega {bad}"
        );
    }
}

#[test]
fn sdof_both_integrators_keep_the_contract() {
    // Paper parameters, the symmetric period-one orbit's neighbourhood (impacting from rest).
    conformance(&sdof(), 4.8);
}

#[test]
fn beam_both_integrators_keep_the_contract() {
    // The default beam at the paper's period-one frequency (Section 6.1).
    conformance(&beam(), 6.505);
}

#[test]
fn two_span_beam_both_integrators_keep_the_contract() {
    // Two sites: the contract holds face by face.
    let sys = two_span();
    assert_eq!(sys.sites.len(), 2);
    conformance(&sys, 6.505);
}
