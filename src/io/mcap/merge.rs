//! Merging the channels of a run into rows: the indexed chunks a run needs, per channel a lane
//! of decoded samples with its clock check, and the stream that hands on a row as soon as
//! every channel has its sample.

use super::*;

/// The chunk index entries that may hold one of channels `ids`, in file order.
pub(super) fn index_of<'s>(
    summary: &'s mcap::Summary,
    ids: &BTreeSet<u16>,
) -> Vec<&'s mcap::records::ChunkIndex> {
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
pub(super) enum Job {
    /// A chunk record's body at byte `offset`, which the index says holds channels `held`.
    Chunk { offset: u64, data: Vec<u8>, held: Vec<u16> },
    /// Message records outside chunks (bodies).
    Loose(Vec<Vec<u8>>),
}

/// The wanted channels' messages of one job, by position in the wanted list.
pub(super) struct Batch {
    /// Time stamps (ns) per channel.
    pub(super) times: Vec<Vec<i64>>,
    /// Field values per channel, message after message.
    pub(super) values: Vec<Vec<f64>>,
    /// Messages per channel (decoded or, counting only, seen).
    pub(super) counts: Vec<usize>,
    /// A message that could not be decoded: (channel, its index in this batch, the error);
    /// the messages before it are in the batch.
    pub(super) late: Option<(usize, usize, Word)>,
}

/// Steps of a channel's first messages that set its median step (module doc).
pub const CLOCK_HEAD: usize = 1024;

/// One channel of a stream: its messages waiting to become rows, and its clock check.
pub(super) struct Lane {
    pub(super) topic: String,
    /// Largest step deviation from the median, relative (infinite: the given rate is the clock).
    pub(super) tolerance: f64,
    /// Timed by the log time (the error then says that a stamp in the messages may do better).
    pub(super) by_log_time: bool,
    pub(super) width: usize,
    pub(super) times: VecDeque<i64>,
    pub(super) values: VecDeque<f64>,
    /// Messages received so far.
    pub(super) received: usize,
    /// The first messages' times until the median step is known.
    pub(super) head: Vec<i64>,
    /// Median step in ns, once known (every queued message is checked then).
    pub(super) median: Option<f64>,
    pub(super) first: i64,
    pub(super) last: i64,
}

impl Lane {
    /// Check the step from the previous message (index `k` of the steps) against the median.
    pub(super) fn check(&self, p: &str, k: usize, prev: i64, t: i64, med: f64) -> Result<()> {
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
    pub(super) fn start_clock(&mut self, p: &str) -> Result<()> {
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
    pub(super) fn push(&mut self, p: &str, t: i64, values: &[f64]) -> Result<()> {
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
    pub(super) fn period(&self) -> f64 {
        (self.last as i128 - self.first as i128) as f64 / (self.received - 1) as f64
    }
}

/// Rows from the channels' messages as their chunks arrive: row `k` holds every channel's
/// `k`-th message, handed on once every channel has it and its clock is checked.
pub(super) struct Merge<'a> {
    pub(super) path: String,
    pub(super) lanes: Vec<Lane>,
    /// (lane, field) of each requested column.
    pub(super) at: Vec<(usize, usize)>,
    pub(super) row: Vec<f64>,
    pub(super) rows: usize,
    pub(super) peak: usize,
    pub(super) sink: &'a mut dyn FnMut(&[f64]) -> Result<()>,
}

impl Merge<'_> {
    pub(super) fn add(&mut self, batch: Batch) -> Result<()> {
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
    pub(super) fn emit(&mut self) -> Result<()> {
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
    pub(super) fn check_start(&self) -> Result<()> {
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
    pub(super) fn finish(&mut self) -> Result<f64> {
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
pub(super) type Visit<'a> = dyn FnMut(u16, &[u8], u64) -> Result<bool> + 'a;

/// The error for a chunk index entry that points at no chunk (of its stated length).
pub(super) fn not_a_chunk(path: &Path, start: u64, len: u64) -> Error {
    Error::data(format!(
        "{}: corrupt MCAP: the chunk index points to byte {start}, which does not start a chunk of {len} bytes",
        path.display()
    ))
}

/// The error for a chunk at byte `offset` that cannot be read, naming the channels it holds.
pub(super) fn chunk_error(path: &Path, offset: u64, f: Fail, topics: Vec<String>) -> Fail {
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
pub(super) fn indexed_messages(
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
pub(super) struct Stream<'a> {
    pub(super) decoder: Decoder<'a>,
    /// Channel id → (topic, message encoding, schema id).
    pub(super) known: BTreeMap<u16, (String, String, u16)>,
    /// Schema id → (name, encoding, data).
    pub(super) schemas: BTreeMap<u16, (String, String, Vec<u8>)>,
    /// Channels with a message that are read: (id, fields, messages).
    pub(super) found: Vec<(u16, ChannelInfo, usize)>,
    /// Channels that are not read: (topic, why), and their ids.
    pub(super) skipped: Vec<(String, String)>,
    pub(super) rejected: BTreeSet<u16>,
    pub(super) count: usize,
    pub(super) last_time: Option<u64>,
}

impl Stream<'_> {
    pub(super) fn topic(&self, id: u16) -> String {
        self.known.get(&id).map_or_else(|| format!("id {id}"), |(t, _, _)| t.clone())
    }

    /// One record of the file or of a chunk; `seen` collects the channels of messages.
    pub(super) fn record(
        &mut self,
        opcode: u8,
        body: &[u8],
        seen: &mut BTreeSet<u16>,
    ) -> std::result::Result<(), Fail> {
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
