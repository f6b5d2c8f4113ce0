//! The figure commands through the binary: bad input to `diagram`, `merge`, `trajectory`, `psd`
//! and `run` exits with code 2, names the option (or scene key) on stderr, and writes no output
//! file and nothing on stdout; plus positive runs that write SVG and CSV, shard and merge.

use crate::support::cli;

use cli::{assert_rejected, p, run, temp_dir, w};
use std::path::PathBuf;

/// A table of rejected command lines and the substrings stderr must contain.
type Cases = Vec<(Vec<String>, Vec<&'static str>)>;

/// The output files every rejected figure command names; none may exist afterwards.
struct Outs {
    svg: PathBuf,
    csv: PathBuf,
    out: PathBuf,
}

impl Outs {
    /// `cmd`, then `--svg` and `--csv` to the outputs, then `a`.
    fn outs(&self, cmd: &str, a: Vec<String>) -> Vec<String> {
        let mut v = w(cmd);
        v.extend(["--svg".into(), p(&self.svg), "--csv".into(), p(&self.csv)]);
        v.extend(a);
        v
    }

    /// `diagram --transient 2` with the outputs, `a`, `--out` and `--quiet`.
    fn diagram(&self, a: Vec<String>) -> Vec<String> {
        let mut v = self.outs("diagram --transient 2", a);
        v.extend(["--out".into(), p(&self.out), "--quiet".into()]);
        v
    }

    fn traj(&self, a: Vec<String>) -> Vec<String> {
        self.outs("trajectory", a)
    }

    fn psd(&self, a: Vec<String>) -> Vec<String> {
        self.outs("psd", a)
    }
}

/// Bad `diagram` input: an `--initial` file that is missing (`no_file`) or of the wrong length
/// (`short`), out-of-range options, a bad parameter, and an SVG into `missing_dir`.
fn diagram_cases(o: &Outs, no_file: &str, short: &str, missing_dir: &str) -> Cases {
    vec![
        (
            o.diagram(
                [
                    w("--from 6 --to 7 --steps 3 --initial"),
                    vec![no_file.to_string()],
                ]
                .concat(),
            ),
            vec!["--initial", "none.json"],
        ),
        (
            o.diagram(
                [
                    w("--from 6 --to 7 --steps 3 --initial"),
                    vec![short.to_string()],
                ]
                .concat(),
            ),
            vec!["`initial.x`", "length 10"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 0")),
            vec!["`steps`", "1..=1000000"],
        ),
        (
            o.diagram(w("--from 0 --to 7 --steps 3")),
            vec!["`from`", "a finite number > 0"],
        ),
        (
            o.diagram(w("--from 6 --to nan --steps 3")),
            vec!["`to`", "a finite number"],
        ),
        (
            o.diagram(w("--from 6 --to 6 --steps 3")),
            vec!["`to`", "!= from"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 3 --keep 0")),
            vec!["`keep`", "1..=100000"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 3 --shard 4/3")),
            vec!["`shard`", "K/N"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 3 --shard x")),
            vec!["`shard`", "K/N"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 3 --threads 0")),
            vec!["`threads`", "1..=16"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps -2")),
            vec!["`--steps`", "allowed an integer in 1..=1e6"],
        ),
        (
            o.diagram(w("--param contact.gap1 --from 1 --to 1.2 --steps 3")),
            vec!["`omega`", "needed when param = contact.gap1"],
        ),
        (
            // Gaps are allowed in [-1e6, 1e6] (<= 0: a preload).
            o.diagram(w(
                "--param contact.gap1 --omega 6.5 --from -2e6 --to 1.2 --steps 3",
            )),
            vec!["`from`", "contact.gap1"],
        ),
        (
            o.diagram(w("--param no.such --omega 6.5 --from 1 --to 1.2 --steps 3")),
            vec!["unknown key `no.such`"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 3 --section space")),
            vec!["--section", "impact"],
        ),
        (
            o.diagram(w("--from 6 --to 7 --steps 3 --set contact.gap1=2e6")),
            vec!["`contact.gap1`", "[-1e6, 1e6]"],
        ),
        (
            [
                w("diagram --from 6 --to 7 --steps 2 --svg"),
                vec![missing_dir.to_string()],
            ]
            .concat(),
            vec!["no-such-dir", "cannot write"],
        ),
    ]
}

/// Bad `trajectory` input, and a CSV into `missing_dir`.
fn trajectory_cases(o: &Outs, missing_dir: &str) -> Cases {
    vec![
        (
            o.traj(w("--omega 0 --periods 2")),
            vec!["`omega`", "a finite number > 0"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 0")),
            vec!["`periods`", "1..=1000000"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 2 --samples-per-period 0")),
            vec!["`samples_per_period`", "1..=100000"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 2 --window 1,0,0,1")),
            vec!["--window", "h0 < h1"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 2 --window a,b")),
            vec!["--window", "four finite numbers"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 2 --values 1.2")),
            vec!["`values`", "unless param is given"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 2 --param contact.gap1")),
            vec!["`values`", "1 to 16 values"],
        ),
        (
            o.traj(w(
                "--omega 6.5 --omega 6.6 --periods 2 --param contact.gap1 --values 1.2",
            )),
            vec!["`omega`", "exactly one"],
        ),
        (
            o.traj(w(
                "--omega 6.5 --periods 2 --param contact.gap1 --values 2e6",
            )),
            vec!["`values`", "contact.gap1"],
        ),
        (
            o.traj(w("--omega 6.5 --periods 2 --plot polar")),
            vec!["--plot", "phase"],
        ),
        (o.traj(w("--periods 2")), vec!["--omega"]),
        (
            [
                w("trajectory --omega 6.5 --periods 2 --csv"),
                vec![missing_dir.to_string()],
            ]
            .concat(),
            vec!["no-such-dir", "cannot write"],
        ),
    ]
}

/// Bad `psd` input.
fn psd_cases(o: &Outs) -> Cases {
    vec![
        (
            o.psd(w("--omega -1 --periods 8")),
            vec!["`omega`", "a finite number > 0"],
        ),
        (
            o.psd(w("--omega 6.5 --periods 3")),
            vec!["`periods`", "4..=1000000"],
        ),
        (
            o.psd(w("--omega 6.5 --periods 8 --samples-per-period 1")),
            vec!["`samples_per_period`", "2..=4096"],
        ),
        (
            o.psd(w("--omega 6.5 --periods 8 --max-frequency 0")),
            vec!["`max_frequency`", "a finite number > 0"],
        ),
        (
            o.psd(w("--omega 6.5 --periods 8 --set beam.elements=0")),
            vec!["`beam.elements`", "1..=256"],
        ),
    ]
}

/// Every rejected case: exit 2, `error:` and each expected substring on stderr, empty stdout,
/// and none of the output paths exists afterwards.
#[test]
fn bad_input_to_figure_commands_exits_2_naming_the_option() {
    let dir = temp_dir("bad");
    let o = Outs {
        svg: dir.join("out.svg"),
        csv: dir.join("out.csv"),
        out: dir.join("out.json"),
    };
    let missing_dir = p(&dir.join("no-such-dir").join("f.svg"));
    let short = dir.join("short.json");
    std::fs::write(&short, r#"{"x": [0.0], "v": [0.0]}"#).expect("write short.json");
    let (short, no_file) = (p(&short), p(&dir.join("none.json")));
    let cases = [
        diagram_cases(&o, &no_file, &short, &missing_dir),
        trajectory_cases(&o, &missing_dir),
        psd_cases(&o),
    ]
    .concat();
    for (args, expect) in &cases {
        assert_rejected(args, expect, &[&o.svg, &o.csv, &o.out]);
    }
}

/// Scenes with figure tasks: a bad value names its key, `run --svg` on a task without a figure
/// is refused, and nothing is written.
#[test]
fn bad_scenes_and_run_overrides() {
    let dir = temp_dir("scenes");
    let svg = dir.join("s.svg");
    let write = |name: &str, text: &str| {
        let f = dir.join(name);
        std::fs::write(&f, text).expect("write scene");
        p(&f)
    };
    let cases: Vec<(String, Vec<String>, Vec<&str>)> = vec![
        (
            write(
                "a.json",
                r#"{"task": {"kind": "diagram", "from": 6, "to": 7, "steps": 0}}"#,
            ),
            vec![],
            vec!["`steps`"],
        ),
        (
            write(
                "b.json",
                r#"{"task": {"kind": "trajectory", "omega": [], "periods": 2}}"#,
            ),
            vec![],
            vec!["`omega`", "1 to 16"],
        ),
        (
            write(
                "c.json",
                r#"{"task": {"kind": "psd", "omega": 6.5, "periods": 8, "window": 1}}"#,
            ),
            vec![],
            vec!["unknown field `window`"],
        ),
        (
            write(
                "d.json",
                r#"{"task": {"kind": "trajectory", "omega": [6.5], "periods": 2, "window": [0, 1, 1, 0]}}"#,
            ),
            vec![],
            vec!["`window`"],
        ),
        (
            write("e.json", r#"{"task": {"kind": "modes"}}"#),
            vec!["--svg".into(), p(&svg)],
            vec!["--svg", "not for a `modes` task"],
        ),
    ];
    for (scene, extra, expect) in &cases {
        let mut args = vec!["run".to_string(), scene.clone()];
        args.extend(extra.iter().cloned());
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{scene}: {err}");
        for e in expect {
            assert!(err.contains(e), "{scene}: stderr lacks {e:?}: {err}");
        }
        assert!(o.stdout.is_empty());
        assert!(!svg.exists());
    }
}

/// `diagram --shard` twice then `merge` gives the same document as the whole sweep; merging a
/// shard set with one missing, or twice the same shard, exits 2 and writes nothing.
#[test]
fn shard_and_merge_through_the_binary() {
    let dir = temp_dir("merge");
    let base = w("diagram --from 6.4 --to 6.8 --steps 5 --transient 30 --keep 10 --quiet");
    let go = |extra: &[String]| {
        let mut a = base.clone();
        a.extend(extra.iter().cloned());
        let o = run(&a);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let whole = dir.join("whole.json");
    go(&[
        String::from("--out"),
        p(&whole),
        "--threads".into(),
        "2".into(),
    ]);
    let parts: Vec<PathBuf> = (1..=2).map(|k| dir.join(format!("s{k}.json"))).collect();
    for (k, f) in parts.iter().enumerate() {
        go(&[
            String::from("--out"),
            p(f),
            "--shard".into(),
            format!("{}/2", k + 1),
        ]);
    }
    let merged = dir.join("merged.json");
    let svg = dir.join("merged.svg");
    let o = run(&[
        w("merge"),
        vec![p(&parts[1]), p(&parts[0])],
        w("--out"),
        vec![p(&merged)],
        w("--svg"),
        vec![p(&svg)],
    ]
    .concat());
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(&merged).expect("merged"),
        std::fs::read(&whole).expect("whole")
    );
    assert!(std::fs::read_to_string(&svg)
        .expect("svg")
        .starts_with("<svg"));

    let bad = dir.join("bad.json");
    for files in [
        vec![p(&parts[0])],
        vec![p(&parts[0]), p(&parts[0])],
        vec![p(&parts[0]), p(&dir.join("none.json"))],
    ] {
        let o = run(&[w("merge"), files.clone(), w("--out"), vec![p(&bad)]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{files:?}: {err}");
        assert!(err.contains("merge") || err.contains("none.json"), "{err}");
        assert!(!bad.exists());
    }
}

/// Positive runs: trajectory (two omegas, zoom window) and psd write SVG and CSV.
#[test]
fn trajectory_and_psd_write_svg_and_csv() {
    let dir = temp_dir("ok");
    let (svg, csv) = (dir.join("t.svg"), dir.join("t.csv"));
    let o = run(&[
        w("trajectory --omega 6.505 --omega 6.51 --periods 2 --transient 20 --window 0.9,1.1,-60,60 --svg"),
        vec![p(&svg), "--csv".into(), p(&csv)],
    ]
    .concat());
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("<svg"));
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert!(text.starts_with("curve,omega,value,tau,x,v,kinetic,strain,contact,load\n"));
    assert!(text.lines().count() > 2 * 2 * 200);
    let (svg, csv) = (dir.join("p.svg"), dir.join("p.csv"));
    let o = run(&[
        w("psd --omega 6.505 --periods 64 --transient 50 --json --svg"),
        vec![p(&svg), "--csv".into(), p(&csv)],
    ]
    .concat());
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    // Period-one motion: the largest peak is the forcing frequency (bin width omega / 64).
    let f = r["peaks"][0]["over_omega"].as_f64().expect("peak");
    assert!((f - 1.0).abs() < 1.0 / 64.0, "peak at {f} omega");
    let (ms, int) = (
        r["mean_square"].as_f64().expect("ms"),
        r["integrated"].as_f64().expect("int"),
    );
    assert!((ms - int).abs() < 1e-9 * ms);
    assert!(std::fs::read_to_string(&csv)
        .expect("csv")
        .starts_with("frequency,psd\n"));
}

/// `diagram --initial FILE` with the `final` state of a `trajectory --json` run on the stable
/// period-one orbit at 6.3 (1000 periods from rest, contraction 0.972 per period): the sweep
/// keeps that orbit's impact velocity from the first iterate on, and the data document records
/// the state.
#[test]
fn diagram_starts_from_an_initial_file() {
    let dir = temp_dir("initial");
    let o = run(&w(
        "trajectory --omega 6.3 --periods 1 --transient 1000 --json",
    ));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let v_orbit = r["curves"][0]["section_velocities"][0].as_f64().expect("v");
    let state = dir.join("state.json");
    std::fs::write(&state, r["curves"][0]["final"].to_string()).expect("write state");
    let sweep = |init: bool| {
        let mut a =
            w("diagram --from 6.3 --to 6.3 --steps 1 --transient 0 --keep 5 --quiet --json");
        if init {
            a.extend(["--initial".into(), p(&state)]);
        }
        let o = run(&a);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&o.stdout).expect("diagram json")
    };
    let d = sweep(true);
    for v in d["points"][0]["v"].as_array().expect("v") {
        let v = v.as_f64().expect("number");
        assert!((v - v_orbit).abs() < 1e-8 * v_orbit, "{v} vs {v_orbit}");
    }
    assert!(d["sweep"]["initial"]["x"].is_array());
    let rest = sweep(false);
    assert!(rest["sweep"].get("initial").is_none());
    let v_rest = rest["points"][0]["v"][0].as_f64().expect("v");
    assert!((v_rest - v_orbit).abs() > 1.0, "{v_rest} vs {v_orbit}");
}
