//! ASAM MDF 4 measurement files (`.mf4`: dSPACE, Vector, ETAS and other recorders, and the
//! Python `asammdf` package) behind the same [`ExperimentSource`] interface as CSV.
//!
//! The subset read is ASAM MDF 4.0–4.2 ("ASAM MCD-2 MC / MDF 4.1.1 Programmers' Guide", the block
//! layouts of its chapter 6):
//!
//! - **Blocks.** Every block is a 24-byte header (`##ID`, reserved, length, link count), its links
//!   (file offsets) and its data. From the `##HD` header block the `##DG` data groups are
//!   followed, from each its `##CG` channel groups, from each its `##CN` channels; names come
//!   from `##TX` blocks. Every offset and length is checked against the file size before it is
//!   read, a block is read only up to what its kind needs, and every linked list is walked with
//!   a visited set (a cycle in a hostile file ends the walk with an error).
//! - **Data.** A data group's records are in a `##DT` block, or in a `##DL` list (chained by its
//!   first link) of `##DT` and `##DZ` blocks, possibly under a `##HL` header. `##DZ` blocks are
//!   zlib-deflated (`dz_zip_type` 0) or transposed then deflated (1: the record bytes were
//!   stored column by column, `dz_zip_parameter` bytes to a row); each is inflated on its own
//!   (at most [`MAX_DZ_BYTES`]) and its inflated length must be what it says.
//! - **Sorted and unsorted groups.** A sorted group's records follow one another
//!   (`cg_data_bytes + cg_inval_bytes` each). An unsorted data group holds the records of several
//!   channel groups, each record led by its record id (`dg_rec_id_size` 1, 2, 4 or 8 bytes); the
//!   records of the other groups are skipped by their size (variable-length signal data records
//!   by their length).
//! - **Channels.** Fixed-length channels (`cn_type` 0) of unsigned and signed integers (1 to 64
//!   bits, at any bit offset, either byte order) and IEEE floats (32, 64 bits, either byte order)
//!   are signals. The channel conversion (`##CC`) applied is identity, linear
//!   (`phys = P1 + P2·raw`) or rational
//!   (`phys = (P1·x² + P2·x + P3) / (P4·x² + P5·x + P6)`); a channel with another conversion
//!   (a formula, a table, text) or another data type (strings, byte arrays, half floats,
//!   structures) is not a signal, and asking for it by name says why. A value marked invalid by
//!   its invalidation bit is refused, naming the channel and sample, as a NaN is.
//! - **Time.** The master channel of each channel group (`cn_type` 2 with time synchronisation,
//!   or a virtual master `cn_type` 3: the record index through its conversion), in seconds. It is
//!   checked as a CSV's `t` is: uniform, increasing, agreeing with `--fs`. Signals of several
//!   channel groups read together must have as many records and the same time stamps (within 1 %
//!   of a period), else the error names both groups.
//! - **Names.** A column is the channel's name; a name found in more than one group is
//!   `group.name` for each, the group named by its acquisition name, else `DG<i>` (0-based, as
//!   asammdf counts), or `DG<i>.CG<j>` in an unsorted data group of several channel groups.
//!
//! Written here rather than taken from a crate: `mdf4-rs` 0.3.3 (the newest that builds with this
//! toolchain; 0.6 needs Rust 1.97) reads the fixtures' values correctly but loads the whole file
//! into memory before it reads a channel, so a record larger than memory cannot be read, and it
//! inflates DZ blocks only behind a feature (evaluated for issue 22).
//!
//! Refused in one line, naming the file and what to do: MDF 3 files and unfinalised files (a
//! recorder that did not close the file), column-oriented storage (`##DV`/`##DI`), and any
//! truncated or inconsistent block. MDF has no checksum of its data; every length it states is
//! checked against the others and against the file.

use super::experiment::{Clock, ExperimentSource, Timing, check_rate};
use crate::error::{Error, Result};
use std::collections::BTreeSet;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// The largest `##DZ` block inflated (recorders and asammdf write blocks of at most 4 MiB).
pub const MAX_DZ_BYTES: u64 = 64 << 20;

/// The largest record a channel group may state (recorders write records of bytes to kilobytes).
const MAX_RECORD: u64 = 1 << 24;

/// Links a block may have (a data list of a 64 GiB recording in 4 MiB blocks has 16 384).
const MAX_LINKS: u64 = 1 << 20;

/// Bytes of a name or unit read from a `##TX` block.
const MAX_TEXT: u64 = 4096;

/// A block: its id, links and data (up to what was asked), and its stated length.
struct Block {
    id: [u8; 4],
    length: u64,
    links: Vec<u64>,
    data: Vec<u8>,
}

impl Block {
    fn link(&self, k: usize) -> u64 {
        self.links.get(k).copied().unwrap_or(0)
    }
    fn u8(&self, at: usize) -> u8 {
        self.data.get(at).copied().unwrap_or(0)
    }
    fn u16(&self, at: usize) -> u16 {
        self.data.get(at..at + 2).map_or(0, |b| u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&self, at: usize) -> u32 {
        self.data.get(at..at + 4).map_or(0, |b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    fn u64(&self, at: usize) -> u64 {
        self.data.get(at..at + 8).map_or(0, |b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    fn f64(&self, at: usize) -> f64 {
        f64::from_bits(self.u64(at))
    }
    fn name(&self) -> String {
        String::from_utf8_lossy(&self.id).into_owned()
    }
}

/// A channel conversion to physical values.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Conv {
    Identity,
    /// `P1 + P2·x`.
    Linear(f64, f64),
    /// `(P1·x² + P2·x + P3) / (P4·x² + P5·x + P6)`.
    Rational([f64; 6]),
}

impl Conv {
    fn apply(self, x: f64) -> f64 {
        match self {
            Conv::Identity => x,
            // as asammdf computes it (x·a, then + b), so the two agree bit for bit
            Conv::Linear(p1, p2) => x * p2 + p1,
            Conv::Rational(p) => (p[0] * x * x + p[1] * x + p[2]) / (p[3] * x * x + p[4] * x + p[5]),
        }
    }
}

/// Where a channel's raw value is in a record.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Raw {
    /// An integer of `bits` bits at `byte`·8 + `bit`, signed or not, big-endian or not.
    Int { byte: usize, bit: u32, bits: u32, signed: bool, big: bool },
    /// An IEEE float of 4 or 8 bytes.
    Float { byte: usize, wide: bool, big: bool },
    /// The record index (a virtual master channel).
    Index,
}

/// A channel read as numbers.
#[derive(Debug, Clone)]
struct Channel {
    name: String,
    raw: Raw,
    conv: Conv,
    /// Its invalidation bit (bit position in the invalidation bytes), if it has one.
    inval: Option<u32>,
}

impl Channel {
    /// The physical value in `record` (data bytes then invalidation bytes) number `index`;
    /// `None` when the invalidation bit marks it invalid.
    fn value(&self, record: &[u8], data_bytes: usize, index: u64) -> Option<f64> {
        if let Some(bit) = self.inval {
            let at = data_bytes + (bit / 8) as usize;
            if record.get(at).is_some_and(|b| b >> (bit % 8) & 1 == 1) {
                return None;
            }
        }
        let x = match self.raw {
            Raw::Index => index as f64,
            Raw::Float { byte, wide: true, big } => {
                let b: [u8; 8] = record[byte..byte + 8].try_into().expect("checked at open");
                if big { f64::from_be_bytes(b) } else { f64::from_le_bytes(b) }
            }
            Raw::Float { byte, wide: false, big } => {
                let b: [u8; 4] = record[byte..byte + 4].try_into().expect("checked at open");
                f64::from(if big { f32::from_be_bytes(b) } else { f32::from_le_bytes(b) })
            }
            Raw::Int { byte, bit, bits, signed, big } => {
                let n = (bit + bits).div_ceil(8) as usize;
                let bytes = &record[byte..byte + n];
                // up to 9 bytes (a 64-bit value at a bit offset): u128
                let word = if big {
                    bytes.iter().fold(0u128, |w, &b| w << 8 | u128::from(b))
                } else {
                    bytes.iter().rev().fold(0u128, |w, &b| w << 8 | u128::from(b))
                };
                let v = (word >> bit) as u64 & if bits == 64 { u64::MAX } else { (1u64 << bits) - 1 };
                if signed && bits < 64 && v >> (bits - 1) & 1 == 1 {
                    (v | !((1u64 << bits) - 1)) as i64 as f64
                } else if signed {
                    v as i64 as f64
                } else {
                    v as f64
                }
            }
        };
        Some(self.conv.apply(x))
    }
}

/// A piece of a data group's data: a `##DT` block's records, or a `##DZ` block to inflate.
#[derive(Debug, Clone, Copy)]
enum Fragment {
    Plain { offset: u64, len: u64 },
    Zipped { offset: u64, len: u64, transposed: Option<u32>, inflated: u64 },
}

/// A channel group read.
#[derive(Debug)]
struct Group {
    /// Its label in messages and ambiguous names: acquisition name, else `DG<i>`.
    label: String,
    fragments: Vec<Fragment>,
    /// Record id bytes of the data group (0: sorted).
    id_bytes: u8,
    record_id: u64,
    /// The other channel groups of an unsorted data group: record id → record size
    /// (`None`: variable-length signal data, a `u32` length then the bytes).
    others: Vec<(u64, Option<usize>)>,
    data_bytes: usize,
    inval_bytes: usize,
    cycles: u64,
    master: Option<Channel>,
    channels: Vec<Channel>,
}

/// An MDF 4 file: its channel groups' signals, read by streaming passes.
pub struct MdfSource {
    path: PathBuf,
    file: String,
    groups: Vec<Group>,
    names: Vec<String>,
    /// (group, channel) of each column.
    columns: Vec<(usize, usize)>,
    /// Channels that are not signals: (name, why).
    skipped: Vec<(String, String)>,
    clock: super::experiment::ClockPolicy,
}

/// Reads blocks of one file, every offset and length checked against its size.
struct Blocks<'a> {
    f: BufReader<File>,
    size: u64,
    file: &'a str,
    /// Blocks read (bounds the walk of a hostile file).
    read: u64,
}

impl Blocks<'_> {
    fn corrupt(&self, what: String) -> Error {
        Error::data(format!("{}: corrupt MDF: {what}", self.file))
    }

    /// The block at `offset`, which must be one of `ids`, with at most `max_data` bytes of its
    /// data read.
    fn block(&mut self, offset: u64, ids: &[&[u8; 4]], max_data: u64) -> Result<Block> {
        self.read += 1;
        if self.read > self.size / 24 + 1 {
            return Err(self.corrupt("more blocks linked than the file can hold (a cycle of links)".into()));
        }
        if offset < 64 || offset.checked_add(24).is_none_or(|end| end > self.size) {
            return Err(
                self.corrupt(format!("a link to byte {offset}, outside the file of {} bytes", self.size))
            );
        }
        self.f.seek(SeekFrom::Start(offset)).map_err(|e| self.corrupt(format!("seek: {e}")))?;
        let mut head = [0u8; 24];
        self.f.read_exact(&mut head).map_err(|e| self.corrupt(format!("block at byte {offset}: {e}")))?;
        let id: [u8; 4] = head[..4].try_into().expect("4 bytes");
        let length = u64::from_le_bytes(head[8..16].try_into().expect("8 bytes"));
        let links = u64::from_le_bytes(head[16..24].try_into().expect("8 bytes"));
        let want = ids.iter().map(|i| String::from_utf8_lossy(&i[..])).collect::<Vec<_>>().join(" or ");
        if !ids.contains(&&id) {
            return Err(self.corrupt(format!(
                "the block at byte {offset} is '{}', where {want} is expected",
                String::from_utf8_lossy(&id).escape_debug()
            )));
        }
        if length < 24 || offset.checked_add(length).is_none_or(|end| end > self.size) {
            return Err(self.corrupt(format!(
                "block {} at byte {offset} claims {length} bytes, beyond the file of {} bytes (truncated?)",
                String::from_utf8_lossy(&id),
                self.size
            )));
        }
        if links > (length - 24) / 8 || links > MAX_LINKS {
            return Err(self.corrupt(format!(
                "block {} at byte {offset} claims {links} links in {length} bytes",
                String::from_utf8_lossy(&id)
            )));
        }
        let mut raw = vec![0u8; links as usize * 8];
        self.f.read_exact(&mut raw).map_err(|e| self.corrupt(format!("block at byte {offset}: {e}")))?;
        let links: Vec<u64> =
            raw.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        let n = (length - 24 - 8 * links.len() as u64).min(max_data);
        let mut data = vec![0u8; n as usize];
        self.f.read_exact(&mut data).map_err(|e| self.corrupt(format!("block at byte {offset}: {e}")))?;
        Ok(Block { id, length, links, data })
    }

    /// The text of a `##TX` (or `##MD`) block at `offset` (empty for 0).
    fn text(&mut self, offset: u64) -> Result<String> {
        if offset == 0 {
            return Ok(String::new());
        }
        let b = self.block(offset, &[b"##TX", b"##MD"], MAX_TEXT)?;
        let end = b.data.iter().position(|&c| c == 0).unwrap_or(b.data.len());
        Ok(String::from_utf8_lossy(&b.data[..end]).trim().to_string())
    }

    /// The blocks of a linked list starting at `first`, following link `next`.
    fn list(&mut self, first: u64, ids: &[&[u8; 4]], next: usize, max_data: u64) -> Result<Vec<Block>> {
        let mut seen = BTreeSet::new();
        let mut out = Vec::new();
        let mut at = first;
        while at != 0 {
            if !seen.insert(at) {
                return Err(self.corrupt(format!("a list of blocks links back to byte {at} (a cycle)")));
            }
            let b = self.block(at, ids, max_data)?;
            at = b.link(next);
            out.push(b);
        }
        Ok(out)
    }

    /// The data fragments of a data group whose data link is `at`: a `##DT` or `##DZ` block, or
    /// a `##DL` list of them (under a `##HL` header or not).
    fn fragments(&mut self, at: u64, out: &mut Vec<Fragment>) -> Result<()> {
        if at == 0 {
            return Ok(());
        }
        let b =
            self.block(at, &[b"##DT", b"##DZ", b"##DL", b"##HL", b"##DV", b"##DI", b"##RD", b"##SD"], 40)?;
        let mut list = match &b.id {
            b"##HL" => {
                let first = b.link(0);
                (first != 0).then(|| self.block(first, &[b"##DL"], 40)).transpose()?.map(|l| (first, l))
            }
            b"##DL" => Some((at, b)),
            b"##DV" | b"##DI" | b"##SD" => {
                return Err(Error::data(format!(
                    "{}: data stored as {} blocks (column-oriented MDF 4.2), which frfkit does not read; save the file with asammdf as MDF 4.10",
                    self.file,
                    b.name()
                )));
            }
            _ => return self.leaf(at, &b, out),
        };
        let mut seen = BTreeSet::new();
        while let Some((offset, dl)) = list.take() {
            if !seen.insert(offset) {
                return Err(self.corrupt(format!("a ##DL list links back to byte {offset} (a cycle)")));
            }
            let count = dl.u32(4) as usize;
            if count.checked_add(1).is_none_or(|n| n > dl.links.len()) {
                return Err(self.corrupt(format!(
                    "the ##DL block at byte {offset} lists {count} blocks but has {} links",
                    dl.links.len()
                )));
            }
            for k in 0..count {
                let part = dl.link(1 + k);
                let b = self.block(part, &[b"##DT", b"##DZ", b"##RD"], 40)?;
                self.leaf(part, &b, out)?;
            }
            let next = dl.link(0);
            if next != 0 {
                list = Some((next, self.block(next, &[b"##DL"], 40)?));
            }
        }
        Ok(())
    }

    /// The fragment of the `##DT` or `##DZ` block `b` at `at`.
    fn leaf(&mut self, at: u64, b: &Block, out: &mut Vec<Fragment>) -> Result<()> {
        if &b.id != b"##DZ" {
            out.push(Fragment::Plain { offset: at + 24, len: b.length - 24 - 8 * b.links.len() as u64 });
            return Ok(());
        }
        let (kind, zip, param, inflated, len) =
            (&b.data[..2.min(b.data.len())], b.u8(2), b.u32(4), b.u64(8), b.u64(16));
        if kind != b"DT" && kind != b"RD" {
            return Err(self.corrupt(format!(
                "the ##DZ block at byte {at} holds '{}' data, not records",
                String::from_utf8_lossy(kind)
            )));
        }
        if len.checked_add(48).is_none_or(|n| n > b.length) {
            return Err(self.corrupt(format!(
                "the ##DZ block at byte {at} claims {len} compressed bytes in a block of {}",
                b.length
            )));
        }
        if inflated > MAX_DZ_BYTES {
            return Err(self.corrupt(format!(
                "the ##DZ block at byte {at} claims {inflated} bytes inflated (frfkit inflates at most {MAX_DZ_BYTES})"
            )));
        }
        let transposed = match zip {
            0 => None,
            1 if param > 0 => Some(param),
            z => {
                return Err(self.corrupt(format!(
                    "the ##DZ block at byte {at} has zip type {z} and parameter {param} (frfkit reads 0, deflate, and 1, transposed deflate)"
                )));
            }
        };
        out.push(Fragment::Zipped { offset: at + 48, len, transposed, inflated });
        Ok(())
    }
}

/// Text for a conversion type frfkit does not apply.
fn conversion_name(t: u8) -> &'static str {
    match t {
        3 => "an algebraic formula",
        4 | 5 => "a value table",
        6 => "a value range table",
        7..=10 => "a conversion to text",
        11 => "a bit field to text",
        _ => "an unknown type",
    }
}

impl MdfSource {
    /// Open `path`: read its block graph (module doc).
    ///
    /// # Errors
    /// A file that cannot be read, is not MDF 4, is unfinalised, truncated or inconsistent, or
    /// has no signal.
    pub fn open(path: &Path) -> Result<MdfSource> {
        super::note_input(path);
        let file = path.display().to_string();
        let f = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
        let size = f.metadata().map_err(|e| Error::io(path, "read", &e))?.len();
        let mut f = BufReader::with_capacity(64 << 10, f);
        let mut id = [0u8; 64];
        if size < 64 || f.read_exact(&mut id).is_err() {
            return Err(Error::data(format!(
                "{file}: not an MDF file (shorter than its 64-byte identification)"
            )));
        }
        if &id[..7] == b"UnFinMF" {
            return Err(Error::data(format!(
                "{file}: unfinalised MDF file (the recorder did not close it); finalise it with the recorder's tool or asammdf, MDF(file).save(...)"
            )));
        }
        if &id[..3] != b"MDF" {
            return Err(Error::data(format!("{file}: not an MDF file (no 'MDF' identification)")));
        }
        let version = u16::from_le_bytes([id[28], id[29]]);
        if version < 400 {
            return Err(Error::data(format!(
                "{file}: MDF version {version} (MDF 3); frfkit reads MDF 4: convert it with asammdf, MDF(file).convert('4.10').save(...)"
            )));
        }
        if &id[..8] != b"MDF     " || u16::from_le_bytes([id[60], id[61]]) != 0 {
            return Err(Error::data(format!(
                "{file}: unfinalised MDF file (the recorder did not close it); finalise it with the recorder's tool or asammdf, MDF(file).save(...)"
            )));
        }
        let mut blocks = Blocks { f, size, file: &file, read: 0 };
        let hd = blocks.block(64, &[b"##HD"], 0)?;
        let dgs = blocks.list(hd.link(0), &[b"##DG"], 0, 8)?;
        let mut groups = Vec::new();
        let mut skipped = Vec::new();
        for (i, dg) in dgs.iter().enumerate() {
            let id_bytes = dg.u8(0);
            if ![0, 1, 2, 4, 8].contains(&id_bytes) {
                return Err(blocks.corrupt(format!("data group {i} has record ids of {id_bytes} bytes")));
            }
            let cgs = blocks.list(dg.link(1), &[b"##CG"], 0, 32)?;
            let mut fragments = Vec::new();
            blocks.fragments(dg.link(2), &mut fragments)?;
            let sizes: Vec<(u64, Option<usize>)> = cgs
                .iter()
                .map(|cg| {
                    let vlsd = cg.u16(16) & 1 == 1;
                    (cg.u64(0), (!vlsd).then(|| cg.u32(24) as usize + cg.u32(28) as usize))
                })
                .collect();
            if cgs.len() > 1 && id_bytes == 0 {
                return Err(blocks.corrupt(format!(
                    "data group {i} holds {} channel groups without record ids",
                    cgs.len()
                )));
            }
            for (j, cg) in cgs.iter().enumerate() {
                if cg.u16(16) & 1 == 1 {
                    continue; // variable-length signal data of another group's channel
                }
                let acq = blocks.text(cg.link(2))?;
                let label = match (acq.is_empty(), cgs.len()) {
                    (false, _) => acq,
                    (true, 1) => format!("DG{i}"),
                    (true, _) => format!("DG{i}.CG{j}"),
                };
                let mut g = Group {
                    label,
                    fragments: fragments.clone(),
                    id_bytes,
                    record_id: cg.u64(0),
                    others: sizes.iter().enumerate().filter(|(k, _)| *k != j).map(|(_, s)| *s).collect(),
                    data_bytes: cg.u32(24) as usize,
                    inval_bytes: cg.u32(28) as usize,
                    cycles: cg.u64(8),
                    master: None,
                    channels: Vec::new(),
                };
                let record = (g.data_bytes + g.inval_bytes) as u64;
                let stored: u64 = fragments
                    .iter()
                    .map(|f| match f {
                        Fragment::Plain { len, .. } => *len,
                        Fragment::Zipped { inflated, .. } => *inflated,
                    })
                    .sum();
                if record > MAX_RECORD {
                    return Err(blocks.corrupt(format!(
                        "channel group '{}' states records of {record} bytes (frfkit reads records of up to {MAX_RECORD})",
                        g.label
                    )));
                }
                if g.cycles > 0 && record == 0 {
                    return Err(blocks.corrupt(format!(
                        "channel group '{}' states {} records of 0 bytes",
                        g.label, g.cycles
                    )));
                }
                // an unsorted group's records take their id bytes too: at most this many fit
                let each = record + u64::from(id_bytes);
                if g.cycles.checked_mul(each).is_none_or(|n| n > stored) {
                    return Err(Error::data(format!(
                        "{file}: channel group '{}' states {} records of {record} bytes, but its data hold {} (truncated?)",
                        g.label,
                        g.cycles,
                        stored / each.max(1)
                    )));
                }
                let cns = blocks.list(cg.link(1), &[b"##CN"], 0, 72)?;
                for cn in &cns {
                    let name = blocks.text(cn.link(2))?;
                    match channel(&mut blocks, cn, &name, &g)? {
                        Ok((ch, true)) => g.master = Some(ch),
                        Ok((ch, false)) => g.channels.push(ch),
                        // a time master that cannot be read (e.g. 0 bits) is not "no master":
                        // the record's timing could not be checked
                        Err(why) if cn.u8(0) == 2 && cn.u8(1) == 1 => {
                            return Err(Error::data(format!(
                                "{file}: channel group '{}': its time master channel '{name}' cannot be read ({why}): the record's timing cannot be checked",
                                g.label
                            )));
                        }
                        Err(why) => skipped.push((name, why)),
                    }
                }
                if !g.channels.is_empty() {
                    groups.push(g);
                }
            }
        }
        // names: plain, or group.name where a name is in more than one group
        let mut names = Vec::new();
        let mut columns = Vec::new();
        // the groups each name is in (a name twice in one group is read as it is)
        let mut groups_of: std::collections::BTreeMap<&str, BTreeSet<usize>> =
            std::collections::BTreeMap::new();
        for (gi, g) in groups.iter().enumerate() {
            for c in &g.channels {
                groups_of.entry(c.name.as_str()).or_default().insert(gi);
            }
        }
        for (gi, g) in groups.iter().enumerate() {
            for (ci, c) in g.channels.iter().enumerate() {
                let shared = groups_of[c.name.as_str()].len() > 1;
                names.push(if shared { format!("{}.{}", g.label, c.name) } else { c.name.clone() });
                columns.push((gi, ci));
            }
        }
        if names.is_empty() {
            let why: Vec<String> = skipped.iter().take(4).map(|(n, w)| format!("'{n}': {w}")).collect();
            return Err(Error::data(format!(
                "{file}: no numeric channel{}",
                if why.is_empty() { String::new() } else { format!(" ({})", why.join("; ")) }
            )));
        }
        Ok(MdfSource {
            path: path.to_path_buf(),
            file,
            groups,
            names,
            columns,
            skipped,
            clock: super::experiment::ClockPolicy::default(),
        })
    }

    /// The groups (ascending) holding `columns`; the first group for none.
    fn groups_of(&self, columns: &[usize]) -> Vec<usize> {
        let mut g: Vec<usize> = columns.iter().map(|&c| self.columns[c].0).collect();
        g.sort_unstable();
        g.dedup();
        if g.is_empty() {
            g.push(0);
        }
        g
    }

    /// The groups of `columns`, which must have as many records.
    fn common_groups(&self, columns: &[usize]) -> Result<Vec<usize>> {
        let groups = self.groups_of(columns);
        let first = &self.groups[groups[0]];
        for &g in &groups[1..] {
            let other = &self.groups[g];
            if other.cycles != first.cycles {
                return Err(Error::data(format!(
                    "{}: channel groups '{}' ({} samples) and '{}' ({} samples) do not share a clock; read their signals in separate runs",
                    self.file, first.label, first.cycles, other.label, other.cycles
                )));
            }
        }
        Ok(groups)
    }
}

/// A `##CN` block as a channel (`true`: the group's time master), or why it is not a signal.
fn channel(
    blocks: &mut Blocks<'_>,
    cn: &Block,
    name: &str,
    g: &Group,
) -> Result<std::result::Result<(Channel, bool), String>> {
    let (kind, sync, dtype, bit, byte, bits, flags, inval) = (
        cn.u8(0),
        cn.u8(1),
        cn.u8(2),
        u32::from(cn.u8(3)),
        cn.u32(4) as usize,
        cn.u32(8),
        cn.u32(12),
        cn.u32(16),
    );
    let master = matches!(kind, 2 | 3);
    if master && sync != 1 {
        return Ok(
            Err("a master channel of angle, distance or index (frfkit times by a time master)".into()),
        );
    }
    if !matches!(kind, 0 | 2 | 3) {
        return Ok(Err(match kind {
            1 => "variable-length signal data".to_string(),
            4 => "a synchronisation channel".to_string(),
            5 => "a maximum-length data channel".to_string(),
            6 => "a virtual data channel".to_string(),
            k => format!("channel type {k}"),
        }));
    }
    if cn.link(1) != 0 {
        return Ok(Err("a structure or array (its elements are not read)".into()));
    }
    let raw = if kind == 3 {
        Raw::Index
    } else {
        let big = dtype % 2 == 1;
        let raw = match dtype {
            0..=3 if (1..=64).contains(&bits) => Raw::Int { byte, bit, bits, signed: dtype >= 2, big },
            4 | 5 if bit == 0 && (bits == 32 || bits == 64) => Raw::Float { byte, wide: bits == 64, big },
            4 | 5 => return Ok(Err(format!("a float of {bits} bits (frfkit reads 32 and 64)"))),
            0..=3 => return Ok(Err(format!("an integer of {bits} bits"))),
            6..=9 => return Ok(Err("text".into())),
            10..=12 => return Ok(Err("a byte array".into())),
            13 | 14 => return Ok(Err("a CANopen date or time".into())),
            15 | 16 => return Ok(Err("complex".into())),
            d => return Ok(Err(format!("data type {d}"))),
        };
        let end = byte as u64 * 8 + u64::from(bit) + u64::from(bits);
        if end > g.data_bytes as u64 * 8 {
            return Err(blocks.corrupt(format!(
                "channel '{name}' ends at bit {end} of records of {} bytes",
                g.data_bytes
            )));
        }
        raw
    };
    let inval = if flags & 2 == 2 {
        if u64::from(inval) >= g.inval_bytes as u64 * 8 {
            return Err(blocks.corrupt(format!(
                "channel '{name}' has invalidation bit {inval} of {} invalidation bytes",
                g.inval_bytes
            )));
        }
        Some(inval)
    } else {
        None
    };
    if flags & 1 == 1 {
        return Ok(Err("all its values are marked invalid".into()));
    }
    let conv = match cn.link(4) {
        0 => Conv::Identity,
        at => {
            let cc = blocks.block(at, &[b"##CC"], 24 + 8 * 6)?;
            let (t, vals) = (cc.u8(0), cc.u16(6) as usize);
            let p = |k: usize| cc.f64(24 + 8 * k);
            match t {
                0 => Conv::Identity,
                1 if vals >= 2 => Conv::Linear(p(0), p(1)),
                2 if vals >= 6 => Conv::Rational([p(0), p(1), p(2), p(3), p(4), p(5)]),
                1 | 2 => {
                    return Err(
                        blocks.corrupt(format!("channel '{name}' has a conversion with {vals} values"))
                    );
                }
                t => {
                    return Ok(Err(format!(
                        "its conversion is {} (frfkit applies linear and rational conversions)",
                        conversion_name(t)
                    )));
                }
            }
        }
    };
    Ok(Ok((Channel { name: name.to_string(), raw, conv, inval }, master)))
}

/// The records of one channel group, read in order from its data group's fragments.
struct Records<'a> {
    file: &'a str,
    g: &'a Group,
    f: BufReader<File>,
    /// The fragment being read, and the bytes left in it (plain) or its inflated bytes.
    next: usize,
    plain_left: u64,
    inflated: Vec<u8>,
    at: usize,
    /// Record bytes read so far (for messages).
    records: u64,
}

impl<'a> Records<'a> {
    fn new(file: &'a str, path: &Path, g: &'a Group) -> Result<Records<'a>> {
        let f = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
        Ok(Records {
            file,
            g,
            f: BufReader::with_capacity(1 << 20, f),
            next: 0,
            plain_left: 0,
            inflated: Vec::new(),
            at: 0,
            records: 0,
        })
    }

    fn error(&self, why: String) -> Error {
        Error::data(format!(
            "{}: channel group '{}', record {}: {why}",
            self.file,
            self.g.label,
            self.records + 1
        ))
    }

    /// Fill `out` from the data; `false` at the end of the data (before any byte of `out`).
    fn fill(&mut self, out: &mut [u8]) -> Result<bool> {
        let mut done = 0;
        while done < out.len() {
            if self.plain_left > 0 {
                let n = (out.len() - done).min(usize::try_from(self.plain_left).unwrap_or(usize::MAX));
                self.f
                    .read_exact(&mut out[done..done + n])
                    .map_err(|e| self.error(format!("the data cannot be read: {e}")))?;
                self.plain_left -= n as u64;
                done += n;
                continue;
            }
            if self.at < self.inflated.len() {
                let n = (out.len() - done).min(self.inflated.len() - self.at);
                out[done..done + n].copy_from_slice(&self.inflated[self.at..self.at + n]);
                self.at += n;
                done += n;
                continue;
            }
            let Some(&frag) = self.g.fragments.get(self.next) else {
                if done == 0 {
                    return Ok(false);
                }
                return Err(self.error("the data end inside a record (truncated)".into()));
            };
            self.next += 1;
            match frag {
                Fragment::Plain { offset, len } => {
                    self.f.seek(SeekFrom::Start(offset)).map_err(|e| self.error(format!("seek: {e}")))?;
                    self.plain_left = len;
                }
                Fragment::Zipped { offset, len, transposed, inflated } => {
                    self.f.seek(SeekFrom::Start(offset)).map_err(|e| self.error(format!("seek: {e}")))?;
                    let mut z = flate2::read::ZlibDecoder::new((&mut self.f).take(len));
                    let mut buf = Vec::with_capacity(inflated as usize);
                    (&mut z).take(inflated + 1).read_to_end(&mut buf).map_err(|e| {
                        self.error(format!("the ##DZ block at byte {} does not inflate: {e}", offset - 48))
                    })?;
                    if buf.len() as u64 != inflated {
                        return Err(self.error(format!(
                            "the ##DZ block at byte {} inflates to {} bytes, not the {inflated} it states",
                            offset - 48,
                            buf.len()
                        )));
                    }
                    if let Some(cols) = transposed {
                        buf = untranspose(&buf, cols as usize);
                    }
                    self.inflated = buf;
                    self.at = 0;
                }
            }
        }
        Ok(true)
    }

    /// The next record of the group into `record` (its data and invalidation bytes), skipping
    /// the records of the other groups of an unsorted data group; `false` at the end.
    fn next_record(&mut self, record: &mut [u8]) -> Result<bool> {
        let g = self.g;
        if g.id_bytes == 0 {
            let more = self.fill(record)?;
            self.records += u64::from(more);
            return Ok(more);
        }
        let mut id = [0u8; 8];
        let mut skip = Vec::new();
        loop {
            if !self.fill(&mut id[..g.id_bytes as usize])? {
                return Ok(false);
            }
            let rid = u64::from_le_bytes(id);
            if rid == g.record_id {
                if !self.fill(record)? {
                    return Err(self.error("the data end inside a record (truncated)".into()));
                }
                self.records += 1;
                return Ok(true);
            }
            let size = match g.others.iter().find(|(r, _)| *r == rid) {
                Some((_, Some(n))) => *n,
                Some((_, None)) => {
                    let mut len = [0u8; 4];
                    if !self.fill(&mut len)? {
                        return Err(self.error("the data end inside a record (truncated)".into()));
                    }
                    u32::from_le_bytes(len) as usize
                }
                None => {
                    return Err(self.error(format!(
                        "a record of id {rid}, which no channel group of the data group has"
                    )));
                }
            };
            // skipped in pieces: a length read from the file is not allocated at once
            let mut left = size;
            while left > 0 {
                let n = left.min(1 << 16);
                skip.resize(n, 0);
                if !self.fill(&mut skip)? {
                    return Err(self.error("the data end inside a record (truncated)".into()));
                }
                left -= n;
            }
        }
    }
}

/// Bytes stored transposed in rows of `cols` (`dz_zip_type` 1) back in record order: the first
/// `rows·cols` bytes were written column by column, the rest as they are.
fn untranspose(b: &[u8], cols: usize) -> Vec<u8> {
    let rows = b.len() / cols;
    let mut out = vec![0u8; b.len()];
    for c in 0..cols {
        for r in 0..rows {
            out[r * cols + c] = b[c * rows + r];
        }
    }
    out[rows * cols..].copy_from_slice(&b[rows * cols..]);
    out
}

impl ExperimentSource for MdfSource {
    fn set_clock(&mut self, policy: super::experiment::ClockPolicy) {
        self.clock = policy;
    }
    fn path(&self) -> &Path {
        &self.path
    }

    fn names(&self) -> &[String] {
        &self.names
    }

    fn missing_note(&self, name: &str) -> String {
        match self.skipped.iter().find(|(n, _)| n == name) {
            Some((_, why)) => format!("; channel '{name}' is not a signal: {why}"),
            None if self.groups.iter().any(|g| g.master.as_ref().is_some_and(|m| m.name == name)) => {
                format!("; '{name}' is a master (time) channel")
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
        let groups = self.common_groups(columns)?;
        let mut readers = Vec::with_capacity(groups.len());
        for &g in &groups {
            readers.push(Records::new(&self.file, &self.path, &self.groups[g])?);
        }
        let mut records: Vec<Vec<u8>> = groups
            .iter()
            .map(|&g| vec![0u8; self.groups[g].data_bytes + self.groups[g].inval_bytes])
            .collect();
        let timed = groups.iter().all(|&g| self.groups[g].master.is_some());
        let lead = &self.groups[groups[0]];
        let time_name = lead.master.as_ref().map_or("t", |m| m.name.as_str()).to_string();
        let mut clock = Clock::new(self.clock);
        let mut row = vec![0.0; columns.len()];
        let slot: Vec<(usize, usize)> = columns
            .iter()
            .map(|&c| {
                (groups.iter().position(|&g| g == self.columns[c].0).expect("its group"), self.columns[c].1)
            })
            .collect();
        for k in 0..lead.cycles {
            for (r, rec) in readers.iter_mut().zip(&mut records) {
                if !r.next_record(rec)? {
                    return Err(r.error(format!(
                        "the data end after {k} of the {} records the channel group states (truncated?)",
                        lead.cycles
                    )));
                }
            }
            let sample = k + 1;
            if timed {
                let mut t0 = None;
                for (gi, &g) in groups.iter().enumerate() {
                    let grp = &self.groups[g];
                    let m = grp.master.as_ref().expect("timed");
                    let at = |why: String| {
                        Error::data(format!("{}: channel '{}', sample {sample}: {why}", self.file, m.name))
                    };
                    let t = m
                        .value(&records[gi], grp.data_bytes, k)
                        .ok_or_else(|| at("marked invalid".into()))?;
                    if !t.is_finite() {
                        return Err(at(format!("time {t} is not a finite number")));
                    }
                    match t0 {
                        None => {
                            clock.tick(t).map_err(|f| f.at(at))?;
                            t0 = Some(t);
                        }
                        Some(lead_t) => {
                            let period = if k == 0 { f64::INFINITY } else { (t - clock.t0) / k as f64 };
                            if (t - lead_t).abs() > 0.01 * period.abs() {
                                return Err(at(format!(
                                    "t = {t} s in group '{}' but {lead_t} s in group '{}': the groups do not share a clock; read their signals in separate runs",
                                    grp.label, lead.label
                                )));
                            }
                        }
                    }
                }
            }
            clock.rows += 1;
            for ((x, &(gi, ci)), &c) in row.iter_mut().zip(&slot).zip(columns) {
                let grp = &self.groups[groups[gi]];
                let ch = &grp.channels[ci];
                let v = ch.value(&records[gi], grp.data_bytes, k).ok_or_else(|| {
                    Error::data(format!(
                        "{}: channel '{}', sample {sample}: marked invalid",
                        self.file, self.names[c]
                    ))
                })?;
                if let Some(why) = crate::limits::sample_fault(v) {
                    return Err(Error::data(format!(
                        "{}: channel '{}', sample {sample}: {why}",
                        self.file, self.names[c]
                    )));
                }
                *x = v;
            }
            sink(&row)?;
        }
        Ok(Timing {
            rows: clock.rows,
            fs_hz: clock.rate(&self.file, &time_name, timed, fs_hz)?,
            t0: clock.t0,
        })
    }

    fn count_rows(&mut self, columns: &[usize], _fs_hz: Option<f64>) -> Result<usize> {
        let groups = self.common_groups(columns)?;
        usize::try_from(self.groups[groups[0]].cycles)
            .map_err(|_| Error::data(format!("{}: too many records", self.file)))
    }

    fn rows_without_reading(&mut self, columns: &[usize], _fs_hz: Option<f64>) -> Option<usize> {
        let groups = self.common_groups(columns).ok()?;
        usize::try_from(self.groups[groups[0]].cycles).ok()
    }

    fn restart(&mut self) -> Result<()> {
        Ok(()) // every stream opens its own readers at the first record
    }

    fn sample_rate_hint(&mut self) -> Option<f64> {
        let g = self.groups.first()?;
        let m = g.master.as_ref()?;
        let mut r = Records::new(&self.file, &self.path, g).ok()?;
        let mut rec = vec![0u8; g.data_bytes + g.inval_bytes];
        let mut t = [0.0; 2];
        for (k, slot) in t.iter_mut().enumerate() {
            if !r.next_record(&mut rec).ok()? {
                return None;
            }
            *slot = m.value(&rec, g.data_bytes, k as u64)?;
        }
        let fs = super::experiment::snap_rate(1.0 / (t[1] - t[0]));
        (fs.is_finite() && fs > 0.0).then_some(fs)
    }

    fn sha256_hex(&mut self) -> Result<String> {
        super::sha256_file(&self.path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> PathBuf {
        crate::testutil::repo().join("fixtures/mdf").join(name)
    }

    fn all_rows(src: &mut MdfSource, names: &[&str]) -> (Vec<Vec<f64>>, Timing) {
        let idx: Vec<usize> = names.iter().map(|n| src.column_index(n).unwrap()).collect();
        let mut out = Vec::new();
        let timing = src
            .stream(&idx, None, &mut |r| {
                out.push(r.to_vec());
                Ok(())
            })
            .unwrap();
        (out, timing)
    }

    #[test]
    fn conversions_give_the_physical_values_asammdf_reads() {
        // fixtures/mdf/write_fixture.py: int16 counts through linear and rational conversions,
        // uint32 with an offset, float32, big-endian int16 and float64; the CSV holds what asammdf reads back (shortest repr)
        let mut src = MdfSource::open(&fixture("second-order-conversions.mf4")).unwrap();
        let text = std::fs::read_to_string(fixture("second-order-conversions.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header, ["t", "u", "y", "y_rational", "u_u32", "y_f32", "u_be", "y_be"]);
        let (rows, timing) = all_rows(&mut src, &header[1..]);
        assert_eq!((rows.len(), timing.fs_hz, timing.t0), (2000, 50.0, 0.0));
        for (k, (line, row)) in lines.zip(&rows).enumerate() {
            let want: Vec<f64> = line.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            for (j, (w, g)) in want.iter().zip(row).enumerate() {
                assert_eq!(w.to_bits(), g.to_bits(), "row {k}, {}: asammdf {w}, frfkit {g}", header[j + 1]);
            }
        }
    }

    #[test]
    fn integers_at_any_bit_offset_and_byte_order_and_invalidation_bits() {
        let int = |byte, bit, bits, signed, big| Channel {
            name: "x".into(),
            raw: Raw::Int { byte, bit, bits, signed, big },
            conv: Conv::Identity,
            inval: None,
        };
        // a 12-bit field at bit 4 of byte 1: the two bytes 1..3 hold it, shifted by 4
        let mut rec = [0u8; 6];
        let v: u32 = 0xABC;
        let word = v << 4;
        rec[1..4].copy_from_slice(&word.to_le_bytes()[..3]);
        assert_eq!(int(1, 4, 12, false, false).value(&rec, 6, 0), Some(f64::from(0xABC)));
        assert_eq!(int(1, 4, 12, true, false).value(&rec, 6, 0), Some(f64::from(0xABC) - 4096.0));
        let mut be = [0u8; 6];
        be[1..3].copy_from_slice(&(word as u16).to_be_bytes());
        assert_eq!(int(1, 4, 12, false, true).value(&be, 6, 0), Some(f64::from(0xABC)));
        // 64-bit values, one at a bit offset (9 bytes)
        let mut wide = [0u8; 9];
        wide[..8].copy_from_slice(&(-5i64).to_le_bytes());
        assert_eq!(int(0, 0, 64, true, false).value(&wide, 9, 0), Some(-5.0));
        assert_eq!(int(0, 0, 64, false, false).value(&wide, 9, 0), Some(u64::MAX as f64));
        let shifted = ((1u128 << 63 | 3) << 3).to_le_bytes();
        assert_eq!(int(0, 3, 64, false, false).value(&shifted[..9], 9, 0), Some((1u64 << 63 | 3) as f64));
        // a float, big-endian, through a linear conversion; the invalidation bit after the data
        let mut f = Channel {
            name: "f".into(),
            raw: Raw::Float { byte: 0, wide: true, big: true },
            conv: Conv::Linear(1.0, 2.0),
            inval: Some(9),
        };
        let mut rec = [0u8; 10];
        rec[..8].copy_from_slice(&1.25f64.to_be_bytes());
        assert_eq!(f.value(&rec, 8, 0), Some(3.5));
        rec[9] = 0b10;
        assert_eq!(f.value(&rec, 8, 0), None);
        f.inval = Some(8);
        assert_eq!(f.value(&rec, 8, 0), Some(3.5));
        // a virtual master: the record index through its conversion
        let t = Channel { name: "t".into(), raw: Raw::Index, conv: Conv::Linear(0.5, 0.001), inval: None };
        assert_eq!(t.value(&[], 0, 2000), Some(2.5));
    }

    #[test]
    fn transposed_bytes_return_to_record_order() {
        // 3 records of 4 bytes stored column by column, and 2 bytes left over as they are
        let records: Vec<u8> = (0..14).collect();
        let mut stored = Vec::new();
        for c in 0..4 {
            for r in 0..3 {
                stored.push(records[r * 4 + c]);
            }
        }
        stored.extend([12, 13]);
        assert_eq!(untranspose(&stored, 4), records);
    }

    #[test]
    fn the_plain_and_compressed_fixtures_hold_the_same_records() {
        let (plain, _) =
            all_rows(&mut MdfSource::open(&fixture("second-order.mf4")).unwrap(), &["r1", "u", "y"]);
        for name in [
            "second-order-deflate.mf4",
            "second-order-transposed.mf4",
            "second-order-fragmented.mf4",
            "second-order-groups.mf4",
        ] {
            let (rows, timing) = all_rows(&mut MdfSource::open(&fixture(name)).unwrap(), &["r1", "u", "y"]);
            assert_eq!(rows, plain, "{name}");
            assert_eq!(timing.fs_hz, 50.0);
        }
    }
}
