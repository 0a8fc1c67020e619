//! Unit tests of [`frfkit::io::mdf`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::io::mdf::blocks::*;
pub(crate) use frfkit::io::mdf::records::*;
pub use frfkit::io::mdf::*;
pub(crate) use frfkit::io::source::{Clock, ExperimentSource, Timing, check_rate};
pub(crate) use std::collections::BTreeSet;
pub(crate) use std::fs::File;
pub(crate) use std::io::{BufReader, Read, Seek, SeekFrom};
pub(crate) use std::path::{Path, PathBuf};

mod tests {
    use super::*;

    fn fixture(name: &str) -> PathBuf {
        crate::testutil::repo().join("fixtures/mdf").join(name)
    }

    fn all_rows(src: &mut MdfSource, names: &[&str]) -> (Vec<Vec<f64>>, Timing) {
        crate::testutil::stream_rows(src, names)
    }

    #[test]
    fn conversions_give_the_physical_values_asammdf_reads() {
        // fixtures/mdf/write_fixture.py: int16 counts through linear and rational conversions,
        // uint32 with an offset, float32, big-endian int16 and float64; the CSV holds what asammdf reads back (shortest repr)
        let mut src = MdfSource::open(&fixture("second-order-conversions.mf4")).unwrap();
        let text = std::fs::read_to_string(fixture("second-order-conversions.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header, ["t", "u", "y", "y_rational", "u_u32", "y_f32", "u_be", "y_be"]);
        let (rows, timing) = all_rows(&mut src, &header[1..]);
        assert_eq!((rows.len(), timing.fs_hz, timing.t0), (2000, 50.0, 0.0));
        for (k, (line, row)) in lines.zip(&rows).enumerate() {
            let want: Vec<f64> = line.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            for (j, (w, g)) in want.iter().zip(row).enumerate() {
                assert_eq!(w.to_bits(), g.to_bits(), "row {k}, {}: asammdf {w}, frfkit {g}", header[j + 1]);
            }
        }
    }

    #[test]
    fn integers_at_any_bit_offset_and_byte_order_and_invalidation_bits() {
        let int = |byte, bit, bits, signed, big| Channel {
            name: "x".into(),
            raw: Raw::Int { byte, bit, bits, signed, big },
            conv: Conv::Identity,
            inval: None,
        };
        // a 12-bit field at bit 4 of byte 1: the two bytes 1..3 hold it, shifted by 4
        let mut rec = [0u8; 6];
        let v: u32 = 0xABC;
        let word = v << 4;
        rec[1..4].copy_from_slice(&word.to_le_bytes()[..3]);
        assert_eq!(int(1, 4, 12, false, false).value(&rec, 6, 0), Some(f64::from(0xABC)));
        assert_eq!(int(1, 4, 12, true, false).value(&rec, 6, 0), Some(f64::from(0xABC) - 4096.0));
        let mut be = [0u8; 6];
        be[1..3].copy_from_slice(&(word as u16).to_be_bytes());
        assert_eq!(int(1, 4, 12, false, true).value(&be, 6, 0), Some(f64::from(0xABC)));
        // 64-bit values, one at a bit offset (9 bytes)
        let mut wide = [0u8; 9];
        wide[..8].copy_from_slice(&(-5i64).to_le_bytes());
        assert_eq!(int(0, 0, 64, true, false).value(&wide, 9, 0), Some(-5.0));
        assert_eq!(int(0, 0, 64, false, false).value(&wide, 9, 0), Some(u64::MAX as f64));
        let shifted = ((1u128 << 63 | 3) << 3).to_le_bytes();
        assert_eq!(int(0, 3, 64, false, false).value(&shifted[..9], 9, 0), Some((1u64 << 63 | 3) as f64));
        // a float, big-endian, through a linear conversion; the invalidation bit after the data
        let mut f = Channel {
            name: "f".into(),
            raw: Raw::Float { byte: 0, wide: true, big: true },
            conv: Conv::Linear(1.0, 2.0),
            inval: Some(9),
        };
        let mut rec = [0u8; 10];
        rec[..8].copy_from_slice(&1.25f64.to_be_bytes());
        assert_eq!(f.value(&rec, 8, 0), Some(3.5));
        rec[9] = 0b10;
        assert_eq!(f.value(&rec, 8, 0), None);
        f.inval = Some(8);
        assert_eq!(f.value(&rec, 8, 0), Some(3.5));
        // a virtual master: the record index through its conversion
        let t = Channel { name: "t".into(), raw: Raw::Index, conv: Conv::Linear(0.5, 0.001), inval: None };
        assert_eq!(t.value(&[], 0, 2000), Some(2.5));
    }

    #[test]
    fn transposed_bytes_return_to_record_order() {
        // 3 records of 4 bytes stored column by column, and 2 bytes left over as they are
        let records: Vec<u8> = (0..14).collect();
        let mut stored = Vec::new();
        for c in 0..4 {
            for r in 0..3 {
                stored.push(records[r * 4 + c]);
            }
        }
        stored.extend([12, 13]);
        assert_eq!(untranspose(&stored, 4), records);
    }

    #[test]
    fn the_plain_and_compressed_fixtures_hold_the_same_records() {
        let (plain, _) =
            all_rows(&mut MdfSource::open(&fixture("second-order.mf4")).unwrap(), &["r1", "u", "y"]);
        for name in [
            "second-order-deflate.mf4",
            "second-order-transposed.mf4",
            "second-order-fragmented.mf4",
            "second-order-groups.mf4",
        ] {
            let (rows, timing) = all_rows(&mut MdfSource::open(&fixture(name)).unwrap(), &["r1", "u", "y"]);
            assert_eq!(rows, plain, "{name}");
            assert_eq!(timing.fs_hz, 50.0);
        }
    }
}
