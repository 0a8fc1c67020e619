//! Typed errors. Every error renders as one line that names what was wrong and where (file,
//! line, column, value), in the vocabulary of the data and of the library's request types — never
//! of a command line. An error about one request parameter names that parameter's field
//! ([`Error::field`], e.g. `"noise_bins"`), so a front end can point at its own option for it;
//! a message (or a stage's note) that mentions another field writes it as `{field}` (e.g. "remove
//! the transient ({transient_degree} 1)"), which a front end puts in its own words
//! ([`Error::map_message`]; the CLI writes the option, `--transient-degree`).
//! [`ErrorKind`] says what kind of failure it is; an operating-system error keeps its cause
//! ([`std::error::Error::source`]).

use std::fmt;
use std::path::Path;
use std::sync::Arc;

/// What went wrong, at the level a caller can act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A request parameter is invalid or inconsistent with the others (off-grid line, bad list
    /// syntax, a method without the signals it needs, ...).
    Usage,
    /// An input file's content is invalid (missing column, NaN, non-uniform sampling, ...).
    InvalidData,
    /// Reading or writing a file failed at the operating-system level.
    Io,
    /// The problem is numerically ill-posed (singular matrix, algebraic loop, divergence).
    Numerical,
}

impl ErrorKind {
    /// Short name (`usage`, `data`, `io`, `numerical`), as in run summaries.
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::Usage => "usage",
            ErrorKind::InvalidData => "data",
            ErrorKind::Io => "io",
            ErrorKind::Numerical => "numerical",
        }
    }
}

/// A library error: a kind, a one-line message, optionally the request field it is about and
/// the operating-system error behind it.
#[derive(Debug, Clone)]
pub struct Error {
    kind: ErrorKind,
    message: String,
    field: Option<&'static str>,
    source: Option<Arc<std::io::Error>>,
}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An error of `kind` with `message`, made one line: control characters a message quotes
    /// from the input (a newline inside an option value or a file field) are shown escaped
    /// (`\n`, `\u{1b}`).
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error { kind, message: one_line(message.into()), field: None, source: None }
    }
    /// Invalid request parameter.
    pub fn usage(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Usage, message)
    }
    /// Invalid content of an input file.
    pub fn data(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidData, message)
    }
    /// Numerically ill-posed problem.
    pub fn numerical(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Numerical, message)
    }
    /// Operating-system failure while accessing `path`; the error is kept as the source.
    pub fn io(path: &Path, action: &str, err: &std::io::Error) -> Self {
        let mut e = Self::new(ErrorKind::Io, format!("{}: cannot {action}: {err}", path.display()));
        e.source = Some(Arc::new(std::io::Error::new(err.kind(), err.to_string())));
        e
    }
    /// The same error, about the request field `field` (its name in the request type, e.g.
    /// `"noise_bins"`).
    pub fn with_field(mut self, field: &'static str) -> Self {
        self.field = Some(field);
        self
    }
    /// The error as one about a file's content: a usage error (from a parser shared with the
    /// options, e.g. a controller expression) becomes invalid data, without the option field.
    #[must_use]
    pub fn in_file(mut self) -> Self {
        if self.kind == ErrorKind::Usage {
            self.kind = ErrorKind::InvalidData;
            self.field = None;
        }
        self
    }
    /// The kind of this error.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }
    /// The message without any prefix.
    pub fn message(&self) -> &str {
        &self.message
    }
    /// The request field the error is about, if it is about one.
    pub fn field(&self) -> Option<&'static str> {
        self.field
    }
    /// The operating-system error kind behind an [`ErrorKind::Io`] error.
    pub fn io_kind(&self) -> Option<std::io::ErrorKind> {
        self.source.as_ref().map(|s| s.kind())
    }
    /// The same error with its message rewritten by `f` (kind, field and source kept): how a
    /// caller puts its own names for the request fields a message names as `{field}`.
    #[must_use]
    pub fn map_message(self, f: impl FnOnce(&str) -> String) -> Self {
        Error { message: one_line(f(&self.message)), ..self }
    }
    /// Prefix the message with a context such as a file name (`"fixtures/a.json: ..."`).
    pub fn context(self, prefix: impl fmt::Display) -> Self {
        Error { message: one_line(format!("{prefix}: {}", self.message)), ..self }
    }
}

/// `text` with every control character escaped (`\n`, `\t`, `\u{7f}`).
fn one_line(text: String) -> String {
    if !text.chars().any(char::is_control) {
        return text;
    }
    text.chars()
        .map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() })
        .collect()
}

/// A number for a message: its shortest round-trip form, in exponent notation outside
/// 1e-4 ≤ |x| < 1e15 (Rust's `{}` would print 1e-300 with 300 zeros).
pub fn show_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A number for a message to 13 significant digits, trailing zeros removed (so `0.1 + 0.2`
/// shows as `0.3`), in [`show_number`]'s form; files always carry the exact value.
pub fn show_short(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let v: f64 = format!("{x:.12e}").parse().unwrap_or(x);
    show_number(v)
}

/// A measured number for a message to `digits` decimals, in exponent notation (`digits`
/// significant) outside 1e-3 ≤ |x| < 1e6, so a ratio of 3e53 does not print 54 digits.
pub fn show_rounded(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() || (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.digits$}")
    } else {
        format!("{x:.digits$e}")
    }
}

impl PartialEq for Error {
    /// Errors are equal when kind, message and field are (the source is a detail of the cause).
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind && self.message == other.message && self.field == other.field
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source.as_deref().map(|e| e as &(dyn std::error::Error + 'static))
    }
}
