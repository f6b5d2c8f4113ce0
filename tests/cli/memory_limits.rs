//! Runs under an address-space limit (`prlimit --as`, 600 MB): a bounded command ends with
//! exit 0, 2 or 3, naming the bound where it refuses, and is never killed (an allocation past
//! the limit aborts the process, a signal, which these assert against).
//!
//! - a 64-element beam with 16 two-sided sites (gaps 0.05) enters hundreds of contact states
//!   in one period; before the integrator's tables were bounded (`STATE_TABLES_BYTES`, 256 MiB
//!   per integrator, pinned here by `VIBROIMPACT_TABLE_MIB`) it aborted under this limit (exit
//!   134), now it runs to the end;
//! - a wide load band asks more load samples than `random::MAX_LOAD_SAMPLES` (2^24, the load
//!   within 384 MiB): `random` refuses with exit 2 and `montecarlo` exits 3, both naming the
//!   cap, before any synthesis (3.7 GB before);
//! - the caps of `scene::memory` (each task's bound, stated in its `--help`): `diagram`'s 1e7
//!   kept points (1e8 before, about 30 GB), `--threads` at most `MAX_WORKERS` = 16 (1024
//!   before, each worker with its integrator's tables), `trajectory`'s 2e7 samples in all curves
//!   (2e7 a curve before, 16 curves about 70 GB), `wear`'s 1e6 gap-path steps (1e8 before) and
//!   `merge`'s 1 GiB of inputs in all (any number of 256 MiB parts before) are refused with
//!   exit 2 naming the option and the bound, before any work;
//! - `simulate --json` keeps at most 4e6 contact switches (`MAX_JSON_EVENTS`): an s.d.o.f. at
//!   omega = 0.2 (72 a period) over 1e5 periods fails naming `periods` under an address-space
//!   limit of the bound its `--help` states (4.6 GiB; 986 MB resident just under the cap).

use crate::support::cli::{bin, p, temp_dir};
use std::process::Output;

/// The address-space limit of these runs (bytes).
const LIMIT_AS: &str = "600000000";

/// Run the binary with `args` under [`LIMIT_AS`] from `dir`.
fn limited(dir: &std::path::Path, args: &[String]) -> Output {
    limited_to(dir, args, LIMIT_AS)
}

/// Run the binary with `args` under an address-space limit of `limit` bytes from `dir`.
fn limited_to(dir: &std::path::Path, args: &[String], limit: &str) -> Output {
    limited_env(dir, args, limit, &[])
}

/// [`limited_to`] with the environment variables `env` set.
fn limited_env(
    dir: &std::path::Path,
    args: &[String],
    limit: &str,
    env: &[(&str, &str)],
) -> Output {
    let exe = bin().get_program().to_owned();
    std::process::Command::new("prlimit")
        .arg(format!("--as={limit}"))
        .arg("--")
        .arg(exe)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(dir)
        .output()
        .expect("prlimit (util-linux) runs")
}

/// Exit 0, 2 or 3, never a signal; on 2 or 3 stderr names every one of `bound`.
fn assert_clean(out: &Output, bound: &[&str]) -> i32 {
    let err = String::from_utf8_lossy(&out.stderr);
    let code = out
        .status
        .code()
        .unwrap_or_else(|| panic!("killed by a signal: {:?}\n{err}", out.status));
    assert!(matches!(code, 0 | 2 | 3), "exit {code}\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    if code != 0 {
        for b in bound {
            assert!(err.contains(b), "stderr names {b}: {err}");
        }
    }
    code
}

#[test]
fn sixteen_sites_on_sixty_four_elements_run_within_the_limit() {
    let dir = temp_dir("sixteen");
    let mut args: Vec<String> = "simulate --omega 6.5 --periods 1 --set beam.elements=64"
        .split_whitespace()
        .map(String::from)
        .collect();
    for k in 0..16 {
        for set in [
            format!("contacts.{k}.node={}", 4 * k + 4),
            format!("contacts.{k}.gap_pos=0.05"),
            format!("contacts.{k}.gap_neg=0.05"),
        ] {
            args.push("--set".into());
            args.push(set);
        }
    }
    // The table bound pinned at the library's 256 MiB (the command line's own share for
    // `simulate`, 2 GiB, is more than this limit; that bound is checked against the stated one
    // below and in tests/cli/table_memory.rs).
    let out = limited_env(&dir, &args, LIMIT_AS, &[("VIBROIMPACT_TABLE_MIB", "256")]);
    assert_eq!(
        assert_clean(&out, &[]),
        0,
        "the bounded tables let it finish"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("final tau"));
}

#[test]
fn a_wide_band_is_refused_naming_the_sample_cap() {
    let dir = temp_dir("wide");
    let csv = dir.join("h.csv");
    let random: Vec<String> = ["random", "--band", "0.2,400", "--rms", "0.01", "--csv"]
        .iter()
        .map(|s| s.to_string())
        .chain([p(&csv)])
        .collect();
    let out = limited(&dir, &random);
    assert_eq!(assert_clean(&out, &["2^24 load samples", "384 MiB"]), 2);
    assert!(!csv.exists(), "no output file");
    let mc: Vec<String> = "montecarlo --band 0.2,400 --rms 0.01 --samples 4 --out mc.json"
        .split_whitespace()
        .map(String::from)
        .collect();
    let out = limited(&dir, &mc);
    assert_eq!(assert_clean(&out, &["2^24 load samples", "384 MiB"]), 3);
    assert!(!dir.join("mc.json").exists(), "no output file");
}

/// `args` split at whitespace.
fn words(args: &str) -> Vec<String> {
    args.split_whitespace().map(String::from).collect()
}

#[test]
fn the_diagram_point_cap_and_the_worker_cap_are_refused_naming_the_bound() {
    let dir = temp_dir("diagram-cap");
    let out = limited(
        &dir,
        &words("diagram --from 6 --to 7 --steps 1000 --keep 10001 --out d.json"),
    );
    assert_eq!(
        assert_clean(&out, &["`keep`", "at most 1e7 points", "10000000"]),
        2
    );
    for task in [
        "diagram --from 6 --to 7 --steps 3 --keep 2 --out d.json --threads 17",
        "map --from 6 --to 7 --steps 2 --param2 contact.gap1 --from2 1 --to2 1.1 --steps2 2 --out m.json --threads 17",
    ] {
        let out = limited(&dir, &words(task));
        assert_eq!(
            assert_clean(&out, &["`threads`", "1..=16", "256 MiB"]),
            2,
            "{task}"
        );
    }
    assert!(!dir.join("d.json").exists() && !dir.join("m.json").exists());
}

#[test]
fn trajectory_samples_are_bounded_over_all_curves() {
    let dir = temp_dir("trajectory-cap");
    // 2 curves of 1.5e7 samples: each within the per-curve 2e7, together over.
    let out = limited(
        &dir,
        &words("trajectory --omega 6.3 --omega 6.4 --periods 150000 --samples-per-period 100 --csv t.csv"),
    );
    assert_eq!(
        assert_clean(
            &out,
            &["`periods`", "2e7 samples in all curves", "curves = 2"]
        ),
        2
    );
    assert!(!dir.join("t.csv").exists());
}

#[test]
fn a_wear_path_of_more_than_a_million_steps_is_refused() {
    let dir = temp_dir("wear-cap");
    let out = limited(&dir, &words("wear --omega 6.3 --to-gap 2 --step 1e-6"));
    assert_eq!(
        assert_clean(&out, &["`step`", "to_gap / 1e6", "1000000 steps"]),
        2
    );
}

#[test]
fn merge_inputs_over_a_gibibyte_in_all_are_refused_before_reading() {
    let dir = temp_dir("merge-cap");
    // Five sparse files of 250 MB each (no disk used): each under the 256 MiB of a part,
    // together over the 1 GiB of a merge.
    let mut args = vec!["merge".to_string()];
    for k in 0..5 {
        let f = dir.join(format!("part{k}.json"));
        std::fs::File::create(&f)
            .and_then(|h| h.set_len(250_000_000))
            .expect("sparse file");
        args.push(p(&f));
    }
    args.extend(["--out".to_string(), "m.json".to_string()]);
    let out = limited(&dir, &args);
    assert_eq!(
        assert_clean(
            &out,
            &["`merge`", "at most 1 GiB in all", "1250000000 bytes"]
        ),
        2
    );
    assert!(!dir.join("m.json").exists());
}

#[test]
fn simulate_json_keeps_at_most_the_stated_switches_within_the_stated_bound() {
    let dir = temp_dir("events-cap");
    let bound = vibroimpact::scene::memory::task("simulate")
        .expect("a bound")
        .bound();
    let out = limited_to(
        &dir,
        &words("simulate --model sdof --omega 0.2 --periods 100000 --json"),
        &bound.to_string(),
    );
    assert_eq!(
        assert_clean(
            &out,
            &[
                "`periods`",
                "4000000 contact switches kept",
                "reached in period"
            ]
        ),
        2
    );
    assert!(out.stdout.is_empty(), "no document");
}
