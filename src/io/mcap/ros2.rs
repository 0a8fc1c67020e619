//! ROS 2 messages in MCAP: `ros2msg` schemas and CDR-encoded messages.
//!
//! **Schema.** A `ros2msg` schema is the message definition text (the `.msg` file) of the
//! channel's type, followed by those of every type it uses, each after a line of `=` and a line
//! `MSG: package/Type` (what `ros2 bag record` and the `mcap-ros2-support` writer store; the
//! MCAP spec's appendix "ros2msg"). A line is `type name [default]` or a constant
//! `type NAME=value` (skipped); `#` starts a comment. Types are the primitives (`bool`, `byte`,
//! `char`, `int8` … `uint64`, `float32`, `float64`, `string`, `string<=N`), a message
//! `package/Type` (`package/msg/Type`, or `Type` of the same package; `Header` is
//! `std_msgs/Header`), each optionally an array `[N]`, a sequence `[]` or a bounded sequence
//! `[<=N]` (ROS 2 design article "Interface definitions", rosidl). A type without fields holds
//! the one byte rosidl adds (`structure_needs_at_least_one_member`).
//!
//! **Encoding.** CDR as ROS 2 writes it (OMG CDR, XCDR version 1, as in Fast DDS and Cyclone
//! DDS): a 4-byte encapsulation header (`00 01` little-endian, `00 00` big-endian, two option
//! bytes), then the fields in order; each primitive aligned to its size (1, 2, 4 or 8 bytes)
//! counted from the end of the header; a string as a `uint32` length counting its terminating
//! NUL, then its bytes; a sequence as a `uint32` count, then its elements; a fixed array as its
//! elements only; a nested message as its fields.
//!
//! **Columns.** Every number (integers and floats; not `bool`, `byte`/`char` sequences over
//! [`super::leaves::MAX_ARRAY_COLUMNS`], nor strings) is a column (module [`super::leaves`]).
//! `wstring` and the parameter-list or XCDR2 encapsulations are refused, naming them.

use super::leaves::{self, Leaves, MAX_ARRAY_COLUMNS, MAX_DEPTH};
use std::collections::BTreeMap;

/// A primitive of the message definition language.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Prim {
    Bool,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Prim {
    fn of(name: &str) -> Option<Prim> {
        Some(match name {
            "bool" => Prim::Bool,
            "int8" | "char" => Prim::I8,
            "uint8" | "byte" => Prim::U8,
            "int16" => Prim::I16,
            "uint16" => Prim::U16,
            "int32" => Prim::I32,
            "uint32" => Prim::U32,
            "int64" => Prim::I64,
            "uint64" => Prim::U64,
            "float32" => Prim::F32,
            "float64" => Prim::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 => 8,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Ty {
    Prim(Prim),
    Str,
    /// A message type: index into [`Plan::types`].
    Msg(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Arr {
    One,
    Fixed(usize),
    /// A sequence, with its bound (`usize::MAX` unbounded).
    Seq(usize),
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    ty: Ty,
    arr: Arr,
}

/// A channel's message type, compiled from its `ros2msg` schema.
#[derive(Debug)]
pub struct Plan {
    /// Every type, its fields in order; the message type is 0.
    types: Vec<Vec<Field>>,
    /// Whether each type holds a number anywhere.
    numeric: Vec<bool>,
    /// The time field's path (`--mcap-time header.stamp`).
    time: Option<Vec<String>>,
}

/// The line of `=` that separates the definitions of a schema.
fn is_separator(line: &str) -> bool {
    let t = line.trim();
    t.len() >= 3 && t.bytes().all(|b| b == b'=')
}

/// `package/msg/Type` as `package/Type`.
fn canonical(name: &str) -> String {
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [p, "msg", t] => format!("{p}/{t}"),
        _ => name.to_string(),
    }
}

impl Plan {
    /// The plan of schema `name` (e.g. `sensor_msgs/msg/JointState`) with definition `text`, its
    /// time stamp taken from the field at `time` when given.
    ///
    /// # Errors
    /// A definition that does not parse, a type used but not defined, a recursive type, a
    /// `wstring`, or a time field that is not in the message or not a time stamp; worded for the
    /// user (the caller names the file and channel).
    pub fn compile(name: &str, text: &[u8], time: Option<&str>) -> Result<Plan, String> {
        let text = std::str::from_utf8(text).map_err(|_| format!("schema '{name}' is not UTF-8 text"))?;
        // the definitions by type: the first is the message's own
        let mut defs: Vec<(String, Vec<&str>)> = vec![(canonical(name), Vec::new())];
        let mut lines = text.lines();
        while let Some(line) = lines.next() {
            if is_separator(line) {
                let header = lines.by_ref().find(|l| !l.trim().is_empty()).unwrap_or("");
                let Some(ty) = header.trim().strip_prefix("MSG:") else {
                    return Err(format!(
                        "schema '{name}': a line of '=' is not followed by 'MSG: package/Type' (found '{}')",
                        header.trim()
                    ));
                };
                defs.push((canonical(ty.trim()), Vec::new()));
                continue;
            }
            if let Some(last) = defs.last_mut() {
                last.1.push(line);
            }
        }
        if defs.len() > 1 << 12 {
            return Err(format!("schema '{name}' defines more than 4096 types"));
        }
        let index: BTreeMap<&str, usize> =
            defs.iter().enumerate().rev().map(|(k, (t, _))| (t.as_str(), k)).collect();
        let mut types = Vec::with_capacity(defs.len());
        for (ty, lines) in &defs {
            let package = ty.split('/').next().unwrap_or("");
            let mut fields = Vec::new();
            for (k, line) in lines.iter().enumerate() {
                let line = line.split('#').next().unwrap_or("").trim();
                if line.is_empty() {
                    continue;
                }
                let bad =
                    |why: &str| format!("schema '{name}', type '{ty}', line {}: {why}: '{line}'", k + 1);
                let mut words = line.split_whitespace();
                let (Some(ty_word), Some(field)) = (words.next(), words.next()) else {
                    return Err(bad("expected 'type name'"));
                };
                if field.contains('=') || words.next().is_some_and(|w| w.starts_with('=')) {
                    continue; // a constant
                }
                let (base, arr) = match ty_word.split_once('[') {
                    None => (ty_word, Arr::One),
                    Some((base, rest)) => {
                        let inner = rest.strip_suffix(']').ok_or_else(|| bad("unclosed '['"))?;
                        let arr = if inner.is_empty() {
                            Arr::Seq(usize::MAX)
                        } else if let Some(n) = inner.strip_prefix("<=") {
                            Arr::Seq(n.parse().map_err(|_| bad("bad bound"))?)
                        } else {
                            Arr::Fixed(inner.parse().map_err(|_| bad("bad array size"))?)
                        };
                        (base, arr)
                    }
                };
                let ty = if let Some(p) = Prim::of(base) {
                    Ty::Prim(p)
                } else if base == "string" || base.starts_with("string<=") {
                    Ty::Str
                } else if base == "wstring" || base.starts_with("wstring<=") {
                    return Err(format!(
                        "schema '{name}': field '{field}' is a wstring, which frfkit does not decode"
                    ));
                } else {
                    let full = if base.contains('/') {
                        canonical(base)
                    } else if base == "Header" {
                        "std_msgs/Header".to_string()
                    } else {
                        format!("{package}/{base}")
                    };
                    let k = index.get(full.as_str()).copied().ok_or_else(|| {
                        format!(
                            "field '{field}' has the type '{full}', which the schema does not define; record with ros2 bag (it stores every definition)"
                        )
                    })?;
                    Ty::Msg(k)
                };
                fields.push(Field { name: field.to_string(), ty, arr });
            }
            if fields.is_empty() {
                // rosidl's member of an empty structure (it is serialised)
                fields.push(Field {
                    name: "structure_needs_at_least_one_member".to_string(),
                    ty: Ty::Prim(Prim::U8),
                    arr: Arr::One,
                });
            }
            types.push(fields);
        }
        let numeric = numeric_types(&types, name)?;
        let plan = Plan { types, numeric, time: time.map(|t| t.split('.').map(str::to_string).collect()) };
        plan.check_time(name)?;
        Ok(plan)
    }

    /// The time field names a time stamp (`sec`/`nanosec` …) or a number of seconds.
    fn check_time(&self, name: &str) -> Result<(), String> {
        let Some(path) = &self.time else { return Ok(()) };
        let mut ty = 0;
        for (k, part) in path.iter().enumerate() {
            let f = self.types[ty].iter().find(|f| &f.name == part).filter(|f| f.arr == Arr::One);
            let wrong = || {
                format!(
                    "schema '{name}' has no time field '{}' (a time stamp {{sec, nanosec}} or a number in seconds)",
                    path.join(".")
                )
            };
            match f.map(|f| &f.ty) {
                Some(Ty::Msg(m)) => ty = *m,
                Some(Ty::Prim(p)) if k + 1 == path.len() && *p != Prim::Bool => return Ok(()),
                _ => return Err(wrong()),
            }
            if k + 1 == path.len() {
                let has = |names: &[&str]| {
                    self.types[ty].iter().any(|f| {
                        names.contains(&f.name.as_str()) && f.arr == Arr::One && matches!(f.ty, Ty::Prim(_))
                    })
                };
                // read field by field at every message: a stamp of plain numbers only
                let plain = self.types[ty].iter().all(|f| f.arr == Arr::One && matches!(f.ty, Ty::Prim(_)));
                return if plain && has(&leaves::SECONDS) && has(&leaves::NANOSECONDS) {
                    Ok(())
                } else {
                    Err(wrong())
                };
            }
        }
        Ok(())
    }

    /// Walk one CDR message `data`, appending its numeric leaves to `leaves`.
    ///
    /// # Errors
    /// A message that does not hold what the schema says (truncated, a count beyond the
    /// message, an unsupported encapsulation), or one without its time field's value.
    pub fn walk(&self, data: &[u8], leaves: &mut Leaves<'_>) -> Result<(), String> {
        if data.len() < 4 {
            return Err(format!("{} bytes: shorter than the 4-byte CDR header", data.len()));
        }
        let le = match (data[0], data[1]) {
            (0, 0) => false,
            (0, 1) => true,
            (0, 2 | 3) => return Err("parameter-list CDR (PL_CDR), which frfkit does not decode".to_string()),
            (a, b) => {
                return Err(format!(
                    "encapsulation {a:02x} {b:02x} is not CDR (XCDR1; frfkit does not decode XCDR2)"
                ));
            }
        };
        let mut cur = Cursor { b: &data[4..], pos: 0, le };
        self.fields(0, &mut cur, leaves, self.time.as_deref(), 0)
    }

    /// The fields of type `ty`; `time` is what is left of the time field's path below it.
    fn fields(
        &self,
        ty: usize,
        cur: &mut Cursor<'_>,
        leaves: &mut Leaves<'_>,
        time: Option<&[String]>,
        depth: usize,
    ) -> Result<(), String> {
        if depth > MAX_DEPTH {
            return Err(format!("messages nested deeper than {MAX_DEPTH}"));
        }
        for f in &self.types[ty] {
            let below = time.filter(|p| p[0] == f.name).map(|p| &p[1..]);
            if below.is_some_and(<[String]>::is_empty) {
                leaves.time_ns = Some(self.time_value(f, cur)?);
                continue;
            }
            leaves.enter(|| f.name.clone());
            match f.arr {
                Arr::One => self.value(&f.ty, cur, leaves, below, depth, true)?,
                Arr::Fixed(n) => self.elements(&f.ty, n, cur, leaves, depth)?,
                Arr::Seq(bound) => {
                    let n = cur.u32()? as usize;
                    if n > bound {
                        return Err(format!(
                            "sequence '{}' has {n} elements, beyond its bound {bound}",
                            f.name
                        ));
                    }
                    // every element takes a byte at least: a count beyond the message is corrupt
                    if n > cur.left() {
                        return Err(format!("sequence '{}' claims {n} elements, beyond the message", f.name));
                    }
                    if self.holds_numbers(&f.ty) {
                        leaves.lens.push(n.min(MAX_ARRAY_COLUMNS + 1) as u32);
                    }
                    self.elements(&f.ty, n, cur, leaves, depth)?;
                }
            }
            leaves.leave();
        }
        Ok(())
    }

    fn holds_numbers(&self, ty: &Ty) -> bool {
        match ty {
            Ty::Prim(p) => *p != Prim::Bool,
            Ty::Str => false,
            Ty::Msg(k) => self.numeric[*k],
        }
    }

    /// `n` elements of type `ty`: columns `.0`, `.1`, … when there are at most
    /// [`MAX_ARRAY_COLUMNS`], else read past.
    fn elements(
        &self,
        ty: &Ty,
        n: usize,
        cur: &mut Cursor<'_>,
        leaves: &mut Leaves<'_>,
        depth: usize,
    ) -> Result<(), String> {
        let columns = n <= MAX_ARRAY_COLUMNS;
        if let (Ty::Prim(p), false) = (ty, columns) {
            // skipped whole: aligned once, then n values
            cur.align(p.size())?;
            return cur.skip(n.checked_mul(p.size()).ok_or("array size overflows")?);
        }
        for i in 0..n {
            leaves.enter(|| i.to_string());
            self.value(ty, cur, leaves, None, depth, columns)?;
            leaves.leave();
        }
        Ok(())
    }

    /// One value of type `ty`, a leaf (or leaves) when `keep`.
    fn value(
        &self,
        ty: &Ty,
        cur: &mut Cursor<'_>,
        leaves: &mut Leaves<'_>,
        time: Option<&[String]>,
        depth: usize,
        keep: bool,
    ) -> Result<(), String> {
        match ty {
            Ty::Prim(p) => {
                let x = cur.prim(*p)?;
                if keep && *p != Prim::Bool {
                    leaves.push(x)?;
                }
                Ok(())
            }
            Ty::Str => {
                let n = cur.u32()? as usize;
                cur.skip(n)
            }
            Ty::Msg(k) if keep => self.fields(*k, cur, leaves, time, depth + 1),
            Ty::Msg(k) => {
                // read past without leaves: a collector of its own, dropped
                let mut scratch = Vec::new();
                let mut none = Leaves::new(&mut scratch, false);
                self.fields(*k, cur, &mut none, None, depth + 1)
            }
        }
    }

    /// The time stamp in ns held by field `f` (checked by [`Plan::check_time`]).
    fn time_value(&self, f: &Field, cur: &mut Cursor<'_>) -> Result<i64, String> {
        let out_of_range = || format!("time field '{}' out of range", f.name);
        match &f.ty {
            Ty::Prim(p) => leaves::seconds_ns(cur.prim(*p)?).ok_or_else(out_of_range),
            Ty::Msg(k) => {
                let (mut sec, mut nsec) = (None, None);
                for g in &self.types[*k] {
                    let Ty::Prim(p) = g.ty else { return Err(out_of_range()) };
                    let x = cur.prim(p)?;
                    if leaves::SECONDS.contains(&g.name.as_str()) {
                        sec = Some(x as i64);
                    } else if leaves::NANOSECONDS.contains(&g.name.as_str()) {
                        nsec = Some(x as i64);
                    }
                }
                sec.zip(nsec).and_then(|(s, n)| leaves::stamp_ns(s, n)).ok_or_else(out_of_range)
            }
            Ty::Str => Err(out_of_range()),
        }
    }
}

/// Which types hold a number; a type that contains itself, even through a sequence, is refused
/// (rosidl refuses circular definitions too).
fn numeric_types(types: &[Vec<Field>], name: &str) -> Result<Vec<bool>, String> {
    // 0 unvisited, 1 on the path, 2 done
    fn visit(k: usize, types: &[Vec<Field>], state: &mut [u8], numeric: &mut [bool]) -> Result<(), usize> {
        match state[k] {
            2 => return Ok(()),
            1 => return Err(k),
            _ => {}
        }
        state[k] = 1;
        let mut any = false;
        for f in &types[k] {
            any |= match &f.ty {
                Ty::Prim(p) => *p != Prim::Bool,
                Ty::Str => false,
                Ty::Msg(m) => {
                    visit(*m, types, state, numeric)?;
                    numeric[*m]
                }
            };
        }
        state[k] = 2;
        numeric[k] = any;
        Ok(())
    }
    let mut state = vec![0u8; types.len()];
    let mut numeric = vec![false; types.len()];
    for k in 0..types.len() {
        visit(k, types, &mut state, &mut numeric)
            .map_err(|_| format!("schema '{name}' has a type that contains itself"))?;
    }
    Ok(numeric)
}

/// A read position in a CDR body (after the encapsulation header, where alignment counts from).
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    le: bool,
}

impl Cursor<'_> {
    fn left(&self) -> usize {
        self.b.len() - self.pos
    }

    fn align(&mut self, size: usize) -> Result<(), String> {
        let pad = (size - self.pos % size) % size;
        self.skip(pad)
    }

    fn skip(&mut self, n: usize) -> Result<(), String> {
        if n > self.left() {
            return Err(format!(
                "truncated: {n} bytes needed at byte {} of a {}-byte message",
                self.pos + 4,
                self.b.len() + 4
            ));
        }
        self.pos += n;
        Ok(())
    }

    fn bytes<const N: usize>(&mut self) -> Result<[u8; N], String> {
        self.align(N)?;
        let at = self.pos;
        self.skip(N)?;
        let mut a: [u8; N] = self.b[at..at + N].try_into().expect("N bytes");
        if !self.le {
            a.reverse();
        }
        Ok(a)
    }

    fn u32(&mut self) -> Result<u32, String> {
        self.bytes::<4>().map(u32::from_le_bytes)
    }

    fn prim(&mut self, p: Prim) -> Result<f64, String> {
        Ok(match p {
            Prim::Bool | Prim::U8 => f64::from(self.bytes::<1>()?[0]),
            Prim::I8 => f64::from(self.bytes::<1>()?[0] as i8),
            Prim::I16 => f64::from(i16::from_le_bytes(self.bytes()?)),
            Prim::U16 => f64::from(u16::from_le_bytes(self.bytes()?)),
            Prim::I32 => f64::from(i32::from_le_bytes(self.bytes()?)),
            Prim::U32 => f64::from(u32::from_le_bytes(self.bytes()?)),
            // integers beyond 2^53 round to the nearest double, as every numeric tool reads them
            Prim::I64 => i64::from_le_bytes(self.bytes()?) as f64,
            Prim::U64 => u64::from_le_bytes(self.bytes()?) as f64,
            Prim::F32 => f64::from(f32::from_le_bytes(self.bytes()?)),
            Prim::F64 => f64::from_le_bytes(self.bytes()?),
        })
    }
}
