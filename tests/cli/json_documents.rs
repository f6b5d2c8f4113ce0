//! Every `--json` document the command line prints has unique keys in every object: parsed
//! with a parser that refuses a duplicate key (serde_json keeps the last, Python's `json` too,
//! so a duplicate silently hides a value). One cheap invocation of every command, the scene
//! runner and `merge` included.

use crate::support::cli;

use cli::{p, temp_dir, w};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use std::collections::BTreeSet;
use std::fmt;
use std::path::Path;

/// A JSON value whose every object has distinct keys (the value itself is dropped).
struct UniqueKeys;

impl<'de> de::Deserialize<'de> for UniqueKeys {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueKeysVisitor)
    }
}

struct UniqueKeysVisitor;

impl<'de> Visitor<'de> for UniqueKeysVisitor {
    type Value = UniqueKeys;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_i64<E>(self, _: i64) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_u64<E>(self, _: u64) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_f64<E>(self, _: f64) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_str<E>(self, _: &str) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }
    fn visit_unit<E>(self) -> Result<UniqueKeys, E> {
        Ok(UniqueKeys)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<UniqueKeys, A::Error> {
        while s.next_element::<UniqueKeys>()?.is_some() {}
        Ok(UniqueKeys)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<UniqueKeys, A::Error> {
        let mut seen = BTreeSet::new();
        while let Some(k) = m.next_key::<String>()? {
            if !seen.insert(k.clone()) {
                return Err(de::Error::custom(format!("duplicate key `{k}`")));
            }
            m.next_value::<UniqueKeys>()?;
        }
        Ok(UniqueKeys)
    }
}

/// `Err` naming the first duplicate key of the JSON `text` (or why it is not JSON).
fn check_unique_keys(text: &str) -> Result<(), String> {
    serde_json::from_str::<UniqueKeys>(text)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[test]
fn the_checker_refuses_a_duplicate_key_at_any_depth() {
    assert!(check_unique_keys(r#"{"a": 1, "b": [{"c": 1, "d": {"e": 2}}]}"#).is_ok());
    let e = check_unique_keys(r#"{"kind": "impact_change", "kind": "grazing"}"#).unwrap_err();
    assert!(e.contains("duplicate key `kind`"), "{e}");
    let e = check_unique_keys(r#"{"a": [1, {"x": {"y": 1, "y": 2}}]}"#).unwrap_err();
    assert!(e.contains("duplicate key `y`"), "{e}");
    // serde_json's Value and Python's json both keep the last: the reason for this checker.
    let v: serde_json::Value = serde_json::from_str(r#"{"k": 1, "k": 2}"#).unwrap();
    assert_eq!(v["k"], 2);
}

/// The invocations, each printing one JSON document on stdout (`--json` or `export`), run in
/// `dir` (which holds `part1.json` and `part2.json` for `merge`).
fn invocations(dir: &Path) -> Vec<Vec<String>> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = |rel: &str| p(&repo.join(rel));
    let calibrate = cli::write(
        dir,
        "calibrate.json",
        r#"{"model": {}, "task": {"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.3], "omega0": ["fe_fundamental"], "second_stage": 0}}"#,
    );
    let mut v: Vec<Vec<String>> = [
        "modes --json",
        "export",
        "export --model sdof",
        "simulate --omega 6.505 --periods 3 --json",
        "simulate --omega 6.505 --periods 20 --integrator newmark --dt 0.01 --json",
        "orbit --omega 6.3 --json",
        "orbit --omega 6.3 --section time --mirror --json",
        "lyapunov --omega 6.3 --iterates 200 --transient 50 --section impact --json",
        "continue --from 6.2 --to 6.3 --step 0.02 --json",
        "continue --model sdof --param sdof.beta --omega 4.4 --from 51 --to 52 --step 0.5 \
         --arclength --transient 1000 --json",
        "continue --from 6.3 --to 6.35 --step 0.02 --section time --switch 1 --json",
        "diagram --from 6.2 --to 6.6 --steps 5 --transient 50 --keep 20 --follow --section time \
         --json",
        "map --model sdof --from 4.4 --to 4.8 --steps 3 --param2 sdof.beta --from2 45 --to2 50 \
         --steps2 2 --transient 100 --iterates 40 --follow --json",
        "trajectory --omega 6.3 --periods 3 --transient 20 --plot time --json",
        "trajectory --omega 6.505 --periods 1 --transient 50 --follow-from 6.3 --follow-steps 5 \
         --json",
        "psd --omega 6.3 --periods 64 --transient 20 --samples-per-period 32 --max-frequency 30 \
         --json",
        "wear --model sdof --omega 4.4 --to-gap 1.1 --step 0.05 --transient 500 --json",
        "manifold --model sdof --omega 4.4 --continue-from 4.8 --length 2 --no-stable --json",
        "basin --model sdof --omega 4.4 --continue-from 4.8 --grid 6 --max-iter 100 --length 0 \
         --json",
        "random --band 0.2,8 --rms 0.015 --seed 3 --batch-factor 5 --transient-factor 1 --json",
        "montecarlo --band 0.2,8 --rms 0.015 --seed 4 --samples 2 --vary \
         contact.gap1=normal:1,0.05 --batch-factor 0.05 --transient-factor 0.5 --quiet --json",
        "merge part1.json part2.json --out merged.json --json",
    ]
    .iter()
    .map(|l| w(l))
    .collect();
    for rel in [
        "validation/continuation/sdof_grazing_curve.json",
        "validation/continuation/beam_impact_change_gap1.json",
        "validation/paper/fig13b.json",
        "validation/paper/fig05a.json",
    ] {
        v.push(vec!["run".into(), scene(rel), "--json".into()]);
    }
    v.push(vec![
        "calibrate".into(),
        "--scene".into(),
        calibrate.clone(),
        "--quiet".into(),
        "--json".into(),
    ]);
    v
}

#[test]
fn every_json_document_has_unique_keys() {
    let d = temp_dir("unique");
    for k in 1..=2 {
        let a = w(&format!(
            "diagram --from 6.2 --to 6.6 --steps 5 --transient 50 --keep 20 --quiet --shard {k}/2 \
             --out part{k}.json"
        ));
        let r = cli::bin().args(&a).current_dir(&d).output().unwrap();
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
    let mut failures = Vec::new();
    for a in invocations(&d) {
        let r = cli::bin().args(&a).current_dir(&d).output().unwrap();
        let out = String::from_utf8_lossy(&r.stdout);
        if r.status.code() != Some(0) {
            failures.push(format!(
                "{a:?}: exit {:?}: {}",
                r.status.code(),
                String::from_utf8_lossy(&r.stderr)
            ));
        } else if let Err(e) = check_unique_keys(&out) {
            failures.push(format!("{a:?}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
