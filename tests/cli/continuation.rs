//! The continuation's user surface through the binary: `continue` reports the symmetry breaking
//! of the paper's s.d.o.f. (Appendix A) at 4.6215, `--switch 1` starts the asymmetric pair,
//! `curve --kind grazing` matches the closed form, bad input names its field.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// A state on the s.d.o.f.'s asymmetric focus at omega = 4.4 (the `state` of `vibroimpact orbit
/// --model sdof --omega 4.4 --transient 4000 --json`, impact velocity 8.358110377586): a start
/// guess, not a checked value; the test checks the branch continued from it.
const FOCUS_4_4: &str = r#"{"tau": 4590.921291216213, "period": 3214, "phase": 1.3400236536698011, "x": [1.0], "v": [8.358110377586481]}"#;

fn sb_params(branch: &serde_json::Value) -> Vec<f64> {
    branch["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["kind"] == "symmetry_breaking")
        .map(|b| b["param"].as_f64().unwrap())
        .collect()
}

/// `continue --model sdof --param omega` reports the symmetry breaking at 4.6215. Up from 4.40 it
/// starts on the asymmetric focus (|mu| 0.9929): from rest the s.d.o.f. at 4.4 wanders through a
/// long chaotic transient, and whether 3000 map iterates end close enough for Newton is decided
/// by round-off (they did before the four-lane `exp`/`sincos` of `integrate::lanes` changed the
/// last bits, they do not after; 4000 do). So the branch starts from a state on the focus
/// (`FOCUS_4_4`) and a short transient, which reaches the same focus whatever the round-off; down
/// from 4.80 the symmetric orbit is reached from rest.
#[test]
fn continue_reports_the_sdof_symmetry_breaking() {
    let base = ["continue", "--model", "sdof", "--param", "omega", "--json"];
    let dir = tempfile::tempdir().unwrap();
    let focus = dir.path().join("focus-4-4.json");
    std::fs::write(&focus, FOCUS_4_4).unwrap();
    let focus = focus.to_str().unwrap();
    let up = json(
        &[
            &base[..],
            &["--transient", "100", "--initial", focus],
            &["--from", "4.40", "--to", "4.80"],
        ]
        .concat(),
    );
    let down = json(
        &[
            &base[..],
            &["--transient", "3000", "--from", "4.80", "--to", "4.40"],
        ]
        .concat(),
    );
    let (a, b) = (sb_params(&up), sb_params(&down));
    assert_eq!(a.len(), 1, "{a:?}");
    assert_eq!(b.len(), 1, "{b:?}");
    // Each located by bisection to 1e-9 in omega: the two agree to 2e-9; 5e-5 to the paper's
    // four printed decimals.
    assert!((a[0] - b[0]).abs() < 1e-8, "{a:?} {b:?}");
    assert!((a[0] - 4.6215).abs() < 5e-5, "{a:?}");
    // Without --switch the JSON has no tree (the output before the switch existed).
    assert!(up.get("tree").is_none());
}

/// `--switch 1` from the symmetric orbit at 4.8: the asymmetric branch and its mirror, born at
/// the symmetry breaking, mirror images of each other (x -> -x swaps the impact velocities of
/// the two sides, so their section velocities differ while the parameter ranges agree).
#[test]
fn switch_one_yields_the_asymmetric_pair() {
    let d = json(&[
        "continue",
        "--model",
        "sdof",
        "--param",
        "omega",
        "--from",
        "4.80",
        "--to",
        "4.40",
        "--transient",
        "3000",
        "--switch",
        "1",
        "--json",
    ]);
    let br = d["tree"]["branches"].as_array().unwrap();
    let origins: Vec<&str> = br.iter().map(|b| b["origin"].as_str().unwrap()).collect();
    assert_eq!(origins, ["start", "asymmetric", "mirror"], "{origins:?}");
    let at = sb_params(&br[0]["branch"])[0];
    for child in &br[1..] {
        assert_eq!(child["parent"], 0);
        assert_eq!(child["depth"], 1);
        assert_eq!(child["born_at"]["kind"], "symmetry_breaking");
        assert_eq!(child["born_at"]["param"].as_f64().unwrap(), at);
        let pts = child["branch"]["points"].as_array().unwrap();
        assert!(pts.len() > 10);
        assert!(pts.iter().all(|p| p["symmetric"] == false));
        assert!(pts.iter().all(|p| p["param"].as_f64().unwrap() < at + 1e-9));
    }
    // The root branch is the one of the output without --switch.
    let plain = json(&[
        "continue",
        "--model",
        "sdof",
        "--param",
        "omega",
        "--from",
        "4.80",
        "--to",
        "4.40",
        "--transient",
        "3000",
        "--json",
    ]);
    assert_eq!(plain["points"], d["points"]);
    assert_eq!(plain["points"], br[0]["branch"]["points"]);
}

/// The grazing curve of the non-impacting s.d.o.f. orbit in (omega, beta) against the closed
/// form beta = gap sqrt((1 - omega^2)^2 + (2 zeta omega)^2) (the linear response's amplitude
/// equals the gap; gap 1, zeta 0.005 the defaults of --model sdof).
#[test]
fn curve_grazing_matches_the_closed_form() {
    let d = json(&[
        "curve",
        "--kind",
        "grazing",
        "--param",
        "omega",
        "--param2",
        "sdof.beta",
        "--from2",
        "0.5",
        "--to2",
        "0.2",
        "--start",
        "0.5",
        "--search",
        "0.3",
        "--model",
        "sdof",
        "--steps",
        "15",
        "--json",
    ]);
    assert_eq!(d["kind"], "grazing");
    assert_eq!(d["param"], "omega");
    assert_eq!(d["param2"], "sdof.beta");
    assert!(d["stopped"].is_null(), "{}", d["stopped"]);
    let pts = d["points"].as_array().unwrap();
    let (zeta, gap) = (0.005, 1.0);
    let mut worst: f64 = 0.0;
    for p in pts {
        let (w, b) = (p["param"].as_f64().unwrap(), p["param2"].as_f64().unwrap());
        let closed = gap * ((1.0 - w * w).powi(2) + (2.0 * zeta * w).powi(2)).sqrt();
        worst = worst.max((b - closed).abs() / b);
        assert!(p["multipliers"].as_array().unwrap().len() == 2);
        assert!(p["stable_side"].is_string());
    }
    println!("{} points, worst relative error {worst:.2e}", pts.len());
    // 1e-9: the orbit is solved to 1e-11 relative and the secant to the same; the form is exact.
    assert!(worst < 1e-9, "{worst}");
    assert!((pts.last().unwrap()["param2"].as_f64().unwrap() - 0.2).abs() < 1e-12);
}

#[test]
fn bad_input_names_the_field() {
    let base = [
        "curve",
        "--model",
        "sdof",
        "--param2",
        "sdof.beta",
        "--start",
        "0.5",
    ];
    let rows: &[(&[&str], &str)] = &[
        (
            &["--kind", "bogus", "--from2", "0.5", "--to2", "0.2"],
            "--kind",
        ),
        (
            &["--kind", "grazing", "--from2", "0.5", "--to2", "0.5"],
            "to2",
        ),
        (
            &["--kind", "grazing", "--from2", "NaN", "--to2", "0.2"],
            "from2",
        ),
        (
            &[
                "--kind", "grazing", "--from2", "0.5", "--to2", "0.2", "--steps", "0",
            ],
            "steps",
        ),
        (
            &[
                "--kind",
                "grazing",
                "--from2",
                "0.5",
                "--to2",
                "0.2",
                "--param",
                "sdof.beta",
            ],
            "param",
        ),
        (
            &[
                "--kind", "grazing", "--from2", "0.5", "--to2", "0.2", "--search", "-1",
            ],
            "search",
        ),
    ];
    for (extra, field) in rows {
        let (code, _, err) = run(&[&base[..], extra].concat());
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(field), "{extra:?}: {err}");
    }
    // A key that is not numeric, and one that does not exist.
    let (code, _, err) = run(&[
        "curve", "--model", "sdof", "--kind", "fold", "--param2", "model", "--from2", "0", "--to2",
        "1", "--start", "0.5",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("param2") && err.contains("numeric"), "{err}");
    let (code, _, err) = run(&[
        "curve",
        "--model",
        "sdof",
        "--kind",
        "fold",
        "--param2",
        "sdof.nope",
        "--from2",
        "0",
        "--to2",
        "1",
        "--start",
        "0.5",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sdof.nope"), "{err}");
    // --switch out of range.
    let (code, _, err) = run(&[
        "continue", "--model", "sdof", "--from", "4.4", "--to", "4.8", "--switch", "9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("switch"), "{err}");
    // No flip near 0.5 on the non-impacting branch: a numerical failure with its cause (any
    // non-zero exit code).
    let (code, _, err) = run(&[
        "curve",
        "--model",
        "sdof",
        "--kind",
        "flip",
        "--param2",
        "sdof.beta",
        "--from2",
        "0.5",
        "--to2",
        "0.2",
        "--start",
        "0.5",
        "--search",
        "0.1",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no flip point within start 0.5 +- 0.1"),
        "{err}"
    );
}

/// Every scene of validation/continuation/ runs (in a scratch directory, its figure asked for
/// with `--svg`: the scenes name no output) and writes its SVG; the flip cascade prints its
/// three ratios.
#[test]
fn continuation_scenes_run_and_write_their_figures() {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = std::env::temp_dir().join(format!("vi-cont-scenes-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut n = 0;
    for e in std::fs::read_dir(repo.join("validation/continuation")).unwrap() {
        let path = e.unwrap().path();
        let svg = tmp.join("figure.svg");
        let _ = std::fs::remove_file(&svg);
        let o = Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
            .arg("run")
            .arg(&path)
            .arg("--svg")
            .arg(&svg)
            .current_dir(&tmp)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{path:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            std::fs::read_to_string(&svg).unwrap().starts_with("<svg"),
            "{path:?}: no SVG"
        );
        if path.ends_with("sdof_flip_cascade.json") {
            assert_eq!(out.matches("    ratio ").count(), 3, "{out}");
        }
        n += 1;
    }
    assert_eq!(n, 6);
    let _ = std::fs::remove_dir_all(&tmp);
}
