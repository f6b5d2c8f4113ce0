//! Swept and varied model keys the model in use does not read, and sweeps past the omega range:
//! refused with exit 2 naming the option (before, the beam swept `sdof.*` and printed rows
//! identical across the value; a sweep past `[1e-4, 1e4]` in omega ran to exit 0 with failed
//! cells). Tabulated in `docs/bad-input.md` ("Swept and varied keys the model does not read").

use crate::support::cli;

use cli::{assert_rejected, run, w};

/// A key of the other model, swept or varied by each task that sweeps or varies one.
#[test]
fn a_swept_key_of_the_other_model_is_refused_naming_the_option() {
    let cases: &[(&str, &[&str])] = &[
        (
            "map --from 6.5 --to 6.6 --steps 2 --param2 sdof.beta --from2 1 --to2 2 --steps2 2",
            &["`param2`", "sdof.beta", "belongs to the s.d.o.f. model"],
        ),
        (
            "map --param sdof.zeta --from 0.1 --to 0.2 --steps 2 --param2 omega --from2 6 --to2 7 --steps2 2",
            &["`param`", "sdof.zeta", "belongs to the s.d.o.f. model"],
        ),
        (
            "diagram --param sdof.zeta --from 0.1 --to 0.2 --steps 2 --omega 6",
            &["`param`", "sdof.zeta", "belongs to the s.d.o.f. model"],
        ),
        (
            "continue --param sdof.beta --from 1 --to 2 --omega 6",
            &["`param`", "sdof.beta", "belongs to the s.d.o.f. model"],
        ),
        (
            "curve --kind flip --param2 sdof.beta --from2 1 --to2 2 --start 4.4",
            &["`param2`", "sdof.beta", "belongs to the s.d.o.f. model"],
        ),
        (
            "montecarlo --vary sdof.zeta=uniform:0.5,0.9 --samples 2 --band 1,10 --rms 1",
            &["`vary[0].key`", "sdof.zeta", "belongs to the s.d.o.f. model"],
        ),
        (
            "diagram --model sdof --param beam.length --from 1 --to 2 --steps 2 --omega 1",
            &["`param`", "beam.length", "belongs to the beam model"],
        ),
        (
            "continue --model sdof --param contact.stiffness --from 1e5 --to 2e5 --omega 1",
            &["`param`", "contact.stiffness", "belongs to the beam model"],
        ),
    ];
    for (line, expect) in cases {
        assert_rejected(&w(line), expect, &[]);
    }
}

/// The same sweep on a key the model reads runs (the refusal above is of the key, not the task).
#[test]
fn a_swept_key_the_model_reads_is_accepted() {
    let o = run(&w(
        "diagram --model sdof --param sdof.beta --from 40 --to 41 --steps 2 --omega 1.3 --transient 2 --keep 2",
    ));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr {err}");
}

/// A swept omega past `[1e-4, 1e4]`, and a swept key past its range at either end.
#[test]
fn a_sweep_past_its_range_is_refused_naming_the_end() {
    let omega = "[1e-4, 1e4] (omega = Omega / omega0";
    let cases: &[(&str, &[&str])] = &[
        (
            "map --from 3 --to 1e9 --steps 2 --param2 contact.gap1 --from2 1 --to2 2 --steps2 2",
            &["1e9 for `to`", omega],
        ),
        (
            "diagram --from 1e-9 --to 6 --steps 2",
            &["1e-9 for `from`", omega],
        ),
        (
            "continue --from 6 --to 1e9 --step 1e8",
            &["1e9 for `to`", omega],
        ),
        (
            "diagram --param contact.gap1 --from 1 --to 2 --steps 2 --omega 1e5",
            &["100000 for `omega`", omega],
        ),
        (
            "curve --kind flip --param2 contact.gap1 --from2 1 --to2 2 --start 2e4",
            &["for `start`", omega],
        ),
        (
            "continue --param contact.gap1 --from 1 --to 1e9 --omega 6",
            &["1e9 for `to`", "contact.gap1", "[-1e6, 1e6]"],
        ),
        (
            "curve --kind flip --param2 contact.gap1 --from2 1 --to2 1e9 --start 4.4",
            &["1e9 for `to2`", "contact.gap1", "[-1e6, 1e6]"],
        ),
    ];
    for (line, expect) in cases {
        assert_rejected(&w(line), expect, &[]);
    }
}

/// A calibration scan (in omega) past the range.
#[test]
fn a_calibration_scan_past_the_omega_range_is_refused() {
    let dir = cli::temp_dir("calibrate_scan");
    for scan in ["[1e-9, 6.55]", "[6.4, 1e9]"] {
        let scene = format!(
            r#"{{"model": {{}}, "task": {{"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.11], "omega0": ["equivalent_sdof"], "scan": {scan}, "second_stage": 0}}}}"#
        );
        let path = cli::write(&dir, "scan.json", &scene);
        assert_rejected(&["run", path.as_str()], &["`scan`", "[1e-4, 1e4]"], &[]);
    }
}
