//! The output paths of a command through the binary: a target the process cannot replace is
//! refused before the run with every old file intact, a path that cannot name an output file
//! is refused naming it, and a sharded run names its part's own file.

use crate::support::cli;

use cli::{assert_rejected, p, temp_dir};
use std::path::Path;
use std::process::Command;

/// Every entry of `dir`, sorted (temporary and aside files start with `.`: none is hidden).
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const MAP: &str = "map --model sdof --from 2 --to 2.2 --steps 2 --param2 sdof.beta --from2 50 \
                   --to2 51 --steps2 2 --transient 20 --iterates 40";

/// `map --out n.json --csv o.csv --svg n.svg` with o.csv immutable (`chattr +i`): exit 2 naming
/// o.csv and why, o.csv as it was, neither new file, no temporary file. Needs the attribute
/// (root on ext4 here); elsewhere it says so and checks nothing, the library's rollback test
/// (`tests/files/transaction.rs`) covering the commit by another route.
#[test]
fn an_immutable_output_is_refused_before_the_run_and_nothing_is_written() {
    let d = temp_dir("immutable");
    let (n, o, svg) = (d.join("n.json"), d.join("o.csv"), d.join("n.svg"));
    std::fs::write(&o, "old").unwrap();
    let chattr = |flag: &str| {
        Command::new("chattr")
            .arg(flag)
            .arg(&o)
            .output()
            .is_ok_and(|r| r.status.success())
    };
    if !chattr("+i") {
        eprintln!("chattr +i not available here: immutable output not exercised");
        return;
    }
    let mut a = cli::w(MAP);
    a.extend([
        "--out".into(),
        p(&n),
        "--csv".into(),
        p(&o),
        "--svg".into(),
        p(&svg),
    ]);
    let r = cli::run(&a);
    assert!(chattr("-i"));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("o.csv: refusing to replace it"), "{err}");
    assert!(err.contains("immutable"), "{err}");
    assert_eq!(std::fs::read_to_string(&o).unwrap(), "old");
    assert_eq!(entries(&d), ["o.csv"]);
}

/// A part K/N (N > 1) without `--out` was printed and dropped, or (`run` with a scene naming
/// its own `out`) written over the whole study's document: refused naming `out`, nothing
/// written. A whole `1/1` needs no file.
#[test]
fn a_shard_without_its_own_out_is_refused() {
    let d = temp_dir("shard");
    let scene_out = d.join("whole.json");
    let scene = cli::write(
        &d,
        "diagram.json",
        &format!(
            r#"{{"model": {{"model": "sdof"}}, "task": {{"kind": "diagram", "from": 3.5,
               "to": 5.0, "steps": 4, "transient": 10, "keep": 5, "out": "{}"}}}}"#,
            p(&scene_out)
        ),
    );
    let cal = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("validation/slurm/cases/calibrate.json");
    let diagram = "diagram --from 6.3 --to 6.35 --steps 4 --transient 10 --keep 5 --shard";
    let map = format!("{MAP} --shard");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            cli::w(&format!("{diagram} 1/2")),
            "a file for the part's document",
        ),
        (
            cli::w(&format!("{map} 2/2")),
            "a file for the part's document",
        ),
        (
            cli::s(&[
                "calibrate",
                "--scene",
                &p(&cal),
                "--shard",
                "1/4",
                "--quiet",
            ]),
            "a file for the part's document",
        ),
        (
            cli::s(&["run", &scene, "--allow-outside-paths", "--shard", "1/2"]),
            "a file given by --out with --shard",
        ),
    ];
    for (a, why) in &cases {
        assert_rejected(a, &["`out`", why], &[&scene_out]);
    }
    assert_eq!(entries(&d), ["diagram.json"]);
    let whole = cli::run(&cli::w(&format!("{diagram} 1/1")));
    assert_eq!(whole.status.code(), Some(0));
}

/// A path that cannot name an output file is refused before the run, naming the path (its
/// control characters escaped, so the message stays one line) and why: a control character
/// (`--out` with a newline forged a `wrote PATH` line), a last component `.` or `..` (`--svg .`
/// of `wear` wrote the dotfiles `.-ratio.svg`, ...), for a figure prefix as for a file.
#[test]
fn a_path_that_names_no_file_is_refused() {
    let d = temp_dir("names");
    let forged = d.join("a\nwrote /etc/passwd");
    let wear = "wear --omega 9.9 --to-gap 1.1 --step 0.05 --transient 300 --set contact.gap2=1.0";
    let random = "random --band 0.2,8 --rms 0.015 --seed 3 --batch-factor 1 --transient-factor 1";
    let sim = "simulate --omega 6.3 --periods 3";
    let ctrl = "the path contains a control character";
    let dot = "the path ends in `.`, `..` or a root";
    let under = |name: &str| format!("{}/{name}", p(&d));
    let cases: Vec<(Vec<String>, String, &str)> = vec![
        (
            [cli::w(sim), vec!["--csv".into(), p(&forged)]].concat(),
            format!("{}: not a file name", p(&d.join("a\\nwrote /etc/passwd"))),
            ctrl,
        ),
        (
            [cli::w(sim), vec!["--csv".into(), under("x\u{1b}[31m.csv")]].concat(),
            "x\\u{1b}[31m.csv: not a file name".into(),
            ctrl,
        ),
        (
            [cli::w(wear), vec!["--svg".into(), under(".")]].concat(),
            format!("{}/.: not a file name", p(&d)),
            dot,
        ),
        (
            [cli::w(random), vec!["--svg".into(), under("sub/..")]].concat(),
            "sub/..: not a file name".into(),
            dot,
        ),
        (
            [cli::w(sim), vec!["--csv".into(), under("x/.")]].concat(),
            "x/.: not a file name".into(),
            dot,
        ),
        (
            [
                cli::w("trajectory --omega 6.3 --periods 2"),
                vec!["--svg".into(), under("..")],
            ]
            .concat(),
            "..: not a file name".into(),
            dot,
        ),
    ];
    for (a, named, why) in &cases {
        assert_rejected(a, &[named, why], &[]);
        let r = cli::run(a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(err.lines().count(), 1, "one line: {err}");
        assert!(!err.contains("\nwrote"), "{err}");
    }
    assert!(entries(&d).is_empty(), "{:?}", entries(&d));
}

/// The output named once in a failed write (it was `big.csv: big.csv: cannot write: ...` for a
/// streamed CSV and `big.json: cannot write: big.json: cannot write: ... at path
/// "DIR/.big.json.XXXXXX.tmp"` for a whole file): on a full file system (a 64 KiB tmpfs,
/// mounted where the test may, i.e. as root; elsewhere it says so and checks nothing). Nothing
/// is left in the directory.
#[test]
fn a_full_disk_names_the_output_once() {
    struct Mount(std::path::PathBuf);
    impl Drop for Mount {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
        }
    }
    let d = temp_dir("full").join("small");
    std::fs::create_dir_all(&d).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&d)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!("cannot mount a small tmpfs here: full disk not exercised");
        return;
    }
    let _m = Mount(d.clone());
    let cases = [
        ("simulate --omega 6.3 --periods 100 --csv big.csv", "big.csv"),
        (
            "diagram --from 6.2 --to 6.6 --steps 50 --transient 50 --keep 200 --quiet --out big.json",
            "big.json",
        ),
    ];
    for (line, name) in cases {
        let r = cli::bin()
            .args(cli::w(line))
            .current_dir(&d)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert_eq!(
            err.trim_end(),
            format!("error: {name}: cannot write: No space left on device (os error 28)"),
        );
        assert!(entries(&d).is_empty(), "{:?}", entries(&d));
    }
}

/// A scene read from a pipe (`run /dev/stdin`) has no directory of its own: its relative
/// outputs go to the working directory (they went to `/dev/x.csv`, which root could create);
/// `/dev/stdin` redirected from a scene file writes next to that file.
#[test]
fn a_scene_from_a_pipe_writes_relative_outputs_in_the_working_directory() {
    use std::io::Write;
    let d = temp_dir("stdin");
    let work = d.join("work");
    std::fs::create_dir_all(&work).unwrap();
    let text =
        r#"{"task": {"kind": "simulate", "omega": 6.3, "periods": 3, "csv": "x-piped.csv"}}"#;
    let mut child = cli::bin()
        .args(["run", "/dev/stdin"])
        .current_dir(&work)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let r = child.wait_with_output().unwrap();
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(work.join("x-piped.csv").is_file());
    assert!(!Path::new("/dev/x-piped.csv").exists());
    let scene = cli::write(&d, "s.json", &text.replace("x-piped", "x-redirected"));
    let r = cli::bin()
        .args(["run", "/dev/stdin"])
        .current_dir(&work)
        .stdin(std::fs::File::open(&scene).unwrap())
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(d.join("x-redirected.csv").is_file(), "{:?}", entries(&d));
    assert!(!Path::new("/dev/x-redirected.csv").exists());
}
