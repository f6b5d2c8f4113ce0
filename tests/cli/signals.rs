//! SIGINT / SIGTERM at random moments of a run of the binary with three outputs
//! (`diagram --out --csv --svg`) leave either all three old files or all three new ones, and no
//! temporary file (docs/bad-input.md, docs/files.md "signals").
//!
//! The moments are drawn uniformly in `[0, 1.2 t]`, `t` the length of one undisturbed run, from
//! a seed printed on stderr; the new contents are those of the undisturbed run (the diagram is
//! deterministic, independent of the thread count).

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

const NAMES: [&str; 3] = ["a.json", "b.csv", "c.svg"];

fn spawn(dir: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
        .current_dir(dir)
        .args([
            "diagram",
            "--from",
            "6",
            "--to",
            "7",
            "--steps",
            "40",
            "--transient",
            "300",
            "--keep",
            "50",
            "--out",
            NAMES[0],
            "--csv",
            NAMES[1],
            "--svg",
            NAMES[2],
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run vibroimpact")
}

/// xorshift64*: the random moments, reproducible from the printed seed.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn reset(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        std::fs::remove_file(e.unwrap().path()).unwrap();
    }
    for name in NAMES {
        std::fs::write(dir.join(name), format!("old {name}")).unwrap();
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn signals_during_a_three_output_diagram_leave_all_old_or_all_new_and_no_temp() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    reset(dir);
    let t0 = Instant::now();
    let out = spawn(dir).wait_with_output().unwrap();
    let full = t0.elapsed();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let new: Vec<Vec<u8>> = NAMES
        .iter()
        .map(|n| std::fs::read(dir.join(n)).unwrap())
        .collect();
    for (n, b) in NAMES.iter().zip(&new) {
        assert_ne!(
            b.as_slice(),
            format!("old {n}").as_bytes(),
            "{n} not written"
        );
    }
    let seed = 0x5eed_0018_b1a5_u64 ^ std::process::id() as u64;
    eprintln!("seed {seed:#x}, undisturbed run {full:?}");
    let mut rng = Rng(seed | 1);
    let (mut olds, mut news) = (0, 0);
    let runs = 16;
    for i in 0..runs {
        reset(dir);
        let (sig, name) = if i % 2 == 0 { (15, "TERM") } else { (2, "INT") };
        let mut c = spawn(dir);
        let at = full.mul_f64(1.2 * rng.next_f64());
        std::thread::sleep(at);
        let _ = Command::new("kill")
            .args(["-s", name, &c.id().to_string()])
            .status()
            .unwrap();
        let status = c.wait().unwrap();
        let mut stderr = String::new();
        std::io::Read::read_to_string(c.stderr.as_mut().unwrap(), &mut stderr).unwrap();
        let what = format!("run {i} (SIG{name} at {at:?}): {status:?} {stderr}");
        assert!(!stderr.contains("panicked"), "{what}");
        // Finished before the signal, cleaned up by the handler (128 + signo), or signalled
        // before the handler was installed.
        assert!(
            status.success() || status.code() == Some(128 + sig) || status.signal() == Some(sig),
            "{what}"
        );
        assert_eq!(
            listing(dir),
            NAMES.to_vec(),
            "{what}: a temporary file is left"
        );
        let is_new: Vec<bool> = NAMES
            .iter()
            .zip(&new)
            .map(|(n, nb)| {
                let b = std::fs::read(dir.join(n)).unwrap();
                if &b == nb {
                    true
                } else {
                    assert_eq!(
                        b,
                        format!("old {n}").as_bytes(),
                        "{what}: {n} neither old nor new"
                    );
                    false
                }
            })
            .collect();
        assert!(
            is_new.iter().all(|&b| b) || is_new.iter().all(|&b| !b),
            "{what}: mixed old and new {is_new:?}"
        );
        if is_new[0] {
            news += 1;
        } else {
            olds += 1;
        }
    }
    eprintln!("{runs} signalled runs: {olds} all old, {news} all new");
    // Moments up to 1.2 t: both outcomes are expected; a run of only one kind would mean the
    // moments did not cover the run (not a failure of the guarantee, but of this test).
    assert!(olds > 0, "no run was interrupted");
}

/// The streamed `simulate` CSV: its temporary file exists while the run goes on (the rows are
/// written as they are produced) and SIGTERM / SIGINT removes it (was: `.big.csv.tmpPID` left,
/// 31 MB).
#[test]
fn a_signal_during_a_streamed_simulate_csv_leaves_no_file() {
    for (sig, name) in [(15, "TERM"), (2, "INT")] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let mut c = Command::new(env!("CARGO_BIN_EXE_vibroimpact"))
            .current_dir(dir)
            .args([
                "simulate",
                "--omega",
                "6.3",
                "--periods",
                "200000",
                "--csv",
                "big.csv",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the temporary file has grown past one 64 KiB buffer: the rows stream.
        let t0 = Instant::now();
        let streamed = loop {
            let big = std::fs::read_dir(dir).unwrap().find_map(|e| {
                let e = e.unwrap();
                let len = e.metadata().unwrap().len();
                (len > 1 << 17).then(|| e.file_name().to_string_lossy().into_owned())
            });
            if let Some(n) = big {
                break n;
            }
            assert!(t0.elapsed().as_secs() < 60, "no temporary file grows");
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        assert!(
            streamed.starts_with(".big.csv.") && streamed.ends_with(".tmp"),
            "{streamed}"
        );
        let _ = Command::new("kill")
            .args(["-s", name, &c.id().to_string()])
            .status()
            .unwrap();
        let status = c.wait().unwrap();
        assert_eq!(status.code(), Some(128 + sig), "SIG{name}: {status:?}");
        assert!(
            listing(dir).is_empty(),
            "SIG{name}: left {:?}",
            listing(dir)
        );
    }
}
