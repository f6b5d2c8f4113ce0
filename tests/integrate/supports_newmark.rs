//! Newmark ([`NewmarkIntegrator`], any number of sites) against the exact integrator
//! ([`ExactIntegrator`]) on a 3-site beam with a one-sided face, a preloaded
//! face and damped faces, phased loads and base excitation: the same switch sequence, and the
//! error of the state after the run falls as `dtau^2` (the average-acceleration scheme is second
//! order; with the step cut on every crossing the switch times carry no first-order error).
//! Also the per-step energy ledger within a state (`StepEnergy`, as `tests/integrate/newmark.rs`).

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::newmark::NewmarkIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::{ModelConfig, Side, System};
use vibroimpact::scene::apply_sets;

/// 6 elements; site 0 at node 3 one-sided (positive face only, gap 0.5), site 1 at node 6
/// with a preloaded positive face (gap -0.05) and a negative face at 1, site 2 at node 5 with
/// dashpots on both faces (gap 1.5); a second load at node 2 with phase 1 rad; base excitation.
fn model() -> System {
    let mut cfg = ModelConfig::default();
    apply_sets(
        &mut cfg,
        &[
            "beam.elements=6",
            "contact.node=3",
            "contact.gap1=0.5",
            "contact.gap2=none",
            "contacts.1.node=6",
            "contacts.1.gap_pos=-0.05",
            "contacts.1.gap_neg=1",
            "contacts.2.node=5",
            "contacts.2.gap_pos=1.5",
            "contacts.2.gap_neg=1.5",
            "contacts.2.dashpot_pos=3",
            "contacts.2.dashpot_neg=3",
            "loads.1.node=2",
            "loads.1.amplitude=2",
            "loads.1.phase=1",
            "base.amplitude=0.05",
        ],
    )
    .expect("valid keys");
    cfg.build().expect("builds")
}

const OMEGA: f64 = 6.5;
const PERIODS: u64 = 2;

/// Switches (site, side, tau) and the final state of the exact run.
fn exact(sup: &System) -> (Vec<(usize, Side, f64)>, Vec<f64>) {
    let mut m = ExactIntegrator::new(sup, OMEGA).unwrap();
    let mut st = State::at_rest(sup);
    let end = Time::period_start(PERIODS);
    let mut ev = Vec::new();
    while let Step::Contact(_) = m.step(&mut st, end).unwrap() {
        ev.extend(m.events().iter().map(|e| (e.site(), e.side(), e.tau)));
    }
    (ev, st.y.iter().copied().collect())
}

fn newmark(sup: &System, per_period: f64) -> (Vec<(usize, Side, f64)>, Vec<f64>, f64) {
    let tp = std::f64::consts::TAU / OMEGA;
    let mut m = NewmarkIntegrator::new(sup, OMEGA, tp / per_period).unwrap();
    m.record_energy(true);
    let mut st = State::at_rest(sup);
    let end = Time::period_start(PERIODS);
    let mut ev = Vec::new();
    let mut worst = 0.0f64;
    loop {
        let r = m.step(&mut st, end).unwrap();
        let e = m.last_energy().unwrap();
        worst = worst.max(e.residual().abs() / e.scale);
        ev.extend(m.events().iter().map(|e| (e.site(), e.side(), e.tau)));
        if r == Step::Reached {
            break;
        }
    }
    (ev, st.y.iter().copied().collect(), worst)
}

#[test]
fn newmark_of_several_sites_is_second_order_against_the_exact_integrator() {
    let sup = model();
    let (ev_x, y_x) = exact(&sup);
    assert!(ev_x.len() >= 10, "a run with switches: {}", ev_x.len());
    for s in 0..3 {
        assert!(ev_x.iter().any(|e| e.0 == s), "site {s} switches");
    }
    let ynorm = y_x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let mut errs = Vec::new();
    for per in [1024.0, 2048.0, 4096.0, 8192.0] {
        let (ev_n, y_n, worst) = newmark(&sup, per);
        // Same switch sequence; switch times to O(dtau^2) (below dtau at these steps).
        assert_eq!(
            ev_n.iter().map(|e| (e.0, e.1)).collect::<Vec<_>>(),
            ev_x.iter().map(|e| (e.0, e.1)).collect::<Vec<_>>(),
            "switch sequence at T/{per}"
        );
        let dt_worst = ev_n
            .iter()
            .zip(&ev_x)
            .map(|(a, b)| (a.2 - b.2).abs())
            .fold(0.0f64, f64::max);
        let err = y_n
            .iter()
            .zip(&y_x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max)
            / ynorm;
        // The discrete energy balance holds to round-off in every step, cut steps included:
        // measured 3e-16 of the step's scale (the magnitudes summed, `StepEnergy::scale`); 1e-12
        // is a round-off bound with room, far below any O(dtau) error of a wrong ledger.
        assert!(worst < 1e-12, "energy ledger residual {worst:e} at T/{per}");
        println!("T/{per}: state error {err:.3e}, worst switch-time error {dt_worst:.3e}, energy residual {worst:.1e}");
        errs.push(err);
    }
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        // Second order: the error quarters when the step halves. [3, 5.5] admits the
        // higher-order terms at the coarsest step (measured ratios in docs/supports.md).
        assert!((3.0..5.5).contains(&ratio), "ratio {ratio} of {errs:?}");
    }
}
