//! Decoding one MCAP message into numbers: the channel's encoding (JSON, ROS 2 CDR with a
//! `ros2msg` schema, Protobuf with a FileDescriptorSet) compiled once per channel, the leaves
//! named `topic.field…`, and the optional time field.

use super::*;

/// A channel with numeric fields, and how its messages are decoded.
pub(super) struct ChannelInfo {
    pub(super) id: u16,
    pub(super) topic: String,
    /// Column names `topic.a.b`, in the order a message's values are decoded.
    pub(super) fields: Vec<String>,
    pub(super) codec: Codec,
}

/// How a channel's messages are decoded.
pub(super) enum Codec {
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
pub(super) struct SchemaRef<'a> {
    pub(super) name: &'a str,
    pub(super) encoding: &'a str,
    pub(super) data: &'a [u8],
}

/// A schema-driven codec compiled, before its first message names the columns.
pub(super) enum Compiled {
    Json,
    Ros2(ros2::Plan),
    Protobuf(protobuf::Plan),
}

/// The message encodings frfkit decodes, for the reason a channel is skipped.
pub(super) const READS: &str = "frfkit reads json, cdr with ros2msg schemas, and protobuf";

/// The numeric leaves under `v`: (column name, path of keys), skipping the time field `skip`.
pub(super) fn flatten(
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
pub fn field_time(v: &Value, field: &str) -> Option<i64> {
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
pub(super) type Word = Box<dyn FnOnce(usize) -> Error + Send>;

/// Parses messages into a channel's samples.
pub(super) struct Decoder<'a> {
    pub(super) path: &'a Path,
    pub(super) time_field: Option<&'a str>,
}

impl Decoder<'_> {
    /// One message of `topic` parsed, and its time in ns.
    pub(super) fn parse(
        &self,
        topic: &str,
        data: &[u8],
        log_time: u64,
    ) -> std::result::Result<(Value, i64), Word> {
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
    pub(super) fn log_time(&self, topic: &str, log_time: u64) -> std::result::Result<i64, Word> {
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
    pub(super) fn compile(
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
    pub(super) fn channel(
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
    pub(super) fn stamped(&self, leaves: &Leaves<'_>) -> std::result::Result<(), String> {
        match (self.time_field, leaves.time_ns) {
            (Some(f), None) => Err(format!("no time field '{f}'")),
            _ => Ok(()),
        }
    }

    /// The error `why` of a message of `topic`, worded once its number is known.
    pub(super) fn message_error(&self, topic: &str, why: &str) -> Word {
        let (p, topic, why) = (self.path.display().to_string(), topic.to_string(), why.to_string());
        Box::new(move |n| Error::data(format!("{p}: channel '{topic}', message {n}: {why}")))
    }

    /// Append the fields of one message of channel `c` to `values`; its time in ns.
    pub(super) fn decode(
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
    pub(super) fn decode_walk(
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
