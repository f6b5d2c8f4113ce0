//! The binary helpers of the command-line tests (`tests/cli/`): run `vibroimpact` with
//! arguments, fresh temporary directories, and the common check of a rejected input.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
}

/// Run the binary with `args`.
pub fn run<S: AsRef<OsStr>>(args: &[S]) -> Output {
    bin().args(args).output().expect("run vibroimpact")
}

/// A fresh directory for one test: temp dir + process id + the calling file's stem + test name
/// (the files of the `cli` test binary run in one process, so `test` need only be unique within
/// its file).
#[track_caller]
pub fn temp_dir(test: &str) -> PathBuf {
    let file = Path::new(std::panic::Location::caller().file())
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let d = std::env::temp_dir().join(format!(
        "vibroimpact-cli-{}-{file}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create temp dir");
    d
}

/// Write a test input file `name` in `dir`; its path.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write test input");
    p.to_string_lossy().into_owned()
}

/// Owned arguments.
pub fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// Owned arguments from one string split at whitespace.
pub fn w(line: &str) -> Vec<String> {
    line.split_whitespace().map(String::from).collect()
}

/// A path as an argument.
pub fn p(path: &Path) -> String {
    path.to_string_lossy().into_owned()
}

/// A rejected input: exit code 2, `error` and every `expect` substring on stderr, no panic,
/// nothing on stdout, and none of `files` written.
pub fn assert_rejected<S: AsRef<OsStr> + std::fmt::Debug>(
    args: &[S],
    expect: &[&str],
    files: &[&Path],
) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: stderr {err}");
    assert!(err.contains("error"), "args {args:?}: stderr {err}");
    for e in expect {
        assert!(err.contains(e), "args {args:?}: stderr lacks {e:?}: {err}");
    }
    assert!(!err.contains("panicked"), "args {args:?}: {err}");
    assert!(
        o.stdout.is_empty(),
        "args {args:?}: stdout {}",
        String::from_utf8_lossy(&o.stdout)
    );
    for f in files {
        assert!(!f.exists(), "args {args:?}: {} was written", f.display());
    }
}
