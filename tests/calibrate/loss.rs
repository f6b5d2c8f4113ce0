//! The calibration's loss of stability (`omega_loss`, `loss_kind`) of five candidates against an
//! independent check: the period-one orbit solved by Newton at fixed omega (`vibroimpact orbit
//! --section time`), followed by natural-parameter steps from the study's start (6.0, from rest,
//! 600 transient periods) with each solve started from the previous orbit, then in steps of
//! 2e-5 across the loss. Each bracket below is the last omega where that orbit is stable and
//! the first one where Newton from it finds no orbit; in every case a real multiplier climbs to
//! +1 on the stable side (0.970-0.976 at the last point; the complex pairs stay at 0.975-0.980
//! and fall) and the orbit disappears: a cyclic fold, not a Neimark-Sacker or a symmetry
//! breaking. Numbers and the commands in docs/reproduction.md ("Calibration drift").
//!
//! docs/calibration-run.txt (written before the continuation's test functions, commit 2484c71)
//! labelled A, B, C and D `neimark_sacker` and E `symmetry_breaking`, with B and C at 14.504
//! and 6.883; main's test functions label all five correctly.

use vibroimpact::calibrate::{evaluate, Candidate, Omega0};
use vibroimpact::continuation::BifurcationKind;
use vibroimpact::model::ModelConfig;

fn cand(x: f64, omega0: Omega0, damping: bool) -> Candidate {
    Candidate {
        contact_node: 3,
        force_position_m: x,
        omega0,
        contact_damping: damping,
    }
}

/// `omega_loss` inside the independent bracket `[lo, hi]` and a cyclic fold.
fn check(c: Candidate, lo: f64, hi: f64) {
    let f = evaluate(&ModelConfig::default(), c, (6.0, 7.2));
    println!("{f:?}");
    let wl = f.omega_loss.expect("a loss of stability");
    assert!(
        (lo..=hi).contains(&wl),
        "omega_loss {wl} outside [{lo}, {hi}]"
    );
    assert_eq!(f.loss_kind, Some(BifurcationKind::CyclicFold));
}

/// A: node 3, x_F 0.12 m, sqrt(k1/m), undamped contact (old: neimark_sacker at 6.52435).
#[test]
fn a_x012_sdof_undamped_is_a_cyclic_fold() {
    check(cand(0.12, Omega0::EquivalentSdof, false), 6.52434, 6.52436);
}

/// B: node 3, x_F 0.14 m, sqrt(k1/m), damped contact (old: neimark_sacker at 14.50391, outside
/// the scan).
#[test]
fn b_x014_sdof_damped_is_a_cyclic_fold() {
    check(cand(0.14, Omega0::EquivalentSdof, true), 6.52465, 6.52469);
}

/// C: node 3, x_F 0.16 m, sqrt(k1/m), undamped contact (old: neimark_sacker at 6.88285).
#[test]
fn c_x016_sdof_undamped_is_a_cyclic_fold() {
    check(cand(0.16, Omega0::EquivalentSdof, false), 6.56620, 6.56624);
}

/// E: node 3, x_F 0.11 m, the FE fundamental, damped contact (old: symmetry_breaking at
/// 6.61129).
#[test]
fn e_x011_fe_damped_is_a_cyclic_fold() {
    check(cand(0.11, Omega0::FeFundamental, true), 6.61127, 6.61131);
}

/// D: node 3, x_F 0.13 m, sqrt(k1/m), damped contact. The fold is in [6.51355, 6.51359] (the
/// old run had 6.51357, labelled neimark_sacker). Before the corrector-jump rule
/// (`continuation::engine::CORRECTOR_JUMP`) no loss was reported at all: the arclength step
/// from the stable two-impact point at 6.512528 converged past the fold onto the unstable
/// one-impact orbit at 6.414345, where the fold's test function has the same sign (first bad
/// commit 326a6cd, the full-step corrector; docs/continuation.md).
#[test]
fn d_x013_sdof_damped_is_a_cyclic_fold() {
    check(cand(0.13, Omega0::EquivalentSdof, true), 6.51355, 6.51359);
}
