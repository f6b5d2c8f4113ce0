//! Work the exact integrator skips, proven by its counters (`SearchCounters`,
//! `ExactIntegrator::decomposed_states`), not by timings (issue 13, "skip what a task doesn't
//! need"):
//!
//! - no state-transition matrix unless a Jacobian is asked for: `PoincareMap::iterate` without
//!   a Jacobian multiplies no piece STM (`stm_products == 0`), with one it multiplies one per
//!   piece;
//! - no eigendecomposition of a contact state the run never enters: a new integrator has none,
//!   a run in free flight before the first impact has one (Free), a run through impacts on both
//!   stops has three;
//! - the split bound of the switch search takes fewer probes per piece than the global one on
//!   the period-one orbit and finds the same switches (times within 1e-12: both land on each
//!   root to round-off; the orbit is stable, so round-off does not grow).

use vibroimpact::integrate::exact::{ExactIntegrator, SwitchBound};
use vibroimpact::integrate::{run_until, State, Time};
use vibroimpact::model::ModelConfig;
use vibroimpact::poincare::{PoincareMap, SectionKind};

const OMEGA: f64 = 6.505;

#[test]
fn no_stm_without_jacobian() {
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut map = PoincareMap::new(&sys, OMEGA, SectionKind::Stroboscopic).unwrap();
    let mut st = State::at_rest(&sys);
    map.iterate(&mut st, 20, false, |_| {}).unwrap();
    let c = map.integrator().counters;
    assert!(c.pieces > 20, "pieces {}", c.pieces);
    assert_eq!(c.stm_products, 0, "STM products without a Jacobian");
    let before = c.pieces;
    map.iterate(&mut st, 1, true, |_| {}).unwrap();
    let c = map.integrator().counters;
    assert_eq!(
        c.stm_products,
        c.pieces - before,
        "one STM product per piece with a Jacobian"
    );
}

#[test]
fn states_are_decomposed_on_first_entry_only() {
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap();
    assert_eq!(integ.decomposed_states(), 0, "nothing decomposed at construction");
    let mut st = State::at_rest(&sys);
    // From rest the first impact comes after several tenths of a period; 0.01 T is free flight.
    let tp = std::f64::consts::TAU / OMEGA;
    let mut events = 0;
    run_until(&mut integ, &mut st, Time::ZERO.add(0.01 * tp, tp), |_, _| events += 1).unwrap();
    assert_eq!(events, 0);
    assert_eq!(integ.decomposed_states(), 1, "only the free state entered");
    let mut sites = [false; 2];
    run_until(&mut integ, &mut st, Time::period_start(50), |e, _| {
        sites[e.site as usize - 1] = true
    })
    .unwrap();
    assert_eq!(sites, [true, true], "the orbit impacts both stops");
    assert_eq!(integ.decomposed_states(), 3);
}

#[test]
fn split_bound_takes_fewer_probes_and_finds_the_same_switches() {
    let sys = ModelConfig::uncalibrated().build().unwrap();
    let run = |bound: SwitchBound| {
        let mut integ = ExactIntegrator::new(&sys, OMEGA).unwrap().with_bound(bound);
        let mut st = State::at_rest(&sys);
        let mut t = Vec::new();
        run_until(&mut integ, &mut st, Time::period_start(300), |e, _| t.push(e.tau)).unwrap();
        (t, integ.counters)
    };
    let (tg, cg) = run(SwitchBound::Global);
    let (ts, cs) = run(SwitchBound::Split);
    assert_eq!(tg.len(), ts.len(), "switch count");
    let err = tg.iter().zip(&ts).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let (pg, ps) = (
        cg.probes as f64 / cg.pieces as f64,
        cs.probes as f64 / cs.pieces as f64,
    );
    println!(
        "{} switches; probes per piece: global {pg:.2}, split {ps:.2}; max |dtau| {err:.2e}",
        tg.len()
    );
    assert!(err <= 1e-12, "switch times differ by {err:e}");
    assert!(ps < pg, "split {ps} not below global {pg}");
}
