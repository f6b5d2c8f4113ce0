//! The state-transition matrix of the multi-site exact integrator ([`MultiExact::track_stm`],
//! issue 14).
//!
//! - `one_site_stm_is_bit_identical`: with one two-sided site built by
//!   `Supported::from_system`, the accumulated STM after every step equals the one-site
//!   `ExactIntegrator`'s bit for bit (the same floating-point operations: the piece products and
//!   the dashpot saltation), on the default beam at omega 6.505, the beam with the contact
//!   dashpot and the s.d.o.f. with the dashpot; and so does the vector field.
//! - `stm_matches_central_differences`: random beams (4-8 elements, 1-4 sites, one-sided,
//!   preloaded, unequal and damped faces, phased loads, base excitation: the generator of
//!   `tests/supports_oracle.rs`) from the state reached after one period from rest, over one
//!   more period: the STM against central differences of the flow, column by column, skipping a
//!   column whose two perturbed runs do not have the reference's switch sequence (a grazing
//!   within the step). Tolerance: the central difference with step `h = 1e-6 max(1, |y_j|)` has
//!   a truncation error `h^2 |D^3 y| / 6` and a round-off error `~ eps |y| / h ~ 2e-10 |y|`; the
//!   flow over one period amplifies both by `|Phi|`, so the test asserts
//!   `|Phi_fd - Phi| <= 1e-5 max(1, |Phi|)` per column and prints the worst value measured.
//! - `no_jacobian_work_when_not_asked`: a run without tracking leaves the process-wide counter
//!   [`MULTI_STM_PRODUCTS_TOTAL`] and the integrator's own counter unchanged.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::Cell;
use std::sync::atomic::Ordering;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::multi::{MultiExact, MultiState, MultiStep, MULTI_STM_PRODUCTS_TOTAL};
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::supports::Supported;
use vibroimpact::model::{ModelConfig, ModelKind};

#[test]
fn one_site_stm_is_bit_identical() {
    let mut damped = ModelConfig::default();
    damped.contact.damping = true;
    let mut sdof = ModelConfig::default();
    sdof.model = ModelKind::Sdof;
    sdof.contact.damping = true;
    let cases = [
        (ModelConfig::default(), 6.505, 6u64),
        (damped, 6.505, 6),
        (sdof, 4.4, 20),
    ];
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (cfg, omega, periods) in cases {
        let sys = cfg.build().unwrap();
        let sup = Supported::from_system(&sys);
        let mut one = ExactIntegrator::new(&sys, omega).unwrap();
        let mut multi = MultiExact::new(&sup, omega).unwrap();
        let mut a = State::at_rest(&sys);
        let mut b = MultiState::at_rest(&sup);
        // A transient first, then the STM over `periods` periods.
        let t1 = Time::period_start(3);
        while one.step(&mut a, t1).unwrap() != Step::Reached {}
        while multi.step(&mut b, t1).unwrap() != MultiStep::Reached {}
        one.track_stm(true);
        multi.track_stm(true);
        let until = Time::period_start(3 + periods);
        let mut steps = 0;
        loop {
            let sa = one.step(&mut a, until).unwrap();
            let sb = multi.step(&mut b, until).unwrap();
            steps += 1;
            assert_eq!(a.y, b.y, "state at step {steps}");
            assert_eq!(
                one.stm().unwrap(),
                multi.stm().unwrap(),
                "STM at step {steps}"
            );
            let fa = one.vector_field(&a);
            let fb = multi.vector_field(&b).unwrap();
            assert_eq!(fa, fb, "vector field at step {steps}");
            match (sa, sb) {
                (Step::Reached, MultiStep::Reached) => break,
                (Step::Contact(_), MultiStep::Contact) => {}
                other => panic!("steps differ: {other:?}"),
            }
        }
        assert!(steps > 4, "{steps} steps: vacuous");
        println!("one-site STM bit-identical over {steps} steps (omega {omega})");
    }
}

#[path = "support/supports_draw.rs"]
mod supports_draw;
use supports_draw::{build, case};

/// The flow over `[start.time, until]`: the end state and the switch sequence (site, side, kind).
fn flow(
    m: &mut MultiExact,
    start: &MultiState,
    until: Time,
) -> (MultiState, Vec<(usize, u8, bool)>) {
    let mut st = start.clone();
    let mut seq = Vec::new();
    while m.step(&mut st, until).unwrap() == MultiStep::Contact {
        for e in m.events() {
            seq.push((
                e.site,
                e.side.offset() as u8,
                e.kind == vibroimpact::integrate::EventKind::Enter,
            ));
        }
    }
    (st, seq)
}

#[test]
fn stm_matches_central_differences() {
    let worst = Cell::new(0.0f64);
    let (checked, skipped, switches) = (Cell::new(0usize), Cell::new(0usize), Cell::new(0usize));
    let damped_switches = Cell::new(0usize);
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut runner = TestRunner::new(Config {
        cases: 16,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(14),
        max_shrink_iters: 0,
        ..Config::default()
    });
    runner
        .run(&case(), |c| {
            let sup = build(&c);
            let mut m = MultiExact::new(&sup, c.omega).unwrap();
            let (y0, _) = flow(&mut m, &MultiState::at_rest(&sup), Time::period_start(1));
            let until = Time::period_start(2);
            m.track_stm(true);
            let (y1, seq) = flow(&mut m, &y0, until);
            let phi = m.stm().unwrap().clone();
            m.track_stm(false);
            switches.set(switches.get() + seq.len());
            for &(site, side, _) in &seq {
                let f = if side == 0 {
                    sup.sites[site].pos
                } else {
                    sup.sites[site].neg
                };
                if f.is_some_and(|f| f.damping > 0.0) {
                    damped_switches.set(damped_switches.get() + 1);
                }
            }
            let n = sup.ndof();
            let scale = phi.amax().max(1.0);
            for j in 0..2 * n {
                let h = 1e-6 * y0.y[j].abs().max(1.0);
                let pert = |d: f64| {
                    let mut s = y0.clone();
                    s.y[j] += d;
                    s.faces = sup.faces_of(&s.y.as_slice()[..n]);
                    s
                };
                let (yp, sp) = flow(&mut m, &pert(h), until);
                let (ym, sm) = flow(&mut m, &pert(-h), until);
                if sp != seq || sm != seq || pert(h).faces != y0.faces || pert(-h).faces != y0.faces
                {
                    skipped.set(skipped.get() + 1);
                    continue;
                }
                let col = (&yp.y - &ym.y) / (2.0 * h);
                let err = (&col - phi.column(j)).amax() / scale;
                worst.set(worst.get().max(err));
                checked.set(checked.get() + 1);
                prop_assert!(err <= 1e-5, "column {j}: {err:e} (case {c:?})");
            }
            prop_assert!(y1.y.iter().all(|v| v.is_finite()));
            Ok(())
        })
        .unwrap();
    println!(
        "STM vs central differences: {} columns checked, {} skipped (switch sequence changed), \
         {} switches ({} on dashpot faces), worst |dPhi| / max(1, |Phi|) {:.2e}",
        checked.get(),
        skipped.get(),
        switches.get(),
        damped_switches.get(),
        worst.get()
    );
    assert!(checked.get() > 100, "vacuous");
    assert!(
        damped_switches.get() > 10,
        "no dashpot switches: the saltation is untested"
    );
}

#[test]
fn no_jacobian_work_when_not_asked() {
    let mut cfg = ModelConfig::default();
    cfg.contact.damping = true;
    let sys = cfg.build().unwrap();
    let sup = Supported::from_system(&sys);
    let mut m = MultiExact::new(&sup, 6.505).unwrap();
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let before = MULTI_STM_PRODUCTS_TOTAL.load(Ordering::Relaxed);
    let (_, seq) = flow(&mut m, &MultiState::at_rest(&sup), Time::period_start(5));
    assert!(seq.len() > 4);
    assert_eq!(m.stm_products, 0);
    assert!(m.stm().is_none());
    assert_eq!(MULTI_STM_PRODUCTS_TOTAL.load(Ordering::Relaxed), before);
    // The counter does count when asked (so the equality above is not vacuous).
    m.track_stm(true);
    let (_, _) = flow(&mut m, &MultiState::at_rest(&sup), Time::period_start(1));
    assert!(m.stm_products > 0);
    assert_eq!(
        MULTI_STM_PRODUCTS_TOTAL.load(Ordering::Relaxed),
        before + m.stm_products
    );
}

/// The tests of this binary that track an STM hold this lock, so the process-wide counter is
/// exact in `no_jacobian_work_when_not_asked`.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
