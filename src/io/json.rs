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
    if has_null(&v) {
        return Err(Error::numerical("refusing to write a non-finite number (NaN or infinity) to JSON"));
    }
    let mut out = String::new();
    write_value(&mut out, &v, 0);
    out.push('\n');
    Ok(out)
}

fn has_null(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Array(a) => a.iter().any(has_null),
        Value::Object(o) => o.values().any(has_null),
        _ => false,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_and_layout_is_stable() {
        let xs = vec![0.1, 1.0 / 3.0, 1e-300, -2.5e17, 5e-324, 0.30000000000000004];
        let s =
            to_pretty_string(&serde_json::json!({"x": xs, "m": [[1.0, 2.0], [3.0, 4.0]], "e": []})).unwrap();
        let back: Value = serde_json::from_str(&s).unwrap();
        let got: Vec<f64> = back["x"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(got, xs);
        assert!(s.contains("\"m\": [\n    [1.0, 2.0],\n    [3.0, 4.0]\n  ]"), "{s}");
        assert!(to_pretty_string(&serde_json::json!({"x": f64::NAN})).is_err());
        assert!(to_pretty_string(&vec![f64::INFINITY]).is_err());
    }
}
