//! Validation through the binary (docs/bad-input.md, "recheck (what the second pass changed)"):
//! validation by what the task uses (`modes`), the s.d.o.f. load and stiffness bounds, a
//! non-finite end state refused, the streamed `simulate` CSV (identical bytes to the in-memory
//! one of the library, no file on failure), bounds stated in `--help`.

use crate::support::cli;

use cli::{run, temp_dir, w};

fn out(args: &[String]) -> (Option<i32>, String, String) {
    let o = run(args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn modes_checks_only_the_beam() {
    // Was: `invalid value 3 for contact.node: allowed a node in 0..=1`.
    let (code, stdout, err) = out(&w("modes --elements 1"));
    assert_eq!(code, Some(0), "{err}");
    assert!(stdout.starts_with("FE beam, 1 elements"), "{stdout}");
    // A scene of kind modes the same.
    let dir = temp_dir("modes");
    let f = cli::write(
        &dir,
        "m.json",
        r#"{"model": {"beam": {"elements": 1}}, "task": {"kind": "modes"}}"#,
    );
    let (code, _, err) = out(&["run".into(), f]);
    assert_eq!(code, Some(0), "{err}");
    // The beam's own values are still checked, and a task that uses the contact still checks it.
    let (code, _, err) = out(&w("modes --elements 1 --set beam.density=-5"));
    assert_eq!(code, Some(2));
    assert!(err.contains("`beam.density`"), "{err}");
    let (code, _, err) = out(&w("simulate --omega 6.3 --periods 2 --set beam.elements=1"));
    assert_eq!(code, Some(2));
    assert!(
        err.contains("`contact.node`: allowed a node in 0..=1"),
        "{err}"
    );
    // The modes of one element do not depend on the contact node that was not used: the
    // fundamental with one element is the same whatever contact.node says.
    let (_, a, _) = out(&w("modes --elements 1 --json"));
    let (_, b, _) = out(&w("modes --elements 1 --set contact.node=0 --json"));
    assert_eq!(a, b);
}

#[test]
fn sdof_load_and_stiffness_are_bounded_with_the_range() {
    for (set, key, range) in [
        (
            "sdof.beta=1e307",
            "sdof.beta",
            "a finite number in [-5.10997e7, 5.10997e7]",
        ),
        (
            "sdof.beta=1e306",
            "sdof.beta",
            "a finite number in [-5.10997e7, 5.10997e7]",
        ),
        (
            "sdof.beta=-5.11e7",
            "sdof.beta",
            "a finite number in [-5.10997e7, 5.10997e7]",
        ),
        ("sdof.w2=1e300", "sdof.w2", "a number in (1, 1.327414e8]"),
    ] {
        let (code, stdout, err) = out(&w(&format!(
            "simulate --model sdof --omega 2.8 --periods 3 --set {set}"
        )));
        assert_eq!(code, Some(2), "{set}: {err}");
        assert!(stdout.is_empty());
        assert!(
            err.contains(&format!("for `{key}`: allowed {range}")),
            "{set}: {err}"
        );
        assert!(
            !err.contains("resonance") && !err.contains("NoConvergence"),
            "{err}"
        );
    }
    // The printed bounds are accepted (Rust's shortest round-trip text of the bound).
    for set in [
        "sdof.beta=5.10997e7",
        "sdof.beta=-5.10997e7",
        "sdof.w2=1.327414e8",
    ] {
        let (code, stdout, err) = out(&w(&format!(
            "simulate --model sdof --omega 2.8 --periods 3 --set {set}"
        )));
        assert_eq!(code, Some(0), "{set}: {err}");
        assert!(
            !stdout.contains("inf") && !stdout.contains("NaN"),
            "{stdout}"
        );
    }
}

#[test]
fn a_non_finite_end_state_is_a_numerical_failure() {
    // In range key by key, together so stiff and light that the exact integrator's state is
    // NaN at the end: was exit 0 with `x = [NaN, ...]`.
    let (code, stdout, err) = out(&w(
        "simulate --omega 6.3 --periods 2 --set beam.length=6.4e-4 --set beam.flexural_rigidity=2.4e7 --set beam.density=1e-2",
    ));
    assert_eq!(code, Some(3), "{stdout} {err}");
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        err.starts_with("error: numerical failure: state became non-finite at tau = "),
        "{err}"
    );
}

#[test]
fn the_streamed_csv_is_the_in_memory_one_and_no_file_on_failure() {
    let dir = temp_dir("csv");
    let csv = dir.join("t.csv");
    let (code, _, err) = out(&[
        w("simulate --omega 6.3 --periods 40 --samples-per-period 16 --transient 5 --csv"),
        vec![csv.to_string_lossy().into_owned()],
    ]
    .concat());
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("wrote "), "{err}");
    let streamed = std::fs::read_to_string(&csv).unwrap();
    // The library's in-memory CSV of the same task (`run_simulate`).
    let task = vibroimpact::scene::simulate::SimulateTask {
        omega: 6.3,
        periods: 40,
        integrator: Default::default(),
        dt: None,
        transient: 5,
        initial: None,
        samples_per_period: 16,
        csv: Some("unused".into()),
    };
    let cfg = vibroimpact::model::ModelConfig::default();
    let r = vibroimpact::scene::simulate::run_simulate(&cfg, &task).unwrap();
    assert_eq!(streamed, r.csv.unwrap());
    assert_eq!(
        streamed.lines().count(),
        1 + 1 + 40 * 16,
        "header, start, samples"
    );
    // A failing run (non-finite end state after the CSV rows were streamed) leaves neither the
    // target nor a temporary file.
    let bad = dir.join("bad.csv");
    let (code, _, _) = out(&[
        w("simulate --omega 6.3 --periods 2 --set beam.length=6.4e-4 --set beam.flexural_rigidity=2.4e7 --set beam.density=1e-2 --csv"),
        vec![bad.to_string_lossy().into_owned()],
    ]
    .concat());
    assert_eq!(code, Some(3));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, vec!["t.csv".to_string()], "{left:?}");
}

#[test]
fn every_transient_is_bounded_and_the_bound_is_in_help() {
    let max = "18446744073709551615";
    for (cmd, allowed) in [
        (
            "curve --kind fold --param2 contact.gap1 --from2 1 --to2 1.1 --start 6.5 --transient",
            "0..=10000000",
        ),
        ("manifold --omega 6.3 --transient", "<= 1000000"),
    ] {
        let (code, _, err) = out(&[w(cmd), vec![max.into()]].concat());
        assert_eq!(code, Some(2), "{cmd}: {err}");
        assert!(
            err.contains("`transient`") && err.contains(allowed),
            "{cmd}: {err}"
        );
    }
    for (cmd, text) in [
        ("curve", "first guess, 0..=1e7"),
        ("manifold", "before Newton, 0..=1e6"),
        ("basin", "before Newton, 0..=1e6"),
        ("lyapunov", "tangent vector starts, 0..=1e7"),
        ("trajectory", "discarded first, 0..=1e8"),
        ("psd", "discarded first, 0..=1e8"),
        ("map", "discarded per cell, 0..=1e8"),
        ("simulate", "--quiet"),
        ("continue", "--quiet"),
        ("wear", "--quiet"),
    ] {
        let (_, help, _) = out(&[cmd.to_string(), "--help".into()]);
        assert!(help.contains(text), "{cmd} --help lacks {text:?}:\n{help}");
    }
}

#[test]
fn an_ill_conditioned_beam_names_the_values_that_set_it() {
    // Each value in range; together the 2.5 um elements make the mass matrix lose positive
    // definiteness in f64. Was only "linear algebra failure: mass matrix has a non-positive
    // eigenvalue ...".
    for cmd in [
        "simulate --omega 6.3 --periods 2 --set beam.length=6.4e-4 --set beam.elements=256",
        "modes --set beam.length=6.4e-4 --elements 256",
    ] {
        let (code, stdout, err) = out(&w(cmd));
        assert_eq!(code, Some(3), "{cmd}: {err}");
        assert!(stdout.is_empty());
        assert!(err.contains("too ill-conditioned"), "{cmd}: {err}");
        assert!(
            err.contains("beam.length / beam.elements = 2.5e-6 m"),
            "{cmd}: {err}"
        );
    }
}
