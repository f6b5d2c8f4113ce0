//! The exact-vs-Runge-Kutta comparison loop, once, for `tests/integrate/beam_vs_rk.rs` and
//! `tests/integrate/contact_damping.rs` (it was written in both): the exact run from rest, and the
//! one-to-one match of its switches with the oracle's at two tolerances.
//!
//! Declare beside `dopri` in the same `support` module (it names `super::dopri`).
#![allow(dead_code)]

use super::dopri::RkEvent;
use vibroimpact::integrate::{exact::ExactIntegrator, run_until, Event, State, Time};
use vibroimpact::model::System;

/// The exact integration from rest over `periods` forcing periods: every switch and the final
/// state.
pub fn exact_run(sys: &System, omega: f64, periods: u64) -> (Vec<Event>, State) {
    let mut exact = ExactIntegrator::new(sys, omega).expect("exact integrator");
    let mut state = State::at_rest(sys);
    let mut ev = Vec::new();
    run_until(
        &mut exact,
        &mut state,
        Time::period_start(periods),
        |e, _| ev.push(*e),
    )
    .expect("exact integration");
    (ev, state)
}

/// Largest differences of a matched event sequence, with the index where each occurs.
#[derive(Debug, Clone, Copy, Default)]
pub struct EventDiff {
    /// Max |tau_exact - tau_oracle| over the events.
    pub dtau: f64,
    /// Index of the event with that time difference.
    pub dtau_at: usize,
    /// Max |v_exact - v_oracle| over the events.
    pub dv: f64,
    /// Index of the event with that velocity difference.
    pub dv_at: usize,
    /// Max |tau_oracle - tau_check|: the oracle's own time error (its two tolerances).
    pub rk_self: f64,
}

/// Match `exact` one-to-one with the oracle run `rk` and its check run `check` (the same oracle
/// at another tolerance): same count and the same (site, kind) at every index, else a panic
/// naming `label` and the first difference. Returns the largest time and velocity differences
/// of `exact` against `rk`.
pub fn match_events(label: &str, exact: &[Event], rk: &[RkEvent], check: &[RkEvent]) -> EventDiff {
    let sk = |v: &mut dyn Iterator<Item = (u8, vibroimpact::integrate::EventKind)>| {
        v.collect::<Vec<_>>()
    };
    assert!(
        !exact.is_empty(),
        "{label}: no contact at all, the comparison is vacuous"
    );
    assert_eq!(
        exact.len(),
        rk.len(),
        "{label}: event counts differ (exact {}, RK {});\nexact {:?}\nRK    {:?}",
        exact.len(),
        rk.len(),
        sk(&mut exact.iter().map(|e| (e.paper_site(), e.kind))),
        sk(&mut rk.iter().map(|e| (e.site, e.kind))),
    );
    assert_eq!(
        rk.len(),
        check.len(),
        "{label}: RK event count depends on the RK tolerance"
    );
    let mut d = EventDiff::default();
    for (i, ((e, r), q)) in exact.iter().zip(rk).zip(check).enumerate() {
        assert_eq!(
            (e.paper_site(), e.kind),
            (r.site, r.kind),
            "{label}: event {i} differs: exact {e:?}, RK {r:?}"
        );
        assert_eq!(
            (q.site, q.kind),
            (r.site, r.kind),
            "{label}: RK event {i} depends on the RK tolerance"
        );
        let (dtau, dv) = ((e.tau - r.tau).abs(), (e.v - r.v).abs());
        if dtau > d.dtau {
            (d.dtau, d.dtau_at) = (dtau, i);
        }
        if dv > d.dv {
            (d.dv, d.dv_at) = (dv, i);
        }
        d.rk_self = d.rk_self.max((q.tau - r.tau).abs());
    }
    d
}
