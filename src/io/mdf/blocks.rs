//! The blocks of an MDF4 file: the bounded block reader (every length and link checked against
//! the file), channel groups, channels and their conversions.

use super::*;

/// The largest record a channel group may state (recorders write records of bytes to kilobytes).
pub(super) const MAX_RECORD: u64 = 1 << 24;

/// Links a block may have (a data list of a 64 GiB recording in 4 MiB blocks has 16 384).
pub(super) const MAX_LINKS: u64 = 1 << 20;

/// Bytes of a name or unit read from a `##TX` block.
pub(super) const MAX_TEXT: u64 = 4096;

/// A block: its id, links and data (up to what was asked), and its stated length.
pub(super) struct Block {
    pub(super) id: [u8; 4],
    pub(super) length: u64,
    pub(super) links: Vec<u64>,
    pub(super) data: Vec<u8>,
}

impl Block {
    pub(super) fn link(&self, k: usize) -> u64 {
        self.links.get(k).copied().unwrap_or(0)
    }
    pub(super) fn u8(&self, at: usize) -> u8 {
        self.data.get(at).copied().unwrap_or(0)
    }
    pub(super) fn u16(&self, at: usize) -> u16 {
        self.data.get(at..at + 2).map_or(0, |b| u16::from_le_bytes([b[0], b[1]]))
    }
    pub(super) fn u32(&self, at: usize) -> u32 {
        self.data.get(at..at + 4).map_or(0, |b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    pub(super) fn u64(&self, at: usize) -> u64 {
        self.data.get(at..at + 8).map_or(0, |b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    pub(super) fn f64(&self, at: usize) -> f64 {
        f64::from_bits(self.u64(at))
    }
    pub fn name(&self) -> String {
        String::from_utf8_lossy(&self.id).into_owned()
    }
}

/// A channel conversion to physical values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Conv {
    Identity,
    /// `P1 + P2·x`.
    Linear(f64, f64),
    /// `(P1·x² + P2·x + P3) / (P4·x² + P5·x + P6)`.
    Rational([f64; 6]),
}

impl Conv {
    pub(super) fn apply(self, x: f64) -> f64 {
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
pub enum Raw {
    /// An integer of `bits` bits at `byte`·8 + `bit`, signed or not, big-endian or not.
    Int { byte: usize, bit: u32, bits: u32, signed: bool, big: bool },
    /// An IEEE float of 4 or 8 bytes.
    Float { byte: usize, wide: bool, big: bool },
    /// The record index (a virtual master channel).
    Index,
}

/// A channel read as numbers.
#[derive(Debug, Clone)]
pub struct Channel {
    pub name: String,
    pub raw: Raw,
    pub conv: Conv,
    /// Its invalidation bit (bit position in the invalidation bytes), if it has one.
    pub inval: Option<u32>,
}

impl Channel {
    /// The physical value in `record` (data bytes then invalidation bytes) number `index`;
    /// `None` when the invalidation bit marks it invalid.
    pub fn value(&self, record: &[u8], data_bytes: usize, index: u64) -> Option<f64> {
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
pub(super) enum Fragment {
    Plain { offset: u64, len: u64 },
    Zipped { offset: u64, len: u64, transposed: Option<u32>, inflated: u64 },
}

/// A channel group read.
#[derive(Debug)]
pub(super) struct Group {
    /// Its label in messages and ambiguous names: acquisition name, else `DG<i>`.
    pub(super) label: String,
    pub(super) fragments: Vec<Fragment>,
    /// Record id bytes of the data group (0: sorted).
    pub(super) id_bytes: u8,
    pub(super) record_id: u64,
    /// The other channel groups of an unsorted data group: record id → record size
    /// (`None`: variable-length signal data, a `u32` length then the bytes).
    pub(super) others: Vec<(u64, Option<usize>)>,
    pub(super) data_bytes: usize,
    pub(super) inval_bytes: usize,
    pub(super) cycles: u64,
    pub(super) master: Option<Channel>,
    pub(super) channels: Vec<Channel>,
}

/// Reads blocks of one file, every offset and length checked against its size.
pub(super) struct Blocks<'a> {
    pub(super) f: BufReader<File>,
    pub(super) size: u64,
    pub(super) file: &'a str,
    /// Blocks read (bounds the walk of a hostile file).
    pub(super) read: u64,
}

impl Blocks<'_> {
    pub(super) fn corrupt(&self, what: String) -> Error {
        Error::data(format!("{}: corrupt MDF: {what}", self.file))
    }

    /// The block at `offset`, which must be one of `ids`, with at most `max_data` bytes of its
    /// data read.
    pub(super) fn block(&mut self, offset: u64, ids: &[&[u8; 4]], max_data: u64) -> Result<Block> {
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
    pub(super) fn text(&mut self, offset: u64) -> Result<String> {
        if offset == 0 {
            return Ok(String::new());
        }
        let b = self.block(offset, &[b"##TX", b"##MD"], MAX_TEXT)?;
        let end = b.data.iter().position(|&c| c == 0).unwrap_or(b.data.len());
        Ok(String::from_utf8_lossy(&b.data[..end]).trim().to_string())
    }

    /// The blocks of a linked list starting at `first`, following link `next`.
    pub(super) fn list(
        &mut self,
        first: u64,
        ids: &[&[u8; 4]],
        next: usize,
        max_data: u64,
    ) -> Result<Vec<Block>> {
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
    pub(super) fn fragments(&mut self, at: u64, out: &mut Vec<Fragment>) -> Result<()> {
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
    pub(super) fn leaf(&mut self, at: u64, b: &Block, out: &mut Vec<Fragment>) -> Result<()> {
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
pub(super) fn conversion_name(t: u8) -> &'static str {
    match t {
        3 => "an algebraic formula",
        4 | 5 => "a value table",
        6 => "a value range table",
        7..=10 => "a conversion to text",
        11 => "a bit field to text",
        _ => "an unknown type",
    }
}

/// A `##CN` block as a channel (`true`: the group's time master), or why it is not a signal.
pub(super) fn channel(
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
