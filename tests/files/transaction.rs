//! The commit of a set of outputs is a transaction: a rename failing after others succeeded
//! puts every old file back (docs/files.md, "Commit"), and a target this process cannot
//! replace is refused before the first rename.

use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::process::Command;

use super::entries;
use vibroimpact::files::{check_target, live_temp_files, FilesError, OutputSet};

fn no_live_file_in(dir: &Path) {
    let live = live_temp_files();
    assert!(
        live.iter().all(|p| !p.starts_with(dir)),
        "registry still holds {live:?}"
    );
}

/// The third of three renames fails (its target became a non-empty directory inside the
/// commit, after every check: `rename(2)` onto it fails with `EISDIR` for root as for anyone):
/// the first two targets, one new and one replacing an old file, are rolled back.
#[test]
fn a_rename_failing_midway_restores_every_old_file() {
    let d = tempfile::tempdir().unwrap();
    let (n, o, c) = (
        d.path().join("n.json"),
        d.path().join("o.csv"),
        d.path().join("c.svg"),
    );
    std::fs::write(&o, "old csv").unwrap();
    let o_inode = std::fs::metadata(&o).unwrap().ino();
    let mut set = OutputSet::new().unwrap();
    set.add(&n, "new json").unwrap();
    set.add(&o, "new csv").unwrap();
    set.add(&c, "new svg").unwrap();
    let mut renames = Vec::new();
    let e = set
        .commit_observing(|t| {
            renames.push(t.to_path_buf());
            if t == c {
                std::fs::create_dir(&c).unwrap();
                std::fs::write(c.join("inside"), "x").unwrap();
            }
        })
        .unwrap_err();
    assert_eq!(renames, [n.clone(), o.clone(), c.clone()]);
    assert!(matches!(e, FilesError::RolledBack { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: cannot replace", c.display())),
        "{msg}"
    );
    assert!(msg.contains("no output was replaced"), "{msg}");
    assert!(!n.exists(), "the new file without an old one is removed");
    assert_eq!(std::fs::read_to_string(&o).unwrap(), "old csv");
    assert_eq!(
        std::fs::metadata(&o).unwrap().ino(),
        o_inode,
        "the old file itself"
    );
    assert!(c.is_dir());
    assert_eq!(
        entries(d.path()),
        ["c.svg", "o.csv"],
        "no temporary or aside file"
    );
    no_live_file_in(d.path());
}

/// A rename failing on the first target leaves everything as it was as well.
#[test]
fn a_first_rename_failing_replaces_nothing() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a.json"), d.path().join("b.csv"));
    std::fs::write(&b, "old b").unwrap();
    let mut set = OutputSet::new().unwrap();
    set.add(&a, "new a").unwrap();
    set.add(&b, "new b").unwrap();
    let e = set
        .commit_observing(|t| {
            if t == a {
                std::fs::create_dir(&a).unwrap();
                std::fs::write(a.join("inside"), "x").unwrap();
            }
        })
        .unwrap_err();
    assert!(matches!(e, FilesError::RolledBack { .. }), "{e:?}");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
    assert_eq!(entries(d.path()), ["a.json", "b.csv"]);
    no_live_file_in(d.path());
}

/// `chattr +i` on one target: refused by the check before the run, and (made immutable after
/// the outputs were prepared) by the commit before its first rename; no file changes. Needs a
/// file system with the attribute and the right to set it (root here); elsewhere it says so
/// and checks nothing, the rollback above being the same guarantee by another route.
#[test]
fn an_immutable_target_is_refused_before_any_rename() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a.json"), d.path().join("b.csv"));
    std::fs::write(&a, "old a").unwrap();
    std::fs::write(&b, "old b").unwrap();
    let chattr = |flag: &str| {
        Command::new("chattr")
            .arg(flag)
            .arg(&b)
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !chattr("+i") {
        eprintln!("chattr +i not available here: immutable target not exercised");
        return;
    }
    let up_front = check_target(&b);
    let mut set = OutputSet::new().unwrap();
    set.add(&a, "new a").unwrap();
    let prepared = set.add(&b, "new b");
    assert!(chattr("-i"));
    let e = up_front.unwrap_err();
    assert!(matches!(e, FilesError::NotReplaceable { .. }), "{e:?}");
    assert!(e.to_string().contains("immutable"), "{e}");
    prepared.unwrap();
    assert!(chattr("+i"));
    let r = set.commit();
    assert!(chattr("-i"));
    let e = r.unwrap_err();
    assert!(matches!(e, FilesError::NotReplaceable { .. }), "{e:?}");
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
    assert_eq!(entries(d.path()), ["a.json", "b.csv"]);
    no_live_file_in(d.path());
}
