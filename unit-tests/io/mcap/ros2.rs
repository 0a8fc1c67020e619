//! Unit tests of [`frfkit::io::mcap::ros2`].

#![allow(unused_imports)]

pub(crate) use frfkit::io::mcap::leaves::{self, Leaves, MAX_ARRAY_COLUMNS, MAX_DEPTH};
pub use frfkit::io::mcap::ros2::*;
pub(crate) use std::collections::BTreeMap;

mod tests {
    use super::*;

    /// A CDR writer for the tests: values aligned to their size after the 4-byte header.
    struct W {
        b: Vec<u8>,
        le: bool,
    }

    impl W {
        fn new(le: bool) -> W {
            W { b: vec![0, u8::from(le), 0, 0], le }
        }
        fn put(&mut self, bytes_le: &[u8]) -> &mut W {
            while !(self.b.len() - 4).is_multiple_of(bytes_le.len()) {
                self.b.push(0xAA); // padding need not be zero
            }
            let mut v = bytes_le.to_vec();
            if !self.le {
                v.reverse();
            }
            self.b.extend(v);
            self
        }
        fn string(&mut self, s: &str) -> &mut W {
            self.put(&(s.len() as u32 + 1).to_le_bytes());
            self.b.extend(s.as_bytes());
            self.b.push(0);
            self
        }
    }

    /// Leaf names, values and time stamp of one message.
    type Read = (Vec<String>, Vec<f64>, Option<i64>);

    fn read(plan: &Plan, data: &[u8]) -> Result<Read, String> {
        let mut out = Vec::new();
        let mut leaves = Leaves::new(&mut out, true);
        plan.walk(data, &mut leaves)?;
        let time = leaves.time_ns;
        let (names, _) = leaves.names();
        Ok((names, out, time))
    }

    const TEXT: &str = "# a message of every kind the decoder meets
uint8 MODE_A=1
string GREETING=\"a # b = c\"
int8 small -3
char c
float64 x
string<=8 label
uint16[3] triple
byte[] blob
Part[<=2] parts
Empty nothing
bool flag
Stamp stamp
int64 big
================================================================================
MSG: demo/Part
uint32 id
float32 w
================================================================================
MSG: demo/Empty
================================================================================
MSG: demo/Stamp
int32 sec
uint32 nanosec
";

    fn message(le: bool, blob: usize, parts: usize) -> Vec<u8> {
        let mut w = W::new(le);
        w.put(&(-3i8).to_le_bytes()).put(b"A").put(&2.5f64.to_le_bytes());
        w.string("abc");
        for v in [7u16, 8, 9] {
            w.put(&v.to_le_bytes());
        }
        w.put(&(blob as u32).to_le_bytes());
        w.b.extend((0..blob).map(|i| i as u8));
        w.put(&(parts as u32).to_le_bytes());
        for k in 0..parts {
            w.put(&(k as u32 + 10).to_le_bytes()).put(&(0.25f32 * k as f32).to_le_bytes());
        }
        w.put(&[0]).put(&[1]); // the empty message's byte, the flag
        w.put(&12i32.to_le_bytes()).put(&345_000_000u32.to_le_bytes());
        w.put(&(-(1i64 << 40)).to_le_bytes());
        w.b
    }

    #[test]
    fn every_field_kind_reads_in_either_byte_order() {
        let plan = Plan::compile("demo/msg/All", TEXT.as_bytes(), None).unwrap();
        for le in [true, false] {
            let (names, values, time) = read(&plan, &message(le, 3, 2)).unwrap();
            let expected = [
                ("small", -3.0),
                ("c", 65.0),
                ("x", 2.5),
                ("triple.0", 7.0),
                ("triple.1", 8.0),
                ("triple.2", 9.0),
                ("blob.0", 0.0),
                ("blob.1", 1.0),
                ("blob.2", 2.0),
                ("parts.0.id", 10.0),
                ("parts.0.w", 0.0),
                ("parts.1.id", 11.0),
                ("parts.1.w", 0.25),
                ("nothing.structure_needs_at_least_one_member", 0.0),
                ("stamp.sec", 12.0),
                ("stamp.nanosec", 345e6),
                ("big", -(2f64.powi(40))),
            ];
            let got: Vec<(&str, f64)> = names.iter().map(String::as_str).zip(values).collect();
            assert_eq!(got, expected, "little-endian {le}");
            assert_eq!(time, None);
        }
        // the time stamp by its path: not a column then
        let timed = Plan::compile("demo/msg/All", TEXT.as_bytes(), Some("stamp")).unwrap();
        let (names, _, time) = read(&timed, &message(true, 3, 2)).unwrap();
        assert_eq!(time, Some(12_345_000_000));
        assert!(!names.iter().any(|n| n.starts_with("stamp")));
        for bad in ["x.y", "label", "stamp.sec.z", "parts", "nowhere"] {
            let e = Plan::compile("demo/msg/All", TEXT.as_bytes(), Some(bad)).unwrap_err();
            assert!(e.contains(&format!("no time field '{bad}'")), "{e}");
        }
    }

    #[test]
    fn long_arrays_are_read_past_and_bounds_and_counts_are_checked() {
        let plan = Plan::compile("demo/msg/All", TEXT.as_bytes(), None).unwrap();
        // 300 bytes of blob: no columns, and the fields after it still in place
        let (names, values, _) = read(&plan, &message(true, 300, 1)).unwrap();
        assert!(!names.iter().any(|n| n.starts_with("blob")));
        assert_eq!(names[names.len() - 1], "big");
        assert_eq!(values[values.len() - 1], -(2f64.powi(40)));
        // a bounded sequence over its bound, and a cut message at every length
        let e = read(&plan, &message(true, 0, 3)).unwrap_err();
        assert!(e.contains("sequence 'parts' has 3 elements, beyond its bound 2"), "{e}");
        let whole = message(true, 2, 2);
        for n in 0..whole.len() {
            assert!(read(&plan, &whole[..n]).is_err(), "cut at {n}");
        }
        // the lengths of the sequences holding numbers, for the shape check
        let mut out = Vec::new();
        let mut leaves = Leaves::new(&mut out, false);
        plan.walk(&message(true, 300, 1), &mut leaves).unwrap();
        assert_eq!(leaves.lens, [257, 1]);
        assert!(
            leaves
                .same_shape(&[257, 2])
                .unwrap_err()
                .contains("numeric array 2 has 1 elements, 2 in the first message")
        );
    }

    #[test]
    fn definitions_it_cannot_use_are_refused_with_the_reason() {
        for (text, needle) in [
            ("float64 x\nPart p\n", "field 'p' has the type 'demo/Part', which the schema does not define"),
            ("float64 x\n======\nfloat64 y\n", "not followed by 'MSG: package/Type'"),
            ("float64[2 x\n", "line 1: unclosed '['"),
            ("float64[<=k] x\n", "bad bound"),
            ("float64\n", "expected 'type name'"),
            ("wstring w\n", "'w' is a wstring"),
            ("A a\n======\nMSG: demo/A\nB b\n======\nMSG: demo/B\nA a\n", "contains itself"),
        ] {
            let e = Plan::compile("demo/msg/Bad", text.as_bytes(), None).unwrap_err();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
        // recursive even through a sequence: rosidl forbids it, and so does the decoder
        assert!(Plan::compile("demo/msg/Tree", b"float64 v\nTree[] kids\n", None).is_err());
        // std_msgs/Header by its short name, and package/msg/Type spelled in full
        let text = format!(
            "Header h\ndemo/msg/P p\n{}\nMSG: std_msgs/Header\nint32 s\n{}\nMSG: demo/msg/P\nint32 q\n",
            "=".repeat(80),
            "=".repeat(80)
        );
        let plan = Plan::compile("demo/msg/H", text.as_bytes(), None).unwrap();
        let mut w = W::new(true);
        w.put(&5i32.to_le_bytes()).put(&6i32.to_le_bytes());
        assert_eq!(read(&plan, &w.b).unwrap().1, [5.0, 6.0]);
        // headers that are not XCDR1
        for (head, needle) in [([0, 3], "PL_CDR"), ([0, 7], "XCDR2"), ([1, 0], "not CDR")] {
            let mut m = w.b.clone();
            m[..2].copy_from_slice(&head);
            assert!(read(&plan, &m).unwrap_err().contains(needle));
        }
        assert!(read(&plan, &[0, 1]).unwrap_err().contains("shorter than the 4-byte CDR header"));
    }
}
