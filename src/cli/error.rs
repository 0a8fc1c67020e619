//! The command line's failures: the library's errors plus the kinds only a command line has
//! (`--strict` turning a warning into a failure, `compare` finding a difference), their exit
//! codes and names, and the panic handler that turns a bug into exit 70 and one line.

use std::cell::RefCell;
use std::fmt;

/// Why a run failed.
#[derive(Debug, Clone)]
pub enum Failure {
    /// The library refused the request or the data.
    Lib(frfkit::Error),
    /// `--strict`: a warning, nothing written.
    Strict(String),
    /// `compare`: the files differ beyond the tolerances.
    Mismatch(String),
    /// A bug (a panic), with its message and place.
    Internal(String),
}

/// Result of the command-line layer.
pub type CliResult<T> = std::result::Result<T, Failure>;

impl From<frfkit::Error> for Failure {
    fn from(e: frfkit::Error) -> Self {
        Failure::Lib(e)
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Lib(e) => write!(f, "{e}"),
            Failure::Strict(m) | Failure::Mismatch(m) => f.write_str(m),
            Failure::Internal(m) => {
                write!(f, "internal error: {m} (a bug in frfkit: please report it with the command line)")
            }
        }
    }
}

impl Failure {
    /// The exit code (documented in `--help` and docs/cli.md).
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Lib(e) if e.kind() == frfkit::ErrorKind::Usage => 2,
            Failure::Lib(_) | Failure::Strict(_) | Failure::Mismatch(_) => 1,
            Failure::Internal(_) => 70,
        }
    }

    /// The kind's name in the `frfkit/run@1` summary.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Failure::Lib(e) => e.kind().name(),
            Failure::Strict(_) => "strict",
            Failure::Mismatch(_) => "mismatch",
            Failure::Internal(_) => "internal",
        }
    }

    /// Writing standard output failed because its reader went away (`frfkit … | head -1`): not
    /// a failure of the run, which then ends quietly with exit 0.
    pub fn is_closed_stdout(&self) -> bool {
        matches!(self, Failure::Lib(e) if e.io_kind() == Some(std::io::ErrorKind::BrokenPipe))
    }

    /// The message with `prefix: ` before it.
    pub fn context(self, prefix: impl fmt::Display) -> Self {
        match self {
            Failure::Lib(e) => Failure::Lib(e.context(prefix)),
            Failure::Strict(m) => Failure::Strict(format!("{prefix}: {m}")),
            Failure::Mismatch(m) => Failure::Mismatch(format!("{prefix}: {m}")),
            Failure::Internal(m) => Failure::Internal(format!("{prefix}: {m}")),
        }
    }
}

thread_local! {
    /// The message and place of the last panic on this thread (set by the hook, read by
    /// [`catch`]).
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Replace the default panic message (several lines on stderr) by a record that [`catch`]
/// turns into one error line; with `RUST_BACKTRACE` set, the default report is printed too.
pub fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".into());
        let place = info.location().map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        let line = format!("{}{place}", what.lines().next().unwrap_or(""));
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(line));
        if std::env::var_os("RUST_BACKTRACE").is_some() {
            default(info);
        }
    }));
}

/// Run `f`, turning a panic into [`Failure::Internal`].
pub fn catch<T>(f: impl FnOnce() -> CliResult<T>) -> CliResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(_) => {
            let msg = LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| "panic".into());
            Err(Failure::Internal(msg))
        }
    }
}

/// The environment variable that makes a subcommand panic, for the tests of the internal-error
/// path: `SUBCOMMAND` or `SUBCOMMAND:TEXT` (only when an argument contains TEXT).
pub const PANIC_FOR_TEST: &str = "FRFKIT_PANIC_FOR_TEST";

/// Panic if [`PANIC_FOR_TEST`] asks for it for this command line (`args` without the program).
pub fn panic_if_asked(args: &[String]) {
    let Some(spec) = std::env::var_os(PANIC_FOR_TEST) else { return };
    let spec = spec.to_string_lossy();
    let (sub, text) = spec.split_once(':').unwrap_or((&spec, ""));
    let named = args.iter().find(|a| !a.starts_with('-')).is_some_and(|a| a == sub);
    if named && (text.is_empty() || args.iter().any(|a| a.contains(text))) {
        panic!("{PANIC_FOR_TEST} asked {sub} to panic");
    }
}
