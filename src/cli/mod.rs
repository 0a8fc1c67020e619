//! Command-line layer: one module per subcommand, each an `Args` struct (its doc comments are
//! the `--help` text) and a `run` function. This layer parses, reads files, calls the library
//! and writes outputs; it does no numerics of its own.

mod batch;
mod common;
mod compare;
mod completions;
mod convert;
mod decouple;
mod demo;
mod demo_index;
mod design_signal;
mod error;
mod estimate_frf;
mod fit;
mod hinf;
mod loopshape;
mod model;
mod realize;
mod simulate;
mod simulate_variator;
mod uncertainty;
mod variator_fit;

use clap::{CommandFactory, Parser, Subcommand};
use error::{CliResult, Failure};
use frfkit::Error;
use std::ffi::OsString;

const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  failure: invalid input data (missing column, NaN, non-uniform sampling, truncated file, ...),
     a file that cannot be read or written, a numerical failure (singular excitation, algebraic
     or unstable loop, ...), compare found a difference, or --strict a warning
  2  usage error: invalid option or option value (off-grid line, bad list, unknown channel, ...)
 70  internal error (a bug: please report it)";

/// Frequency-domain system identification and control design.
///
/// Stages chain through files on disk: design-signal writes an excitation (CSV + JSON),
/// simulate runs a model on it and writes an experiment CSV, estimate-frf turns experiments
/// into an FRF with confidence regions, fit turns an FRF into a parametric model, realize
/// turns impulse or step experiments into one, model evaluates, discretises and steps
/// models, decouple finds static compensators, loopshape designs and analyses controllers on
/// measured FRFs (and exports them), uncertainty builds uncertainty models and checks robust
/// stability, variator-fit fits the CMM and Shafai pushbelt-variator models, compare checks
/// two result files against each other with tolerances (CI regression), convert turns FRFs
/// into CSV tables and back (analysers' exports read directly), and batch runs a
/// stage over many files in parallel. Run `frfkit demo` to see everything on the embedded fixture data.
#[derive(Parser, Debug)]
#[command(name = "frfkit", version, after_help = EXIT_CODES, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    run: RunFlags,
}

/// The options every subcommand takes (global: before or after the subcommand).
#[derive(clap::Args, Debug)]
struct RunFlags {
    /// Print nothing on stderr but errors (no summaries, warnings or "wrote" lines)
    #[arg(long, short = 'q', global = true)]
    quiet: bool,
    /// Fail (exit 1, nothing written) on any warning — a biased method, a coarse grid, a
    /// fit at a bound, ...: the CI mode
    #[arg(long, global = true)]
    strict: bool,
    /// MCAP experiment logs: take time stamps from this field of every message (seconds, or
    /// {sec, nanosec} / {seconds, nanos}) instead of the log time, e.g. `stamp` or `header.stamp`
    #[arg(long, global = true, value_name = "FIELD")]
    mcap_time: Option<String>,
    /// MCAP experiment logs: do not check the CRCs of chunks and of the data and summary
    /// sections (to read what is left of a log known to be damaged; checked by default)
    #[arg(long, global = true)]
    mcap_no_crc: bool,
    /// CSV and MATLAB .mat experiment files: the time column or variable, when it is not `t`
    /// (e.g. `time`, `timestamps`; MDF4 files are timed by their master channels, MCAP logs by
    /// --mcap-time)
    #[arg(long, global = true, value_name = "NAME")]
    time_column: Option<String>,
    /// Time stamps of experiment files (CSV/MAT time columns, MDF4 master channels, MCAP
    /// steps): the largest deviation from a uniform clock accepted, as a fraction of the sample
    /// interval (default 0.01: recorder jitter of nanoseconds to microseconds passes)
    #[arg(long, global = true, value_name = "REL")]
    time_tolerance: Option<f64>,
    /// Take --fs as the clock of experiment files: samples are uniform at that rate whatever
    /// their time stamps say (for a master channel with more jitter than --time-tolerance)
    #[arg(long, global = true)]
    fs_clock: bool,
    /// The format of experiment files, whatever their names say (default: by the extension —
    /// .csv, .csv.gz, .txt and .dat text, .mcap, .mat, .mf4; a .dat starting as an MDF file is
    /// MDF)
    #[arg(long, global = true, value_enum, value_name = "FORMAT")]
    format: Option<ExperimentFormatArg>,
    /// CSV experiment files: the field separator (`;`, `tab`, ...; default `,`)
    #[arg(long, global = true, value_name = "CHAR")]
    csv_separator: Option<String>,
    /// CSV experiment files: numbers written with a decimal comma (`1,5`; needs --csv-separator)
    #[arg(long, global = true)]
    decimal_comma: bool,
    /// CSV experiment files have no header line (give the names with --csv-columns)
    #[arg(long, global = true, requires = "csv_columns")]
    no_header: bool,
    /// Column names of header-less CSV files, in order, e.g. `t,u,y` (with --no-header)
    #[arg(long, global = true, value_name = "NAMES", requires = "no_header")]
    csv_columns: Option<String>,
    /// Compression level of .csv.gz outputs, 0 (store) to 9 (smallest; several times slower
    /// than the default 6 for a few per cent)
    #[arg(long, global = true, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=9))]
    gzip_level: Option<u32>,
    /// Print a JSON summary of the run on stdout (frfkit/run@1: ok, exit code, error kind and
    /// message, files written, warnings, key values) — for scripts; outputs must be files
    #[arg(long, global = true)]
    json: bool,
}

/// `--format`: the experiment formats.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ExperimentFormatArg {
    /// Delimited text (plain or .gz)
    Csv,
    /// MCAP log
    Mcap,
    /// MATLAB level-5 MAT-file
    Mat,
    /// ASAM MDF4
    Mf4,
}

impl From<ExperimentFormatArg> for frfkit::io::experiment::ExperimentFormat {
    fn from(f: ExperimentFormatArg) -> Self {
        use frfkit::io::experiment::ExperimentFormat as F;
        match f {
            ExperimentFormatArg::Csv => F::Csv,
            ExperimentFormatArg::Mcap => F::Mcap,
            ExperimentFormatArg::Mat => F::Mat,
            ExperimentFormatArg::Mf4 => F::Mdf,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    DesignSignal(design_signal::Args),
    Simulate(simulate::Args),
    EstimateFrf(Box<estimate_frf::Args>),
    Fit(fit::Args),
    Realize(realize::Args),
    Model(model::Args),
    Decouple(decouple::Args),
    Loopshape(loopshape::Args),
    Hinf(hinf::Args),
    Uncertainty(uncertainty::Args),
    VariatorFit(variator_fit::Args),
    Compare(compare::Args),
    Convert(convert::Args),
    Batch(batch::Args),
    Completions(completions::CompletionsArgs),
    Man(completions::ManArgs),
    Demo(demo::Args),
}

fn run(command: Command, ctx: &common::Context) -> CliResult<()> {
    frfkit::io::begin_run(); // outputs may not replace what this run reads
    match command {
        Command::DesignSignal(a) => design_signal::run(a, ctx),
        Command::Simulate(a) if a.variator.is_some() => simulate_variator::run(a, ctx),
        Command::Simulate(a) => simulate::run(a, ctx),
        Command::EstimateFrf(a) => estimate_frf::run(*a, ctx),
        Command::Fit(a) => fit::run(a, ctx),
        Command::Realize(a) => realize::run(a, ctx),
        Command::Model(a) => model::run(a, ctx),
        Command::Decouple(a) => decouple::run(a, ctx),
        Command::Loopshape(a) => loopshape::run(a, ctx),
        Command::Hinf(a) => hinf::run(a, ctx),
        Command::Uncertainty(a) => uncertainty::run(a, ctx),
        Command::VariatorFit(a) => variator_fit::run(a, ctx),
        Command::Compare(a) => compare::run(a, ctx),
        Command::Convert(a) => convert::run(a, ctx),
        Command::Batch(a) => batch::run(a, ctx),
        Command::Completions(a) => completions::completions(a, ctx),
        Command::Man(a) => completions::man(a, ctx),
        Command::Demo(a) => demo::run(a, ctx),
    }
}

/// Run one subcommand given its arguments (without the program name), as the demo does.
fn dispatch(args: &[String], verbose: bool) -> Outcome {
    dispatch_collect(args, &Inherited { verbose, ..Default::default() })
}

/// What a job run by `batch` (or a demo step) takes from the run that started it.
#[derive(Debug, Clone, Default)]
struct Inherited {
    verbose: bool,
    strict: bool,
    read: frfkit::io::experiment::ReadOptions,
    /// `--gzip-level` of the parent run (`None`: the default).
    gzip_level: Option<u32>,
}

/// What a job run by [`dispatch_collect`] did.
struct Outcome {
    result: CliResult<()>,
    /// The lines it would have printed.
    messages: Vec<String>,
    /// The files it wrote.
    outputs: Vec<std::path::PathBuf>,
    /// The values it recorded for `--json`.
    values: frfkit::stage::Values,
}

/// Run one subcommand given its arguments (without the program name) and return its result
/// with the messages it would have printed and the files it wrote (for `batch`). The job's own
/// global options add to those it inherits.
fn dispatch_collect(args: &[String], parent: &Inherited) -> Outcome {
    let argv: Vec<OsString> =
        std::iter::once("frfkit".into()).chain(args.iter().map(OsString::from)).collect();
    let cli = match Cli::try_parse_from(&argv) {
        Ok(c) => c,
        Err(e) => {
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("").trim().trim_start_matches("error: ").to_string();
            return Outcome {
                result: Err(Error::usage(format!(
                    "{first} (see frfkit {} --help)",
                    args.first().map_or("", |s| s)
                ))
                .into()),
                messages: Vec::new(),
                outputs: Vec::new(),
                values: Default::default(),
            };
        }
    };
    let mut ctx = common::Context::new(&argv, parent.verbose && !cli.run.quiet);
    ctx.strict = parent.strict || cli.run.strict;
    ctx.job = true;
    ctx.read.mcap_time = cli.run.mcap_time.clone().or_else(|| parent.read.mcap_time.clone());
    ctx.read.mat_time = cli.run.time_column.clone().or_else(|| parent.read.mat_time.clone());
    ctx.read.mcap_skip_crc = parent.read.mcap_skip_crc || cli.run.mcap_no_crc;
    ctx.read.clock = frfkit::io::experiment::ClockPolicy {
        tolerance: cli.run.time_tolerance.unwrap_or(parent.read.clock.tolerance),
        given_rate: parent.read.clock.given_rate || cli.run.fs_clock,
    };
    ctx.read.format = cli.run.format.map(Into::into).or(parent.read.format);
    ctx.gzip_level = cli.run.gzip_level.or(parent.gzip_level).unwrap_or(frfkit::io::csv::DEFAULT_GZIP_LEVEL);
    ctx.read.csv = match csv_dialect(&cli.run) {
        Ok(Some(d)) => d,
        Ok(None) => parent.read.csv.clone(),
        Err(e) => {
            return Outcome {
                result: Err(Failure::Lib(e)),
                messages: Vec::new(),
                outputs: Vec::new(),
                values: Default::default(),
            };
        }
    };
    let result = error::catch(|| {
        error::panic_if_asked(args);
        run(cli.command, &ctx)
    })
    .map_err(|e| with_flag_hint(e, &argv));
    Outcome { result, messages: ctx.take_messages(), outputs: ctx.outputs(), values: ctx.take_values() }
}

/// A library error about a request field gets the option that sets it on this command line,
/// e.g. `… (--noise-bins)`, found among the options of the subcommand `args` names.
/// The CSV dialect of the run's flags (`None`: none given).
fn csv_dialect(run: &RunFlags) -> frfkit::Result<Option<frfkit::io::csv::CsvDialect>> {
    if run.csv_separator.is_none()
        && !run.decimal_comma
        && run.csv_columns.is_none()
        && run.time_column.is_none()
    {
        return Ok(None);
    }
    let separator = match run.csv_separator.as_deref() {
        None => b',',
        Some("tab" | "\\t" | "\t") => b'\t',
        Some(s) if s.len() == 1 => s.as_bytes()[0],
        Some(s) => {
            return Err(Error::usage(format!("--csv-separator: '{s}' is not one character (or 'tab')")));
        }
    };
    let columns = run.csv_columns.as_deref().map(|c| c.split(',').map(|n| n.trim().to_string()).collect());
    Ok(Some(frfkit::io::csv::CsvDialect {
        separator,
        decimal_comma: run.decimal_comma,
        columns,
        time: run.time_column.clone(),
    }))
}

/// Request fields whose option has another name.
const FIELD_ALIASES: [(&str, &str); 1] = [("noise", "noise_estimate")];

/// The long option that sets the request field `field` on the command line `args` (program
/// name first): among the subcommand's own options, then the global ones.
fn flag_for(args: &[impl AsRef<std::ffi::OsStr>], field: &str) -> Option<String> {
    let field = FIELD_ALIASES.iter().find(|(f, _)| *f == field).map_or(field, |(_, id)| *id);
    let mut cmd = Cli::command();
    for a in args.iter().skip(1) {
        let a = a.as_ref().to_string_lossy();
        match cmd.find_subcommand(a.as_ref()) {
            Some(sub) => cmd = sub.clone(),
            None if !a.starts_with('-') => break,
            None => {}
        }
    }
    let root = Cli::command();
    cmd.get_arguments()
        .chain(root.get_arguments())
        // a request field, or the flag holding its raw value (`transient_periods_arg`)
        .find(|arg| arg.get_id() == field || arg.get_id().as_str().strip_suffix("_arg") == Some(field))
        .and_then(|arg| arg.get_long())
        .map(str::to_string)
}

/// A library text with the request fields it names as `{field}` put as the options that set
/// them (`{transient_degree}` → `--transient-degree`); braces that name no option of this
/// command stay as they are (`{name}` in a batch pattern).
pub(crate) fn with_flags(text: &str, args: &[impl AsRef<std::ffi::OsStr>]) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        let field = after.find('}').map(|close| &after[..close]);
        match field {
            Some(f) if !f.is_empty() && f.bytes().all(|b| b.is_ascii_lowercase() || b == b'_') => {
                match flag_for(args, f) {
                    Some(l) => out.push_str(&format!("--{l}")),
                    None => out.push_str(&format!("{{{f}}}")),
                }
                rest = &after[f.len() + 1..];
            }
            _ => {
                out.push('{');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

fn with_flag_hint(f: Failure, args: &[OsString]) -> Failure {
    let Failure::Lib(e) = &f else { return f };
    let e = e.clone().map_message(|m| with_flags(m, args));
    let Some(field) = e.field() else { return Failure::Lib(e) };
    let flag = flag_for(args, field);
    match flag.as_deref() {
        // the two options that help with time stamps that are not uniform
        Some("time-tolerance") => Failure::Lib(
            Error::new(e.kind(), format!("{e} (--time-tolerance, --fs-clock)")).with_field(field),
        ),
        Some("mcap-time") if e.message().contains("(log time ") => Failure::Lib(
            Error::new(e.kind(), format!("{e} (--mcap-time, --time-tolerance, --fs-clock)"))
                .with_field(field),
        ),
        Some(long) => Failure::Lib(Error::new(e.kind(), format!("{e} (--{long})")).with_field(field)),
        None => Failure::Lib(e),
    }
}

/// On SIGINT, SIGTERM or SIGHUP: remove the temporary and backup files of every output set
/// (the files in place stay as they were: a commit in progress finishes or restores first),
/// then exit with 128 + the signal number, as a shell reports it — or 0 when the signal waited
/// for a commit that put the whole set in place (the exit code says what is on disk).
fn remove_temporaries_on_interrupt() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    // In the handler itself, at delivery: whether the signal came during a commit. The thread
    // below may run only after the commit has ended (a loaded machine), and must still know.
    for sig in [SIGINT, SIGTERM, SIGHUP] {
        // SAFETY: the action only loads and stores atomics, which is async-signal-safe.
        let _ = unsafe {
            signal_hook::low_level::register(sig, || {
                if frfkit::io::committing() {
                    SIGNAL_IN_COMMIT.store(true, std::sync::atomic::Ordering::SeqCst);
                }
            })
        };
    }
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else { return };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            if frfkit::io::committing() {
                SIGNAL_IN_COMMIT.store(true, std::sync::atomic::Ordering::SeqCst);
            }
            let during_commit = SIGNAL_IN_COMMIT.load(std::sync::atomic::Ordering::SeqCst);
            frfkit::io::abandon_outputs();
            if during_commit && frfkit::io::committed() {
                // the signal came while the set was committed: it waited, and the set is in place
                tell_interrupted_after_commit();
                std::process::exit(0);
            }
            std::process::exit(128 + sig);
        }
    });
}

/// A signal arrived while an output set was being committed.
static SIGNAL_IN_COMMIT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Say once (the interrupt thread or the main thread, whichever ends first) that a signal
/// waited for the commit and the set is in place.
fn tell_interrupted_after_commit() {
    static TOLD: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    if !TOLD.swap(true, std::sync::atomic::Ordering::SeqCst) {
        eprintln!("frfkit: interrupted after the outputs were written: they are this run's complete set");
    }
}

/// Run the command line `args` (program name first); returns the exit code.
pub fn main(args: Vec<OsString>) -> i32 {
    error::install_panic_hook();
    remove_temporaries_on_interrupt();
    let cli = match Cli::try_parse_from(&args) {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                let _ = e.print(); // --help, --version
                return 0;
            }
            // one line, like every other error: clap's message up to its usage block, joined
            let text = e.render().to_string();
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
                .map(str::trim)
                .collect();
            let joined = message.join(" ");
            let joined = joined.strip_prefix("error: ").unwrap_or(&joined);
            eprintln!("frfkit: error: {joined} (see --help)");
            if args.iter().any(|a| a == "--json") {
                let ctx = common::Context::new(&args, false);
                let e = Error::usage(format!("{joined} (see --help)"));
                let _ = common::print_stdout(&ctx.summary_json(&Err(e.into()), 2));
            }
            return 2;
        }
    };
    let mut ctx = common::Context::new(&args, !cli.run.quiet);
    ctx.strict = cli.run.strict;
    ctx.read.mcap_time = cli.run.mcap_time.clone();
    ctx.read.mat_time = cli.run.time_column.clone();
    ctx.read.mcap_skip_crc = cli.run.mcap_no_crc;
    ctx.read.clock = frfkit::io::experiment::ClockPolicy {
        tolerance: cli.run.time_tolerance.unwrap_or(frfkit::io::experiment::DEFAULT_JITTER),
        given_rate: cli.run.fs_clock,
    };
    ctx.read.format = cli.run.format.map(Into::into);
    ctx.gzip_level = cli.run.gzip_level.unwrap_or(frfkit::io::csv::DEFAULT_GZIP_LEVEL);
    let dialect = csv_dialect(&cli.run);
    if let Ok(Some(d)) = &dialect {
        ctx.read.csv = d.clone();
    }
    ctx.json = cli.run.json;
    let words: Vec<String> = args.iter().skip(1).map(|a| a.to_string_lossy().into_owned()).collect();
    let result = error::catch(|| {
        error::panic_if_asked(&words);
        dialect.clone().map_err(Failure::Lib)?;
        run(cli.command, &ctx)
    })
    .map_err(|e| with_flag_hint(e, &args));
    let code = match &result {
        Ok(()) => {
            ctx.flush();
            0
        }
        Err(e) if e.is_closed_stdout() => return 0,
        Err(e) => {
            eprintln!("frfkit: error: {e}");
            e.exit_code()
        }
    };
    if SIGNAL_IN_COMMIT.load(std::sync::atomic::Ordering::SeqCst) && frfkit::io::committed() {
        // the run got to its end before the interrupt thread: the same word, once
        tell_interrupted_after_commit();
    }
    if ctx.json && common::print_stdout(&ctx.summary_json(&result, code)).is_err() {
        return code; // stdout closed: nothing more to say
    }
    code
}
