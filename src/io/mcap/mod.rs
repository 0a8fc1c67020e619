//! MCAP experiment logs ([mcap.dev](https://mcap.dev/spec)) behind the same
//! [`ExperimentSource`] interface as CSV.
//!
//! **Columns.** Channels of three message encodings are read. `json`: every numeric leaf of a
//! message becomes a column named `topic.field` (nested objects add `.sub`; strings, booleans
//! and arrays are ignored), e.g. `rig.u` or `sensors.y.value`. `cdr` with a `ros2msg` schema
//! (ROS 2, module `ros2`) and `protobuf` with a FileDescriptorSet schema (module `protobuf`):
//! the numbers of a message in schema order, with array elements `.0`, `.1`, … (module
//! `leaves`), e.g. `/joint_states.position.1`. Channels frfkit cannot read (another encoding, a
//! schema it cannot use) are skipped with the reason (a camera channel in the same log does not
//! stop a run); asking for a column that is not there names them and why.
//!
//! **Time.** Samples are timed by the message log time (ns), or by a field of every message
//! ([`McapSource::open_with`]`(path, Some("stamp"))`, `--mcap-time stamp` on the command line):
//! a number in seconds, or an object `{sec, nanosec}` (ROS 2) / `{seconds, nanos}` (Protobuf's
//! Timestamp) / `{sec, nsec}` (Foxglove) /
//! `{secs, nsecs}` (ROS 1). The time field is not a column.
//!
//! **Sample clock.** Each channel that a run reads must be uniformly sampled — every step
//! within ±1 % of the channel's median step (of its first 1024 steps), else the error
//! says whether a sample was dropped (a step ≥ 1.5×), duplicated (≤ 0.5×) or the timing is
//! irregular — and the channels read together must start within 1 % of a period and end with
//! the same number of samples and mean period (1e-6 relative): then row `k` holds every
//! channel's `k`-th message. Channels a run does not read are not checked (a log may hold
//! channels at other rates).
//!
//! **Reading.** Streamed, as CSV is: each run is one pass over the file in order; the chunks
//! that may hold the channels it reads are decompressed, checked and decoded on worker threads
//! (`io::pipeline`) and rows are handed on as soon as every channel has its message, so
//! memory is a few chunks whatever the record length (for channels that interleave, as
//! recorders write them). When the file has a summary with chunk indexes (what the official
//! writers produce), the summary lists the channels and their message counts, the first
//! message of each gives its fields, and only the chunks that hold the channels a run reads
//! are decompressed. Without one (an unfinished recording, a writer without summary), a first
//! pass at open finds the channels, their fields and message counts. Chunks may be
//! uncompressed, zstd or lz4. Messages are read by `mcap::fields` without a value tree where they
//! have the common shape, by `serde_json` otherwise.
//!
//! **Integrity.** Each pass checks the file as it reads it, which also gives its SHA-256: the
//! magic at both ends, every record length within the file size (a chunk's records within
//! the larger of the file size and [`DECOMPRESSED_RECORD_LIMIT`], so no length a file claims
//! is allocated beyond what the input justifies), the CRC of every chunk it decompresses and
//! of the data and summary sections where the writer stored one (a CRC of 0 means none). A
//! damaged chunk is refused naming its byte offset and the channels it holds (a data-section
//! CRC failure is traced to its chunk); a truncated or corrupt file naming the offset where its
//! last complete record ends (and, at the first pass of a file without summary, the last good
//! message). `--mcap-no-crc` ([`McapOptions::skip_crc`]) skips the CRCs only, to read what is
//! left of a log known to be damaged.

mod decode;
mod fields;
mod leaves;
mod merge;
mod protobuf;
mod ros2;
mod scan;

use super::source::{ExperimentSource, Timing};
use crate::error::{Error, Result};
use decode::*;
use leaves::Leaves;
use mcap::records::{Record, op};
use mcap::sans_io::{
    LinearReadEvent, LinearReader, LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions,
};
use merge::*;
pub use scan::DECOMPRESSED_RECORD_LIMIT;
use scan::*;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// How an MCAP log is read, beyond what the file says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct McapOptions {
    /// Time stamps from this message field instead of the log time.
    pub time_field: Option<String>,
    /// Do not check the CRCs of chunks, data and summary sections (for a file known to be
    /// damaged whose data a user still wants; off by default).
    pub skip_crc: bool,
}

/// An MCAP log: its channels, read by streaming passes.
pub struct McapSource {
    path: PathBuf,
    time_field: Option<String>,
    /// The step tolerance and whether the given rate is the clock.
    clock: super::source::ClockPolicy,
    /// Chunk, data- and summary-section CRCs not checked (the user asked).
    skip_crc: bool,
    /// File size in bytes (bounds every length the file claims).
    size: u64,
    /// JSON channels with messages, by channel id.
    channels: Vec<ChannelInfo>,
    /// Every column, in channel order, and the channel (index into `channels`) it belongs to.
    names: Vec<String>,
    owner: Vec<usize>,
    /// Channels skipped for their encoding or schema: (topic, why).
    skipped: Vec<(String, String)>,
    /// The summary of an indexed file (`None`: the file is streamed record by record).
    summary: Option<Box<mcap::Summary>>,
    /// Messages of each channel where known without decoding them (the first pass over a file
    /// without a summary, an indexed file's statistics, or a count made once).
    counts: Vec<Option<usize>>,
    /// Messages of each channel by the summary's statistics: what the file says, checked by
    /// the run that relies on it (a hint, not a count).
    stated: Vec<Option<usize>>,
    /// SHA-256 of the file, from the first pass that read it whole.
    sha256: std::sync::OnceLock<String>,
    /// Chunks decompressed by indexed reads (a test looks).
    chunks_read: AtomicUsize,
    /// The most messages a stream held at once, waiting for the other channels' (a test looks).
    peak_queued: AtomicUsize,
}

impl McapSource {
    /// Open `path`, timed by the log time (module doc).
    ///
    /// # Errors
    /// A file that cannot be opened, is not MCAP, is truncated or damaged, or has no JSON channel.
    pub fn open(path: &Path) -> Result<McapSource> {
        McapSource::open_with(path, None)
    }

    /// Open `path`, timed by the log time or by the message field `time_field` (module doc).
    ///
    /// # Errors
    /// As [`McapSource::open`].
    pub fn open_with(path: &Path, time_field: Option<&str>) -> Result<McapSource> {
        McapSource::open_with_options(
            path,
            &McapOptions { time_field: time_field.map(str::to_string), ..McapOptions::default() },
        )
    }

    /// Open `path` with `options` (module doc).
    ///
    /// # Errors
    /// As [`McapSource::open`].
    pub fn open_with_options(path: &Path, options: &McapOptions) -> Result<McapSource> {
        let p = path.display();
        super::note_input(path);
        let mut file = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
        let size = file.metadata().map_err(|e| Error::io(path, "read", &e))?.len();
        let mut src = McapSource {
            path: path.to_path_buf(),
            time_field: options.time_field.clone(),
            clock: super::source::ClockPolicy::default(),
            skip_crc: options.skip_crc,
            size,
            channels: Vec::new(),
            names: Vec::new(),
            owner: Vec::new(),
            skipped: Vec::new(),
            summary: None,
            counts: Vec::new(),
            stated: Vec::new(),
            sha256: std::sync::OnceLock::new(),
            chunks_read: AtomicUsize::new(0),
            peak_queued: AtomicUsize::new(0),
        };
        match read_summary(&mut file) {
            // the file's structure (magic, lengths, the data and summary CRCs), hash and the
            // chunks a run reads are checked by each pass over it
            Some(summary) => {
                src.open_indexed(file, summary)?;
            }
            None => src.open_streamed()?,
        }
        if src.channels.is_empty() {
            let skipped = src.skipped();
            return Err(Error::data(if skipped.is_empty() {
                format!("{p}: no channel with numeric fields")
            } else {
                match skipped.as_slice() {
                    [one] => format!("{p}: {one}"),
                    all => format!("{p}: no channel frfkit can read; {}", all.join("; ")),
                }
            }));
        }
        for (k, c) in src.channels.iter().enumerate() {
            src.names.extend(c.fields.iter().cloned());
            src.owner.extend(std::iter::repeat_n(k, c.fields.len()));
        }
        Ok(src)
    }

    /// The error for a pass that stopped: a file that is not MCAP is named with the offset
    /// where its last complete record ends ("after byte N") (and `progress`, what was read before).
    fn failed(&self, f: Fail, progress: &str) -> Error {
        match f {
            Fail::Other(e) => e,
            Fail::Mcap(e, offset) => Error::data(format!(
                "{}: truncated or corrupt MCAP after byte {offset}{progress}: {}",
                self.path.display(),
                describe(&e)
            )),
        }
    }

    /// The first chunk of the file that fails decompression or its CRC (a pass that
    /// decompresses every chunk), named with the channels it holds.
    fn damaged_chunk(&self, summary: &mcap::Summary) -> Option<Fail> {
        let (path, limit) = (&self.path, record_limit(self.size, true));
        let topic =
            |id: &u16| summary.channels.get(id).map_or_else(|| format!("id {id}"), |c| c.topic.clone());
        scan(path, true, &mut |offset, opcode, body| {
            if opcode != op::CHUNK {
                return Ok(());
            }
            let mut seen = BTreeSet::new();
            chunk_records(body, limit, false, &mut |opcode, body| {
                if opcode == op::MESSAGE {
                    seen.insert(message_of(body)?.0);
                }
                Ok(())
            })
            .map_err(|f| chunk_error(path, offset, f, seen.iter().map(topic).collect()))
        })
        .err()
    }

    /// The channels skipped for their encoding or schema, each as "channel 'T' is not read: why".
    fn skipped(&self) -> Vec<String> {
        self.skipped.iter().map(|(t, why)| format!("channel '{t}' is not read: {why}")).collect()
    }

    fn decoder(&self) -> Decoder<'_> {
        Decoder { path: &self.path, time_field: self.time_field.as_deref() }
    }

    /// The fields of every JSON channel from its first message, through the summary; message
    /// counts from its statistics where it has them.
    fn open_indexed(&mut self, mut file: File, summary: mcap::Summary) -> Result<()> {
        let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let ch = &summary.channels[&id];
            let schema = ch.schema.as_deref().map(|s| SchemaRef {
                name: &s.name,
                encoding: &s.encoding,
                data: &s.data,
            });
            let compiled = match self.decoder().compile(&ch.message_encoding, schema) {
                Ok(c) => c,
                Err(why) => {
                    self.skipped.push((ch.topic.clone(), why));
                    continue;
                }
            };
            let mut compiled = Some(compiled);
            let mut first = None;
            indexed_messages(self, &mut file, &summary, &BTreeSet::from([id]), &mut |_, data, log_time| {
                if let Some(c) = compiled.take() {
                    first = Some(self.decoder().channel(id, &ch.topic, c, data, log_time)?);
                }
                Ok(false)
            })?;
            if let Some(info) = first.filter(|c| !c.fields.is_empty()) {
                self.channels.push(info);
            }
        }
        let stats = summary.stats.as_ref();
        self.counts = vec![None; self.channels.len()];
        self.stated = self
            .channels
            .iter()
            .map(|c| {
                stats.and_then(|s| s.channel_message_counts.get(&c.id)).and_then(|&n| usize::try_from(n).ok())
            })
            .collect();
        self.summary = Some(Box::new(summary));
        Ok(())
    }

    /// A file without a summary: one pass over it (checked, hashed, chunks decompressed) finds
    /// the channels, the fields of each JSON channel's first message and the messages per channel.
    fn open_streamed(&mut self) -> Result<()> {
        let mut stream = Stream {
            decoder: Decoder { path: &self.path, time_field: self.time_field.as_deref() },
            known: BTreeMap::new(),
            schemas: BTreeMap::new(),
            found: Vec::new(),
            skipped: Vec::new(),
            rejected: BTreeSet::new(),
            count: 0,
            last_time: None,
        };
        let (path, limit, skip_crc) = (&self.path, record_limit(self.size, true), self.skip_crc);
        let result = scan(path, skip_crc, &mut |offset, opcode, body| {
            if opcode != op::CHUNK {
                return stream.record(opcode, body, &mut BTreeSet::new());
            }
            let mut seen = BTreeSet::new();
            chunk_records(body, limit, skip_crc, &mut |opcode, body| stream.record(opcode, body, &mut seen))
                .map_err(|f| chunk_error(path, offset, f, seen.iter().map(|id| stream.topic(*id)).collect()))
        });
        let progress = format!(
            " ({} good message(s){})",
            stream.count,
            stream.last_time.map_or(String::new(), |t| format!(", the last at log time {t} ns"))
        );
        let Stream { mut found, skipped, .. } = stream;
        let _ = self.sha256.set(result.map_err(|f| self.failed(f, &progress))?);
        self.skipped = skipped;
        found.retain(|(_, info, _)| !info.fields.is_empty());
        found.sort_by_key(|(id, _, _)| *id);
        for (_, info, n) in found {
            self.channels.push(info);
            self.counts.push(Some(n));
            self.stated.push(Some(n));
        }
        Ok(())
    }

    /// The channels (ascending) holding `columns`; the first channel for none.
    fn channels_of(&self, columns: &[usize]) -> Vec<usize> {
        let mut wanted: Vec<usize> = columns.iter().map(|&c| self.owner[c]).collect();
        wanted.sort_unstable();
        wanted.dedup();
        if wanted.is_empty() {
            wanted.push(0);
        }
        wanted
    }

    /// One pass over the messages of channels `wanted` (indices into `channels`): the file is
    /// read once in order (checked and hashed as it goes), the chunks that may hold a wanted
    /// channel (by the index when there is one) are decompressed, checked and decoded on worker
    /// threads, and `consume` gets each chunk's [`Batch`] in file order. With `count_only` the
    /// messages are counted, not decoded.
    fn pass(
        &self,
        wanted: &[usize],
        count_only: bool,
        consume: &mut dyn FnMut(Batch) -> Result<()>,
    ) -> Result<()> {
        let ids: Vec<u16> = wanted.iter().map(|&k| self.channels[k].id).collect();
        let work = |job: Job| self.decode_job(job, wanted, &ids, count_only);
        let what = self.path.display().to_string();
        let index = match &self.summary {
            Some(summary) => Some(self.wanted_chunks(summary, &ids.iter().copied().collect())?),
            None => None,
        };
        super::pipeline::ordered(&what, |send| self.records(index, send), work, consume)
    }

    /// The chunks of the index that may hold channels `ids`: start offset → (length, the
    /// channels the index says they hold); every one must lie within the file.
    fn wanted_chunks(
        &self,
        summary: &mcap::Summary,
        ids: &BTreeSet<u16>,
    ) -> Result<BTreeMap<u64, (u64, Vec<u16>)>> {
        let mut out = BTreeMap::new();
        for c in index_of(summary, ids) {
            let (start, len) = (c.chunk_start_offset, c.chunk_length);
            let inside = start.checked_add(len).is_some_and(|end| end <= self.size);
            if len < 9 || !inside {
                return Err(Error::data(format!(
                    "{}: corrupt MCAP: the chunk index points to {len} bytes at byte {start}, outside the file ({} bytes)",
                    self.path.display(),
                    self.size
                )));
            }
            out.insert(start, (len, c.message_index_offsets.keys().copied().collect()));
        }
        Ok(out)
    }

    /// Every record of the file in order, as jobs: the chunks in `index` (every chunk without
    /// one), and without an index the messages between chunks in jobs of up to 1 MiB. The
    /// file's hash is kept; a chunk the index names but the file does not hold is refused.
    fn records(
        &self,
        mut index: Option<BTreeMap<u64, (u64, Vec<u16>)>>,
        send: &mut dyn FnMut(Job) -> bool,
    ) -> Result<()> {
        const LOOSE: usize = 1 << 20;
        let (mut loose, mut bytes, mut stopped) = (Vec::new(), 0usize, false);
        let result = scan(&self.path, self.skip_crc, &mut |offset, opcode, body| {
            if opcode == op::MESSAGE && index.is_none() {
                loose.push(body.to_vec());
                bytes += body.len();
                if bytes > LOOSE {
                    stopped = !send(Job::Loose(std::mem::take(&mut loose)));
                    bytes = 0;
                }
            } else if opcode == op::CHUNK {
                if !loose.is_empty() {
                    stopped = !send(Job::Loose(std::mem::take(&mut loose)));
                    bytes = 0;
                }
                // only a chunk record at the offset and of the length the index names
                let held = match &mut index {
                    None => Some(Vec::new()),
                    Some(ix) => match ix.get(&offset) {
                        Some((len, _)) if *len == body.len() as u64 + 9 => ix.remove(&offset).map(|(_, h)| h),
                        _ => None,
                    },
                };
                if let Some(held) = held.filter(|_| !stopped) {
                    self.chunks_read.fetch_add(1, Ordering::Relaxed);
                    stopped = !send(Job::Chunk { offset, data: body.to_vec(), held });
                }
            }
            if stopped { Err(Fail::Other(Error::data("stopped"))) } else { Ok(()) }
        });
        if stopped {
            return Ok(()); // the consumer stopped: its error is the one reported
        }
        match result {
            Ok(sha) => {
                let _ = self.sha256.set(sha);
            }
            // damaged: every chunk checked to name the one that is (the data section's CRC
            // covers them all)
            Err(f) => {
                // (not when CRCs are skipped: then the failure is not a CRC's, and no chunk is
                // blamed for a CRC the user asked not to check)
                let named = if self.skip_crc {
                    None
                } else {
                    self.summary.as_ref().and_then(|s| self.damaged_chunk(s))
                };
                return Err(self.failed(named.unwrap_or(f), ""));
            }
        }
        if let Some((start, (len, _))) = index.and_then(|ix| ix.into_iter().next()) {
            return Err(not_a_chunk(&self.path, start, len));
        }
        if !loose.is_empty() {
            send(Job::Loose(loose));
        }
        Ok(())
    }

    /// Decompress, check and decode one job (on a worker thread).
    fn decode_job(&self, job: Job, wanted: &[usize], ids: &[u16], count_only: bool) -> Result<Batch> {
        let mut batch = Batch {
            times: vec![Vec::new(); wanted.len()],
            values: vec![Vec::new(); wanted.len()],
            counts: vec![0; wanted.len()],
            late: None,
        };
        let decoder = self.decoder();
        let mut seen = BTreeSet::new();
        let mut on = |opcode: u8, body: &[u8]| -> std::result::Result<(), Fail> {
            if opcode != op::MESSAGE {
                return Ok(());
            }
            let (id, log_time, data) = message_of(body)?;
            seen.insert(id);
            let Some(j) = ids.iter().position(|&i| i == id) else { return Ok(()) };
            batch.counts[j] += 1;
            if count_only {
                return Ok(());
            }
            match decoder.decode(&self.channels[wanted[j]], &data, log_time, &mut batch.values[j]) {
                Ok(t) => {
                    batch.times[j].push(t);
                    Ok(())
                }
                Err(word) => {
                    batch.late = Some((j, batch.counts[j] - 1, word));
                    Err(Fail::Other(Error::data("a message could not be decoded")))
                }
            }
        };
        let walked = match &job {
            Job::Chunk { data, .. } => {
                chunk_records(&data[..], record_limit(self.size, true), self.skip_crc, &mut on)
            }
            Job::Loose(messages) => messages.iter().try_for_each(|m| on(op::MESSAGE, m)),
        };
        if let Err(f) = walked {
            if let (Fail::Other(_), Some(_)) = (&f, &batch.late) {
                return Ok(batch); // the consumer words the error with the message's number
            }
            let f = match job {
                Job::Chunk { offset, held, .. } => {
                    let topic = |id: &u16| {
                        self.summary
                            .as_ref()
                            .and_then(|s| s.channels.get(id).map(|c| c.topic.clone()))
                            .or_else(|| self.channels.iter().find(|c| c.id == *id).map(|c| c.topic.clone()))
                            .unwrap_or_else(|| format!("id {id}"))
                    };
                    let held: BTreeSet<u16> = held.into_iter().chain(seen.iter().copied()).collect();
                    chunk_error(&self.path, offset, f, held.iter().map(topic).collect())
                }
                Job::Loose(_) => f,
            };
            return Err(self.failed(f, ""));
        }
        Ok(batch)
    }
}

impl ExperimentSource for McapSource {
    fn path(&self) -> &Path {
        &self.path
    }
    fn names(&self) -> &[String] {
        &self.names
    }
    /// The skipped channel the name is in (`camera.y` of channel `camera`) and why.
    fn missing_note(&self, name: &str) -> String {
        self.skipped
            .iter()
            .filter(|(t, _)| name == t || name.strip_prefix(t.as_str()).is_some_and(|r| r.starts_with('.')))
            .map(|(t, why)| format!("; channel '{t}' is not read: {why}"))
            .collect()
    }
    fn set_clock(&mut self, policy: super::source::ClockPolicy) {
        self.clock = policy;
    }
    fn has_time_stamps(&mut self) -> bool {
        // every message has a log time (or the time field, checked at open)
        true
    }
    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing> {
        let wanted = self.channels_of(columns);
        // (position in `wanted`, field index) of every requested column
        let at: Vec<(usize, usize)> = columns
            .iter()
            .map(|&c| {
                let k = self.owner[c];
                let j = wanted.iter().position(|&w| w == k).expect("owner is wanted");
                let f = self.channels[k].fields.iter().position(|f| *f == self.names[c]).expect("own field");
                (j, f)
            })
            .collect();
        let lanes = wanted
            .iter()
            .map(|&k| Lane {
                topic: self.channels[k].topic.clone(),
                tolerance: if self.clock.given_rate { f64::INFINITY } else { self.clock.tolerance },
                by_log_time: self.time_field.is_none(),
                width: self.channels[k].fields.len(),
                times: VecDeque::new(),
                values: VecDeque::new(),
                received: 0,
                head: Vec::new(),
                median: None,
                first: 0,
                last: 0,
            })
            .collect();
        let path = self.path.display().to_string();
        let mut merge = Merge { path, lanes, row: vec![0.0; at.len()], at, rows: 0, peak: 0, sink };
        self.pass(&wanted, false, &mut |batch| merge.add(batch))?;
        let dt = merge.finish()?;
        self.peak_queued.fetch_max(merge.peak, Ordering::Relaxed);
        let (rows, t0) = (merge.rows, merge.lanes[0].first as f64 * 1e-9);
        let fs = match (self.clock.given_rate, fs_hz) {
            (true, Some(f)) => f,
            (true, None) => {
                return Err(Error::usage(format!(
                    "{}: the given sample rate is to be the clock, but none is given",
                    self.path.display()
                ))
                .with_field("fs"));
            }
            (false, _) => 1e9 / dt,
        };
        // the end stamps may each be off by the tolerance: the mean period by twice that
        let slack = (1e-6f64).max(2.0 * self.clock.tolerance / rows.saturating_sub(1).max(1) as f64);
        if let Some(f) = fs_hz
            && ((f - fs) / f).abs() > slack
        {
            return Err(Error::data(format!(
                "{}: sampled at {fs} Hz (time stamps), not {f} Hz",
                self.path.display()
            )));
        }
        self.counts[wanted[0]] = Some(rows);
        Ok(Timing { rows, fs_hz: fs, t0 })
    }
    fn rows_without_reading(&mut self, columns: &[usize], _fs_hz: Option<f64>) -> Option<usize> {
        let k = self.channels_of(columns)[0];
        self.counts[k].or(self.stated[k])
    }
    fn count_rows(&mut self, columns: &[usize], _fs_hz: Option<f64>) -> Result<usize> {
        // the messages of the first channel read, counted (decompressed, not decoded) unless
        // a pass counted them already; the statistics are not taken as a count
        let k = self.channels_of(columns)[0];
        if let Some(n) = self.counts[k] {
            return Ok(n);
        }
        let mut n = 0;
        self.pass(&[k], true, &mut |batch| {
            n += batch.counts[0];
            Ok(())
        })?;
        self.counts[k] = Some(n);
        Ok(n)
    }
    fn restart(&mut self) -> Result<()> {
        Ok(()) // every stream is a pass of its own
    }
    fn sha256_hex(&mut self) -> Result<String> {
        if self.sha256.get().is_none() {
            let _ = self.sha256.set(super::sha256_file(&self.path)?);
        }
        Ok(self.sha256.get().cloned().unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A log of `n` samples at 100 Hz: topic `a` {x, nested {y}} and topic `b` {z} (+ a string).
    fn write(path: &Path, n: usize, summary: bool) {
        let mut w = crate::testutil::mcap_writer(path, Some(mcap::Compression::Zstd), 4096, summary);
        let a = w.add_channel(0, "a", "json", &BTreeMap::new()).unwrap();
        let b = w.add_channel(0, "b", "json", &BTreeMap::new()).unwrap();
        for k in 0..n {
            let t = k as u64 * 10_000_000;
            let h = |id| mcap::records::MessageHeader {
                channel_id: id,
                sequence: 0,
                log_time: t,
                publish_time: t,
            };
            let x = (k as f64 * 0.1).sin();
            w.write_to_known_channel(&h(a), format!("{{\"x\": {x}, \"nested\": {{\"y\": {k}}}}}").as_bytes())
                .unwrap();
            w.write_to_known_channel(&h(b), format!("{{\"z\": {}, \"s\": \"text\"}}", -x).as_bytes())
                .unwrap();
        }
        w.finish().unwrap();
    }

    fn rows(src: &mut McapSource, names: &[&str]) -> (Vec<Vec<f64>>, Timing) {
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

    /// The fixture `name` rewritten without a summary (read by the first pass at open).
    fn without_summary(name: &str, to: &Path) {
        crate::testutil::rewrite_mcap_fixture(name, to, usize::MAX, Some(mcap::Compression::Lz4), false);
    }

    #[test]
    fn ros2_and_protobuf_messages_read_every_field_as_the_writers_wrote_it() {
        // fixtures/mcap/write_ros2_protobuf.py: count = k - 1000, gain = 0.5, pair = [u, y],
        // stamps = log time = t, the Float64MultiArray's layout {dim [{size 1, stride 1}], 0}
        let dir = tempfile::tempdir().unwrap();
        let streamed = dir.path().join("s.mcap");
        without_summary("second-order-ros2.mcap", &streamed);
        for path in [crate::testutil::repo().join("fixtures/mcap/second-order-ros2.mcap"), streamed] {
            let mut src = McapSource::open(&path).unwrap();
            let names = [
                "/plant.u",
                "/plant.y",
                "/plant.pair.value.0",
                "/plant.pair.value.1",
                "/plant.gain",
                "/plant.count",
                "/plant.header.stamp.sec",
                "/plant.header.stamp.nanosec",
                "/joint_states.position.0",
                "/joint_states.position.1",
                "/reference.layout.dim.0.size",
                "/reference.layout.dim.0.stride",
                "/reference.layout.data_offset",
                "/reference.data.0",
            ];
            let (rows, timing) = rows(&mut src, &names);
            assert_eq!(rows.len(), 2000);
            assert_eq!(timing.fs_hz, 50.0);
            for (k, r) in rows.iter().enumerate() {
                assert_eq!((r[2], r[3], r[8], r[9]), (r[0], r[1], r[0], r[1]), "row {k}");
                assert_eq!((r[4], r[5]), (0.5, k as f64 - 1000.0));
                let ns = (k as f64 * 0.02 * 1e9).round();
                assert_eq!(r[6] * 1e9 + r[7], ns, "row {k}");
                assert_eq!((r[10], r[11], r[12]), (1.0, 1.0, 0.0));
            }
            assert_ne!(rows[1][13], 0.0);
        }
        let pb = crate::testutil::repo().join("fixtures/mcap/second-order-protobuf.mcap");
        let streamed = dir.path().join("p.mcap");
        without_summary("second-order-protobuf.mcap", &streamed);
        let ros2 = McapSource::open(&crate::testutil::repo().join("fixtures/mcap/second-order-ros2.mcap"));
        let (reference, _) = rows(&mut ros2.unwrap(), &["/plant.u", "/plant.y", "/reference.data.0"]);
        for path in [pb, streamed] {
            let mut src = McapSource::open_with(&path, Some("stamp")).unwrap();
            let names =
                ["plant.u", "plant.y", "plant.pair.0", "plant.pair.1", "plant.inner.r1", "plant.count"];
            let (rows, timing) = rows(&mut src, &names);
            assert_eq!((rows.len(), timing.fs_hz), (2000, 50.0));
            for (k, (r, q)) in rows.iter().zip(&reference).enumerate() {
                assert_eq!((r[0], r[1], r[2], r[3], r[4]), (q[0], q[1], q[0], q[1], q[2]), "row {k}");
                assert_eq!(r[5], k as f64 - 1000.0); // sint32 (zigzag)
            }
        }
    }

    #[test]
    fn indexed_and_streamed_reads_agree() {
        let dir = tempfile::tempdir().unwrap();
        let (indexed, streamed) = (dir.path().join("i.mcap"), dir.path().join("s.mcap"));
        write(&indexed, 500, true);
        write(&streamed, 500, false);
        let mut i = McapSource::open(&indexed).unwrap();
        let mut s = McapSource::open(&streamed).unwrap();
        assert!(i.summary.is_some() && i.stated == [Some(500); 2], "indexed: counts from the statistics");
        assert_eq!(i.counts, [None; 2], "indexed: the statistics are a hint, not a count");
        assert!(s.summary.is_none() && s.counts == [Some(500); 2], "streamed: counted by the first pass");
        assert_eq!(i.names(), ["a.nested.y", "a.x", "b.z"], "fields sorted by name");
        assert_eq!(i.names(), s.names());
        let (ri, ti) = rows(&mut i, &["b.z", "a.nested.y"]);
        let (rs, ts) = rows(&mut s, &["b.z", "a.nested.y"]);
        assert_eq!(ri, rs);
        assert_eq!(ti, ts);
        assert_eq!(ti, Timing { rows: 500, fs_hz: 100.0, t0: 0.0 });
        assert_eq!(ri[7], vec![-((7.0 * 0.1f64).sin()), 7.0]);
        assert_eq!(i.count_rows(&[0], None).unwrap(), 500);
        assert_eq!(s.count_rows(&[2], None).unwrap(), 500);
        assert_eq!(i.sha256_hex().unwrap(), super::super::sha256_file(&indexed).unwrap());
        assert_eq!(s.sha256_hex().unwrap(), super::super::sha256_file(&streamed).unwrap());
    }

    /// A log of channels `a` and `b` ({v}, 1 kHz, `n` messages each) written one after the
    /// other — every `a`, then every `b` — in 2 KiB chunks (one channel each); its chunk count.
    fn write_split(path: &Path, n: u64) -> usize {
        let file = std::io::BufWriter::new(File::create(path).unwrap());
        let mut w = mcap::WriteOptions::new().chunk_size(Some(2048)).create(file).unwrap();
        let a = w.add_channel(0, "a", "json", &BTreeMap::new()).unwrap();
        let b = w.add_channel(0, "b", "json", &BTreeMap::new()).unwrap();
        for id in [a, b] {
            for k in 0..n {
                let h = mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: 0,
                    log_time: k * 1000,
                    publish_time: 0,
                };
                w.write_to_known_channel(&h, format!("{{\"v\": {k}}}").as_bytes()).unwrap();
            }
        }
        w.finish().unwrap().chunk_indexes.len()
    }

    #[test]
    fn indexed_reads_decompress_only_the_chunks_of_the_channels_read() {
        // every message of `a`, then every message of `b`: chunks hold one channel each
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("split.mcap");
        let chunks = write_split(&path, 1000);
        assert!(chunks > 10, "{chunks} chunks");
        let mut src = McapSource::open(&path).unwrap();
        let opened = src.chunks_read.load(Ordering::Relaxed);
        assert_eq!(opened, 2, "one chunk per channel for the field names");
        let (r, t) = rows(&mut src, &["b.v"]);
        assert_eq!((r.len(), r[999][0], t.fs_hz), (1000, 999.0, 1e6));
        let read = src.chunks_read.load(Ordering::Relaxed) - opened;
        assert!(read <= chunks / 2 + 1, "{read} of {chunks} chunks read for one of two channels");
    }

    #[test]
    fn a_stream_holds_a_few_chunks_of_messages_not_the_record() {
        // 20 000 samples of two interleaved channels in 4 KiB chunks: the rows are handed on
        // as the chunks arrive, so at most the clock's head and a few chunks wait — the same
        // bound for 2 000 and 20 000 samples; the rows equal the samples written
        let dir = tempfile::tempdir().unwrap();
        for (n, summary) in [(2_000, true), (20_000, true), (20_000, false)] {
            let path = dir.path().join(format!("long-{n}-{summary}.mcap"));
            write(&path, n, summary);
            let mut src = McapSource::open(&path).unwrap();
            let (r, t) = rows(&mut src, &["a.x", "b.z", "a.nested.y"]);
            assert_eq!(t.rows, n);
            for k in [0, 1, n / 2, n - 1] {
                let x = (k as f64 * 0.1).sin();
                assert_eq!(r[k], vec![x, -x, k as f64], "row {k}");
            }
            let peak = src.peak_queued.load(Ordering::Relaxed);
            assert!(peak <= 2 * (CLOCK_HEAD + 1) + 400, "{n} samples: {peak} messages held at once");
        }
        // a log whose channels follow one another (every `a`, then every `b`) holds the first
        // channel until the second arrives: memory then grows with the record (module doc)
        let path = dir.path().join("split.mcap");
        write_split(&path, 5000);
        let mut src = McapSource::open(&path).unwrap();
        let (r, _) = rows(&mut src, &["a.v", "b.v"]);
        assert_eq!((r.len(), &r[4999]), (5000, &vec![4999.0, 4999.0]));
        assert!(src.peak_queued.load(Ordering::Relaxed) >= 5000);
    }

    #[test]
    fn messages_read_by_hand_as_the_crate_reads_them() {
        for len in [0usize, 5, 21, 22, 23, 200] {
            let body: Vec<u8> = (0..len).map(|i| (i * 37 + 11) as u8).collect();
            let crate_says = match mcap::read::parse_record(op::MESSAGE, &body) {
                Ok(Record::Message { header, data }) => {
                    Some((header.channel_id, header.log_time, data.to_vec()))
                }
                _ => None,
            };
            let ours = message_of(&body).ok().map(|(id, t, d)| (id, t, d.to_vec()));
            assert_eq!(ours, crate_says, "a body of {len} bytes");
        }
    }

    #[test]
    fn time_fields_in_seconds_and_sec_nanosec() {
        let v: Value = serde_json::from_str(
            r#"{"t": 1.25, "h": {"stamp": {"sec": 3, "nanosec": 500}}, "r": {"secs": 2, "nsecs": 7}}"#,
        )
        .unwrap();
        assert_eq!(field_time(&v, "t"), Some(1_250_000_000));
        assert_eq!(field_time(&v, "h.stamp"), Some(3_000_000_500));
        assert_eq!(field_time(&v, "r"), Some(2_000_000_007));
        assert_eq!(field_time(&v, "h"), None);
        assert_eq!(field_time(&v, "missing"), None);
    }

    /// A 50-message log of channel `a` ({"x": 1000 + k}), chunks of 512 bytes.
    fn small(path: &Path, compression: Option<mcap::Compression>, summary: bool) -> Vec<u8> {
        crate::testutil::small_mcap(path, compression, summary, &|k| format!("{{\"x\": {}}}", 1000 + k))
    }

    /// Open `path` and read every column; the error text, or `None` when it reads.
    fn read_all(path: &Path, options: &McapOptions) -> Option<String> {
        let run = || -> Result<Vec<f64>> {
            let mut src = McapSource::open_with_options(path, options)?;
            let cols: Vec<usize> = (0..src.names().len()).collect();
            let mut out = Vec::new();
            src.stream(&cols, None, &mut |r| {
                out.extend_from_slice(r);
                Ok(())
            })?;
            src.sha256_hex()?;
            Ok(out)
        };
        run().err().map(|e| e.to_string())
    }

    /// `path` is refused, CRCs checked or not, by an error naming it and holding `needles`.
    fn refused_with_and_without_crcs(path: &Path, needles: &[&str]) {
        let name = path.file_name().unwrap().to_string_lossy();
        for skip_crc in [false, true] {
            let err = read_all(path, &McapOptions { skip_crc, ..Default::default() }).expect("refused");
            assert!(err.starts_with(&*name) || err.contains(&format!("{name}:")), "{err}");
            for n in needles {
                assert!(err.contains(n), "{err}");
            }
        }
    }

    #[test]
    fn strings_longer_than_their_record_are_refused_before_the_crate_allocates_them() {
        // found by the fuzzer: a chunk's compression string claiming 4 GiB was allocated
        // whole by the mcap crate before it found the record too short; the same for a
        // channel record of the summary, which the summary reader parses first
        let _cap = crate::testutil::cap_allocations(1 << 30);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.mcap");
        let clean = small(&path, Some(mcap::Compression::Zstd), true);
        // the top-level records: (offset, opcode)
        let mut records = Vec::new();
        let mut at = 8;
        while at + 9 <= clean.len() - 8 {
            let len = u64::from_le_bytes(clean[at + 1..at + 9].try_into().unwrap()) as usize;
            records.push((at, clean[at]));
            at += 9 + len;
        }
        let first = |opcode: u8, from_end: bool| {
            let mut it = records.iter().filter(|r| r.1 == opcode);
            if from_end { it.next_back() } else { it.next() }.unwrap().0
        };
        for (opcode, string_at, from_end) in [(op::CHUNK, 28, false), (op::CHANNEL, 4, true)] {
            let mut bytes = clean.clone();
            let at = first(opcode, from_end) + 9 + string_at;
            bytes[at..at + 4].copy_from_slice(&0xffff_fff0u32.to_le_bytes());
            std::fs::write(&path, &bytes).unwrap();
            refused_with_and_without_crcs(&path, &["claims 4294967280 bytes, more than the record's"]);
        }
    }

    #[test]
    fn records_longer_than_their_uncompressed_chunk_are_refused() {
        // found by the fuzzer: the mcap crate subtracted such a length from the chunk's
        // remaining bytes unchecked (overflow panic with debug assertions, else a wrapped
        // count that read past the chunk)
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("u.mcap");
        let mut bytes = small(&path, None, false);
        let chunk = (8..bytes.len())
            .find(|&k| bytes[k] == op::CHUNK && bytes[k + 9 + 28..k + 9 + 32] == [0; 4])
            .unwrap();
        let first = chunk + 9 + 40; // header fields, the empty compression string, records length
        let inner = u64::from_le_bytes(bytes[first + 1..first + 9].try_into().unwrap());
        bytes[first + 1..first + 9].copy_from_slice(&(inner + 5000).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        refused_with_and_without_crcs(&path, &["in a chunk claims", "more than the chunk's"]);
    }

    #[test]
    fn lengths_beyond_the_file_are_refused_before_anything_is_allocated() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.mcap");
        for len in [u64::MAX, 1 << 40, 1 << 31, 1000] {
            let mut bytes = b"\x89MCAP0\r\n".to_vec();
            bytes.push(op::HEADER);
            bytes.extend_from_slice(&len.to_le_bytes());
            std::fs::write(&path, &bytes).unwrap();
            let err = read_all(&path, &McapOptions::default()).expect("refused");
            assert!(
                err.contains("x.mcap: truncated or corrupt MCAP") && err.contains("more than the file holds"),
                "{err}"
            );
        }
        // a chunk length beyond the file in a file without summary (streamed)
        let mut bytes = small(&path, None, false);
        let at = bytes.iter().position(|&b| b == op::CHUNK).unwrap();
        bytes[at + 1..at + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let err = read_all(&path, &McapOptions::default()).expect("refused");
        assert!(err.contains("more than the file holds"), "{err}");
    }

    #[test]
    fn one_changed_byte_in_a_chunk_is_refused_naming_the_chunk_and_its_channel() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.mcap");
        for summary in [true, false] {
            let mut bytes = small(&path, None, summary);
            // "x": 1020 -> "x": 1029, inside an uncompressed chunk
            let at = bytes.windows(4).position(|w| w == b"1020").unwrap() + 3;
            bytes[at] = b'9';
            std::fs::write(&path, &bytes).unwrap();
            let err = read_all(&path, &McapOptions::default()).expect("refused");
            let chunk = bytes[..at].iter().rposition(|&b| b == op::CHUNK).unwrap();
            let want = format!("c.mcap: corrupt MCAP chunk at byte {chunk} (channel 'a'): Chunk CRC failed");
            assert!(err.contains(&want), "summary {summary}: {err}\nwanted {want}");
            // asked not to check, the changed value is read
            assert_eq!(read_all(&path, &McapOptions { skip_crc: true, ..Default::default() }), None);
            let mut src =
                McapSource::open_with_options(&path, &McapOptions { skip_crc: true, ..Default::default() })
                    .unwrap();
            let (r, _) = rows(&mut src, &["a.x"]);
            assert_eq!(r[20][0], 1029.0);
        }
        // a compressed chunk: a changed byte fails decompression or the CRC, named likewise
        for compression in [mcap::Compression::Zstd, mcap::Compression::Lz4] {
            let clean = small(&path, Some(compression), true);
            let chunk = clean.iter().position(|&b| b == op::CHUNK).unwrap();
            let len = u64::from_le_bytes(clean[chunk + 1..chunk + 9].try_into().unwrap()) as usize;
            let mut refused = 0;
            for k in (chunk + 60..chunk + 9 + len).step_by(7) {
                let mut bytes = clean.clone();
                bytes[k] ^= 0x10;
                std::fs::write(&path, &bytes).unwrap();
                if let Some(err) = read_all(&path, &McapOptions::default()) {
                    assert!(err.contains(&format!("c.mcap: corrupt MCAP chunk at byte {chunk}")), "{err}");
                    refused += 1;
                }
            }
            assert_eq!(refused, (chunk + 60..chunk + 9 + len).step_by(7).count(), "{compression:?}");
        }
    }

    #[test]
    fn a_wrong_magic_and_chunk_indexes_outside_the_file_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.mcap");
        let clean = small(&path, Some(mcap::Compression::Zstd), true);
        for at in [1, clean.len() - 2] {
            let mut bytes = clean.clone();
            bytes[at] ^= 1;
            std::fs::write(&path, &bytes).unwrap();
            let err = read_all(&path, &McapOptions::default()).expect("refused");
            assert!(err.contains("not an MCAP file (the magic bytes"), "{err}");
        }
    }

    #[test]
    fn mutated_logs_are_read_or_refused_never_a_panic() {
        // 2 × 3 base files, 150 mutants each: byte flips, random bytes, truncations and
        // planted lengths; every one either reads or gives an error naming the file
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.mcap");
        let mut rng = crate::rng::SeededRng::new(19, crate::rng::Stream::Study(19));
        let (mut read, mut refused) = (0, 0);
        for summary in [true, false] {
            for compression in [None, Some(mcap::Compression::Zstd), Some(mcap::Compression::Lz4)] {
                let clean = small(&path, compression, summary);
                for m in 0..150 {
                    let mut bytes = clean.clone();
                    let at = rng.below(bytes.len() as u64) as usize;
                    match m % 4 {
                        0 => bytes[at] ^= 1 << rng.below(8),
                        1 => bytes[at] = rng.below(256) as u8,
                        2 => bytes.truncate(at),
                        _ => {
                            let len = [u64::MAX, 1 << 40, 1 << 31, rng.below(1 << 20)][rng.below(4) as usize];
                            let end = (at + 8).min(bytes.len());
                            bytes[at..end].copy_from_slice(&len.to_le_bytes()[..end - at]);
                        }
                    }
                    std::fs::write(&path, &bytes).unwrap();
                    let outcome = std::panic::catch_unwind(|| read_all(&path, &McapOptions::default()));
                    match outcome
                        .unwrap_or_else(|_| panic!("panic on mutant {m} ({summary}, {compression:?})"))
                    {
                        None => read += 1,
                        Some(err) => {
                            assert!(err.starts_with("f.mcap") || err.contains("f.mcap:"), "{err}");
                            assert!(!err.contains('\n'), "one line: {err}");
                            refused += 1;
                        }
                    }
                }
            }
        }
        assert!(refused > 800, "{read} read, {refused} refused");
    }

    /// Edit the summary-section records of an MCAP file in place (`edit(opcode, body)`), then
    /// clear the footer's summary CRC (zero: "not stored", which a reader must accept).
    fn patch_summary(bytes: &mut [u8], edit: &mut dyn FnMut(u8, &mut [u8])) {
        let footer = bytes.len() - 8 - 29;
        assert_eq!(bytes[footer], op::FOOTER);
        let word = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().unwrap()) as usize;
        let start = word(bytes, footer + 9);
        let end = match word(bytes, footer + 17) {
            0 => footer,
            o => o,
        };
        let mut at = start;
        while at < end {
            let (opcode, len) = (bytes[at], word(bytes, at + 1));
            edit(opcode, &mut bytes[at + 9..at + 9 + len]);
            at += 9 + len;
        }
        bytes[footer + 25..footer + 29].fill(0);
    }

    #[test]
    fn summary_statistics_that_lie_do_not_change_the_rows() {
        // the statistics give a hint of the length (rows_without_reading); a summary whose
        // counts are wrong, too few or too many, still streams every message of the file
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.mcap");
        write(&path, 500, true);
        let truth = rows(&mut McapSource::open(&path).unwrap(), &["a.x", "b.z"]);
        let clean = std::fs::read(&path).unwrap();
        for lie in [400u64, 700] {
            let mut bytes = clean.clone();
            let mut patched = 0;
            patch_summary(&mut bytes, &mut |opcode, body| {
                if opcode == op::STATISTICS {
                    body[0..8].copy_from_slice(&(2 * lie).to_le_bytes());
                    let map = u32::from_le_bytes(body[42..46].try_into().unwrap()) as usize;
                    for entry in body[46..46 + map].chunks_mut(10) {
                        entry[2..10].copy_from_slice(&lie.to_le_bytes());
                        patched += 1;
                    }
                }
            });
            assert_eq!(patched, 2, "both channels' counts planted");
            std::fs::write(&path, &bytes).unwrap();
            let mut src = McapSource::open(&path).unwrap();
            assert_eq!(src.stated, [Some(lie as usize); 2], "the planted counts are what the file states");
            assert_eq!(rows(&mut src, &["a.x", "b.z"]), truth, "stated {lie}: every row read");
            assert_eq!(src.count_rows(&[0], None).unwrap(), 500);
        }
    }

    #[test]
    fn a_chunk_index_entry_that_misses_its_chunk_is_an_error() {
        // a chunk index entry pointing one byte past its chunk, or at the data end record:
        // the pass refuses the file naming the byte, it does not skip or misread the chunk
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.mcap");
        write(&path, 500, true);
        let clean = std::fs::read(&path).unwrap();
        for shift in [1u64, 9] {
            let mut bytes = clean.clone();
            let mut first = true;
            patch_summary(&mut bytes, &mut |opcode, body| {
                if opcode == op::CHUNK_INDEX && std::mem::take(&mut first) {
                    let at = u64::from_le_bytes(body[16..24].try_into().unwrap());
                    body[16..24].copy_from_slice(&(at + shift).to_le_bytes());
                }
            });
            assert!(!first, "a chunk index planted");
            std::fs::write(&path, &bytes).unwrap();
            let outcome = std::panic::catch_unwind(|| {
                let mut src = McapSource::open(&path)?;
                let idx = [src.column_index("a.x").unwrap()];
                src.stream(&idx, None, &mut |_| Ok(()))
            });
            let err = outcome.expect("no panic").expect_err("refused").to_string();
            assert!(err.contains("c.mcap") && err.contains("does not start a chunk"), "{err}");
        }
    }
}
