//! The JSON printer of every frfkit file: sorted keys, arrays of numbers on few lines.
//!
//! Numbers are printed by `serde_json` (the `ryu` shortest round-trip algorithm), so a value
//! read back is bit-identical. Non-finite numbers cannot be represented in JSON and are
//! refused rather than silently written as `null`.

use crate::error::{Error, Result};
use serde::Serialize;
use serde_json::Value;

/// Serialize `value` to frfkit's JSON layout: objects one key per line, arrays of scalars
/// wrapped at about 100 columns, arrays of arrays one element per line. Ends with a newline.
///
/// # Errors
/// A value that cannot be serialized, or a non-finite number.
pub fn to_pretty_string<T: Serialize>(value: &T) -> Result<String> {
    let v = serde_json::to_value(value).map_err(|e| Error::numerical(format!("cannot serialize: {e}")))?;
    if let Some(at) = first_null(&v) {
        return Err(Error::numerical(format!(
            "refusing to write a non-finite number (NaN or infinity: an overflow in the computation) as '{at}'"
        )));
    }
    let mut out = String::new();
    write_value(&mut out, &v, 0);
    out.push('\n');
    Ok(out)
}

/// `head` then `rest` as a path: `a` + `b` = `a.b`, `a` + `[0]` = `a[0]`.
fn join(head: &str, rest: &str) -> String {
    if rest.is_empty() || rest.starts_with('[') { format!("{head}{rest}") } else { format!("{head}.{rest}") }
}

/// Where the first `null` (a non-finite number serde_json turned into one) is:
/// `closed_loop[0].peaks.ks.value`.
fn first_null(v: &Value) -> Option<String> {
    match v {
        Value::Null => Some(String::new()),
        Value::Array(a) => {
            a.iter().enumerate().find_map(|(k, x)| first_null(x).map(|p| join(&format!("[{k}]"), &p)))
        }
        Value::Object(o) => o.iter().find_map(|(k, x)| first_null(x).map(|p| join(k, &p))),
        _ => None,
    }
}

fn scalar(v: &Value) -> String {
    serde_json::to_string(v).expect("scalars serialize")
}

fn write_value(out: &mut String, v: &Value, indent: usize) {
    let pad = |n: usize| " ".repeat(n);
    match v {
        Value::Array(a) if a.is_empty() => out.push_str("[]"),
        Value::Array(a) if a.iter().all(|x| !x.is_array() && !x.is_object()) => {
            out.push('[');
            let mut col = indent + 1;
            for (i, x) in a.iter().enumerate() {
                let s = scalar(x);
                if i > 0 {
                    out.push(',');
                    if col + s.len() + 2 > 100 {
                        out.push('\n');
                        out.push_str(&pad(indent + 1));
                        col = indent + 1;
                    } else {
                        out.push(' ');
                        col += 2;
                    }
                }
                col += s.len();
                out.push_str(&s);
            }
            out.push(']');
        }
        Value::Array(a) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                out.push_str(&pad(indent + 2));
                write_value(out, x, indent + 2);
                out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(indent));
            out.push(']');
        }
        Value::Object(o) if o.is_empty() => out.push_str("{}"),
        Value::Object(o) => {
            out.push_str("{\n");
            for (i, (k, x)) in o.iter().enumerate() {
                out.push_str(&pad(indent + 2));
                out.push_str(&serde_json::to_string(k).expect("keys serialize"));
                out.push_str(": ");
                write_value(out, x, indent + 2);
                out.push_str(if i + 1 < o.len() { ",\n" } else { "\n" });
            }
            out.push_str(&pad(indent));
            out.push('}');
        }
        _ => out.push_str(&scalar(v)),
    }
}

/// Parse JSON text into a [`Value`], refusing an object with a key twice (as every typed
/// reader of frfkit does; `serde_json::Value` alone keeps the last silently).
///
/// # Errors
/// Invalid JSON, or a duplicate key (named, with its line and column).
pub fn parse_strict(bytes: &[u8]) -> std::result::Result<Value, serde_json::Error> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let v = <Strict as serde::Deserialize>::deserialize(&mut de)?;
    de.end()?;
    Ok(v.0)
}

/// A [`Value`] whose objects have distinct keys.
struct Strict(Value);

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = Value;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_str<E>(self, v: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> std::result::Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> std::result::Result<Value, A::Error> {
        let mut out = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let Strict(v) = map.next_value()?;
            if out.contains_key(&key) {
                return Err(serde::de::Error::custom(format!(
                    "duplicate key '{}'",
                    super::names::clip(&key)
                )));
            }
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}
