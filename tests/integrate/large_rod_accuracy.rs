//! The exact integrator on a large model, against two independent references: the 80-element
//! rod's fundamental eigenvalue against the symmetric eigenproblem of `(K, M)`
//! (`model::modes::eigenfrequencies`), and its motion with 8 sites against Newmark's scheme,
//! whose error must fall as `dtau^2` down to the finest step (it plateaus at the exact
//! integrator's own error otherwise).
//!
//! Both failed before the eigendecomposition balanced every row (`integrate::tables`,
//! `eigenvectors`): the fundamental eigenvalue was 6.6e-3 off and one period of the free rod
//! from rest 9e-3 off at the tip (the velocity-block scaling alone left `A_s` too far from
//! normal for faer's eigensolver on 324 rows).

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::newmark::NewmarkIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::modes::eigenfrequencies;
use vibroimpact::model::{FaceSet, ModelConfig, Side, System};
use vibroimpact::scene::apply_sets;

/// The paper's beam on 80 elements with two-sided sites (gaps 1) at nodes 10, 20, ..., 80
/// (`sites = 8`), or its one site at the tip with gaps of 1000 (no contact, `sites = 0`).
fn rod(sites: usize) -> System {
    let mut sets = vec!["beam.elements=80".to_string(), "contact.node=80".into()];
    if sites == 0 {
        sets.extend(["contact.gap1=1000".into(), "contact.gap2=1000".into()]);
    }
    for k in 1..sites {
        sets.push(format!("contacts.{k}.node={}", 10 * k));
    }
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &sets).expect("valid keys");
    cfg.build().expect("builds")
}

/// The conditioning of the model's eigenvectors, `eps (w_max / w_1)^2` (3.5e-6 here): the
/// error level of the exact integrator (docs/validation.md).
fn kappa(sys: &System) -> f64 {
    let w = eigenfrequencies(&sys.mass, &sys.stiffness).unwrap();
    f64::EPSILON * (w[w.len() - 1] / w[0]).powi(2)
}

#[test]
fn the_80_element_rods_fundamental_eigenvalue_is_the_symmetric_problems() {
    let sys = rod(0);
    let w1 = eigenfrequencies(&sys.mass, &sys.stiffness).unwrap()[0];
    let mut integ = ExactIntegrator::new(&sys, 6.5).unwrap();
    let table = integ.table(FaceSet::FREE).unwrap();
    let slowest = table
        .lambda
        .iter()
        .min_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap();
    // Rayleigh damping without contact is classical: the pair is -zeta w +- i w sqrt(1 - zeta^2),
    // |lambda| = w exactly. Measured 3.8e-7 (6.6e-3 before every row was balanced); asserted
    // below 10 kappa = 3.5e-5, the integrator's error level on this model.
    let err = (slowest.norm() - w1).abs() / w1;
    let k = kappa(&sys);
    println!(
        "|lambda_1| {} against w_1 {w1}: {err:.2e} (kappa {k:.1e})",
        slowest.norm()
    );
    assert!(err < 10.0 * k, "fundamental eigenvalue {err:e} off");
}

const OMEGA: f64 = 6.5;
const PERIODS: u64 = 2;

/// The switches (site, side) in order and the final state after [`PERIODS`] from rest.
fn run(integ: &mut impl Integrator, sys: &System) -> (Vec<(usize, Side)>, Vec<f64>) {
    let mut st = State::at_rest(sys);
    let end = Time::period_start(PERIODS);
    let mut ev = Vec::new();
    while let Step::Contact(_) | Step::Internal = integ.step(&mut st, end).unwrap() {
        ev.extend(integ.events().iter().map(|e| (e.site(), e.side())));
    }
    (ev, st.y.iter().copied().collect())
}

#[test]
fn newmark_is_second_order_against_the_exact_integrator_on_the_80_element_8_site_rod() {
    let sys = rod(8);
    let (ev_x, y_x) = run(&mut ExactIntegrator::new(&sys, OMEGA).unwrap(), &sys);
    let sites: std::collections::BTreeSet<usize> = ev_x.iter().map(|e| e.0).collect();
    assert!(
        ev_x.len() >= 10 && sites.len() >= 3,
        "a run with switches: {ev_x:?}"
    );
    let top = y_x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let tp = std::f64::consts::TAU / OMEGA;
    let mut errs = Vec::new();
    for per in [2048.0, 4096.0, 8192.0] {
        let mut nm = NewmarkIntegrator::new(&sys, OMEGA, tp / per).unwrap();
        let (ev_n, y_n) = run(&mut nm, &sys);
        assert_eq!(ev_n, ev_x, "switch sequence at T/{per}");
        let err = y_n
            .iter()
            .zip(&y_x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max)
            / top;
        println!("T/{per}: state error {err:.3e}");
        errs.push(err);
    }
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        // Second order: the error quarters when the step halves ([3, 5.5] as the 6-element
        // test, tests/integrate/supports_newmark.rs). Before every row was balanced the
        // error stopped near 1e-3, the exact integrator's own, and the ratios near 1.
        assert!((3.0..5.5).contains(&ratio), "ratio {ratio} of {errs:?}");
    }
}
