//! `VIBROIMPACT_TABLE_MIB`: the per-integrator bound of the exact integrator's state tables
//! (`integrate::exact::set_default_table_mib`). A value outside 16..=16384 MiB, or not an
//! integer, is refused before any task starts (exit 2, the variable and the range named, no
//! output file); an accepted one changes time and memory, never an output.

use crate::support::cli::{bin, p, temp_dir};

/// `simulate --json` of the beam of `elements` elements with eight two-sided sites (gaps 0.05)
/// at nodes `e / 8, 2 e / 8, ..., e` over `periods` periods.
fn eight_site_args(elements: usize, periods: u32) -> Vec<String> {
    let mut a: Vec<String> = ["simulate", "--omega", "6.5", "--json"]
        .map(String::from)
        .into();
    a.extend(["--periods".into(), periods.to_string()]);
    a.extend(["--set".into(), format!("beam.elements={elements}")]);
    for k in 0..8 {
        for kv in [
            format!("contacts.{k}.node={}", elements / 8 * (k + 1)),
            format!("contacts.{k}.gap_pos=0.05"),
            format!("contacts.{k}.gap_neg=0.05"),
        ] {
            a.extend(["--set".into(), kv]);
        }
    }
    a
}

/// Run `args` with `VIBROIMPACT_TABLE_MIB` set to `mib` (unset for `None`): it succeeds; its
/// stdout and stderr.
fn run_under(args: &[String], mib: Option<&str>) -> (Vec<u8>, String) {
    let mut cmd = bin();
    match mib {
        Some(m) => cmd.env("VIBROIMPACT_TABLE_MIB", m),
        None => cmd.env_remove("VIBROIMPACT_TABLE_MIB"),
    };
    let out = cmd.args(args).output().expect("runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{mib:?} MiB: {err}");
    (out.stdout, err)
}

/// The 32-element beam with eight sites over 3 periods: it enters more states than 16 MiB of
/// its tables hold (`tests/integrate/search_counters.rs`).
fn many_site_args() -> Vec<String> {
    eight_site_args(32, 3)
}

#[test]
fn a_bad_table_bound_is_refused_before_any_output() {
    let dir = temp_dir("table_memory_refused");
    let csv = dir.join("t.csv");
    for bad in [
        "abc",
        "",
        "0",
        "15",
        "16385",
        "-1",
        "1e3",
        "99999999999999999999999",
    ] {
        let out = bin()
            .env("VIBROIMPACT_TABLE_MIB", bad)
            .args(["trajectory", "--omega", "6.5", "--periods", "1", "--csv"])
            .arg(p(&csv))
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {err}");
        assert!(
            err.contains("`VIBROIMPACT_TABLE_MIB`") && err.contains("16..=16384"),
            "{bad:?}: {err}"
        );
        assert!(!csv.exists(), "{bad:?}: no output file");
    }
}

#[test]
fn the_table_bound_changes_no_output() {
    let default = bin().args(many_site_args()).output().expect("runs");
    assert!(default.status.success());
    for mib in ["16", "4096"] {
        let bounded = bin()
            .env("VIBROIMPACT_TABLE_MIB", mib)
            .args(many_site_args())
            .output()
            .expect("runs");
        assert!(bounded.status.success(), "{mib} MiB");
        assert_eq!(
            bounded.stdout, default.stdout,
            "{mib} MiB: the same document"
        );
    }
}

/// A run whose tables the bound drops and rebuilds a hundred times or more ends with one note
/// on stderr naming the bound that would hold every state it entered; with that bound the run
/// builds each state once (no note) and prints the same document. The 32-element, 8-site beam
/// over 30 periods under 16 MiB: 1614 rebuilds, its states need 192 MiB (measured).
#[test]
fn a_run_that_rebuilds_tables_names_the_bound_that_holds_them() {
    let args = eight_site_args(32, 30);
    let (small, err) = run_under(&args, Some("16"));
    assert!(
        err.contains("note:") && err.contains("the bound of 16 MiB per integrator"),
        "{err}"
    );
    let want: String = err
        .split("VIBROIMPACT_TABLE_MIB=")
        .nth(1)
        .expect("a bound named")
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    let (held, err) = run_under(&args, Some(&want));
    assert!(!err.contains("note:"), "{want} MiB: {err}");
    assert_eq!(held, small, "the same document");
}

/// Unset, the bound is the task's share of 2 GiB (`scene::memory::tables_mib_per_integrator`):
/// `simulate` runs one integrator, which may hold 2 GiB. The 48-element beam with eight
/// two-sided sites (gaps 0.05) over 60 periods enters states whose tables need 475 MiB
/// (measured): under 256 MiB, the library's default, it rebuilds 336 of them and ends with the
/// note; unset, it builds each once (no note, 2.3x less time measured) and prints the same
/// document.
#[test]
fn a_task_of_one_integrator_holds_its_share_of_the_task_tables() {
    let args = eight_site_args(48, 60);
    let (library_default, err) = run_under(&args, Some("256"));
    assert!(err.contains("the bound of 256 MiB per integrator"), "{err}");
    let (share, err) = run_under(&args, None);
    assert!(!err.contains("note:"), "unset: {err}");
    assert_eq!(share, library_default, "the same document");
}
