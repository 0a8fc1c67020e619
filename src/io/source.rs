//! The experiment-source interface at the bottom of `io`: an [`ExperimentSource`] streams rows
//! of named signal columns and reports the sample rate, whatever the file format; the `Clock`
//! that every reader checks its time stamps with, and the messages they share. The readers
//! (CSV, MCAP, MDF4, MAT) implement it beside this file; [`super::experiment`] opens a file
//! with the reader its format needs.

use crate::error::{Error, Result};
use std::path::Path;

/// Sampling of a streamed record, known once the last row has been read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Rows streamed.
    pub rows: usize,
    /// Sample rate in Hz (from the time column, or as given).
    pub fs_hz: f64,
    /// Time of the first sample in seconds (0 without a time column).
    pub t0: f64,
}

/// A file of uniformly sampled signals, read row by row.
pub trait ExperimentSource {
    /// The file (for messages).
    fn path(&self) -> &Path;
    /// Signal names (every column but the time column), in file order.
    fn names(&self) -> &[String];
    /// Stream every row: `sink` receives the values of the signal columns `columns` (indices
    /// into [`ExperimentSource::names`]), in that order. Only those columns (and the time
    /// column) are parsed and checked. `fs_hz` is the sample rate given by the user: required
    /// without a time column, checked against it otherwise.
    ///
    /// # Errors
    /// A field that is not a number, a row of the wrong length, a non-uniform or mismatched sample
    /// rate, a truncated or unreadable file, or an error of `sink`; every error names the file,
    /// line and column.
    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing>;

    /// Number of data rows, by a quick scan that does not parse numbers (needed up front by
    /// estimators that weight periods by their position in the record). With the sample rate
    /// `fs_hz` and a time column, a source may compute it from the first and last time stamps
    /// instead (`stream` later checks the sampling is uniform, which makes that exact).
    /// `columns` are those a later `stream` will read (a log's channels may differ in length).
    ///
    /// # Errors
    /// A file that cannot be read to the end.
    fn count_rows(&mut self, columns: &[usize], fs_hz: Option<f64>) -> Result<usize>;

    /// The number of data rows where the source can tell without reading the record (the last
    /// time stamp of a plain CSV, an MCAP summary's statistics), else `None`. What the file
    /// says, not a count: a caller that relies on it checks it against the rows streamed.
    fn rows_without_reading(&mut self, _columns: &[usize], _fs_hz: Option<f64>) -> Option<usize> {
        None
    }

    /// Start again from the first row: the next [`ExperimentSource::stream`] reads the whole
    /// record once more (a second pass, e.g. when a guessed row count proved wrong).
    ///
    /// # Errors
    /// A file that can no longer be opened or whose header changed.
    fn restart(&mut self) -> Result<()>;

    /// The sample rate the first time stamps give (`1/(t₁ − t₀)`, snapped to 10 significant
    /// digits where that is within 1e-9), without reading the record; `None` where the source
    /// cannot tell (no time column, fewer than two rows in reach). [`ExperimentSource::stream`]
    /// later checks the whole record against it (uniform sampling, the same rate within 1e-6).
    fn sample_rate_hint(&mut self) -> Option<f64> {
        None
    }

    /// How the file is read where that is not its format's usual layout (a MAT-file matrix
    /// whose rows are the signals), as summary lines for the user.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }

    /// Whether the rows carry time stamps (by default: whether the first ones give a rate).
    fn has_time_stamps(&mut self) -> bool {
        self.sample_rate_hint().is_some()
    }

    /// Check the time stamps by `policy` from the next [`ExperimentSource::stream`] on (the
    /// default, for sources without time stamps, ignores it).
    fn set_clock(&mut self, _policy: ClockPolicy) {}

    /// Lowercase hex SHA-256 of the file's bytes, computed as they were read (the rest of the
    /// file is read first if a stream stopped early).
    ///
    /// # Errors
    /// A file that cannot be read to the end.
    fn sha256_hex(&mut self) -> Result<String>;

    /// Index of column `name`, or an error naming the file and the columns it has (and
    /// [`ExperimentSource::missing_note`]).
    ///
    /// # Errors
    /// A column the file does not have (the error lists those it has).
    fn column_index(&self, name: &str) -> Result<usize> {
        self.names()
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| no_column(self.path(), name, self.names(), &self.missing_note(name)))
    }

    /// What the file holds under `name` that is not a column, as `"; ..."` for the error of
    /// [`ExperimentSource::column_index`] (a skipped channel and why, the time vector), or empty.
    fn missing_note(&self, _name: &str) -> String {
        String::new()
    }
}

/// The error for a column `name` that `path` lacks, listing the columns it has, or `note`.
/// With a note (the name is in the file, but not as a signal) the list is left out: the note
/// says what the name is.
pub(crate) fn no_column(path: &Path, name: &str, names: &[String], note: &str) -> Error {
    if note.is_empty() {
        Error::data(format!(
            "{}: no column '{}' (columns: {})",
            path.display(),
            super::names::clip(name),
            super::names::clip_list(names)
        ))
    } else {
        Error::data(format!("{}: no column '{}'{note}", path.display(), super::names::clip(name)))
    }
}

/// Snap a rate computed from printed times to 10 significant digits when that is within 1e-9
/// relative (so `t` printed in decimal gives `fs = 50`, not `50.00000000000001`).
#[doc(hidden)]
pub fn snap_rate(raw: f64) -> f64 {
    let snapped: f64 = format!("{raw:.9e}").parse().unwrap_or(raw);
    if ((snapped - raw) / raw).abs() < 1e-9 { snapped } else { raw }
}

/// A sample rate given by the user must be a positive number of Hz.
///
/// # Errors
/// A rate that is not finite and positive (a usage error).
#[doc(hidden)]
pub fn check_rate(fs_hz: Option<f64>) -> Result<()> {
    match fs_hz {
        Some(fs) if !(fs.is_finite() && fs > 0.0) => {
            Err(Error::usage(format!("sample rate {fs} Hz must be positive")))
        }
        _ => Ok(()),
    }
}

/// How strictly a time column must follow a uniform clock ([`crate::io::experiment::ReadOptions::clock`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockPolicy {
    /// Largest deviation of a time stamp from where a uniform clock puts it, relative to the
    /// sample interval (default [`DEFAULT_JITTER`]: recorders stamp samples with jitter of
    /// nanoseconds to microseconds on millisecond intervals).
    pub tolerance: f64,
    /// The samples are uniform at the given sample rate whatever the time stamps say: the
    /// stamps are not checked and the rate is the given one (a master channel with more
    /// jitter than the tolerance, a clock that drifts).
    pub given_rate: bool,
}

/// Default [`ClockPolicy::tolerance`]: 1 % of the sample interval, as MCAP's step check.
pub const DEFAULT_JITTER: f64 = 0.01;

impl Default for ClockPolicy {
    fn default() -> Self {
        ClockPolicy { tolerance: DEFAULT_JITTER, given_rate: false }
    }
}

impl ClockPolicy {
    /// A tolerance must lie in (0, 0.5) of a step.
    ///
    /// # Errors
    /// A tolerance outside that range (a usage error about `time_tolerance`).
    pub fn check(&self) -> Result<()> {
        if !(self.tolerance > 0.0 && self.tolerance < 0.5) {
            return Err(Error::usage(format!(
                "the time-stamp tolerance {} must lie between 0 and 0.5 of a sample interval",
                self.tolerance
            ))
            .with_field("time_tolerance"));
        }
        Ok(())
    }
}

/// Why a time stamp was refused by [`Clock::tick`], and the request field that relaxes it.
pub(crate) struct ClockFault {
    why: String,
    field: Option<&'static str>,
}

impl ClockFault {
    /// The error, placed by `place` (which names the file, line or sample, and column).
    pub(crate) fn at(self, place: impl FnOnce(String) -> Error) -> Error {
        let e = place(self.why);
        match self.field {
            Some(f) => e.with_field(f),
            None => e,
        }
    }
}

/// Uniform-sampling check of a time column as rows stream past, and the sample rate it gives.
/// The caller counts `rows` (with or without a time column) after each row's
/// [`Clock::tick`].
#[derive(Debug, Default)]
#[doc(hidden)]
pub struct Clock {
    /// Rows seen so far.
    pub(crate) rows: usize,
    /// The first time stamp.
    pub(crate) t0: f64,
    last: f64,
    dt: f64,
    /// The row whose stamp gave `dt` (1, then powers of two).
    dt_row: usize,
    policy: ClockPolicy,
}

impl Clock {
    /// A clock checked by `policy`.
    pub(crate) fn new(policy: ClockPolicy) -> Clock {
        Clock { policy, ..Clock::default() }
    }

    /// Check the time stamp `t` of row `rows`: time must increase, and every stamp must lie
    /// where a uniform clock puts it, up to the policy's tolerance `τ` (a fraction of the
    /// interval) of jitter. The clock is `t₀ + i·Δ`, `Δ` from the span to row `r` (1, then
    /// every power of two), so it is known to `2τΔ/r` and the position of row `i` to
    /// `τΔ(2 + 2i/r)` (both ends of the span and the stamp may each be off by `τΔ`): the check
    /// is of the position (no drift), not of each step. With
    /// [`ClockPolicy::given_rate`] nothing is checked. The error is the reason, without the
    /// place (the caller names the file, line or sample, and column).
    pub(crate) fn tick(&mut self, t: f64) -> std::result::Result<(), ClockFault> {
        if self.policy.given_rate {
            if self.rows == 0 {
                self.t0 = t;
            }
            self.last = t;
            return Ok(());
        }
        match self.rows {
            0 => self.t0 = t,
            1 => {
                self.dt = t - self.t0;
                self.dt_row = 1;
                if self.dt.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return Err(ClockFault {
                        why: format!("time does not increase ({} s, then {t} s)", self.t0),
                        field: None,
                    });
                }
            }
            i => {
                let expect = self.t0 + i as f64 * self.dt;
                let tol = self.policy.tolerance;
                let allowed = tol * self.dt * (2.0 + 2.0 * i as f64 / self.dt_row as f64);
                if (t - expect).abs() > allowed {
                    return Err(ClockFault {
                        why: format!(
                            "sampling is not uniform: t = {} s is {} of a step off the uniform clock (±{tol})",
                            crate::error::show_number(t),
                            crate::error::show_rounded((t - expect).abs() / self.dt, 3),
                        ),
                        field: Some("time_tolerance"),
                    });
                }
                if i.is_power_of_two() {
                    self.dt = (t - self.t0) / i as f64;
                    self.dt_row = i;
                }
            }
        }
        self.last = t;
        Ok(())
    }

    /// The sample rate once every row is in: from the time column (named `time`, if the file
    /// `has_time`), checked against `given` (the user's, or the signal's) within 1e-6, or
    /// `given` alone without a time column.
    ///
    /// # Errors
    /// No rows; one row or no time column without a given rate; a time column whose rate is
    /// not the given one.
    pub(crate) fn rate(&self, file: &str, time: &str, has_time: bool, given: Option<f64>) -> Result<f64> {
        let rows = self.rows;
        if rows == 0 {
            return Err(Error::data(format!("{file}: no data rows after the header")));
        }
        if self.policy.given_rate {
            return given.ok_or_else(|| {
                Error::usage(format!("{file}: the given sample rate is to be the clock, but none is given"))
                    .with_field("fs")
            });
        }
        match (has_time, given) {
            (true, given) if rows >= 2 => {
                let fs_t = snap_rate((rows - 1) as f64 / (self.last - self.t0));
                // the end stamps may each be off by the tolerance: the span by twice that
                let slack = (1e-6f64).max(2.0 * self.policy.tolerance / (rows - 1) as f64);
                if let Some(fs) = given
                    && ((fs - fs_t) / fs).abs() > slack
                {
                    return Err(Error::data(format!(
                        "{file}: column '{time}' gives a sample rate of {fs_t} Hz but {fs} Hz is expected (the given sample rate, or the signal's)"
                    ))
                    .with_field("fs"));
                }
                Ok(given.unwrap_or(fs_t))
            }
            (_, Some(fs)) => Ok(fs),
            (true, None) => {
                Err(Error::data(format!("{file}: one sample cannot give a sample rate; give it"))
                    .with_field("fs"))
            }
            (false, None) => {
                Err(Error::data(format!("{file}: no '{time}' column; give the sample rate")).with_field("fs"))
            }
        }
    }
}
