//! An output's directory is opened once, when it is first checked, and written through that
//! descriptor: a directory swapped for a symbolic link to another directory after the check
//! (during the run) never receives the output, and the commit refuses (docs/files.md,
//! "Directories").

use std::path::Path;

use super::entries;
use vibroimpact::files::{check_targets, live_temp_files, FilesError, FilesErrorKind, OutputSet};

/// `root/out` (holding an old `a.csv`), and `root/elsewhere`, the directory an attacker wants
/// the output written in.
fn layout() -> (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let elsewhere = d.path().join("elsewhere");
    std::fs::create_dir(&out).unwrap();
    std::fs::create_dir(&elsewhere).unwrap();
    std::fs::write(out.join("a.csv"), "old a").unwrap();
    (d, out, elsewhere)
}

/// `out` moved to `out.moved` and a symbolic link `out -> elsewhere` put in its place.
fn swap(out: &Path, elsewhere: &Path) -> std::path::PathBuf {
    let moved = out.with_extension("moved");
    std::fs::rename(out, &moved).unwrap();
    std::os::unix::fs::symlink(elsewhere, out).unwrap();
    moved
}

fn assert_refused(e: &FilesError, target: &Path) {
    assert!(matches!(e, FilesError::DirectoryReplaced { .. }), "{e:?}");
    assert_eq!(e.kind(), FilesErrorKind::BadInput, "exit 2");
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: cannot write: directory", target.display()))
            && msg.contains("was replaced after it was checked")
            && msg.contains("no output was written"),
        "{msg}"
    );
}

/// The check before the run, then the swap, then the outputs prepared and committed after the
/// run (as every command but the streamed CSV does): refused when the output is created.
#[test]
fn a_directory_swapped_for_a_symlink_after_the_check_is_refused_when_writing() {
    let (_d, out, elsewhere) = layout();
    let (a, b) = (out.join("a.csv"), out.join("b.json"));
    check_targets(&[&a, &b]).unwrap();
    let moved = swap(&out, &elsewhere);
    let mut set = OutputSet::new().unwrap();
    let e = set.add(&a, "new a").unwrap_err();
    assert_refused(&e, &a);
    drop(set);
    assert!(entries(&elsewhere).is_empty(), "nothing written outside");
    assert_eq!(entries(&moved), ["a.csv"], "no temporary file left");
    assert_eq!(
        std::fs::read_to_string(moved.join("a.csv")).unwrap(),
        "old a"
    );
}

/// A streamed output created before the run, the directory swapped during it: the commit
/// refuses before any rename, and the temporary files are removed from the directory that was
/// checked (through its descriptor, not through the path that now leads elsewhere).
#[test]
fn a_directory_swapped_during_the_run_is_refused_at_commit() {
    let (_d, out, elsewhere) = layout();
    let (a, b) = (out.join("a.csv"), out.join("b.json"));
    check_targets(&[&a, &b]).unwrap();
    let mut set = OutputSet::new().unwrap();
    std::io::Write::write_all(set.create(&a).unwrap(), b"new a").unwrap();
    let moved = swap(&out, &elsewhere);
    set.add(&b, "new b").unwrap_err(); // b is refused as well once the directory moved
    let e = set.commit().unwrap_err();
    assert_refused(&e, &a);
    assert!(entries(&elsewhere).is_empty(), "nothing written outside");
    assert_eq!(
        entries(&moved),
        ["a.csv"],
        "no temporary or aside file left"
    );
    assert_eq!(
        std::fs::read_to_string(moved.join("a.csv")).unwrap(),
        "old a"
    );
    let live = live_temp_files();
    assert!(
        live.iter()
            .all(|p| !p.starts_with(&out) && !p.starts_with(&moved)),
        "registry still holds {live:?}"
    );
}

/// The swap inside the commit, after its last check, just before the rename (the test hook
/// runs there, as another process could): the rename is made through the descriptor of the
/// directory that was checked, so the new file lands there, never in the directory the link
/// points to.
#[test]
fn a_directory_swapped_inside_the_commit_cannot_redirect_the_rename() {
    let (_d, out, elsewhere) = layout();
    let a = out.join("a.csv");
    check_targets(&[&a]).unwrap();
    let mut set = OutputSet::new().unwrap();
    set.add(&a, "new a").unwrap();
    let mut moved = None;
    let written = set
        .commit_observing(|_| {
            if moved.is_none() {
                moved = Some(swap(&out, &elsewhere));
            }
        })
        .unwrap();
    assert_eq!(written, [a]);
    let moved = moved.unwrap();
    assert!(entries(&elsewhere).is_empty(), "nothing written outside");
    assert_eq!(
        entries(&moved),
        ["a.csv"],
        "no temporary or aside file left"
    );
    assert_eq!(
        std::fs::read_to_string(moved.join("a.csv")).unwrap(),
        "new a"
    );
}
