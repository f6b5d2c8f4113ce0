//! `vibroimpact montecarlo` and `merge` through the binary: a small study run whole and as 3
//! parts merged in another order (the merged document equal to the unsharded one byte for byte,
//! and the same report), the merge refusals (exit 2, the file named), the `--json` fields of
//! docs/scenes.md, the figures and the CSV, and bad input refused by name with nothing written.

use crate::support::cli;

use cli::{assert_rejected, p, run, s};

const STUDY: &str = "--band 0.2,8 --rms 0.015 --seed 4 --samples 9 --vary contact.gap1=normal:1,0.05 --vary contact.stiffness=lognormal:123750,0.1 --batch-factor 0.05 --transient-factor 0.5 --depth 0.1 --percentiles 5,50,95 --quiet";

fn mc(extra: &[&str]) -> std::process::Output {
    let mut a: Vec<String> = vec!["montecarlo".into()];
    a.extend(STUDY.split_whitespace().map(String::from));
    a.extend(extra.iter().map(|x| x.to_string()));
    run(&a)
}

fn ok(o: &std::process::Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn parts_merge_to_the_unsharded_run_and_refusals_name_the_file() {
    let d = cli::temp_dir("mc-parts");
    let whole = d.join("whole.json");
    let text_whole = ok(&mc(&["--out", &p(&whole)]));
    let part = |k: usize| d.join(format!("part-{k}.json"));
    for k in 1..=3 {
        let t = ok(&mc(&["--shard", &format!("{k}/3"), "--out", &p(&part(k))]));
        assert!(
            t.starts_with(&format!("montecarlo part {k}/3: 3 samples")),
            "{t}"
        );
    }
    let merged = d.join("merged.json");
    let svg = d.join("fig");
    let csv = d.join("m.csv");
    let text_merged = ok(&run(&s(&[
        "merge",
        &p(&part(3)),
        &p(&part(1)),
        &p(&part(2)),
        "--out",
        &p(&merged),
        "--svg",
        &p(&svg),
        "--csv",
        &p(&csv),
    ])));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    assert_eq!(text_merged, text_whole);
    for f in ["fig-work.svg", "fig-lifetime.svg"] {
        let t = std::fs::read_to_string(d.join(f)).unwrap();
        assert!(t.starts_with("<svg"), "{f}");
    }
    let c = std::fs::read_to_string(&csv).unwrap();
    assert!(c.starts_with("index,load_seed,contact.gap1,contact.stiffness,impacts1,"));
    assert_eq!(c.lines().count(), 10);
    let out = d.join("x.json");
    assert_rejected(
        &s(&["merge", &p(&part(1)), &p(&part(2)), "--out", &p(&out)]),
        &["merge", "missing 3/3"],
        &[out.as_path()],
    );
    assert_rejected(
        &s(&[
            "merge",
            &p(&part(1)),
            &p(&part(1)),
            &p(&part(2)),
            &p(&part(3)),
            "--out",
            &p(&out),
        ]),
        &["part 1/3 only once"],
        &[out.as_path()],
    );
    // Another study seed: a foreign part.
    let foreign = d.join("foreign.json");
    let mut a: Vec<String> = vec!["montecarlo".into()];
    a.extend(
        STUDY
            .replace("--seed 4", "--seed 5")
            .split_whitespace()
            .map(String::from),
    );
    a.extend(s(&["--shard", "1/3", "--out", &p(&foreign)]));
    ok(&run(&a));
    assert_rejected(
        &s(&[
            "merge",
            &p(&foreign),
            &p(&part(2)),
            &p(&part(3)),
            "--out",
            &p(&out),
        ]),
        &["a part of the same study as", "foreign.json"],
        &[out.as_path()],
    );
    // A value edited by hand: the content hash refuses it.
    let t = std::fs::read_to_string(part(2)).unwrap();
    let i = t.find("\"rms_contact\":").unwrap() + "\"rms_contact\":".len();
    let edited = format!("{}9{}", &t[..i], &t[i..]);
    let e = d.join("edited.json");
    std::fs::write(&e, edited).unwrap();
    assert_rejected(
        &s(&[
            "merge",
            &p(&part(1)),
            &p(&e),
            &p(&part(3)),
            "--out",
            &p(&out),
        ]),
        &["results_hash", "edited.json"],
        &[out.as_path()],
    );
}

#[test]
fn json_holds_the_documented_fields() {
    let v: serde_json::Value = serde_json::from_str(&ok(&mc(&["--json"]))).unwrap();
    for key in [
        "study_hash",
        "seed",
        "samples",
        "failed",
        "wear_depth",
        "faces",
        "lifetime",
        "values",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["samples"], 9);
    let faces = v["faces"].as_array().unwrap();
    assert_eq!(faces.len(), 2);
    for f in faces {
        for key in ["site", "no_impact", "work_rate", "lifetime"] {
            assert!(f.get(key).is_some(), "missing faces[].{key}");
        }
        let ps = f["lifetime"]["percentiles"].as_array().unwrap();
        assert_eq!(ps.len(), 3);
        assert_eq!(ps[1]["p"], 50.0);
        let counts: u64 = f["work_rate"]["histogram"]["counts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_u64().unwrap())
            .sum();
        assert_eq!(counts, 9);
    }
    assert_eq!(v["values"][0]["key"], "contact.gap1");
}

#[test]
fn bad_input_is_refused_by_name_with_nothing_written() {
    let d = cli::temp_dir("mc-bad");
    let out = d.join("o.json");
    let o = p(&out);
    let base = |extra: &[&str]| {
        let mut a = s(&[
            "montecarlo",
            "--band",
            "0.2,8",
            "--rms",
            "0.015",
            "--out",
            &o,
        ]);
        a.extend(extra.iter().map(|x| x.to_string()));
        a
    };
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (base(&["--samples", "0"]), vec!["samples", "1..=1000000"]),
        (base(&["--samples", "-3"]), vec!["samples"]),
        (
            base(&["--batch-factor", "0.001"]),
            vec!["batch_factor", "[0.01, 1e4]"],
        ),
        (
            base(&["--transient-factor", "-1"]),
            vec!["transient_factor"],
        ),
        (base(&["--depth", "0"]), vec!["wear_depth", "(0, 1000]"]),
        // Every lifetime overflowed to inf although the faces impacted.
        (
            base(&["--depth", "1e308"]),
            vec!["wear_depth", "1e308", "(0, 1000]"],
        ),
        (
            base(&["--percentiles", "5,101"]),
            vec!["percentiles[1]", "[0, 100]"],
        ),
        (base(&["--percentiles", "a"]), vec!["--percentiles"]),
        (base(&["--bins", "0"]), vec!["bins", "1..=1000"]),
        (
            base(&["--points-per-period", "2"]),
            vec!["points_per_period"],
        ),
        (
            base(&["--vary", "contact.gap1"]),
            vec!["--vary", "KEY=normal:MEAN,SD"],
        ),
        (base(&["--vary", "contact.gap1=beta:1,2"]), vec!["--vary"]),
        (
            base(&["--vary", "contact.nope=normal:1,0.1"]),
            vec!["vary[0].key", "contact.nope"],
        ),
        (
            base(&["--vary", "beam.elements=normal:4,1"]),
            vec!["vary[0].key", "real-valued"],
        ),
        (
            base(&["--vary", "contact.gap1=normal:1,-0.1"]),
            vec!["vary[0].sd", ">= 0"],
        ),
        (
            base(&["--vary", "contact.gap1=uniform:1,0.5"]),
            vec!["vary[0].hi"],
        ),
        (
            base(&["--vary", "contact.gap1=lognormal:0,0.1"]),
            vec!["vary[0].median", "> 0"],
        ),
        (
            base(&[
                "--vary",
                "contact.gap1=normal:1,0.1",
                "--vary",
                "contact.gap1=normal:1,0.2",
            ]),
            vec!["vary[1].key", "at most once"],
        ),
        (base(&["--shard", "5/4"]), vec!["shard", "K/N"]),
        (
            s(&[
                "montecarlo",
                "--band",
                "0.2,8",
                "--rms",
                "0.015",
                "--shard",
                "1/2",
            ]),
            vec!["out", "part"],
        ),
        (
            base(&["--shard", "1/2", "--svg", "f"]),
            vec!["svg", "merge the parts"],
        ),
        (
            s(&["montecarlo", "--band", "0.2,8", "--rms", "-1", "--out", &o]),
            vec!["spectrum.rms"],
        ),
    ];
    for (args, expect) in cases {
        assert_rejected(&args, &expect, &[out.as_path()]);
    }
}

/// The words of a report: no `inf` or `NaN` among them (a statistic the sample count does not
/// define says `undefined`, a percentile reaching a sample without wear `none (no wear)`).
fn assert_no_inf_or_nan(what: &str, text: &str) {
    for w in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-')) {
        let w = w.to_ascii_lowercase();
        assert!(
            !(w == "inf" || w == "-inf" || w == "nan" || w == "infinity"),
            "{what}: {w} in {text}"
        );
    }
}

/// Walk a JSON value: no `null` (JSON has no infinity; an undefined statistic is left out, not
/// `null`) except the string field `first_failure`.
fn assert_no_null(path: &str, v: &serde_json::Value) {
    match v {
        serde_json::Value::Null => assert!(path.ends_with("first_failure"), "null at {path}"),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                assert_no_null(&format!("{path}[{i}]"), x);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                assert_no_null(&format!("{path}.{k}"), x);
            }
        }
        _ => {}
    }
}

/// One sample, its site 2 out of reach (gap 50-60: no impact there): the sd of one value is
/// undefined (text `sd undefined`, absent from the JSON), site 2's lifetime has no finite value
/// (mean undefined, percentiles `none (no wear)`, absent from the JSON, empty CSV cells);
/// before, "sd inf", "p50 inf" and `inf` in the CSV. A study whose every sample fails (a drawn
/// contact stiffness < 0) exits 3 with the count and the first failure (before: exit 0 and
/// "mean inf, sd inf, p1 inf"), nothing on stdout and no file written.
#[test]
fn undefined_statistics_are_absent_and_a_study_of_failures_exits_3() {
    let d = cli::temp_dir("mc-undefined");
    let csv = d.join("mc.csv");
    let base = "montecarlo --band 0.2,8 --rms 0.015 --seed 4 --batch-factor 0.05 --transient-factor 0.5 --quiet";
    let one = |extra: &str| {
        let mut a: Vec<String> = base.split_whitespace().map(String::from).collect();
        a.extend(extra.split_whitespace().map(String::from));
        a
    };
    let t = ok(&run(&one(&format!(
        "--samples 1 --vary contact.gap2=uniform:50,60 --csv {}",
        p(&csv)
    ))));
    assert!(t.contains("sd undefined"), "{t}");
    assert!(t.contains("site 2 lifetime: mean undefined"), "{t}");
    assert!(t.contains("p50 none (no wear)"), "{t}");
    assert_no_inf_or_nan("text", &t);
    let c = std::fs::read_to_string(&csv).unwrap();
    assert_no_inf_or_nan("csv", &c);
    let col = |name: &str| c.lines().next().unwrap().split(',').position(|h| h == name);
    let row: Vec<&str> = c.lines().nth(1).unwrap().split(',').collect();
    let cell = |name: &str| row[col(name).unwrap()];
    assert_eq!(cell("lifetime2"), "", "{c}");
    assert!(
        !cell("lifetime1").is_empty() && !cell("lifetime").is_empty(),
        "{c}"
    );
    let j = ok(&run(&one(
        "--samples 1 --vary contact.gap2=uniform:50,60 --json",
    )));
    assert_no_inf_or_nan("json", &j);
    let v: serde_json::Value = serde_json::from_str(&j).unwrap();
    assert_no_null("", &v);
    assert!(v["lifetime"].get("sd").is_none() && v["lifetime"].get("mean").is_some());
    let site2 = &v["faces"][1]["lifetime"];
    assert_eq!(site2["infinite"], 1);
    assert!(site2.get("mean").is_none() && site2["percentiles"][0].get("value").is_none());
    let out = d.join("fail.json");
    let o = run(&one(&format!(
        "--samples 3 --vary contact.stiffness=uniform:-3,-2 --out {}",
        p(&out)
    )));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    for e in ["all 3 samples failed", "sample 0", "contact.stiffness"] {
        assert!(err.contains(e), "stderr lacks {e}: {err}");
    }
    assert!(o.stdout.is_empty() && !out.exists(), "{err}");
}
