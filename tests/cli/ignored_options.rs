//! An option the run would accept and then ignore is refused (exit 2) naming the option and
//! why, with nothing written: `simulate --dt` with the exact integrator, `--omega` when the
//! swept parameter is omega, `--switch` with `--no-locate`, `--switch N --csv` (the CSV held
//! the root branch only), and a `--set` on a calibrate scene of a key each candidate sets.

use crate::support::cli;

use cli::{assert_rejected, p, temp_dir};

#[test]
fn an_option_that_would_be_ignored_is_refused() {
    let d = temp_dir("ignored");
    let csv = d.join("c.csv");
    let scene = cli::write(
        &d,
        "cal.json",
        r#"{"model": {}, "task": {"kind": "calibrate", "contact_nodes": [3], "positions_m": [0.11], "omega0": ["equivalent_sdof"], "scan": [6.4, 6.6], "second_stage": 0}}"#,
    );
    let cont = "continue --from 6.3 --to 6.35 --step 0.02";
    let map =
        "map --model sdof --from 2 --to 2.2 --steps 2 --param2 sdof.beta --from2 50 --to2 51 \
               --steps2 2";
    let cases: Vec<(String, &[&str])> = vec![
        (
            "simulate --omega 6.3 --periods 3 --dt 0.01".into(),
            &["`dt`", "absent with integrator = exact"],
        ),
        (
            format!("{cont} --omega 7"),
            &["`omega`", "absent when param = omega"],
        ),
        (
            "diagram --from 6.3 --to 6.35 --steps 3 --omega 7".into(),
            &["`omega`", "absent when param = omega"],
        ),
        (
            format!("{map} --omega 3"),
            &["`omega`", "absent when param or param2 = omega"],
        ),
        (
            format!("{cont} --switch 1 --no-locate"),
            &["`switch`", "0 with --no-locate"],
        ),
        (
            format!("{cont} --switch 2 --csv {}", p(&csv)),
            &["`csv`", "absent when switch > 0"],
        ),
    ];
    for (line, expect) in &cases {
        assert_rejected(&cli::w(line), expect, &[&csv]);
    }
    for key in [
        "contact.node=2",
        "force.node=1",
        "beam.omega0=fe_fundamental",
        "contact.damping=true",
    ] {
        assert_rejected(
            &["run", &scene, "--quiet", "--set", key],
            &["`--set`", key, "a key the calibration does not vary"],
            &[],
        );
    }
    // The positive controls: each option where it is used.
    for line in [
        "simulate --omega 6.3 --periods 3 --integrator newmark --dt 0.01".to_string(),
        format!("{cont} --switch 1"),
        format!("{cont} --csv {}", p(&csv)),
        "diagram --param contact.gap1 --from 1 --to 1.1 --steps 2 --omega 6.3 --transient 10 --keep 5"
            .into(),
    ] {
        let r = cli::run(&cli::w(&line));
        assert_eq!(r.status.code(), Some(0), "{line}: {}", String::from_utf8_lossy(&r.stderr));
    }
    assert!(csv.exists());
    let r = cli::run(&["run", &scene, "--quiet", "--set", "contact.stiffness=1.2e5"]);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
}
