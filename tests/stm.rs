//! The state-transition matrix of the exact integrator on any number of sites
//! ([`ExactIntegrator::track_stm`]).
//!
//! - `site_list_stm_is_bit_identical`: the paper's rod stated as a site list (site 0's node,
//!   gaps, per-face stiffness and dashpots given as `contacts.0.*` keys, the values of the
//!   `contact` shorthand) has, after every step, the accumulated STM, the state, the events and
//!   the vector field of the shorthand model bit for bit (the same floating-point operations:
//!   the piece products and the dashpot saltation), on the default beam at omega 6.505, the beam
//!   with the contact dashpot and the s.d.o.f. with the dashpot.
//! - `stm_matches_central_differences`: random beams (4-8 elements, 1-4 sites, one-sided,
//!   preloaded, unequal and damped faces, phased loads, base excitation: the generator of
//!   `tests/integrate/supports_oracle.rs`) from the state reached after one period from rest, over
//!   one more period: the STM against central differences of the flow, column by column, skipping a
//!   column whose two perturbed runs do not have the reference's switch sequence (a grazing within
//!   the step). Tolerance: the central difference with step `h = 1e-6 max(1, |y_j|)` has a
//!   truncation error `h^2 |D^3 y| / 6` and a round-off error `~ eps |y| / h ~ 2e-10 |y|`; the flow
//!   over one period amplifies both by `|Phi|`, so the test asserts
//!   `|Phi_fd - Phi| <= 1e-5 max(1, |Phi|)` per column and prints the worst value measured.
//! - `no_jacobian_work_when_not_asked`: a run without tracking leaves the process-wide counter
//!   [`STM_PRODUCTS_TOTAL`] and the integrator's own counter unchanged. So this file is a test
//!   binary of its own: no test outside it tracks an STM in this process.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::Cell;
use std::sync::atomic::Ordering;
use vibroimpact::integrate::exact::{ExactIntegrator, STM_PRODUCTS_TOTAL};
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::{ModelConfig, ModelKind};

#[path = "support/models.rs"]
mod models;
use models::site_list;

#[test]
fn site_list_stm_is_bit_identical() {
    let mut damped = ModelConfig::default();
    damped.contact.damping = true;
    let mut sdof = ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    };
    sdof.contact.damping = true;
    let cases = [
        (ModelConfig::default(), 6.505, 6u64),
        (damped, 6.505, 6),
        (sdof, 4.4, 20),
    ];
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (cfg, omega, periods) in cases {
        let sys = cfg.build().unwrap();
        let listed = site_list(&cfg).build().unwrap();
        let mut one = ExactIntegrator::new(&sys, omega).unwrap();
        let mut two = ExactIntegrator::new(&listed, omega).unwrap();
        let mut a = State::at_rest(&sys);
        let mut b = State::at_rest(&listed);
        // A transient first, then the STM over `periods` periods.
        let t1 = Time::period_start(3);
        while one.step(&mut a, t1).unwrap() != Step::Reached {}
        while two.step(&mut b, t1).unwrap() != Step::Reached {}
        one.track_stm(true);
        two.track_stm(true);
        let until = Time::period_start(3 + periods);
        let bits = |m: &[f64]| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let (mut steps, mut switches) = (0, 0);
        loop {
            let sa = one.step(&mut a, until).unwrap();
            let sb = two.step(&mut b, until).unwrap();
            steps += 1;
            assert_eq!(
                bits(a.y.as_slice()),
                bits(b.y.as_slice()),
                "state at step {steps}"
            );
            assert_eq!(a.faces, b.faces, "faces at step {steps}");
            assert_eq!(
                bits(one.stm().unwrap().as_slice()),
                bits(two.stm().unwrap().as_slice()),
                "STM at step {steps}"
            );
            let fa = one.vector_field(&a).unwrap();
            let fb = two.vector_field(&b).unwrap();
            assert_eq!(
                bits(fa.as_slice()),
                bits(fb.as_slice()),
                "vector field at step {steps}"
            );
            match (sa, sb) {
                (Step::Reached, Step::Reached) => break,
                (Step::Contact(ea), Step::Contact(eb)) => {
                    assert_eq!(
                        (ea.tau.to_bits(), ea.v.to_bits(), ea.face, ea.kind),
                        (eb.tau.to_bits(), eb.v.to_bits(), eb.face, eb.kind),
                        "event at step {steps}"
                    );
                    switches += 1;
                }
                other => panic!("steps differ: {other:?}"),
            }
        }
        assert!(steps > 4, "{steps} steps: vacuous");
        assert!(switches > 2, "{switches} switches: vacuous");
        println!("site-list STM bit-identical over {steps} steps (omega {omega})");
    }
}

#[path = "support/supports_draw.rs"]
mod supports_draw;
use supports_draw::{build, case};

/// The flow over `[start.time, until]`: the end state and the switch sequence (site, side, kind).
fn flow(m: &mut ExactIntegrator, start: &State, until: Time) -> (State, Vec<(usize, u8, bool)>) {
    let mut st = start.clone();
    let mut seq = Vec::new();
    while let Step::Contact(_) = m.step(&mut st, until).unwrap() {
        for e in m.events() {
            seq.push((
                e.site(),
                e.side().offset() as u8,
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
            let mut m = ExactIntegrator::new(&sup, c.omega).unwrap();
            let (y0, _) = flow(&mut m, &State::at_rest(&sup), Time::period_start(1));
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
    let sup = cfg.build().unwrap();
    let mut m = ExactIntegrator::new(&sup, 6.505).unwrap();
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let before = STM_PRODUCTS_TOTAL.load(Ordering::Relaxed);
    let (_, seq) = flow(&mut m, &State::at_rest(&sup), Time::period_start(5));
    assert!(seq.len() > 4);
    assert_eq!(m.counters.stm_products, 0);
    assert!(m.stm().is_none());
    assert_eq!(STM_PRODUCTS_TOTAL.load(Ordering::Relaxed), before);
    // The counter does count when asked (so the equality above is not vacuous).
    m.track_stm(true);
    let (_, _) = flow(&mut m, &State::at_rest(&sup), Time::period_start(1));
    assert!(m.counters.stm_products > 0);
    assert_eq!(
        STM_PRODUCTS_TOTAL.load(Ordering::Relaxed),
        before + m.counters.stm_products
    );
}

/// The tests of this binary that track an STM hold this lock, so the process-wide counter is
/// exact in `no_jacobian_work_when_not_asked`.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
