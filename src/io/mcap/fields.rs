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
pub struct Fields {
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
    pub fn new(paths: &[Vec<String>]) -> Fields {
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
    pub fn read(&self, msg: &[u8], out: &mut Vec<f64>) -> Option<()> {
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
