//! The data rows of an experiment CSV: read in chunks of whole lines, parsed in parallel, handed
//! on in file order ([`stream_chunks`]).

use super::TIME;
use super::number::number;
use crate::error::{Error, Result};
use std::io::Read;

/// Bytes of input a parse job takes at a time.
const CHUNK: usize = 1 << 20;

/// What the workers need to know about the file.
pub(super) struct Layout {
    pub file: String,
    pub nfields: usize,
    pub separator: u8,
    pub decimal_comma: bool,
    pub time: Option<usize>,
    pub wanted: Vec<(usize, String)>,
}

/// The parsed rows of one chunk.
pub(super) struct Parsed {
    /// Line number of each row.
    pub lines: Vec<u64>,
    /// Time of each row (empty without a time column).
    pub times: Vec<f64>,
    /// Requested values, row-major.
    pub values: Vec<f64>,
}

/// Parse a chunk of whole lines starting at line `first_line`: one `memchr2` pass over the
/// chunk finds separators and line ends together.
fn parse_chunk(layout: &Layout, first_line: u64, data: &[u8]) -> Result<Parsed> {
    let mut out = Parsed { lines: Vec::new(), times: Vec::new(), values: Vec::with_capacity(data.len() / 8) };
    // separator positions of the current line, relative to its start
    let mut ends: Vec<usize> = Vec::with_capacity(layout.nfields);
    let (mut start, mut this) = (0usize, first_line);
    for pos in memchr::memchr2_iter(layout.separator, b'\n', data).chain(std::iter::once(data.len())) {
        if pos < data.len() && data[pos] == layout.separator {
            ends.push(pos - start);
            continue;
        }
        let mut line = &data[start..pos];
        if let Some(l) = line.strip_suffix(b"\r") {
            line = l;
        }
        ends.push(line.len());
        parse_line(layout, this, line, &mut ends, &mut out)?;
        ends.clear();
        start = pos + 1;
        this += 1;
    }
    Ok(out)
}

/// One line with its field ends (separator positions, then the line's length).
fn parse_line(
    layout: &Layout,
    this: u64,
    line: &[u8],
    ends: &mut Vec<usize>,
    out: &mut Parsed,
) -> Result<()> {
    let file = layout.file.as_str();
    if line.trim_ascii().is_empty() {
        return Ok(());
    }
    // a separator ending the line (or several) leaves empty fields: not columns
    while ends.len() > layout.nfields
        && line[ends[ends.len() - 2] + 1..ends[ends.len() - 1]].trim_ascii().is_empty()
    {
        ends.pop();
    }
    let field = |i: usize| &line[if i == 0 { 0 } else { ends[i - 1] + 1 }..ends[i]];
    if ends.len() != layout.nfields {
        let other = [b',', b';', b'\t'].into_iter().find(|&b| b != layout.separator && line.contains(&b));
        let hint = match other {
            Some(b) if ends.len() == 1 => format!(
                " (fields separated by '{}'? say so)",
                if b == b'\t' { "\\t".to_string() } else { (b as char).to_string() }
            ),
            _ => " (truncated file?)".to_string(),
        };
        let e = Error::data(format!(
            "{file}: line {this} has {} fields but the header has {}{hint}",
            ends.len(),
            layout.nfields
        ));
        return Err(if other.is_some() && ends.len() == 1 { e.with_field("csv_separator") } else { e });
    }
    if let Some(ti) = layout.time {
        out.times.push(number(file, this, TIME, field(ti), layout.decimal_comma)?);
    }
    for (f, name) in &layout.wanted {
        out.values.push(number(file, this, name, field(*f), layout.decimal_comma)?);
    }
    out.lines.push(this);
    Ok(())
}

/// Stream the data of `input` (after `pending`, the bytes read past the header) through
/// `sink`, one parsed chunk at a time in file order. A sink error stops the reading.
///
/// Through [`crate::io::pipeline::ordered`]: one thread reads chunks of whole lines, up to four
/// parse them, and the calling thread hands the parsed rows to `sink` in file order while the
/// next chunks are read and parsed.
pub(super) fn stream_chunks(
    input: &mut (dyn Read + Send),
    pending: Vec<u8>,
    layout: &Layout,
    sink: &mut dyn FnMut(&Parsed) -> Result<()>,
) -> Result<()> {
    let file = layout.file.as_str();
    // parsed chunks' buffers go back to the reader: no fresh allocation (and page faults) and
    // no copy per chunk
    let (free_tx, free_rx) = std::sync::mpsc::channel::<Vec<u8>>();
    let read = move |send: &mut dyn FnMut((u64, Vec<u8>)) -> bool| -> Result<()> {
        let mut carry = pending;
        let mut line: u64 = 1; // the header
        let mut eof = false;
        while !eof {
            let mut data = free_rx.try_recv().unwrap_or_default();
            data.clear();
            data.extend_from_slice(&carry);
            let start = data.len();
            data.resize(start + CHUNK, 0);
            let mut filled = start;
            while filled < data.len() {
                let n = input
                    .read(&mut data[filled..])
                    .map_err(|e| Error::data(format!("{file}: cannot read: {e}")))?;
                if n == 0 {
                    eof = true;
                    break;
                }
                filled += n;
            }
            data.truncate(filled);
            let cut = if eof { data.len() } else { memchr::memrchr(b'\n', &data).map_or(0, |i| i + 1) };
            carry.clear();
            carry.extend_from_slice(&data[cut..]);
            data.truncate(cut);
            let lines_here = memchr::memchr_iter(b'\n', &data).count() as u64;
            if carry.len() > super::MAX_LINE_BYTES {
                return Err(super::long_line(file, line + lines_here + 1));
            }
            if data.is_empty() {
                continue;
            }
            if !send((line + 1, data)) {
                return Ok(()); // the consumer stopped (an error downstream)
            }
            line += lines_here;
        }
        Ok(())
    };
    let parse = |(first_line, data): (u64, Vec<u8>)| {
        let parsed = parse_chunk(layout, first_line, &data);
        let _ = free_tx.send(data); // the reader may have finished: then it is dropped
        parsed
    };
    crate::io::pipeline::ordered(file, read, parse, &mut |p| sink(&p))
}
