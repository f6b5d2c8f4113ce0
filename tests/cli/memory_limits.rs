//! Runs under an address-space limit (`prlimit --as`, 600 MB): a bounded command ends with
//! exit 0, 2 or 3, naming the bound where it refuses, and is never killed (an allocation past
//! the limit aborts the process, a signal, which these assert against).
//!
//! - a 64-element beam with 16 two-sided sites (gaps 0.05) enters hundreds of contact states
//!   in one period; before the integrator's tables were bounded (`STATE_TABLES_BYTES`, 128 MiB)
//!   it aborted under this limit (exit 134), now it runs to the end (254 MB resident);
//! - a wide load band asks more load samples than `random::MAX_LOAD_SAMPLES` (2^24, the load
//!   within 384 MiB): `random` refuses with exit 2 and `montecarlo` exits 3, both naming the
//!   cap, before any synthesis (3.7 GB before).

use crate::support::cli::{bin, p, temp_dir};
use std::process::Output;

/// The address-space limit of these runs (bytes).
const LIMIT_AS: &str = "600000000";

/// Run the binary with `args` under [`LIMIT_AS`] from `dir`.
fn limited(dir: &std::path::Path, args: &[String]) -> Output {
    let exe = bin().get_program().to_owned();
    std::process::Command::new("prlimit")
        .arg(format!("--as={LIMIT_AS}"))
        .arg("--")
        .arg(exe)
        .args(args)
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
    let out = limited(&dir, &args);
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
