//! Measured FRFs from universal files (UFF/UNV), dataset 58 — what modal analysers and
//! `pyuff` write — read into `frfkit/frf@1`'s body.
//!
//! The format (SDRC/Siemens "Universal File Datasets Summary", dataset 58 "Function at Nodal
//! DOF"): datasets between lines holding `-1` (right-aligned in 6 columns), the second line
//! giving the dataset number (`58`, or `58b` for binary data). Dataset 58 has 11 header
//! records:
//!
//! - records 1–5: ID lines (free text);
//! - record 6 (`I5,I10,I5,I10,1X,A10,I10,I4,1X,A10,I10,I4`): function type (4 = frequency
//!   response function), function id, version, load case, response entity name, node and
//!   direction, reference entity name, node and direction;
//! - record 7 (`3I10,3E13.5`): ordinate data type (2/4 real single/double, 5/6 complex
//!   single/double), number of points, abscissa spacing (1 even, 0 uneven), abscissa minimum,
//!   increment, z value;
//! - records 8–11: data characteristics of the abscissa (specific type 17 = time, 18 =
//!   frequency), ordinate numerator, denominator and z axis, with unit labels;
//! - record 12: the data, in ASCII — complex single `6E13.5` (re, im pairs), complex double
//!   even `4E20.12`, complex double uneven `E13.5,2E20.12` (frequency, re, im) per line — or,
//!   in a `58b` dataset, binary (byte order and IEEE format in the number line, then exactly
//!   the values' bytes after the 11 header lines).
//!
//! Fields are read at their fixed columns (so a value with a three-digit exponent that fills
//! its field still reads); a line that does not fit the columns is read as numbers separated
//! by blanks, as some writers emit. Fortran `D` exponents are read. Values convert exactly
//! (correctly rounded, as Python's `float()`), so a file reads to the doubles `pyuff` reads
//! from it; even spacing gives the frequencies `min + k·inc`, as `pyuff` computes them.
//! `pyuff` writes a `58b` byte count of one value per point for complex data: the count is
//! taken from records 6–7, and the `-1` line after the data checks it.
//!
//! Each dataset is one element of the FRF: its response DOF the output, its reference DOF
//! the input, named `NODE±DIR` (`101+Z`; directions X, Y, Z, RX, RY, RZ; `101` for a scalar
//! DOF), after the entity name and a `:` where that is not `NONE`. Every dataset must share
//! the frequencies of the first, and every pair of output and input must be given once.
//! Other datasets (units, header, geometry) are skipped.

use super::frf_file::FrfFile;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// Most datasets read (a loop limit against hostile files).
const MAX_DATASETS: usize = 1 << 20;

/// A cursor over the file's lines.
struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    /// The next line without its `\n` (and `\r`), or `None` at the end.
    fn next(&mut self) -> Option<&'a [u8]> {
        if self.pos >= self.bytes.len() {
            return None;
        }
        let rest = &self.bytes[self.pos..];
        let end = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
        self.pos += (end + 1).min(rest.len());
        self.line += 1;
        let l = &rest[..end];
        Some(l.strip_suffix(b"\r").unwrap_or(l))
    }
}

fn is_delimiter(line: &[u8]) -> bool {
    line.trim_ascii() == b"-1"
}

/// The text at columns `start..start + width` of `line` (0-based), trimmed.
fn field(line: &[u8], start: usize, width: usize) -> &str {
    let end = (start + width).min(line.len());
    let b = if start < end { &line[start..end] } else { &[][..] };
    std::str::from_utf8(b).unwrap_or("").trim()
}

/// A number as Fortran writes it (`D` exponents too), correctly rounded.
fn number(text: &str) -> Option<f64> {
    let t = text.trim();
    if t.is_empty() {
        return None;
    }
    let v: f64 =
        if t.contains(['D', 'd']) { t.replace(['D', 'd'], "e").parse().ok()? } else { t.parse().ok()? };
    v.is_finite().then_some(v)
}

fn integer(text: &str) -> Option<i64> {
    text.trim().parse().ok()
}

/// One dataset 58.
struct Function {
    /// The line of its `58` line (for messages).
    line: usize,
    output: String,
    input: String,
    freq: Vec<f64>,
    re: Vec<f64>,
    im: Vec<f64>,
}

/// The name of a DOF: entity name (unless `NONE`), node, direction.
fn dof_name(entity: &str, node: i64, dir: i64) -> Option<String> {
    let d = match dir.abs() {
        0 => "",
        1 => "X",
        2 => "Y",
        3 => "Z",
        4 => "RX",
        5 => "RY",
        6 => "RZ",
        _ => return None,
    };
    let sign = if dir == 0 {
        ""
    } else if dir > 0 {
        "+"
    } else {
        "-"
    };
    let prefix = if entity.is_empty() || entity.eq_ignore_ascii_case("NONE") {
        String::new()
    } else {
        format!("{entity}:")
    };
    Some(format!("{prefix}{node}{sign}{d}"))
}

/// Read every dataset 58 of a universal file as one FRF (module doc); `file` names it in
/// errors.
///
/// # Errors
/// A file without dataset 58, a dataset that is not a complex FRF over frequency, a header
/// record or value that does not parse, too many or too few values, a binary block that
/// does not end where its header says, datasets on different frequencies, a pair of DOFs
/// given twice or missing; each names the file and line.
pub fn read_uff(file: &str, bytes: &[u8]) -> Result<FrfFile> {
    let mut lines = Lines { bytes, pos: 0, line: 0 };
    let mut functions: Vec<Function> = Vec::new();
    let mut datasets = 0usize;
    // the start of a dataset, or the end of the file
    while let Some(l) = lines.next() {
        if l.trim_ascii().is_empty() {
            continue;
        }
        if !is_delimiter(l) {
            return Err(Error::data(format!(
                "{file}: line {}: expected '-1', the start of a dataset (is it a universal file?)",
                lines.line
            )));
        }
        datasets += 1;
        if datasets > MAX_DATASETS {
            return Err(Error::data(format!("{file}: more than {MAX_DATASETS} datasets")));
        }
        let Some(number_line) = lines.next() else {
            return Err(Error::data(format!(
                "{file}: line {}: a dataset without its number (truncated file?)",
                lines.line
            )));
        };
        let start = lines.line;
        let head = field(number_line, 0, 6);
        let binary = number_line.get(6).is_some_and(|b| b.eq_ignore_ascii_case(&b'b'));
        if head != "58" {
            if integer(head).is_none() {
                return Err(Error::data(format!(
                    "{file}: line {start}: '{}' is not a dataset number",
                    super::names::clip(&String::from_utf8_lossy(number_line))
                )));
            }
            // another dataset: skipped to its end
            loop {
                match lines.next() {
                    Some(l) if is_delimiter(l) => break,
                    Some(_) => {}
                    None => {
                        return Err(Error::data(format!(
                            "{file}: dataset {head} from line {start} has no closing '-1' (truncated file?)"
                        )));
                    }
                }
            }
            continue;
        }
        functions.push(dataset_58(file, &mut lines, number_line, binary, start)?);
    }
    assemble(file, functions)
}

/// Where a dataset 58 is: errors name the file, the line and the dataset's first line.
#[derive(Clone, Copy)]
struct Place<'a> {
    file: &'a str,
    start: usize,
}

impl Place<'_> {
    fn at(self, line: usize, why: String) -> Error {
        Error::data(format!("{}: line {line} (dataset 58 from line {}): {why}", self.file, self.start))
    }
}

/// What records 6–8 of a dataset 58 say about its data.
struct Header58 {
    output: String,
    input: String,
    /// Single precision (ordinate type 5) or double (6).
    single: bool,
    /// Even abscissa spacing: (re, im) pairs; else (f, re, im) triples.
    even: bool,
    points: usize,
    min: Option<f64>,
    inc: Option<f64>,
    /// Numbers the data block holds.
    want: usize,
}

/// The 11 header records of a dataset 58, checked: an FRF (function type 4) over frequency in
/// Hz with complex ordinates.
fn header_58(place: Place, lines: &mut Lines) -> Result<Header58> {
    let mut header = Vec::with_capacity(11);
    for _ in 0..11 {
        match lines.next() {
            Some(l) if !is_delimiter(l) => header.push(l),
            _ => {
                return Err(place.at(
                    lines.line,
                    "the dataset ends inside its 11 header records (truncated file?)".into(),
                ));
            }
        }
    }
    let (r6, r7, r8) = (header[5], header[6], header[7]);
    let l6 = place.start + 6;
    let ints = |line: &[u8], cols: &[(usize, usize)], n: usize, what: &str| -> Result<Vec<i64>> {
        cols.iter()
            .map(|&(s, w)| integer(field(line, s, w)))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| place.at(n, format!("record {what} does not hold its integers at their columns")))
    };
    let func_type = ints(r6, &[(0, 5)], l6, "6")?[0];
    if func_type != 4 {
        let kind = match func_type {
            0 => "general",
            1 => "time response",
            2 => "auto spectrum",
            3 => "cross spectrum",
            5 => "transmissibility",
            6 => "coherence",
            9 => "power spectral density",
            _ => "not an FRF",
        };
        return Err(place.at(
            l6,
            format!("function type {func_type} ({kind}); frfkit reads frequency response functions (type 4)"),
        ));
    }
    let nodes = ints(r6, &[(41, 10), (51, 4), (66, 10), (76, 4)], l6, "6")?;
    let (rsp_name, ref_name) = (field(r6, 30, 11), field(r6, 55, 11));
    let output = dof_name(rsp_name, nodes[0], nodes[1]);
    let input = dof_name(ref_name, nodes[2], nodes[3]);
    let (Some(output), Some(input)) = (output, input) else {
        return Err(place.at(l6, format!("directions {} and {} (expected −6 … 6)", nodes[1], nodes[3])));
    };
    let r7v = ints(r7, &[(0, 10), (10, 10), (20, 10)], l6 + 1, "7")?;
    let (ord_type, points, even) = (r7v[0], r7v[1], r7v[2]);
    let (min, inc) = (number(field(r7, 30, 13)), number(field(r7, 43, 13)));
    let single = match ord_type {
        5 => true,
        6 => false,
        2 | 4 => {
            return Err(place.at(
                l6 + 1,
                format!("ordinate data type {ord_type} is real; an FRF is complex (type 5 or 6)"),
            ));
        }
        _ => {
            return Err(place.at(l6 + 1, format!("ordinate data type {ord_type} (expected 5 or 6, complex)")));
        }
    };
    let even = match even {
        1 => true,
        0 => false,
        _ => return Err(place.at(l6 + 1, format!("abscissa spacing {even} (expected 0 or 1)"))),
    };
    if points < 1 {
        return Err(place.at(l6 + 1, format!("{points} points")));
    }
    let points = points as usize;
    let abscissa = integer(field(r8, 0, 10));
    if matches!(abscissa, Some(17 | 19 | 20)) {
        let what = match abscissa {
            Some(17) => "time",
            Some(19) => "rpm",
            _ => "order",
        };
        return Err(place.at(
            l6 + 2,
            format!(
                "the abscissa is {what} (specific data type {}); an FRF is over frequency (18)",
                abscissa.unwrap_or(0)
            ),
        ));
    }
    let units = field(r8, 47, 21).to_ascii_lowercase();
    if units.contains("rad") {
        return Err(place.at(l6 + 2, format!("the abscissa is in '{units}'; frfkit reads frequencies in Hz")));
    }
    let per = if even { 2 } else { 3 };
    let want = points.checked_mul(per).ok_or_else(|| place.at(l6 + 1, format!("{points} points")))?;
    Ok(Header58 { output, input, single, even, points, min, inc, want })
}

/// The data block of a binary dataset 58b: exactly `want` IEEE numbers in the byte order of
/// the number line, then the closing delimiter.
fn binary_values_58(place: Place, lines: &mut Lines, number_line: &[u8], h: &Header58) -> Result<Vec<f64>> {
    let (start, want, points) = (place.start, h.want, h.points);
    let nums: Vec<i64> = number_line[7..]
        .split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
        .map(|w| std::str::from_utf8(w).ok().and_then(integer))
        .collect::<Option<Vec<_>>>()
        .unwrap_or_default();
    let (order, format) = (nums.first().copied(), nums.get(1).copied());
    if format != Some(2) || !matches!(order, Some(1 | 2)) {
        return Err(place.at(
            start,
            format!("58b byte order {order:?} and format {format:?} (expected 1 or 2, and 2: IEEE 754)"),
        ));
    }
    let size = if h.single { 4 } else { 8 };
    let n = want.checked_mul(size).ok_or_else(|| place.at(start + 7, format!("{points} points")))?;
    let data = lines.pos.checked_add(n).and_then(|end| lines.bytes.get(lines.pos..end)).ok_or_else(|| {
        place.at(
            start + 12,
            format!(
                "{n} bytes of binary data expected, {} left (truncated file?)",
                lines.bytes.len() - lines.pos
            ),
        )
    })?;
    lines.pos += n;
    let mut values = Vec::with_capacity(want);
    for c in data.chunks_exact(size) {
        let v = match (size, order) {
            (4, Some(1)) => f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
            (4, _) => f64::from(f32::from_be_bytes([c[0], c[1], c[2], c[3]])),
            (_, Some(1)) => f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]),
            _ => f64::from_be_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]),
        };
        if !v.is_finite() {
            return Err(place.at(start + 12, format!("value {} of the binary data is {v}", values.len() + 1)));
        }
        values.push(v);
    }
    // the data end exactly where the closing delimiter `    -1` (I6, as pyuff writes it right
    // after the bytes) starts, or after one line break: a block a few bytes short would
    // otherwise eat into the delimiter's blanks and still pass
    if lines.bytes.get(lines.pos) == Some(&b'\n') {
        lines.pos += 1;
    } else if lines.bytes.get(lines.pos..lines.pos + 2) == Some(b"\r\n") {
        lines.pos += 2;
    }
    match lines.next() {
        Some(l) if l.trim_ascii_end() == b"    -1" => Ok(values),
        _ => Err(place.at(
            start + 12,
            format!(
                "the binary data of {points} points ({n} bytes) are not followed by '-1': the header's counts do not match the data"
            ),
        )),
    }
}

/// The data lines of an ASCII dataset 58 up to its closing delimiter: numbers at the format's
/// fixed columns, or separated by blanks; exactly `want` of them.
fn ascii_values_58(place: Place, lines: &mut Lines, h: &Header58) -> Result<Vec<f64>> {
    let (want, points) = (h.want, h.points);
    // fixed columns of each ordinate format
    let widths: &[usize] = match (h.single, h.even) {
        (true, _) => &[13; 6],
        (false, true) => &[20; 4],
        (false, false) => &[13, 20, 20],
    };
    let mut values: Vec<f64> = Vec::new();
    loop {
        let Some(l) = lines.next() else {
            return Err(place.at(
                lines.line,
                format!(
                    "the dataset has no closing '-1' after {} of {want} values (truncated file?)",
                    values.len()
                ),
            ));
        };
        if is_delimiter(l) {
            break;
        }
        let n = lines.line;
        let before = values.len();
        let mut s = 0;
        for &w in widths {
            if s >= l.len() {
                break;
            }
            match number(field(l, s, w)) {
                Some(v) => values.push(v),
                None => {
                    values.truncate(before);
                    break;
                }
            }
            s += w;
        }
        if values.len() == before || s < l.trim_ascii_end().len() {
            // not at the columns: numbers separated by blanks
            values.truncate(before);
            for w in l.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty()) {
                let text = String::from_utf8_lossy(w);
                let cut = lines.pos >= lines.bytes.len() && !lines.bytes.ends_with(b"\n");
                let v = number(&text).ok_or_else(|| {
                    let hint = if cut { " (the file ends inside this line: truncated?)" } else { "" };
                    place.at(n, format!("'{}' is not a finite number{hint}", super::names::clip(&text)))
                })?;
                values.push(v);
            }
        }
        if values.len() > want {
            return Err(
                place.at(n, format!("more values than the {points} points of record 7 hold ({want})"))
            );
        }
    }
    if values.len() != want {
        return Err(place.at(
            lines.line,
            format!(
                "{} values for the {points} points of record 7 ({want} expected; truncated?)",
                values.len()
            ),
        ));
    }
    Ok(values)
}

/// Dataset 58 after its number line (at line `start`).
fn dataset_58(
    file: &str,
    lines: &mut Lines,
    number_line: &[u8],
    binary: bool,
    start: usize,
) -> Result<Function> {
    let place = Place { file, start };
    let h = header_58(place, lines)?;
    let values = if binary {
        binary_values_58(place, lines, number_line, &h)?
    } else {
        ascii_values_58(place, lines, &h)?
    };
    let points = h.points;
    let (mut freq, mut re, mut im) =
        (Vec::with_capacity(points), Vec::with_capacity(points), Vec::with_capacity(points));
    if h.even {
        let (Some(min), Some(inc)) = (h.min, h.inc) else {
            return Err(place
                .at(start + 7, "record 7 lacks the abscissa minimum and increment of even spacing".into()));
        };
        for (k, v) in values.chunks_exact(2).enumerate() {
            freq.push(min + k as f64 * inc);
            re.push(v[0]);
            im.push(v[1]);
        }
    } else {
        for v in values.chunks_exact(3) {
            freq.push(v[0]);
            re.push(v[1]);
            im.push(v[2]);
        }
    }
    Ok(Function { line: start, output: h.output, input: h.input, freq, re, im })
}

/// The datasets as one FRF: outputs and inputs in order of first appearance.
fn assemble(file: &str, functions: Vec<Function>) -> Result<FrfFile> {
    let Some(first) = functions.first() else {
        return Err(Error::data(format!(
            "{file}: no dataset 58 (function at nodal DOF): not a universal file of FRFs"
        )));
    };
    let freq = first.freq.clone();
    let (mut outputs, mut inputs) = (Vec::<String>::new(), Vec::<String>::new());
    let mut at: HashMap<(usize, usize), usize> = HashMap::new();
    for (k, f) in functions.iter().enumerate() {
        if f.freq.len() != freq.len() || f.freq.iter().zip(&freq).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err(Error::data(format!(
                "{file}: line {}: dataset 58 ({} / {}) is on other frequencies than the first (line {}); frfkit reads FRFs on one grid",
                f.line, f.output, f.input, first.line
            )));
        }
        let index = |list: &mut Vec<String>, name: &str| {
            list.iter().position(|n| n == name).unwrap_or_else(|| {
                list.push(name.to_string());
                list.len() - 1
            })
        };
        let (o, i) = (index(&mut outputs, &f.output), index(&mut inputs, &f.input));
        if let Some(prev) = at.insert((o, i), k) {
            return Err(Error::data(format!(
                "{file}: line {}: {} / {} is given again (first at line {})",
                f.line, f.output, f.input, functions[prev].line
            )));
        }
    }
    let (ny, nu) = (outputs.len(), inputs.len());
    if at.len() != ny * nu {
        let (o, i) = (0..ny)
            .flat_map(|o| (0..nu).map(move |i| (o, i)))
            .find(|p| !at.contains_key(p))
            .unwrap_or((0, 0));
        return Err(Error::data(format!(
            "{file}: no dataset 58 for {} / {} ({} outputs × {} inputs need {} datasets, {} given)",
            outputs[o],
            inputs[i],
            ny,
            nu,
            ny * nu,
            at.len()
        )));
    }
    let cube = |part: fn(&Function) -> &Vec<f64>| -> Vec<Vec<Vec<f64>>> {
        (0..ny).map(|o| (0..nu).map(|i| part(&functions[at[&(o, i)]]).clone()).collect()).collect()
    };
    Ok(FrfFile::response(inputs, outputs, freq, cube(|f| &f.re), cube(|f| &f.im)))
}
