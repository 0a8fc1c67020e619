//! What every stage call shares: the notes it leaves for the user (summary lines and
//! warnings, in order), the figures it draws, and the progress callback of long stages.
//!
//! A stage is one library call — request in, report out (e.g. [`crate::fit::fit`]). Its report
//! holds the numbers and documents; its notes say in words what a user would want to read, and
//! a caller prints them or not. Nothing in the library prints.

/// One line for the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Note {
    /// A summary line.
    Info(String),
    /// Something that may make the result less trustworthy (a biased method, a coarse grid, a
    /// fit at a bound, ...).
    Warning(String),
}

impl Note {
    /// The text.
    pub fn text(&self) -> &str {
        match self {
            Note::Info(s) | Note::Warning(s) => s,
        }
    }
    /// `true` for a warning.
    pub fn is_warning(&self) -> bool {
        matches!(self, Note::Warning(_))
    }
}

/// The notes of a stage, in order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Notes(pub Vec<Note>);

impl Notes {
    /// No notes.
    pub fn new() -> Self {
        Notes(Vec::new())
    }
    /// Add a summary line.
    pub fn info(&mut self, line: impl Into<String>) {
        self.0.push(Note::Info(line.into()));
    }
    /// Add a warning.
    pub fn warn(&mut self, line: impl Into<String>) {
        self.0.push(Note::Warning(line.into()));
    }
    /// Append other notes.
    pub fn extend(&mut self, other: Notes) {
        self.0.extend(other.0);
    }
    /// The warnings only.
    pub fn warnings(&self) -> impl Iterator<Item = &str> {
        self.0.iter().filter(|n| n.is_warning()).map(Note::text)
    }
}

/// An SVG figure a stage drew, with the suffix a caller appends to its output stem (e.g.
/// `"-loop1.svg"` beside `loops.json` gives `loops-loop1.svg`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// Suffix of the file name, `.svg` included.
    pub suffix: String,
    /// The SVG document.
    pub svg: String,
}

impl Figure {
    /// A figure with `suffix`.
    pub fn new(suffix: impl Into<String>, svg: String) -> Self {
        Figure { suffix: suffix.into(), svg }
    }
}

/// Progress of a long stage: `done` of `total` units (files, samples) finished, the item at
/// hand. Called from the stage's thread; a caller may draw a bar with it.
pub type Progress<'a> = dyn Fn(ProgressStep<'_>) + 'a;

/// One progress report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProgressStep<'a> {
    /// Units done.
    pub done: u64,
    /// Units in all.
    pub total: u64,
    /// What is being worked on (a file name), or empty.
    pub item: &'a str,
}

/// A progress callback that ignores every report.
pub fn no_progress(_: ProgressStep<'_>) {}

/// The headline numbers of a stage, by name (`values` of the `--json` run summary; each
/// stage's names are listed in docs/cli.md). Keys are `.`-separated paths, e.g. `y1.peak`.
pub type Values = std::collections::BTreeMap<String, serde_json::Value>;

/// Per column of a time series: its largest magnitude (`NAME.peak`), its root mean square
/// (`NAME.rms`) and its last sample (`NAME.final`), with the sample count (`samples`).
pub fn series_values(names: &[String], columns: &[Vec<f64>]) -> Values {
    let mut v = Values::new();
    v.insert("samples".into(), columns.first().map_or(0, Vec::len).into());
    for (name, c) in names.iter().zip(columns) {
        let peak = c.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        // scaled by the peak, so that samples up to f64::MAX square without overflow
        let rms = if peak > 0.0 && !c.is_empty() {
            peak * (c.iter().map(|x| (x / peak).powi(2)).sum::<f64>() / c.len() as f64).sqrt()
        } else {
            0.0
        };
        v.insert(format!("{name}.peak"), peak.into());
        v.insert(format!("{name}.rms"), rms.into());
        if let Some(&last) = c.last() {
            v.insert(format!("{name}.final"), last.into());
        }
    }
    v
}
