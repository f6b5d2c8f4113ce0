//! The output and input guarantees of `vibroimpact::files` (docs/files.md), on real files.

use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use super::entries;
use vibroimpact::files::{
    check_target, check_targets, commit_all, live_temp_files, read_capped, resolve_scene_path,
    FilesError, FilesErrorKind, OutputSet,
};

fn no_live_temp_in(dir: &Path) {
    let live = live_temp_files();
    assert!(
        live.iter().all(|p| !p.starts_with(dir)),
        "registry still holds {live:?}"
    );
}

#[test]
fn commit_writes_all_and_lists_them_in_order() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("b.csv"), "old").unwrap();
    let mut set = OutputSet::new().unwrap();
    set.add(d.path().join("a.json"), b"{\"a\":1}").unwrap();
    let w = set.create(d.path().join("b.csv")).unwrap();
    assert!(w.temp_path().starts_with(d.path()));
    for i in 0..1000 {
        writeln!(w, "{i},{i}").unwrap();
    }
    let written = set.commit().unwrap();
    assert_eq!(
        written,
        vec![d.path().join("a.json"), d.path().join("b.csv")]
    );
    assert_eq!(
        std::fs::read_to_string(d.path().join("a.json")).unwrap(),
        "{\"a\":1}"
    );
    let b = std::fs::read_to_string(d.path().join("b.csv")).unwrap();
    assert_eq!(b.lines().count(), 1000);
    assert_eq!(b.lines().last(), Some("999,999"));
    assert_eq!(entries(d.path()), ["a.json", "b.csv"]);
    no_live_temp_in(d.path());
}

#[test]
fn a_later_bad_output_leaves_no_file_and_the_old_ones() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("ok.json"), "old").unwrap();
    let mut set = OutputSet::new().unwrap();
    set.add(d.path().join("ok.json"), b"new").unwrap();
    set.add(d.path().join("ok.csv"), b"new").unwrap();
    let e = set.add(d.path().join("missing/x.svg"), b"new").unwrap_err();
    assert!(matches!(e, FilesError::DirectoryMissing { .. }), "{e}");
    assert_eq!(e.kind(), FilesErrorKind::BadInput);
    assert!(e.to_string().contains("missing/x.svg"), "{e}");
    drop(set);
    assert_eq!(entries(d.path()), ["ok.json"]);
    assert_eq!(
        std::fs::read_to_string(d.path().join("ok.json")).unwrap(),
        "old"
    );
    no_live_temp_in(d.path());
}

#[test]
fn check_targets_fails_up_front_and_creates_nothing() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a.json");
    let bad = d.path().join("a.json/x.csv"); // a.json does not exist: its "directory" is missing
    let e = check_targets(&[a.clone(), bad]).unwrap_err();
    assert!(matches!(e, FilesError::DirectoryMissing { .. }), "{e}");
    std::fs::write(&a, "x").unwrap();
    let e = check_target(d.path().join("a.json/x.csv")).unwrap_err();
    assert!(matches!(e, FilesError::NotADirectory { .. }), "{e}");
    assert_eq!(entries(d.path()), ["a.json"]);
    // Not writable: /proc/self takes no new file, even for root.
    let e = check_target("/proc/self/x.csv").unwrap_err();
    assert!(matches!(e, FilesError::NotWritable { .. }), "{e}");
    assert_eq!(e.kind(), FilesErrorKind::BadInput, "{e:?}");
    // The same file twice, spelled two ways.
    let e = check_targets(&[d.path().join("b.csv"), d.path().join("./b.csv")]).unwrap_err();
    assert!(matches!(e, FilesError::DuplicateTarget { .. }), "{e}");
    let mut set = OutputSet::new().unwrap();
    set.add(d.path().join("c.csv"), "1").unwrap();
    let e = set.add(d.path().join(".").join("c.csv"), "2").unwrap_err();
    assert!(matches!(e, FilesError::DuplicateTarget { .. }), "{e}");
    drop(set);
    assert_eq!(entries(d.path()), ["a.json"]);
}

#[test]
fn non_regular_targets_are_refused_and_not_followed() {
    let d = tempfile::tempdir().unwrap();
    let victim = d.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let link = d.path().join("out.csv");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    std::fs::create_dir(d.path().join("dir.csv")).unwrap();
    for (p, found) in [
        (link.clone(), "a symbolic link"),
        (d.path().join("dir.csv"), "a directory"),
        (PathBuf::from("/dev/null"), "a character device"),
    ] {
        match check_target(&p) {
            Err(FilesError::NotRegular { path, found: f }) => {
                assert_eq!(path, p);
                assert_eq!(f, found);
            }
            other => panic!("{}: {other:?}", p.display()),
        }
        let e = OutputSet::new().unwrap().add(&p, "x").unwrap_err();
        assert!(
            e.to_string().contains(&*p.to_string_lossy()) && e.to_string().contains(found),
            "{e}"
        );
    }
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    // A read-only regular file is not replaced either.
    let ro = d.path().join("ro.csv");
    std::fs::write(&ro, "keep").unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).unwrap();
    assert!(matches!(
        check_target(&ro),
        Err(FilesError::ReadOnlyTarget { .. })
    ));
}

#[test]
fn a_target_replaced_by_a_symlink_before_commit_is_refused_at_commit() {
    let d = tempfile::tempdir().unwrap();
    let victim = d.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    std::fs::write(d.path().join("a.csv"), "old a").unwrap();
    let mut set = OutputSet::new().unwrap();
    set.add(d.path().join("a.csv"), "new a").unwrap();
    set.add(d.path().join("b.csv"), "new b").unwrap();
    std::os::unix::fs::symlink(&victim, d.path().join("b.csv")).unwrap();
    let e = set.commit().unwrap_err();
    assert!(matches!(e, FilesError::NotRegular { .. }), "{e}");
    assert_eq!(
        std::fs::read_to_string(d.path().join("a.csv")).unwrap(),
        "old a"
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert_eq!(entries(d.path()), ["a.csv", "b.csv", "victim.txt"]);
    no_live_temp_in(d.path());
}

#[test]
fn temp_names_are_not_predictable_and_planted_links_are_not_followed() {
    let d = tempfile::tempdir().unwrap();
    let victim = d.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    // The old scheme's name, planted as a link to the victim.
    let old_name = d.path().join(format!(".out.csv.tmp{}", std::process::id()));
    std::os::unix::fs::symlink(&victim, &old_name).unwrap();
    let mut names = std::collections::BTreeSet::new();
    for _ in 0..20 {
        let mut set = OutputSet::new().unwrap();
        let f = set.create(d.path().join("out.csv")).unwrap();
        let name = f
            .temp_path()
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(
            name.starts_with(".out.csv.") && name.ends_with(".tmp"),
            "{name}"
        );
        assert_ne!(f.temp_path(), old_name);
        names.insert(name);
        f.write_all(b"new").unwrap();
        set.commit().unwrap();
    }
    assert!(names.len() >= 19, "temp names repeat: {names:?}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert_eq!(
        std::fs::read_to_string(d.path().join("out.csv")).unwrap(),
        "new"
    );
}

/// The umask of this process, from /proc/self/status.
fn umask() -> u32 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    let l = s.lines().find(|l| l.starts_with("Umask:")).unwrap();
    u32::from_str_radix(l.split_whitespace().nth(1).unwrap(), 8).unwrap()
}

#[test]
fn modes_new_files_follow_the_umask_and_replaced_files_keep_theirs() {
    let d = tempfile::tempdir().unwrap();
    let old = d.path().join("old.csv");
    std::fs::write(&old, "x").unwrap();
    std::fs::set_permissions(&old, std::fs::Permissions::from_mode(0o640)).unwrap();
    commit_all([(d.path().join("new.csv"), "n"), (old.clone(), "o")]).unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o7777;
    assert_eq!(mode(&d.path().join("new.csv")), 0o666 & !umask());
    assert_eq!(mode(&old), 0o640);
}

#[test]
fn dropping_an_uncommitted_set_removes_its_temps() {
    let d = tempfile::tempdir().unwrap();
    let mut set = OutputSet::new().unwrap();
    let f = set.create(d.path().join("x.csv")).unwrap();
    f.write_all(&vec![b'z'; 1 << 20]).unwrap();
    let temp = f.temp_path().to_path_buf();
    assert!(temp.exists());
    assert!(live_temp_files().contains(&temp));
    drop(set);
    assert!(!temp.exists());
    assert!(entries(d.path()).is_empty());
    no_live_temp_in(d.path());
}

#[test]
fn read_capped_stops_at_the_cap() {
    let t = std::time::Instant::now();
    let e = read_capped("/dev/zero", 1 << 20, "scene file").unwrap_err();
    match &e {
        FilesError::TooLarge {
            path, max_bytes, ..
        } => {
            assert_eq!(path, Path::new("/dev/zero"));
            assert_eq!(*max_bytes, 1 << 20);
        }
        other => panic!("{other:?}"),
    }
    assert!(
        e.to_string().contains("/dev/zero") && e.to_string().contains("1048576"),
        "{e}"
    );
    assert!(t.elapsed().as_secs() < 5);
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("s.json");
    std::fs::write(&p, "0123456789").unwrap();
    assert_eq!(read_capped(&p, 10, "scene file").unwrap(), "0123456789");
    assert!(matches!(
        read_capped(&p, 9, "scene file"),
        Err(FilesError::TooLarge { .. })
    ));
}

#[test]
fn read_capped_strips_a_bom_and_locates_bad_utf8() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("s.json");
    std::fs::write(&p, b"\xEF\xBB\xBF{\"a\": 1}").unwrap();
    assert_eq!(read_capped(&p, 100, "scene file").unwrap(), "{\"a\": 1}");
    std::fs::write(&p, b"\xEF\xBB\xBF{\"a\": \xFF}").unwrap();
    match read_capped(&p, 100, "scene file") {
        Err(FilesError::InvalidUtf8 { offset, .. }) => assert_eq!(offset, 9),
        other => panic!("{other:?}"),
    }
    std::fs::write(&p, b"ab\xC3").unwrap(); // truncated two-byte sequence
    match read_capped(&p, 100, "--initial file") {
        Err(e @ FilesError::InvalidUtf8 { .. }) => {
            assert!(
                e.to_string().contains("offset 2") && e.to_string().contains("--initial file"),
                "{e}"
            );
            assert_eq!(e.kind(), FilesErrorKind::BadInput);
        }
        other => panic!("{other:?}"),
    }
    let e = read_capped(d.path().join("missing.json"), 100, "scene file").unwrap_err();
    assert!(
        matches!(e, FilesError::Read { .. }) && e.kind() == FilesErrorKind::BadInput,
        "{e}"
    );
    let e = read_capped(d.path(), 100, "scene file").unwrap_err();
    assert_eq!(e.kind(), FilesErrorKind::BadInput, "{e:?}");
}

#[test]
fn scene_paths_stay_in_the_scene_directory() {
    let d = tempfile::tempdir().unwrap();
    let scene = d.path().join("scenes/s.json");
    std::fs::create_dir_all(d.path().join("scenes/sub")).unwrap();
    assert_eq!(
        resolve_scene_path(&scene, "out.csv", "task.csv", false).unwrap(),
        d.path().join("scenes/out.csv")
    );
    assert_eq!(
        resolve_scene_path(&scene, "sub/./o.svg", "task.svg", false).unwrap(),
        d.path().join("scenes/sub/./o.svg")
    );
    assert_eq!(
        resolve_scene_path("s.json", "o.csv", "task.csv", false).unwrap(),
        Path::new("./o.csv")
    );
    for (v, why) in [
        ("../o.csv", "`..`"),
        ("sub/../../o.csv", "`..`"),
        ("/tmp/o.csv", "absolute"),
    ] {
        let e = resolve_scene_path(&scene, v, "task.csv", false).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("`task.csv`") && m.contains(v) && m.contains(why),
            "{m}"
        );
        assert_eq!(e.kind(), FilesErrorKind::BadInput);
    }
    // A symbolic link inside the scene's directory that leads out of it.
    std::os::unix::fs::symlink(d.path(), d.path().join("scenes/up")).unwrap();
    let e = resolve_scene_path(&scene, "up/o.csv", "task.out", false).unwrap_err();
    assert!(e.to_string().contains("symbolic link"), "{e}");
    // Allowed explicitly.
    assert_eq!(
        resolve_scene_path(&scene, "/tmp/o.csv", "task.csv", true).unwrap(),
        Path::new("/tmp/o.csv")
    );
    assert_eq!(
        resolve_scene_path(&scene, "../o.csv", "task.csv", true).unwrap(),
        d.path().join("scenes/../o.csv")
    );
    assert!(matches!(
        resolve_scene_path(&scene, "", "task.csv", false),
        Err(FilesError::InvalidPath { .. })
    ));
}
