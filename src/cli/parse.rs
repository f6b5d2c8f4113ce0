//! The command line into [`Cli`], with two repairs of clap's defaults that every option
//! shares:
//!
//! - a value that starts with a hyphen and reads as a number (`-1`, `-0`, `-1e300`, `-inf`,
//!   `-1,2`) after an option taking a value is that option's value: `--transient -1` was
//!   "unexpected argument '-1' found" (naming no option) for every option without
//!   `allow_negative_numbers`; it is passed on as `--transient=-1`, so the option's own parse
//!   or range check refuses it by name;
//! - a value clap cannot parse as the option's number type (`--periods 1e300`, `--periods -1`,
//!   `--threads 18446744073709551616`) is refused in the house form, `invalid value V for
//!   `--option`: allowed ...`, with the range the option's help states: clap said "invalid
//!   digit found in string" or "number too large to fit in target type", no range.

use super::args::Cli;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{CommandFactory, FromArgMatches};
use std::ffi::OsString;

/// Parse the process's arguments; on an error clap's report and exit code, or the house
/// message and exit 2 for a value of the wrong number form.
pub(super) fn parse_args() -> Cli {
    let args = join_hyphen_numbers(std::env::args_os().collect());
    let mut cmd = Cli::command();
    let parsed = cmd
        .try_get_matches_from_mut(&args)
        .and_then(|m| Cli::from_arg_matches(&m));
    match parsed {
        Ok(cli) => cli,
        Err(e) => {
            if let Some(msg) = number_message(&e, &cmd, &args) {
                // Not `eprintln!`: that panics when stderr is closed.
                let _ = std::io::Write::write_fmt(
                    &mut std::io::stderr(),
                    format_args!("error: {msg}\n"),
                );
                std::process::exit(2);
            }
            e.exit()
        }
    }
}

/// Whether `s` is a hyphen followed by a number (`-1`, `-.5`, `-1e300`, `-inf`, `-nan`) or a
/// list starting with one (`-1,2`).
fn hyphen_number(s: &str) -> bool {
    let Some(rest) = s.strip_prefix('-') else {
        return false;
    };
    let lower = rest.to_ascii_lowercase();
    rest.starts_with(|c: char| c.is_ascii_digit() || c == '.')
        || lower.starts_with("inf")
        || lower.starts_with("nan")
}

/// `--option VALUE` as `--option=VALUE` where VALUE is a [`hyphen_number`] and the option of
/// the subcommand (the first argument) takes a value; everything else as given.
pub(crate) fn join_hyphen_numbers(args: Vec<OsString>) -> Vec<OsString> {
    let cmd = Cli::command();
    let Some(sub) = args
        .get(1)
        .and_then(|a| a.to_str())
        .and_then(|n| cmd.find_subcommand(n))
    else {
        return args;
    };
    let takes_value = |long: &str| {
        sub.get_arguments()
            .any(|a| a.get_long() == Some(long) && a.get_action().takes_values())
    };
    let mut out = Vec::with_capacity(args.len());
    let mut i = 0;
    while i < args.len() {
        let (a, next) = (args[i].to_str(), args.get(i + 1).and_then(|n| n.to_str()));
        if a == Some("--") {
            out.extend(args[i..].iter().cloned());
            break;
        }
        if let (Some(a), Some(next)) = (a, next) {
            if let Some(long) = a.strip_prefix("--") {
                if !long.contains('=') && hyphen_number(next) && takes_value(long) {
                    out.push(OsString::from(format!("{a}={next}")));
                    i += 2;
                    continue;
                }
            }
        }
        out.push(args[i].clone());
        i += 1;
    }
    out
}

/// The house message for a value clap could not parse as the option's number type, or `None`
/// for any other error (clap's own report then).
fn number_message(e: &clap::Error, cmd: &clap::Command, args: &[OsString]) -> Option<String> {
    if e.kind() != ErrorKind::ValueValidation {
        return None;
    }
    let text = |k| match e.get(k) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        _ => None,
    };
    let arg = text(ContextKind::InvalidArg)?;
    let value = text(ContextKind::InvalidValue)?;
    let long = arg
        .strip_prefix("--")?
        .split([' ', '='])
        .next()?
        .to_string();
    let source = std::error::Error::source(e)?;
    let range = args
        .get(1)
        .and_then(|a| a.to_str())
        .and_then(|n| cmd.find_subcommand(n))
        .and_then(|s| s.get_arguments().find(|a| a.get_long() == Some(&long)))
        .and_then(|a| a.get_help().map(|h| h.to_string()))
        .and_then(|h| help_range(&h));
    let digits = "written in digits (no sign, point or exponent)";
    let allowed = if let Some(p) = source.downcast_ref::<std::num::ParseIntError>() {
        use std::num::IntErrorKind as K;
        match (p.kind(), &range) {
            (K::PosOverflow | K::NegOverflow, Some(r)) => format!("an integer in {r}"),
            (K::PosOverflow | K::NegOverflow, None) => {
                "a whole number small enough for the option (at most 20 digits)".into()
            }
            (_, Some(r)) => format!("an integer in {r}, {digits}"),
            (_, None) => format!("a whole number {digits}"),
        }
    } else if source.is::<std::num::ParseFloatError>() {
        "a number (such as 6.3, -2e-3)".into()
    } else {
        // clap's ranged integer parsers: "-1 is not in 0..=4294967295".
        let m = source.to_string();
        let r = m.split_once("is not in ")?.1.trim().to_string();
        format!("an integer in {}", range.unwrap_or(r))
    };
    Some(format!(
        "invalid value '{}' for `--{long}`: allowed {allowed}",
        crate::files::escape_control(&value)
    ))
}

/// The integer range an option's help states (`1..=1e6` in "Forcing periods recorded,
/// 1..=1e6"), or `None`.
fn help_range(help: &str) -> Option<String> {
    help.split_whitespace()
        .find(|w| w.contains("..="))
        .map(|w| {
            w.trim_start_matches('(')
                .trim_end_matches([',', ';', '.', ')'])
                .to_string()
        })
        .filter(|r| r.split("..=").all(|end| end.parse::<f64>().is_ok()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joined(line: &str) -> Vec<String> {
        let args: Vec<OsString> = line.split_whitespace().map(OsString::from).collect();
        join_hyphen_numbers(args)
            .into_iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn a_negative_number_after_an_option_is_its_value() {
        assert_eq!(
            joined("vi orbit --transient -1 --omega -inf --json"),
            ["vi", "orbit", "--transient=-1", "--omega=-inf", "--json"]
        );
        assert_eq!(
            joined("vi random --band -1,2 --rms -0"),
            ["vi", "random", "--band=-1,2", "--rms=-0"]
        );
        // A flag stays a flag; a flag taking no value is not joined.
        assert_eq!(
            joined("vi simulate --json -1"),
            ["vi", "simulate", "--json", "-1"]
        );
        assert_eq!(
            joined("vi simulate --csv -h"),
            ["vi", "simulate", "--csv", "-h"]
        );
    }

    #[test]
    fn the_range_of_a_help_text() {
        assert_eq!(
            help_range("Forcing periods recorded, 1..=1e6").as_deref(),
            Some("1..=1e6")
        );
        assert_eq!(
            help_range("Cells per axis (2..=2000)").as_deref(),
            Some("2..=2000")
        );
        assert_eq!(help_range("Branch-switching depth 0..8: follow"), None);
        assert_eq!(help_range("Map iterates k"), None);
    }
}
