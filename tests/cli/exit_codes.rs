//! The exit-code classes: a numerical failure of a valid input (Newton not converging, no impact
//! on the section, "no orbit there") used to exit 2 like bad input, so a script could not tell
//! "your input is wrong" from "this orbit does not exist here". Now bad input exits 2 and a
//! numerical failure exits 3 with `error: numerical failure: CAUSE`.

use crate::support::cli;

use cli::{run, w};

fn code_and_stderr(args: &str) -> (Option<i32>, String) {
    let o = run(&w(args));
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn newton_that_does_not_converge_exits_3_with_its_cause() {
    // The probe's case (docs/bad-input-probe.md): no transient, Newton from rest at 6.515.
    let (code, err) = code_and_stderr("orbit --omega 6.515 --transient 0");
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("error: numerical failure: Newton did not converge"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn no_orbit_there_exits_3() {
    // Gaps far larger than the free response: the rod never reaches the support.
    let (code, err) =
        code_and_stderr("orbit --omega 6.3 --set contact.gap1=1000 --set contact.gap2=1000");
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("no impact on the section"), "{err}");
}

#[test]
fn an_orbit_from_a_chaotic_transient_says_so_and_what_to_try() {
    // The s.d.o.f. at 4.4 on the time section: stable orbits coexist with a chaotic motion that
    // the transient from rest stays on, so Newton from its end fails. The error says how far
    // the start was from closing, that the motion there is chaotic (its largest Lyapunov
    // exponent, about 0.77 per period), and what to try.
    let (code, err) = code_and_stderr("orbit --model sdof --omega 4.4 --section time");
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("error: numerical failure: Newton did not converge"),
        "{err}"
    );
    assert!(
        err.contains("after 300 map iterates from rest, which is "),
        "{err}"
    );
    let lyap: f64 = err
        .split("largest Lyapunov exponent ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no exponent in: {err}"));
    // The lyapunov task's 6000-iterate estimates at this omega lie in 0.75-0.92; 400
    // iterates from the transient's end carry an uncertainty of a few hundredths.
    assert!((0.5..1.0).contains(&lyap), "{lyap}: {err}");
    for hint in ["`transient`", "`initial`", "`basin`"] {
        assert!(err.contains(hint), "{hint}: {err}");
    }
}

#[test]
fn a_continuation_whose_transient_did_not_settle_starts_on_the_census() {
    // The s.d.o.f. at 4.4 on the time section: the motion from rest is still chaotic after the
    // default 300 iterates, so Newton from there does not converge. That is no fault of the
    // input (it used to be refused as an invalid `from`, exit 2); the branch starts on the
    // census' first period-one orbit instead, and says so.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
        .args(
            "continue --model sdof --param omega --from 4.4 --to 4.6 --section time --json"
                .split_whitespace(),
        )
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let d: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(d["census_start"]["asked"], false);
    assert!(d["census_start"]["census_entry"].is_u64());
    assert!(d["points"].as_array().unwrap().len() > 10);
    // Where Newton converges from the transient's end, no census runs and the report has no
    // `census_start` (the documented outputs are unchanged).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
        .args("continue --param omega --from 6.2 --to 6.25 --json".split_whitespace())
        .output()
        .unwrap();
    let d: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(d.get("census_start").is_none());
    // A census entry that does not exist is bad input naming `orbit` and the entries there.
    let (code, err) = code_and_stderr(
        "continue --model sdof --param omega --from 4.4 --to 4.6 --section time --orbit 99",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(
            "invalid value 99 for `orbit`: allowed an entry of the census at omega = 4.4 on time"
        ),
        "{err}"
    );
    // A bad setting is still bad input, under its own name.
    let (code, err) = code_and_stderr("continue --model sdof --param omega --from 4.4 --to 4.4");
    assert_eq!(code, Some(2), "{err}");
}

#[test]
fn a_bad_value_exits_2() {
    for args in [
        "orbit --omega -3",
        "simulate --omega 6.3 --periods 0",
        // (a zero or negative gap is a preload: NaN is the bad value)
        "orbit --omega 6.3 --set contact.gap1=nan",
        "orbit --omega 6.3 --set nope=1",
    ] {
        let (code, err) = code_and_stderr(args);
        assert_eq!(code, Some(2), "{args}: {err}");
        assert!(err.starts_with("error: "), "{args}: {err}");
        assert!(!err.contains("numerical failure"), "{args}: {err}");
    }
}

#[test]
fn an_unwritable_output_exits_2() {
    let (code, err) =
        code_and_stderr("simulate --omega 6.3 --periods 3 --csv /nonexistent-dir/x.csv");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/nonexistent-dir/x.csv"), "{err}");
}
