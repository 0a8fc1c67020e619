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

#[doc(hidden)]
pub mod blocks;
#[doc(hidden)]
pub mod records;

use super::source::{Clock, ExperimentSource, Timing, check_rate};
use crate::error::{Error, Result};
use blocks::*;
use records::*;
use std::collections::BTreeSet;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// The largest `##DZ` block inflated (recorders and asammdf write blocks of at most 4 MiB).
pub const MAX_DZ_BYTES: u64 = 64 << 20;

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
    clock: super::source::ClockPolicy,
}

/// The 64-byte identification: a finalised MDF 4 file (MDF 3 and unfinalised files are
/// refused with what to do).
fn check_identification(f: &mut BufReader<File>, size: u64) -> std::result::Result<(), String> {
    let mut id = [0u8; 64];
    if size < 64 || f.read_exact(&mut id).is_err() {
        return Err("not an MDF file (shorter than its 64-byte identification)".into());
    }
    let unfinalised = "unfinalised MDF file (the recorder did not close it); finalise it with the recorder's tool or asammdf, MDF(file).save(...)";
    if &id[..7] == b"UnFinMF" {
        return Err(unfinalised.into());
    }
    if &id[..3] != b"MDF" {
        return Err("not an MDF file (no 'MDF' identification)".into());
    }
    let version = u16::from_le_bytes([id[28], id[29]]);
    if version < 400 {
        return Err(format!(
            "MDF version {version} (MDF 3); frfkit reads MDF 4: convert it with asammdf, MDF(file).convert('4.10').save(...)"
        ));
    }
    if &id[..8] != b"MDF     " || u16::from_le_bytes([id[60], id[61]]) != 0 {
        return Err(unfinalised.into());
    }
    Ok(())
}

/// Data group `i`: its channel groups with readable channels go to `groups`, channels that
/// cannot be read to `skipped` with the reason.
fn data_group(
    blocks: &mut Blocks<'_>,
    i: usize,
    dg: &Block,
    groups: &mut Vec<Group>,
    skipped: &mut Vec<(String, String)>,
) -> Result<()> {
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
        return Err(
            blocks.corrupt(format!("data group {i} holds {} channel groups without record ids", cgs.len()))
        );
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
        check_record_count(blocks, &g, &fragments)?;
        let cns = blocks.list(cg.link(1), &[b"##CN"], 0, 72)?;
        for cn in &cns {
            let name = blocks.text(cn.link(2))?;
            match channel(blocks, cn, &name, &g)? {
                Ok((ch, true)) => g.master = Some(ch),
                Ok((ch, false)) => g.channels.push(ch),
                // a time master that cannot be read (e.g. 0 bits) is not "no master":
                // the record's timing could not be checked
                Err(why) if cn.u8(0) == 2 && cn.u8(1) == 1 => {
                    return Err(Error::data(format!(
                        "{}: channel group '{}': its time master channel '{name}' cannot be read ({why}): the record's timing cannot be checked",
                        blocks.file, g.label
                    )));
                }
                Err(why) => skipped.push((name, why)),
            }
        }
        if !g.channels.is_empty() {
            groups.push(g);
        }
    }
    Ok(())
}

/// A channel group's record size within limits, and its record count within what its data hold.
fn check_record_count(blocks: &Blocks<'_>, g: &Group, fragments: &[Fragment]) -> Result<()> {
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
        return Err(
            blocks.corrupt(format!("channel group '{}' states {} records of 0 bytes", g.label, g.cycles))
        );
    }
    // an unsorted group's records take their id bytes too: at most this many fit
    let each = record + u64::from(g.id_bytes);
    if g.cycles.checked_mul(each).is_none_or(|n| n > stored) {
        return Err(Error::data(format!(
            "{}: channel group '{}' states {} records of {record} bytes, but its data hold {} (truncated?)",
            blocks.file,
            g.label,
            g.cycles,
            stored / each.max(1)
        )));
    }
    Ok(())
}

/// Column names: plain, or `group.name` where a name is in more than one group (a name twice
/// in one group is read as it is); with the (group, channel) of each.
fn column_names(groups: &[Group]) -> (Vec<String>, Vec<(usize, usize)>) {
    let mut names = Vec::new();
    let mut columns = Vec::new();
    let mut groups_of: std::collections::BTreeMap<&str, BTreeSet<usize>> = std::collections::BTreeMap::new();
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
    (names, columns)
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
        check_identification(&mut f, size).map_err(|why| Error::data(format!("{file}: {why}")))?;
        let mut blocks = Blocks { f, size, file: &file, read: 0 };
        let hd = blocks.block(64, &[b"##HD"], 0)?;
        let dgs = blocks.list(hd.link(0), &[b"##DG"], 0, 8)?;
        let mut groups = Vec::new();
        let mut skipped = Vec::new();
        for (i, dg) in dgs.iter().enumerate() {
            data_group(&mut blocks, i, dg, &mut groups, &mut skipped)?;
        }
        let (names, columns) = column_names(&groups);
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
            clock: super::source::ClockPolicy::default(),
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

impl ExperimentSource for MdfSource {
    fn set_clock(&mut self, policy: super::source::ClockPolicy) {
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
        let fs = super::source::snap_rate(1.0 / (t[1] - t[0]));
        (fs.is_finite() && fs > 0.0).then_some(fs)
    }

    fn sha256_hex(&mut self) -> Result<String> {
        super::sha256_file(&self.path)
    }
}
