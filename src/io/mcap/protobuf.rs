//! Protobuf messages in MCAP: `protobuf` schemas and messages.
//!
//! **Schema.** A `protobuf` schema is a serialised `google.protobuf.FileDescriptorSet` holding the
//! file that defines the channel's message and every file it imports; the schema name is the
//! message's full name, e.g. `foxglove.PoseInPlane` (MCAP spec, appendix "Well-known schema
//! encodings"; what `mcap-protobuf-support` and the Foxglove SDK write). It is read with
//! `prost-reflect`, and messages are decoded by it (protobuf wire format: fields in any order,
//! packed or not, a scalar given twice keeps the last, a message given twice merges).
//!
//! **Columns.** Numeric fields (`double`, `float`, and every integer type) are columns, in the
//! order the `.proto` declares them, with the leaves of nested messages and repeated fields
//! (module [`super::leaves`]); `bool`, `string`, `bytes`, enums and maps are not. A field absent
//! from a message reads as its default (0), as protobuf defines. A message field whose type is
//! one it is already inside (a recursive type) is not followed.

use super::leaves::{self, Leaves, MAX_ARRAY_COLUMNS, MAX_DEPTH};
use prost_reflect::{
    DescriptorPool, DynamicMessage, FieldDescriptor, Kind, MessageDescriptor, ReflectMessage, Value,
};

/// Fields of the plan tree a schema may expand to (bounds a schema whose types nest many times).
const MAX_NODES: usize = 1 << 16;

enum Node {
    /// A numeric field, or a repeated one.
    Number(FieldDescriptor),
    Numbers(FieldDescriptor),
    /// A message field (its plan), or a repeated one.
    Message(FieldDescriptor, Vec<Node>),
    Messages(FieldDescriptor, Vec<Node>),
    /// The time field.
    Time(FieldDescriptor),
}

/// A channel's message type, compiled from its `protobuf` schema.
pub struct Plan {
    desc: MessageDescriptor,
    nodes: Vec<Node>,
}

fn is_number(kind: &Kind) -> bool {
    !matches!(kind, Kind::Bool | Kind::String | Kind::Bytes | Kind::Message(_) | Kind::Enum(_))
}

fn number(v: &Value) -> Option<f64> {
    Some(match v {
        Value::F64(x) => *x,
        Value::F32(x) => f64::from(*x),
        Value::I32(x) => f64::from(*x),
        Value::U32(x) => f64::from(*x),
        // integers beyond 2^53 round to the nearest double, as every numeric tool reads them
        Value::I64(x) => *x as f64,
        Value::U64(x) => *x as f64,
        _ => return None,
    })
}

/// The fields of `desc` in the order its `.proto` declares them.
fn declared(desc: &MessageDescriptor) -> Vec<FieldDescriptor> {
    desc.descriptor_proto().field.iter().filter_map(|f| desc.get_field_by_name(f.name())).collect()
}

/// Whether message type `desc` is a time stamp (seconds and nanoseconds).
fn is_stamp(desc: &MessageDescriptor) -> bool {
    let has = |names: &[&str]| {
        desc.fields().any(|f| names.contains(&f.name()) && !f.is_list() && is_number(&f.kind()))
    };
    has(&leaves::SECONDS) && has(&leaves::NANOSECONDS)
}

impl Plan {
    /// The plan of message `name` in FileDescriptorSet `data`, its time stamp taken from the
    /// field at `time` when given.
    ///
    /// # Errors
    /// Data that is not a FileDescriptorSet (or one whose imports are missing), a set without the
    /// message, a type nested beyond the limits, or a time field that is not in the message or not
    /// a time stamp; worded for the user (the caller names the file and channel).
    pub fn compile(name: &str, data: &[u8], time: Option<&str>) -> Result<Plan, String> {
        let pool = DescriptorPool::decode(data)
            .map_err(|e| format!("schema '{name}' is not a valid protobuf FileDescriptorSet: {e}"))?;
        let desc = pool.get_message_by_name(name).ok_or_else(|| {
            let held: Vec<String> = pool.all_messages().map(|m| m.full_name().to_string()).collect();
            if held.is_empty() {
                format!("the schema defines no messages, not '{name}' (record with its .proto and imports)")
            } else {
                format!("the schema defines no message '{name}', only {}", crate::io::names::clip_list(&held))
            }
        })?;
        let path: Option<Vec<&str>> = time.map(|t| t.split('.').collect());
        let mut count = 0;
        let mut inside = vec![desc.full_name().to_string()];
        let mut found_time = false;
        let nodes = plan(&desc, path.as_deref(), &mut inside, &mut count, &mut found_time)?;
        if let (Some(t), false) = (time, found_time) {
            return Err(format!(
                "message '{name}' has no time field '{t}' (a time stamp {{seconds, nanos}} or a number in seconds)"
            ));
        }
        Ok(Plan { desc, nodes })
    }

    /// Decode one message `data`, appending its numeric leaves to `leaves`.
    ///
    /// # Errors
    /// A message that is not valid protobuf of its type.
    pub fn walk(&self, data: &[u8], leaves: &mut Leaves<'_>) -> Result<(), String> {
        let msg = DynamicMessage::decode(self.desc.clone(), data)
            .map_err(|e| format!("not a valid message: {e}"))?;
        walk(&msg, &self.nodes, leaves)
    }
}

/// The plan of message type `desc`; `time` is what is left of the time field's path below it,
/// `inside` the message types being expanded (not followed again).
fn plan(
    desc: &MessageDescriptor,
    time: Option<&[&str]>,
    inside: &mut Vec<String>,
    count: &mut usize,
    found_time: &mut bool,
) -> Result<Vec<Node>, String> {
    if inside.len() > MAX_DEPTH {
        return Err(format!("messages nested deeper than {MAX_DEPTH}"));
    }
    let mut nodes = Vec::new();
    for f in declared(desc) {
        *count += 1;
        if *count > MAX_NODES {
            return Err(format!("the message expands to more than {MAX_NODES} fields"));
        }
        let below = time.filter(|p| p[0] == f.name()).map(|p| &p[1..]);
        let kind = f.kind();
        if below.is_some_and(<[&str]>::is_empty) {
            let ok = !f.is_list()
                && match &kind {
                    Kind::Message(m) => is_stamp(m),
                    k => is_number(k),
                };
            if ok {
                *found_time = true;
                nodes.push(Node::Time(f));
            }
            continue;
        }
        match kind {
            _ if f.is_map() => {}
            Kind::Message(m) => {
                if inside.iter().any(|n| n == m.full_name()) {
                    continue; // recursive
                }
                inside.push(m.full_name().to_string());
                let sub = plan(&m, below.filter(|_| !f.is_list()), inside, count, found_time)?;
                inside.pop();
                if !sub.is_empty() {
                    nodes.push(if f.is_list() { Node::Messages(f, sub) } else { Node::Message(f, sub) });
                }
            }
            k if is_number(&k) => nodes.push(if f.is_list() { Node::Numbers(f) } else { Node::Number(f) }),
            _ => {}
        }
    }
    Ok(nodes)
}

/// The elements of repeated field `f` of `msg`, each read by `each` at `f.0`, `f.1`, … (when
/// there are at most [`MAX_ARRAY_COLUMNS`]); the length recorded for the shape check.
fn elements(
    msg: &DynamicMessage,
    f: &FieldDescriptor,
    leaves: &mut Leaves<'_>,
    each: &mut dyn FnMut(&Value, &mut Leaves<'_>) -> Result<(), String>,
) -> Result<(), String> {
    let v = msg.get_field(f);
    let list = v.as_list().unwrap_or(&[]);
    leaves.lens.push(list.len().min(MAX_ARRAY_COLUMNS + 1) as u32);
    if list.len() <= MAX_ARRAY_COLUMNS {
        leaves.enter(|| f.name().to_string());
        for (i, x) in list.iter().enumerate() {
            leaves.enter(|| i.to_string());
            each(x, leaves)?;
            leaves.leave();
        }
        leaves.leave();
    }
    Ok(())
}

fn walk(msg: &DynamicMessage, nodes: &[Node], leaves: &mut Leaves<'_>) -> Result<(), String> {
    for node in nodes {
        match node {
            Node::Number(f) => {
                leaves.enter(|| f.name().to_string());
                leaves.push(number(&msg.get_field(f)).unwrap_or(0.0))?;
                leaves.leave();
            }
            Node::Numbers(f) => elements(msg, f, leaves, &mut |x, l| l.push(number(x).unwrap_or(0.0)))?,
            Node::Message(f, sub) => {
                let v = msg.get_field(f);
                let Some(m) = v.as_message() else { continue };
                leaves.enter(|| f.name().to_string());
                walk(m, sub, leaves)?;
                leaves.leave();
            }
            Node::Messages(f, sub) => {
                elements(msg, f, leaves, &mut |x, l| x.as_message().map_or(Ok(()), |m| walk(m, sub, l)))?;
            }
            Node::Time(f) => {
                let v = msg.get_field(f);
                let ns = match v.as_message() {
                    None => number(&v).and_then(leaves::seconds_ns),
                    Some(m) => {
                        let part = |names: &[&str]| {
                            m.descriptor()
                                .fields()
                                .find(|g| names.contains(&g.name()))
                                .and_then(|g| number(&m.get_field(&g)))
                        };
                        part(&leaves::SECONDS)
                            .zip(part(&leaves::NANOSECONDS))
                            .and_then(|(s, n)| leaves::stamp_ns(s as i64, n as i64))
                    }
                };
                leaves.time_ns = Some(ns.ok_or_else(|| format!("time field '{}' out of range", f.name()))?);
            }
        }
    }
    Ok(())
}
