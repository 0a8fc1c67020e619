//! Unit tests of [`frfkit::io::mcap::protobuf`].

#![allow(unused_imports)]

pub(crate) use frfkit::io::mcap::leaves::{self, Leaves, MAX_ARRAY_COLUMNS, MAX_DEPTH};
pub use frfkit::io::mcap::protobuf::*;
pub(crate) use prost_reflect::{
    DescriptorPool, DynamicMessage, FieldDescriptor, Kind, MessageDescriptor, ReflectMessage, Value,
};

mod tests {
    use super::*;

    /// The fixture's schema: frfkit.test.PlantSample (fixtures/mcap/write_ros2_protobuf.py):
    /// stamp = 1 (Timestamp), note = 2, u = 3, y = 4 (declared before u), pair = 5 (repeated
    /// double), inner = 6 {r1 = 1}, count = 7 (sint32), valid = 8, mode = 9 (enum).
    fn schema() -> Vec<u8> {
        let path = crate::testutil::repo().join("fixtures/mcap/second-order-protobuf.mcap");
        let summary = mcap::Summary::read(&std::fs::read(path).unwrap()).unwrap().unwrap();
        summary.schemas.values().next().unwrap().data.to_vec()
    }

    fn varint(mut v: u64, out: &mut Vec<u8>) {
        while v >= 0x80 {
            out.push((v as u8) | 0x80);
            v >>= 7;
        }
        out.push(v as u8);
    }

    fn double(field: u64, x: f64, out: &mut Vec<u8>) {
        varint(field << 3 | 1, out);
        out.extend(x.to_le_bytes());
    }

    fn bytes(field: u64, b: &[u8], out: &mut Vec<u8>) {
        varint(field << 3 | 2, out);
        varint(b.len() as u64, out);
        out.extend(b);
    }

    /// Leaf names, values, sequence lengths and time stamp of one message.
    type Read = (Vec<String>, Vec<f64>, Vec<u32>, Option<i64>);

    fn read(plan: &Plan, m: &[u8]) -> Result<Read, String> {
        let mut out = Vec::new();
        let mut leaves = Leaves::new(&mut out, true);
        plan.walk(m, &mut leaves)?;
        let time = leaves.time_ns;
        let (names, lens) = leaves.names();
        Ok((names, out, lens, time))
    }

    #[test]
    fn the_wire_format_in_its_variants_reads_as_protobuf_defines_it() {
        let plan = Plan::compile("frfkit.test.PlantSample", &schema(), None).unwrap();
        let mut m = Vec::new();
        double(3, 1.5, &mut m); // u
        varint(99 << 3, &mut m); // an unknown field: skipped
        varint(12345, &mut m);
        double(4, -2.0, &mut m); // y
        double(4, 8.0, &mut m); // y again: the last one holds
        double(5, 0.1, &mut m); // pair, unpacked
        let packed: Vec<u8> = [0.2f64, 0.3].iter().flat_map(|x| x.to_le_bytes()).collect();
        bytes(5, &packed, &mut m); // ... and packed: appended
        let mut inner = Vec::new();
        double(1, 7.0, &mut inner);
        bytes(6, &inner, &mut m);
        bytes(2, b"text", &mut m);
        varint(7 << 3, &mut m);
        varint(5, &mut m); // sint32 -3 by zigzag
        varint(8 << 3, &mut m);
        varint(1, &mut m);
        let (names, values, lens, time) = read(&plan, &m).unwrap();
        let got: Vec<(&str, f64)> = names.iter().map(String::as_str).zip(values).collect();
        assert_eq!(
            got,
            [
                ("stamp.seconds", 0.0),
                ("stamp.nanos", 0.0),
                ("y", 8.0),
                ("u", 1.5),
                ("pair.0", 0.1),
                ("pair.1", 0.2),
                ("pair.2", 0.3),
                ("inner.r1", 7.0),
                ("count", -3.0)
            ]
        );
        assert_eq!((lens, time), (vec![3], None));
        // an empty message: every field its default, no pair
        let (names, values, lens, _) = read(&plan, &[]).unwrap();
        assert_eq!(names, ["stamp.seconds", "stamp.nanos", "y", "u", "inner.r1", "count"]);
        assert_eq!((values, lens), (vec![0.0; 6], vec![0]));
        // timed by the stamp (then not a column), or by a number of seconds
        let timed = Plan::compile("frfkit.test.PlantSample", &schema(), Some("stamp")).unwrap();
        let mut stamp = Vec::new();
        varint(1 << 3, &mut stamp);
        varint(12, &mut stamp);
        varint(2 << 3, &mut stamp);
        varint(345_000_000, &mut stamp);
        let mut s = Vec::new();
        bytes(1, &stamp, &mut s);
        let (names, _, _, time) = read(&timed, &s).unwrap();
        assert_eq!((names[0].as_str(), time), ("y", Some(12_345_000_000)));
        let by_u = Plan::compile("frfkit.test.PlantSample", &schema(), Some("u")).unwrap();
        assert_eq!(read(&by_u, &m).unwrap().3, Some(1_500_000_000));
        for bad in ["note", "valid", "pair", "stamp.seconds.x", "nowhere", "inner"] {
            let e = Plan::compile("frfkit.test.PlantSample", &schema(), Some(bad)).err().unwrap();
            assert!(e.contains(&format!("no time field '{bad}'")), "{e}");
        }
        // damaged messages, cut at every length of m where protobuf can tell
        for n in [1, 5, m.len() - 1] {
            assert!(read(&plan, &m[..n]).unwrap_err().contains("not a valid message"), "cut at {n}");
        }
    }
}
