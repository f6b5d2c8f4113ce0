//! The calibration study (`calibrate`, `scene::calibrate`): the default model is the study's
//! best candidate, a candidate without the paper's structure is far, and the second stage runs.
//! The whole study (`validation/calibrate.json`, 276 candidates) is a run, not a test
//! (`docs/reproduction.md`, `docs/calibration-run.txt`).

use vibroimpact::calibrate::windows::Mark;
use vibroimpact::calibrate::{evaluate, Candidate, Omega0};
use vibroimpact::model::{ModelConfig, DEFAULT_FORCE_FRACTION};
use vibroimpact::scene::calibrate::{run_calibrate, CalibrateTask};

fn default_candidate() -> Candidate {
    let cfg = ModelConfig::default();
    Candidate {
        contact_node: cfg.contact.node,
        force_position_m: DEFAULT_FORCE_FRACTION * cfg.beam.length,
        omega0: Omega0::EquivalentSdof,
        contact_damping: false,
    }
}

/// The default model evaluated as a candidate: the Section 6.1 sequence with a cyclic fold,
/// chaos at 6.515, and the numbers of `golden/beam_period_one_fingerprint.snap` (continued
/// there by the same method from the same start, so equal to the continuation's 1e-9).
#[test]
fn the_default_is_the_calibrated_candidate() {
    let f = evaluate(&ModelConfig::default(), default_candidate(), (6.0, 7.2));
    println!("{f:?}");
    let w12 = f.omega_12.expect("1 -> 2 change");
    let wl = f.omega_loss.expect("loss of stability");
    assert!((w12 - 6.508544).abs() < 1e-6, "{w12}");
    assert!((wl - 6.511204).abs() < 1e-6, "{wl}");
    assert_eq!(
        f.loss_kind,
        Some(vibroimpact::continuation::BifurcationKind::CyclicFold)
    );
    assert!(f.lyapunov_6515.expect("exponent") > 0.05);
    // Every item within its tolerance but v(6.505) (40.59 against 42 +- 2) and the fold gap.
    assert!(f.distance < 2.0, "{}", f.distance);
}

/// Contact at node 2 has no stable period-one orbit with one impact at 6.0 from rest (the
/// study's notes): every item is missing and the distance is at least 10 (module docs).
#[test]
fn a_candidate_without_the_structure_is_far() {
    let c = Candidate {
        contact_node: 2,
        ..default_candidate()
    };
    let f = evaluate(&ModelConfig::default(), c, (6.0, 7.2));
    println!("{f:?}");
    assert!(f.distance >= 10.0, "{}", f.distance);
}

/// A two-candidate study with the second stage on the best: ranked by distance, the default
/// first; its sweep finds the windows docs/reproduction.md reports.
#[test]
fn small_study_ranks_and_runs_the_second_stage() {
    let t: CalibrateTask = serde_json::from_value(serde_json::json!({
        "contact_nodes": [3],
        "positions_m": [0.11, 0.32],
        "omega0": ["equivalent_sdof"],
        "second_stage": 1,
    }))
    .unwrap();
    let r = run_calibrate(&ModelConfig::default(), &t, &|_, _| {}).unwrap();
    assert_eq!(r.candidates, 2);
    assert!(r.ranking[0].distance <= r.ranking[1].distance);
    assert!((r.ranking[0].candidate.force_position_m - 0.11).abs() < 1e-12);
    assert_eq!(r.second.len(), 1);
    let s = &r.second[0].1;
    println!("{s:?}");
    assert!(!s.windows.is_empty());
    assert_eq!(s.matches.len(), 3);
    // What the default's sweep measures (docs/reproduction.md): the asymmetric period-five
    // window [7.325, 7.37] overlaps the paper's third window [7.258, 7.342] (a stable orbit's
    // window, not a chaotic detail); the first paper window has no overlapping window.
    let third = &s.matches[1];
    let w = third.ours.as_ref().expect("a window near the third");
    assert!(
        third.jaccard > 0.0 && third.mark == Mark::Close,
        "{third:?}"
    );
    assert!(w.periods.contains(&(5, 5)), "{w:?}");
    assert_eq!(s.matches[0].mark, Mark::NotReproduced);
}
