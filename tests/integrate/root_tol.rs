//! `ExactIntegrator::with_root_tol`: the accepted range and the effect on the switch times.
//!
//! Out of `[16 eps, 1e-2]` (or NaN) the setting is rejected with `InvalidParameter { key:
//! "root_tol" }`. Inside it the switch times of the default beam over 20 periods from rest at
//! omega = 6.505 stay within 1e-11 of the default (16 eps) run for `root_tol` <= 1e-7: the Newton
//! landing step's error `M g^2 / (2 |g'|^3)` is quadratic in the tolerance, below round-off
//! there (docs/performance.md measures 2.6e-13 over 100 periods); at 1e-4 it is measurable
//! (2.3e-6 over 100 periods) but below 1e-4.

use vibroimpact::integrate::exact::{ExactIntegrator, ROOT_TOL_DEFAULT, ROOT_TOL_MAX};
use vibroimpact::integrate::{run_until, IntegrateError, State, Time};
use vibroimpact::model::ModelConfig;

fn times(rtol: f64) -> Vec<f64> {
    let sys = ModelConfig::default().build().unwrap();
    let mut integ = ExactIntegrator::new(&sys, 6.505)
        .unwrap()
        .with_root_tol(rtol)
        .unwrap();
    assert_eq!(integ.root_tol(), rtol);
    let mut st = State::at_rest(&sys);
    let mut out = Vec::new();
    run_until(&mut integ, &mut st, Time::period_start(20), |e, _| {
        out.push(e.tau)
    })
    .unwrap();
    out
}

#[test]
fn root_tol_out_of_range_is_rejected() {
    let sys = ModelConfig::default().build().unwrap();
    let integ = ExactIntegrator::new(&sys, 6.505).unwrap();
    assert_eq!(integ.root_tol(), ROOT_TOL_DEFAULT);
    for bad in [
        0.0,
        -1e-10,
        f64::NAN,
        f64::INFINITY,
        ROOT_TOL_DEFAULT / 2.0,
        ROOT_TOL_MAX * 2.0,
    ] {
        match integ.clone().with_root_tol(bad) {
            Err(IntegrateError::InvalidParameter { key, .. }) => assert_eq!(key, "root_tol"),
            other => panic!("root_tol {bad}: {other:?}"),
        }
    }
    assert!(integ.clone().with_root_tol(ROOT_TOL_MAX).is_ok());
}

#[test]
fn looser_root_tol_keeps_switch_times_close() {
    let reference = times(ROOT_TOL_DEFAULT);
    for (rtol, tol) in [(1e-13, 1e-11), (1e-10, 1e-11), (1e-7, 1e-11), (1e-4, 1e-4)] {
        let t = times(rtol);
        assert_eq!(t.len(), reference.len(), "root_tol {rtol}: switch count");
        let err = t
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!(
            "root_tol {rtol:e}: max |dtau| = {err:.2e} over {} switches",
            t.len()
        );
        assert!(err <= tol, "root_tol {rtol}: {err:e} > {tol:e}");
    }
}
