//! Unit tests of [`frfkit::io::mat::read`].

#![allow(unused_imports)]

pub(crate) use flate2::read::ZlibDecoder;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::mat::read::*;
pub(crate) use frfkit::io::mat::{COMPLEX, MI_INT8, MI_INT32, MI_MATRIX, MI_UINT32};
pub(crate) use frfkit::io::source::{Clock, ExperimentSource, Timing, check_rate, snap_rate};
pub(crate) use std::fs::File;
pub(crate) use std::io::{BufReader, Read, Seek, SeekFrom};
pub(crate) use std::path::{Path, PathBuf};

mod tests {
    use super::super::{MX_DOUBLE, element, header, matrix};
    use super::*;
    use crate::io::experiment::collect;

    fn repo(p: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
    }

    /// A numeric variable whose values are stored as element type `kind` (`bytes`, little endian).
    fn var(out: &mut Vec<u8>, name: &str, class: u32, dims: &[usize], kind: u32, bytes: &[u8]) {
        matrix(out, class, 0, dims, name, |m| element(m, kind, bytes));
    }

    fn f64s(v: &[f64]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    /// `body` wrapped as an `miCOMPRESSED` element.
    fn compressed(body: &[u8]) -> Vec<u8> {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        std::io::Write::write_all(&mut z, body).unwrap();
        let z = z.finish().unwrap();
        let mut out = MI_COMPRESSED.to_le_bytes().to_vec();
        out.extend_from_slice(&(z.len() as u32).to_le_bytes());
        out.extend_from_slice(&z);
        out
    }

    fn file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn open_err(p: &Path) -> String {
        match MatSource::open(p, None) {
            Ok(mut s) => {
                let all: Vec<usize> = (0..s.names().len()).collect();
                s.stream(&all, Some(1.0), &mut |_| Ok(())).unwrap_err().to_string()
            }
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn scipys_files_read_as_the_csv_they_were_written_from() {
        let csv = collect(
            Box::new(
                crate::io::csv::CsvSource::open(&repo("fixtures/second-order/experiment.csv.gz"), true)
                    .unwrap(),
            ),
            None,
        )
        .unwrap();
        for name in ["fixtures/mat/second-order-v7.mat", "fixtures/mat/second-order-v6.mat"] {
            let src = MatSource::open(&repo(name), None).unwrap();
            // a 2 × 2000 matrix: its rows are the signals (a note says so); a 3-D array is refused
            assert_eq!(src.notes().len(), 1, "{name}");
            assert!(
                src.notes()[0].contains("variable 'yu_rows' is 2 × 2000: its rows are read as the signals")
            );
            let e = src.column_index("uy3").unwrap_err().to_string();
            assert!(e.contains("'uy3' is not a signal: a 3-dimensional array (2000 × 1 × 2)"), "{e}");
            let m = collect(Box::new(src), None).unwrap();
            assert_eq!(
                m.names,
                ["r1", "u", "y", "uy.1", "uy.2", "y_row", "r1_single", "u_counts", "yu_rows.1", "yu_rows.2"],
                "{name}"
            );
            assert_eq!((m.len(), m.fs_hz, m.t0), (2000, csv.fs_hz, 0.0), "{name}");
            let head = |c: &str| csv.column(c).unwrap()[..2000].to_vec();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (col, want) in [
                ("r1", "r1"),
                ("u", "u"),
                ("y", "y"),
                ("uy.1", "u"),
                ("uy.2", "y"),
                ("y_row", "y"),
                ("yu_rows.1", "y"),
                ("yu_rows.2", "u"),
            ] {
                assert_eq!(bits(m.column(col).unwrap()), bits(&head(want)), "{name} {col}");
            }
            let single: Vec<f64> = head("r1").iter().map(|&x| f64::from(x as f32)).collect();
            assert_eq!(bits(m.column("r1_single").unwrap()), bits(&single), "{name}");
            let counts: Vec<f64> = head("u").iter().map(|&x| (1000.0 * x).round()).collect();
            assert_eq!(m.column("u_counts").unwrap(), counts.as_slice(), "{name}");
        }
    }

    #[test]
    fn every_stored_type_converts_and_small_elements_read() {
        let dir = tempfile::tempdir().unwrap();
        let mut b = header("MATLAB 5.0 MAT-file, test");
        // MATLAB stores a double array as the smallest type that holds its values
        var(&mut b, "a", MX_DOUBLE, &[3, 1], 2, &[0, 7, 255]);
        var(&mut b, "b", MX_DOUBLE, &[3, 1], 1, &[0x80, 0xff, 0x7f]);
        var(&mut b, "c", MX_DOUBLE, &[1, 3], 3, &[0x00, 0x80, 0xff, 0xff, 0x01, 0x00]);
        var(&mut b, "d", 11, &[3, 1], 4, &[0xff, 0xff, 0, 0, 2, 0]);
        var(
            &mut b,
            "e",
            12,
            &[3, 1],
            5,
            &[i32::MIN.to_le_bytes(), (-1i32).to_le_bytes(), 5i32.to_le_bytes()].concat(),
        );
        var(
            &mut b,
            "f",
            13,
            &[3, 1],
            6,
            &[u32::MAX.to_le_bytes(), 0u32.to_le_bytes(), 9u32.to_le_bytes()].concat(),
        );
        var(
            &mut b,
            "g",
            7,
            &[3, 1],
            7,
            &[0.1f32.to_le_bytes(), (-2.5f32).to_le_bytes(), 1e30f32.to_le_bytes()].concat(),
        );
        var(
            &mut b,
            "h",
            14,
            &[3, 1],
            12,
            &[i64::MIN.to_le_bytes(), (1i64 << 53).to_le_bytes(), (-3i64).to_le_bytes()].concat(),
        );
        var(
            &mut b,
            "i",
            15,
            &[3, 1],
            13,
            &[u64::MAX.to_le_bytes(), 1u64.to_le_bytes(), 0u64.to_le_bytes()].concat(),
        );
        // two values in the small form (a tag word and four bytes of data)
        let mut small = header("MATLAB 5.0 MAT-file, test");
        var(&mut small, "p", MX_DOUBLE, &[2, 1], 2, &[3, 4]);
        var(&mut small, "q", MX_DOUBLE, &[1, 2], 3, &[0xfe, 0xff, 0x05, 0x00]);
        let want: [(&str, [f64; 3]); 9] = [
            ("a", [0.0, 7.0, 255.0]),
            ("b", [-128.0, -1.0, 127.0]),
            ("c", [-32768.0, -1.0, 1.0]),
            ("d", [65535.0, 0.0, 2.0]),
            ("e", [-2147483648.0, -1.0, 5.0]),
            ("f", [4294967295.0, 0.0, 9.0]),
            ("g", [f64::from(0.1f32), -2.5, f64::from(1e30f32)]),
            ("h", [-9223372036854775808.0, 9007199254740992.0, -3.0]),
            ("i", [18446744073709551615.0, 1.0, 0.0]),
        ];
        for (name, bytes, packed) in [("plain.mat", b.clone(), false), ("packed.mat", b, true)] {
            let bytes = if packed {
                // every variable compressed on its own, as save -v7 does
                let mut out = bytes[..128].to_vec();
                let mut at = 128;
                while at < bytes.len() {
                    let len = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().unwrap()) as usize;
                    out.extend(compressed(&bytes[at..at + 8 + len]));
                    at += 8 + len;
                }
                out
            } else {
                bytes
            };
            let m =
                collect(Box::new(MatSource::open(&file(dir.path(), name, &bytes), None).unwrap()), Some(2.0))
                    .unwrap();
            assert_eq!(m.fs_hz, 2.0);
            for (col, v) in &want {
                assert_eq!(m.column(col).unwrap(), v, "{name} {col}");
            }
        }
        let m =
            collect(Box::new(MatSource::open(&file(dir.path(), "s.mat", &small), None).unwrap()), Some(1.0))
                .unwrap();
        assert_eq!((m.column("p").unwrap(), m.column("q").unwrap()), (&[3.0, 4.0][..], &[-2.0, 5.0][..]));
    }

    #[test]
    fn time_vectors_give_the_rate_and_are_checked() {
        let dir = tempfile::tempdir().unwrap();
        let make = |t: &[f64], time_name: &str| {
            let mut b = header("MATLAB 5.0 MAT-file, test");
            var(&mut b, time_name, MX_DOUBLE, &[t.len(), 1], 9, &f64s(t));
            var(&mut b, "u", MX_DOUBLE, &[t.len(), 1], 9, &f64s(&vec![1.0; t.len()]));
            b
        };
        let p = file(dir.path(), "ok.mat", &make(&[10.0, 10.02, 10.04, 10.06], "time"));
        let m = collect(Box::new(MatSource::open(&p, Some("time")).unwrap()), None).unwrap();
        assert_eq!((m.fs_hz, m.t0, m.names.clone()), (50.0, 10.0, vec!["u".to_string()]));
        assert_eq!(MatSource::open(&p, Some("time")).unwrap().sample_rate_hint(), Some(50.0));
        // named t by default: without it the file has no time vector, and wants a rate
        let e = collect(Box::new(MatSource::open(&p, None).unwrap()), None).unwrap_err().to_string();
        assert!(e.contains("ok.mat: no 't' column; give the sample rate"), "{e}");
        let p = file(dir.path(), "gap.mat", &make(&[0.0, 0.1, 0.2, 0.35, 0.4], "t"));
        assert!(
            open_err(&p).contains("gap.mat: variable 't', sample 4: sampling is not uniform"),
            "{}",
            open_err(&p)
        );
        let p = file(dir.path(), "back.mat", &make(&[0.0, 0.0, 0.2], "t"));
        assert!(
            open_err(&p).contains("back.mat: variable 't', sample 2: time does not increase"),
            "{}",
            open_err(&p)
        );
        let p = file(dir.path(), "tnan.mat", &make(&[0.0, f64::NAN, 0.2], "t"));
        assert!(open_err(&p).contains("tnan.mat: variable 't', sample 2: time NaN is not a finite number"));
        let p = file(dir.path(), "rate.mat", &make(&[0.0, 0.1, 0.2], "t"));
        let e = open_err(&p);
        assert!(e.contains("rate.mat: column 't' gives a sample rate of 10 Hz but 1 Hz is expected"), "{e}");
        // NaN in a signal, named by variable and sample
        let mut b = header("MATLAB 5.0 MAT-file, test");
        var(&mut b, "u", MX_DOUBLE, &[3, 2], 9, &f64s(&[1.0, 2.0, 3.0, 4.0, f64::NAN, 6.0]));
        let e = open_err(&file(dir.path(), "nan.mat", &b));
        assert!(e.contains("nan.mat: variable 'u.2', sample 2: NaN is not a finite number"), "{e}");
    }

    #[test]
    fn other_versions_and_damaged_files_get_one_line_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut good = header("MATLAB 5.0 MAT-file, test");
        var(&mut good, "u", MX_DOUBLE, &[4, 1], 9, &f64s(&[1.0, 2.0, 3.0, 4.0]));
        let mut v73 = header("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: ... HDF5 schema 1.00 .");
        v73[124..126].copy_from_slice(&0x0200u16.to_le_bytes());
        v73.resize(512, 0);
        v73.extend_from_slice(b"\x89HDF\r\n\x1a\n");
        let mut be = good.clone();
        be[126..128].copy_from_slice(b"MI");
        let v4 = {
            let mut b = vec![0u8; 20];
            b[4..8].copy_from_slice(&4u32.to_le_bytes());
            b.extend(f64s(&[1.0; 30]));
            b
        };
        let mut huge_name = header("MATLAB 5.0 MAT-file, test");
        matrix(&mut huge_name, MX_DOUBLE, 0, &[2, 1], "long_name", |m| element(m, 9, &f64s(&[1.0, 2.0])));
        // the name's tag (after the element tag, the flags and the dimensions) claims 1 GiB
        huge_name[128 + 8 + 16 + 16 + 4..128 + 8 + 16 + 16 + 8].copy_from_slice(&(1u32 << 30).to_le_bytes());
        let mut packed = good[..128].to_vec();
        packed.extend(compressed(&good[128..]));
        // the zlib trailer's Adler-32 damaged, after 64 KiB of padding beyond the values (so
        // that only reading the element to its end meets it)
        let mut padded = good[128..].to_vec();
        let len = u32::from_le_bytes(padded[4..8].try_into().unwrap()) + 65536;
        padded[4..8].copy_from_slice(&len.to_le_bytes());
        padded.resize(padded.len() + 65536, 0);
        let mut bad_sum = good[..128].to_vec();
        bad_sum.extend(compressed(&padded));
        let n = bad_sum.len();
        bad_sum[n - 1] ^= 0x55;
        let cases: Vec<(&str, Vec<u8>, &str)> = vec![
            (
                "v73.mat",
                v73,
                "a MATLAB v7.3 MAT-file (HDF5) is not read; in MATLAB save it with save(file, '-v7')",
            ),
            ("be.mat", be, "a big-endian MAT-file is not read"),
            ("v4.mat", v4, "not a level-5 MAT-file (a v4 file, or not a MAT-file at all)"),
            ("short.mat", good[..100].to_vec(), "not a MATLAB MAT-file (shorter than the 128-byte header)"),
            (
                "cut.mat",
                good[..good.len() - 9].to_vec(),
                "element 1 at byte 128: truncated or corrupt: 80 bytes of data claimed, 71 left",
            ),
            (
                "cut-tag.mat",
                [&good[..], &[14, 0, 0]].concat(),
                "element 2 at byte 216: truncated (a tag needs 8 bytes)",
            ),
            (
                "name.mat",
                huge_name,
                "element 1 at byte 128: a name of 1073741824 bytes (at most 4096 are read)",
            ),
            ("cut-z.mat", [&packed[..packed.len() - 20], &[0; 0]].concat(), "truncated or corrupt"),
            ("sum.mat", bad_sum, "variable 'u': cannot read its values"),
            (
                "none.mat",
                header("MATLAB 5.0 MAT-file, test"),
                "no signals: no numeric vector or N × k matrix besides the time (variables: none)",
            ),
            ("twice.mat", [&good[..], &good[128..]].concat(), "the column 'u' appears twice"),
        ];
        for (name, bytes, want) in cases {
            let e = open_err(&file(dir.path(), name, &bytes));
            assert!(e.contains(&format!("{name}: ")) && e.contains(want), "{name}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        // the compressed file reads, so the checksum case is the checksum's
        let m =
            collect(Box::new(MatSource::open(&file(dir.path(), "p.mat", &packed), None).unwrap()), Some(1.0))
                .unwrap();
        assert_eq!(m.column("u").unwrap(), [1.0, 2.0, 3.0, 4.0]);
    }
}
