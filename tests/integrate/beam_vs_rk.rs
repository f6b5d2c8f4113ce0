//! Independent oracle for the exact integrator (`src/integrate/exact.rs`) on the default FE beam.
//!
//! # What is compared
//! The default 4-element beam (10 dof, `ModelConfig::default().build()`) is integrated from rest
//! over `PERIODS` = 24 forcing periods, once by [`ExactIntegrator`] and once by an adaptive
//! Dormand-Prince 5(4) Runge-Kutta integrator written in this file. The RK integrator builds its
//! own first-order system `y' = A_s y + g_s + b cos(omega tau)` of each contact state `s`
//! directly from the fields of [`System`] (`mass`, `damping`, `stiffness`, `force`, `sites[0]` with its faces);
//! nothing of the exact integrator (eigendecomposition, particular solution, root search) and
//! none of `System`'s helpers (`first_order_matrix`, `stiffness_in`, `contact_load`) is used.
//! Step control is the standard one (RMS norm of the embedded error estimate against
//! `tol (1 + max(|y_n|, |y_n+1|))` per component, `tol = 1e-12`, factor `0.9 err^-1/5` in
//! `[0.2, 5]`). Contact switches: when an accepted step ends across a threshold, the oracle
//! re-steps from the start of that step with one RK step of length `theta h` and solves
//! `x_c(theta h) = threshold` by the Illinois variant of regula falsi (to `theta h` within 1e-14
//! or `|x_c - threshold|` at round-off), then switches the state and continues. A cubic Hermite
//! interpolant of `x_c` over every accepted step (from `x_c`, `v_c` at both ends), confirmed by a
//! re-step, catches a contact entered and left within one step.
//!
//! # What is asserted
//! - `exact_beam_matches_dormand_prince` (omega = 6.3 and 6.505): the event sequences match
//!   one-to-one in (site, kind); every event time agrees to `TOL_TAU = 1e-9` (absolute, tau
//!   units); every contact-node event velocity to `TOL_V = 1e-6`; the state at the end of the
//!   horizon to `TOL_Y = 1e-8` relative to its largest component; and the oracle's own error,
//!   estimated as RK(1e-12) vs RK(1e-13), stays below `TOL_TAU / 10`.
//! - `rk_oracle_first_impact_matches_high_precision_reference`: the first impact time of the
//!   oracle against a 40-digit reference (matrix exponential in mpmath on the same f64
//!   matrices, `validation/crosscheck/first_impact_reference.py`), to 1e-12 in the
//!   displacement-equivalent `|dtau| |v_c|`.
//! - `sensitive_transients_keep_the_event_sequence` (omega = 5.61, 7.3, 7.8): sequences match
//!   one-to-one, times only to `TOL_TAU_SENSITIVE = 1e-6` (see below).
//!
//! # Where the tolerance comes from
//! The RK local error per step is held below ~1e-12 (relative and absolute). Over the horizon
//! (~20 tau units, ~1e5 accepted steps) the local errors accumulate, partly cancelling and
//! partly damped, to a global error that shows up as event-time differences between RK(1e-12)
//! and RK(1e-13) of 1e-12 to 1.3e-11 at omega = 6.3 and 6.505 (printed as `RK self`); an
//! event-time error is the displacement error divided by the contact-node velocity at the switch
//! (|v_c| ~ 1-30 here), plus the 1e-14 root tolerance. The oracle is thus good to ~1e-11 and
//! 1e-9 is the requested bound. The measured exact-vs-RK differences are set by the *exact* integrator's
//! first-impact error (one piece from rest, where the RK oracle agrees with the 40-digit
//! reference to 1e-13) times the amplification of the transient from rest. Before the exact
//! integrator balanced its first-order matrix (`src/integrate/exact.rs`, `StateTable::new`) that
//! first-impact error was 2e-12 to 8e-12 (eigenvector condition ~9e4 of the unbalanced
//! `A_s`, `||A_s||_F ~ 1.3e6`) and the differences 2e-10 to 1e-9 (7.3 had no margin); balanced,
//! it is 1e-12 to 3e-12 on the calibrated default (the first impacts are slow, |v_c| 0.7-4.7,
//! with the force 0.11 m from the support) and the differences 7.5e-11 (6.3), 1.2e-11 (6.505).
//! At 5.61, 7.3 and 7.8 the transients from rest are chaotic or start with a near-grazing
//! impact (|v_c| = 0.72 at 7.8) and amplify: there RK(1e-12) vs RK(1e-13) alone differ by up
//! to 1.5e-9 (7.8), so 1e-9 cannot hold for any double-precision integrator; they are checked
//! for the event sequence and to 1e-6 only (measured 4e-11, 3e-10, 3e-8). The velocity tolerance is the time tolerance times the contact-node
//! acceleration at a switch (|a_c| up to ~1e3), the final-state tolerance the time tolerance times
//! `|y'| / |y| ~ 10`.
//!
//! Print the table with `cargo test --release --test integrate beam_vs_rk:: -- --nocapture`.

use vibroimpact::integrate::EventKind;
use vibroimpact::model::{ModelConfig, System};

/// Forcing periods integrated (at least 20).
const PERIODS: u64 = 24;
/// RK local tolerance (relative and absolute) of the oracle.
const RK_TOL: f64 = 1e-12;
/// The tighter tolerance of the second RK run that estimates the oracle's own error.
const RK_TOL_CHECK: f64 = 1e-13;
/// Event-time tolerance (tau units).
const TOL_TAU: f64 = 1e-9;
/// Event-time tolerance on the sensitive transients (omega = 5.61, 7.3).
const TOL_TAU_SENSITIVE: f64 = 1e-6;
/// Contact-node velocity tolerance at the events (units of X0 omega0).
const TOL_V: f64 = 1e-6;
/// Final-state tolerance, relative to the largest component of the final state.
const TOL_Y: f64 = 1e-8;

use crate::support::dopri;
use crate::support::oracle;
use dopri::{Rhs, Rk};
use oracle::{exact_run, match_events};

/// One exact-vs-RK comparison at one omega.
struct Comparison {
    omega: f64,
    events: usize,
    impacts: usize,
    max_dtau: f64,
    max_dv: f64,
    max_dy_rel: f64,
    /// Max event-time difference RK(RK_TOL) vs RK(RK_TOL_CHECK): the oracle's own error.
    rk_self: f64,
    rk_steps: usize,
    rk_rejected: usize,
}

/// Integrate both ways; assert the one-to-one (site, kind) match and the given tolerances.
fn compare(sys: &System, omega: f64, tol_tau: f64, tol_v: f64, tol_y: f64) -> Comparison {
    let tau_end = PERIODS as f64 * std::f64::consts::TAU / omega;
    let (ex_events, state) = exact_run(sys, omega, PERIODS);
    let mut rk = Rk::new(Rhs::new(sys, omega), RK_TOL);
    let (rk_events, y_rk) = rk.run(tau_end);
    let (rk_fine, _) = Rk::new(Rhs::new(sys, omega), RK_TOL_CHECK).run(tau_end);

    let label = format!("omega = {omega}");
    let d = match_events(&label, &ex_events, &rk_events, &rk_fine);
    let (e, r) = (&ex_events[d.dtau_at], &rk_events[d.dtau_at]);
    assert!(
        d.dtau <= tol_tau,
        "{label}: event {} time differs by {:e} > {tol_tau:e}: exact {e:?}, RK {r:?}",
        d.dtau_at,
        d.dtau
    );
    let (e, r) = (&ex_events[d.dv_at], &rk_events[d.dv_at]);
    assert!(
        d.dv <= tol_v,
        "{label}: event {} velocity differs by {:e} > {tol_v:e}: exact {e:?}, RK {r:?}",
        d.dv_at,
        d.dv
    );
    let (max_dtau, max_dv, rk_self) = (d.dtau, d.dv, d.rk_self);
    let ymax = state.y.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    let dy = state
        .y
        .iter()
        .zip(&y_rk)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let max_dy_rel = dy / ymax;
    assert!(
        max_dy_rel <= tol_y,
        "omega = {omega}: final states differ by {max_dy_rel:e} (relative) > {tol_y:e}"
    );
    Comparison {
        omega,
        events: ex_events.len(),
        impacts: ex_events
            .iter()
            .filter(|e| e.kind == EventKind::Enter)
            .count(),
        max_dtau,
        max_dv,
        max_dy_rel,
        rk_self,
        rk_steps: rk.accepted,
        rk_rejected: rk.rejected,
    }
}

fn print_table(title: &str, rows: &[Comparison]) {
    println!("{title}");
    println!(
        "{:>7} {:>7} {:>8} {:>11} {:>11} {:>11} {:>11} {:>9} {:>8}",
        "omega",
        "events",
        "impacts",
        "max|dtau|",
        "max|dv|",
        "final dy/y",
        "RK self",
        "RK steps",
        "rejected"
    );
    for r in rows {
        println!(
            "{:>7.3} {:>7} {:>8} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>9} {:>8}",
            r.omega,
            r.events,
            r.impacts,
            r.max_dtau,
            r.max_dv,
            r.max_dy_rel,
            r.rk_self,
            r.rk_steps,
            r.rk_rejected
        );
    }
}

#[test]
fn exact_beam_matches_dormand_prince() {
    let sys = ModelConfig::default().build().expect("default beam");
    let rows: Vec<Comparison> = [6.3, 6.505]
        .iter()
        .map(|&w| compare(&sys, w, TOL_TAU, TOL_V, TOL_Y))
        .collect();
    print_table(
        &format!(
            "exact beam integrator vs DP5(4) (tol {RK_TOL:e}; `RK self` = RK({RK_TOL:e}) vs RK({RK_TOL_CHECK:e})), \
             {PERIODS} periods from rest, asserted |dtau| <= {TOL_TAU:e}"
        ),
        &rows,
    );
    for r in &rows {
        assert!(
            r.rk_self <= TOL_TAU / 10.0,
            "omega = {}: the oracle's own error {:e} is not small",
            r.omega,
            r.rk_self
        );
    }
}

#[test]
fn sensitive_transients_keep_the_event_sequence() {
    // At 5.61 the transient from rest amplifies the exact integrator's ~8e-13 error at the first
    // impact by ~5e4 over 24 periods: the event sequence is robust, the event times agree only
    // to ~2e-8 (module docs).
    let sys = ModelConfig::default().build().expect("default beam");
    let rows: Vec<Comparison> = [5.61, 7.3, 7.8]
        .iter()
        .map(|&w| compare(&sys, w, TOL_TAU_SENSITIVE, 1e3 * TOL_TAU_SENSITIVE, 1e-5))
        .collect();
    print_table(
        &format!("sensitive transients, {PERIODS} periods from rest, asserted |dtau| <= {TOL_TAU_SENSITIVE:e}"),
        &rows,
    );
}

/// First impact from rest, from a 40-digit computation on the f64 matrices of the default
/// beam: `y(tau) = y_p(tau) - expm(A_free tau) y_p(0)`, `(i omega - A) Y = b`,
/// `x_c(tau1) = 1` or `-1` by mpmath's `findroot` at `mp.dps = 40`
/// (`validation/crosscheck/first_impact_reference.py`; recompute with it after a change of the
/// model defaults). (omega, site, tau1, v_c(tau1)), rounded to f64; the 20-digit values are
/// 6.505: site 1, 2.2174458868817164109, 4.6820071376698157579;
/// 7.8:   site 1, 1.1221697275409316939, 0.72107497569015735608;
/// 5.61:  site 2, 3.007417802001018773, -1.2697058843160426314;
/// 7.3:   site 2, 1.6274392962337714987, -4.2450507248917220343.
const FIRST_IMPACT_REFERENCE: [(f64, u8, f64, f64); 4] = [
    (6.505, 1, 2.217_445_886_881_716_4, 4.682_007_137_669_816),
    (7.8, 1, 1.122_169_727_540_931_7, 0.721_074_975_690_157_4),
    (5.61, 2, 3.007_417_802_001_018_8, -1.269_705_884_316_042_6),
    (7.3, 2, 1.627_439_296_233_771_5, -4.245_050_724_891_722),
];

#[test]
fn rk_oracle_first_impact_matches_high_precision_reference() {
    let sys = ModelConfig::default().build().expect("default beam");
    // The reference belongs to these matrices: sums of |entries| of M, C, K, f and k_c as they
    // were when it was computed. A change of the model defaults makes the reference stale.
    let s = |m: &nalgebra::DMatrix<f64>| m.iter().map(|z| z.abs()).sum::<f64>();
    let fp = [
        s(&sys.mass),
        s(&sys.damping),
        s(&sys.stiffness),
        sys.force.iter().map(|z| z.abs()).sum(),
        sys.sites[0].pos.unwrap().stiffness,
    ];
    let fp_ref = [
        1.0290438095238097,
        2.1504195429949537,
        1532.8965187838542,
        52.8562521875,
        131.7414140625,
    ];
    for (a, b) in fp.iter().zip(&fp_ref) {
        assert!(
            (a - b).abs() <= 1e-12 * b,
            "default beam matrices changed ({fp:?} vs {fp_ref:?}): recompute FIRST_IMPACT_REFERENCE"
        );
    }
    println!("first impact from rest vs 40-digit reference");
    println!(
        "{:>7} {:>20} {:>11} {:>11} {:>11}",
        "omega", "tau1 (reference)", "RK err", "exact err", "exact dv"
    );
    for (omega, site, tau1, v1) in FIRST_IMPACT_REFERENCE {
        // Long enough for the first impact (up to 8.1 tau units, 9.5 forcing periods at 7.3).
        let periods = (tau1 * omega / std::f64::consts::TAU).ceil() as u64 + 1;
        let (rk_ev, _) = Rk::new(Rhs::new(&sys, omega), RK_TOL)
            .run(periods as f64 * std::f64::consts::TAU / omega);
        let (ex_ev, _) = exact_run(&sys, omega, periods);
        let (r, e) = (rk_ev[0], ex_ev[0]);
        assert_eq!((r.site, r.kind), (site, EventKind::Enter));
        assert_eq!((e.paper_site(), e.kind), (site, EventKind::Enter));
        println!(
            "{omega:>7.3} {tau1:>20.17} {:>11.2e} {:>11.2e} {:>11.2e}",
            r.tau - tau1,
            e.tau - tau1,
            e.v - v1
        );
        // A time error is a displacement error divided by the crossing velocity: bound the
        // displacement-equivalent error |dtau| |v_c| by the oracle's local tolerance 1e-12
        // (one piece from rest; the first impacts range from |v_c| = 0.72 at 7.8 to 4.7).
        assert!(
            (r.tau - tau1).abs() * v1.abs() <= 1e-12,
            "omega = {omega}: RK oracle first impact {} vs reference {tau1}",
            r.tau
        );
        // The oracle controls each component to 1e-12 (1 + |y_i|), |y| up to ~1e2 here.
        assert!(
            (r.v - v1).abs() <= 1e-10,
            "omega = {omega}: RK oracle impact velocity {} vs reference {v1}",
            r.v
        );
        // The exact integrator is ~1e-12 off in displacement here (module docs); a loose
        // bound only.
        assert!(
            (e.tau - tau1).abs() * v1.abs() <= 1e-10,
            "omega = {omega}: exact first impact {} vs reference {tau1}",
            e.tau
        );
    }
}
