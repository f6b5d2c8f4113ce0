//! A progress bar with an estimate (`eta`) on stderr for the long commands `simulate`, `continue`,
//! `wear` (and `diagram`) when stderr is a terminal; none with `--quiet` and none when stderr is
//! not a terminal. The terminal is a pseudo-terminal from util-linux `script`; without `script` the
//! terminal half is skipped (said on stderr).

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_vibroimpact");

const COMMANDS: [&str; 4] = [
    "simulate --omega 6.3 --periods 3000",
    "continue --from 6.2 --to 6.4",
    "wear --omega 6.3 --to-gap 1.05",
    "diagram --from 6 --to 7 --steps 8 --transient 100 --keep 10",
];

/// The output (stdout and stderr together) of `args` run on a pseudo-terminal, or `None`
/// without `script`.
fn on_terminal(args: &str) -> Option<String> {
    let out = Command::new("script")
        .args(["-qec", &format!("{BIN} {args}"), "/dev/null"])
        .output()
        .ok()?;
    assert!(out.status.success(), "{args}: {out:?}");
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn a_bar_with_an_estimate_on_a_terminal_none_with_quiet() {
    for c in COMMANDS {
        let Some(text) = on_terminal(c) else {
            eprintln!("`script` not available: the terminal half of this test is skipped");
            return;
        };
        assert!(
            text.contains("eta"),
            "{c}: no progress bar on a terminal:\n{text}"
        );
        let quiet = on_terminal(&format!("{c} --quiet")).unwrap();
        assert!(
            !quiet.contains("eta"),
            "{c} --quiet: a progress bar:\n{quiet}"
        );
    }
}

#[test]
fn no_bar_when_stderr_is_not_a_terminal() {
    for c in COMMANDS {
        let out = Command::new(BIN)
            .args(c.split_whitespace())
            .output()
            .unwrap();
        assert!(out.status.success(), "{c}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("eta"), "{c}: progress on a pipe: {err}");
        assert!(
            !err.contains('\r') && !err.contains('\u{1b}'),
            "{c}: control characters: {err:?}"
        );
    }
}
