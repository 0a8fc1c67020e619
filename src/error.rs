//! Typed errors. Every error renders as one line that names what was wrong and where
//! (file, line, column) so the CLI can print it as is; [`ErrorKind`] decides the exit code.

use std::fmt;
use std::path::Path;

/// What went wrong, at the level a caller can act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// An argument or option value is invalid (off-grid line, bad list syntax, ...).
    Usage,
    /// An input file's content is invalid (missing column, NaN, non-uniform sampling, ...).
    InvalidData,
    /// Reading or writing a file failed at the operating-system level.
    Io,
    /// The problem is numerically ill-posed (singular matrix, algebraic loop, divergence).
    Numerical,
    /// Two results differ beyond their tolerances (`compare`).
    Mismatch,
    /// A warning under `--strict` (the CLI's CI mode).
    Strict,
}

/// A library error: a kind and a one-line message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    kind: ErrorKind,
    message: String,
}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An error of `kind` with a one-line `message`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        let message: String = message.into();
        debug_assert!(!message.contains('\n'), "error messages are one line: {message}");
        Error { kind, message }
    }
    /// Invalid argument or option value.
    pub fn usage(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Usage, message)
    }
    /// Invalid content of an input file.
    pub fn data(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidData, message)
    }
    /// Results that differ beyond their tolerances.
    pub fn mismatch(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Mismatch, message)
    }
    /// Numerically ill-posed problem.
    pub fn numerical(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Numerical, message)
    }
    /// Operating-system failure while accessing `path`.
    pub fn io(path: &Path, action: &str, err: &std::io::Error) -> Self {
        Self::new(ErrorKind::Io, format!("{}: cannot {action}: {err}", path.display()))
    }
    /// The kind of this error.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }
    /// The message without any prefix.
    pub fn message(&self) -> &str {
        &self.message
    }
    /// Prefix the message with a context such as a file name (`"fixtures/a.json: ..."`).
    pub fn context(self, prefix: impl fmt::Display) -> Self {
        Error { kind: self.kind, message: format!("{prefix}: {}", self.message) }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}
