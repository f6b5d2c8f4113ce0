//! The two-span beam (issue 14): the Table 1 beam with 8 elements, supported with clearance at
//! node 4 (mid-length) and node 8 (the free end), symmetric gaps 1, default stiffness and force.
//! Its faces are mirror symmetric, so `z(tau) = -y(tau + T/2)` is a solution whenever `y` is:
//! the run started from `-y(T/2)` must switch on the opposite faces, in the same order, at the
//! times of `y` minus `T/2`, and end at minus `y`'s state. Tolerance: both runs are exact to
//! round-off but their switch times are computed from different phases (`tau` vs
//! `tau + T/2`), which the transient amplifies like any round-off (1e-9 after the 40 first
//! switches of the oracle test, `tests/supports_oracle.rs`); the horizon is 2 periods.
//! An unsymmetric model (one gap changed) is reported as not symmetric.

use vibroimpact::integrate::multi::{FaceEvent, MultiExact, MultiState, MultiStep};
use vibroimpact::integrate::Time;
use vibroimpact::model::supports::Side;
use vibroimpact::model::supports_config::SupportsConfig;
use vibroimpact::model::ModelConfig;

fn run(m: &mut MultiExact, st: &mut MultiState, until: Time) -> Vec<FaceEvent> {
    let mut ev = Vec::new();
    while m.step(st, until).unwrap() == MultiStep::Contact {
        ev.extend_from_slice(m.events());
    }
    ev
}

#[test]
fn two_span_beam_mirror_orbit_is_a_solution() {
    let mut cfg = ModelConfig::default();
    cfg.beam.elements = 8;
    cfg.contact.node = 4;
    let mut s = SupportsConfig::default();
    s.set("contacts.1.node", "8").unwrap();
    let sup = s.build(&cfg).unwrap();
    assert!(sup.is_mirror_symmetric());
    let omega = 6.5;
    let mut m = MultiExact::new(&sup, omega).unwrap();
    let t = m.period();
    let half = Time {
        period: 0,
        phase: t / 2.0,
    };
    let mut y = MultiState::at_rest(&sup);
    run(&mut m, &mut y, half);
    let mut z = MultiState::new(
        &sup,
        Time::ZERO,
        &(-&y.y).as_slice()[..sup.ndof()],
        &(-&y.y).as_slice()[sup.ndof()..],
    );
    let ey = run(
        &mut m,
        &mut y,
        Time {
            period: 2,
            phase: t / 2.0,
        },
    );
    let ez = run(&mut m, &mut z, Time::period_start(2));
    assert!(ey.len() >= 4, "{} switches: vacuous", ey.len());
    assert_eq!(ey.len(), ez.len(), "switch counts differ");
    let mut worst = 0.0f64;
    for (a, b) in ey.iter().zip(&ez) {
        let flip = if a.side == Side::Pos {
            Side::Neg
        } else {
            Side::Pos
        };
        assert_eq!((a.site, flip, a.kind), (b.site, b.side, b.kind));
        worst = worst.max((a.tau - t / 2.0 - b.tau).abs());
    }
    let dy = (&y.y + &z.y).amax() / y.y.amax();
    println!(
        "two-span mirror: {} switches, worst |dtau| {worst:.2e}, final |y + z| / |y| {dy:.2e}",
        ey.len()
    );
    assert!(worst < 1e-9, "{worst:e}");
    assert!(dy < 1e-8, "{dy:e}");
    // One gap changed: no longer symmetric, and said so.
    s.set("contacts.1.gap_neg", "1.2").unwrap();
    assert!(!s.build(&cfg).unwrap().is_mirror_symmetric());
}
