//! The largest Lyapunov exponent of the stroboscopic map (`poincare::lyapunov`), against the
//! Floquet multipliers as the oracle on a stable orbit, and the paper's chaos at 6.515.

use vibroimpact::integrate::State;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
use vibroimpact::poincare::{largest_lyapunov, PoincareMap, SectionKind};

/// On a stable period-one orbit the exponent is `ln |mu_max|` per forcing period. The tangent
/// vector aligns with the leading Floquet direction at the rate `|mu_2 / mu_1|^k` and the mean
/// carries the transient's `O(1 / N)` bias: 0.01 absolute on 400 iterates (measured 1.5e-3;
/// 3.3e-3 on the first 200).
#[test]
fn exponent_of_a_stable_orbit_is_the_log_of_its_largest_multiplier() {
    let sys = ModelConfig::default().build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.3, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 600).unwrap();
    let (o, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable());
    let l = largest_lyapunov(&mut map, &o.start, 0, 400).unwrap();
    let expect = o.spectral_radius().ln();
    println!("6.3: exponent {:.6}, ln|mu| {expect:.6}, first half {:.6}", l.exponent, l.first_half);
    assert!(l.exponent < 0.0);
    assert!((l.exponent - expect).abs() < 0.01, "{} vs {expect}", l.exponent);
}

/// Just above the cyclic fold (6.5112) the default beam's motion is chaotic (paper: "chaotic
/// motion is prevalent at omega = 6.515", Section 6.1): started on the last period-one orbit
/// before the fold (the branch reached from rest at 6.0, as in `tests/beam_golden.rs`), the
/// exponent is positive, well above the estimate's spread between its two halves.
#[test]
fn motion_at_6_515_is_chaotic() {
    let sys = ModelConfig::default().build().unwrap();
    let mut m6 = PoincareMap::new(&sys, 6.0, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut m6, &State::at_rest(&sys), 600).unwrap();
    let mut start = g;
    // Follow the period-one orbit up to 6.51 in steps (the sweep the paper's diagram makes).
    let mut w = 6.0;
    while w < 6.51 - 1e-9 {
        w = (w + 0.01f64).min(6.51);
        let mut m = PoincareMap::new(&sys, w, SectionKind::Stroboscopic).unwrap();
        let (o, _) = solve(&mut m, &start, 1, &NewtonSettings::default()).unwrap();
        // One impact up to 6.5085, two from there to the fold at 6.5112.
        assert!(o.stable(), "stable period one at {w}");
        start = o.start;
    }
    let mut map = PoincareMap::new(&sys, 6.515, SectionKind::Stroboscopic).unwrap();
    let l = largest_lyapunov(&mut map, &start, 300, 3000).unwrap();
    println!(
        "6.515: exponent {:.4} per forcing period (first half {:.4})",
        l.exponent, l.first_half
    );
    assert!(l.exponent > 0.05, "{}", l.exponent);
    assert!((l.exponent - l.first_half).abs() < 0.5 * l.exponent);
}

/// The `lyapunov` command: the same estimate as the library on Sigma_t at 6.3, as JSON; bad
/// input (`--iterates 1`, `--omega 0`) exits 2 naming the option, with nothing on stdout.
#[test]
fn lyapunov_command() {
    let bin = env!("CARGO_BIN_EXE_vibroimpact");
    let o = std::process::Command::new(bin)
        .args(["lyapunov", "--omega", "6.3", "--iterates", "400", "--transient", "600", "--json"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cli = v["estimate"]["exponent"].as_f64().unwrap();
    let sys = ModelConfig::default().build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.3, SectionKind::Stroboscopic).unwrap();
    let mut st = State::at_rest(&sys);
    map.to_section(&mut st).unwrap();
    let lib = largest_lyapunov(&mut map, &st, 600, 400).unwrap().exponent;
    assert_eq!(cli, lib, "CLI and library differ");
    for (args, key) in [
        (&["lyapunov", "--omega", "6.3", "--iterates", "1"][..], "`iterates`"),
        (&["lyapunov", "--omega", "0"][..], "`omega`"),
    ] {
        let o = std::process::Command::new(bin).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(key) && o.stdout.is_empty(), "{args:?}: {err}");
    }
}
