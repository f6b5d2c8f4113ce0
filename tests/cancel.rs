//! The cancellation hook (`vibroimpact::cancel`): a requested cancel stops a long `simulate`
//! run quickly with `Error::Interrupted`, and once reset the next run computes as before.
//!
//! One test function only: the request is process-wide, and tests of one binary run in
//! parallel.

use std::time::{Duration, Instant};
use vibroimpact::model::ModelConfig;
use vibroimpact::scene::{self, RunOptions, Task};
use vibroimpact::{cancel, Error, ErrorKind};

fn simulate(periods: u64) -> Task {
    scene::parse_json(
        &format!(r#"{{"kind": "simulate", "omega": 6.5, "periods": {periods}}}"#),
        "task",
    )
    .unwrap()
}

/// The run's `--json` document (with `json`: the events kept, at most 1e6 periods).
fn run(task: &Task, json: bool) -> Result<String, Error> {
    let opts = RunOptions { quiet: true, json };
    let r = scene::run(&ModelConfig::default(), task, opts)?;
    Ok(r.report.json().unwrap())
}

#[test]
fn a_requested_cancel_stops_a_long_simulate_with_interrupted_and_reset_restores_runs() {
    let _guard = cancel::Guard::new();
    let reference = run(&simulate(20), true).unwrap();
    // 1e8 periods: hours of computation, so only the cancel can end it within the test.
    let long = std::thread::spawn(|| run(&simulate(100_000_000), false));
    std::thread::sleep(Duration::from_millis(300));
    assert!(!long.is_finished(), "the long run ended before the cancel");
    let asked = Instant::now();
    cancel::request();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(long.join()).unwrap());
    // 5 s: a period takes microseconds, so the run stops at once; the bound leaves room for
    // a loaded machine (the check is that the run does not go on to its end).
    let outcome = rx
        .recv_timeout(Duration::from_secs(5))
        .expect("the cancelled run did not return within 5 s")
        .expect("the cancelled run panicked");
    let waited = asked.elapsed();
    match outcome {
        Err(e @ Error::Interrupted(_)) => {
            assert_eq!(e.kind(), ErrorKind::Numerical);
            assert!(e.to_string().contains("interrupted"), "{e}");
        }
        other => panic!("expected Error::Interrupted, got {other:?}"),
    }
    assert!(waited < Duration::from_secs(5));
    // While requested, a new run is interrupted too; after the reset it computes the same
    // document as before the cancel.
    assert!(matches!(
        run(&simulate(20), true),
        Err(Error::Interrupted(_))
    ));
    cancel::reset();
    assert_eq!(run(&simulate(20), true).unwrap(), reference);
    assert_eq!(
        cancel::progress().1,
        20,
        "the simulate ticks record its total periods"
    );
}
