//! Golden snapshots (insta, `golden/`) of the default beam's key numbers beside the paper's.
//!
//! Rounding: bifurcation points are located to 1e-9 in omega and orbits converged to 1e-11, so
//! 7 significant digits are stable across platforms (libm differences move results by ~1e-13
//! relative); multiplier moduli and work-rates are rounded to 4-6 digits for the same reason.
//! Regenerate after a deliberate model change with `INSTA_UPDATE=always cargo test --release
//! --test golden beam::` and review the diff (`cargo insta review` if cargo-insta is installed).
//! The paper's values are printed beside ours with the deviation; they are not asserted.

use serde_json::json;
use vibroimpact::continuation::{continue_branch, BifurcationKind, ContinuationSettings, Param};
use vibroimpact::integrate::State;
use vibroimpact::model::FaceId;
use vibroimpact::model::ModelConfig;
use vibroimpact::orbit::{solve, transient_guess, NewtonSettings};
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
    insta::with_settings!({ snapshot_path => "../../golden", prepend_module_to_snapshot => false }, {
        insta::assert_json_snapshot!(name, v);
    });
}

/// The stable period-one branch of the default beam on Sigma_t from omega = 6.0 (reached from
/// rest there; at 6.505 a transient from rest ends on another attractor, the orbit is met by
/// continuation as in the paper's sweep).
fn period_one_branch(cfg: &ModelConfig, to: f64) -> vibroimpact::continuation::Branch {
    let sys = cfg.build().unwrap();
    let mut smap = PoincareMap::new(&sys, 6.0, SectionKind::Stroboscopic).unwrap();
    let g = transient_guess(&mut smap, &State::at_rest(&sys), 600).unwrap();
    let (o, _) = solve(&mut smap, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable() && o.impacts() == 1, "stable period one at 6.0");
    let mut s = ContinuationSettings::new(Param::Omega, 6.0, to, 0.004, SectionKind::Stroboscopic);
    s.arclength = true;
    continue_branch(cfg, 6.0, &o.start, &s).unwrap()
}

#[test]
fn period_one_branch_fingerprint() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let b = period_one_branch(&cfg, 6.6);
    // The orbit at 6.505 by Newton from the stable branch point nearest to it (the branch
    // turns at the fold and comes back unstable, so the nearest point of any stability may
    // lie on the unstable return).
    let near = |w: f64| {
        b.points
            .iter()
            .filter(|p| p.start.is_some() && p.stable)
            .min_by(|x, y| (x.param - w).abs().total_cmp(&(y.param - w).abs()))
            .unwrap()
    };
    let mut map = PoincareMap::new(&sys, 6.505, SectionKind::Stroboscopic).unwrap();
    let g = near(6.505).start.clone().unwrap();
    let (o, info) = solve(&mut map, &g, 1, &NewtonSettings::default()).unwrap();
    assert!(o.stable() && o.symmetric && o.impacts() == 1);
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
    // The paper's "two impacts with v ~ 2 and ~ 42" at 6.510: the orbit there, by Newton from
    // the stable branch point nearest to it (a fixed parameter, so the entry does not depend on
    // where the step control happened to place the points near the fold).
    let mut map_f = PoincareMap::new(&sys, 6.510, SectionKind::Stroboscopic).unwrap();
    let gf = near(6.510).start.clone().unwrap();
    let (of, _) = solve(&mut map_f, &gf, 1, &NewtonSettings::default()).unwrap();
    assert!(of.stable() && of.symmetric && of.impacts() == 2);
    let mut v = of.section_velocities.clone();
    v.sort_by(f64::total_cmp);
    snap(
        "beam_period_one_fingerprint",
        json!({
            "orbit_6_505": {
                "section_velocity": entry("impact velocity of the period-one orbit at omega = 6.505", o.section_velocities[0], 42.0, 7),
                "largest_multiplier_abs": sig(o.spectral_radius(), 4),
                "newton_iterations_from_branch": info.iterations,
            },
            "impact_count_change": entry("omega of the change from 1 to 2 impacts per period", change.param, 6.508, 7),
            "cyclic_fold": entry("omega of the cyclic fold ending the period-one branch", fold.param, 6.5131, 7),
            "velocities_at_6_510": {"ours": v.iter().map(|x| sig(*x, 4)).collect::<Vec<_>>(), "paper": [2.0, 42.0], "note": "paper: at 6.510, two impacts with v ~ 2 and ~ 42"},
        }),
    );
}

/// A kick from rest: zero displacement, velocity growing linearly along the beam to `v_c` at
/// the contact node (translation dofs only). At 9.9 a transient from rest stays below the gap
/// (a non-impacting orbit); from this kick (any `v_c` in 30..100 tried) it reaches the stable
/// impacting period-one orbit the wear study needs.
fn kick(sys: &vibroimpact::model::System, v_c: f64) -> State {
    let n = sys.ndof();
    let c = sys.sites[0].dof;
    let mut st = State::at_rest(sys);
    for node in 0..n / 2 {
        st.y[n + 2 * node] = v_c * (2 * node) as f64 / c as f64;
    }
    st
}

#[test]
fn wear_lifetimes() {
    let cfg = ModelConfig::default();
    let sys = cfg.build().unwrap();
    let mut out = Vec::new();
    // The paper's wear cases start on stable asymmetric orbits at 5.610 and 9.900; the default
    // beam has none there (docs/reproduction.md), so both start on its stable symmetric
    // impacting orbit: at 5.61 from rest, at 9.9 from a kick.
    for (omega, paper_omega, paper_ratio, kicked) in
        [(5.61, 5.610, 1.48, false), (9.9, 9.9, 1.0 / 2.2, true)]
    {
        let start = {
            let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
            let from = if kicked {
                kick(&sys, 60.0)
            } else {
                State::at_rest(&sys)
            };
            let g = transient_guess(&mut map, &from, 2000).unwrap();
            solve(&mut map, &g, 1, &NewtonSettings::default())
                .unwrap()
                .0
                .start
        };
        let mut map = PoincareMap::new(&sys, omega, SectionKind::Stroboscopic).unwrap();
        let (o, _) = solve(&mut map, &start, 1, &NewtonSettings::default()).unwrap();
        assert!(
            o.stable() && o.impacts() == 1,
            "stable impacting orbit at {omega}"
        );
        let (w1, w2) = orbit_work(&mut map, &o).unwrap().paper_rates();
        let s = WearSettings {
            omega,
            control: vibroimpact::model::FaceId::PAPER_SITE1,
            to: 4.5,
            h: 0.01,
            k: 1,
            stop_unstable: true,
            coeff: Vec::new(),
            newton: NewtonSettings::default(),
        };
        let p = wear_evolution(&cfg, &o.start, &s).unwrap();
        let last = p.steps.last().unwrap();
        let l2 = lifetime(&p, 2.0);
        let l3 = lifetime(&p, 3.0);
        println!("omega {omega}: start w = ({w1:.6}, {w2:.6}); T(2) = {:?}, T(3) = {:?}, ratios {:?} {:?}; stopped {:?}", l2.incremental, l3.incremental, l2.ratio, l3.ratio, p.stopped);
        out.push(json!({
            "omega": omega,
            "paper_omega": paper_omega,
            "start_symmetric": o.symmetric,
            "start": if kicked { "kick v_c = 60, 2000 periods" } else { "rest, 2000 periods" },
            "start_work_rates": [sig(w1, 6), sig(w2, 6)],
            "incremental_over_linear_gap_2": l2.ratio.map(|r| entry("incremental / linear lifetime to gap 2 (wear depth 1)", r, paper_ratio, 5)),
            "incremental_over_linear_gap_3": l3.ratio.map(|r| entry("incremental / linear lifetime to gap 3 (wear depth 2)", r, paper_ratio, 5)),
            "gap_ratio_at_end": sig(last.gap(FaceId::PAPER_SITE2) / last.control, 6),
            // Where the followed orbit ends (a fold: the largest multiplier reaches 1), rounded:
            // the stop message itself carries round-off-sensitive residuals.
            "end_of_orbit": if kicked {
                entry("x1 where the impacting orbit ends (paper: impacts cease beyond x1 = 4.20)", last.control, 4.20, 4)
            } else {
                json!({"x1": sig(last.control, 4)})
            },
            "end_spectral_radius": sig(last.spectral_radius, 2),
            "stopped_before_4_5": p.stopped.is_some(),
            "note": "paper: the linear estimate under-estimates by 1.48 at 5.610 (ratio 1.48) and over-estimates by 2.2 at 9.900 (ratio 1/2.2)",
        }));
    }
    snap("beam_wear_lifetimes", json!(out));
}
