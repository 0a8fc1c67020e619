//! MCAP experiment logs ([mcap.dev](https://mcap.dev/spec)) behind the same
//! [`ExperimentSource`] interface as CSV.
//!
//! **Columns.** Channels with the `json` message encoding are read: every numeric leaf of a
//! message becomes a column named `topic.field` (nested objects add `.sub`; strings, booleans
//! and arrays are ignored), e.g. `rig.u` or `sensors.y.value`. Channels with another encoding
//! are skipped (a camera or protobuf channel in the same log does not stop a run); asking for a
//! column that is not there names them.
//!
//! **Time.** Samples are timed by the message log time (ns), or by a field of every message
//! ([`McapSource::open_with`]`(path, Some("stamp"))`, `--mcap-time stamp` on the command line):
//! a number in seconds, or an object `{sec, nanosec}` (ROS 2) / `{sec, nsec}` (Foxglove) /
//! `{secs, nsecs}` (ROS 1). The time field is not a column.
//!
//! **Sample clock.** Each channel that a run reads must be uniformly sampled — every step
//! within ±1 % of the channel's median step, else the error says whether a sample was dropped
//! (a step ≥ 1.5×), duplicated (≤ 0.5×) or the timing is irregular — and the channels read
//! together must share the sample period (1e-6 relative), the number of samples and the start
//! time within 1 % of a period: then row `k` holds every channel's `k`-th message. Channels a
//! run does not read are not checked (a log may hold channels at other rates).
//!
//! **Reading.** When the file has a summary with chunk indexes (what the official writers
//! produce), reads are indexed: the summary lists the channels, the first message of each
//! gives its fields, and a run decompresses only the chunks that hold the channels it reads.
//! Without one (an unfinished recording, a writer without summary), the file is streamed once
//! — memory scales with a chunk plus the numeric columns, not the file. Chunks may be
//! uncompressed, zstd or lz4. A truncated or corrupt file is refused naming the last good
//! message and the byte offset where the last complete record ends.

use super::experiment::{ExperimentSource, Timing};
use crate::error::{Error, Result};
use mcap::sans_io::{IndexedReadEvent, IndexedReader, IndexedReaderOptions, SummaryReadEvent, SummaryReader};
use serde_json::Value;
use std::collections::BTreeSet;
use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// An MCAP log: its channels, and their samples once read.
pub struct McapSource {
    path: PathBuf,
    time_field: Option<String>,
    /// JSON channels with messages, by channel id.
    channels: Vec<ChannelInfo>,
    /// Every column, in channel order, and the channel (index into `channels`) it belongs to.
    names: Vec<String>,
    owner: Vec<usize>,
    /// Channels skipped for their encoding: (topic, encoding).
    skipped: Vec<(String, String)>,
    /// The summary of an indexed file (`None`: the file was streamed at open).
    summary: Option<Box<mcap::Summary>>,
    /// Each channel's samples once read: all of them at open for a streamed file, on demand
    /// through the index otherwise.
    samples: Vec<Option<Samples>>,
    /// The last set of channels checked for a common clock, and its period in ns.
    clock: Option<(Vec<usize>, f64)>,
    sha256: Option<String>,
    /// Chunks decompressed by indexed reads (a test looks).
    chunks_read: std::cell::Cell<usize>,
}

/// A JSON channel and its fields.
struct ChannelInfo {
    id: u16,
    topic: String,
    /// Column names `topic.a.b` and the keys leading to each.
    fields: Vec<String>,
    paths: Vec<Vec<String>>,
}

/// One channel's samples.
struct Samples {
    /// Time stamps in ns (log time or the time field).
    times: Vec<i64>,
    /// One vector per field of the channel.
    values: Vec<Vec<f64>>,
}

/// The numeric leaves under `v`: (column name, path of keys), skipping the time field `skip`.
fn flatten(
    prefix: &str,
    path: &mut Vec<String>,
    v: &Value,
    skip: Option<&str>,
    out: &mut Vec<(String, Vec<String>)>,
) {
    match v {
        Value::Number(_) => out.push((prefix.to_string(), path.clone())),
        Value::Object(m) => {
            for (k, x) in m {
                let name = format!("{prefix}.{k}");
                if skip != Some(name.as_str()) {
                    path.push(k.clone());
                    flatten(&name, path, x, skip, out);
                    path.pop();
                }
            }
        }
        _ => {}
    }
}

/// The time stamp in ns held by the field at dotted path `field` of message `v`.
fn field_time(v: &Value, field: &str) -> Option<i64> {
    let mut x = v;
    for part in field.split('.') {
        x = x.get(part)?;
    }
    if let Some(s) = x.as_f64().filter(|_| x.is_number()) {
        let ns = (s * 1e9).round();
        return (ns.is_finite() && ns.abs() < 9.2e18).then_some(ns as i64);
    }
    let sec = x.get("sec").or_else(|| x.get("secs"))?.as_i64()?;
    let nsec = x.get("nanosec").or_else(|| x.get("nsec")).or_else(|| x.get("nsecs"))?.as_i64()?;
    sec.checked_mul(1_000_000_000)?.checked_add(nsec)
}

/// Parses messages into a channel's samples.
struct Decoder<'a> {
    path: &'a Path,
    time_field: Option<&'a str>,
}

impl Decoder<'_> {
    /// One message of `topic` parsed, and its time in ns.
    fn message(&self, topic: &str, data: &[u8], log_time: u64, n: usize) -> Result<(Value, i64)> {
        let p = self.path.display();
        let v: Value = serde_json::from_slice(data)
            .map_err(|e| Error::data(format!("{p}: channel '{topic}', message {n}: invalid JSON: {e}")))?;
        let time = match self.time_field {
            None => i64::try_from(log_time).map_err(|_| {
                Error::data(format!("{p}: channel '{topic}', message {n}: log time {log_time} ns out of range"))
            })?,
            Some(f) => field_time(&v, f).ok_or_else(|| {
                Error::data(format!(
                    "{p}: channel '{topic}', message {n}: no time field '{f}' (a number in seconds or {{sec, nanosec}})"
                ))
            })?,
        };
        Ok((v, time))
    }

    /// The channel `id`/`topic` with the fields of its first message `data`.
    fn channel(&self, id: u16, topic: &str, data: &[u8], log_time: u64) -> Result<ChannelInfo> {
        let (v, _) = self.message(topic, data, log_time, 1)?;
        let skip = self.time_field.map(|f| format!("{topic}.{f}"));
        let mut leaves = Vec::new();
        flatten(topic, &mut Vec::new(), &v, skip.as_deref(), &mut leaves);
        let (fields, paths) = leaves.into_iter().unzip();
        Ok(ChannelInfo { id, topic: topic.to_string(), fields, paths })
    }

    /// Append one message of channel `c` to `s`.
    fn push(&self, c: &ChannelInfo, s: &mut Samples, data: &[u8], log_time: u64) -> Result<()> {
        let row = s.times.len() + 1;
        let (v, time) = self.message(&c.topic, data, log_time, row)?;
        for ((f, path), col) in c.fields.iter().zip(&c.paths).zip(s.values.iter_mut()) {
            let p = self.path.display();
            let leaf = path.iter().try_fold(&v, |x, k| x.get(k)).ok_or_else(|| {
                Error::data(format!("{p}: channel '{}', message {row}: no field '{f}'", c.topic))
            })?;
            // JSON numbers are finite; null (a NaN written by some loggers) or text is refused
            let x = leaf.as_f64().ok_or_else(|| {
                Error::data(format!("{p}: column '{f}', row {row}: {leaf} is not a number"))
            })?;
            col.push(x);
        }
        s.times.push(time);
        Ok(())
    }
}

/// The summary section, if the file has one with chunk indexes (else `None`: stream it).
fn read_summary(file: &mut File) -> Option<mcap::Summary> {
    let mut reader = SummaryReader::new();
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::SeekRequest(pos) => reader.notify_seeked(file.seek(pos).ok()?),
            SummaryReadEvent::ReadRequest(n) => {
                let got = file.read(reader.insert(n)).ok()?;
                reader.notify_read(got);
            }
        }
    }
    reader.finish().filter(|s| !s.chunk_indexes.is_empty())
}

/// Offset where the last complete top-level record of a damaged file ends (for the message).
fn last_good_offset(path: &Path) -> u64 {
    let Ok(file) = File::open(path) else { return 0 };
    let mut file = BufReader::new(file);
    let options = mcap::sans_io::LinearReaderOptions::default().with_emit_chunks(true);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    let mut offset = 8; // the magic
    while let Some(event) = reader.next_event() {
        match event {
            Ok(mcap::sans_io::LinearReadEvent::ReadRequest(n)) => {
                let got = file.read(reader.insert(n)).unwrap_or(0);
                reader.notify_read(got);
            }
            Ok(mcap::sans_io::LinearReadEvent::Record { data, .. }) => offset += 9 + data.len() as u64,
            Err(_) => break,
        }
    }
    offset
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
        let p = path.display();
        let mut file = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
        let mut src = McapSource {
            path: path.to_path_buf(),
            time_field: time_field.map(str::to_string),
            channels: Vec::new(),
            names: Vec::new(),
            owner: Vec::new(),
            skipped: Vec::new(),
            summary: None,
            samples: Vec::new(),
            clock: None,
            sha256: None,
            chunks_read: Default::default(),
        };
        match read_summary(&mut file) {
            Some(summary) => src.open_indexed(file, summary)?,
            None => src.open_streamed(file)?,
        }
        if src.channels.is_empty() {
            let skipped = src.skipped();
            return Err(Error::data(if skipped.is_empty() {
                format!("{p}: no channel with numeric fields")
            } else {
                format!("{p}: no json channel ({}; frfkit reads json channels)", skipped.join(", "))
            }));
        }
        for (k, c) in src.channels.iter().enumerate() {
            src.names.extend(c.fields.iter().cloned());
            src.owner.extend(std::iter::repeat_n(k, c.fields.len()));
        }
        Ok(src)
    }

    /// The channels skipped for their encoding, each as "channel 'T' has message encoding 'E'".
    fn skipped(&self) -> Vec<String> {
        self.skipped.iter().map(|(t, e)| format!("channel '{t}' has message encoding '{e}'")).collect()
    }

    fn decoder(&self) -> Decoder<'_> {
        Decoder { path: &self.path, time_field: self.time_field.as_deref() }
    }

    /// The fields of every JSON channel from its first message, through the summary.
    fn open_indexed(&mut self, mut file: File, summary: mcap::Summary) -> Result<()> {
        let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let ch = &summary.channels[&id];
            if ch.message_encoding != "json" {
                self.skipped.push((ch.topic.clone(), ch.message_encoding.clone()));
                continue;
            }
            let mut first = None;
            indexed_messages(
                self,
                &mut file,
                &summary,
                std::slice::from_ref(ch),
                &mut |_, data, log_time| {
                    first = Some(self.decoder().channel(id, &ch.topic, data, log_time)?);
                    Ok(false)
                },
            )?;
            if let Some(info) = first.filter(|c| !c.fields.is_empty()) {
                self.channels.push(info);
            }
        }
        self.samples = self.channels.iter().map(|_| None).collect();
        self.summary = Some(Box::new(summary));
        Ok(())
    }

    /// Stream the whole file once, keeping every JSON channel's samples.
    fn open_streamed(&mut self, mut file: File) -> Result<()> {
        let p = self.path.display().to_string();
        file.rewind().map_err(|e| Error::io(&self.path, "read", &e))?;
        let mut hashing = super::HashingReader::new(BufReader::new(file));
        let mut loaded: Vec<(u16, ChannelInfo, Samples)> = Vec::new();
        let (mut count, mut last_time) = (0usize, None::<u64>);
        {
            let mut reader = mcap::io::MessageReader::new(&mut hashing);
            let decoder = Decoder { path: &self.path, time_field: self.time_field.as_deref() };
            for m in &mut reader {
                let m = m.map_err(|e| {
                    let last = last_time.map_or("none".to_string(), |t| format!("log time {t} ns"));
                    let offset = last_good_offset(&self.path);
                    Error::data(format!(
                        "{p}: truncated or corrupt MCAP after {count} good message(s) (last: {last}; last complete record ends at byte {offset}): {e}"
                    ))
                })?;
                count += 1;
                last_time = Some(m.log_time);
                let ch = &m.channel;
                if ch.message_encoding != "json" {
                    if !self.skipped.iter().any(|(t, _)| *t == ch.topic) {
                        self.skipped.push((ch.topic.clone(), ch.message_encoding.clone()));
                    }
                    continue;
                }
                let k = match loaded.iter().position(|(id, _, _)| *id == ch.id) {
                    Some(k) => k,
                    None => {
                        let info = decoder.channel(ch.id, &ch.topic, &m.data, m.log_time)?;
                        let samples =
                            Samples { times: Vec::new(), values: vec![Vec::new(); info.fields.len()] };
                        loaded.push((ch.id, info, samples));
                        loaded.len() - 1
                    }
                };
                let (_, info, samples) = &mut loaded[k];
                decoder.push(info, samples, &m.data, m.log_time)?;
            }
        }
        self.sha256 = Some(hashing.finish_hex()?);
        loaded.retain(|(_, info, _)| !info.fields.is_empty());
        loaded.sort_by_key(|(id, _, _)| *id);
        for (_, info, s) in loaded {
            self.channels.push(info);
            self.samples.push(Some(s));
        }
        Ok(())
    }

    /// Make sure the channels holding `columns` are read (through the index for those not read
    /// yet) and share one clock; returns those channels (ascending) and the period in ns. The
    /// check runs once per set of channels (`count_rows` then `stream` read and check once).
    fn prepare(&mut self, columns: &[usize]) -> Result<(Vec<usize>, f64)> {
        let wanted = self.channels_of(columns);
        let missing: Vec<usize> = wanted.iter().copied().filter(|&k| self.samples[k].is_none()).collect();
        if !missing.is_empty() {
            for (k, s) in missing.iter().zip(self.read_indexed(&missing)?) {
                self.samples[*k] = Some(s);
            }
        }
        if let Some((w, dt)) = &self.clock
            && *w == wanted
        {
            return Ok((wanted, *dt));
        }
        let dt = self.common_clock(&wanted)?;
        self.clock = Some((wanted.clone(), dt));
        Ok((wanted, dt))
    }

    /// The samples of channels `wanted` (indices into `channels`), read through the index.
    fn read_indexed(&self, wanted: &[usize]) -> Result<Vec<Samples>> {
        let Some(summary) = &self.summary else {
            unreachable!("a streamed file holds every channel's samples from the start")
        };
        let mut file = File::open(&self.path).map_err(|e| Error::io(&self.path, "read", &e))?;
        let mut out: Vec<Samples> = wanted
            .iter()
            .map(|&k| Samples { times: Vec::new(), values: vec![Vec::new(); self.channels[k].fields.len()] })
            .collect();
        let chans: Vec<Arc<mcap::Channel<'static>>> =
            wanted.iter().map(|&k| summary.channels[&self.channels[k].id].clone()).collect();
        let decoder = self.decoder();
        indexed_messages(self, &mut file, summary, &chans, &mut |id, data, log_time| {
            let j = wanted.iter().position(|&k| self.channels[k].id == id).expect("filtered by channel");
            decoder.push(&self.channels[wanted[j]], &mut out[j], data, log_time)?;
            Ok(true)
        })?;
        Ok(out)
    }

    /// The samples of channel `k` (read by [`McapSource::prepare`]).
    fn channel_samples(&self, k: usize) -> &Samples {
        self.samples[k].as_ref().expect("prepared")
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

    /// Sample period (ns) of one channel, after the uniformity check (module doc).
    fn period(&self, k: usize, s: &Samples) -> Result<f64> {
        let p = self.path.display();
        let topic = &self.channels[k].topic;
        let t = &s.times;
        if t.len() < 2 {
            return Err(Error::data(format!("{p}: channel '{topic}' has fewer than two messages")));
        }
        let d: Vec<i128> = t.windows(2).map(|w| w[1] as i128 - w[0] as i128).collect();
        let mut sorted = d.clone();
        sorted.sort_unstable();
        let med = sorted[sorted.len() / 2] as f64;
        if med <= 0.0 {
            return Err(Error::data(format!("{p}: channel '{topic}': time stamps do not increase")));
        }
        for (k, dk) in d.into_iter().enumerate() {
            let r = dk as f64 / med;
            if (r - 1.0).abs() > 0.01 {
                let at = t[k] as f64 * 1e-9;
                let what = if r >= 1.5 {
                    format!("{} sample(s) dropped", (r - 1.0).round())
                } else if r <= 0.5 {
                    "a duplicated sample".to_string()
                } else {
                    format!("non-uniform timing (step {:.4} of the median {:.6} s)", r, med * 1e-9)
                };
                return Err(Error::data(format!(
                    "{p}: channel '{topic}', after message {} (t = {at} s): {what}",
                    k + 1
                )));
            }
        }
        Ok((t[t.len() - 1] as i128 - t[0] as i128) as f64 / (t.len() - 1) as f64)
    }

    /// Check that the channels `wanted` (read) share one clock; its period in ns.
    fn common_clock(&self, wanted: &[usize]) -> Result<f64> {
        let p = self.path.display();
        let (k0, first) = (wanted[0], self.channel_samples(wanted[0]));
        let dt = self.period(k0, first)?;
        for &k in &wanted[1..] {
            let c = self.channel_samples(k);
            let d = self.period(k, c)?;
            if ((d - dt) / dt).abs() > 1e-6 || c.times.len() != first.times.len() {
                return Err(Error::data(format!(
                    "{p}: channel '{}' ({} samples every {} s) does not share the clock of '{}' ({} samples every {} s)",
                    self.channels[k].topic,
                    c.times.len(),
                    d * 1e-9,
                    self.channels[k0].topic,
                    first.times.len(),
                    dt * 1e-9
                )));
            }
            let off = (c.times[0] as f64 - first.times[0] as f64).abs();
            if off > 0.01 * dt {
                return Err(Error::data(format!(
                    "{p}: channel '{}' starts {} s after '{}': not aligned within 1 % of the sample period",
                    self.channels[k].topic,
                    off * 1e-9,
                    self.channels[k0].topic
                )));
            }
        }
        Ok(dt)
    }
}

/// Receives (channel id, message data, log time); returns `false` to stop.
type Visit<'a> = dyn FnMut(u16, &[u8], u64) -> Result<bool> + 'a;

/// Visit the messages of `channels` in file order through the summary's chunk index; `visit`
/// gets (channel id, data, log time) and returns `false` to stop.
fn indexed_messages(
    src: &McapSource,
    file: &mut File,
    summary: &mcap::Summary,
    channels: &[Arc<mcap::Channel<'static>>],
    visit: &mut Visit<'_>,
) -> Result<()> {
    let (path, p) = (&src.path, src.path.display());
    let corrupt = |e: &dyn std::fmt::Display| Error::data(format!("{p}: corrupt MCAP (indexed read): {e}"));
    let topics: BTreeSet<String> = channels.iter().map(|c| c.topic.clone()).collect();
    let ids: BTreeSet<u16> = channels.iter().map(|c| c.id).collect();
    let options = IndexedReaderOptions::new().with_order(mcap::sans_io::indexed_reader::ReadOrder::File);
    let options = IndexedReaderOptions { include_topics: Some(topics), ..options };
    let mut reader = IndexedReader::new_with_options(summary, options).map_err(|e| corrupt(&e))?;
    let mut buf = Vec::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| corrupt(&e))? {
            IndexedReadEvent::ReadChunkRequest { offset, length } => {
                buf.resize(length, 0);
                file.seek(std::io::SeekFrom::Start(offset)).map_err(|e| Error::io(path, "read", &e))?;
                file.read_exact(&mut buf).map_err(|e| corrupt(&format!("chunk at byte {offset}: {e}")))?;
                reader.insert_chunk_record_data(offset, &buf).map_err(|e| corrupt(&e))?;
                src.chunks_read.set(src.chunks_read.get() + 1);
            }
            IndexedReadEvent::Message { header, data } => {
                if ids.contains(&header.channel_id) && !visit(header.channel_id, data, header.log_time)? {
                    return Ok(());
                }
            }
        }
    }
    Ok(())
}

impl ExperimentSource for McapSource {
    fn path(&self) -> &Path {
        &self.path
    }
    fn names(&self) -> &[String] {
        &self.names
    }
    fn column_index(&self, name: &str) -> Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            let skipped: String = self
                .skipped()
                .iter()
                .map(|s| format!("; {s} (not read: frfkit reads json channels)"))
                .collect();
            super::experiment::no_column(&self.path, name, &self.names, &skipped)
        })
    }
    fn stream(
        &mut self,
        columns: &[usize],
        fs_hz: Option<f64>,
        sink: &mut dyn FnMut(&[f64]) -> Result<()>,
    ) -> Result<Timing> {
        let (wanted, dt) = self.prepare(columns)?;
        let fs = 1e9 / dt;
        if let Some(f) = fs_hz
            && ((f - fs) / f).abs() > 1e-6
        {
            return Err(Error::data(format!(
                "{}: sampled at {fs} Hz (time stamps), not {f} Hz",
                self.path.display()
            )));
        }
        // (channel position in `wanted`, field index) of every requested column
        let at: Vec<(usize, usize)> = columns
            .iter()
            .map(|&c| {
                let k = self.owner[c];
                let j = wanted.iter().position(|&w| w == k).expect("owner is wanted");
                let f = self.channels[k].fields.iter().position(|f| *f == self.names[c]).expect("own field");
                (j, f)
            })
            .collect();
        let samples: Vec<&Samples> = wanted.iter().map(|&k| self.channel_samples(k)).collect();
        let rows = samples[0].times.len();
        let mut row = vec![0.0; columns.len()];
        for k in 0..rows {
            for (r, &(j, f)) in row.iter_mut().zip(&at) {
                *r = samples[j].values[f][k];
            }
            sink(&row)?;
        }
        Ok(Timing { rows, fs_hz: fs, t0: samples[0].times[0] as f64 * 1e-9 })
    }
    fn count_rows(&mut self, columns: &[usize], _fs_hz: Option<f64>) -> Result<usize> {
        // read and check now (a dropped sample is named as such, not as a row count); `stream`
        // then reuses both
        let (wanted, _) = self.prepare(columns)?;
        Ok(self.channel_samples(wanted[0]).times.len())
    }
    fn sha256_hex(&mut self) -> Result<String> {
        if self.sha256.is_none() {
            self.sha256 = Some(super::sha256_file(&self.path)?);
        }
        Ok(self.sha256.clone().unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A log of `n` samples at 100 Hz: topic `a` {x, nested {y}} and topic `b` {z} (+ a string).
    fn write(path: &Path, n: usize, summary: bool) {
        let file = std::io::BufWriter::new(File::create(path).unwrap());
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(4096))
            .emit_summary_records(summary)
            .emit_chunk_indexes(summary)
            .emit_statistics(summary)
            .emit_summary_offsets(summary)
            .create(file)
            .unwrap();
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

    #[test]
    fn indexed_and_streamed_reads_agree() {
        let dir = tempfile::tempdir().unwrap();
        let (indexed, streamed) = (dir.path().join("i.mcap"), dir.path().join("s.mcap"));
        write(&indexed, 500, true);
        write(&streamed, 500, false);
        let mut i = McapSource::open(&indexed).unwrap();
        let mut s = McapSource::open(&streamed).unwrap();
        assert!(i.summary.is_some() && i.samples.iter().all(Option::is_none), "indexed: read on demand");
        assert!(s.summary.is_none() && s.samples.iter().all(Option::is_some), "streamed: read at open");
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

    #[test]
    fn indexed_reads_decompress_only_the_chunks_of_the_channels_read() {
        // every message of `a`, then every message of `b`: chunks hold one channel each
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("split.mcap");
        let file = std::io::BufWriter::new(File::create(&path).unwrap());
        let mut w = mcap::WriteOptions::new().chunk_size(Some(2048)).create(file).unwrap();
        let a = w.add_channel(0, "a", "json", &BTreeMap::new()).unwrap();
        let b = w.add_channel(0, "b", "json", &BTreeMap::new()).unwrap();
        for id in [a, b] {
            for k in 0..1000u64 {
                let h = mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: 0,
                    log_time: k * 1000,
                    publish_time: 0,
                };
                w.write_to_known_channel(&h, format!("{{\"v\": {k}}}").as_bytes()).unwrap();
            }
        }
        let chunks = w.finish().unwrap().chunk_indexes.len();
        assert!(chunks > 10, "{chunks} chunks");
        let mut src = McapSource::open(&path).unwrap();
        let opened = src.chunks_read.get();
        assert_eq!(opened, 2, "one chunk per channel for the field names");
        let (r, t) = rows(&mut src, &["b.v"]);
        assert_eq!((r.len(), r[999][0], t.fs_hz), (1000, 999.0, 1e6));
        let read = src.chunks_read.get() - opened;
        assert!(read <= chunks / 2 + 1, "{read} of {chunks} chunks read for one of two channels");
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
}
