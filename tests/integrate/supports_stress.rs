//! No missed switch on several supports, in the style of `tests/integrate/stress.rs`: random
//! rods of the generator of `tests/integrate/supports_oracle.rs` (4-8 elements, 1-4 sites,
//! one-sided, preloaded, unequal and damped faces, phased loads, base excitation; 24 cases, seed
//! 14), integrated from rest over 2 periods twice:
//! - plainly, recording the switch sequence;
//! - through a dense grid of `SAMPLES` = 4000 times per period (`step` to every grid time, so
//!   every piece is cut there and restarted), checking at every grid time that every face's
//!   gap function has the sign of the integrator's face state: a face engaged iff its dof is
//!   beyond its threshold, except within `1e-9 (1 + |x_d|)` of it (a switch within the last
//!   grid interval lands on the threshold to round-off).
//!
//! A missed crossing leaves the state on the wrong side at the next grid time unless it is a
//! pair (in and out) within one grid interval, `T / 4000`; such a pair would also have to be
//! missed by the plain run, whose pieces start elsewhere, for the two switch sequences (which
//! must be equal) to agree. The grid runs' switch times are compared with the plain ones to
//! `1e-9` (switch times of the restarted pieces differ by the round-off of the restarts, the
//! growth measured in `tests/integrate/supports_oracle.rs`: 1e-9 over the first 40 switches).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::cell::Cell;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::Side;

const SAMPLES: u64 = 4000;
const PERIODS: u64 = 2;

use crate::support::supports_draw;
use supports_draw::{build, case};

#[test]
fn no_missed_switch_on_a_dense_grid() {
    let (grid, switches, worst) = (Cell::new(0u64), Cell::new(0usize), Cell::new(0.0f64));
    let mut runner = TestRunner::new(Config {
        cases: 24,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(14),
        max_shrink_iters: 0,
        ..Config::default()
    });
    runner
        .run(&case(), |c| {
            let sup = build(&c);
            let n = sup.ndof();
            let mut m = ExactIntegrator::new(&sup, c.omega).unwrap();
            let until = Time::period_start(PERIODS);
            let mut st = State::at_rest(&sup);
            let mut plain = Vec::new();
            while let Step::Contact(_) = m.step(&mut st, until).unwrap() {
                for e in m.events() {
                    plain.push((e.site(), e.side(), e.kind, e.tau));
                }
            }
            let tp = m.period();
            let mut st = State::at_rest(&sup);
            let mut dense = Vec::new();
            for k in 1..=PERIODS * SAMPLES {
                let t = Time {
                    period: (k - 1) / SAMPLES,
                    phase: ((k - 1) % SAMPLES + 1) as f64 * tp / SAMPLES as f64,
                };
                let t = if t.phase >= tp {
                    Time::period_start(t.period + 1)
                } else {
                    t
                };
                while let Step::Contact(_) = m.step(&mut st, t).unwrap() {
                    for e in m.events() {
                        dense.push((e.site(), e.side(), e.kind, e.tau));
                    }
                }
                grid.set(grid.get() + 1);
                for (j, s) in sup.sites.iter().enumerate() {
                    let x = st.y[s.dof];
                    let tol = 1e-9 * (1.0 + x.abs());
                    for side in [Side::Pos, Side::Neg] {
                        let Some(f) = s.face(side) else { continue };
                        let beyond = match side {
                            Side::Pos => x - f.gap,
                            Side::Neg => -f.gap - x,
                        };
                        if beyond.abs() <= tol {
                            continue;
                        }
                        prop_assert_eq!(
                            beyond > 0.0,
                            st.faces.engaged(j, side),
                            "site {} face {:?} at tau {}: beyond {:e} (case {:?})",
                            j,
                            side,
                            t.tau(tp),
                            beyond,
                            c
                        );
                    }
                }
                let _ = n;
            }
            prop_assert_eq!(plain.len(), dense.len(), "switch counts differ");
            for (a, b) in plain.iter().zip(&dense) {
                prop_assert_eq!((a.0, a.1, a.2), (b.0, b.1, b.2));
                worst.set(worst.get().max((a.3 - b.3).abs()));
            }
            switches.set(switches.get() + plain.len());
            Ok(())
        })
        .unwrap();
    println!(
        "dense grid: {} grid times, {} switches, worst |dtau| plain vs grid {:.2e}",
        grid.get(),
        switches.get(),
        worst.get()
    );
    assert!(switches.get() > 100, "vacuous");
    assert!(worst.get() <= 1e-9, "{:e}", worst.get());
}
