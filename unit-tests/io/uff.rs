//! Unit tests of [`frfkit::io::uff`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::io::frf_file::FrfFile;
pub use frfkit::io::uff::*;
pub(crate) use std::collections::HashMap;

mod tests {
    use super::*;
    use crate::C64;

    fn fixture(name: &str) -> Vec<u8> {
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/uff").join(name)).unwrap()
    }
    use std::path::Path;

    fn floats(v: &serde_json::Value) -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    }

    #[test]
    fn pyuffs_files_read_to_the_doubles_pyuff_reads() {
        // fixtures/uff/expected.json: what pyuff's own reader gives for each file
        let expected: serde_json::Value = serde_json::from_slice(&fixture("expected.json")).unwrap();
        for name in ["frf-uneven.uff", "frf-even.uff", "frf-single.uff", "frf-binary.uff"] {
            let f = read_uff(name, &fixture(name)).unwrap();
            assert_eq!(
                (f.outputs.clone(), f.inputs.clone()),
                (vec!["101+Z".into(), "102-Y".into()], vec!["1+Z".into(), "2+X".into()])
            );
            let sets = expected[name].as_array().unwrap();
            assert_eq!(sets.len(), 4);
            for s in sets {
                let o = if s["rsp"][0] == 101 { 0 } else { 1 };
                let i = if s["ref"][0] == 1 { 0 } else { 1 };
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&f.freq_hz), bits(&floats(&s["x"])), "{name} x");
                assert_eq!(bits(&f.re[o][i]), bits(&floats(&s["re"])), "{name} re {o} {i}");
                assert_eq!(bits(&f.im[o][i]), bits(&floats(&s["im"])), "{name} im {o} {i}");
            }
        }
    }

    #[test]
    fn the_values_are_the_plants_to_the_digits_written() {
        // the fixture is G(s) = 1/(s² + 5s + 100) (eq. 3.46) times (1 + o + 2i)/3: doubles are
        // written with 12 significant digits, singles with 6
        for (name, tol) in [("frf-uneven.uff", 6e-12), ("frf-binary.uff", 1e-15), ("frf-single.uff", 6e-6)] {
            let f = read_uff(name, &fixture(name)).unwrap();
            for o in 0..2 {
                for i in 0..2 {
                    for (k, &hz) in f.freq_hz.iter().enumerate() {
                        let s = C64::new(0.0, std::f64::consts::TAU * hz);
                        let g = (1.0 + o as f64 + 2.0 * i as f64) / 3.0 / (s * s + 5.0 * s + 100.0);
                        let err = (C64::new(f.re[o][i][k], f.im[o][i][k]) - g).norm() / g.norm();
                        assert!(err < tol, "{name} ({o},{i}) at {hz} Hz: {err:e}");
                    }
                }
            }
        }
    }

    /// The uneven fixture with `edit` applied to its text.
    fn edited(edit: impl Fn(String) -> String) -> Vec<u8> {
        edit(String::from_utf8(fixture("frf-uneven.uff")).unwrap()).into_bytes()
    }

    #[test]
    fn free_format_lines_and_fortran_exponents_read() {
        let text = String::from_utf8(fixture("frf-uneven.uff")).unwrap();
        let a = read_uff("a.uff", text.as_bytes()).unwrap();
        // the same numbers in free format with D exponents
        let free: String = text
            .lines()
            .map(|l| {
                if l.len() == 53 && l.contains("e-") {
                    let v: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
                    format!("{} {} {}\n", v[0], format!("{:e}", v[1]).replace('e', "D"), v[2])
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        assert_ne!(free, text);
        let b = read_uff("b.uff", free.as_bytes()).unwrap();
        assert_eq!((a.re, a.im, a.freq_hz), (b.re, b.im, b.freq_hz));
    }

    #[test]
    fn files_it_cannot_read_are_refused_naming_file_and_line() {
        let binary = fixture("frf-binary.uff");
        let first58 = |b: &[u8]| b.windows(7).position(|w| w == b"    58b").unwrap();
        let mut bin_cut = binary.clone();
        bin_cut.truncate(first58(&binary) + 1200);
        // record 7 of the first dataset 58 claims 39 points of the 40 written
        let mut bin_points = binary.clone();
        let p7 = first58(&binary)
            + binary[first58(&binary)..].windows(20).position(|w| w == b"        40         1").unwrap();
        bin_points[p7..p7 + 10].copy_from_slice(b"        39");
        let cases: Vec<(&str, Vec<u8>, &str)> = vec![
            ("cut.uff", edited(|t| t[..t.len() / 2].to_string()), "truncated"),
            (
                "type.uff",
                edited(|t| t.replacen("    4         0    0", "    1         0    0", 1)),
                "function type 1 (time response); frfkit reads frequency response functions (type 4)",
            ),
            (
                "real.uff",
                edited(|t| t.replacen("         6        23", "         4        23", 1)),
                "ordinate data type 4 is real",
            ),
            (
                "time.uff",
                edited(|t| t.replacen("        18    0    0    0 NONE", "        17    0    0    0 NONE", 1)),
                "the abscissa is time",
            ),
            (
                "rad.uff",
                edited(|t| t.replacen("NONE                 Hz", "NONE                 rad/s", 1)),
                "the abscissa is in 'rad/s'",
            ),
            (
                "more.uff",
                edited(|t| t.replacen("        23", "        22", 1)),
                "more values than the 22 points of record 7 hold",
            ),
            (
                "fewer.uff",
                edited(|t| t.replacen("        23", "        24", 1)),
                "69 values for the 24 points of record 7",
            ),
            (
                "nan.uff",
                edited(|t| t.replacen("3.34321913038e-03", "              nan", 1)),
                "'nan' is not a finite number",
            ),
            (
                "dup.uff",
                edited(|t| t.replacen("NONE         1   3\n", "NONE         2   1\n", 1)),
                "101+Z / 2+X is given again",
            ),
            (
                "grid.uff",
                edited(|t| {
                    t.replacen("  2.00000e-01", "  2.10000e-01", 2).replacen(
                        "  2.10000e-01",
                        "  2.00000e-01",
                        1,
                    )
                }),
                "is on other frequencies than the first",
            ),
            ("none.uff", b"    -1\n   151\nheader\n    -1\n".to_vec(), "no dataset 58"),
            ("junk.uff", b"freq,re,im\n1,2,3\n".to_vec(), "line 1: expected '-1', the start of a dataset"),
            ("open.uff", b"    -1\n   164\n  1 SI\n".to_vec(), "dataset 164 from line 2 has no closing '-1'"),
            ("bincut.uff", bin_cut, "bytes of binary data expected"),
            ("binpts.uff", bin_points, "not followed by '-1'"),
        ];
        for (name, bytes, want) in cases {
            let e = read_uff(name, &bytes).map(|_| ()).expect_err(name).to_string();
            assert!(e.starts_with(&format!("{name}: ")) && e.contains(want), "{name}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        // a missing pair: drop the last dataset 58
        let text = String::from_utf8(fixture("frf-uneven.uff")).unwrap();
        let last = text.rfind("    -1\n    58").unwrap();
        let e = read_uff("missing.uff", &text.as_bytes()[..last]).unwrap_err().to_string();
        assert!(
            e.contains("no dataset 58 for 102-Y / 2+X (2 outputs × 2 inputs need 4 datasets, 3 given)"),
            "{e}"
        );
    }
}
