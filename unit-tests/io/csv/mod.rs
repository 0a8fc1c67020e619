//! Unit tests of [`frfkit::io::csv`].

#![allow(unused_imports)]

pub(crate) use flate2::Compression;
pub(crate) use flate2::read::MultiGzDecoder;
pub(crate) use flate2::write::GzEncoder;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::io::OutputSet;
pub(crate) use frfkit::io::csv::chunks::{Layout, stream_chunks};
pub(crate) use frfkit::io::csv::number::clean;
pub use frfkit::io::csv::*;
pub(crate) use frfkit::io::source::{Clock, ExperimentSource, Timing, check_rate, snap_rate};
pub(crate) use sha2::{Digest, Sha256};
pub(crate) use std::io::{Read, Write};
pub(crate) use std::path::{Path, PathBuf};
pub(crate) mod chunks;

mod tests {
    use super::*;

    #[test]
    fn push_f64_writes_what_display_writes() {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut digits = ryu::Buffer::new();
        let mut check = |x: f64| {
            let mut s = String::new();
            push_f64(&mut s, &mut digits, x);
            assert_eq!(s, format!("{x}"), "{:e}", x);
        };
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            15.0,
            0.1,
            0.001,
            1e-5,
            1e-6,
            1e-7,
            1.5e16,
            1e17,
            1e22,
            1e23,
            123456.789,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            7.0960790684693995,
            0.30000000000000004,
        ] {
            check(x);
        }
        for _ in 0..200_000 {
            // every bit pattern of a finite double, and decimal-looking numbers
            let bits = f64::from_bits(rng.next_u64());
            if bits.is_finite() {
                check(bits);
            }
            let k = rng.next_u64();
            check((k % 2_000_001) as f64 / 1000.0 - 1000.0);
            check((k % 1_000_000) as f64 * 1e-3 / 1000.0);
            // ADC counts scaled by a power of two: exact ties of the shortest form happen here
            check((k % 65_536) as f64 * 2f64.powi(-17) + (k >> 40) as f64);
            check(((k % 65_536) as f64 - 32_768.0) * 2f64.powi(-(10 + (k >> 60) as i32)));
        }
    }
    use crate::io::experiment::{read_experiment, read_table};

    #[test]
    fn parse_number_is_correctly_rounded_on_both_paths() {
        let cases = [
            "0",
            "-0",
            "1",
            "-7.5",
            "0.1",
            "7.00345584",
            "-0.000123456789",
            "1e-7",
            "2.5E+3",
            "+3.25",
            "123456789012345678",
            "0.30000000000000004",
            "1.7976931348623157e308",
            "5e-324",
            "9007199254740993",
            "12345.6789e-3",
            "1e22",
            "1e23",
            "00012.50",
        ];
        for c in cases {
            let std: f64 = c.parse().unwrap();
            let ours = parse_number(c.as_bytes()).unwrap();
            assert_eq!(ours.to_bits(), std.to_bits(), "{c}");
        }
        // shortest round-trip strings of pseudo-random doubles
        let mut x = 0.123456789f64;
        for i in 0..20_000 {
            x = (x * 3.987654321 + 0.1).fract() * 10f64.powi((i % 40) - 20);
            for v in [x, -x, (x * 1e9).round() / 1e9] {
                let s = format!("{v}");
                assert_eq!(parse_number(s.as_bytes()).unwrap().to_bits(), v.to_bits(), "{s}");
            }
        }
        for bad in ["", "-", ".", "1e", "1.2.3", "abc", "1,5"] {
            assert_eq!(parse_number(bad.as_bytes()), bad.parse::<f64>().ok(), "{bad:?}");
        }
        // the fallback (fast-float2) accepts and rounds exactly what str::parse does
        let odd = [
            "12345678901234567890123",
            "-0.000000000000000000000000012345678901234567",
            "1.",
            ".5",
            "-.5e3",
            "+.5",
            "1e+400",
            "1e-400",
            "5e-324",
            "2.4703282292062328e-324",
            "1e",
            "1e+",
            "e5",
            "1ee5",
            "--1",
            "+-1",
            "inf",
            "-inf",
            "+inf",
            "Infinity",
            "INF",
            "nan",
            "NaN",
            "-nan",
            "infinit",
            "0x10",
            "1_000",
            " 1",
            "1 ",
            "1.7976931348623159e308",
            "9007199254740993",
            "90071992547409931",
            "123456789012345678901",
            "1.00000000000000011102230246251565404236316680908203125",
            "0.1e-0000000000000000000000001",
            "1e00000000000000000000000000000000002",
            "\u{663}",
        ];
        for c in odd {
            let (ours, std) = (parse_number(c.as_bytes()), c.parse::<f64>().ok());
            assert_eq!(
                ours.map(|v| (v.is_nan(), if v.is_nan() { 0 } else { v.to_bits() })),
                std.map(|v| (v.is_nan(), if v.is_nan() { 0 } else { v.to_bits() })),
                "{c:?}"
            );
        }
        // hostile lengths: 200 000 digits (with a compensating exponent) and a huge exponent
        for c in [
            format!("1{}e-200000", "0".repeat(200_000)),
            format!("0.{}1", "0".repeat(200_000)),
            "1e99999999999999999999".into(),
        ] {
            assert_eq!(
                parse_number(c.as_bytes()).map(f64::to_bits),
                c.parse::<f64>().ok().map(f64::to_bits),
                "{} chars",
                c.len()
            );
        }
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..100_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let v = f64::from_bits(state);
            if v.is_finite() {
                for s in [format!("{v}"), format!("{v:e}"), format!("{v:.20e}")] {
                    assert_eq!(
                        parse_number(s.as_bytes()).map(f64::to_bits),
                        s.parse::<f64>().ok().map(f64::to_bits),
                        "{s}"
                    );
                }
            }
        }
        assert!(parse_number(b"inf").unwrap().is_infinite() && parse_number(b"NaN").unwrap().is_nan());
    }

    #[test]
    fn hash_while_streaming_equals_the_file_hash() {
        let d = tempfile::tempdir().unwrap();
        let x: Vec<f64> = (0..300_000).map(|i| (i as f64 * 0.01).sin()).collect();
        for name in ["h.csv", "h.csv.gz"] {
            let p = d.path().join(name);
            let mut set = OutputSet::new();
            write_experiment(&mut set, &p, 100.0, 0.0, &["x".into()], &[&x], DEFAULT_GZIP_LEVEL).unwrap();
            set.commit().unwrap();
            let mut src = CsvSource::open(&p, true).unwrap();
            let mut n = 0;
            src.stream(&[0], None, &mut |_| {
                n += 1;
                Ok(())
            })
            .unwrap();
            assert_eq!(n, 300_000);
            assert_eq!(src.sha256_hex().unwrap(), crate::io::sha256_file(&p).unwrap(), "{name}");
        }
    }

    #[test]
    fn an_error_early_in_a_long_file_returns_instead_of_hanging() {
        // a bad value on line 3 of a ~40 MB file: the consumer stops at the first chunk while the
        // reader still has dozens of chunks to send (this deadlocked when the chunk receiver
        // outlived the workers); a watchdog turns a hang into a failure
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("bad.csv");
        let mut text = String::from("t,u\n0,1\n0.001,NaN\n");
        for i in 2..2_000_000 {
            text.push_str(&format!("{},{}\n", i as f64 / 1000.0, (i as f64).sin()));
        }
        fs::write(&p, text).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(read_experiment(&p, None).map(|_| ()).map_err(|e| e.to_string()));
        });
        let got = rx.recv_timeout(std::time::Duration::from_secs(60)).expect("the reader hung");
        assert!(got.unwrap_err().contains("line 3, column 'u': NaN"));
    }

    #[test]
    fn header_less_trailing_separator_semicolon_and_decimal_comma_files_read_alike() {
        use crate::io::experiment::{ReadOptions, read_experiment_with};
        let d = tempfile::tempdir().unwrap();
        let u = [1.5, -0.25, 3.0, 1e-7];
        let y = [2.0, 0.125, -4.5, 6.02e23];
        let rows = |sep: &str, comma: bool, trailing: &str| -> String {
            (0..4)
                .map(|i| {
                    let f = |v: f64| if comma { format!("{v}").replace('.', ",") } else { format!("{v}") };
                    format!("{}{sep}{}{sep}{}{trailing}\n", f(i as f64 * 0.5), f(u[i]), f(y[i]))
                })
                .collect()
        };
        let plain = write(d.path(), "plain.csv", &format!("t,u,y\n{}", rows(",", false, "")));
        let want = read_experiment(&plain, None).unwrap();
        assert_eq!((want.column("u").unwrap(), want.fs_hz), (u.as_slice(), 2.0));
        let dialect = |sep: u8, comma: bool, columns: Option<&[&str]>| ReadOptions {
            csv: CsvDialect {
                separator: sep,
                decimal_comma: comma,
                columns: columns.map(|c| c.iter().map(|s| s.to_string()).collect()),
                time: None,
            },
            ..ReadOptions::default()
        };
        let cases = [
            ("trailing.csv", format!("t,u,y,\n{}", rows(",", false, ",")), ReadOptions::default()),
            ("rows-only-trailing.csv", format!("t,u,y\n{}", rows(",", false, ",")), ReadOptions::default()),
            ("headerless.csv", rows(",", false, ""), dialect(b',', false, Some(&["t", "u", "y"]))),
            ("semicolon.csv", format!("t;u;y\n{}", rows(";", true, "")), dialect(b';', true, None)),
            ("tab.csv", format!("t\tu\ty\n{}", rows("\t", false, "")), dialect(b'\t', false, None)),
            ("all.csv", rows(";", true, ";"), dialect(b';', true, Some(&["t", "u", "y"]))),
        ];
        for (name, text, opts) in cases {
            let p = write(d.path(), name, &text);
            let got = read_experiment_with(&p, None, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(got.names, want.names, "{name}");
            assert_eq!(
                (got.column("u").unwrap(), got.column("y").unwrap()),
                (u.as_slice(), y.as_slice()),
                "{name}"
            );
            assert_eq!((got.fs_hz, got.t0), (2.0, 0.0), "{name}");
        }
        // the errors say what would fix them
        let semi = write(d.path(), "semi.csv", &format!("t;u;y\n{}", rows(";", false, "")));
        let e = read_experiment(&semi, None).unwrap_err();
        assert!(e.to_string().contains("separated by ';'") && e.field() == Some("csv_separator"), "{e}");
        let headerless = write(d.path(), "nohead.csv", &rows(",", false, ""));
        let e = crate::io::experiment::open_experiment(&headerless).unwrap().column_index("y").unwrap_err();
        assert!(
            e.to_string().contains("a file without a header?") && e.field() == Some("csv_columns"),
            "{e}"
        );
        let comma = write(d.path(), "comma.csv", &format!("t;u;y\n{}", rows(";", true, "")));
        let e = read_experiment_with(&comma, None, &dialect(b';', false, None)).unwrap_err();
        assert!(e.to_string().contains("a decimal comma?") && e.field() == Some("decimal_comma"), "{e}");
        assert!(read_experiment_with(&comma, None, &dialect(b',', true, None)).is_err());
    }

    #[test]
    fn quoted_and_padded_fields_and_crlf() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("q.csv");
        fs::write(&p, "\"t\", u ,y\r\n0, \"1.5\" ,2\r\n0.5,3,4\r\n").unwrap();
        let e = read_experiment(&p, None).unwrap();
        assert_eq!(e.names, ["u", "y"]);
        assert_eq!(e.column("u").unwrap(), [1.5, 3.0]);
        assert_eq!(e.fs_hz, 2.0);
    }
    use std::fs;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn round_trips_exact_bits_plain_and_gzip() {
        let dir = tempfile::tempdir().unwrap();
        let a: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.731).sin() * 1e-3 + 1.0 / 3.0).collect();
        let b: Vec<f64> = (0..1000).map(|i| (i as f64).exp2().recip() - 7e-300).collect();
        for name in ["x.csv", "x.csv.gz"] {
            let p = dir.path().join(name);
            let mut set = OutputSet::new();
            write_experiment(
                &mut set,
                &p,
                1000.0,
                0.0,
                &["a".into(), "b".into()],
                &[&a, &b],
                DEFAULT_GZIP_LEVEL,
            )
            .unwrap();
            set.commit().unwrap();
            let e = read_experiment(&p, None).unwrap();
            assert_eq!(e.fs_hz, 1000.0);
            assert_eq!(e.column("a").unwrap(), a.as_slice());
            assert_eq!(e.column("b").unwrap(), b.as_slice());
        }
    }

    #[test]
    fn long_records_with_a_late_start_pass_the_uniformity_check() {
        // 2e5 samples at 1 kHz starting at t = 12345.678 s: the interval is refined as the
        // record streams, so rounding in the first difference does not accumulate.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("late.csv");
        let x = vec![0.5; 200_000];
        let mut set = OutputSet::new();
        write_experiment(&mut set, &p, 1000.0, 12345.678, &["x".into()], &[&x], DEFAULT_GZIP_LEVEL).unwrap();
        set.commit().unwrap();
        let e = read_experiment(&p, None).unwrap();
        assert_eq!(e.fs_hz, 1000.0);
        assert_eq!(e.t0, 12345.678);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let cases = [
            ("nan.csv", "t,u\n0,1\n0.1,NaN\n", "line 3, column 'u': NaN is not a finite number"),
            ("word.csv", "t,u\n0,1\n0.1,abc\n", "line 3, column 'u': 'abc' is not a number"),
            ("trunc.csv", "t,u,y\n0,1,2\n0.1,1\n", "line 3 has 2 fields but the header has 3"),
            ("jitter.csv", "t,u\n0,1\n0.1,1\n0.25,1\n0.3,1\n", "line 4, column 't': sampling is not uniform"),
            ("back.csv", "t,u\n0,1\n0,1\n", "line 3, column 't': time does not increase"),
            ("empty.csv", "", "empty file"),
            ("header.csv", "t,u\n", "no data rows"),
            ("dup.csv", "t,u,u\n0,1,1\n", "column 'u' appears twice"),
            ("notime.csv", "u\n1\n2\n", "no 't' column; give the sample rate"),
        ];
        for (name, text, expect) in cases {
            let p = write(dir, name, text);
            let e = read_experiment(&p, None).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains(expect), "{name}: {e}");
        }
        let p = write(dir, "ok.csv", "t,u\n0,1\n0.001,2\n");
        let e = read_experiment(&p, Some(50.0)).unwrap_err().to_string();
        assert!(e.contains("but 50 Hz is expected"), "{e}");
        let e = read_experiment(&p, None).unwrap();
        assert_eq!(e.fs_hz, 1000.0);
        assert!(e.column("y").unwrap_err().to_string().contains("no column 'y' (columns: u)"));
        let p = write(dir, "nt.csv", "u\n1\n2\n");
        assert_eq!(read_experiment(&p, Some(10.0)).unwrap().fs_hz, 10.0);
        let p = write(dir, "count.csv", "t,u\r\n0,1\r\n\r\n0.1,2\r\n0.2,3");
        let mut src = CsvSource::open(&p, true).unwrap();
        assert_eq!(src.count_rows(&[], None).unwrap(), 3);
        assert_eq!(src.count_rows(&[], Some(10.0)).unwrap(), 3, "from the time stamps");
        assert_eq!(
            read_experiment(&p, None).unwrap().len(),
            3,
            "empty lines are no rows for the reader either"
        );
        let p = write(dir, "table.csv", "t,gain\n0,1\n5,3\n20,2\n");
        assert_eq!(read_table(&p).unwrap().column("t").unwrap(), [0.0, 5.0, 20.0]);
    }

    /// The error text of opening and reading every column of `p`.
    fn read_error(p: &Path) -> String {
        read_experiment(p, None).err().map(|e| e.to_string()).expect("refused")
    }

    #[test]
    fn lines_beyond_the_limit_are_refused_when_met_and_quoted_values_are_clipped() {
        let dir = tempfile::tempdir().unwrap();
        // a header without a line break: refused after 1 MiB, not read whole
        let p = write(dir.path(), "h.csv", &"a".repeat(8 << 20));
        let e = read_error(&p);
        assert!(e.contains("h.csv: line 1 is longer than 1 MiB without a line break"), "{e}");
        assert!(e.len() < 200, "{e}");
        // a data line without one, after good rows
        let p = write(dir.path(), "d.csv", &format!("t,u\n0,1\n1,{}\n", "7".repeat(3 << 20)));
        let e = read_error(&p);
        assert!(e.contains("d.csv: line 3 is longer than 1 MiB"), "{e}");
        // a long bad field inside the limit is quoted clipped
        let p = write(dir.path(), "f.csv", &format!("t,u\n0,1\n1,{}\n", "x".repeat(500_000)));
        let e = read_error(&p);
        assert!(e.contains("f.csv: line 3, column 'u': 'xxxx") && e.contains("… (500000 bytes)"), "{e}");
        assert!(e.len() < 200, "{e}");
    }

    #[test]
    fn wide_headers_are_checked_in_linear_time_and_listed_short() {
        let dir = tempfile::tempdir().unwrap();
        let mut names: Vec<String> = (0..65_536).map(|k| format!("c{k}")).collect();
        names.push("c17".into());
        let p = write(dir.path(), "w.csv", &format!("{}\n", names.join(",")));
        let e = read_error(&p);
        assert!(e.contains("w.csv: line 1: column 'c17' appears twice"), "{e}");
        names.pop();
        let p = write(
            dir.path(),
            "w.csv",
            &format!("t,{}\n0,{}\n", names.join(","), vec!["1"; names.len()].join(",")),
        );
        let src = CsvSource::open(&p, true).unwrap();
        let e = src.column_index("nope").unwrap_err().to_string();
        // the names that fit in the line, and how many more: together every column
        let listed = e.split("(columns: ").nth(1).unwrap().split(", …").next().unwrap().split(", ").count();
        assert!(e.contains("no column 'nope' (columns: c0, c1,"), "{e}");
        assert!(e.contains(&format!("… ({} more)", names.len() - listed)), "{e}");
        assert!(e.len() < 200 + dir.path().as_os_str().len(), "{e}");
    }

    #[test]
    fn rows_are_counted_right_when_the_last_line_is_longer_than_the_tail_read() {
        // 5000 columns of 18-digit numbers: lines of ~90 kB; 5 rows at 10 Hz
        let dir = tempfile::tempdir().unwrap();
        let cols: Vec<String> = (0..5000).map(|k| format!("c{k}")).collect();
        let mut text = format!("t,{}\n", cols.join(","));
        for r in 0..5 {
            let v = vec![format!("{}", 1.0 / 3.0 + r as f64); 5000];
            text += &format!("{},{}\n", r as f64 / 10.0, v.join(","));
        }
        let p = write(dir.path(), "long.csv", &text);
        let mut src = CsvSource::open(&p, true).unwrap();
        assert_eq!(src.count_rows(&[0], Some(10.0)).unwrap(), 5);
        assert_eq!(src.rows_from_time(10.0), None, "the tail read does not hold the whole last line");
        let short = write(dir.path(), "short.csv", "t,u\n0,1\n0.1,2\n0.2,3\n\n");
        let src = CsvSource::open(&short, true).unwrap();
        assert_eq!(src.rows_from_time(10.0), Some(3));
    }
}

/// Property tests (proptest): what the readers promise for any values, not just chosen ones.
mod properties {
    use super::number::{parse_field, parse_number};
    use super::*;
    use crate::io::experiment::read_experiment;
    use proptest::prelude::*;

    /// Every finite f64, by bit pattern (subnormals, −0, the extremes included).
    fn finite() -> impl Strategy<Value = f64> {
        any::<u64>().prop_map(f64::from_bits).prop_filter("finite", |v| v.is_finite())
    }

    /// Every finite f64 by bit pattern, brought into the sample range ±[`crate::limits::SAMPLE_MAX`]
    /// by powers of two (subnormals, −0 and the range's ends included).
    fn in_range() -> impl Strategy<Value = f64> {
        finite().prop_map(|mut v| {
            while v.abs() > crate::limits::SAMPLE_MAX {
                v *= 2f64.powi(-300);
            }
            v
        })
    }

    /// A number's bits as written by `{}` and read back.
    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

        /// The fast number parser agrees bit for bit with `str::parse` on every shortest
        /// round-trip, exponent and fixed-digit form of every finite f64.
        #[test]
        fn number_parser_is_exact_on_every_form(v in finite(), digits in 1usize..25) {
            for text in [format!("{v}"), format!("{v:e}"), format!("{v:E}"), format!("{v:.digits$e}"), format!("{v:.digits$}")] {
                let want: f64 = text.parse().unwrap();
                let got = parse_number(text.as_bytes());
                prop_assert_eq!(got.map(f64::to_bits), Some(want.to_bits()), "{}", text);
                // the European form reads the same
                let comma = text.replace('.', ",");
                prop_assert_eq!(parse_field(comma.as_bytes(), true).map(f64::to_bits), Some(want.to_bits()), "{}", comma);
            }
        }

        /// Arbitrary text never panics the parser, and what it accepts `str::parse` accepts
        /// with the same value (the parser is no more permissive than Rust's).
        #[test]
        fn number_parser_accepts_nothing_rust_rejects(text in "[-+0-9.eE_ infa]{0,30}") {
            if let Some(v) = parse_number(text.trim().as_bytes()) {
                let want: f64 = text.trim().parse().unwrap();
                prop_assert_eq!(v.to_bits(), want.to_bits());
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

        /// Any finite columns written as an experiment (plain or gzip) read back bit for bit,
        /// with the rate and the row count the writer used.
        #[test]
        fn experiments_round_trip_bit_for_bit(
            a in proptest::collection::vec(in_range(), 2..300),
            seed in any::<u64>(),
            fs in prop_oneof![Just(1000.0), Just(610.35), Just(48000.0), Just(0.5)],
            gz in any::<bool>(),
        ) {
            let b: Vec<f64> = a.iter().map(|x| f64::from_bits(x.to_bits() ^ seed) ).map(|x| if crate::limits::sample_fault(x).is_none() { x } else { 0.0 }).collect();
            let dir = tempfile::tempdir().unwrap();
            let p = dir.path().join(if gz { "p.csv.gz" } else { "p.csv" });
            let mut set = OutputSet::new();
            write_experiment(&mut set, &p, fs, 0.0, &["a".into(), "b".into()], &[&a, &b], DEFAULT_GZIP_LEVEL).unwrap();
            set.commit().unwrap();
            let e = read_experiment(&p, None).unwrap();
            prop_assert!(same_bits(e.column("a").unwrap(), &a));
            prop_assert!(same_bits(e.column("b").unwrap(), &b));
            if a.len() > 1 {
                prop_assert!((e.fs_hz - fs).abs() <= 1e-9 * fs, "{} vs {}", e.fs_hz, fs);
            }
            let mut src = CsvSource::open(&p, true).unwrap();
            prop_assert_eq!(src.count_rows(&[0, 1], Some(fs)).unwrap(), a.len());
        }
    }
}
