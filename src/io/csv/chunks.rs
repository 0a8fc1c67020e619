//! The data rows of an experiment CSV: read in chunks of whole lines, parsed in parallel, handed
//! on in file order ([`stream_chunks`]).

use super::number::number;
use crate::error::{Error, Result};
use std::io::Read;

/// Bytes of input a parse job takes at a time.
const CHUNK: usize = 1 << 20;

/// What the workers need to know about the file.
#[derive(Clone, Debug)]
pub struct Layout {
    pub file: String,
    pub nfields: usize,
    pub separator: u8,
    pub decimal_comma: bool,
    pub time: Option<usize>,
    /// The time column's name (for messages).
    pub time_name: String,
    pub wanted: Vec<(usize, String)>,
}

/// The parsed rows of one chunk.
pub struct Parsed {
    /// Line number of each row.
    pub lines: Vec<u64>,
    /// Time of each row (empty without a time column).
    pub times: Vec<f64>,
    /// Requested values, row-major.
    pub values: Vec<f64>,
}

/// Parse a chunk of whole lines starting at line `first_line`. Each line first goes through
/// [`Rows::fast`], which splits and parses in one scan; a line it does not take (quotes,
/// blanks, a decimal comma, a wrong field count, anything odd) is split with `memchr` and
/// parsed by [`parse_line`], which also words every error.
fn parse_chunk(layout: &Layout, first_line: u64, data: &[u8]) -> Result<Parsed> {
    parse_chunk_with(layout, first_line, data, Rows::new(layout))
}

/// `parse_chunk`, with the fast path `rows` or (`None`) without it.
pub fn parse_chunk_with(
    layout: &Layout,
    first_line: u64,
    data: &[u8],
    mut rows: Option<Rows>,
) -> Result<Parsed> {
    let mut out = Parsed { lines: Vec::new(), times: Vec::new(), values: Vec::with_capacity(data.len() / 8) };
    // separator positions of the current line, relative to its start
    let mut ends: Vec<usize> = Vec::with_capacity(layout.nfields);
    let (mut start, mut this) = (0usize, first_line);
    while start < data.len() {
        if let Some(rows) = rows.as_mut()
            && let Some(next) = rows.fast(data, start)
        {
            rows.push(this, &mut out);
            start = next;
            this += 1;
            continue;
        }
        let end = memchr::memchr(b'\n', &data[start..]).map_or(data.len(), |i| start + i);
        let mut line = &data[start..end];
        if let Some(l) = line.strip_suffix(b"\r") {
            line = l;
        }
        ends.clear();
        ends.extend(memchr::memchr_iter(layout.separator, line));
        ends.push(line.len());
        parse_line(layout, this, line, &mut ends, &mut out)?;
        start = end + 1;
        this += 1;
    }
    Ok(out)
}

/// The rows' fast path: one left-to-right scan of a line that finds each field's end as the end
/// of its number (`fast_float2::parse_partial`) and parses it on the way, so the bytes are read
/// once. It takes a line only when every field is where `parse_line` would find it and reads
/// the same: each wanted field a number running exactly from one separator to the next (no
/// blanks, quotes or decimal comma), the others skipped to their separator, exactly `nfields`
/// fields, the line ending in `\n`, `\r\n` or the data. Its values are correctly rounded, as
/// [`super::parse_number`]'s of the same bytes are, so the two agree bit for bit; whatever it
/// does not take, `parse_line` reads or refuses.
pub struct Rows {
    separator: u8,
    /// Per column: where its value goes in `slots` (`usize::MAX`: not read).
    role: Vec<usize>,
    /// The line's values: the wanted columns in request order, then the time.
    slots: Vec<f64>,
    time: bool,
}

impl Rows {
    /// `None` (every line through [`parse_line`]) with a decimal comma, when a column is
    /// asked for twice, or when no column is read (then a blank line could pass for a row).
    pub fn new(layout: &Layout) -> Option<Rows> {
        if layout.decimal_comma || layout.nfields == 0 || (layout.wanted.is_empty() && layout.time.is_none())
        {
            return None;
        }
        let mut role = vec![usize::MAX; layout.nfields];
        let wanted = layout.wanted.iter().map(|(f, _)| *f);
        for (slot, col) in wanted.chain(layout.time).enumerate() {
            match role.get_mut(col) {
                Some(r) if *r == usize::MAX => *r = slot,
                _ => return None,
            }
        }
        let slots = vec![0.0; layout.wanted.len() + usize::from(layout.time.is_some())];
        Some(Rows { separator: layout.separator, role, slots, time: layout.time.is_some() })
    }

    /// The line at `data[start..]` read into `slots`; returns where the next line starts, or
    /// `None` to leave the line to [`parse_line`] (nothing kept from it).
    #[inline]
    pub fn fast(&mut self, data: &[u8], start: usize) -> Option<usize> {
        let (sep, last) = (self.separator, self.role.len() - 1);
        let mut i = start;
        for (col, &slot) in self.role.iter().enumerate() {
            // `end`: where this field stops
            let end = if slot == usize::MAX {
                field_end(data, i, sep)
            } else {
                // the number and where it ends (fast-float2: Eisel–Lemire, correctly rounded);
                // the value `parse_number` gives the same bytes, as both are exact
                let (v, n) = fast_float2::parse_partial::<f64, _>(&data[i..]).ok()?;
                if crate::limits::sample_fault(v).is_some() {
                    return None;
                }
                self.slots[slot] = v;
                i + n
            };
            if col < last {
                if data.get(end) != Some(&sep) {
                    return None;
                }
                i = end + 1;
            } else {
                return match &data[end..] {
                    [] => Some(end),
                    [b'\n', ..] => Some(end + 1),
                    [b'\r', b'\n', ..] => Some(end + 2),
                    [b'\r'] => Some(end + 1),
                    _ => None,
                };
            }
        }
        None
    }

    /// Hand the line just read to `out`, as [`parse_line`] does.
    #[inline]
    pub fn push(&self, line: u64, out: &mut Parsed) {
        let n = self.slots.len() - usize::from(self.time);
        if self.time {
            out.times.push(self.slots[n]);
        }
        out.values.extend_from_slice(&self.slots[..n]);
        out.lines.push(line);
    }
}

/// The first `sep` or `\n` at or after `data[i]` (or the data's end), eight bytes at a time:
/// a byte equal to `b` is a zero byte of `v ^ b·0x01…01`, and the lowest byte flagged by
/// `(x − 0x01…01) & !x & 0x80…80` is the first zero byte (the flags above it may be wrong,
/// the lowest is not; Mycroft's test, as in Anderson's "Bit Twiddling Hacks").
#[inline]
pub fn field_end(data: &[u8], mut i: usize, sep: u8) -> usize {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let zero = |x: u64| x.wrapping_sub(ONES) & !x & HIGH;
    while i + 8 <= data.len() {
        let v = u64::from_le_bytes(data[i..i + 8].try_into().expect("8 bytes"));
        let hit = zero(v ^ (ONES * u64::from(sep))) | zero(v ^ (ONES * u64::from(b'\n')));
        if hit != 0 {
            return i + (hit.trailing_zeros() / 8) as usize;
        }
        i += 8;
    }
    data[i..].iter().position(|&b| b == sep || b == b'\n').map_or(data.len(), |k| i + k)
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
        out.times.push(number(file, this, &layout.time_name, field(ti), layout.decimal_comma)?);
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
/// Through `crate::io::pipeline::ordered`: one thread reads chunks of whole lines, up to four
/// parse them, and the calling thread hands the parsed rows to `sink` in file order while the
/// next chunks are read and parsed.
pub fn stream_chunks(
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
