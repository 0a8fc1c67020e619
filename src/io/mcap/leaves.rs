//! What the schema-driven message decoders ([`super::ros2`], [`super::protobuf`]) share: the
//! collector of a message's numeric leaves, the shape check that keeps columns in place from
//! message to message, the time-stamp shapes, and the limits that bound what a hostile schema or
//! message can make them do.
//!
//! A message's numeric leaves are its numbers in schema order, depth first: each scalar field,
//! each element of an array or sequence (`field.0`, `field.1`, … — 0-based, as in the languages
//! the messages come from), and the leaves of nested messages (`field.sub`). The first message of
//! a channel names them; every later message must have the same sequence lengths (the
//! [`Leaves::lens`] of the first), so that a column always holds the same field.

/// Elements an array or sequence may have for its numbers to be columns. A longer one (an image,
/// a point cloud, a waveform) is not a signal of a sample: it is read past and gives no columns.
pub const MAX_ARRAY_COLUMNS: usize = 256;

/// Numeric leaves a channel may have: a message with more is refused as not a sample of signals.
pub(super) const MAX_LEAVES: usize = 4096;

/// Message nesting the decoders follow (a schema nested deeper is refused).
pub const MAX_DEPTH: usize = 32;

/// Field names of the seconds and nanoseconds of a time stamp: ROS 2 `builtin_interfaces/Time`
/// (`sec`, `nanosec`), ROS 1 (`secs`, `nsecs`), Foxglove (`sec`, `nsec`), and Protobuf's
/// `google.protobuf.Timestamp` (`seconds`, `nanos`).
pub(super) const SECONDS: [&str; 3] = ["sec", "secs", "seconds"];
pub(super) const NANOSECONDS: [&str; 4] = ["nanosec", "nsec", "nsecs", "nanos"];

/// A time stamp in ns from its seconds and nanoseconds (`None` out of range).
pub(super) fn stamp_ns(sec: i64, nsec: i64) -> Option<i64> {
    sec.checked_mul(1_000_000_000)?.checked_add(nsec)
}

/// A time stamp in ns from a number of seconds (`None` when not finite or out of range).
pub(super) fn seconds_ns(s: f64) -> Option<i64> {
    let ns = (s * 1e9).round();
    (ns.is_finite() && ns.abs() < 9.2e18).then_some(ns as i64)
}

/// The numeric leaves of one message, as a decoder walks it.
pub struct Leaves<'a> {
    /// Values, appended in schema order.
    pub(super) out: &'a mut Vec<f64>,
    /// Where this message's leaves start in `out`.
    start: usize,
    /// The length of every sequence that holds numbers, in the order met.
    pub lens: Vec<u32>,
    /// Leaf names, collected for the first message only: the path of field names and indices.
    names: Option<Vec<String>>,
    path: Vec<String>,
    /// The time stamp, when the decoder found the time field.
    pub time_ns: Option<i64>,
}

impl<'a> Leaves<'a> {
    /// A collector appending to `out`; names collected when `named`.
    pub fn new(out: &'a mut Vec<f64>, named: bool) -> Leaves<'a> {
        let start = out.len();
        Leaves { out, start, lens: Vec::new(), names: named.then(Vec::new), path: Vec::new(), time_ns: None }
    }

    /// Enter field or index `part` (names only).
    pub(super) fn enter(&mut self, part: impl FnOnce() -> String) {
        if self.names.is_some() {
            self.path.push(part());
        }
    }

    /// Leave the part entered last.
    pub(super) fn leave(&mut self) {
        if self.names.is_some() {
            self.path.pop();
        }
    }

    /// One numeric leaf at the current path.
    ///
    /// # Errors
    /// More than [`MAX_LEAVES`] leaves.
    pub(super) fn push(&mut self, x: f64) -> Result<(), String> {
        if self.out.len() - self.start >= MAX_LEAVES {
            return Err(format!("more than {MAX_LEAVES} numeric fields: not a sample of signals"));
        }
        self.out.push(x);
        if let Some(names) = &mut self.names {
            names.push(self.path.join("."));
        }
        Ok(())
    }

    /// The leaves' names (those of a collector made `named`), relative to the message.
    pub fn names(self) -> (Vec<String>, Vec<u32>) {
        (self.names.unwrap_or_default(), self.lens)
    }

    /// Check this message's sequence lengths against the first message's `first`.
    ///
    /// # Errors
    /// A sequence of another length, worded with the first difference.
    pub fn same_shape(&self, first: &[u32]) -> Result<(), String> {
        if self.lens == first {
            return Ok(());
        }
        let k =
            self.lens.iter().zip(first).position(|(a, b)| a != b).unwrap_or(first.len().min(self.lens.len()));
        let (this, then) = (self.lens.get(k), first.get(k));
        Err(format!(
            "numeric array {} has {} elements, {} in the first message (arrays are read as columns: their lengths must stay fixed)",
            k + 1,
            this.map_or("none".to_string(), u32::to_string),
            then.map_or("none".to_string(), u32::to_string)
        ))
    }
}
