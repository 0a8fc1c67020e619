//! Unit tests of [`frfkit::io::output`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::output::*;
pub(crate) use std::cell::RefCell;
pub(crate) use std::collections::BTreeSet;
pub(crate) use std::fs::{self, File};
pub(crate) use std::io::{BufWriter, Write};
pub(crate) use std::path::{Path, PathBuf};
pub(crate) use std::sync::Mutex;

mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn targets_are_checked_when_staged_before_anything_is_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let (a, sub) = (dir.path().join("a.json"), dir.path().join("sub"));
        fs::write(&a, "old").unwrap();
        fs::create_dir(&sub).unwrap();
        let mut set = OutputSet::new();
        set.write_bytes(&a, b"new").unwrap();
        let e = set.write_bytes(&sub, b"x").unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let dotted = sub.join("..").join("a.json");
        let e = set.write_bytes(&dotted, b"x").unwrap_err().to_string();
        assert!(e.contains("would write this file twice (as "), "{e}");
        drop(set);
        assert_eq!(fs::read(&a).unwrap(), b"old");
        assert_eq!(names(dir.path()), ["a.json", "sub"], "no temporary left");
        // an input of this run
        begin_run();
        note_input(&a);
        let e = OutputSet::new().write_bytes(&a, b"x").unwrap_err().to_string();
        assert!(e.contains("is also an input of this run"), "{e}");
        begin_run();
        assert!(OutputSet::new().write_bytes(&a, b"x").is_ok(), "a new run has other inputs");
    }

    #[test]
    fn a_symlink_is_written_through_and_a_dangling_one_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (target, link) = (dir.path().join("real.json"), dir.path().join("link.json"));
        fs::write(&target, "old").unwrap();
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let mut set = OutputSet::new();
        set.write_bytes(&link, b"new").unwrap();
        set.commit().unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"new");
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link stays");
        let dangling = dir.path().join("dangling.json");
        std::os::unix::fs::symlink(dir.path().join("nowhere/x.json"), &dangling).unwrap();
        let e = OutputSet::new().write_bytes(&dangling, b"x").unwrap_err().to_string();
        assert!(e.contains("a symlink to a file that does not exist"), "{e}");
    }

    #[test]
    fn a_rename_failing_midway_restores_every_previous_file() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b, c) = (dir.path().join("a.json"), dir.path().join("b.json"), dir.path().join("c.json"));
        fs::write(&a, "old a").unwrap();
        let mut set = OutputSet::new();
        set.write_bytes(&a, b"new a").unwrap();
        set.write_bytes(&b, b"new b").unwrap();
        set.write_bytes(&c, b"new c").unwrap();
        // the staged c.json vanishes (as on a disk error): its rename fails after a and b moved
        fs::remove_file(&set.staged[2].tmp).unwrap();
        let e = set.commit().unwrap_err().to_string();
        assert!(e.contains("c.json") && e.contains("move into place"), "{e}");
        assert_eq!(fs::read(&a).unwrap(), b"old a", "a restored from its backup");
        assert!(!b.exists(), "b was new: removed again");
        assert_eq!(names(dir.path()), ["a.json"], "no temporary or backup left");
        assert!(live().iter().all(|p| !p.starts_with(dir.path())));
    }

    #[test]
    fn temporaries_of_dead_processes_are_removed_by_the_next_writer() {
        let dir = tempfile::tempdir().unwrap();
        // pid 1 lives; 4194303 + 1 is above Linux's largest pid
        let (alive, dead) = (".x.json.frfkit-tmp-1-0", ".x.json.frfkit-bak-4194304-7");
        fs::write(dir.path().join(alive), "a").unwrap();
        fs::write(dir.path().join(dead), "d").unwrap();
        let mut set = OutputSet::new();
        set.write_bytes(&dir.path().join("y.json"), b"y").unwrap();
        set.commit().unwrap();
        assert_eq!(names(dir.path()), [alive, "y.json"]);
        // (abandon_outputs is tested through the binary: here it would remove the staged
        // files of tests running beside this one)
    }
}
