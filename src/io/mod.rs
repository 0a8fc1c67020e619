//! Files, at the bottom of the crate (this module imports no domain module): experiment data
//! ([`experiment`] over [`csv`] and [`mcap`]), the envelope of every versioned JSON format
//! ([`envelope`]: schema tag and provenance), the interchange formats `frfkit/signal@1`,
//! `frfkit/frf@1` and `frfkit/model@1` ([`signal_file`], [`frf_file`], [`model_file`]) with the
//! one conversion of response-shaped arrays ([`layout`]), exact float printing ([`json`]),
//! provenance hashes, short labels for input files ([`names`]), and atomic output ([`OutputSet`]). Each stage's own result format lives
//! beside its domain module.
//!
//! Every output goes through an [`OutputSet`]: files are first written to temporary names in
//! their destination directory and renamed into place only when every file of the run has
//! been written, so a failed run leaves no half-written file and never replaces a good one.
//!
//! The path `-` is standard input for [`read_bytes`] (read once, then served from memory) and
//! standard output for an [`OutputSet`] (held in memory and written after every file of the
//! run is in place), so JSON stages can be piped.

pub mod csv;
pub mod envelope;
pub mod experiment;
pub mod frf_file;
pub mod frf_table;
pub mod json;
pub mod layout;
pub mod mat;
pub mod mcap;
pub mod mdf;
pub mod model_file;
pub mod names;
pub mod output;
pub(crate) mod pipeline;
pub mod signal_file;
pub mod source;
pub mod uff;

pub use output::{OutputSet, abandon_outputs, begin_run, committed, committing, is_stdio, note_input};

use crate::error::{Error, Result};
use sha2::{Digest, Sha256};
use std::fs::{self, File};

use std::path::Path;

/// Standard input, read once.
fn stdin_bytes() -> Result<Vec<u8>> {
    use std::io::Read;
    static STDIN: std::sync::OnceLock<std::result::Result<Vec<u8>, String>> = std::sync::OnceLock::new();
    STDIN
        .get_or_init(|| {
            let mut buf = Vec::new();
            std::io::stdin().lock().read_to_end(&mut buf).map(|_| buf).map_err(|e| e.to_string())
        })
        .clone()
        .map_err(|e| Error::io(Path::new("<stdin>"), "read", &std::io::Error::other(e)))
}

/// Read a whole file (`-`: standard input), with an error naming it.
///
/// # Errors
/// A file (or standard input) that cannot be read.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    if is_stdio(path) {
        return stdin_bytes();
    }
    note_input(path);
    fs::read(path).map_err(|e| Error::io(path, "read", &e))
}

/// Lowercase hex SHA-256 of a file (`-`: of standard input), read in 1 MiB blocks (constant
/// memory).
///
/// # Errors
/// A file (or standard input) that cannot be read.
pub fn sha256_file(path: &Path) -> Result<String> {
    use std::io::Read;
    if is_stdio(path) {
        return Ok(sha256_hex(&stdin_bytes()?));
    }
    let mut f = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(path, "read", &e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

/// A reader that hashes (SHA-256) every byte it passes on: the provenance hash of a file that
/// is streamed once.
pub struct HashingReader<R> {
    inner: R,
    hasher: Sha256,
}

impl<R: std::io::Read> HashingReader<R> {
    /// Wrap `inner`.
    pub fn new(inner: R) -> Self {
        HashingReader { inner, hasher: Sha256::new() }
    }
    /// Read what is left and return the lowercase hex hash of every byte.
    ///
    /// # Errors
    /// A read that fails.
    pub fn finish_hex(mut self) -> Result<String> {
        std::io::copy(&mut self, &mut std::io::sink()).map_err(|e| Error::data(format!("read: {e}")))?;
        Ok(hex(&self.hasher.finalize()))
    }
}

impl<R: std::io::Read> std::io::Read for HashingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }
}

/// Lowercase hex SHA-256 of a byte buffer.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Lowercase hex of a digest.
fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}
