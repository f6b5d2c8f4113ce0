//! The eigendecompositions of the contact states are computed once per model, not once
//! per forcing frequency (`integrate::tables`, the process-wide cache keyed by the bits of
//! `A_s`). One test in its own binary, so that no other test decomposes while it counts.

use vibroimpact::integrate::exact::{eigendecompositions_total, ExactIntegrator};
use vibroimpact::integrate::{run_until, State, Time};
use vibroimpact::model::ModelConfig;
use vibroimpact::scene::apply_set;

/// Integrate 30 periods from rest at `omega`; the switch times.
fn run(cfg: &ModelConfig, omega: f64) -> Vec<f64> {
    let sys = cfg.build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, omega).unwrap();
    let mut st = State::at_rest(&sys);
    let mut taus = Vec::new();
    run_until(&mut integ, &mut st, Time::period_start(30), |e, _| {
        taus.push(e.tau)
    })
    .unwrap();
    taus
}

#[test]
fn a_second_omega_reuses_the_decompositions() {
    let cfg = ModelConfig::default();
    let t0 = eigendecompositions_total();
    let a = run(&cfg, 6.3);
    assert!(a.len() > 20, "impacts on both stops at 6.3");
    let t1 = eigendecompositions_total();
    // Two matrices: free flight, and the engaged one (both stops add the same contact stiffness
    // at the same dof, so site 1 and site 2 share `A_s`; only their constant loads differ).
    assert_eq!(
        t1 - t0,
        2,
        "two distinct state matrices decomposed at the first omega"
    );
    // Other omegas, and the same omega again: nothing decomposed.
    let b = run(&cfg, 6.3);
    run(&cfg, 6.9);
    run(&cfg, 5.0);
    assert_eq!(eigendecompositions_total(), t1);
    assert_eq!(a, b, "a run on reused tables is bit for bit the first run");
    // A model with another contact stiffness has another engaged matrix: one new decomposition
    // (the free state's matrix is that of the first model).
    let mut stiff = cfg.clone();
    apply_set(&mut stiff, "contact.stiffness=200000").unwrap();
    run(&stiff, 6.3);
    assert_eq!(eigendecompositions_total() - t1, 1);
}
