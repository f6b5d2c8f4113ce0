//! Golden snapshots (insta, `golden/`) of the default beam's key numbers beside the paper's.
//!
//! Rounding: bifurcation points are located to 1e-9 in omega and orbits converged to 1e-11, so
//! 7 significant digits are stable across platforms (libm differences move results by ~1e-13
//! relative); multiplier moduli and work-rates are rounded to 4-6 digits for the same reason.
//! Regenerate after a deliberate model change with `INSTA_UPDATE=always cargo test --release
//! --test beam_golden` and review the diff (`cargo insta review` if cargo-insta is installed).
//! The paper's values are printed beside ours with the deviation; they are not asserted.

use serde_json::json;
use vibroimpact::continuation::{continue_branch, BifurcationKind, ContinuationSettings, Param};
use vibroimpact::integrate::{State, Time};
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{solve, switch_to_asymmetric, transient_guess, NewtonSettings};
use vibroimpact::poincare::{PoincareMap, SectionKind};
use vibroimpact::wear::{lifetime, orbit_work, wear_evolution, WearSettings};

fn sig(x: f64, d: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let f = 10f64.powi(d - 1 - e);
    (x * f).round() / f
}

fn entry(what: &str, ours: f64, paper: f64, digits: i32) -> serde_json::Value {
    json!({"quantity": what, "ours": sig(ours, digits), "paper": paper, "deviation": sig(ours - paper, 3), "relative": sig((ours - paper) / paper, 3)})
}

fn snap(name: &str, v: serde_json::Value) {
    insta::with_settings!({ snapshot_path => "../golden", prepend_module_to_snapshot => false }, {
        insta::assert_json_snapshot!(name, v);
    });
}

#[test]
fn period_one_branch_fingerprint() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut map = PoincareMap::new(&sys, 6.505, SectionKind::Impact).unwrap();
    let g = transient_guess(&mut map, &State::at_rest(&sys), 300).unwrap();
    let (o, info) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable() && o.symmetric && o.impacts() == 1);
    let mut smap = PoincareMap::new(&sys, 6.5, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut smap, &State::at_rest(&sys), 500).unwrap();
    let mut s = ContinuationSettings::new(Param::Omega, 6.5, 6.8, 0.002, SectionKind::Stroboscopic);
    s.arclength = true;
    let b = continue_branch(&cfg, 6.5, &g, &s).unwrap();
    let change = b
        .bifurcations
        .iter()
        .find(|x| x.kind == BifurcationKind::ImpactCountChange)
        .unwrap();
    let fold = b
        .bifurcations
        .iter()
        .find(|x| x.kind == BifurcationKind::CyclicFold)
        .unwrap();
    assert!(change.param < fold.param, "1 -> 2 impacts before the fold");
    assert_eq!(change.impacts, Some((1, 2)));
    // No multiplier leaves the unit circle at the impact-count change (paper 6.1.1).
    assert!(vibroimpact::continuation::spectral_radius(&change.multipliers) < 1.0);
    // The fold: one real multiplier at +1.
    assert!((fold.multipliers[0][0] - 1.0).abs() < 1e-5 && fold.multipliers[0][1] == 0.0);
    let near = b
        .points
        .iter()
        .min_by(|x, y| {
            (x.param - fold.param)
                .abs()
                .total_cmp(&(y.param - fold.param).abs())
        })
        .unwrap();
    let mut v = near.section_velocities.clone();
    v.sort_by(f64::total_cmp);
    snap(
        "beam_period_one_fingerprint",
        json!({
            "orbit_6_505": {
                "section_velocity": entry("impact velocity of the period-one orbit at omega = 6.505", o.section_velocities[0], 42.0, 7),
                "largest_multiplier_abs": sig(o.spectral_radius(), 4),
                "newton_iterations_from_transient": info.iterations,
            },
            "impact_count_change": entry("omega of the change from 1 to 2 impacts per period", change.param, 6.508, 7),
            "cyclic_fold": entry("omega of the cyclic fold ending the period-one branch", fold.param, 6.5131, 7),
            "velocities_near_fold": {"ours": v.iter().map(|x| sig(*x, 4)).collect::<Vec<_>>(), "paper": [2.0, 42.0], "note": "paper: at 6.510, two impacts with v ~ 2 and ~ 42"},
        }),
    );
}

/// The stable asymmetric orbit of the default beam at `omega` (branch switching at 5.388).
fn asymmetric_start(cfg: &ModelConfig, omega: f64) -> State {
    let sys = cfg.build().unwrap();
    let mut m54 = PoincareMap::new(&sys, 5.4, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut m54, &State::at_rest(&sys), 2000).unwrap();
    let g = State {
        time: Time::period_start(0),
        ..g
    };
    let mut map = PoincareMap::new(&sys, 5.388, SectionKind::Stroboscopic).unwrap();
    let (s, _) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    let a = switch_to_asymmetric(
        &mut map,
        &s,
        &[1e-3, 1e-2, 3e-2, 0.1, 0.3],
        &NewtonSettings::default(),
    )
    .unwrap();
    // Follow the asymmetric branch from 5.388 to omega in small sequential steps.
    let s = ContinuationSettings::new(
        Param::Omega,
        5.388,
        omega,
        0.0005,
        SectionKind::Stroboscopic,
    );
    let b = continue_branch(cfg, 5.388, &a.start, &s).unwrap();
    let last = b.points.last().unwrap();
    assert!(
        (last.param - omega).abs() < 1e-12 && !last.symmetric && last.stable,
        "asymmetric and stable at {omega}: {} {} {}",
        last.param,
        last.symmetric,
        last.stable
    );
    last.start.clone().unwrap()
}

#[test]
fn wear_lifetimes() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut out = Vec::new();
    // Our equivalent of the paper's omega = 5.610 (its stable asymmetric branch), and 9.9.
    for (omega, paper_omega, paper_ratio, asym) in
        [(5.385, 5.610, 1.48, true), (9.9, 9.9, 1.0 / 2.2, false)]
    {
        let start = if asym {
            asymmetric_start(&cfg, omega)
        } else {
            let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
            let g = transient_guess(&mut map, &State::at_rest(&sys), 2000).unwrap();
            solve(&mut map, &g, 1, &NewtonSettings::default())
                .unwrap()
                .0
                .start
        };
        let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
        let (o, _) = solve(&mut map, &start, 1, &NewtonSettings::default()).unwrap();
        let (w1, w2) = orbit_work(&mut map, &o).unwrap().rates();
        let s = WearSettings {
            omega,
            x1_to: 3.0,
            h: 0.01,
            k: 1,
            stop_unstable: true,
            newton: NewtonSettings::default(),
        };
        let p = wear_evolution(&cfg, &o.start, &s).unwrap();
        let l2 = lifetime(&p, 2.0);
        let l3 = lifetime(&p, 3.0);
        println!("omega {omega}: start w = ({w1:.6}, {w2:.6}); T(2) = {:?}, T(3) = {:?}, ratios {:?} {:?}; stopped {:?}", l2.incremental, l3.incremental, l2.ratio, l3.ratio, p.stopped);
        out.push(json!({
            "omega": omega,
            "paper_omega": paper_omega,
            "start_symmetric": o.symmetric,
            "start_work_rates": [sig(w1, 6), sig(w2, 6)],
            "incremental_over_linear_gap_2": l2.ratio.map(|r| entry("incremental / linear lifetime to gap 2 (wear depth 1)", r, paper_ratio, 5)),
            "incremental_over_linear_gap_3": l3.ratio.map(|r| entry("incremental / linear lifetime to gap 3 (wear depth 2)", r, paper_ratio, 5)),
            "gap_ratio_at_x1_3": sig(p.steps.last().unwrap().ratio, 6),
            "stopped": p.stopped,
            "note": "paper: the linear estimate under-estimates by 1.48 at 5.610 (ratio 1.48) and over-estimates by 2.2 at 9.900 (ratio 1/2.2)",
        }));
    }
    snap("beam_wear_lifetimes", json!(out));
}
