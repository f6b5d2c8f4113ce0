//! Every numeric option of every task subcommand at extreme values, each on cheap base
//! arguments that make a valid run short: +-1e300, 1e-300, 0, -0, nan, +-inf, -1, 2^64, and
//! the ends of the allowed range an exit-2 message states and one past each (a comma or `K/N`
//! option gets them per component). Each run must exit 0, 2 or 3, never by a signal or a panic;
//! exit 2 names the option (its long name, `--name` or `` `name` ``) and what is allowed; exit
//! 3 states its cause (`error: numerical failure: CAUSE`); exit 0 prints no `inf`, `NaN` or
//! `null` where a number stands (stdout, the CSV, JSON and SVG files written); exit 2 or 3
//! writes no file. A run still going at the watchdog must show a progress line on stderr, a
//! terminal (a pseudo-terminal), by then: it is killed and passes (the rule of the tool: no
//! long run without a bound and a progress line). A second test parses each subcommand's
//! `--help` and fails on an option taking a value that is neither in [`ROWS`] nor in
//! [`NOT_NUMERIC`], so that a new numeric option cannot escape the table.

use crate::support::cli;

mod child;
mod rows;

use child::{drain, plain, pty, settle};
use rows::{Row, INPUTS, NOT_NUMERIC, ROWS};

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use serde_json::Value;
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The fixed extremes of every option (and component).
const EXTREMES: [&str; 10] = [
    "1e300",
    "-1e300",
    "1e-300",
    "0",
    "-0",
    "nan",
    "inf",
    "-inf",
    "-1",
    "18446744073709551616",
];

/// The watchdog: a run still going after this long must have drawn a progress line; it is
/// killed then, or already after [`EARLY`] once its progress line is seen (a long run, bounded
/// and reporting: nothing more to learn from it).
const WATCHDOG: Duration = Duration::from_secs(15);
const EARLY: Duration = Duration::from_secs(5);

/// How one run ended.
enum Outcome {
    Exit(i32),
    /// Killed at the watchdog after drawing progress.
    Long,
}

/// Fields that are `null` by their schema where they do not apply (a base run may not show
/// them): the rotation angle of a bifurcation that is not a Neimark-Sacker point, the impact
/// counts of one that is not an impact-count change (`continuation::Bifurcation`).
const OPTIONAL: &[&str] = &[".bifurcations[].angle", ".bifurcations[].impacts"];

/// Whether `v` holds a non-finite string, or a `null` at a path (array indices dropped) that
/// was not `null` in the base run (`allowed`): the first such path.
fn non_number(v: &Value, path: &str, allowed: &BTreeSet<String>) -> Option<String> {
    match v {
        Value::Null => {
            (!allowed.contains(path) && !OPTIONAL.contains(&path)).then(|| format!("{path} = null"))
        }
        Value::String(s) => {
            crate::extreme_keys::non_finite_text(s).then(|| format!("{path} = {s}"))
        }
        Value::Array(a) => a
            .iter()
            .find_map(|x| non_number(x, &format!("{path}[]"), allowed)),
        Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| non_number(x, &format!("{path}.{k}"), allowed)),
        _ => None,
    }
}

/// The paths (array indices dropped) that hold `null` in `v`.
fn null_paths(v: &Value, path: &str, out: &mut BTreeSet<String>) {
    match v {
        Value::Null => {
            out.insert(path.to_string());
        }
        Value::Array(a) => a
            .iter()
            .for_each(|x| null_paths(x, &format!("{path}[]"), out)),
        Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| null_paths(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

/// A word of `text` that reads as a non-finite number (`inf`, `-inf`, `NaN`, `infinity`;
/// `null` too in a CSV): the first.
fn non_finite_word(text: &str, csv: bool) -> Option<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '+' || c == '-' || c == '.'))
        .find(|w| {
            let t = w.trim_start_matches(['+', '-']).to_ascii_lowercase();
            matches!(t.as_str(), "inf" | "nan" | "infinity") || (csv && t == "null")
        })
        .map(str::to_string)
}

/// An exit 3 states its cause: `error: numerical failure: CAUSE`, the cause not empty.
fn states_a_cause(stderr: &str) -> bool {
    stderr
        .lines()
        .filter_map(|l| l.trim().strip_prefix("error: numerical failure: "))
        .any(|cause| cause.trim().len() > 3)
}

/// Whether `stderr` names `option`: `--option` (not the head of a longer name) or
/// `` `option` `` with `_` for `-` (the scene field), or its indexed form (`` `vary[0]... ``).
fn names_option(stderr: &str, option: &str) -> bool {
    let long = format!("--{option}");
    let by_flag = stderr.match_indices(&long).any(|(i, _)| {
        stderr[i + long.len()..]
            .chars()
            .next()
            .is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '-' || c == '_'))
    });
    let field = format!("`{}", option.replace('-', "_"));
    let by_field = stderr.match_indices(&field).any(|(i, _)| {
        stderr[i + field.len()..]
            .chars()
            .next()
            .is_some_and(|c| matches!(c, '`' | '[' | '.'))
    });
    by_flag || by_field
}

/// Whether an exit-2 message names `option` or, for a refused combination, another option of
/// `args` (`--step` when `--to` makes the range too wide for it) or a model key given as a
/// value (`--param2 sdof.beta` refusing `--from2 1e300` as `sdof.beta`).
fn names_an_input(stderr: &str, option: &str, args: &[String]) -> bool {
    names_option(stderr, option)
        || args.iter().any(|a| {
            a.strip_prefix("--")
                .is_some_and(|o| o != option && names_option(stderr, o))
                || (a.contains('.') && !a.contains('/') && stderr.contains(&format!("`{a}`")))
        })
}

/// Whether an exit-2 message states what is allowed: the house form (`allowed ...`) or
/// clap's list of choices.
fn states_allowed(stderr: &str) -> bool {
    stderr.contains("allowed") || stderr.contains("possible values")
}

/// The base arguments of `row` with `value` for its option.
fn args_of(row: &Row, value: &str, out: &Path, inputs: &Path) -> Vec<String> {
    let base = row
        .base
        .replace("{o}", &cli::p(out))
        .replace("{i}", &cli::p(inputs));
    let mut toks = cli::w(&base);
    let flag = format!("--{}", row.option);
    if let Some(i) = toks.iter().position(|t| *t == flag) {
        toks.drain(i..(i + 2).min(toks.len()));
    }
    toks.push(flag);
    toks.push(value.to_string());
    toks
}

/// `row`'s value with component `k` set to `x`, the others at their defaults.
fn value_of(row: &Row, k: usize, x: &str) -> String {
    let mut out = String::new();
    let mut parts = row.template.split("{}");
    out.push_str(parts.next().unwrap_or(""));
    for (j, p) in parts.enumerate() {
        out.push_str(if j == k { x } else { row.defaults[j] });
        out.push_str(p);
    }
    out
}

/// The files in `dir`.
fn files_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default()
}

/// The checks of one exit-0 run's outputs: stdout (JSON with `--json`, else text) and every
/// file written; `allowed` the null paths of the base run's JSON.
fn check_outputs(
    args: &[String],
    stdout: &[u8],
    dir: &Path,
    allowed: &BTreeSet<String>,
) -> Result<(), String> {
    if args.iter().any(|a| a == "--json") {
        let doc: Value = serde_json::from_slice(stdout)
            .map_err(|e| format!("stdout is not one JSON document ({e})"))?;
        if let Some(p) = non_number(&doc, "", allowed) {
            return Err(format!("stdout: a non-number at {p}"));
        }
    } else if let Some(w) = non_finite_word(&String::from_utf8_lossy(stdout), false) {
        return Err(format!("stdout prints `{w}`"));
    }
    for f in files_in(dir) {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        let name = f.file_name().unwrap_or_default().to_string_lossy();
        let bad = if name.ends_with(".json") {
            match serde_json::from_str::<Value>(&text) {
                Ok(doc) => non_number(&doc, "", allowed),
                Err(e) => Some(format!("not JSON ({e})")),
            }
        } else {
            non_finite_word(&text, name.ends_with(".csv"))
        };
        if let Some(b) = bad {
            return Err(format!("{name}: `{b}`"));
        }
    }
    Ok(())
}

/// What the runs share: the input directory, a counter for fresh output directories, the null
/// paths of each row's base run.
struct Bench {
    root: PathBuf,
    inputs: PathBuf,
    next: AtomicUsize,
    allowed: Vec<BTreeSet<String>>,
}

impl Bench {
    fn new(root: PathBuf) -> Bench {
        let inputs = root.join("inputs");
        std::fs::create_dir_all(&inputs).expect("inputs dir");
        for (name, text) in INPUTS {
            cli::write(&inputs, name, text);
        }
        Bench {
            root,
            inputs,
            next: AtomicUsize::new(0),
            allowed: Vec::new(),
        }
    }

    fn fresh_dir(&self) -> PathBuf {
        let d = self
            .root
            .join(format!("o{}", self.next.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(&d).expect("output dir");
        d
    }

    /// Run `args` with stdout piped and stderr on a pseudo-terminal (a pipe without one), under
    /// the watchdog: the outcome, stdout, stderr (`\r` dropped).
    fn spawn(&self, args: &[String]) -> Result<(Outcome, Vec<u8>, String), String> {
        let mut cmd = cli::bin();
        cmd.args(args).stdout(Stdio::piped()).stdin(Stdio::null());
        // The parent keeps a copy of the slave: the child's exit is then no hangup, whose race
        // with the kernel's flush of the last writes can drop them (seen on a CI machine: a
        // message cut after `error:`). The copy is closed once the text has stopped growing.
        let (master, keep_slave) = match pty().and_then(|(m, s)| Some((m, s.try_clone().ok()?, s)))
        {
            Some((master, keep, slave)) => {
                cmd.stderr(Stdio::from(slave));
                (Some(master), Some(keep))
            }
            None => {
                cmd.stderr(Stdio::piped());
                (None, None)
            }
        };
        let mut child = cmd.spawn().map_err(|e| format!("{args:?}: spawn: {e}"))?;
        // The slave's copy in `cmd` closes here; the parent's copy ends the master later.
        drop(cmd);
        let out = drain(child.stdout.take().expect("stdout"));
        let err_buf = std::sync::Arc::new(Mutex::new(Vec::new()));
        let err = {
            let buf = err_buf.clone();
            let reader: Box<dyn Read + Send> = match master {
                Some(m) => Box::new(m),
                None => Box::new(child.stderr.take().expect("stderr")),
            };
            std::thread::spawn(move || {
                let mut r = reader;
                let mut b = [0u8; 4096];
                while let Ok(n) = r.read(&mut b) {
                    if n == 0 {
                        break;
                    }
                    buf.lock().unwrap().extend_from_slice(&b[..n]);
                }
            })
        };
        let start = Instant::now();
        let shows_progress = || {
            let b = err_buf.lock().unwrap();
            let t = String::from_utf8_lossy(&b);
            t.lines()
                .any(|l| !l.trim().is_empty() && !l.trim_start().starts_with("error"))
        };
        let outcome = loop {
            if let Some(st) = child.try_wait().map_err(|e| e.to_string())? {
                use std::os::unix::process::ExitStatusExt;
                match (st.code(), st.signal()) {
                    (Some(c), _) => break Outcome::Exit(c),
                    (None, s) => {
                        settle(&err_buf);
                        drop(keep_slave);
                        let _ = err.join();
                        let e = String::from_utf8_lossy(&err_buf.lock().unwrap()).into_owned();
                        return Err(format!("{args:?}: killed by signal {s:?}; stderr {e}"));
                    }
                }
            }
            let t = start.elapsed();
            if (t > EARLY && shows_progress()) || t > WATCHDOG {
                let progress = shows_progress();
                let _ = child.kill();
                let _ = child.wait();
                if !progress {
                    return Err(format!(
                        "{args:?}: still running after {WATCHDOG:?} with no progress line on \
                         stderr (a terminal)"
                    ));
                }
                break Outcome::Long;
            }
            std::thread::sleep(Duration::from_millis(3));
        };
        let stdout = out.join().unwrap_or_default();
        settle(&err_buf);
        drop(keep_slave);
        let _ = err.join();
        let stderr = plain(&String::from_utf8_lossy(&err_buf.lock().unwrap()));
        Ok((outcome, stdout, stderr))
    }

    /// Run `row` with component `k` at `x`; check the outcome. `Ok(Some(stderr))` for an exit
    /// 2 (its message, for the range it states), `Ok(None)` otherwise.
    fn check(&self, i: usize, k: usize, x: &str) -> Result<Option<String>, String> {
        let row = &ROWS[i];
        let dir = self.fresh_dir();
        let args = args_of(row, &value_of(row, k, x), &dir, &self.inputs);
        let (outcome, stdout, err) = self.spawn(&args)?;
        let line = format!("vibroimpact {}", args.join(" "));
        let fail = |what: &str| Err(format!("{line}: {what}; stderr: {}", err.trim()));
        if err.contains("panicked") {
            return fail("panicked");
        }
        let written: Vec<_> = files_in(&dir)
            .iter()
            .map(|f| {
                f.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        let result = match outcome {
            Outcome::Long => Ok(None),
            Outcome::Exit(0) => match check_outputs(&args, &stdout, &dir, &self.allowed[i]) {
                Ok(()) => Ok(None),
                Err(e) => fail(&e),
            },
            Outcome::Exit(c @ (2 | 3)) if !written.is_empty() => {
                fail(&format!("exit {c} and wrote {written:?}"))
            }
            Outcome::Exit(2) if !names_an_input(&err, row.option, &args) => {
                fail(&format!("exit 2 without naming `--{}`", row.option))
            }
            Outcome::Exit(2) if !states_allowed(&err) => {
                fail("exit 2 without stating what is allowed")
            }
            Outcome::Exit(2) => Ok(Some(err.clone())),
            Outcome::Exit(3) if states_a_cause(&err) => Ok(None),
            Outcome::Exit(3) => fail("exit 3 without `numerical failure: CAUSE`"),
            Outcome::Exit(c) => fail(&format!("exit {c}")),
        };
        let _ = std::fs::remove_dir_all(&dir);
        result
    }

    /// The base run of every row (each must exit 0 within the watchdog): the null paths of its
    /// JSON are those allowed in the extreme runs.
    fn base_runs(&mut self) {
        let mut by_base: Vec<(&str, BTreeSet<String>)> = Vec::new();
        for row in ROWS {
            if by_base.iter().any(|(b, _)| *b == row.base) {
                continue;
            }
            let dir = self.fresh_dir();
            let base = row
                .base
                .replace("{o}", &cli::p(&dir))
                .replace("{i}", &cli::p(&self.inputs));
            let args = cli::w(&base);
            let (outcome, stdout, err) = self.spawn(&args).unwrap();
            assert!(
                matches!(outcome, Outcome::Exit(0)),
                "base run {args:?} did not exit 0: {err}"
            );
            let mut nulls = BTreeSet::new();
            if let Ok(doc) = serde_json::from_slice::<Value>(&stdout) {
                null_paths(&doc, "", &mut nulls);
            }
            for f in files_in(&dir) {
                if let Ok(doc) = serde_json::from_slice::<Value>(&std::fs::read(&f).unwrap()) {
                    null_paths(&doc, "", &mut nulls);
                }
            }
            by_base.push((row.base, nulls));
            let _ = std::fs::remove_dir_all(&dir);
        }
        self.allowed = ROWS
            .iter()
            .map(|row| {
                by_base
                    .iter()
                    .find(|(b, _)| *b == row.base)
                    .map(|(_, n)| n.clone())
                    .unwrap_or_default()
            })
            .collect();
    }
}

/// A number as an argument: an integer without a fraction where it is one, else the shortest
/// round trip.
fn arg_of(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e19 {
        format!("{}", x as i128)
    } else {
        format!("{x:e}")
    }
}

/// The ends of the range an exit-2 message states after `allowed` (`A..=B`, `[A, B]`,
/// `(A, B]`, `>= A`, `> A`, `<= B`, `< B`) and one past each closed end: the values to try.
fn range_values(stderr: &str) -> Vec<String> {
    let Some(at) = stderr.find("allowed") else {
        return Vec::new();
    };
    let text = &stderr[at..];
    let integer = text.contains("integer") || text.contains("..=");
    let num = |s: &str| -> Option<f64> {
        let t = s.trim().trim_end_matches([',', ')', ']', ';', ':']);
        t.parse::<f64>().ok().filter(|x| x.is_finite())
    };
    let past = |end: f64, up: bool| -> f64 {
        if integer {
            if up {
                end + 1.0
            } else {
                end - 1.0
            }
        } else {
            let d = (end.abs() * 1e-9).max(1e-12);
            if up {
                end + d
            } else {
                end - d
            }
        }
    };
    let mut out = Vec::new();
    let words: Vec<&str> = text.split_whitespace().collect();
    for (j, w) in words.iter().enumerate() {
        if let Some((a, b)) = w.split_once("..=") {
            if let (Some(lo), Some(hi)) = (num(a), num(b)) {
                out.extend([lo, hi, past(lo, false), past(hi, true)]);
                break;
            }
        }
        if let (Some(open), Some(next)) = (w.chars().next(), words.get(j + 1)) {
            if matches!(open, '[' | '(') {
                if let (Some(lo), Some(hi)) = (num(&w[1..]), num(next)) {
                    let hi_closed = next.contains(']');
                    out.extend([lo, hi]);
                    if open == '[' {
                        out.push(past(lo, false));
                    }
                    if hi_closed {
                        out.push(past(hi, true));
                    }
                    break;
                }
            }
        }
        if let (Some(op), Some(next)) = (Some(*w), words.get(j + 1)) {
            if let Some(e) = num(next) {
                match op {
                    ">=" => out.extend([e, past(e, false)]),
                    ">" => out.push(e),
                    "<=" => out.extend([e, past(e, true)]),
                    "<" => out.push(e),
                    _ => continue,
                }
                break;
            }
        }
    }
    out.into_iter().map(arg_of).collect()
}

/// Run `cases` (row, component, value) on two threads; the failures, and the exit-2 messages
/// by (row, component).
fn run_all(
    bench: &Bench,
    cases: &[(usize, usize, String)],
) -> (Vec<String>, Vec<(usize, usize, String)>) {
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let refusals = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let n = next.fetch_add(1, Ordering::Relaxed);
                let Some((i, k, x)) = cases.get(n) else {
                    break;
                };
                match bench.check(*i, *k, x) {
                    Err(e) => {
                        eprintln!("FAIL {e}");
                        failures.lock().unwrap().push(e)
                    }
                    Ok(Some(msg)) => refusals.lock().unwrap().push((*i, *k, msg)),
                    Ok(None) => {}
                }
            });
        }
    });
    (
        failures.into_inner().unwrap(),
        refusals.into_inner().unwrap(),
    )
}

/// The number of numeric components of `row`'s value.
fn components(row: &Row) -> usize {
    row.template.matches("{}").count()
}

#[test]
fn every_numeric_option_at_its_extremes_exits_cleanly() {
    let t0 = Instant::now();
    let mut bench = Bench::new(cli::temp_dir("extremes"));
    bench.base_runs();
    let mut cases = Vec::new();
    for (i, row) in ROWS.iter().enumerate() {
        for k in 0..components(row) {
            for x in EXTREMES {
                cases.push((i, k, x.to_string()));
            }
        }
    }
    let (mut failures, refusals) = run_all(&bench, &cases);
    // The ends of each stated range and one past them, once per (row, component).
    let mut ends = BTreeSet::new();
    for (i, k, msg) in &refusals {
        for v in range_values(msg) {
            if !EXTREMES.contains(&v.as_str()) {
                ends.insert((*i, *k, v));
            }
        }
    }
    let ends: Vec<_> = ends.into_iter().collect();
    let (more, _) = run_all(&bench, &ends);
    failures.extend(more);
    eprintln!(
        "extreme options: {} rows, {} fixed cases, {} range-end cases, {:.1} s",
        ROWS.len(),
        cases.len(),
        ends.len(),
        t0.elapsed().as_secs_f64()
    );
    failures.sort();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// A random option (and component) at any finite value, any magnitude.
#[test]
fn a_random_option_at_any_finite_value_exits_cleanly() {
    let mut bench = Bench::new(cli::temp_dir("random"));
    bench.base_runs();
    let mut runner = TestRunner::new(Config {
        cases: 24,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        any::<prop::sample::Index>(),
        any::<prop::sample::Index>(),
        prop_oneof![
            (-300i32..=300, -9.0f64..9.0).prop_map(|(e, m)| m * 10f64.powi(e)),
            (-3i64..=100_000).prop_map(|n| n as f64),
        ],
    );
    runner
        .run(&strategy, |(i, k, x)| {
            let i = i.index(ROWS.len());
            let k = k.index(components(&ROWS[i]));
            bench
                .check(i, k, &arg_of(x))
                .map(|_| ())
                .map_err(TestCaseError::fail)
        })
        .unwrap();
}

/// The options taking a value of every subcommand's `--help`: each is in [`ROWS`] (a number)
/// or [`NOT_NUMERIC`], or is a choice (`[possible values: ...]`).
#[test]
fn option_table_covers_every_help() {
    let top = String::from_utf8_lossy(&cli::run(&["--help"]).stdout).into_owned();
    let subcommands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .filter(|c| c != "help")
        .collect();
    assert!(subcommands.len() >= 19, "{subcommands:?}");
    let mut missing = Vec::new();
    for sub in &subcommands {
        let help = String::from_utf8_lossy(&cli::run(&[sub.as_str(), "-h"]).stdout).into_owned();
        for line in help.lines() {
            let l = line.trim_start();
            let l = l
                .split_once(", ")
                .filter(|(s, _)| s.len() == 2)
                .map_or(l, |(_, r)| r);
            let Some(rest) = l.strip_prefix("--") else {
                continue;
            };
            let (name, tail) = rest.split_once(' ').unwrap_or((rest, ""));
            if !tail.trim_start().starts_with('<') || tail.contains("[possible values:") {
                continue;
            }
            let known = ROWS.iter().any(|r| r.task == sub && r.option == name)
                || NOT_NUMERIC.contains(&name);
            if !known {
                missing.push(format!("{sub} --{name}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "options taking a value in neither ROWS nor NOT_NUMERIC: {missing:?}"
    );
    // And every row names an option of its subcommand.
    for row in ROWS {
        let help = String::from_utf8_lossy(&cli::run(&[row.task, "-h"]).stdout).into_owned();
        assert!(
            help.contains(&format!("--{} <", row.option)),
            "{} has no option --{}",
            row.task,
            row.option
        );
    }
}

/// The defects this test found, one case each (docs/bad-input.md, "Task options at their
/// extremes"): the message names the option and what is allowed, exit 2.
#[test]
fn refused_option_values_name_the_option_and_the_allowed_range() {
    let cases: &[(&str, &[&str])] = &[
        // clap's "invalid digit found in string": no range.
        (
            "simulate --omega 6.3 --periods 1e300",
            &["`--periods`", "allowed an integer in 1..=1e9, written in digits"],
        ),
        (
            "trajectory --omega 6.3 --periods 18446744073709551616",
            &["`--periods`", "allowed an integer in 1..=1e6"],
        ),
        // "unexpected argument '-1' found": no option named.
        (
            "orbit --omega 6.3 --transient -1",
            &["`--transient`", "allowed an integer in 0..=1e7"],
        ),
        (
            "simulate --periods 2 --omega -inf",
            &["`omega`", "allowed a finite number > 0"],
        ),
        // A scene field named where the command line has another name.
        (
            "montecarlo --band 0.2,8 --rms 0.015 --samples 2 --depth 0",
            &["`wear_depth` (`--depth`)", "(0, 1000]"],
        ),
        (
            "random --band 1e300,8 --rms 0.015",
            &["`spectrum.lo` (`--band`)", "allowed a number in [0, 1e4)"],
        ),
        (
            "curve --model sdof --kind flip --param2 sdof.beta --from2 50 --to2 51 --start 4.3 --step 0",
            &["`step2` (`--step`)", "> 0"],
        ),
        (
            "wear --omega 6.3 --to-gap 1.05 --targets 0",
            &["`targets`:", "finite gaps > 0"],
        ),
        // "allowed 2 max_period ..= 1e7": the end as a number.
        (
            "map --model sdof --from 2 --to 2.2 --steps 2 --param2 sdof.beta --from2 50 --to2 51 --steps2 2 --iterates 4",
            &["`iterates`", "32..=1e7", "max_period = 16"],
        ),
    ];
    for (line, expect) in cases {
        cli::assert_rejected(&cli::w(line), expect, &[]);
    }
}

/// A long run of a task without a bar of its own (`lyapunov`, `orbit`'s transient) and the
/// transient before a bar's first unit (`diagram`) show a line on a terminal within seconds.
#[test]
fn a_long_transient_shows_a_progress_line() {
    if pty().is_none() {
        eprintln!("no pseudo-terminal: skipped");
        return;
    }
    let bench = Bench::new(cli::temp_dir("ticker"));
    for line in [
        "lyapunov --model sdof --omega 4.4 --transient 5 --iterates 10000000",
        "orbit --model sdof --omega 4.4 --transient 10000000",
        "diagram --model sdof --from 2 --to 2.2 --steps 2 --transient 10000000 --threads 1",
    ] {
        let (outcome, _, err) = bench.spawn(&cli::w(line)).unwrap();
        assert!(
            matches!(outcome, Outcome::Long),
            "{line}: not a long run with a progress line: {err}"
        );
    }
}
