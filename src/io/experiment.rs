//! The registry of experiment readers: [`open_experiment`] opens a file with the reader of its
//! format — CSV (plain or gzip, [`super::csv`]), MCAP ([`super::mcap`]), MDF4 ([`super::mdf`]),
//! MAT-files ([`super::mat`]) — behind the one interface [`ExperimentSource`]
//! ([`super::source`], below every reader). Formats plug in here without touching the
//! estimators, which consume rows through the trait only.

use super::csv::CsvSource;
use super::source::no_column;
pub use super::source::{ClockPolicy, DEFAULT_JITTER, ExperimentSource, Timing};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// How experiment files are read, beyond what the file says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// MCAP: time stamps from this message field instead of the log time (see [`super::mcap`]).
    pub mcap_time: Option<String>,
    /// MCAP: CRCs not checked (see [`super::mcap::McapOptions`]).
    pub mcap_skip_crc: bool,
    /// CSV: separator, decimal comma, column names of a header-less file.
    pub csv: super::csv::CsvDialect,
    /// MAT-files: the time vector's variable name (default `t`; see [`super::mat::MatSource`]).
    pub mat_time: Option<String>,
    /// How strictly time stamps must follow a uniform clock (every format).
    pub clock: ClockPolicy,
    /// The format, whatever the file name says (`None`: by the extension, see
    /// [`open_experiment_with`]).
    pub format: Option<ExperimentFormat>,
}

/// The formats an experiment file can be read in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExperimentFormat {
    /// Delimited text (plain or gzip-compressed).
    Csv,
    /// An MCAP log.
    Mcap,
    /// A MATLAB level-5 MAT-file.
    Mat,
    /// An ASAM MDF4 file.
    Mdf,
}

impl ExperimentFormat {
    /// The format of `path` by its extension: `.csv`, `.csv.gz`, `.txt`, `.dat` (text, unless
    /// the file starts as an MDF file does: MDF 3 recorders write `.dat`), `.mcap`, `.mat`,
    /// `.mf4`; `None` for another.
    pub fn of_path(path: &Path) -> Option<ExperimentFormat> {
        let name = path.to_string_lossy().to_ascii_lowercase();
        let ends = |e: &str| name.ends_with(e);
        if ends(".csv") || ends(".csv.gz") || ends(".txt") || ends(".txt.gz") {
            Some(ExperimentFormat::Csv)
        } else if ends(".dat") {
            let mut head = [0u8; 8];
            let mdf = std::fs::File::open(path)
                .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
                .is_ok_and(|()| &head[..3] == b"MDF");
            Some(if mdf { ExperimentFormat::Mdf } else { ExperimentFormat::Csv })
        } else if ends(".mcap") {
            Some(ExperimentFormat::Mcap)
        } else if ends(".mat") {
            Some(ExperimentFormat::Mat)
        } else if ends(".mf4") {
            Some(ExperimentFormat::Mdf)
        } else {
            None
        }
    }
}

/// Open an experiment file by its extension (see [`ExperimentFormat::of_path`]).
///
/// # Errors
/// An unknown extension, or a file that cannot be opened or whose header is invalid.
pub fn open_experiment(path: &Path) -> Result<Box<dyn ExperimentSource>> {
    open_experiment_with(path, &ReadOptions::default())
}

/// [`open_experiment`] with options.
///
/// # Errors
/// An unknown extension, or a file that cannot be opened or whose header is invalid.
pub fn open_experiment_with(path: &Path, options: &ReadOptions) -> Result<Box<dyn ExperimentSource>> {
    options.clock.check()?;
    let Some(format) = options.format.or_else(|| ExperimentFormat::of_path(path)) else {
        return Err(Error::usage(format!(
            "{}: unknown experiment format (expected .csv, .csv.gz, .txt, .dat, .mcap, .mat or .mf4, or name the format)",
            path.display()
        ))
        .with_field("format"));
    };
    let mut src: Box<dyn ExperimentSource> = match format {
        ExperimentFormat::Csv => Box::new(CsvSource::open_with(path, true, &options.csv)?),
        ExperimentFormat::Mcap => Box::new(super::mcap::McapSource::open_with_options(
            path,
            &super::mcap::McapOptions {
                time_field: options.mcap_time.clone(),
                skip_crc: options.mcap_skip_crc,
            },
        )?),
        ExperimentFormat::Mat => Box::new(super::mat::MatSource::open(path, options.mat_time.as_deref())?),
        ExperimentFormat::Mdf => Box::new(super::mdf::MdfSource::open(path)?),
    };
    src.set_clock(options.clock);
    Ok(src)
}

/// The sample rate from the time stamps of the experiment file `path`: over the whole record
/// (one pass that reads the time stamps and the signal `columns`, so that an MCAP log's
/// channels are timed), so that jitter within the tolerance of [`ReadOptions::clock`] does not
/// bias it as the first two stamps alone would.
///
/// # Errors
/// A file that cannot be opened or read, a column it lacks, time stamps that are not uniform,
/// or none (no time column, one row, or the given rate as the clock).
pub fn sample_rate_from_time(path: &Path, options: &ReadOptions, columns: &[String]) -> Result<f64> {
    let mut src = open_experiment_with(path, options)?;
    if options.clock.given_rate {
        return Err(Error::usage(format!(
            "{}: the given sample rate is to be the clock, but none is given",
            path.display()
        ))
        .with_field("fs"));
    }
    if !src.has_time_stamps() {
        return Err(Error::usage(format!(
            "{}: no time column to take the sample rate from; give it",
            path.display()
        ))
        .with_field("fs"));
    }
    let idx: Vec<usize> = columns.iter().map(|c| src.column_index(c)).collect::<Result<_>>()?;
    Ok(src.stream(&idx, None, &mut |_| Ok(()))?.fs_hz)
}

/// The signals of one experiment held in memory, column by column.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Time of the first sample in seconds (0 without a time column).
    pub t0: f64,
    /// Signal names (every column but `t`), in file order.
    pub names: Vec<String>,
    /// Samples, `columns[i]` belonging to `names[i]`.
    pub columns: Vec<Vec<f64>>,
}

impl Experiment {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.len())
    }
    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The samples of column `name`, or an error naming the file and the columns it has.
    ///
    /// # Errors
    /// A column the experiment does not have (the error lists those it has).
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| no_column(&self.path, name, &self.names, ""))
    }
}

/// Collect every column of a source into memory.
///
/// # Errors
/// Whatever the source's [`ExperimentSource::stream`] refuses.
pub fn collect(mut src: Box<dyn ExperimentSource>, fs_hz: Option<f64>) -> Result<Experiment> {
    let names = src.names().to_vec();
    let all: Vec<usize> = (0..names.len()).collect();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let timing = src.stream(&all, fs_hz, &mut |row| {
        for (c, v) in columns.iter_mut().zip(row) {
            c.push(*v);
        }
        Ok(())
    })?;
    Ok(Experiment { path: src.path().to_path_buf(), fs_hz: timing.fs_hz, t0: timing.t0, names, columns })
}

/// Read a whole experiment file into memory. `fs_hz` is the user's sample rate, required
/// without a time column.
///
/// # Errors
/// As [`open_experiment`] and [`ExperimentSource::stream`].
pub fn read_experiment(path: &Path, fs_hz: Option<f64>) -> Result<Experiment> {
    read_experiment_with(path, fs_hz, &ReadOptions::default())
}

/// [`read_experiment`] with options.
///
/// # Errors
/// As [`open_experiment_with`] and [`ExperimentSource::stream`].
pub fn read_experiment_with(path: &Path, fs_hz: Option<f64>, options: &ReadOptions) -> Result<Experiment> {
    collect(open_experiment_with(path, options)?, fs_hz)
}

/// Read a CSV table of numbers with no time semantics (every column is data, `t` included).
///
/// # Errors
/// A file that cannot be read or parsed as numbers.
pub fn read_table(path: &Path) -> Result<Experiment> {
    collect(Box::new(CsvSource::open(path, false)?), Some(1.0))
}
