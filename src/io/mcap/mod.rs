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

mod fields;
mod leaves;
mod protobuf;
mod ros2;

use super::experiment::{ExperimentSource, Timing};
use crate::error::{Error, Result};
use leaves::Leaves;
use mcap::records::{Record, op};
use mcap::sans_io::{
    LinearReadEvent, LinearReader, LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions,
};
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
    clock: super::experiment::ClockPolicy,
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

/// A channel with numeric fields, and how its messages are decoded.
struct ChannelInfo {
    id: u16,
    topic: String,
    /// Column names `topic.a.b`, in the order a message's values are decoded.
    fields: Vec<String>,
    codec: Codec,
}

/// How a channel's messages are decoded.
enum Codec {
    /// JSON: the keys leading to each field, and the same keys for reading messages without a
    /// value tree.
    Json {
        paths: Vec<Vec<String>>,
        reader: fields::Fields,
    },
    /// CDR by a `ros2msg` schema, or Protobuf by its FileDescriptorSet; with the sequence
    /// lengths of the first message, which every message must repeat (module `leaves`).
    Ros2 {
        plan: ros2::Plan,
        lens: Vec<u32>,
    },
    Protobuf {
        plan: protobuf::Plan,
        lens: Vec<u32>,
    },
}

/// A schema as the file stores it.
#[derive(Clone, Copy)]
struct SchemaRef<'a> {
    name: &'a str,
    encoding: &'a str,
    data: &'a [u8],
}

/// A schema-driven codec compiled, before its first message names the columns.
enum Compiled {
    Json,
    Ros2(ros2::Plan),
    Protobuf(protobuf::Plan),
}

/// The message encodings frfkit decodes, for the reason a channel is skipped.
const READS: &str = "frfkit reads json, cdr with ros2msg schemas, and protobuf";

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
        return leaves::seconds_ns(s);
    }
    let part = |names: &[&str]| names.iter().find_map(|n| x.get(n)).and_then(Value::as_i64);
    leaves::stamp_ns(part(&leaves::SECONDS)?, part(&leaves::NANOSECONDS)?)
}

/// An error in a message whose number in its channel is not known where it is found (a worker
/// decodes one chunk): worded once the number is known.
type Word = Box<dyn FnOnce(usize) -> Error + Send>;

/// Parses messages into a channel's samples.
struct Decoder<'a> {
    path: &'a Path,
    time_field: Option<&'a str>,
}

impl Decoder<'_> {
    /// One message of `topic` parsed, and its time in ns.
    fn parse(&self, topic: &str, data: &[u8], log_time: u64) -> std::result::Result<(Value, i64), Word> {
        // the file and topic are formatted only for an error
        let named = || (self.path.display().to_string(), topic.to_string());
        let v: Value = match serde_json::from_slice(data) {
            Ok(v) => v,
            Err(e) => {
                let ((p, topic), e) = (named(), e.to_string());
                return Err(Box::new(move |n| {
                    Error::data(format!("{p}: channel '{topic}', message {n}: invalid JSON: {e}"))
                }));
            }
        };
        let time = match self.time_field {
            None => self.log_time(topic, log_time)?,
            Some(f) => field_time(&v, f).ok_or_else(|| -> Word {
                let ((p, topic), f) = (named(), f.to_string());
                Box::new(move |n| {
                    Error::data(format!(
                        "{p}: channel '{topic}', message {n}: no time field '{f}' (a number in seconds or {{sec, nanosec}})"
                    ))
                })
            })?,
        };
        Ok((v, time))
    }

    /// The log time in ns as a time stamp.
    fn log_time(&self, topic: &str, log_time: u64) -> std::result::Result<i64, Word> {
        i64::try_from(log_time).map_err(|_| -> Word {
            let (p, topic) = (self.path.display().to_string(), topic.to_string());
            Box::new(move |n| {
                Error::data(format!(
                    "{p}: channel '{topic}', message {n}: log time {log_time} ns out of range"
                ))
            })
        })
    }

    /// How a channel of message `encoding` with `schema` is decoded, or why it is not.
    fn compile(
        &self,
        encoding: &str,
        schema: Option<SchemaRef<'_>>,
    ) -> std::result::Result<Compiled, String> {
        let time = self.time_field;
        match (encoding, schema) {
            ("json", _) => Ok(Compiled::Json),
            ("cdr" | "protobuf", None) => Err(format!("message encoding '{encoding}' without a schema")),
            ("cdr", Some(s)) if s.encoding == "ros2msg" => {
                ros2::Plan::compile(s.name, s.data, time).map(Compiled::Ros2)
            }
            ("cdr", Some(s)) => Err(format!(
                "schema encoding '{}': frfkit reads cdr with ros2msg (.msg) schemas, not IDL",
                s.encoding
            )),
            ("protobuf", Some(s)) if s.encoding == "protobuf" => {
                protobuf::Plan::compile(s.name, s.data, time).map(Compiled::Protobuf)
            }
            ("protobuf", Some(s)) => {
                Err(format!("message encoding 'protobuf' with schema encoding '{}' ({READS})", s.encoding))
            }
            (e, _) => Err(format!("message encoding '{e}' ({READS})")),
        }
    }

    /// The channel `id`/`topic` decoded by `compiled`, with the fields of its first message `data`.
    ///
    /// # Errors
    /// A first message that its codec cannot decode.
    fn channel(
        &self,
        id: u16,
        topic: &str,
        compiled: Compiled,
        data: &[u8],
        log_time: u64,
    ) -> Result<ChannelInfo> {
        let schema_driven = |walk: &dyn Fn(&mut Leaves<'_>) -> std::result::Result<(), String>| {
            let mut values = Vec::new();
            let mut leaves = Leaves::new(&mut values, true);
            let walked = walk(&mut leaves).and_then(|()| self.stamped(&leaves));
            walked.map_err(|why| self.message_error(topic, &why)(1))?;
            let (names, lens) = leaves.names();
            Ok::<_, Error>((names.iter().map(|n| format!("{topic}.{n}")).collect::<Vec<_>>(), lens))
        };
        let (fields, codec) = match compiled {
            Compiled::Json => {
                let (v, _) = self.parse(topic, data, log_time).map_err(|word| word(1))?;
                let skip = self.time_field.map(|f| format!("{topic}.{f}"));
                let mut leaves = Vec::new();
                flatten(topic, &mut Vec::new(), &v, skip.as_deref(), &mut leaves);
                let (fields, paths): (Vec<String>, Vec<Vec<String>>) = leaves.into_iter().unzip();
                let reader = fields::Fields::new(&paths);
                (fields, Codec::Json { paths, reader })
            }
            Compiled::Ros2(plan) => {
                let (fields, lens) = schema_driven(&|l| plan.walk(data, l))?;
                (fields, Codec::Ros2 { plan, lens })
            }
            Compiled::Protobuf(plan) => {
                let (fields, lens) = schema_driven(&|l| plan.walk(data, l))?;
                (fields, Codec::Protobuf { plan, lens })
            }
        };
        Ok(ChannelInfo { id, topic: topic.to_string(), fields, codec })
    }

    /// A schema-driven message walked: its time field found when one is asked for.
    fn stamped(&self, leaves: &Leaves<'_>) -> std::result::Result<(), String> {
        match (self.time_field, leaves.time_ns) {
            (Some(f), None) => Err(format!("no time field '{f}'")),
            _ => Ok(()),
        }
    }

    /// The error `why` of a message of `topic`, worded once its number is known.
    fn message_error(&self, topic: &str, why: &str) -> Word {
        let (p, topic, why) = (self.path.display().to_string(), topic.to_string(), why.to_string());
        Box::new(move |n| Error::data(format!("{p}: channel '{topic}', message {n}: {why}")))
    }

    /// Append the fields of one message of channel `c` to `values`; its time in ns.
    fn decode(
        &self,
        c: &ChannelInfo,
        data: &[u8],
        log_time: u64,
        values: &mut Vec<f64>,
    ) -> std::result::Result<i64, Word> {
        let (paths, reader) = match &c.codec {
            Codec::Json { paths, reader } => (paths, reader),
            Codec::Ros2 { plan, lens } => {
                return self.decode_walk(c, lens, values, log_time, &|l| plan.walk(data, l));
            }
            Codec::Protobuf { plan, lens } => {
                return self.decode_walk(c, lens, values, log_time, &|l| plan.walk(data, l));
            }
        };
        // the common shape without a value tree; anything else (and every error) by serde_json
        if self.time_field.is_none() && reader.read(data, values).is_some() {
            return self.log_time(&c.topic, log_time);
        }
        let (v, time) = self.parse(&c.topic, data, log_time)?;
        let before = values.len();
        for (f, path) in c.fields.iter().zip(paths) {
            let p = self.path.display().to_string();
            let Some(leaf) = path.iter().try_fold(&v, |x, k| x.get(k)) else {
                values.truncate(before);
                let (f, topic) = (f.clone(), c.topic.clone());
                return Err(Box::new(move |n| {
                    Error::data(format!("{p}: channel '{topic}', message {n}: no field '{f}'"))
                }));
            };
            // JSON numbers are finite; null (a NaN written by some loggers) or text is refused
            match leaf.as_f64() {
                Some(x) => values.push(x),
                None => {
                    values.truncate(before);
                    let (f, leaf) = (f.clone(), leaf.to_string());
                    return Err(Box::new(move |n| {
                        Error::data(format!("{p}: column '{f}', row {n}: {leaf} is not a number"))
                    }));
                }
            }
        }
        Ok(time)
    }

    /// One message of a schema-driven channel `c` (first message's sequence lengths `lens`)
    /// decoded by `walk`: its values appended to `values` (all finite), its time in ns.
    fn decode_walk(
        &self,
        c: &ChannelInfo,
        lens: &[u32],
        values: &mut Vec<f64>,
        log_time: u64,
        walk: &dyn Fn(&mut Leaves<'_>) -> std::result::Result<(), String>,
    ) -> std::result::Result<i64, Word> {
        let before = values.len();
        let mut leaves = Leaves::new(values, false);
        let walked =
            walk(&mut leaves).and_then(|()| leaves.same_shape(lens)).and_then(|()| self.stamped(&leaves));
        let time = leaves.time_ns;
        if let Err(why) = walked {
            values.truncate(before);
            return Err(self.message_error(&c.topic, &why));
        }
        if let Some(k) = values[before..].iter().position(|x| crate::limits::sample_fault(*x).is_some()) {
            let (p, f, x) = (self.path.display().to_string(), c.fields[k].clone(), values[before + k]);
            values.truncate(before);
            let why = crate::limits::sample_fault(x).unwrap_or_default();
            return Err(Box::new(move |n| Error::data(format!("{p}: column '{f}', row {n}: {why}"))));
        }
        match time {
            Some(t) => Ok(t),
            None => self.log_time(&c.topic, log_time),
        }
    }
}

/// What a record length may claim before it is taken as corrupt: the file size for a record
/// of the file, and at least [`DECOMPRESSED_RECORD_LIMIT`] for one decompressed from a chunk.
fn record_limit(file_size: u64, decompressed: bool) -> usize {
    let floor = if decompressed { DECOMPRESSED_RECORD_LIMIT } else { 0 };
    usize::try_from(file_size.max(floor)).unwrap_or(usize::MAX)
}

/// The largest record frfkit decompresses from a chunk when the file is smaller: 64 MiB.
pub const DECOMPRESSED_RECORD_LIMIT: u64 = 64 << 20;

/// The reader's error in words for the file's user.
fn describe(e: &mcap::McapError) -> String {
    use mcap::McapError as E;
    match e {
        E::RecordTooLarge { opcode, len } => {
            format!("a record (opcode 0x{opcode:02x}) claims {len} bytes, more than the file holds")
        }
        E::ChunkTooLarge(len) => format!("a chunk claims {len} bytes, more than the file holds"),
        E::BadMagic => "not an MCAP file (the magic bytes at its start or end are wrong)".to_string(),
        E::UnexpectedEof => "the file ends in the middle of a record".to_string(),
        E::Io(io) if io.kind() == std::io::ErrorKind::InvalidData => io.to_string(),
        e => e.to_string(),
    }
}

/// Why a pass over the file stopped.
enum Fail {
    /// The file is not valid MCAP (the reader's error and the offset where the last complete
    /// record ends).
    Mcap(mcap::McapError, u64),
    /// A record was refused by the caller.
    Other(Error),
}

/// Receives a record of the file: (byte offset, opcode, body).
type OnRecord<'a> = dyn FnMut(u64, u8, &[u8]) -> std::result::Result<(), Fail> + 'a;

/// Receives a record of a chunk: (opcode, body).
type OnChunkRecord<'a> = dyn FnMut(u8, &[u8]) -> std::result::Result<(), Fail> + 'a;

impl From<Error> for Fail {
    fn from(e: Error) -> Fail {
        Fail::Other(e)
    }
}

/// The fields of a record body up to its last string, for [`oversized_string`].
#[derive(Clone, Copy)]
enum Field {
    /// Fixed-size fields of this many bytes.
    Fixed(usize),
    /// A string: u32 length, then its bytes.
    Str,
    /// A map or array of fixed-size entries: u32 byte length, then the entries.
    Skip32,
    /// A map of strings to strings: u32 byte length, then (string, string) entries.
    StrMap,
}

/// The layout of the record types that hold strings, up to the last string (MCAP spec,
/// <https://mcap.dev/spec>); others hold none.
fn string_layout(opcode: u8) -> &'static [Field] {
    use Field::{Fixed, Skip32, Str, StrMap};
    match opcode {
        op::HEADER => &[Str, Str],
        op::SCHEMA => &[Fixed(2), Str, Str],
        op::CHANNEL => &[Fixed(4), Str, Str, StrMap],
        op::CHUNK => &[Fixed(28), Str],
        op::CHUNK_INDEX => &[Fixed(32), Skip32, Fixed(8), Str],
        op::ATTACHMENT => &[Fixed(16), Str, Str],
        op::ATTACHMENT_INDEX => &[Fixed(40), Str, Str],
        op::METADATA => &[Str, StrMap],
        op::METADATA_INDEX => &[Fixed(16), Str],
        _ => &[],
    }
}

/// A string of record `body` whose length runs past the end of the record, described. The
/// mcap crate allocates a string's claimed length before reading it (up to 4 GiB for a u32),
/// so every record is checked here before the crate parses it. A body too short for its
/// fixed fields is left to the crate, which refuses it without allocating.
fn oversized_string(opcode: u8, body: &[u8]) -> Option<String> {
    let u32_at = |at: usize| body.get(at..at + 4).map(|b| u32::from_le_bytes(b.try_into().unwrap()) as usize);
    let mut at = 0usize;
    let string = |at: &mut usize, end: usize| -> std::result::Result<(), Option<String>> {
        let len = u32_at(*at).ok_or(None)?;
        *at += 4;
        if len > end.saturating_sub(*at) {
            return Err(Some(format!(
                "a string in a record (opcode 0x{opcode:02x}) claims {len} bytes, more than the record's {} left",
                end.saturating_sub(*at)
            )));
        }
        *at += len;
        Ok(())
    };
    for f in string_layout(opcode) {
        let step = match *f {
            Field::Fixed(n) => {
                at += n;
                Ok(())
            }
            Field::Str => string(&mut at, body.len()),
            Field::Skip32 => u32_at(at).map_or(Err(None), |len| {
                at = at.saturating_add(4).saturating_add(len);
                Ok(())
            }),
            Field::StrMap => u32_at(at).map_or(Err(None), |len| {
                at += 4;
                let end = at.saturating_add(len).min(body.len());
                let mut r = Ok(());
                while r.is_ok() && at < end {
                    r = string(&mut at, body.len()).and_then(|()| string(&mut at, body.len()));
                }
                r
            }),
        };
        match step {
            Ok(()) => {}
            Err(why) => return why,
        }
    }
    None
}

/// `Fail` for a record whose string runs past its end, at `offset`.
fn string_fail(why: String, offset: u64) -> Fail {
    Fail::Mcap(mcap::McapError::Io(std::io::Error::new(std::io::ErrorKind::InvalidData, why)), offset)
}

/// Whether the records of the summary section (from the footer's `summary_start` to the end
/// of the file) hold only strings that fit their records: the mcap crate's summary reader parses
/// them before the scan pass has seen them. `false` sends the file to the streamed reader,
/// whose scan refuses the record with its offset.
fn summary_strings_fit(file: &mut File, size: u64) -> bool {
    const FOOTER: u64 = 37; // opcode, length, summary start, summary offset start, CRC; magic
    let mut tail = [0u8; 29];
    if size < 8 + FOOTER
        || file.seek(SeekFrom::Start(size - FOOTER)).is_err()
        || file.read_exact(&mut tail).is_err()
        || tail[0] != op::FOOTER
    {
        return true;
    }
    // the summary reader reads records from `summary_start` to the end of the file (footer
    // and all), each within the file: walked the same way
    let start = u64::from_le_bytes(tail[9..17].try_into().unwrap());
    if start == 0 || start >= size {
        return true;
    }
    let mut left = size - start;
    let mut r = BufReader::new(&mut *file);
    if r.seek(SeekFrom::Start(start)).is_err() {
        return true;
    }
    let mut head = [0u8; 9];
    while left >= 9 {
        if r.read_exact(&mut head).is_err() {
            return true;
        }
        left -= 9;
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap());
        if len > left {
            return true; // the summary reader refuses the length itself
        }
        if string_layout(head[0]).is_empty() {
            if r.seek_relative(len as i64).is_err() {
                return true;
            }
        } else {
            if len > 64 << 20 {
                return false;
            }
            let mut body = vec![0u8; len as usize];
            if r.read_exact(&mut body).is_err() {
                return true;
            }
            if oversized_string(head[0], &body).is_some() {
                return false;
            }
        }
        left -= len;
    }
    true
}

/// Drive a sans-io reader over `input`, passing each record (opcode, body) to `on` with the
/// byte offset of the record (counted from `first`).
fn drive(
    reader: &mut LinearReader,
    input: &mut dyn Read,
    first: u64,
    on: &mut OnRecord<'_>,
) -> std::result::Result<(), Fail> {
    let mut offset = first;
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let got = loop {
                    match input.read(reader.insert(n)) {
                        Ok(got) => break got,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => return Err(Fail::Mcap(mcap::McapError::Io(e), offset)),
                    }
                };
                reader.notify_read(got);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let at = offset;
                if let Some(why) = oversized_string(opcode, data) {
                    return Err(string_fail(why, at));
                }
                offset += 9 + data.len() as u64;
                on(at, opcode, data)?;
            }
            Err(e) => return Err(Fail::Mcap(e, offset)),
        }
    }
    Ok(())
}

/// One pass over the file's records (chunks not decompressed): the magic at both ends, every
/// record length within the file size, and unless `skip_crc` the data- and summary-section
/// CRCs (where the writer stored them); `on` gets each record (offset, opcode, body). Returns
/// the file's SHA-256.
fn scan(path: &Path, skip_crc: bool, on: &mut OnRecord<'_>) -> std::result::Result<String, Fail> {
    let file = File::open(path).map_err(|e| Error::io(path, "read", &e))?;
    let size = file.metadata().map_err(|e| Error::io(path, "read", &e))?.len();
    let options = LinearReaderOptions::default()
        .with_emit_chunks(true)
        .with_validate_data_section_crc(!skip_crc)
        .with_validate_summary_section_crc(!skip_crc)
        .with_record_length_limit(record_limit(size, false));
    let mut reader = LinearReader::new_with_options(options);
    let mut input = super::HashingReader::new(BufReader::with_capacity(1 << 16, file));
    drive(&mut reader, &mut input, 8, on)?;
    Ok(input.finish_hex()?)
}

/// Every record of an uncompressed chunk's `records` lies within them.
fn records_fit(records: &[u8]) -> std::result::Result<(), String> {
    let mut at = 0usize;
    while at < records.len() {
        let left = records.len() - at;
        let head = records.get(at..at + 9).ok_or("the chunk ends in the middle of a record header")?;
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap());
        if len > (left - 9) as u64 {
            return Err(format!(
                "a record (opcode 0x{:02x}) in a chunk claims {len} bytes, more than the chunk's {} left",
                head[0],
                left - 9
            ));
        }
        at += 9 + len as usize;
    }
    Ok(())
}

/// The records inside the chunk whose body is `body`, decompressed, its CRC checked unless
/// `skip_crc` (or the writer stored none); `on` gets (opcode, body) of each. A record may
/// claim at most `limit` bytes.
fn chunk_records(
    body: &[u8],
    limit: usize,
    skip_crc: bool,
    on: &mut OnChunkRecord<'_>,
) -> std::result::Result<(), Fail> {
    // a chunk reached through an index was not necessarily a record of the scan
    if let Some(why) = oversized_string(op::CHUNK, body) {
        return Err(string_fail(why, 0));
    }
    let crc = match mcap::read::parse_record(op::CHUNK, body) {
        Ok(Record::Chunk { header, data }) => {
            // uncompressed records are walked here first: the mcap crate subtracts a record's
            // claimed length from what is left of the chunk without checking it (found by
            // the fuzzer: an overflow panic with debug assertions, wrapped lengths without)
            if header.compression.is_empty() {
                records_fit(&data).map_err(|why| string_fail(why, 0))?;
            }
            header.uncompressed_crc
        }
        Ok(_) => 0,
        Err(e) => return Err(Fail::Mcap(e, 0)),
    };
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(!skip_crc && crc != 0)
        .with_record_length_limit(limit);
    let mut reader = LinearReader::new_with_options(options);
    let mut prefix = [0u8; 9];
    prefix[0] = op::CHUNK;
    prefix[1..].copy_from_slice(&(body.len() as u64).to_le_bytes());
    let mut input = (&prefix[..]).chain(body);
    match drive(&mut reader, &mut input, 0, &mut |_, opcode, data| on(opcode, data)) {
        // a record refused by `on` (a message that does not decode) inside a damaged chunk:
        // the damage is the error (the CRC is checked only at the chunk's end)
        Err(Fail::Other(e)) => Err(chunk_damage(body, limit, skip_crc).unwrap_or(Fail::Other(e))),
        walked => walked,
    }
}

/// Why the chunk whose body is `body` cannot be read (decompression, record lengths, CRC
/// unless `skip_crc`), or `None` for a sound one.
fn chunk_damage(body: &[u8], limit: usize, skip_crc: bool) -> Option<Fail> {
    chunk_records(body, limit, skip_crc, &mut |_, _| Ok(())).err()
}

/// The message record `body`: (channel id, log time, data). Read by hand — channel id (u16),
/// sequence (u32), log time and publish time (u64), then the data, little-endian (MCAP spec,
/// Message) — as the mcap crate's parser costs more than decoding the message; a body shorter
/// than its fixed fields goes to the crate for its error.
fn message_of(body: &[u8]) -> std::result::Result<(u16, u64, std::borrow::Cow<'_, [u8]>), Fail> {
    if body.len() >= 22 {
        let id = u16::from_le_bytes([body[0], body[1]]);
        let log_time = u64::from_le_bytes(body[6..14].try_into().expect("8 bytes"));
        return Ok((id, log_time, std::borrow::Cow::Borrowed(&body[22..])));
    }
    match mcap::read::parse_record(op::MESSAGE, body) {
        Ok(Record::Message { header, data }) => Ok((header.channel_id, header.log_time, data)),
        Ok(_) => unreachable!("parsed as a message"),
        Err(e) => Err(Fail::Mcap(e, 0)),
    }
}

/// The summary section, if the file has one with chunk indexes (else `None`: stream it).
fn read_summary(file: &mut File) -> Option<mcap::Summary> {
    let size = file.metadata().ok()?.len();
    if !summary_strings_fit(file, size) {
        return None;
    }
    let options = SummaryReaderOptions::default()
        .with_file_size(size)
        .with_record_length_limit(record_limit(size, false));
    let mut reader = SummaryReader::new_with_options(options);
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
            clock: super::experiment::ClockPolicy::default(),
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

/// The chunk index entries that may hold one of channels `ids`, in file order.
fn index_of<'s>(summary: &'s mcap::Summary, ids: &BTreeSet<u16>) -> Vec<&'s mcap::records::ChunkIndex> {
    let mut chunks: Vec<&mcap::records::ChunkIndex> = summary
        .chunk_indexes
        .iter()
        .filter(|c| {
            c.message_index_offsets.is_empty() || c.message_index_offsets.keys().any(|id| ids.contains(id))
        })
        .collect();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    chunks
}

/// Work for a decoding thread.
enum Job {
    /// A chunk record's body at byte `offset`, which the index says holds channels `held`.
    Chunk { offset: u64, data: Vec<u8>, held: Vec<u16> },
    /// Message records outside chunks (bodies).
    Loose(Vec<Vec<u8>>),
}

/// The wanted channels' messages of one job, by position in the wanted list.
struct Batch {
    /// Time stamps (ns) per channel.
    times: Vec<Vec<i64>>,
    /// Field values per channel, message after message.
    values: Vec<Vec<f64>>,
    /// Messages per channel (decoded or, counting only, seen).
    counts: Vec<usize>,
    /// A message that could not be decoded: (channel, its index in this batch, the error);
    /// the messages before it are in the batch.
    late: Option<(usize, usize, Word)>,
}

/// Steps of a channel's first messages that set its median step (module doc).
const CLOCK_HEAD: usize = 1024;

/// One channel of a stream: its messages waiting to become rows, and its clock check.
struct Lane {
    topic: String,
    /// Largest step deviation from the median, relative (infinite: the given rate is the clock).
    tolerance: f64,
    /// Timed by the log time (the error then says that a stamp in the messages may do better).
    by_log_time: bool,
    width: usize,
    times: VecDeque<i64>,
    values: VecDeque<f64>,
    /// Messages received so far.
    received: usize,
    /// The first messages' times until the median step is known.
    head: Vec<i64>,
    /// Median step in ns, once known (every queued message is checked then).
    median: Option<f64>,
    first: i64,
    last: i64,
}

impl Lane {
    /// Check the step from the previous message (index `k` of the steps) against the median.
    fn check(&self, p: &str, k: usize, prev: i64, t: i64, med: f64) -> Result<()> {
        let r = (t as i128 - prev as i128) as f64 / med;
        if (r - 1.0).abs() > self.tolerance {
            let at = crate::error::show_short(prev as f64 * 1e-9);
            let what = if r >= 1.5 {
                format!("{} sample(s) dropped", (r - 1.0).round())
            } else if r <= 0.5 {
                "a duplicated sample".to_string()
            } else {
                "uneven step".to_string()
            };
            // timed by the log time (when the recorder received each message), a time stamp in
            // the messages may be uniform: the CLI then names --mcap-time
            let (clock, field) =
                if self.by_log_time { ("log time", "mcap_time") } else { ("t =", "time_tolerance") };
            return Err(Error::data(format!(
                "{p}: channel '{}', after message {} ({clock} {at} s): {what}: {:.4} of the median step {} s (±{})",
                self.topic,
                k + 1,
                r,
                crate::error::show_short(med * 1e-9),
                self.tolerance
            ))
            .with_field(field));
        }
        Ok(())
    }

    /// Set the median step from the first messages and check their steps.
    fn start_clock(&mut self, p: &str) -> Result<()> {
        let t = &self.head;
        if t.len() < 2 {
            return Err(Error::data(format!("{p}: channel '{}' has fewer than two messages", self.topic)));
        }
        let mut d: Vec<i128> = t.windows(2).map(|w| w[1] as i128 - w[0] as i128).collect();
        d.sort_unstable();
        let med = d[d.len() / 2] as f64;
        if med <= 0.0 {
            return Err(Error::data(format!("{p}: channel '{}': time stamps do not increase", self.topic)));
        }
        for (k, w) in t.windows(2).enumerate() {
            self.check(p, k, w[0], w[1], med)?;
        }
        self.median = Some(med);
        self.head = Vec::new();
        Ok(())
    }

    /// Take one message (time `t`, its fields `values`).
    fn push(&mut self, p: &str, t: i64, values: &[f64]) -> Result<()> {
        if self.received == 0 {
            self.first = t;
        }
        match self.median {
            Some(med) => self.check(p, self.received - 1, self.last, t, med)?,
            None => self.head.push(t),
        }
        self.received += 1;
        self.last = t;
        self.times.push_back(t);
        self.values.extend(values);
        if self.median.is_none() && self.head.len() > CLOCK_HEAD {
            self.start_clock(p)?;
        }
        Ok(())
    }

    /// Mean sample period in ns (after the clock started).
    fn period(&self) -> f64 {
        (self.last as i128 - self.first as i128) as f64 / (self.received - 1) as f64
    }
}

/// Rows from the channels' messages as their chunks arrive: row `k` holds every channel's
/// `k`-th message, handed on once every channel has it and its clock is checked.
struct Merge<'a> {
    path: String,
    lanes: Vec<Lane>,
    /// (lane, field) of each requested column.
    at: Vec<(usize, usize)>,
    row: Vec<f64>,
    rows: usize,
    peak: usize,
    sink: &'a mut dyn FnMut(&[f64]) -> Result<()>,
}

impl Merge<'_> {
    fn add(&mut self, batch: Batch) -> Result<()> {
        for (j, (times, values)) in batch.times.iter().zip(&batch.values).enumerate() {
            let w = self.lanes[j].width;
            for (i, &t) in times.iter().enumerate() {
                self.lanes[j].push(&self.path, t, &values[i * w..(i + 1) * w])?;
            }
        }
        if let Some((j, local, word)) = batch.late {
            // the messages before it in the batch were taken: it is the channel's next one
            debug_assert_eq!(batch.times[j].len(), local);
            return Err(word(self.lanes[j].received + 1));
        }
        self.peak = self.peak.max(self.lanes.iter().map(|l| l.times.len()).sum());
        self.emit()
    }

    /// Hand on every row all channels have.
    fn emit(&mut self) -> Result<()> {
        if self.lanes.iter().any(|l| l.median.is_none()) {
            return Ok(());
        }
        while self.lanes.iter().all(|l| !l.times.is_empty()) {
            if self.rows == 0 {
                self.check_start()?;
            }
            for (r, &(j, f)) in self.row.iter_mut().zip(&self.at) {
                *r = self.lanes[j].values[f];
            }
            for l in &mut self.lanes {
                l.times.pop_front();
                l.values.drain(..l.width);
            }
            self.rows += 1;
            (self.sink)(&self.row)?;
        }
        Ok(())
    }

    /// The channels start together (within 1 % of the first one's period).
    fn check_start(&self) -> Result<()> {
        let first = &self.lanes[0];
        let dt = first.median.unwrap_or(0.0);
        for l in &self.lanes[1..] {
            let off = (l.first as f64 - first.first as f64).abs();
            if off > 0.01 * dt {
                return Err(Error::data(format!(
                    "{}: channel '{}' starts {} s after '{}': not aligned within 1 % of the sample period",
                    self.path,
                    l.topic,
                    off * 1e-9,
                    first.topic
                )));
            }
        }
        Ok(())
    }

    /// The rest of the rows, and the channels' common clock checked; the period in ns.
    fn finish(&mut self) -> Result<f64> {
        for l in &mut self.lanes {
            if l.median.is_none() {
                l.start_clock(&self.path)?;
            }
        }
        self.emit()?;
        let first = &self.lanes[0];
        let dt = first.period();
        for l in &self.lanes[1..] {
            let d = l.period();
            if ((d - dt) / dt).abs() > 1e-6 || l.received != first.received {
                return Err(Error::data(format!(
                    "{}: channel '{}' ({} samples every {} s) does not share the clock of '{}' ({} samples every {} s)",
                    self.path,
                    l.topic,
                    l.received,
                    d * 1e-9,
                    first.topic,
                    first.received,
                    dt * 1e-9
                )));
            }
        }
        Ok(dt)
    }
}

/// Receives (channel id, message data, log time); returns `false` to stop.
type Visit<'a> = dyn FnMut(u16, &[u8], u64) -> Result<bool> + 'a;

/// The error for a chunk index entry that points at no chunk (of its stated length).
fn not_a_chunk(path: &Path, start: u64, len: u64) -> Error {
    Error::data(format!(
        "{}: corrupt MCAP: the chunk index points to byte {start}, which does not start a chunk of {len} bytes",
        path.display()
    ))
}

/// The error for a chunk at byte `offset` that cannot be read, naming the channels it holds.
fn chunk_error(path: &Path, offset: u64, f: Fail, topics: Vec<String>) -> Fail {
    match f {
        Fail::Other(e) => Fail::Other(e),
        Fail::Mcap(e, _) => {
            let held = if topics.is_empty() {
                String::new()
            } else {
                format!(
                    " (channel {})",
                    topics.iter().map(|t| format!("'{t}'")).collect::<Vec<_>>().join(", ")
                )
            };
            Fail::Other(Error::data(format!(
                "{}: corrupt MCAP chunk at byte {offset}{held}: {}",
                path.display(),
                describe(&e)
            )))
        }
    }
}

/// Visit the messages of channels `ids` in file order through the summary's chunk index: each
/// chunk that may hold one of them is read, checked (length, CRC) and decompressed whole;
/// `visit` gets (channel id, data, log time) and returns `false` to stop after that chunk.
fn indexed_messages(
    src: &McapSource,
    file: &mut File,
    summary: &mcap::Summary,
    ids: &BTreeSet<u16>,
    visit: &mut Visit<'_>,
) -> Result<()> {
    let (path, p) = (&src.path, src.path.display());
    let chunks = index_of(summary, ids);
    let limit = record_limit(src.size, true);
    let topic = |id: &u16| summary.channels.get(id).map_or_else(|| format!("id {id}"), |c| c.topic.clone());
    let mut buf = Vec::new();
    for c in chunks {
        let (start, len) = (c.chunk_start_offset, c.chunk_length);
        let inside = start.checked_add(len).is_some_and(|end| end <= src.size);
        if len < 9 || !inside {
            return Err(Error::data(format!(
                "{p}: corrupt MCAP: the chunk index points to {len} bytes at byte {start}, outside the file ({} bytes)",
                src.size
            )));
        }
        buf.resize(len as usize, 0);
        file.seek(std::io::SeekFrom::Start(start)).map_err(|e| Error::io(path, "read", &e))?;
        file.read_exact(&mut buf).map_err(|e| Error::io(path, "read", &e))?;
        if buf[0] != op::CHUNK || u64::from_le_bytes(buf[1..9].try_into().expect("8 bytes")) != len - 9 {
            return Err(not_a_chunk(path, start, len));
        }
        src.chunks_read.fetch_add(1, Ordering::Relaxed);
        let (mut more, mut seen) = (true, BTreeSet::new());
        chunk_records(&buf[9..], limit, src.skip_crc, &mut |opcode, body| {
            if opcode == op::MESSAGE {
                let (id, log_time, data) = message_of(body)?;
                seen.insert(id);
                if more && ids.contains(&id) {
                    more = visit(id, &data, log_time)?;
                }
            }
            Ok(())
        })
        .map_err(|f| {
            let held: BTreeSet<u16> =
                c.message_index_offsets.keys().copied().chain(seen.iter().copied()).collect();
            chunk_error(path, start, f, held.iter().map(topic).collect())
        })
        .map_err(|f| src.failed(f, ""))?;
        if !more {
            return Ok(());
        }
    }
    Ok(())
}

/// The first pass over a file without a summary: channels as their records come, the fields
/// of each JSON channel's first message, and the messages of every channel.
struct Stream<'a> {
    decoder: Decoder<'a>,
    /// Channel id → (topic, message encoding, schema id).
    known: BTreeMap<u16, (String, String, u16)>,
    /// Schema id → (name, encoding, data).
    schemas: BTreeMap<u16, (String, String, Vec<u8>)>,
    /// Channels with a message that are read: (id, fields, messages).
    found: Vec<(u16, ChannelInfo, usize)>,
    /// Channels that are not read: (topic, why), and their ids.
    skipped: Vec<(String, String)>,
    rejected: BTreeSet<u16>,
    count: usize,
    last_time: Option<u64>,
}

impl Stream<'_> {
    fn topic(&self, id: u16) -> String {
        self.known.get(&id).map_or_else(|| format!("id {id}"), |(t, _, _)| t.clone())
    }

    /// One record of the file or of a chunk; `seen` collects the channels of messages.
    fn record(&mut self, opcode: u8, body: &[u8], seen: &mut BTreeSet<u16>) -> std::result::Result<(), Fail> {
        match opcode {
            op::CHANNEL => match mcap::read::parse_record(op::CHANNEL, body) {
                Ok(Record::Channel(c)) => {
                    self.known.insert(c.id, (c.topic, c.message_encoding, c.schema_id));
                    Ok(())
                }
                Ok(_) => unreachable!("parsed as a channel"),
                Err(e) => Err(Fail::Mcap(e, 0)),
            },
            op::SCHEMA => match mcap::read::parse_record(op::SCHEMA, body) {
                Ok(Record::Schema { header, data }) => {
                    self.schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
                    Ok(())
                }
                Ok(_) => unreachable!("parsed as a schema"),
                Err(e) => Err(Fail::Mcap(e, 0)),
            },
            op::MESSAGE => {
                let (id, log_time, data) = message_of(body)?;
                seen.insert(id);
                let Some((topic, encoding, schema_id)) = self.known.get(&id) else {
                    return Err(Fail::Other(Error::data(format!(
                        "{}: corrupt MCAP: message {} refers to channel id {id}, which no channel record defines before it",
                        self.decoder.path.display(),
                        self.count + 1
                    ))));
                };
                self.count += 1;
                self.last_time = Some(log_time);
                if self.rejected.contains(&id) {
                    return Ok(());
                }
                match self.found.iter_mut().find(|(c, _, _)| *c == id) {
                    Some((_, _, n)) => *n += 1,
                    None => {
                        // schema id 0: none (MCAP spec)
                        let schema = self
                            .schemas
                            .get(schema_id)
                            .filter(|_| *schema_id != 0)
                            .map(|(name, encoding, data)| SchemaRef { name, encoding, data });
                        match self.decoder.compile(encoding, schema) {
                            Ok(compiled) => {
                                let info = self.decoder.channel(id, topic, compiled, &data, log_time)?;
                                self.found.push((id, info, 1));
                            }
                            Err(why) => {
                                self.skipped.push((topic.clone(), why));
                                self.rejected.insert(id);
                            }
                        }
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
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
    fn set_clock(&mut self, policy: super::experiment::ClockPolicy) {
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
