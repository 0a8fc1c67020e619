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

use super::OutputSet;
use super::experiment::{ExperimentSource, Timing};
use crate::error::{Error, Result};
use flate2::Compression;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Name of the optional time column.
pub const TIME: &str = "t";

/// A CSV experiment file opened for streaming.
pub struct CsvSource {
    path: PathBuf,
    file: String,
    reader: csv::Reader<Box<dyn Read>>,
    header: Vec<String>,
    /// Field index of `t`, if it is a time column.
    time: Option<usize>,
    /// Signal names and their field indices.
    names: Vec<String>,
    fields: Vec<usize>,
}

impl CsvSource {
    /// Open `path` and read its header. With `time_column`, a column named `t` is the time
    /// axis; otherwise every column is a signal.
    pub fn open(path: &Path, time_column: bool) -> Result<CsvSource> {
        let file = path.display().to_string();
        let raw = std::fs::File::open(path).map_err(|e| Error::io(path, "open", &e))?;
        let buffered = std::io::BufReader::with_capacity(1 << 16, raw);
        let input: Box<dyn Read> = if path.extension().is_some_and(|e| e == "gz") {
            Box::new(MultiGzDecoder::new(buffered))
        } else {
            Box::new(buffered)
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .buffer_capacity(1 << 16)
            .from_reader(input);
        let header: Vec<String> =
            reader.headers().map_err(|e| csv_error(&file, e))?.iter().map(str::to_string).collect();
        if header.is_empty() || header.iter().all(|h| h.is_empty()) {
            return Err(Error::data(format!("{file}: empty file, expected a header row")));
        }
        for (i, h) in header.iter().enumerate() {
            if h.is_empty() {
                return Err(Error::data(format!("{file}: line 1: column {} has an empty name", i + 1)));
            }
            if header[..i].contains(h) {
                return Err(Error::data(format!("{file}: line 1: column '{h}' appears twice")));
            }
        }
        let time = if time_column { header.iter().position(|h| h == TIME) } else { None };
        let (names, fields): (Vec<String>, Vec<usize>) =
            header.iter().enumerate().filter(|(i, _)| Some(*i) != time).map(|(i, h)| (h.clone(), i)).unzip();
        if names.is_empty() {
            return Err(Error::data(format!("{file}: no signal columns besides '{TIME}'")));
        }
        Ok(CsvSource { path: path.to_path_buf(), file, reader, header, time, names, fields })
    }
}

fn number(file: &str, line: u64, column: &str, field: &[u8]) -> Result<f64> {
    let text = std::str::from_utf8(field).unwrap_or("");
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => {
            Err(Error::data(format!("{file}: line {line}, column '{column}': {text} is not a finite number")))
        }
        Err(_) => Err(Error::data(format!(
            "{file}: line {line}, column '{column}': '{}' is not a number",
            String::from_utf8_lossy(field)
        ))),
    }
}

/// Snap a rate computed from printed times to 10 significant digits when that is within 1e-9
/// relative (so `t` printed in decimal gives `fs = 50`, not `50.00000000000001`).
fn snap_rate(raw: f64) -> f64 {
    let snapped: f64 = format!("{raw:.9e}").parse().unwrap_or(raw);
    if ((snapped - raw) / raw).abs() < 1e-9 { snapped } else { raw }
}

impl ExperimentSource for CsvSource {
    fn path(&self) -> &Path {
        &self.path
    }

    fn count_rows(&mut self) -> Result<usize> {
        // non-empty lines after the header, counted on a second handle (the csv reader skips
        // empty lines too)
        let raw = std::fs::File::open(&self.path).map_err(|e| Error::io(&self.path, "open", &e))?;
        let mut input: Box<dyn Read> = if self.path.extension().is_some_and(|e| e == "gz") {
            Box::new(MultiGzDecoder::new(std::io::BufReader::with_capacity(1 << 16, raw)))
        } else {
            Box::new(raw)
        };
        let mut buf = vec![0u8; 1 << 20];
        let (mut lines, mut last, mut prev_nl) = (0usize, b'\n', true);
        loop {
            let n =
                input.read(&mut buf).map_err(|e| Error::data(format!("{}: cannot read: {e}", self.file)))?;
            if n == 0 {
                break;
            }
            for &b in &buf[..n] {
                if b == b'\n' {
                    if !prev_nl {
                        lines += 1;
                    }
                    prev_nl = true;
                } else if b != b'\r' {
                    prev_nl = false;
                }
                last = b;
            }
        }
        if !prev_nl && last != b'\n' {
            lines += 1; // final line without a newline
        }
        Ok(lines.saturating_sub(1))
    }

    fn names(&self) -> &[String] {
        &self.names
    }

    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing> {
        let file = self.file.as_str();
        if let Some(fs) = fs_hz
            && !(fs.is_finite() && fs > 0.0)
        {
            return Err(Error::usage(format!("sample rate {fs} Hz must be positive")));
        }
        let wanted: Vec<(usize, &str)> =
            columns.iter().map(|&c| (self.fields[c], self.names[c].as_str())).collect();
        let mut row = vec![0.0; columns.len()];
        let mut record = csv::ByteRecord::new();
        let (mut rows, mut t0, mut t_last, mut dt) = (0usize, 0.0f64, 0.0f64, 0.0f64);
        loop {
            match self.reader.read_byte_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_error(file, e)),
            }
            let line = record.position().map_or(0, |p| p.line());
            if record.len() != self.header.len() {
                return Err(Error::data(format!(
                    "{file}: line {line} has {} fields but the header has {} (truncated file?)",
                    record.len(),
                    self.header.len()
                )));
            }
            if let Some(ti) = self.time {
                let t = number(file, line, TIME, &record[ti])?;
                match rows {
                    0 => t0 = t,
                    1 => {
                        dt = t - t0;
                        if dt.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                            return Err(Error::data(format!(
                                "{file}: line {line}, column '{TIME}': time does not increase ({t0} s, then {t} s)"
                            )));
                        }
                    }
                    i => {
                        let expect = t0 + i as f64 * dt;
                        if (t - expect).abs() > 1e-6 * dt {
                            return Err(Error::data(format!(
                                "{file}: line {line}, column '{TIME}': sampling is not uniform (t = {t} s, expected {expect} s for a uniform interval of {dt} s)"
                            )));
                        }
                        if i.is_power_of_two() {
                            // refine the interval from the longest span seen so far
                            dt = (t - t0) / i as f64;
                        }
                    }
                }
                t_last = t;
            }
            for (slot, &(field, name)) in row.iter_mut().zip(&wanted) {
                *slot = number(file, line, name, &record[field])?;
            }
            sink(&row)?;
            rows += 1;
        }
        if rows == 0 {
            return Err(Error::data(format!("{file}: no data rows after the header")));
        }
        let fs = match (self.time, fs_hz) {
            (Some(_), given) if rows >= 2 => {
                let fs_t = snap_rate((rows - 1) as f64 / (t_last - t0));
                if let Some(fs) = given
                    && ((fs - fs_t) / fs).abs() > 1e-6
                {
                    return Err(Error::data(format!(
                        "{file}: column '{TIME}' gives a sample rate of {fs_t} Hz but {fs} Hz is expected (--fs or the signal file)"
                    )));
                }
                given.unwrap_or(fs_t)
            }
            (Some(_), Some(fs)) => fs,
            (Some(_), None) => {
                return Err(Error::data(format!("{file}: one sample cannot give a sample rate; pass --fs")));
            }
            (None, Some(fs)) => fs,
            (None, None) => {
                return Err(Error::data(format!(
                    "{file}: no '{TIME}' column; give the sample rate with --fs"
                )));
            }
        };
        Ok(Timing { rows, fs_hz: fs, t0 })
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

/// Stage an experiment CSV with a `t` column (`t0 + n/fs`) followed by `columns`.
pub fn write_experiment(
    set: &mut OutputSet,
    path: &Path,
    fs_hz: f64,
    t0: f64,
    names: &[String],
    columns: &[&[f64]],
) -> Result<()> {
    assert_eq!(names.len(), columns.len());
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
            let mut enc = GzEncoder::new(w, Compression::new(9));
            write_rows(&mut enc, fs_hz, t0, names, columns, len)?;
            enc.finish()?;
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
    write!(w, "{TIME}")?;
    for n in names {
        write!(w, ",{n}")?;
    }
    writeln!(w)?;
    for i in 0..len {
        // i/fs in one division keeps decimal-looking times short (e.g. 12.345)
        let t = if t0 == 0.0 { i as f64 / fs_hz } else { t0 + i as f64 / fs_hz };
        write!(w, "{t}")?;
        for c in columns {
            write!(w, ",{}", c[i])?;
        }
        writeln!(w)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::experiment::{read_experiment, read_table};
    use std::fs;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn round_trips_exact_bits_plain_and_gzip() {
        let dir = tempfile::tempdir().unwrap();
        let a: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.731).sin() * 1e-3 + 1.0 / 3.0).collect();
        let b: Vec<f64> = (0..1000).map(|i| (i as f64).exp2().recip() - 7e-300).collect();
        for name in ["x.csv", "x.csv.gz"] {
            let p = dir.path().join(name);
            let mut set = OutputSet::new();
            write_experiment(&mut set, &p, 1000.0, 0.0, &["a".into(), "b".into()], &[&a, &b]).unwrap();
            set.commit().unwrap();
            let e = read_experiment(&p, None).unwrap();
            assert_eq!(e.fs_hz, 1000.0);
            assert_eq!(e.column("a").unwrap(), a.as_slice());
            assert_eq!(e.column("b").unwrap(), b.as_slice());
        }
    }

    #[test]
    fn long_records_with_a_late_start_pass_the_uniformity_check() {
        // 2e5 samples at 1 kHz starting at t = 12345.678 s: the interval is refined as the
        // record streams, so rounding in the first difference does not accumulate.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("late.csv");
        let x = vec![0.5; 200_000];
        let mut set = OutputSet::new();
        write_experiment(&mut set, &p, 1000.0, 12345.678, &["x".into()], &[&x]).unwrap();
        set.commit().unwrap();
        let e = read_experiment(&p, None).unwrap();
        assert_eq!(e.fs_hz, 1000.0);
        assert_eq!(e.t0, 12345.678);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let cases = [
            ("nan.csv", "t,u\n0,1\n0.1,NaN\n", "line 3, column 'u': NaN is not a finite number"),
            ("word.csv", "t,u\n0,1\n0.1,abc\n", "line 3, column 'u': 'abc' is not a number"),
            ("trunc.csv", "t,u,y\n0,1,2\n0.1,1\n", "line 3 has 2 fields but the header has 3"),
            ("jitter.csv", "t,u\n0,1\n0.1,1\n0.25,1\n0.3,1\n", "line 4, column 't': sampling is not uniform"),
            ("back.csv", "t,u\n0,1\n0,1\n", "line 3, column 't': time does not increase"),
            ("empty.csv", "", "empty file"),
            ("header.csv", "t,u\n", "no data rows"),
            ("dup.csv", "t,u,u\n0,1,1\n", "column 'u' appears twice"),
            ("notime.csv", "u\n1\n2\n", "no 't' column; give the sample rate with --fs"),
        ];
        for (name, text, expect) in cases {
            let p = write(dir, name, text);
            let e = read_experiment(&p, None).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains(expect), "{name}: {e}");
        }
        let p = write(dir, "ok.csv", "t,u\n0,1\n0.001,2\n");
        let e = read_experiment(&p, Some(50.0)).unwrap_err().to_string();
        assert!(e.contains("but 50 Hz is expected"), "{e}");
        let e = read_experiment(&p, None).unwrap();
        assert_eq!(e.fs_hz, 1000.0);
        assert!(e.column("y").unwrap_err().to_string().contains("no column 'y' (columns: u)"));
        let p = write(dir, "nt.csv", "u\n1\n2\n");
        assert_eq!(read_experiment(&p, Some(10.0)).unwrap().fs_hz, 10.0);
        let p = write(dir, "count.csv", "t,u\r\n0,1\r\n\r\n0.1,2\r\n0.2,3");
        let mut src = CsvSource::open(&p, true).unwrap();
        assert_eq!(src.count_rows().unwrap(), 3);
        assert_eq!(
            read_experiment(&p, None).unwrap().len(),
            3,
            "empty lines are no rows for the reader either"
        );
        let p = write(dir, "table.csv", "t,gain\n0,1\n5,3\n20,2\n");
        assert_eq!(read_table(&p).unwrap().column("t").unwrap(), [0.0, 5.0, 20.0]);
    }
}
