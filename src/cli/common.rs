//! Helpers shared by the subcommands: provenance, `name=value` lists, output naming.

use super::error::{CliResult, Failure};
use frfkit::io::envelope::{InputFile, Provenance};
use frfkit::io::{OutputSet, json, sha256_file};
use frfkit::{Error, Result};
use serde::Serialize;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// What every subcommand needs to know about its invocation.
pub struct Context {
    /// Arguments after the program name, for provenance.
    pub command: Vec<String>,
    /// Print summaries on stderr.
    pub verbose: bool,
    /// `--strict`: a warning fails the run before any output is written.
    pub strict: bool,
    /// How experiment files are read (`--mcap-time`).
    pub read: frfkit::io::experiment::ReadOptions,
    /// `--json`: a run summary goes to stdout (see [`Context::summary_json`]).
    pub json: bool,
    /// `--gzip-level`: compression of `.csv.gz` outputs.
    pub gzip_level: u32,
    /// A job of `batch`: report lines join the job's messages (printed in file order), since
    /// jobs running in parallel cannot share stdout.
    pub job: bool,
    /// What the run summary reports: every line said, the warnings, the files written and
    /// the key values a subcommand recorded.
    record: std::cell::RefCell<Record>,
    /// Warnings said so far (counted with or without `verbose`), the first one kept.
    warnings: std::cell::RefCell<(usize, Option<String>)>,
    /// Summary lines and warnings, printed when the run succeeds: a failed run prints its one
    /// error line and nothing else.
    messages: std::cell::RefCell<Vec<String>>,
    /// Report lines for standard output (`compare`), printed by [`Context::print_report`].
    report_lines: std::cell::RefCell<Vec<String>>,
}

impl Context {
    pub fn new(args: &[OsString], verbose: bool) -> Self {
        Context {
            command: args.iter().skip(1).map(|a| a.to_string_lossy().into_owned()).collect(),
            verbose,
            strict: false,
            read: Default::default(),
            json: false,
            gzip_level: frfkit::io::csv::DEFAULT_GZIP_LEVEL,
            job: false,
            record: Default::default(),
            warnings: std::cell::RefCell::new((0, None)),
            messages: std::cell::RefCell::new(Vec::new()),
            report_lines: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// Provenance of a run that read `inputs`.
    pub fn provenance(&self, inputs: &[&Path]) -> Result<Provenance> {
        let hashed: Vec<(&Path, Option<String>)> = inputs.iter().map(|p| (*p, None)).collect();
        self.provenance_hashed(&hashed)
    }

    /// Provenance with some hashes already known (computed while the file was parsed).
    pub fn provenance_hashed(&self, inputs: &[(&Path, Option<String>)]) -> Result<Provenance> {
        Ok(Provenance::new(
            self.command.clone(),
            inputs
                .iter()
                .map(|(p, h)| {
                    let sha256 = match h {
                        Some(h) => h.clone(),
                        None => sha256_file(p)?,
                    };
                    Ok(InputFile { file: p.display().to_string(), sha256 })
                })
                .collect::<Result<_>>()?,
        ))
    }

    /// Queue a summary line or warning for stderr (printed by [`Context::flush`] on success).
    /// Lines starting `warning:` or `frfkit: warning:` are counted as warnings (`--strict`).
    pub fn say(&self, line: impl AsRef<str>) {
        let l = line.as_ref().trim_start();
        let mut record = self.record.borrow_mut();
        if let Some(w) = l.strip_prefix("frfkit: warning: ").or_else(|| l.strip_prefix("warning: ")) {
            let mut ws = self.warnings.borrow_mut();
            ws.0 += 1;
            ws.1.get_or_insert_with(|| w.to_string());
            record.warnings.push(w.to_string());
        } else if !l.starts_with("wrote ") {
            record.messages.push(l.to_string());
        }
        if self.verbose {
            self.messages.borrow_mut().push(line.as_ref().to_string());
        }
    }

    /// Queue a stage's notes: summary lines as they are, warnings as `frfkit: warning: …`.
    pub fn notes(&self, notes: &frfkit::stage::Notes) {
        // the program name stands first in the command line the flags are looked up in
        let args: Vec<&str> =
            std::iter::once("frfkit").chain(self.command.iter().map(String::as_str)).collect();
        for n in &notes.0 {
            let text = super::with_flags(n.text(), &args);
            match n {
                frfkit::stage::Note::Info(_) => self.say(text),
                frfkit::stage::Note::Warning(_) => self.say(format!("frfkit: warning: {text}")),
            }
        }
    }

    /// A progress bar on stderr for long work (`len` steps of `unit`): drawn only when stderr
    /// is a terminal (indicatif hides it otherwise) and neither `--quiet` nor `--json` is given;
    /// never in a batch job or demo step (the batch or demo draws its own).
    pub fn progress(&self, len: u64, unit: &str) -> indicatif::ProgressBar {
        if !self.verbose || self.json || self.job {
            return indicatif::ProgressBar::hidden();
        }
        let bar = indicatif::ProgressBar::new(len);
        let template = format!("{{bar:30}} {{pos}}/{{len}} {unit} {{msg}} [{{elapsed}}, {{eta}} left]");
        if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
            bar.set_style(style);
        }
        bar
    }

    /// Record a key result for the `--json` summary (`values.NAME`), e.g. a margin or a count.
    pub fn value(&self, name: &str, value: impl Into<serde_json::Value>) {
        self.record.borrow_mut().values.insert(name.to_string(), value.into());
    }

    /// Record a stage's headline numbers ([`frfkit::stage::Values`]) for the `--json` summary.
    pub fn values(&self, values: frfkit::stage::Values) {
        self.record.borrow_mut().values.extend(values);
    }

    /// The recorded values, removed (a demo step's, recorded by the demo under the step).
    pub fn take_values(&self) -> frfkit::stage::Values {
        std::mem::take(&mut self.record.borrow_mut().values)
    }

    /// Print a report line on stdout (`compare`); with `--json` it goes into the summary's
    /// `report` instead, so that stdout holds one JSON document.
    pub fn report(&self, line: impl AsRef<str>) {
        if self.json {
            self.record.borrow_mut().report.push(line.as_ref().to_string());
        } else if self.job {
            self.say(line);
        } else {
            self.report_lines.borrow_mut().push(line.as_ref().to_string());
        }
    }

    /// The `frfkit/run@1` summary of this run (`--json`): `result` is what the subcommand
    /// returned, `exit` its exit code.
    pub fn summary_json(&self, result: &CliResult<()>, exit: i32) -> String {
        let r = self.record.borrow();
        let error = result.as_ref().err().map(|e| RunError { kind: e.kind_name(), message: e.to_string() });
        let summary = RunSummary {
            schema: "frfkit/run@1",
            command: &self.command,
            ok: result.is_ok(),
            exit,
            error,
            outputs: r.outputs.iter().map(|p| p.display().to_string()).collect(),
            warnings: &r.warnings,
            messages: &r.messages,
            report: &r.report,
            values: &r.values,
        };
        json::to_pretty_string(&summary).unwrap_or_default()
    }

    /// Print the report lines queued by [`Context::report`] on standard output.
    pub fn print_report(&self) -> Result<()> {
        let lines: Vec<String> = self.report_lines.borrow_mut().drain(..).collect();
        if lines.is_empty() {
            return Ok(());
        }
        print_stdout(&(lines.join("\n") + "\n"))
    }

    /// The files written so far.
    pub fn outputs(&self) -> Vec<PathBuf> {
        self.record.borrow().outputs.clone()
    }

    /// Count files written by a job of this run (`batch`) as written by it.
    pub fn add_outputs(&self, paths: Vec<PathBuf>) {
        self.record.borrow_mut().outputs.extend(paths);
    }

    /// The queued lines, removed (a batch job's messages, printed by the batch).
    pub fn take_messages(&self) -> Vec<String> {
        self.messages.borrow_mut().drain(..).collect()
    }

    /// Print the queued lines (a batch job's stay queued for the batch, which prints them in
    /// file order).
    pub fn flush(&self) {
        if self.job {
            return;
        }
        for m in self.messages.borrow_mut().drain(..) {
            eprintln!("{m}");
        }
    }
}

/// The `frfkit/run@1` document (docs/formats.md).
#[derive(Serialize)]
struct RunSummary<'a> {
    schema: &'static str,
    command: &'a [String],
    ok: bool,
    exit: i32,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<RunError>,
    outputs: Vec<String>,
    warnings: &'a [String],
    messages: &'a [String],
    #[serde(skip_serializing_if = "<[String]>::is_empty")]
    report: &'a [String],
    values: &'a std::collections::BTreeMap<String, serde_json::Value>,
}

#[derive(Serialize)]
struct RunError {
    kind: &'static str,
    message: String,
}

/// What a `--json` run summary holds beyond the command and its result.
#[derive(Default)]
struct Record {
    messages: Vec<String>,
    warnings: Vec<String>,
    report: Vec<String>,
    outputs: Vec<PathBuf>,
    values: std::collections::BTreeMap<String, serde_json::Value>,
}

/// Expand glob patterns among input file arguments (quoted patterns in scripts, shells that do
/// not expand them): an argument with `*`, `?` or `[` that is not an existing file is replaced by
/// the files it matches, in sorted order; a pattern that matches nothing is an error naming it.
/// Other arguments are kept as they are (`-` included).
pub fn expand_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::with_capacity(args.len());
    for a in args {
        let text = a.to_string_lossy();
        if !text.contains(['*', '?', '[']) || a.exists() {
            out.push(a.clone());
            continue;
        }
        let paths =
            glob::glob(&text).map_err(|e| Error::usage(format!("'{text}': not a valid pattern: {e}")))?;
        let mut found: Vec<PathBuf> =
            paths.map(|p| p.map_err(|e| Error::io(e.path(), "read", e.error()))).collect::<Result<_>>()?;
        if found.is_empty() {
            return Err(Error::data(format!("'{text}': no file matches")));
        }
        found.sort();
        out.extend(found);
    }
    Ok(out)
}

/// Parse `name=value[,name=value...]` for the given channel names, or a bare value for all
/// channels. Unlisted channels get `default`.
pub fn assignments(option: &str, text: &str, names: &[String], default: f64) -> Result<Vec<f64>> {
    let text = text.trim();
    if let Ok(v) = text.parse::<f64>() {
        if !v.is_finite() {
            return Err(Error::usage(format!("{option}: '{text}' is not a finite number")));
        }
        return Ok(vec![v; names.len()]);
    }
    let mut out = vec![default; names.len()];
    for item in text.split(',') {
        let (name, value) = item.split_once('=').ok_or_else(|| {
            Error::usage(format!("{option}: '{item}' is not NAME=VALUE (channels: {})", names.join(", ")))
        })?;
        let i = names.iter().position(|n| n == name.trim()).ok_or_else(|| {
            Error::usage(format!("{option}: no channel '{}' (channels: {})", name.trim(), names.join(", ")))
        })?;
        out[i] =
            value.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                Error::usage(format!("{option}: '{}' is not a finite number", value.trim()))
            })?;
    }
    Ok(out)
}

/// Comma-separated column names, blanks trimmed, empty names dropped.
pub fn names(text: &str) -> Vec<String> {
    text.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// Parse one finite number.
pub fn number(option: &str, text: &str) -> Result<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| Error::usage(format!("{option}: '{}' is not a finite number", text.trim())))
}

/// Parse a comma-separated list of finite numbers.
pub fn numbers(option: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',').map(|s| number(option, s)).collect()
}

/// Parse `F1:F2` into an increasing pair of frequencies.
pub fn band(option: &str, text: &str) -> Result<(f64, f64)> {
    let v: Vec<f64> = text
        .split(':')
        .map(|s| s.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::usage(format!("{option}: '{text}' is not F1:F2")))?;
    match v[..] {
        [a, b] if a.is_finite() && b.is_finite() && 0.0 <= a && a < b => Ok((a, b)),
        _ => Err(Error::usage(format!("{option}: '{text}' is not F1:F2 with 0 ≤ F1 < F2"))),
    }
}

/// `stem` + `suffix` (e.g. `out/sig` + `.json`).
pub fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// `path` with its extension (`.csv`, `.csv.gz`, `.json`) replaced by `.svg`.
pub fn svg_beside(path: &Path) -> PathBuf {
    if frfkit::io::is_stdio(path) {
        return PathBuf::from("stdout.svg");
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let base = name.strip_suffix(".gz").unwrap_or(&name);
    let base = base.rsplit_once('.').map_or(base, |(b, _)| b);
    path.with_file_name(format!("{base}.svg"))
}

/// Stage a JSON document.
pub fn write_json<T: Serialize>(set: &mut OutputSet, path: &Path, value: &T) -> Result<()> {
    let text = json::to_pretty_string(value).map_err(|e| e.context(path.display()))?;
    set.write_bytes(path, text.as_bytes())
}

/// Commit the outputs and list them on stderr. Under `--strict` a warning said so far fails the
/// run instead, and nothing is written.
pub fn commit(ctx: &Context, set: OutputSet) -> CliResult<Vec<PathBuf>> {
    let (count, first) = ctx.warnings.borrow().clone();
    if ctx.strict && count > 0 {
        drop(set); // nothing is written
        return Err(Failure::Strict(format!(
            "--strict: {count} warning(s), nothing written: {}",
            first.unwrap_or_default()
        )));
    }
    if ctx.json && set.paths().iter().any(|p| frfkit::io::is_stdio(p)) {
        return Err(Error::usage(
            "--json prints the run summary on standard output: write the outputs to files, not '-'",
        )
        .into());
    }
    let written = set.commit()?;
    ctx.record.borrow_mut().outputs.extend(written.iter().cloned());
    for p in &written {
        if frfkit::io::is_stdio(p) {
            ctx.say("wrote standard output");
        } else {
            ctx.say(format!("wrote {}", p.display()));
        }
    }
    Ok(written)
}

/// Write `text` on standard output and flush (an error naming `<stdout>` keeps the cause, so a
/// closed pipe is told apart).
pub fn print_stdout(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| Error::io(Path::new("<stdout>"), "write", &e))
}

/// `dir/NAME` for every input: its file name, or where inputs share a file name (one folder
/// per operating point) the trailing path parts that tell them apart joined by `-`
/// (`r0.60/estimated-frf.json` → `r0.60-estimated-frf.json`); refused only for inputs no path
/// part tells apart (`what` says what the outputs are).
pub fn unique_names_in(dir: &Path, inputs: &[PathBuf], what: &str) -> Result<Vec<PathBuf>> {
    let paths: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    let labels = frfkit::io::names::distinct_labels(&paths);
    let mut seen = std::collections::BTreeSet::new();
    labels
        .iter()
        .map(|l| {
            let name = l.replace(['/', '\\'], "-");
            if !seen.insert(name.clone()) {
                return Err(Error::usage(format!(
                    "two input FRFs are both {l}: their {what} would collide in {}",
                    dir.display()
                )));
            }
            Ok(dir.join(name))
        })
        .collect()
}

/// Stage a stage's figures beside `stem` (`stem` + each figure's suffix).
pub fn write_figures(set: &mut OutputSet, stem: &Path, figures: &[frfkit::stage::Figure]) -> Result<()> {
    for f in figures {
        set.write_bytes(&with_suffix(stem, &f.suffix), f.svg.as_bytes())?;
    }
    Ok(())
}

/// The file name of `path` (for plot titles, which have room for little more).
pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// `path` without a trailing `.json` (the stem side outputs are named after).
pub fn json_stem(path: &Path) -> PathBuf {
    if frfkit::io::is_stdio(path) {
        return PathBuf::from("stdout");
    }
    let name = file_name(path);
    path.with_file_name(name.strip_suffix(".json").unwrap_or(&name))
}
