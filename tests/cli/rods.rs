//! The full-length fuel rod of `validation/rods/pwr17x17.json` (pinned ends, six spacer grids
//! with preloaded springs and dimples, gravity; 14 elements) through the binary: `orbit`,
//! `continue`, `random` and `wear` each finish with exit 0 and sane output (finite numbers, the
//! expected fields), and `simulate --json` reports the energies of its end state. A smoke test:
//! the numbers are the subject of no assertion beyond finiteness and signs.

use crate::support::cli::{run, temp_dir, write};
use serde_json::Value;

/// The scene with its task replaced by `task`, as a file in `dir`.
fn scene(dir: &std::path::Path, name: &str, task: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/validation/rods/pwr17x17.json");
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    s["task"] = serde_json::from_str(task).unwrap();
    write(dir, name, &s.to_string())
}

/// Run the binary with `args`, asserting exit 0 (the stderr shown otherwise).
fn run_ok(args: &[&str]) -> std::process::Output {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Run `run FILE --json --quiet` and return the document, asserting exit 0 and no NaN / inf.
fn json_of(file: &str) -> Value {
    let out = run(&["run", file, "--json", "--quiet"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{file}: {stderr}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        !text.contains("NaN") && !text.contains("inf"),
        "{file}: {text}"
    );
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}: {text}"))
}

#[test]
fn the_fuel_rod_scene_runs_orbit_continuation_random_and_wear() {
    let dir = temp_dir("rods_smoke");
    let orbit = json_of(&scene(
        &dir,
        "orbit.json",
        r#"{"kind": "orbit", "omega": 1.8, "transient": 300, "section": "time"}"#,
    ));
    assert!(
        orbit["multipliers"]
            .as_array()
            .is_some_and(|m| !m.is_empty()),
        "{orbit}"
    );
    let cont = json_of(&scene(
        &dir,
        "continue.json",
        r#"{"kind": "continue", "param": "omega", "from": 1.8, "to": 1.79, "step": 0.005,
            "section": "time", "transient": 300}"#,
    ));
    assert!(
        cont["points"].as_array().is_some_and(|p| p.len() >= 2),
        "{cont}"
    );
    let random = json_of(&scene(
        &dir,
        "random.json",
        r#"{"kind": "random", "spectrum": {"kind": "band", "lo": 0.5, "hi": 2.0, "rms": 0.3},
            "seed": 1, "batch_factor": 5, "points_per_period": 8}"#,
    ));
    let faces = random["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 12, "six grids, two faces each");
    assert!(
        faces.iter().any(|f| f["impacts"].as_u64().unwrap() > 0),
        "{random}"
    );
    let wear = json_of(&scene(
        &dir,
        "wear.json",
        r#"{"kind": "wear", "omega": 1.8, "to_gap": 0.6, "step": 0.05, "transient": 300,
            "face": "1-"}"#,
    ));
    assert!(wear.is_object(), "{wear}");
    let sim = json_of(&scene(
        &dir,
        "simulate.json",
        r#"{"kind": "simulate", "omega": 1.8, "periods": 20}"#,
    ));
    let e = &sim["energy"];
    let total = e["total"].as_f64().unwrap();
    let parts = ["kinetic", "strain", "contact", "load"].map(|k| e[k].as_f64().unwrap());
    assert!(parts[0] >= 0.0 && parts[1] > 0.0 && parts[2] >= 0.0, "{e}");
    // Gravity pulls towards the negative faces: its potential -f_c^T x is negative at the sag.
    assert!(parts[3] < 0.0, "{e}");
    // `total` is the same four-term sum, rounded in JSON's shortest round-trip form: equal to
    // a few ulps.
    assert!((parts.iter().sum::<f64>() - total).abs() <= 1e-12 * total.abs().max(1.0));
    // 28 dofs, less the two pinned deflections.
    assert_eq!(sim["final"]["x"].as_array().unwrap().len(), 28);
}

/// The energy columns of `trajectory --csv`: on a rod hanging at its static equilibrium
/// (gravity, no harmonic force, from rest; no stop below, which the sag would reach) nothing
/// moves, so every sample has no kinetic (below 1e-20: the round-off velocities of the
/// rest state, 1e-14, give 1e-28) or contact energy and, `K x = f_c` being linear, the
/// load's potential `-f_c^T x` is exactly `-2` times the strain energy `x^T K x / 2` (to round-off of the solve: 1e-12 relative);
/// on the paper's forced rod the columns are finite, the kinetic and contact energy positive
/// somewhere (impacts).
#[test]
fn trajectory_csv_carries_the_energies_of_each_sample() {
    let dir = temp_dir("trajectory_energies");
    let csv = dir.join("hang.csv");
    run_ok(&[
        "trajectory",
        "--omega",
        "6.5",
        "--periods",
        "2",
        "--samples-per-period",
        "20",
        "--set",
        "gravity=-9.81",
        "--set",
        "force.amplitude=0",
        "--set",
        "contact.gap2=none",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let rows = energy_rows(&csv);
    assert!(rows.len() > 40, "{} rows", rows.len());
    for [kinetic, strain, contact, load] in rows {
        assert!(
            kinetic.abs() < 1e-20 && contact == 0.0,
            "{kinetic} {contact}"
        );
        assert!(strain > 0.0, "the rod sags: {strain}");
        assert!(
            (load + 2.0 * strain).abs() < 1e-12 * strain,
            "{load} {strain}"
        );
    }
    let csv = dir.join("paper.csv");
    let out = run(&[
        "trajectory",
        "--omega",
        "6.505",
        "--periods",
        "3",
        "--transient",
        "100",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let rows = energy_rows(&csv);
    assert!(rows.iter().flatten().all(|e| e.is_finite()));
    assert!(rows.iter().any(|r| r[0] > 0.0) && rows.iter().any(|r| r[2] > 0.0));
    assert!(rows
        .iter()
        .all(|r| r[0] >= 0.0 && r[1] >= 0.0 && r[2] >= 0.0));
}

/// The `kinetic,strain,contact,load` columns of a trajectory CSV.
fn energy_rows(csv: &std::path::Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("curve,omega,value,tau,x,v,kinetic,strain,contact,load")
    );
    lines
        .map(|l| {
            let c: Vec<f64> = l.split(',').skip(6).map(|x| x.parse().unwrap()).collect();
            [c[0], c[1], c[2], c[3]]
        })
        .collect()
}

/// `reduction.modes` from the command line: a reduced run's state is `q` (the site's deflection
/// and the modal amplitudes), past the range the key and the range are named, and a node past
/// the beam is refused as on the full model (docs/supports.md, "Modal reduction").
#[test]
fn a_reduced_rod_runs_and_refuses_what_it_has_not() {
    let base = "--omega 6.5 --periods 3 --set beam.elements=16 --set contact.node=16";
    let args = |extra: &str| -> Vec<String> {
        format!("{base} {extra}")
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    let mut sim = vec!["simulate".to_string(), "--json".into()];
    sim.extend(args("--set reduction.modes=8"));
    let out = run(&sim.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(out.status.code(), Some(0));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["final"]["x"].as_array().unwrap().len(), 1 + 8, "{doc}");
    let mut bad = vec!["simulate".to_string()];
    bad.extend(args("--set reduction.modes=34"));
    let out = run(&bad.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("reduction.modes") && err.contains("0..=33"),
        "{err}"
    );
    let mut node = vec!["trajectory".to_string()];
    node.extend(args("--set reduction.modes=8 --node 17"));
    let out = run(&node.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("node") && err.contains("0..=16"), "{err}");
}

/// The `x`, `v` columns of a trajectory CSV written for `node` of the 16-element beam with its
/// site at the tip, periods 400-402 from rest at omega = 4 (a periodic orbit), `modes` kept.
fn node_columns(dir: &std::path::Path, node: usize, modes: usize) -> (Vec<f64>, Vec<f64>) {
    let csv = dir.join(format!("node{node}_m{modes}.csv"));
    run_ok(&[
        "trajectory",
        "--omega",
        "4",
        "--transient",
        "400",
        "--periods",
        "2",
        "--samples-per-period",
        "50",
        "--set",
        "beam.elements=16",
        "--set",
        "contact.node=16",
        "--set",
        &format!("reduction.modes={modes}"),
        "--node",
        &node.to_string(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .skip(4)
                .take(2)
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect();
    (
        rows.iter().map(|r| r[0]).collect(),
        rows.iter().map(|r| r[1]).collect(),
    )
}

/// The largest difference of `b` from `a`, relative to the largest `|a|`.
fn relative_gap(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(
        a.len(),
        b.len(),
        "the runs have the same samples and switches"
    );
    let top = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / top
}

/// A node without a site on a reduced beam is read in physical coordinates (its row of the
/// Craig-Bampton basis times `q`): its deflection and velocity converge to the full model's as
/// the modes grow, and with every mode kept (the full model in other coordinates) agree to the
/// exact integrator's own error level kappa = eps (w_max / w_1)^2.
#[test]
fn a_reduced_rods_node_without_a_site_converges_to_the_full_models() {
    let dir = temp_dir("reduced_node");
    let (x0, v0) = node_columns(&dir, 8, 0);
    let mut table = Vec::new();
    // Measured (x, v): 1.7e-2 6.7e-2 (m = 4), 1.8e-3 3.0e-3 (8), 6.1e-5 9.2e-5 (16),
    // 1.0e-11 1.3e-11 (33, all; 1.9e-8 2.2e-8 = 3.1 and 3.6 kappa before every row of A_s was
    // balanced, integrate::tables).
    for m in [4, 8, 16, 33] {
        let (x, v) = node_columns(&dir, 8, m);
        table.push((m, relative_gap(&x0, &x), relative_gap(&v0, &v)));
    }
    let shown = format!("{table:?}");
    println!("(m, x, v): {shown}");
    for w in table.windows(2) {
        assert!(w[1].1 < w[0].1 && w[1].2 < w[0].2, "not monotone: {shown}");
    }
    let mut cfg = vibroimpact::model::ModelConfig::default();
    vibroimpact::scene::apply_sets(&mut cfg, &["beam.elements=16", "contact.node=16"]).unwrap();
    let full = cfg.build().unwrap();
    let w = vibroimpact::model::modes::eigenfrequencies(&full.mass, &full.stiffness).unwrap();
    let kappa = f64::EPSILON * (w[w.len() - 1] / w[0]).powi(2);
    let (_, ex, ev) = table[table.len() - 1];
    assert!(
        ex < 10.0 * kappa && ev < 10.0 * kappa,
        "kappa {kappa:e}: {shown}"
    );
    // The tip is site 0, coordinate 0 of q: read as before, the same column as the full
    // model's to the reduction's error.
    let (xt, _) = node_columns(&dir, 16, 33);
    let (xt0, _) = node_columns(&dir, 16, 0);
    assert!(relative_gap(&xt0, &xt) < 10.0 * kappa, "tip: {shown}");
}

/// The scene's own task, as its README runs it: the period-one orbit at omega = 1.8 on the
/// stroboscopic section (it once named the impact section, where Newton fails from the
/// transient, so the documented command exited 3).
#[test]
fn the_fuel_rod_scene_as_committed_finds_its_orbit() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/validation/rods/pwr17x17.json");
    let doc = json_of(path);
    assert!(
        doc["multipliers"].as_array().is_some_and(|m| m.len() > 2),
        "{doc}"
    );
}

/// `base.fixed_stops` from the command line and from a scene give the same model and the same
/// run; `export` writes the base's sine load `base_sin = -a C r` (the s.d.o.f.: `C = 2 zeta`,
/// `r = 1`) and the moving spring's pull `a k1` added to the cosine load (docs/supports.md,
/// "Stops fixed in space").
#[test]
fn fixed_stops_from_a_scene_or_the_command_line_are_one_model() {
    let dir = temp_dir("fixed_stops");
    let sets = [
        "--model",
        "sdof",
        "--set",
        "base.amplitude=0.3",
        "--set",
        "base.fixed_stops=true",
    ];
    let mut sim = vec!["simulate", "--omega", "1.3", "--periods", "20", "--json"];
    sim.extend(sets);
    let by_set = run(&sim);
    assert_eq!(by_set.status.code(), Some(0));
    let scene = write(
        &dir,
        "fixed.json",
        r#"{"model": {"model": "sdof", "base": {"amplitude": 0.3, "fixed_stops": true}},
            "task": {"kind": "simulate", "omega": 1.3, "periods": 20}}"#,
    );
    let by_scene = run_ok(&["run", &scene, "--json"]);
    let (a, b): (Value, Value) = (
        serde_json::from_slice(&by_set.stdout).unwrap(),
        serde_json::from_slice(&by_scene.stdout).unwrap(),
    );
    assert_eq!(a["final"], b["final"]);
    assert_eq!(a["events"], b["events"]);
    // The same run with the stops moving with the base is another motion.
    let mut moving = vec!["simulate", "--omega", "1.3", "--periods", "20", "--json"];
    moving.extend(&sets[..4]);
    let m: Value = serde_json::from_slice(&run(&moving).stdout).unwrap();
    assert_ne!(m["final"], a["final"]);
    let mut export = vec!["export", "--json"];
    export.extend(sets);
    let doc: Value = serde_json::from_slice(&run(&export).stdout).unwrap();
    let mut plain = vec!["export", "--json"];
    plain.extend(&sets[..4]);
    let base: Value = serde_json::from_slice(&run(&plain).stdout).unwrap();
    let c = doc["damping"][0][0].as_f64().unwrap();
    let k = doc["stiffness"][0][0].as_f64().unwrap();
    assert_eq!(doc["base_sin"][0].as_f64(), Some(-0.3 * c), "{doc}");
    assert!(base.get("base_sin").is_none(), "{base}");
    let f = |d: &Value| d["force"][0].as_f64().unwrap();
    assert!((f(&doc) - f(&base) - 0.3 * k).abs() < 1e-12, "{doc} {base}");
    assert_eq!(doc["base"][0].as_f64(), Some(0.0));
}

/// `random --band 1,8 --rms 1 --batch-factor 5 --json` with `extra` arguments: its JSON, the
/// contact node's RMS interval and its linear reference.
fn random_band_1_8(extra: &[&str]) -> (Value, (f64, f64), f64) {
    let mut args = vec![
        "random",
        "--band",
        "1,8",
        "--rms",
        "1",
        "--batch-factor",
        "5",
    ];
    args.push("--json");
    args.extend(extra);
    let v: Value = serde_json::from_slice(&run_ok(&args).stdout).unwrap();
    let rms = &v["rms"][v["contact_dof"].as_u64().unwrap() as usize];
    let interval = (rms["lo"].as_f64().unwrap(), rms["hi"].as_f64().unwrap());
    let lin = v["linear_rms_contact"].as_f64().unwrap();
    (v, interval, lin)
}

/// The spectrum of [`random_band_1_8`].
fn band_1_8() -> vibroimpact::random::Spectrum {
    vibroimpact::random::Spectrum::Band {
        lo: 1.0,
        hi: 8.0,
        rms: 1.0,
    }
}

/// `random` with the stops fixed in space under a base amplitude runs (the base's displacement
/// synthesized with the load, docs/supports.md "Stops fixed in space"): its linear reference is
/// the library's `linear_variance` of the absolute model, and a run too weak to reach a stop
/// has the contact node's RMS interval around it; a band from 0 is refused (exit 2, the key
/// named, no file written).
#[test]
fn random_runs_with_the_stops_fixed_in_space() {
    let dir = temp_dir("random_fixed_stops");
    let sets = [
        "--set",
        "base.amplitude=1e-3",
        "--set",
        "base.fixed_stops=true",
        "--set",
        "force.amplitude=0",
    ];
    let mut extra = vec!["--transient-factor", "1"];
    extra.extend(sets);
    let (_, (lo, hi), reported) = random_band_1_8(&extra);
    let mut cfg = vibroimpact::model::ModelConfig::default();
    cfg.base.amplitude = 1e-3;
    cfg.base.fixed_stops = true;
    cfg.force.amplitude = 0.0;
    let sys = cfg.build().unwrap();
    let c = sys.sites[0].dof;
    let lin = vibroimpact::random::linear_variance(&sys, &band_1_8(), c, 100_000)
        .unwrap()
        .sqrt();
    assert!((reported / lin - 1.0).abs() < 1e-9, "{reported} vs {lin}");
    assert!(lo <= lin && lin <= hi, "[{lo}, {hi}] around {lin}");
    let csv = dir.join("h.csv");
    let mut zero = vec!["random", "--band", "0,8", "--rms", "1", "--csv"];
    let csv_s = csv.to_string_lossy().into_owned();
    zero.push(&csv_s);
    zero.extend(sets);
    let bad = run(&zero);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("`spectrum.lo`"), "{err}");
    assert!(!csv.exists(), "no output file");
}

/// Under a constant load the run's RMS is about the undeformed axis, so `random`'s linear
/// reference is the static deflection and the fluctuation about it together: on a clamped
/// 16-element rod sagging under its weight (no stop reached) it lies in the run's interval, and
/// it is `sqrt(sigma^2 + x_rest^2)` with the library's variance about the rest state.
#[test]
fn the_linear_reference_under_gravity_includes_the_static_deflection() {
    let sets = [
        "--set",
        "beam.elements=16",
        "--set",
        "contact.node=16",
        "--set",
        "beam.end0=clamped",
        "--set",
        "gravity=-0.01",
        "--set",
        "base.amplitude=1e-3",
        "--set",
        "force.amplitude=0",
    ];
    let (v, (lo, hi), lin) = random_band_1_8(&sets);
    let c = v["contact_dof"].as_u64().unwrap() as usize;
    assert_eq!(v["faces"][0]["impacts"], 0, "no stop reached");
    assert!(lo <= lin && lin <= hi, "[{lo}, {hi}] around {lin}");
    let mut cfg = vibroimpact::model::ModelConfig::default();
    cfg.beam.elements = 16;
    cfg.contact.node = 16;
    cfg.beam.end0 = vibroimpact::model::End::Clamped;
    cfg.gravity = -0.01;
    cfg.base.amplitude = 1e-3;
    cfg.force.amplitude = 0.0;
    let sys = cfg.build().unwrap();
    let var = vibroimpact::random::linear_variance(&sys, &band_1_8(), c, 100_000).unwrap();
    let rest = sys.constant.as_ref().unwrap().rest[c];
    assert!(
        rest.abs() > 3.0 * var.sqrt(),
        "the sag dominates: {rest} vs {}",
        var.sqrt()
    );
    assert!(((var + rest * rest).sqrt() / lin - 1.0).abs() < 1e-12);
}
