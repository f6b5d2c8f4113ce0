//! SIGTERM and SIGINT at random moments of a run that writes three outputs through one
//! `OutputSet`: afterwards the three files are either all old or all new, and no temporary file
//! is left (docs/files.md, "signals").
//!
//! The child is this test binary itself, re-executed with `VIBRO_FILES_SIGNAL_CHILD=DIR` and
//! this one test selected (`--exact`, [`test_name`]): it writes three 1 MiB outputs slowly
//! (8 chunks each, 5 ms apart) and commits them.

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use vibroimpact::files::OutputSet;

const NAMES: [&str; 3] = ["a.json", "b.csv", "c.svg"];
const CHUNKS: usize = 8;
const CHUNK: usize = 128 << 10;
const TEST: &str = "sigterm_and_sigint_leave_all_old_or_all_new_and_no_temp";

/// The test's name as the harness lists it (its path in this test crate), for `--exact`.
fn test_name() -> String {
    match module_path!().split_once("::") {
        Some((_, module)) => format!("{module}::{TEST}"),
        None => TEST.to_string(),
    }
}

fn new_contents(name: &str) -> Vec<u8> {
    let line = format!("new contents of {name}\n");
    line.as_bytes()
        .iter()
        .copied()
        .cycle()
        .take(CHUNKS * CHUNK)
        .collect()
}

fn child(dir: &Path) {
    use std::io::Write;
    let mut set = OutputSet::new().unwrap();
    for name in NAMES {
        let body = new_contents(name);
        let f = set.create(dir.join(name)).unwrap();
        for c in body.chunks(CHUNK) {
            f.write_all(c).unwrap();
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    set.commit().unwrap();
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

fn spawn(dir: &Path) -> std::process::Child {
    Command::new(std::env::current_exe().unwrap())
        .args([
            test_name().as_str(),
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("VIBRO_FILES_SIGNAL_CHILD", dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn reset(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        std::fs::remove_file(e.unwrap().path()).unwrap();
    }
    for name in NAMES {
        std::fs::write(dir.join(name), format!("old {name}")).unwrap();
    }
}

#[test]
fn sigterm_and_sigint_leave_all_old_or_all_new_and_no_temp() {
    if let Some(d) = std::env::var_os("VIBRO_FILES_SIGNAL_CHILD") {
        child(Path::new(&d));
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // One undisturbed run: it commits the new files, and its length scales the moments.
    reset(dir);
    let t0 = Instant::now();
    let out = spawn(dir).wait_with_output().unwrap();
    let full = t0.elapsed();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in NAMES {
        assert_eq!(std::fs::read(dir.join(name)).unwrap(), new_contents(name));
    }
    let seed = 0x5eed_0018_u64 ^ std::process::id() as u64;
    eprintln!("seed {seed:#x}, undisturbed run {full:?}");
    let mut rng = Rng(seed | 1);
    let (mut old, mut new) = (0, 0);
    for i in 0..24 {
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
        assert!(!stderr.contains("panicked"), "run {i}: {stderr}");
        // Finished before the signal, cleaned up by the handler, or killed before it existed.
        assert!(
            status.success() || status.code() == Some(128 + sig) || status.signal() == Some(sig),
            "run {i} (SIG{name} at {at:?}): {status:?} {stderr}"
        );
        let mut left: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            NAMES
                .iter()
                .copied()
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect::<Vec<_>>(),
            "run {i} (SIG{name} at {at:?}): temporary file left"
        );
        let is_new: Vec<bool> = NAMES
            .iter()
            .map(|n| {
                let b = std::fs::read(dir.join(n)).unwrap();
                if b == new_contents(n) {
                    true
                } else {
                    assert_eq!(
                        b,
                        format!("old {n}").as_bytes(),
                        "run {i}: {n} is neither old nor new"
                    );
                    false
                }
            })
            .collect();
        assert!(
            is_new.iter().all(|&b| b) || is_new.iter().all(|&b| !b),
            "run {i} (SIG{name} at {at:?}): mixed old and new {is_new:?}"
        );
        if is_new[0] {
            new += 1
        } else {
            old += 1
        }
    }
    eprintln!("24 signalled runs: {old} all old, {new} all new");
}
