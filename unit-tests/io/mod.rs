//! Unit tests of [`frfkit::io`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::*;
pub(crate) use sha2::{Digest, Sha256};
pub(crate) use std::fs::{self, File};
pub(crate) use std::path::Path;
pub(crate) mod csv;
pub(crate) mod envelope;
pub(crate) mod frf_table;
pub(crate) mod json;
pub(crate) mod layout;
pub(crate) mod mat;
pub(crate) mod mcap;
pub(crate) mod mdf;
pub(crate) mod names;
pub(crate) mod output;
pub(crate) mod uff;

mod tests {
    use super::*;

    #[test]
    fn staged_files_appear_only_on_commit_and_vanish_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        let b = dir.path().join("sub/b.txt");
        let mut set = OutputSet::new();
        set.write_bytes(&a, b"one").unwrap();
        set.write_bytes(&b, b"two").unwrap();
        assert!(!a.exists() && !b.exists());
        set.commit().unwrap();
        assert_eq!(fs::read(&a).unwrap(), b"one");
        assert_eq!(fs::read(&b).unwrap(), b"two");

        let mut set = OutputSet::new();
        set.write_bytes(&a, b"replaced").unwrap();
        let err = set.write(&b, |_| Err(std::io::Error::other("boom"))).unwrap_err();
        assert!(err.to_string().contains("boom"));
        drop(set);
        assert_eq!(fs::read(&a).unwrap(), b"one", "a failed run keeps the good file");
        let leftovers: Vec<_> = fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(leftovers.len(), 2, "{leftovers:?}"); // a.txt and sub/
    }

    #[test]
    fn sha256_of_known_vector() {
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }
}
