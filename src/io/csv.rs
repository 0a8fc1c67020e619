//! Experiment CSV: a header row, one column per signal, an optional time column `t` in
//! seconds. Files ending in `.gz` are read and written gzip-compressed.
//!
//! The sample rate comes from `t` (which must be uniform within 1e-6 of a sample interval) or
//! from the caller (`--fs`); when both exist they must agree within 1e-6 relative. Every
//! problem is reported as one line naming the file, the line number (the header is line 1)
//! and the column. Samples are written in Rust's shortest round-trip form (`{}`), so reading a
//! written file returns the same bits.

use super::OutputSet;
use crate::error::{Error, Result};
use flate2::Compression;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Name of the optional time column.
pub const TIME: &str = "t";

/// The signals of one experiment, column by column.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Time of the first sample in seconds (0 without a `t` column).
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
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        self.names.iter().position(|n| n == name).map(|i| self.columns[i].as_slice()).ok_or_else(|| {
            Error::data(format!(
                "{}: no column '{name}' (columns: {})",
                self.path.display(),
                self.names.join(", ")
            ))
        })
    }
}

fn open(path: &Path) -> Result<Box<dyn Read>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "open", &e))?;
    let reader = std::io::BufReader::with_capacity(1 << 16, file);
    Ok(if path.extension().is_some_and(|e| e == "gz") {
        Box::new(MultiGzDecoder::new(reader))
    } else {
        Box::new(reader)
    })
}

/// Read an experiment CSV. `fs_hz` is the sample rate given by the user, required when the
/// file has no `t` column (or a single row).
pub fn read_experiment(path: &Path, fs_hz: Option<f64>) -> Result<Experiment> {
    let file = path.display().to_string();
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(open(path)?);
    let header: Vec<String> =
        rdr.headers().map_err(|e| csv_error(&file, e))?.iter().map(str::to_string).collect();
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
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    let mut record = csv::ByteRecord::new();
    loop {
        match rdr.read_byte_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(csv_error(&file, e)),
        }
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != header.len() {
            return Err(Error::data(format!(
                "{file}: line {line} has {} fields but the header has {} (truncated file?)",
                record.len(),
                header.len()
            )));
        }
        for (i, field) in record.iter().enumerate() {
            let text = std::str::from_utf8(field).unwrap_or("");
            let v: f64 = text.parse().map_err(|_| {
                Error::data(format!(
                    "{file}: line {line}, column '{}': '{}' is not a number",
                    header[i],
                    String::from_utf8_lossy(field)
                ))
            })?;
            if !v.is_finite() {
                return Err(Error::data(format!(
                    "{file}: line {line}, column '{}': {text} is not a finite number",
                    header[i]
                )));
            }
            cols[i].push(v);
        }
    }
    if cols[0].is_empty() {
        return Err(Error::data(format!("{file}: no data rows after the header")));
    }
    let time = header.iter().position(|h| h == TIME);
    let (fs, t0) = match time {
        Some(ti) => {
            let t = &cols[ti];
            if t.len() < 2 {
                let fs = fs_hz.ok_or_else(|| {
                    Error::data(format!("{file}: one sample cannot give a sample rate; pass --fs"))
                })?;
                (fs, t[0])
            } else {
                let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
                if dt.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return Err(Error::data(format!(
                        "{file}: column '{TIME}' does not increase (first {} s, last {} s)",
                        t[0],
                        t[t.len() - 1]
                    )));
                }
                if let Some(i) = (0..t.len()).find(|&i| (t[i] - (t[0] + i as f64 * dt)).abs() > 1e-6 * dt) {
                    return Err(Error::data(format!(
                        "{file}: line {}, column '{TIME}': sampling is not uniform (t = {} s, expected {} s for a uniform interval of {} s)",
                        i + 2,
                        t[i],
                        t[0] + i as f64 * dt,
                        dt
                    )));
                }
                // the rate implied by t, freed of the rounding in the printed times: snapped to
                // 10 significant digits when that is within 1e-9 relative (50.00000000000001 -> 50)
                let raw = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
                let snapped: f64 = format!("{raw:.9e}").parse().unwrap_or(raw);
                let fs_t = if ((snapped - raw) / raw).abs() < 1e-9 { snapped } else { raw };
                if let Some(fs) = fs_hz
                    && ((fs - fs_t) / fs).abs() > 1e-6
                {
                    return Err(Error::data(format!(
                        "{file}: column '{TIME}' gives a sample rate of {fs_t} Hz but --fs is {fs} Hz"
                    )));
                }
                (fs_hz.unwrap_or(fs_t), t[0])
            }
        }
        None => {
            let fs = fs_hz.ok_or_else(|| {
                Error::data(format!("{file}: no '{TIME}' column; give the sample rate with --fs"))
            })?;
            (fs, 0.0)
        }
    };
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::usage(format!("sample rate {fs} Hz must be positive")));
    }
    let mut names = Vec::with_capacity(header.len());
    let mut columns = Vec::with_capacity(header.len());
    for (i, (h, c)) in header.into_iter().zip(cols).enumerate() {
        if Some(i) != time {
            names.push(h);
            columns.push(c);
        }
    }
    if names.is_empty() {
        return Err(Error::data(format!("{file}: no signal columns besides '{TIME}'")));
    }
    Ok(Experiment { path: path.to_path_buf(), fs_hz: fs, t0, names, columns })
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
    fn errors_name_file_line_and_column() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let cases = [
            ("nan.csv", "t,u\n0,1\n0.1,NaN\n", "line 3, column 'u': NaN is not a finite number"),
            ("word.csv", "t,u\n0,1\n0.1,abc\n", "line 3, column 'u': 'abc' is not a number"),
            ("trunc.csv", "t,u,y\n0,1,2\n0.1,1\n", "line 3 has 2 fields but the header has 3"),
            ("jitter.csv", "t,u\n0,1\n0.1,1\n0.25,1\n0.3,1\n", "line 4, column 't': sampling is not uniform"),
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
        assert!(e.contains("but --fs is 50 Hz"), "{e}");
        let e = read_experiment(&p, None).unwrap();
        assert!((e.fs_hz - 1000.0).abs() < 1e-9);
        assert!(e.column("y").unwrap_err().to_string().contains("no column 'y' (columns: u)"));
        let p = write(dir, "nt.csv", "u\n1\n2\n");
        assert_eq!(read_experiment(&p, Some(10.0)).unwrap().fs_hz, 10.0);
    }
}
