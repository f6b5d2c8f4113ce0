//! The exact integrator ([`ExactIntegrator`], any number of sites) against an independent
//! Dormand-Prince 5(4) oracle (`tests/support/multi_dopri.rs`) on random rods with 1-4 supports.
//!
//! # `random_supports_match_dormand_prince` (proptest, `VI_SUPPORTS_CASES` cases, default 24,
//! fixed seed `VI_SUPPORTS_SEED`, default 14)
//! Random FE beams with 4..=8 elements and 1..=4 sites at distinct nodes `1..=elements`. Each
//! face is absent with probability 1/5 (never both of a site: one-sided stops), its gap uniform
//! in [-0.3, 1.5] (negative = preloaded), its stiffness the default `k_c` times a log-uniform
//! factor in [0.1, 10] (the two faces differ), its dashpot 0 or uniform in [0, 0.05] (dashpot /
//! (m omega0)). Loads: the default force at a random node plus 0..=2 harmonic loads at random
//! nodes with amplitude in [0.3, 1] times it and a random phase; base excitation with
//! probability 1/2, amplitude uniform in [0.02, 0.3] X0. omega uniform in [3, 8]. From rest over
//! `PERIODS` = 2 forcing periods both must give
//! - the same switch sequence (site, face, engage/release) one to one;
//! - the first `STRICT_EVENTS` = 40 switches of a case at times within `TOL_TAU = 1e-9` (tau
//!   units) for a crossing speed `|v| >= 1`, `TOL_TAU / |v|` below (a crossing's time is
//!   conditioned by `1 / |v|`: the displacement error over the speed), velocities to `TOL_V`;
//!   later switches to `TOL_TAU_LATE = 1e-7` and 100 `TOL_V`;
//! - the same engaged faces at the end, and the final state to `TOL_Y = 1e-7` relative to its
//!   largest component (100 times that after more than 40 switches).
//!
//! # Where the tolerances come from
//! The oracle holds its local error below `1e-12` per step; its own event-time error, measured
//! per case against a second run at `1e-13` (`oracle self`), stays below 1e-12 and is asserted
//! below `TOL_TAU / 10`. The exact integrator agreed with itself (split vs a former global bound
//! of the root search) to 1e-14; against the oracle its difference grows with the switch count (first switch 2e-13,
//! 1e-11 after a few, 1e-9 after 70-100 on 8-element models with four sites): the round-off of
//! the eigendecompositions (`docs/supports.md`), restarted at every switch and amplified by
//! the transient. Measured, seed 14, 24 cases: 668 switches, worst over the first 40 of a case
//! 1.1e-10, over all 4.2e-10; seed 7, 40 cases: 1260 switches, 8.2e-10 and 1.25e-9. The
//! velocity tolerance is the time tolerance times the acceleration at a switch (up to ~1e3).
//! The run must see at least 20 switches over all cases, else the comparison is vacuous.

use crate::support::multi_dopri;

use multi_dopri::Oracle;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::cell::Cell;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::Side;

const TOL_TAU: f64 = 1e-9;
const TOL_V: f64 = 1e-6;
/// Switches of a case checked to `TOL_TAU`; later ones to `TOL_TAU_LATE` (module docs).
const STRICT_EVENTS: usize = 40;
const TOL_TAU_LATE: f64 = 1e-7;
const TOL_Y: f64 = 1e-7;
const PERIODS: u64 = 2;

use crate::support::supports_draw;
use supports_draw::{build, case};

use crate::support::multi_dopri::engaged_faces as engaged_list;

/// The proptest seed: fixed (`VI_SUPPORTS_SEED`, default 14) so a failure reproduces.
fn seed() -> u64 {
    std::env::var("VI_SUPPORTS_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(14)
}

fn cases() -> u32 {
    std::env::var("VI_SUPPORTS_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24)
}

#[test]
fn random_supports_match_dormand_prince() {
    let total = Cell::new(0usize);
    let (worst_t, worst_self) = (Cell::new(0.0f64), Cell::new(0.0f64));
    let worst_x = Cell::new(0.0f64);
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed()),
        max_shrink_iters: 0,
        ..Config::default()
    });
    let result = runner.run(&case(), |c| {
        let sup = build(&c);
        let mut ex = ExactIntegrator::new(&sup, c.omega).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut st = State::at_rest(&sup);
        let eng0 = engaged_list(&sup, &st);
        let y0: Vec<f64> = st.y.iter().copied().collect();
        let mut events = Vec::new();
        loop {
            match ex.step(&mut st, Time::period_start(PERIODS)) {
                Ok(Step::Reached) => break,
                Ok(Step::Contact(_)) => events.extend_from_slice(ex.events()),
                Ok(Step::Internal) => {}
                Err(e) => return Err(TestCaseError::fail(format!("exact: {e}"))),
            }
        }
        let tau_end = PERIODS as f64 * ex.period();
        let (rk, y_rk, eng_rk) = Oracle::new(&sup, c.omega, 1e-12).run(&y0, &eng0, tau_end);
        let (chk, _, _) = Oracle::new(&sup, c.omega, 1e-13).run(&y0, &eng0, tau_end);
        let seq = |v: &mut dyn Iterator<Item = (usize, Side, vibroimpact::integrate::EventKind)>| {
            v.collect::<Vec<_>>()
        };
        let se = seq(&mut events.iter().map(|e| (e.site(), e.side(), e.kind)));
        let sr = seq(&mut rk.iter().map(|e| (e.site, e.side, e.kind)));
        let sc = seq(&mut chk.iter().map(|e| (e.site, e.side, e.kind)));
        prop_assert_eq!(&sr, &sc, "oracle sequence depends on its tolerance");
        if se != sr {
            let k = se.iter().zip(&sr).take_while(|(a, b)| a == b).count();
            let lo = k.saturating_sub(1);
            return Err(TestCaseError::fail(format!(
                "switch sequences differ at {k}: exact {:?}\noracle {:?}",
                &events[lo..events.len().min(k + 3)],
                &rk[lo..rk.len().min(k + 3)]
            )));
        }
        for (i, ((e, r), q)) in events.iter().zip(&rk).zip(&chk).enumerate() {
            let dt = (e.tau - r.tau).abs();
            worst_t.set(worst_t.get().max(dt));
            worst_self.set(worst_self.get().max((r.tau - q.tau).abs()));
            prop_assert!((r.tau - q.tau).abs() < TOL_TAU / 10.0, "oracle self error at {}", i);
            // A crossing at speed |v| < 1 has its time conditioned by 1 / |v| (module docs).
            let cond = 1.0 / r.v.abs().min(1.0);
            if i < STRICT_EVENTS {
                worst_x.set(worst_x.get().max(dt / cond));
            }
            let tol = if i < STRICT_EVENTS { TOL_TAU } else { TOL_TAU_LATE };
            prop_assert!(dt < tol * cond, "event {} of {}: dtau {:e}, oracle self {:e}, max oracle self before {:e}; exact {:?} oracle {:?}", i, events.len(), dt, (r.tau - q.tau).abs(), rk[..i].iter().zip(&chk[..i]).map(|(a, b)| (a.tau - b.tau).abs()).fold(0.0f64, f64::max), e, r);
            let tol_v = if i < STRICT_EVENTS { TOL_V } else { 100.0 * TOL_V };
            prop_assert!((e.v - r.v).abs() < tol_v * (1.0 + r.v.abs()), "event {} velocity {} vs {}", i, e.v, r.v);
        }
        prop_assert_eq!(engaged_list(&sup, &st), eng_rk, "final engaged faces differ");
        let ymax = y_rk.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol_y = if events.len() <= STRICT_EVENTS { TOL_Y } else { 100.0 * TOL_Y };
        for (i, yr) in y_rk.iter().enumerate() {
            prop_assert!((st.y[i] - yr).abs() <= tol_y * ymax, "final state component {}", i);
        }
        total.set(total.get() + events.len());
        Ok(())
    });
    println!(
        "switches {}, worst |dtau| min(1, |v|) over the first {STRICT_EVENTS} switches of a case {:.2e}, worst |dtau| over all {:.2e}, oracle self {:.2e}",
        total.get(),
        worst_x.get(),
        worst_t.get(),
        worst_self.get()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(
        total.get() >= 20,
        "only {} switches over all cases: vacuous",
        total.get()
    );
}
