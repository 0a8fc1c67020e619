//! Experiment CSV: a header row, one column per signal, an optional time column `t` in
//! seconds. Files ending in `.gz` are read and written gzip-compressed.
//!
//! Reading streams row by row ([`CsvSource`], an [`ExperimentSource`]): memory does not grow
//! with the file, and only the columns a command needs are parsed. The sample rate comes from
//! `t` (uniform within 1e-6 of a sample interval: `|t_i − t_0 − i·dt| ≤ 1e-6·dt`) or from the
//! caller (`--fs`); when both exist they must agree within 1e-6 relative. Every problem is
//! reported as one line naming the file, the line number (the header is line 1) and the
//! column. Samples are written in Rust's shortest round-trip form (`{}`), so reading a
//! written file returns the same bits.

#[doc(hidden)]
pub mod chunks;
#[doc(hidden)]
pub mod number;

pub use number::parse_number;

use super::OutputSet;
use super::source::{Clock, ExperimentSource, Timing, check_rate, snap_rate};
use crate::error::{Error, Result};
use chunks::{Layout, stream_chunks};
use flate2::Compression;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use number::clean;
use sha2::{Digest, Sha256};
use std::io::{Read, Write};

/// The longest line (header or data) an experiment CSV may have: 1 MiB — some 40 000 columns.
/// A longer one (a file without line breaks, a binary file) is refused when it is met, not
/// read whole.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// How much of a file's end is read to find its last time stamp.
const TAIL_BYTES: u64 = 1 << 16;

/// The error for a line longer than [`MAX_LINE_BYTES`].
fn long_line(file: &str, line: u64) -> Error {
    Error::data(format!(
        "{file}: line {line} is longer than {} MiB without a line break (not a CSV file, or a corrupt one?)",
        MAX_LINE_BYTES >> 20
    ))
}
use std::path::{Path, PathBuf};

/// Name of the optional time column.
pub const TIME: &str = "t";

/// How a CSV file is written, beyond what its first line says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CsvDialect {
    /// Field separator (`,` by default; `;` and tab are common in locales with a decimal comma).
    pub separator: u8,
    /// Numbers use a decimal comma (`1,5`): needs a separator other than `,`.
    pub decimal_comma: bool,
    /// The file has no header line: these are its column names, in order (`t` among them
    /// is the time axis as usual).
    pub columns: Option<Vec<String>>,
    /// The time column's name, when it is not `t` (`time`, `timestamps`, ...).
    pub time: Option<String>,
}

impl Default for CsvDialect {
    fn default() -> Self {
        CsvDialect { separator: b',', decimal_comma: false, columns: None, time: None }
    }
}

impl CsvDialect {
    /// The time column's name: [`CsvDialect::time`], or `t`.
    pub fn time_name(&self) -> &str {
        self.time.as_deref().unwrap_or(TIME)
    }
}

/// A CSV experiment file opened for streaming.
///
/// The header goes through the `csv` crate (quoting rules); data rows, which are numbers,
/// through a dedicated reader: lines split with `memchr`, fields trimmed of blanks and
/// optional double quotes, numbers by [`parse_number`]. On the thesis-sized benchmark file it
/// is about twice as fast as `csv` records with trimming, with the same exact results.
pub struct CsvSource {
    path: PathBuf,
    file: String,
    input: Box<dyn Read + Send>,
    /// SHA-256 of the raw file bytes, updated as they are read.
    hasher: std::sync::Arc<std::sync::Mutex<Sha256>>,
    /// Bytes read past the header that belong to the data.
    pending: Vec<u8>,
    header: Vec<String>,
    /// Field index of `t`, if it is a time column.
    time: Option<usize>,
    /// Signal names and their field indices.
    names: Vec<String>,
    fields: Vec<usize>,
    dialect: CsvDialect,
    clock: super::source::ClockPolicy,
}

/// A reader that feeds every byte it passes on to a SHA-256 hasher (the provenance hash of
/// an input is computed while it is parsed, not in a second pass).
struct Hashing<R> {
    inner: R,
    hasher: std::sync::Arc<std::sync::Mutex<Sha256>>,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.lock().expect("hasher lock").update(&buf[..n]);
        Ok(n)
    }
}

fn open_input(
    path: &Path,
    hasher: Option<std::sync::Arc<std::sync::Mutex<Sha256>>>,
) -> Result<Box<dyn Read + Send>> {
    super::note_input(path);
    let raw = std::fs::File::open(path).map_err(|e| Error::io(path, "open", &e))?;
    let raw: Box<dyn Read + Send> = match hasher {
        Some(hasher) => Box::new(Hashing { inner: raw, hasher }),
        None => Box::new(raw),
    };
    Ok(if path.extension().is_some_and(|e| e == "gz") {
        Box::new(MultiGzDecoder::new(std::io::BufReader::with_capacity(1 << 16, raw)))
    } else {
        raw
    })
}

impl CsvSource {
    /// Rows implied by the first and last time stamps of a plain (uncompressed) file:
    /// `round((t_last − t_0)·fs) + 1`, read from the buffered first data line and the file's
    /// last [`TAIL_BYTES`] (when the last line lies whole in them). `None` when that is not possible (no time column, gzip, unparsable lines).
    #[doc(hidden)]
    pub fn rows_from_time(&self, fs: f64) -> Option<usize> {
        use std::io::{Seek, SeekFrom};
        self.time?;
        if self.path.extension().is_some_and(|e| e == "gz") || !(fs.is_finite() && fs > 0.0) {
            return None;
        }
        let t_of = |line: &[u8]| self.time_of(line);
        let first = self.pending.split(|&b| b == b'\n').find(|l| !l.trim_ascii().is_empty())?;
        memchr::memchr(b'\n', &self.pending)?; // the first data line must be complete in the buffer
        let t0 = t_of(first)?;
        let mut f = std::fs::File::open(&self.path).ok()?;
        let size = f.seek(SeekFrom::End(0)).ok()?;
        let back = size.min(TAIL_BYTES);
        f.seek(SeekFrom::End(-(back as i64))).ok()?;
        let mut tail = vec![0u8; back as usize];
        f.read_exact(&mut tail).ok()?;
        // the last non-blank line, whole: a line break must come before it within the tail
        // (else the tail starts inside it, and the rows are counted instead)
        let end = tail.iter().rposition(|b| !b.is_ascii_whitespace())?;
        let start = memchr::memrchr(b'\n', &tail[..end])? + 1;
        let last = &tail[start..=end];
        let t1 = t_of(last)?;
        let rows = (t1 - t0) * fs;
        // beyond 2^53 rows the stamps cannot be uniform anyway: counted instead
        ((0.0..9e15).contains(&rows) && (rows - rows.round()).abs() < 1e-3).then(|| rows.round() as usize + 1)
    }

    /// Open `path` and read its header. With `time_column`, a column named `t` is the time
    /// axis; otherwise every column is a signal.
    ///
    /// # Errors
    /// A file that cannot be opened or read, an empty file, a header with an empty or repeated
    /// column name, or only a time column.
    pub fn open(path: &Path, time_column: bool) -> Result<CsvSource> {
        Self::open_with(path, time_column, &CsvDialect::default())
    }

    /// [`CsvSource::open`] for a file written in `dialect`. Empty fields after the last column
    /// (a separator ending every line) are ignored, in the header as in the rows.
    ///
    /// # Errors
    /// As [`CsvSource::open`], and a decimal comma with `,` as the separator, or a separator
    /// that is a digit, a sign, a point, a quote or a line break.
    pub fn open_with(path: &Path, time_column: bool, dialect: &CsvDialect) -> Result<CsvSource> {
        let file = path.display().to_string();
        let sep = dialect.separator;
        if sep.is_ascii_digit() || b"+-.eE\"\r\n".contains(&sep) || !sep.is_ascii() {
            return Err(Error::usage(format!("'{}' cannot separate CSV fields", sep as char))
                .with_field("csv_separator"));
        }
        if dialect.decimal_comma && sep == b',' {
            return Err(Error::usage("a decimal comma needs another field separator (e.g. ';')")
                .with_field("decimal_comma"));
        }
        let hasher = std::sync::Arc::new(std::sync::Mutex::new(Sha256::new()));
        let mut input = open_input(path, Some(std::sync::Arc::clone(&hasher)))?;
        // read up to the end of the first line
        let mut pending = Vec::with_capacity(1 << 16);
        let mut chunk = vec![0u8; 1 << 16];
        let header_end = loop {
            let n = input.read(&mut chunk).map_err(|e| Error::data(format!("{file}: cannot read: {e}")))?;
            if n == 0 {
                break None;
            }
            let from = pending.len();
            pending.extend_from_slice(&chunk[..n]);
            if let Some(i) = memchr::memchr(b'\n', &pending[from..]) {
                break Some(from + i);
            }
            if pending.len() > MAX_LINE_BYTES {
                return Err(long_line(&file, 1));
            }
        };
        if header_end.unwrap_or(pending.len()) > MAX_LINE_BYTES {
            return Err(long_line(&file, 1));
        }
        let line_len = header_end.unwrap_or(pending.len());
        let header_line = pending[..line_len].to_vec();
        let mut header: Vec<String> = match &dialect.columns {
            Some(names) => {
                if pending.iter().all(u8::is_ascii_whitespace) {
                    return Err(Error::data(format!("{file}: empty file")));
                }
                names.iter().map(|n| n.trim().to_string()).collect()
            }
            None => {
                pending.drain(..header_end.map_or(line_len, |i| i + 1));
                let mut reader = csv::ReaderBuilder::new()
                    .has_headers(false)
                    .delimiter(sep)
                    .trim(csv::Trim::All)
                    .from_reader(&header_line[..]);
                let mut record = csv::StringRecord::new();
                let got = reader.read_record(&mut record).map_err(|e| csv_error(&file, e))?;
                if got { record.iter().map(str::to_string).collect() } else { Vec::new() }
            }
        };
        if header.is_empty() || header.iter().all(|h| h.is_empty()) {
            return Err(Error::data(format!("{file}: empty file, expected a header row")));
        }
        // a separator ending the line leaves empty names at the end: not columns
        while header.last().is_some_and(String::is_empty) {
            header.pop();
        }
        let line1 = if dialect.columns.is_some() { "the given column names" } else { "line 1" };
        let numbers = numeric_header(&header, dialect);
        let hint = |e: Error| {
            if numbers {
                Error::data(format!(
                    "{e}; the first line is numbers: a file without a header? give its column names"
                ))
                .with_field("csv_columns")
            } else {
                e
            }
        };
        let mut seen = std::collections::HashSet::with_capacity(header.len());
        for (i, h) in header.iter().enumerate() {
            if h.is_empty() {
                return Err(hint(Error::data(format!(
                    "{file}: {line1}: column {} has an empty name",
                    i + 1
                ))));
            }
            if !seen.insert(h.as_str()) {
                return Err(hint(Error::data(format!(
                    "{file}: {line1}: column '{}' appears twice",
                    super::names::clip(h)
                ))));
            }
        }
        let time = if time_column { header.iter().position(|h| h == dialect.time_name()) } else { None };
        let (names, fields): (Vec<String>, Vec<usize>) =
            header.iter().enumerate().filter(|(i, _)| Some(*i) != time).map(|(i, h)| (h.clone(), i)).unzip();
        if names.is_empty() {
            return Err(Error::data(format!("{file}: no signal columns besides '{}'", dialect.time_name())));
        }
        Ok(CsvSource {
            path: path.to_path_buf(),
            file,
            input,
            hasher,
            pending,
            header,
            time,
            names,
            fields,
            dialect: dialect.clone(),
            clock: super::source::ClockPolicy::default(),
        })
    }

    /// Whether the header looks like a data row (every name a number): a header-less file.
    fn header_is_numbers(&self) -> bool {
        numeric_header(&self.header, &self.dialect)
    }

    /// The time stamp in a data line (`None` without a time column or for an unparsable one).
    fn time_of(&self, line: &[u8]) -> Option<f64> {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let field = line.split(|&b| b == self.dialect.separator).nth(self.time?)?;
        number::parse_field(clean(field), self.dialect.decimal_comma).filter(|v| v.is_finite())
    }
}

/// Whether a header read from the file's first line is all numbers (a header-less file).
fn numeric_header(header: &[String], dialect: &CsvDialect) -> bool {
    dialect.columns.is_none()
        && header.iter().all(|h| number::parse_field(h.as_bytes(), dialect.decimal_comma).is_some())
}

impl ExperimentSource for CsvSource {
    fn set_clock(&mut self, policy: super::source::ClockPolicy) {
        self.clock = policy;
    }
    fn path(&self) -> &Path {
        &self.path
    }

    fn rows_without_reading(&mut self, _columns: &[usize], fs_hz: Option<f64>) -> Option<usize> {
        fs_hz.and_then(|fs| self.rows_from_time(fs))
    }

    fn restart(&mut self) -> Result<()> {
        let mut again = CsvSource::open_with(&self.path, self.time.is_some(), &self.dialect)?;
        if again.header != self.header {
            return Err(Error::data(format!("{}: the header changed while the file was read", self.file)));
        }
        again.clock = self.clock;
        *self = again;
        Ok(())
    }

    fn count_rows(&mut self, columns: &[usize], fs_hz: Option<f64>) -> Result<usize> {
        if let Some(rows) = self.rows_without_reading(columns, fs_hz) {
            return Ok(rows);
        }
        // non-empty lines after the header, on a second handle
        let mut input = open_input(&self.path, None)?;
        let mut buf = vec![0u8; 1 << 20];
        let (mut lines, mut offset, mut line_start) = (0usize, 0usize, 0usize);
        let mut blank_so_far = true; // the current line holds only blanks and '\r' so far
        loop {
            let n =
                input.read(&mut buf).map_err(|e| Error::data(format!("{}: cannot read: {e}", self.file)))?;
            if n == 0 {
                break;
            }
            let chunk = &buf[..n];
            let mut from = 0;
            for i in memchr::memchr_iter(b'\n', chunk) {
                let blank =
                    blank_so_far && chunk[from..i].iter().all(|&b| b == b'\r' || b == b' ' || b == b'\t');
                if !blank {
                    lines += 1;
                }
                from = i + 1;
                blank_so_far = true;
                line_start = offset + from;
            }
            blank_so_far =
                blank_so_far && chunk[from..].iter().all(|&b| b == b'\r' || b == b' ' || b == b'\t');
            offset += n;
        }
        if offset > line_start && !blank_so_far {
            lines += 1; // final line without a newline
        }
        Ok(if self.dialect.columns.is_some() { lines } else { lines.saturating_sub(1) })
    }

    fn names(&self) -> &[String] {
        &self.names
    }

    fn sample_rate_hint(&mut self) -> Option<f64> {
        let t_of = |line: &[u8]| self.time_of(line);
        // the two first complete data lines in the buffered start of the file
        let end = self.pending.iter().rposition(|&b| b == b'\n')?;
        let mut lines = self.pending[..end].split(|&b| b == b'\n').filter(|l| !l.trim_ascii().is_empty());
        let (t0, t1) = (t_of(lines.next()?)?, t_of(lines.next()?)?);
        let fs = snap_rate(1.0 / (t1 - t0));
        (fs.is_finite() && fs > 0.0).then_some(fs)
    }

    fn column_index(&self, name: &str) -> Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            let one = self.header.len() == 1 && self.header[0].contains([';', '\t']);
            if one {
                super::source::no_column(
                    &self.path,
                    name,
                    &self.names,
                    "; fields separated by ';' or a tab? say so",
                )
                .with_field("csv_separator")
            } else if self.header_is_numbers() {
                super::source::no_column(
                    &self.path,
                    name,
                    &self.names,
                    "; the first line is numbers: a file without a header? give its column names",
                )
                .with_field("csv_columns")
            } else {
                super::source::no_column(&self.path, name, &self.names, "")
            }
        })
    }

    fn sha256_hex(&mut self) -> Result<String> {
        // finish reading whatever the stream left (nothing after a full stream)
        let mut rest = Vec::new();
        self.input
            .read_to_end(&mut rest)
            .map_err(|e| Error::data(format!("{}: cannot read: {e}", self.file)))?;
        let digest = self.hasher.lock().expect("hasher lock").clone().finalize();
        Ok(super::hex(&digest))
    }

    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing> {
        check_rate(fs_hz)?;
        let layout = Layout {
            file: self.file.clone(),
            nfields: self.header.len(),
            separator: self.dialect.separator,
            decimal_comma: self.dialect.decimal_comma,
            time: self.time,
            time_name: self.dialect.time_name().to_string(),
            wanted: columns.iter().map(|&c| (self.fields[c], self.names[c].clone())).collect(),
        };
        let ncols = columns.len();
        let mut clock = Clock::new(self.clock);
        let pending = std::mem::take(&mut self.pending);
        let file = layout.file.as_str();
        stream_chunks(self.input.as_mut(), pending, &layout, &mut |p| {
            for r in 0..p.lines.len() {
                if layout.time.is_some() {
                    clock.tick(p.times[r]).map_err(|fault| {
                        fault.at(|why| {
                            Error::data(format!(
                                "{file}: line {}, column '{}': {why}",
                                p.lines[r], layout.time_name
                            ))
                        })
                    })?;
                }
                clock.rows += 1;
                sink(&p.values[r * ncols..(r + 1) * ncols])?;
            }
            Ok(())
        })?;
        let fs = clock.rate(file, self.dialect.time_name(), self.time.is_some(), fs_hz)?;
        Ok(Timing { rows: clock.rows, fs_hz: fs, t0: clock.t0 })
    }
}

fn csv_error(file: &str, e: csv::Error) -> Error {
    let line = e.position().map(|p| format!("line {}: ", p.line())).unwrap_or_default();
    match e.kind() {
        csv::ErrorKind::Io(err) => Error::data(format!("{file}: {line}cannot read: {err}")),
        csv::ErrorKind::Utf8 { .. } => Error::data(format!("{file}: {line}not valid UTF-8 text")),
        _ => Error::data(format!("{file}: {line}{e}")),
    }
}

/// Compression level of `.csv.gz` outputs unless the run says otherwise (zlib's default: within
/// a few per cent of level 9's size at a fraction of its time).
pub const DEFAULT_GZIP_LEVEL: u32 = 6;

/// Stage an experiment CSV with a `t` column (`t0 + n/fs`) followed by `columns`; a `.gz`
/// path is gzip-compressed at `gzip_level` (0–9, see [`DEFAULT_GZIP_LEVEL`]), the rows reaching
/// the encoder in 64 KiB blocks.
///
/// # Errors
/// A non-finite sample, or a file that cannot be staged.
///
/// # Panics
/// If the columns differ in length or do not match the names.
pub fn write_experiment(
    set: &mut OutputSet,
    path: &Path,
    fs_hz: f64,
    t0: f64,
    names: &[String],
    columns: &[&[f64]],
    gzip_level: u32,
) -> Result<()> {
    assert_eq!(names.len(), columns.len());
    if gzip_level > 9 {
        return Err(Error::usage(format!("gzip level {gzip_level}: give 0 (store) to 9 (smallest)"))
            .with_field("gzip_level"));
    }
    let len = columns.first().map_or(0, |c| c.len());
    assert!(columns.iter().all(|c| c.len() == len), "columns of equal length");
    if let Some(bad) = names.iter().find(|n| n.contains(',') || n.contains('"') || n.as_str() == TIME) {
        return Err(Error::usage(format!(
            "column name '{bad}' is not allowed (no commas or quotes, and 't' is the time column)"
        )));
    }
    if let Some(v) = columns.iter().flat_map(|c| c.iter()).find(|v| !v.is_finite()) {
        return Err(Error::numerical(format!("refusing to write the non-finite sample {v}")));
    }
    let gz = path.extension().is_some_and(|e| e == "gz");
    set.write(path, |w| {
        if gz {
            // the encoder deflates per call: feed it blocks, not one call per number
            let mut buf =
                std::io::BufWriter::with_capacity(1 << 16, GzEncoder::new(w, Compression::new(gzip_level)));
            write_rows(&mut buf, fs_hz, t0, names, columns, len)?;
            buf.into_inner().map_err(|e| e.into_error())?.finish()?;
            Ok(())
        } else {
            write_rows(w, fs_hz, t0, names, columns, len)
        }
    })
}

fn write_rows(
    w: &mut dyn Write,
    fs_hz: f64,
    t0: f64,
    names: &[String],
    columns: &[&[f64]],
    len: usize,
) -> std::io::Result<()> {
    let mut line = String::from(TIME);
    for n in names {
        line.push(',');
        line.push_str(n);
    }
    line.push('\n');
    w.write_all(line.as_bytes())?;
    let mut digits = ryu::Buffer::new();
    for i in 0..len {
        line.clear();
        // i/fs in one division keeps decimal-looking times short (e.g. 12.345)
        let t = if t0 == 0.0 { i as f64 / fs_hz } else { t0 + i as f64 / fs_hz };
        push_f64(&mut line, &mut digits, t);
        for c in columns {
            line.push(',');
            push_f64(&mut line, &mut digits, c[i]);
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Append `x` (finite) exactly as `format!("{x}")` writes it — the shortest decimal that reads
/// back as `x`, without an exponent — through Ryū (Adams 2018, the `ryu` crate; several times
/// faster than `core::fmt`) where the two provably agree: Ryū's `1.0` is `{}`'s `1`, and where
/// Ryū uses an exponent `{}` itself is used. The two differ only on an exact tie between two
/// shortest candidates (Ryū rounds to even, `{}` upwards: −1703434273168019.25 → …19.2 vs
/// …19.3), i.e. when the exact binary value of `x` has one significant decimal digit more than
/// the shortest form; then `{}` writes it too ([`exact_digits`]).
pub fn push_f64(out: &mut String, digits: &mut ryu::Buffer, x: f64) {
    let s = digits.format_finite(x);
    let shortest =
        s.bytes().skip_while(|b| matches!(b, b'-' | b'0' | b'.')).filter(u8::is_ascii_digit).count();
    if s.contains('e') || exact_digits(x) == Some(shortest + 1) {
        use std::fmt::Write as _;
        let _ = write!(out, "{x}");
    } else {
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
    }
}

/// Significant decimal digits of the exact value of `x` (`None`: more than 38). `x = m·2^e`
/// with `m` odd: for `e < 0` the exact decimal is `m·5^(−e)·10^e`, whose digits are those of the
/// odd integer `m·5^(−e)`; for `e ≥ 0` those of `m·2^e` without its trailing zeros.
pub fn exact_digits(x: f64) -> Option<usize> {
    const LOG2_5: f64 = 2.321_928_094_887_362;
    let bits = x.abs().to_bits();
    let (biased, frac) = ((bits >> 52) as i32, bits & ((1u64 << 52) - 1));
    let (mut m, mut e) = if biased == 0 { (frac, -1074) } else { (frac | 1u64 << 52, biased - 1075) };
    if m == 0 {
        return Some(1);
    }
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i32;
    let mut v = u128::from(m);
    if e >= 0 {
        if e > 127 - 53 {
            return None;
        }
        v <<= e;
        while v % 10 == 0 {
            v /= 10;
        }
    } else {
        // m·5^k needs about bits(m) + 2.32·k bits: beyond u128 it has more than 38 digits
        if f64::from(64 - m.leading_zeros()) + f64::from(-e) * LOG2_5 > 129.0 {
            return None;
        }
        for _ in 0..-e {
            v = v.checked_mul(5)?;
        }
    }
    Some(v.ilog10() as usize + 1)
}
