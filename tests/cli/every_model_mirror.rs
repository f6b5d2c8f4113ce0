//! Options that need mirror symmetry (`trajectory --mirror`, `orbit --mirror`, `continue
//! --asymmetric`, `wear --asymmetric`, `continue --switch` across a symmetry breaking) on
//! mirror-symmetric models of the matrix of `every_model.rs`, through the binary: accepted, and
//! doing what they say, checked against the same model's plain run.

use crate::support::cli;

use super::every_model::{args, run_in, MODELS};
use std::path::Path;

/// JSON stdout of a run that must succeed.
fn json_ok(dir: &Path, a: &[String]) -> serde_json::Value {
    let r = run_in(dir, a);
    assert_eq!(r.code, Some(0), "{a:?}: {}", r.stderr);
    serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{a:?}: {e}: {}", r.stdout))
}

/// Options that need mirror symmetry are accepted on mirror-symmetric models and do what they
/// say, checked against the same model's plain run:
/// - `trajectory --mirror` on the two-site beam (equal gaps) draws the mirror image: its x and
///   v ranges are the plain trajectory's negated and swapped (negation is exact in floating
///   point, so to 1e-12 relative, far below any difference of two orbits);
/// - `orbit --mirror` on the two-site beam (whose orbit at 6.3 is asymmetric) reports the mirror
///   orbit, each face's work-rate the opposite face's of the orbit; on the paper's beam
///   (symmetric orbit) it is accepted too;
/// - on the paper's uncalibrated beam (`beam.omega0=fe_fundamental`, `force.node=2`, the model
///   of `validation/paper/fig13a.json`), which has a stable asymmetric orbit at 5.385 and a
///   symmetry breaking near 5.389: `continue --asymmetric` follows an asymmetric branch (every
///   point not symmetric), `wear --asymmetric` starts on an asymmetric orbit (its two faces'
///   work-rates differ by more than 1 %: a symmetric orbit's agree to round-off), and
///   `continue --switch 1` across the symmetry breaking locates it and follows what is born
///   there (a tree of at least two branches).
#[test]
fn options_needing_mirror_symmetry_are_accepted_on_symmetric_models() {
    let dir = cli::temp_dir("every-model-mirror");
    let two_site = MODELS[0].flags;
    let traj = |extra: &[&str]| {
        let mut a = args(
            "trajectory --omega 6.3 --periods 2 --transient 10 --json",
            extra,
        );
        a.extend(two_site.iter().map(|s| s.to_string()));
        let v = json_ok(&dir, &a);
        let c = &v["curves"][0];
        let r = |k: &str| (c[k][0].as_f64().unwrap(), c[k][1].as_f64().unwrap());
        (r("x_range"), r("v_range"))
    };
    let (plain, mirror) = (traj(&[]), traj(&["--mirror"]));
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
    for (p, m) in [(plain.0, mirror.0), (plain.1, mirror.1)] {
        assert!(near(m.0, -p.1) && near(m.1, -p.0), "mirror {m:?} of {p:?}");
    }
    // `orbit --mirror` on the two-site beam (its orbit at 6.3 is asymmetric): the mirror
    // orbit's face `K+` is the orbit's face `K-` mirrored, so their work-rates agree. The mirror
    // is integrated from the mirrored start: they differ by the round-off of one period (measured
    // 5e-15 relative on the velocities), far inside 1e-9.
    let mut a = args("orbit --omega 6.3 --section time --mirror --json", &[]);
    a.extend(two_site.iter().map(|s| s.to_string()));
    let o = json_ok(&dir, &a);
    assert_eq!(o["symmetric"], false, "{o}");
    let rate = |faces: &serde_json::Value, name: &str| {
        faces
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["face"] == name)
            .unwrap_or_else(|| panic!("no face {name}: {faces}"))["work_rate"]
            .as_f64()
            .unwrap()
    };
    for site in 0..2 {
        for (side, other) in [("+", "-"), ("-", "+")] {
            let plain = rate(&o["faces"], &format!("site {site} {other}"));
            let mirrored = rate(&o["mirror_faces"], &format!("site {site} {side}"));
            assert!(
                (plain - mirrored).abs() <= 1e-9 * plain.abs(),
                "site {site} {side}: mirror {mirrored} vs {plain}"
            );
        }
    }
    // On the paper's beam the orbit at 6.3 is symmetric: `--mirror` is accepted all the same.
    let o = json_ok(
        &dir,
        &args("orbit --omega 6.3 --section time --mirror --json", &[]),
    );
    assert_eq!(o["symmetric"], true, "{o}");
    let uncal = [
        "--set",
        "beam.omega0=fe_fundamental",
        "--set",
        "force.node=2",
    ];
    let c = json_ok(
        &dir,
        &args(
            "continue --from 5.385 --to 5.387 --step 0.001 --section time --transient 2000 \
             --asymmetric --json --quiet",
            &uncal,
        ),
    );
    let pts = c["points"].as_array().unwrap();
    assert!(pts.len() >= 2, "{c}");
    assert!(pts.iter().all(|p| p["symmetric"] == false), "{c}");
    let w = json_ok(
        &dir,
        &args(
            "wear --omega 5.385 --to-gap 1.02 --step 0.01 --transient 2000 --asymmetric --json \
             --quiet",
            &uncal,
        ),
    );
    let rates: Vec<f64> = w["start_work_rates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (rates[0] - rates[1]).abs() > 0.01 * rates[0].abs().max(rates[1].abs()),
        "{rates:?}"
    );
    let t = json_ok(
        &dir,
        &args(
            "continue --from 5.38 --to 5.40 --step 0.005 --section time --transient 2000 \
             --switch 1 --json --quiet",
            &uncal,
        ),
    );
    assert!(
        t["bifurcations"]
            .as_array()
            .unwrap()
            .iter()
            .any(|b| b["kind"] == "symmetry_breaking"),
        "{t}"
    );
    assert!(t["tree"]["branches"].as_array().unwrap().len() >= 2, "{t}");
    let _ = std::fs::remove_dir_all(&dir);
}
