//! Experiments from MATLAB MAT-files, level 5 (`save -v7`, compressed, and `save -v6`,
//! uncompressed; `scipy.io.savemat` writes both), streamed column by column.
//!
//! Which variables are signals: the numeric arrays (double, single, the integer classes,
//! logical; real, not sparse) with two dimensions. A vector (`N × 1` or `1 × N`) is one column
//! named as the variable; an `N × k` matrix (samples in rows, as `iddata` and `lsim` take
//! them) gives the columns `name.1` … `name.k`, numbered as MATLAB numbers them. The record
//! length `N` is that of the time vector (the variable `t`, or the one named by
//! [`MatSource::open`]'s `time`), or without one the longest signal. Every other variable —
//! scalars, text, cells, structs, complex or sparse arrays, arrays of another length — is left
//! out, and asking for one by name says why.
//!
//! The format (MathWorks, "MAT-File Format", level 5; see [`super`]): after the 128-byte
//! header, one data element per variable: an `miMATRIX` element, or an `miCOMPRESSED` element
//! holding one zlib stream of an `miMATRIX` element. A matrix's array flags, dimensions, name
//! and the tag of its real part come first, then the values, column-major, in the element
//! type they were stored as (MATLAB stores a double array as `miUINT8` when its values allow
//! it, so values are converted by their stored type, not their class).
//!
//! Streaming: opening reads every element's header (inflating only the first bytes of a
//! compressed one) and checks that each element lies within the file. [`ExperimentSource::
//! stream`] then reads each wanted column through a reader of its own, positioned at the
//! column's first value (a compressed variable is inflated from its start by each of its
//! columns' readers), in blocks of `BLOCK` values: memory does not grow with the record.
//! Each zlib stream is read to its end, so its Adler-32 checksum is checked. MAT-files carry
//! no other checksum.

use super::super::source::{Clock, ExperimentSource, Timing, check_rate, snap_rate};
use crate::error::{Error, Result};
use flate2::read::ZlibDecoder;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::{COMPLEX, MI_INT8, MI_INT32, MI_MATRIX, MI_UINT32};

pub const MI_COMPRESSED: u32 = 15;
const MX_SPARSE: u32 = 5;
/// Values read per column and block while streaming.
const BLOCK: usize = 8192;
/// Longest variable name read (MATLAB allows 63 characters).
const MAX_NAME: u32 = 4096;
/// Most dimensions read from a header.
const MAX_DIMS: u32 = 64;
/// Most variables a file may hold (a loop limit against hostile files).
const MAX_VARIABLES: usize = 1 << 20;

/// How one stored number reads: its size and conversion.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stored {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
    I64,
    U64,
}

impl Stored {
    /// The element types of numeric data (`miINT8` = 1 … `miUINT64` = 13).
    fn of(kind: u32) -> Option<Stored> {
        Some(match kind {
            1 => Stored::I8,
            2 => Stored::U8,
            3 => Stored::I16,
            4 => Stored::U16,
            5 => Stored::I32,
            6 => Stored::U32,
            7 => Stored::F32,
            9 => Stored::F64,
            12 => Stored::I64,
            13 => Stored::U64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Stored::I8 | Stored::U8 => 1,
            Stored::I16 | Stored::U16 => 2,
            Stored::I32 | Stored::U32 | Stored::F32 => 4,
            Stored::F64 | Stored::I64 | Stored::U64 => 8,
        }
    }
    /// The value of the little-endian bytes `b` (of [`Stored::size`] bytes).
    fn value(self, b: &[u8]) -> f64 {
        let a2 = || [b[0], b[1]];
        let a4 = || [b[0], b[1], b[2], b[3]];
        let a8 = || [b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]];
        match self {
            Stored::I8 => f64::from(b[0] as i8),
            Stored::U8 => f64::from(b[0]),
            Stored::I16 => f64::from(i16::from_le_bytes(a2())),
            Stored::U16 => f64::from(u16::from_le_bytes(a2())),
            Stored::I32 => f64::from(i32::from_le_bytes(a4())),
            Stored::U32 => f64::from(u32::from_le_bytes(a4())),
            Stored::F32 => f64::from(f32::from_le_bytes(a4())),
            Stored::F64 => f64::from_le_bytes(a8()),
            // beyond 2^53 the nearest double, as MATLAB's double() gives
            Stored::I64 => i64::from_le_bytes(a8()) as f64,
            Stored::U64 => u64::from_le_bytes(a8()) as f64,
        }
    }
}

/// One numeric two-dimensional variable: where its values are and their shape.
#[derive(Debug, Clone)]
struct Var {
    name: String,
    /// Offset in the file of the element's data (after its 8-byte tag), and their length.
    start: u64,
    len: u64,
    compressed: bool,
    /// Offset of the first value within the (inflated) element data.
    values_at: u64,
    stored: Stored,
    rows: usize,
    cols: usize,
    /// A `k × N` matrix whose signals are its rows (as many rigs save them), read by rows.
    by_rows: bool,
}

impl Var {
    /// Samples per signal: the length of a vector, the rows of a matrix (the columns of one
    /// read by rows).
    fn samples(&self) -> usize {
        if self.rows == 1 || self.cols == 1 {
            self.rows * self.cols
        } else if self.by_rows {
            self.cols
        } else {
            self.rows
        }
    }
    /// Signals: 1 for a vector, the columns of a matrix (the rows of one read by rows).
    fn signals(&self) -> usize {
        if self.is_vector() {
            1
        } else if self.by_rows {
            self.rows
        } else {
            self.cols
        }
    }
    fn is_vector(&self) -> bool {
        self.rows == 1 || self.cols == 1
    }
}

/// A MAT-file's signals as an experiment (module doc).
#[derive(Debug)]
pub struct MatSource {
    path: PathBuf,
    file: String,
    vars: Vec<Var>,
    /// Column names, and each column's variable and column within it.
    names: Vec<String>,
    columns: Vec<(usize, usize)>,
    /// The time vector's variable, and its name.
    time: Option<usize>,
    time_name: String,
    rows: usize,
    /// Variables left out, and why (for the error when one is asked for).
    skipped: Vec<(String, String)>,
    /// How the file was read where it is not the usual layout (matrices read by rows).
    notes: Vec<String>,
    clock: crate::io::source::ClockPolicy,
}

/// An element's tag: its type, byte count and size on disk (4 for the small form, else 8).
fn tag(r: &mut impl Read) -> std::io::Result<(u32, u32, u64)> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b)?;
    let first = u32::from_le_bytes(b);
    if first >> 16 != 0 {
        // small data element: type and count in one word, data in the next four bytes
        return Ok((first & 0xffff, first >> 16, 4));
    }
    r.read_exact(&mut b)?;
    Ok((first, u32::from_le_bytes(b), 8))
}

/// The bytes of a sub-element whose tag was just read (`n` bytes, at most `max`), its padding
/// consumed: to 4 bytes in the small form, else to 8. Returns the bytes and how many were
/// read in all.
fn sub_data(
    r: &mut impl Read,
    n: u32,
    tag_len: u64,
    max: u32,
    what: &str,
) -> std::result::Result<(Vec<u8>, u64), String> {
    if n > max || (tag_len == 4 && n > 4) {
        return Err(format!("{what} of {n} bytes (at most {} are read)", if tag_len == 4 { 4 } else { max }));
    }
    let padded = if tag_len == 4 { 4 } else { (n as usize).next_multiple_of(8) };
    let mut b = vec![0u8; padded];
    r.read_exact(&mut b).map_err(|e| format!("{what}: {e}"))?;
    b.truncate(n as usize);
    Ok((b, padded as u64))
}

/// What a matrix element's header says: the variable, or why it is not a signal.
enum Header {
    Signal { name: String, values_at: u64, stored: Stored, rows: usize, cols: usize },
    Other { name: String, why: String },
}

/// Read a matrix element's header from `r` (positioned after the element's tag, `len` bytes
/// of element data).
fn matrix_header(r: &mut impl Read, len: u64) -> std::result::Result<Header, String> {
    let io = |e: std::io::Error| format!("the variable's header is cut short ({e})");
    let (kind, n, tl) = tag(r).map_err(io)?;
    if kind != MI_UINT32 || n != 8 {
        return Err(format!("array flags of type {kind} and {n} bytes (expected miUINT32, 8 bytes)"));
    }
    let tl_flags = tl;
    let (flags, used_flags) = sub_data(r, n, tl, 8, "array flags")?;
    let flags = u32::from_le_bytes([flags[0], flags[1], flags[2], flags[3]]);
    let class = flags & 0xff;
    let (kind, n, tl) = tag(r).map_err(io)?;
    if kind != MI_INT32 || n % 4 != 0 || n < 8 {
        return Err(format!("dimensions of type {kind} and {n} bytes (expected miINT32, at least 2)"));
    }
    let tl_dims = tl;
    let (d, used_dims) = sub_data(r, n, tl, MAX_DIMS * 4, "dimensions")?;
    let dims: Vec<i64> =
        d.chunks_exact(4).map(|c| i64::from(i32::from_le_bytes([c[0], c[1], c[2], c[3]]))).collect();
    let (kind, n, tl) = tag(r).map_err(io)?;
    if kind != MI_INT8 {
        return Err(format!("a name of type {kind} (expected miINT8)"));
    }
    let (name, used_name) = sub_data(r, n, tl, MAX_NAME, "a name")?;
    let name = String::from_utf8_lossy(&name).into_owned();
    let used = tl_flags + used_flags + tl_dims + used_dims + tl + used_name;
    let other = |why: &str| Ok(Header::Other { name: name.clone(), why: why.to_string() });
    if dims.iter().any(|&d| d < 0) {
        return Err(format!("variable '{name}': negative dimensions {dims:?}"));
    }
    if class == MX_SPARSE {
        return other("a sparse array");
    }
    if !(6..=15).contains(&class) {
        return other(match class {
            1 => "a cell array",
            2 => "a struct",
            3 | 16 | 17 => "an object",
            4 => "text",
            _ => "not a numeric array",
        });
    }
    if flags & COMPLEX != 0 {
        return other("complex");
    }
    if dims.len() != 2 {
        let shape: Vec<String> = dims.iter().map(i64::to_string).collect();
        return other(&format!(
            "a {}-dimensional array ({}): reshape it to a vector or an N × k matrix",
            dims.len(),
            shape.join(" × ")
        ));
    }
    let (rows, cols) = (dims[0] as u64, dims[1] as u64);
    let count =
        rows.checked_mul(cols).ok_or_else(|| format!("variable '{name}': dimensions {rows} × {cols}"))?;
    if count == 0 {
        return other("empty");
    }
    let (kind, n, tl) = tag(r).map_err(io)?;
    let Some(stored) = Stored::of(kind) else {
        return Err(format!("variable '{name}': values of element type {kind}"));
    };
    if u64::from(n) != count * stored.size() as u64 {
        return Err(format!(
            "variable '{name}': {n} bytes of values for {rows} × {cols} elements of {} bytes",
            stored.size()
        ));
    }
    let values_at = used + tl;
    if values_at + u64::from(n) > len {
        return Err(format!("variable '{name}': its values run past the end of its element"));
    }
    if count == 1 {
        return other("a scalar");
    }
    Ok(Header::Signal { name, values_at, stored, rows: rows as usize, cols: cols as usize })
}

/// The 128-byte header: a little-endian level-5 MAT-file (v4, v7.3 and big-endian files are
/// refused with how to save them).
fn check_head(f: &mut File, size: u64) -> std::result::Result<(), String> {
    let mut head = [0u8; 128];
    if size < 128 || f.read_exact(&mut head).is_err() {
        return Err("not a MATLAB MAT-file (shorter than the 128-byte header)".into());
    }
    let text = String::from_utf8_lossy(&head[..116]);
    let version = &head[124..126];
    if &head[126..128] == b"MI" {
        return Err(
            "a big-endian MAT-file is not read; save it on a little-endian machine (x86, ARM) with save(file, '-v7')"
                .into(),
        );
    }
    if &head[126..128] != b"IM" || !text.starts_with("MATLAB") {
        return Err(
            "not a level-5 MAT-file (a v4 file, or not a MAT-file at all); in MATLAB save it with save(file, '-v7')"
                .into(),
        );
    }
    if version == [0x00, 0x02] || text.starts_with("MATLAB 7.3") {
        return Err(
            "a MATLAB v7.3 MAT-file (HDF5) is not read; in MATLAB save it with save(file, '-v7')".into()
        );
    }
    if version != [0x00, 0x01] {
        return Err(format!("MAT-file version {version:02x?} (expected 0x0100)"));
    }
    Ok(())
}

/// Named variables that are not signals, with the reason.
type Skipped = Vec<(String, String)>;

/// The variables after the header, element by element (at most [`MAX_VARIABLES`]): the signals,
/// and the named variables that are not signals with the reason.
fn scan_variables(
    path: &Path,
    f: &mut File,
    size: u64,
    bad: &dyn Fn(String) -> Error,
) -> Result<(Vec<Var>, Skipped)> {
    let mut vars = Vec::new();
    let mut skipped = Vec::new();
    let mut at = 128u64;
    let mut element = 0usize;
    while at < size {
        element += 1;
        if element > MAX_VARIABLES {
            return Err(bad(format!("more than {MAX_VARIABLES} variables")));
        }
        let where_ = |why: String| bad(format!("element {element} at byte {at}: {why}"));
        f.seek(SeekFrom::Start(at)).map_err(|e| Error::io(path, "read", &e))?;
        if size - at < 8 {
            return Err(where_("truncated (a tag needs 8 bytes)".into()));
        }
        let mut t = [0u8; 8];
        f.read_exact(&mut t).map_err(|e| Error::io(path, "read", &e))?;
        let kind = u32::from_le_bytes([t[0], t[1], t[2], t[3]]);
        let len = u64::from(u32::from_le_bytes([t[4], t[5], t[6], t[7]]));
        let start = at + 8;
        if len > size - start {
            return Err(where_(format!(
                "truncated or corrupt: {len} bytes of data claimed, {} left in the file",
                size - start
            )));
        }
        let header = match kind {
            MI_MATRIX => matrix_header(&mut BufReader::new((&mut *f).take(len)), len),
            MI_COMPRESSED => {
                let mut z = ZlibDecoder::new(BufReader::new((&mut *f).take(len)));
                match tag(&mut z) {
                    Ok((MI_MATRIX, inner, 8)) => matrix_header(&mut z, u64::from(inner)),
                    Ok((k, ..)) => Err(format!("a compressed element of type {k} (expected miMATRIX)")),
                    Err(e) => Err(format!("cannot inflate: {e}")),
                }
            }
            _ => Ok(Header::Other { name: String::new(), why: format!("element type {kind}") }),
        }
        .map_err(where_)?;
        match header {
            Header::Signal { name, values_at, stored, rows, cols } => vars.push(Var {
                name,
                start,
                len,
                compressed: kind == MI_COMPRESSED,
                values_at,
                stored,
                rows,
                cols,
                by_rows: false,
            }),
            Header::Other { name, why } if !name.is_empty() => skipped.push((name, why)),
            Header::Other { .. } => {}
        }
        at = start + len;
        if kind == MI_MATRIX {
            at = at.next_multiple_of(8).min(size);
        }
    }
    Ok((vars, skipped))
}

/// The signal names and their (variable, column) of every variable but the time with the
/// record's `rows` samples; the others go to `skipped` with the reason.
fn signal_columns(
    vars: &[Var],
    time: Option<usize>,
    rows: usize,
    skipped: &mut Skipped,
) -> (Vec<String>, Vec<(usize, usize)>) {
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        if Some(i) == time {
            continue;
        }
        if v.samples() != rows {
            let why = if v.is_vector() {
                format!("{} samples, the record {rows}", v.samples())
            } else {
                format!(
                    "a {} × {} matrix, neither of whose sides is the record's {rows} samples",
                    v.rows, v.cols
                )
            };
            skipped.push((v.name.clone(), why));
            continue;
        }
        if v.is_vector() {
            names.push(v.name.clone());
            columns.push((i, 0));
        } else {
            for j in 0..v.signals() {
                names.push(format!("{}.{}", v.name, j + 1));
                columns.push((i, j));
            }
        }
    }
    (names, columns)
}

impl MatSource {
    /// Open `path` and read the headers of its variables; `time` names the time vector
    /// (default `t`).
    ///
    /// # Errors
    /// A file that cannot be read, is not a level-5 MAT-file (v4, v7.3/HDF5: the error says
    /// how to save it), is big-endian, or whose elements are truncated or malformed; a file
    /// without signals.
    pub fn open(path: &Path, time: Option<&str>) -> Result<MatSource> {
        let file = path.display().to_string();
        super::super::note_input(path);
        let bad = |why: String| Error::data(format!("{file}: {why}"));
        let mut f = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
        let size = f.metadata().map_err(|e| Error::io(path, "read", &e))?.len();
        check_head(&mut f, size).map_err(bad)?;
        let (mut vars, mut skipped) = scan_variables(path, &mut f, size, &bad)?;
        let time_name = time.unwrap_or(super::super::csv::TIME).to_string();
        let time = vars.iter().position(|v| v.name == time_name);
        if let Some(i) = time
            && !vars[i].is_vector()
        {
            return Err(bad(format!(
                "the time variable '{time_name}' is a {} × {} matrix (expected a vector)",
                vars[i].rows, vars[i].cols
            )));
        }
        // k × N matrices whose signals are their rows (more samples than signals, or as many
        // as the time vector has): read by rows, with a note
        let time_len = time.map(|i| vars[i].samples());
        let mut notes = Vec::new();
        for (i, v) in vars.iter_mut().enumerate() {
            let by_rows =
                Some(i) != time && !v.is_vector() && v.cols > v.rows && time_len.is_none_or(|n| n == v.cols);
            if by_rows {
                v.by_rows = true;
                notes.push(format!(
                    "{}: variable '{}' is {} × {}: its rows are read as the signals '{}.1' … '{}.{}' ({} samples each)",
                    file, v.name, v.rows, v.cols, v.name, v.name, v.rows, v.cols
                ));
            }
        }
        let rows = match time_len {
            Some(n) => n,
            None => vars.iter().map(Var::samples).max().unwrap_or(0),
        };
        let (names, columns) = signal_columns(&vars, time, rows, &mut skipped);
        let mut seen = std::collections::HashSet::new();
        if let Some(twice) =
            names.iter().chain(time.map(|t| &vars[t].name)).find(|n| !seen.insert(n.as_str()))
        {
            return Err(bad(format!(
                "the column '{}' appears twice (a variable saved twice?)",
                super::super::names::clip(twice)
            )));
        }
        if names.is_empty() {
            let list = if skipped.is_empty() {
                String::from("none")
            } else {
                skipped.iter().map(|(n, why)| format!("'{n}' ({why})")).collect::<Vec<_>>().join(", ")
            };
            return Err(bad(format!(
                "no signals: no numeric vector or N × k matrix besides the time (variables: {list})"
            )));
        }
        Ok(MatSource {
            path: path.to_path_buf(),
            file,
            vars,
            names,
            columns,
            time,
            time_name,
            rows,
            skipped,
            notes,
            clock: crate::io::source::ClockPolicy::default(),
        })
    }

    /// A reader of column `j` of variable `v`, at its first value.
    fn column_reader(&self, v: usize, j: usize) -> Result<Column> {
        let var = &self.vars[v];
        let mut f = File::open(&self.path).map_err(|e| Error::io(&self.path, "read", &e))?;
        f.seek(SeekFrom::Start(var.start)).map_err(|e| Error::io(&self.path, "read", &e))?;
        let raw = BufReader::with_capacity(1 << 16, f.take(var.len));
        let mut inner: Box<dyn Read> = if var.compressed {
            // the inflated stream holds the matrix's own 8-byte tag first
            let mut z = ZlibDecoder::new(raw);
            std::io::copy(&mut (&mut z).take(8), &mut std::io::sink()).map_err(|e| self.cut(v, &e))?;
            Box::new(BufReader::with_capacity(1 << 16, z))
        } else {
            Box::new(raw)
        };
        // column j starts after j columns; row j of a matrix read by rows after j values, and
        // its values are `rows` apart
        let (first, stride) = if var.by_rows { (j, var.rows) } else { (j * var.samples(), 1) };
        let skip = var.values_at + (first * var.stored.size()) as u64;
        let skipped =
            std::io::copy(&mut (&mut inner).take(skip), &mut std::io::sink()).map_err(|e| self.cut(v, &e))?;
        if skipped != skip {
            return Err(self.cut(v, &std::io::Error::from(std::io::ErrorKind::UnexpectedEof)));
        }
        Ok(Column { inner, stored: var.stored, bytes: Vec::new(), stride, started: false })
    }

    fn cut(&self, v: usize, e: &std::io::Error) -> Error {
        Error::data(format!(
            "{}: variable '{}': cannot read its values ({e}): the file is truncated or corrupt",
            self.file, self.vars[v].name
        ))
    }
}

/// A column's values, read in blocks (every `stride`-th stored value: a row of a matrix read
/// by rows).
struct Column {
    inner: Box<dyn Read>,
    stored: Stored,
    bytes: Vec<u8>,
    stride: usize,
    /// A block was read (the next starts `stride − 1` values on).
    started: bool,
}

impl Column {
    /// The next `n` values into `out`.
    fn read(&mut self, n: usize, out: &mut Vec<f64>) -> std::io::Result<()> {
        let size = self.stored.size();
        out.clear();
        if self.stride > 1 {
            if n == 0 {
                return Ok(());
            }
            // the other rows' values between this row's: skipped, reading no further than
            // this row's last value
            let gap = if self.started { (self.stride - 1) * size } else { 0 };
            self.bytes.resize(gap + ((n - 1) * self.stride + 1) * size, 0);
            self.inner.read_exact(&mut self.bytes)?;
            self.started = true;
            out.extend(self.bytes[gap..].chunks(size).step_by(self.stride).map(|b| self.stored.value(b)));
            return Ok(());
        }
        self.bytes.resize(n * size, 0);
        self.inner.read_exact(&mut self.bytes)?;
        if self.stored == Stored::F64 {
            // the common case, decoded without a per-value dispatch
            out.extend(
                self.bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))),
            );
        } else {
            out.extend(self.bytes.chunks_exact(size).map(|b| self.stored.value(b)));
        }
        Ok(())
    }
    /// Read the rest of the element (padding, and a compressed stream's checksum).
    fn finish(&mut self) -> std::io::Result<()> {
        std::io::copy(&mut self.inner, &mut std::io::sink()).map(|_| ())
    }
}

impl ExperimentSource for MatSource {
    fn set_clock(&mut self, policy: crate::io::source::ClockPolicy) {
        self.clock = policy;
    }
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }
    fn path(&self) -> &Path {
        &self.path
    }

    fn names(&self) -> &[String] {
        &self.names
    }

    fn missing_note(&self, name: &str) -> String {
        match self.skipped.iter().find(|(n, _)| n == name) {
            Some((_, why)) => format!("; '{name}' is not a signal: {why}"),
            None if self.time.is_some_and(|t| self.vars[t].name == name) => {
                format!("; '{name}' is the time vector")
            }
            None if self.vars.iter().any(|v| !v.is_vector() && v.name == name) => {
                format!("; '{name}' is a matrix: name its columns as '{name}.1' …")
            }
            None => String::new(),
        }
    }

    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing> {
        check_rate(fs_hz)?;
        let mut readers = Vec::with_capacity(columns.len() + 1);
        for &c in columns {
            let (v, j) = self.columns[c];
            readers.push((c, self.column_reader(v, j)?));
        }
        let mut time = match self.time {
            Some(t) => Some(self.column_reader(t, 0)?),
            None => None,
        };
        let mut clock = Clock::new(self.clock);
        let mut blocks: Vec<Vec<f64>> = vec![Vec::with_capacity(BLOCK); readers.len()];
        let mut times = Vec::with_capacity(BLOCK);
        let mut row = vec![0.0; readers.len()];
        let mut done = 0usize;
        while done < self.rows {
            let n = BLOCK.min(self.rows - done);
            for ((c, r), block) in readers.iter_mut().zip(&mut blocks) {
                let v = self.columns[*c].0;
                r.read(n, block).map_err(|e| self.cut(v, &e))?;
            }
            if let Some(r) = time.as_mut() {
                r.read(n, &mut times).map_err(|e| self.cut(self.time.unwrap_or(0), &e))?;
            }
            for k in 0..n {
                let sample = done + k + 1;
                if time.is_some() {
                    let t = times[k];
                    let at = |why: String| {
                        Error::data(format!(
                            "{}: variable '{}', sample {sample}: {why}",
                            self.file, self.time_name
                        ))
                    };
                    if !t.is_finite() {
                        return Err(at(format!("time {t} is not a finite number")));
                    }
                    clock.tick(t).map_err(|f| f.at(at))?;
                }
                clock.rows += 1;
                for (slot, ((c, _), block)) in row.iter_mut().zip(readers.iter().zip(&blocks)) {
                    let x = block[k];
                    if let Some(why) = crate::limits::sample_fault(x) {
                        return Err(Error::data(format!(
                            "{}: variable '{}', sample {sample}: {why}",
                            self.file, self.names[*c]
                        )));
                    }
                    *slot = x;
                }
                sink(&row)?;
            }
            done += n;
        }
        // read each variable to the end of its element through its last column read (an
        // inflated stream's Adler-32 is checked there)
        for i in 0..readers.len() {
            let (v, j) = self.columns[readers[i].0];
            let later = readers.iter().any(|(c, _)| self.columns[*c].0 == v && self.columns[*c].1 > j);
            let first = readers.iter().position(|(c, _)| self.columns[*c] == (v, j)) == Some(i);
            if !later && first {
                readers[i].1.finish().map_err(|e| self.cut(v, &e))?;
            }
        }
        if let (Some(r), Some(t)) = (time.as_mut(), self.time) {
            r.finish().map_err(|e| self.cut(t, &e))?;
        }
        Ok(Timing {
            rows: clock.rows,
            fs_hz: clock.rate(&self.file, &self.time_name, self.time.is_some(), fs_hz)?,
            t0: clock.t0,
        })
    }

    fn count_rows(&mut self, _columns: &[usize], _fs_hz: Option<f64>) -> Result<usize> {
        Ok(self.rows)
    }

    fn rows_without_reading(&mut self, _columns: &[usize], _fs_hz: Option<f64>) -> Option<usize> {
        Some(self.rows)
    }

    fn restart(&mut self) -> Result<()> {
        Ok(()) // every stream opens its own readers at the first value
    }

    fn sample_rate_hint(&mut self) -> Option<f64> {
        let mut r = self.column_reader(self.time?, 0).ok()?;
        let mut two = Vec::new();
        r.read(2, &mut two).ok()?;
        let fs = snap_rate(1.0 / (two[1] - two[0]));
        (fs.is_finite() && fs > 0.0).then_some(fs)
    }

    fn sha256_hex(&mut self) -> Result<String> {
        super::super::sha256_file(&self.path)
    }
}
