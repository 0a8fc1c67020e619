//! The wanted numeric fields of a JSON message, read without building a value tree.
//!
//! [`Fields::read`] walks a message of the common shape — an object whose values are numbers,
//! strings without escapes, `true`/`false`/`null` or nested objects of the same kind — and
//! stores the wanted leaves. It accepts only text that is valid JSON of that shape and whose
//! wanted leaves are all numbers; for anything else (arrays, escapes, non-ASCII keys, a missing
//! or non-numeric wanted field, invalid JSON) it returns `None` and the caller parses the
//! message with `serde_json`, which reads it or words the error. Numbers follow the JSON
//! grammar (RFC 8259 §6) and are converted as `serde_json` (with `float_roundtrip`) converts
//! them: correctly rounded (`fast-float2`); integers of up to 18 digits exactly, through `i64`.
//! A key given twice keeps its last value, as `serde_json`'s map does.

/// The wanted leaves of a channel as a tree of keys; node 0 is the message object.
pub(super) struct Fields {
    nodes: Vec<Vec<(Vec<u8>, Target)>>,
    leaves: usize,
}

#[derive(Clone, Copy)]
enum Target {
    /// A wanted number: its slot.
    Leaf(usize),
    /// An object holding wanted leaves: its node.
    Node(usize),
}

/// Nesting beyond which the walk leaves the message to `serde_json`.
const MAX_DEPTH: usize = 32;

impl Fields {
    /// The leaves at `paths` (keys from the message object down), slot `i` for `paths[i]`.
    pub(super) fn new(paths: &[Vec<String>]) -> Fields {
        let mut nodes: Vec<Vec<(Vec<u8>, Target)>> = vec![Vec::new()];
        for (slot, path) in paths.iter().enumerate() {
            let mut node = 0;
            for (depth, key) in path.iter().enumerate() {
                let key = key.as_bytes().to_vec();
                if depth + 1 == path.len() {
                    nodes[node].push((key, Target::Leaf(slot)));
                    break;
                }
                let found = nodes[node].iter().find_map(|(k, t)| match t {
                    Target::Node(n) if *k == key => Some(*n),
                    _ => None,
                });
                node = match found {
                    Some(n) => n,
                    None => {
                        nodes.push(Vec::new());
                        let n = nodes.len() - 1;
                        nodes[node].push((key, Target::Node(n)));
                        n
                    }
                };
            }
        }
        Fields { nodes, leaves: paths.len() }
    }

    /// The wanted leaves of `msg` appended to `out` in slot order, or `None` (module doc).
    pub(super) fn read(&self, msg: &[u8], out: &mut Vec<f64>) -> Option<()> {
        let before = out.len();
        out.resize(before + self.leaves, f64::NAN);
        let mut filled = 0u64; // bit per slot (up to 64 wanted leaves; more go to serde_json)
        let done = self.leaves <= 64
            && (|| {
                let mut w = Walk { b: msg, i: 0, fields: self, out: &mut out[before..], filled: &mut filled };
                w.ws();
                w.object(Some(0), 0)?;
                w.ws();
                (w.i == msg.len()).then_some(())
            })()
            .is_some()
            && filled.count_ones() as usize == self.leaves;
        if done {
            Some(())
        } else {
            out.truncate(before);
            None
        }
    }
}

struct Walk<'a> {
    b: &'a [u8],
    i: usize,
    fields: &'a Fields,
    out: &'a mut [f64],
    filled: &'a mut u64,
}

impl<'a> Walk<'a> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    fn ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> Option<()> {
        (self.peek()? == c).then(|| self.i += 1)
    }

    /// A string without escapes, control characters or non-ASCII bytes; its bytes.
    fn string(&mut self) -> Option<&'a [u8]> {
        self.eat(b'"')?;
        let (b, start) = (self.b, self.i);
        let len = b[start..].iter().position(|&c| c == b'"' || c == b'\\' || !(0x20..0x80).contains(&c))?;
        self.i = start + len;
        self.eat(b'"')?;
        Some(&b[start..start + len])
    }

    /// An object at `node` (`None`: none of its leaves is wanted).
    fn object(&mut self, node: Option<usize>, depth: usize) -> Option<()> {
        if depth > MAX_DEPTH {
            return None;
        }
        self.eat(b'{')?;
        self.ws();
        if self.eat(b'}').is_some() {
            return Some(());
        }
        loop {
            let key = self.string()?;
            let target =
                node.and_then(|n| self.fields.nodes[n].iter().find(|(k, _)| k == key).map(|(_, t)| *t));
            self.ws();
            self.eat(b':')?;
            self.ws();
            match (self.peek()?, target) {
                (b'{', Some(Target::Node(n))) => self.object(Some(n), depth + 1)?,
                (b'{', None) => self.object(None, depth + 1)?,
                (b'-' | b'0'..=b'9', Some(Target::Leaf(slot))) => {
                    self.out[slot] = self.number()?;
                    *self.filled |= 1 << slot;
                }
                (b'-' | b'0'..=b'9', None) => {
                    self.number()?;
                }
                (b'"', None) => {
                    self.string()?;
                }
                (b't', None) => self.literal(b"true")?,
                (b'f', None) => self.literal(b"false")?,
                (b'n', None) => self.literal(b"null")?,
                _ => return None, // arrays, or a wanted field of another kind: serde_json
            }
            self.ws();
            match self.peek()? {
                b',' => {
                    self.i += 1;
                    self.ws();
                }
                b'}' => {
                    self.i += 1;
                    return Some(());
                }
                _ => return None,
            }
        }
    }

    fn literal(&mut self, word: &[u8]) -> Option<()> {
        self.b[self.i..].starts_with(word).then(|| self.i += word.len())
    }

    /// A JSON number: `-? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?`.
    fn number(&mut self) -> Option<f64> {
        let start = self.i;
        let digits = |w: &mut Self| {
            let from = w.i;
            while matches!(w.peek(), Some(b'0'..=b'9')) {
                w.i += 1;
            }
            w.i - from
        };
        let negative = self.eat(b'-').is_some();
        let int_start = self.i;
        let n = digits(self);
        if n == 0 || (n > 1 && self.b[int_start] == b'0') {
            return None;
        }
        let mut integer = true;
        if self.eat(b'.').is_some() {
            integer = false;
            if digits(self) == 0 {
                return None;
            }
        }
        if matches!(self.peek(), Some(b'e' | b'E')) {
            integer = false;
            self.i += 1;
            if matches!(self.peek(), Some(b'+' | b'-')) {
                self.i += 1;
            }
            if digits(self) == 0 {
                return None;
            }
        }
        let text = &self.b[start..self.i];
        if integer {
            // serde_json keeps an integer as i64/u64 and converts it with `as f64`; -0 and long
            // integers are left to it
            if n > 18 || (negative && n == 1 && self.b[int_start] == b'0') {
                return None;
            }
            let v = std::str::from_utf8(text).ok()?.parse::<i64>().ok()?;
            return Some(v as f64);
        }
        fast_float2::parse::<f64, _>(text).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    /// What serde_json makes of `msg` at `paths` (all numbers), or `None`.
    fn by_serde(msg: &str, paths: &[Vec<String>]) -> Option<Vec<f64>> {
        let v: Value = serde_json::from_str(msg).ok()?;
        paths.iter().map(|p| p.iter().try_fold(&v, |x, k| x.get(k))?.as_f64()).collect()
    }

    fn paths(list: &[&str]) -> Vec<Vec<String>> {
        list.iter().map(|p| p.split('.').map(str::to_string).collect()).collect()
    }

    #[test]
    fn reads_what_serde_json_reads_and_leaves_the_rest_to_it() {
        let want = paths(&["x", "nested.y", "nested.deep.z"]);
        let f = Fields::new(&want);
        let cases = [
            r#"{"x": 1.5, "nested": {"y": -2, "deep": {"z": 3e-7}}}"#,
            r#" { "s" : "text", "x" :0.1,"nested":{"deep":{"z":1E+300},"y":7},"b":true,"n":null,"f":false } "#,
            r#"{"x": 1, "x": 2, "nested": {"y": 0, "deep": {"z": -0.0}}}"#,
            r#"{"x": 9007199254740993, "nested": {"y": 123456789012345678, "deep": {"z": 2.2250738585072011e-308}}}"#,
            r#"{"x": 0.30000000000000004, "nested": {"y": 1.7976931348623157e308, "deep": {"z": 5e-324}}}"#,
            r#"{"x": 1, "other": {"a": {"b": [1, 2]}}, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": -0, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": 12345678901234567890123, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": "1", "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": null, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": 1, "nested": {"y": 0}}"#,
            r#"{"x": 1, "nested": {"y": 0, "deep": {"z": 0}},}"#,
            r#"{"x": 01, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": 1., "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": .5, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": +1, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": 1e, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": NaN, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x\u0041": 1, "x": 2, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": 1, "nested": {"y": 0, "deep": {"z": 0}}} trailing"#,
            r#"{"x": 1 "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"{"x": 1, "nested": {"y": 0, "deep": {"z": 0}}"#,
            r#"{"x": tru, "nested": {"y": 0, "deep": {"z": 0}}}"#,
            r#"[1, 2]"#,
            "",
        ];
        let mut fast_reads = 0;
        for msg in cases {
            let mut out = vec![42.0];
            let got = f.read(msg.as_bytes(), &mut out).map(|()| out[1..].to_vec());
            let serde = by_serde(msg, &want);
            match got {
                Some(v) => {
                    fast_reads += 1;
                    let s = serde.unwrap_or_else(|| panic!("read {msg} that serde_json refuses"));
                    assert_eq!(
                        v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                        s.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                        "{msg}"
                    );
                }
                None => assert_eq!(out, [42.0], "{msg}: nothing appended when left to serde_json"),
            }
        }
        assert_eq!(fast_reads, 5, "the well-formed messages of the common shape are read");
    }

    #[test]
    fn mutated_messages_are_read_only_when_serde_json_reads_them_the_same() {
        // byte flips, insertions and deletions of well-formed messages: whenever the walk reads
        // one, serde_json reads the same numbers from it; otherwise nothing is appended
        let want = paths(&["x", "n.y"]);
        let f = Fields::new(&want);
        let base = [
            r#"{"x": 1.25, "n": {"y": -3e-2, "s": "ok"}, "b": [1], "t": true}"#,
            r#"{"n":{"y":10},"x":-0.5,"z":null}"#,
            r#" {"x" : 7 , "n" : { "y" : 2.5E+3 } , "f" : false } "#,
        ];
        let alphabet = b"{}[]\":,.-+eE0123456789 \tntrufals\\x";
        let mut rng = crate::rng::SeededRng::new(5, crate::rng::Stream::Study(91));
        let (mut read, mut tried) = (0, 0);
        for _ in 0..60_000 {
            let mut m = base[rng.below(base.len() as u64) as usize].as_bytes().to_vec();
            for _ in 0..1 + rng.below(3) {
                let at = rng.below(m.len() as u64) as usize;
                let c = alphabet[rng.below(alphabet.len() as u64) as usize];
                match rng.below(3) {
                    0 => m[at] = c,
                    1 => m.insert(at, c),
                    _ => {
                        m.remove(at);
                    }
                }
            }
            tried += 1;
            let mut out = Vec::new();
            let Some(()) = f.read(&m, &mut out) else {
                assert!(out.is_empty());
                continue;
            };
            read += 1;
            let text = std::str::from_utf8(&m).unwrap();
            let s =
                by_serde(text, &want).unwrap_or_else(|| panic!("read {text:?}, which serde_json refuses"));
            assert_eq!((out[0].to_bits(), out[1].to_bits()), (s[0].to_bits(), s[1].to_bits()), "{text:?}");
        }
        // the first base holds an array (always left to serde_json); of the others ~7 % survive
        assert!(read > tried / 40, "{read} of {tried} mutants read: the walk is exercised");
    }

    #[test]
    fn random_numbers_convert_bit_for_bit_as_serde_json_converts_them() {
        let f = Fields::new(&paths(&["a", "b"]));
        let mut rng = crate::rng::SeededRng::new(11, crate::rng::Stream::Study(90));
        for _ in 0..100_000 {
            let bits = rng.below(u64::MAX);
            let x = f64::from_bits(bits);
            if !x.is_finite() {
                continue;
            }
            let exp = rng.below(40) as i32 - 20;
            // shortest round-trip text, plain (`{}`) or scientific (`{:e}`)
            let a = if bits.is_multiple_of(2) { format!("{x}") } else { format!("{x:e}") };
            let msg = format!(r#"{{"a": {a}, "b": {}e{exp}}}"#, (bits % 1_000_000) as f64 / 1000.0);
            let mut out = Vec::new();
            if f.read(msg.as_bytes(), &mut out).is_none() {
                // only integers too long for i64 are left to serde_json
                let digits = a.trim_start_matches('-');
                assert!(digits.len() > 18 && digits.bytes().all(|c| c.is_ascii_digit()), "{msg}");
                continue;
            }
            let s = by_serde(&msg, &paths(&["a", "b"])).unwrap();
            assert_eq!((out[0].to_bits(), out[1].to_bits()), (s[0].to_bits(), s[1].to_bits()), "{msg}");
        }
    }
}
