//! Several supports on the command line, through the binary: a multi-site `simulate` equals the
//! library's `ExactIntegrator` bit for bit; `contact.gap1=none` gives no event on that face; a
//! preloaded s.d.o.f. at its static equilibrium prints no switch; every task runs a multi-site
//! model (one engine) and honours its keys; bad supports values exit 2 naming the key, with no
//! output file; the rows of docs/bad-input.md's "Supports keys" table hold; a scene's supports
//! equal the `--set` keys; `orbit` on a face and on a one-sided model. `continue` and `wear` on
//! several supports: `supports_continuation.rs`.

use std::process::Command;
use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::ModelConfig;
use vibroimpact::scene::apply_sets;

/// A fresh scratch directory under the system's temp dir (one per call).
pub(super) fn tmpdir() -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "vibroimpact-cli-supports-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
}

pub(super) fn run(args: &[&str], dir: &std::path::Path) -> (i32, String, String) {
    let o = bin().args(args).current_dir(dir).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn sets(keys: &[&str]) -> Vec<String> {
    keys.iter()
        .flat_map(|k| ["--set".to_string(), k.to_string()])
        .collect()
}

const TWO_SPAN: [&str; 5] = [
    "beam.elements=8",
    "contact.node=4",
    "contacts.1.node=8",
    "contacts.1.gap_pos=-0.1",
    "contacts.1.gap_neg=none",
];

#[test]
fn multi_site_simulate_equals_the_library_integrator() {
    let dir = tmpdir();
    let mut args: Vec<String> = ["simulate", "--omega", "6.5", "--periods", "4", "--json"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(sets(&TWO_SPAN));
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The library: the same keys, the exact integrator from rest to period 4.
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &TWO_SPAN).unwrap();
    let sup = cfg.build().unwrap();
    let mut m = ExactIntegrator::new(&sup, 6.5).unwrap();
    let mut st = State::at_rest(&sup);
    let mut lib = Vec::new();
    loop {
        match m.step(&mut st, Time::period_start(4)).unwrap() {
            Step::Contact(_) => lib.extend(m.events().iter().copied()),
            Step::Reached => break,
            Step::Internal => {}
        }
    }
    let ev = doc["events"].as_array().unwrap();
    assert!(lib.len() > 10, "{} switches", lib.len());
    assert_eq!(ev.len(), lib.len());
    for (j, l) in ev.iter().zip(&lib) {
        assert_eq!(j["tau"].as_f64().unwrap().to_bits(), l.tau.to_bits());
        assert_eq!(j["v"].as_f64().unwrap().to_bits(), l.v.to_bits());
        assert_eq!(j["site"].as_u64().unwrap() as usize, l.site());
        let side = if j["side"] == "pos" { '+' } else { '-' };
        assert_eq!(l.face.side.symbol(), side);
        assert_eq!(j["face"], format!("site {} {side}", l.site()));
    }
    let x: Vec<f64> = doc["final"]["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let n = sup.ndof();
    for (i, y) in st.y.as_slice()[..n].iter().enumerate() {
        assert_eq!(x[i].to_bits(), y.to_bits(), "final x[{i}]");
    }
    // Site 1 has no negative face: no event names it.
    assert!(ev.iter().all(|e| e["face"] != "site 1 -"));
    assert!(ev.iter().any(|e| e["face"] == "site 1 +"));
}

#[test]
fn no_stop_on_a_removed_face_and_newmark_runs() {
    let dir = tmpdir();
    for integ in ["exact", "newmark"] {
        let (code, out, err) = run(
            &[
                "simulate",
                "--omega",
                "6.505",
                "--periods",
                "20",
                "--json",
                "--integrator",
                integ,
                "--set",
                "contact.gap1=none",
            ],
            &dir,
        );
        assert_eq!(code, 0, "{err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        let ev = doc["events"].as_array().unwrap();
        assert!(ev.iter().all(|e| e["face"] != "site 0 +"), "{integ}");
        assert!(
            ev.iter().any(|e| e["face"] == "site 0 -"),
            "{integ}: the other face works"
        );
    }
}

#[test]
fn preloaded_sdof_at_its_static_equilibrium_prints_no_switch() {
    // Positive face preloaded by p = 0.2 (gap -0.2), stiffness ratio w^2 = 1.5 (k = 0.5),
    // unforced: equilibrium x* = -k p / (1 + k) inside the preload.
    let dir = tmpdir();
    let (k, p) = (0.5f64, 0.2f64);
    let xs = -k * p / (1.0 + k);
    std::fs::write(
        dir.join("rest.json"),
        format!("{{\"tau\": 0, \"x\": [{xs:e}], \"v\": [0]}}"),
    )
    .unwrap();
    let (code, out, err) = run(
        &[
            "simulate",
            "--model",
            "sdof",
            "--omega",
            "1",
            "--periods",
            "20",
            "--initial",
            "rest.json",
            "--set",
            "sdof.beta=0",
            "--set",
            "sdof.zeta=0",
            "--set",
            "contact.gap1=-0.2",
            "--set",
            "sdof.w2_1=1.5",
            "--set",
            "contact.gap2=none",
        ],
        &dir,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\n0 contact switches"), "{out}");
    let x: f64 = out
        .lines()
        .last()
        .unwrap()
        .split('[')
        .nth(1)
        .unwrap()
        .trim_end_matches(']')
        .parse()
        .unwrap();
    // The text prints 6 decimals (round6).
    assert!((x - xs).abs() < 1e-6, "{x} vs {xs}");
}

/// One engine: the tasks that used to refuse a multi-site model (`diagram`, `lyapunov`) run
/// it, and the site is not ignored (the results differ from the same mesh without it).
#[test]
fn other_tasks_run_a_multi_site_model_and_honour_its_keys() {
    let dir = tmpdir();
    let with = sets(&["beam.elements=8", "contacts.1.node=8"]);
    let without = sets(&["beam.elements=8"]);
    let task = |t: &[&str], s: &[String]| -> serde_json::Value {
        let mut a = t.to_vec();
        a.push("--json");
        a.extend(s.iter().map(String::as_str));
        json_of(&a, &dir)
    };
    let diagram = ["diagram", "--from", "6", "--to", "7", "--steps", "3"];
    let (d2, d1) = (task(&diagram, &with), task(&diagram, &without));
    assert_eq!(d2["sweep"]["model"]["contacts"][1]["node"], 8);
    assert!(d1["sweep"]["model"].get("contacts").is_none());
    assert_ne!(d2["sweep"]["model_hash"], d1["sweep"]["model_hash"]);
    assert_eq!(d2["points"].as_array().unwrap().len(), 3);
    assert_ne!(
        d2["points"], d1["points"],
        "the second site changes the diagram"
    );
    let lyapunov = ["lyapunov", "--omega", "6.515"];
    let exponent = |d: &serde_json::Value| f(&d["estimate"]["exponent"]);
    let (l2, l1) = (
        exponent(&task(&lyapunov, &with)),
        exponent(&task(&lyapunov, &without)),
    );
    assert!(l2.is_finite() && l1.is_finite());
    assert_ne!(l2, l1, "the second site changes the exponent");
    // contact.damping on the s.d.o.f. puts the dashpot 2 zeta k on its faces: not ignored.
    let sdof = ["lyapunov", "--model", "sdof", "--omega", "4.4"];
    let damped = exponent(&task(&sdof, &sets(&["contact.damping=true"])));
    let plain = exponent(&task(&sdof, &[]));
    assert!(damped.is_finite());
    assert_ne!(damped, plain, "contact.damping changes the s.d.o.f.");
}

#[test]
fn bad_supports_values_exit_2_naming_the_key_and_write_nothing() {
    let dir = tmpdir();
    for (keys, named) in [
        (vec!["contacts.1.node=9"], "contacts.1.node"),
        (vec!["contacts.1.node=3"], "contacts.1.node"),
        // Site 0 without any face: named by the shorthand key given.
        (
            vec!["contact.gap1=none", "contact.gap2=none"],
            "contact.gap1",
        ),
        (
            vec!["contacts.1.node=2", "contacts.1.gap_pos=nan"],
            "contacts.1.gap_pos",
        ),
        (vec!["contacts.3.node=2"], "contacts.3.node"),
        (vec!["contacts.1.height=2"], "contacts.1.height"),
        (vec!["contacts.1.stiffness=-1"], "contacts.1.stiffness"),
        (vec!["loads.0.amplitude=1"], "loads.0.amplitude"),
        (vec!["base.amplitude=inf"], "base.amplitude"),
        (vec!["model=sdof", "contacts.1.node=0"], "contacts.1.node"),
        (vec!["model=sdof", "sdof.w2_1=0.5"], "sdof.w2_1"),
    ] {
        let mut a = vec![
            "simulate",
            "--omega",
            "6.5",
            "--periods",
            "2",
            "--csv",
            "out.csv",
        ];
        let s = sets(&keys);
        a.extend(s.iter().map(String::as_str));
        let (code, out, err) = run(&a, &dir);
        assert_eq!(code, 2, "{keys:?}: {err}");
        assert!(out.is_empty());
        assert!(err.contains(&format!("`{named}`")), "{keys:?}: {err}");
        assert!(err.contains("allowed"), "{err}");
        assert!(!dir.join("out.csv").exists(), "{keys:?} wrote a file");
    }
}

/// The rows of docs/bad-input.md's "Supports keys" table: command, exit code and the
/// first stderr line as printed.
#[test]
fn the_documented_supports_rows_hold() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/bad-input.md")).unwrap();
    let sec = doc
        .split("## Supports keys")
        .nth(1)
        .expect("the section exists");
    let sec = sec.split("\n## ").next().unwrap();
    let dir = tmpdir();
    let mut n = 0;
    for row in sec.lines().filter(|l| l.starts_with("| `vibroimpact ")) {
        let cells: Vec<&str> = row.split(" | ").collect();
        let cmd = cells[0].trim_start_matches("| `").trim_end_matches('`');
        let code: i32 = cells[1].trim().parse().unwrap();
        let want = cells[2]
            .trim_end_matches(" |")
            .trim_start_matches("`` ")
            .trim_end_matches(" ``");
        let args = cmd.split_whitespace().skip(1).collect::<Vec<_>>();
        let (got, _, err) = run(&args, &dir);
        assert_eq!(got, code, "{cmd}: {err}");
        assert_eq!(err.lines().next().unwrap_or(""), want, "{cmd}");
        n += 1;
    }
    assert!(n >= 10, "{n} rows");
}

/// A scene's `model` object takes the supports keys (`contacts`, `loads`, a `"none"` shorthand
/// gap) and gives the run of the same `--set` keys, byte for byte.
#[test]
fn a_scene_with_supports_equals_the_set_keys() {
    let dir = tmpdir();
    std::fs::write(
        dir.join("sites.json"),
        r#"{"model": {"beam": {"elements": 8}, "contact": {"node": 4, "gap2": "none"},
            "contacts": [{}, {"node": 8, "gap_pos": -0.1, "gap_neg": null}],
            "loads": [{"node": 6, "amplitude": 1, "phase": 0.3}]},
            "task": {"kind": "simulate", "omega": 6.5, "periods": 3}}"#,
    )
    .unwrap();
    let (code, scene_out, err) = run(&["run", "sites.json", "--json"], &dir);
    assert_eq!(code, 0, "{err}");
    let mut a = vec!["simulate", "--omega", "6.5", "--periods", "3", "--json"];
    let s = sets(&[
        "beam.elements=8",
        "contact.node=4",
        "contact.gap2=none",
        "contacts.1.node=8",
        "contacts.1.gap_pos=-0.1",
        "contacts.1.gap_neg=none",
        "loads.1.node=6",
        "loads.1.amplitude=1",
        "loads.1.phase=0.3",
    ]);
    a.extend(s.iter().map(String::as_str));
    let (code, set_out, err) = run(&a, &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(scene_out, set_out);
    assert!(scene_out.contains("site 1 +") && !scene_out.contains("site 0 -"));
    // A bad site in a scene: exit 2 naming the key.
    std::fs::write(
        dir.join("bad.json"),
        r#"{"model": {"contacts": [{}, {"node": 9}]}, "task": {"kind": "simulate", "omega": 6.5, "periods": 3}}"#,
    )
    .unwrap();
    let (code, _, err) = run(&["run", "bad.json"], &dir);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`contacts.1.node`"), "{err}");
}

pub(super) fn json_of(args: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let (code, out, err) = run(args, dir);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// `orbit --face 0+` on the paper's model (the same engine on the impact section of face `0+`,
/// with the per-face report; the paper's rod names its faces `site 1` / `site 2`) finds the
/// orbit of the plain `orbit`: impact velocity and largest multiplier equal; `--face 0-` finds
/// its mirror half (the impact on the other face of the same symmetric orbit).
#[test]
fn orbit_on_a_face_equals_the_one_site_orbit() {
    let dir = tmpdir();
    let one = json_of(&["orbit", "--omega", "6.3", "--json"], &dir);
    let multi = json_of(&["orbit", "--omega", "6.3", "--face", "0+", "--json"], &dir);
    assert!(
        one.get("faces").is_none(),
        "the paper's report is unchanged"
    );
    assert_eq!(multi["section_label"], "impact:0+");
    let v1 = one["section_velocities"][0].as_f64().unwrap();
    let faces = multi["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 2);
    assert_eq!(faces[0]["face"], "site 1");
    assert_eq!(faces[1]["face"], "site 2");
    assert_eq!(faces[0]["impacts"], 1);
    let vm = faces[0]["velocities"][0].as_f64().unwrap();
    assert_eq!(v1, vm, "one-site {v1} vs multi-site {vm}");
    let r1 = one["spectral_radius"].as_f64().unwrap();
    let rm = multi["spectral_radius"].as_f64().unwrap();
    assert!((r1 - rm).abs() <= 1e-12, "{r1} vs {rm}");
    assert_eq!(multi["symmetric"], true);
    let neg = json_of(&["orbit", "--omega", "6.3", "--face", "0-", "--json"], &dir);
    assert_eq!(neg["section_label"], "impact:0-");
    let vn = neg["faces"][1]["velocities"][0].as_f64().unwrap();
    assert!((vn + v1).abs() <= 1e-9 * v1.abs(), "{vn} vs -{v1}");
    // The text names the section and the faces.
    let (code, out, err) = run(&["orbit", "--omega", "6.3", "--face", "0+"], &dir);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("orbit at omega = 6.3 on impact:0+ "),
        "{out}"
    );
    assert!(out.contains("\n  site 1: 1 impact(s) per orbit ["), "{out}");
    assert!(out.contains("\n  site 2: 1 impact(s) per orbit ["), "{out}");
}

/// A multi-site orbit is a fixed point of the flow: the library's `MultiExact`, started at the
/// printed start state, returns to it after the printed number of forcing periods (to the
/// Newton tolerance, 1e-9 relative, times the map's amplification); the faces' impact counts
/// agree; a one-sided model has no mirror twin (`--mirror` exit 2) and its orbit is not
/// symmetric (`false`; the text says the model is not mirror symmetric).
#[test]
fn multi_site_orbit_is_a_fixed_point_of_the_flow() {
    let dir = tmpdir();
    let keys = ["model=sdof", "contact.gap2=none"];
    // omega = 2: the orbit is the attractor (|mu| 0.98), so the transient from rest reaches it
    // whatever the round-off; at 3.0 it is a saddle found from a chaotic transient, which the
    // four-lane `exp`/`sincos` of `integrate::lanes` (other last bits) left where Newton does not
    // converge.
    let mut a = vec!["orbit", "--omega", "2.0", "--section", "time", "--json"];
    let s = sets(&keys);
    a.extend(s.iter().map(String::as_str));
    let doc = json_of(&a, &dir);
    assert_eq!(doc["symmetric"], false);
    assert_eq!(doc["section_label"], "time");
    assert_eq!(doc["faces"].as_array().unwrap().len(), 1);
    assert_eq!(doc["faces"][0]["face"], "site 0 +");
    let text_args: Vec<&str> = a.iter().copied().filter(|x| *x != "--json").collect();
    let (code, text, err) = run(&text_args, &dir);
    assert_eq!(code, 0, "{err}");
    assert!(
        text.contains("(the model is not mirror symmetric)"),
        "{text}"
    );
    assert!(text.contains("\n  site 0 +: "), "{text}");
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &keys).unwrap();
    let sup = cfg.build().unwrap();
    // The fixed point as printed (`state`, on Sigma_t: phase 0).
    assert_eq!(doc["state"]["phase"], 0.0);
    let x: Vec<f64> = doc["state"]["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let v: Vec<f64> = doc["state"]["v"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let n = doc["period"].as_u64().unwrap();
    let mut m = ExactIntegrator::new(&sup, 2.0).unwrap();
    let mut st = State::new(&sup, Time::period_start(0), &x, &v);
    let mut impacts = 0;
    loop {
        match m.step(&mut st, Time::period_start(n)).unwrap() {
            Step::Contact(_) => {
                impacts += m
                    .events()
                    .iter()
                    .filter(|e| e.kind == vibroimpact::integrate::EventKind::Enter)
                    .count()
            }
            Step::Reached => break,
            Step::Internal => {}
        }
    }
    let scale = x.iter().chain(&v).fold(1.0f64, |a, b| a.max(b.abs()));
    for i in 0..x.len() {
        assert!(
            (st.y[i] - x[i]).abs() <= 1e-8 * scale,
            "x[{i}] {} vs {}",
            st.y[i],
            x[i]
        );
        assert!((st.y[x.len() + i] - v[i]).abs() <= 1e-8 * scale, "v[{i}]");
    }
    assert_eq!(impacts as u64, doc["faces"][0]["impacts"].as_u64().unwrap());
    let mut a = vec!["orbit", "--omega", "2.0", "--mirror"];
    a.extend(s.iter().map(String::as_str));
    let (code, out, err) = run(&a, &dir);
    assert_eq!(code, 2, "{err}");
    assert!(
        out.is_empty() && err.contains("`mirror`") && err.contains("not mirror symmetric"),
        "{err}"
    );
}

/// A JSON number.
pub(super) fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}
