//! Unit tests of [`frfkit::io::csv::chunks`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::csv::chunks::*;
pub(crate) use frfkit::io::csv::number::number;
pub(crate) use std::io::Read;

/// The fast path against the general one (the general path's own truth: the readers' tests
/// and the number parser's property tests against `str::parse`).
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// One field's text: numbers in every form, and everything the fast path must leave alone.
    fn field() -> impl Strategy<Value = String> {
        let number = any::<u64>().prop_map(f64::from_bits).prop_filter("finite", |v| v.is_finite());
        prop_oneof![
            16 => number.clone().prop_map(|v| format!("{v}")),
            8 => number.clone().prop_map(|v| format!("{v:e}")),
            4 => (number, 0usize..22).prop_map(|(v, d)| format!("{v:.d$}")),
            8 => (-1_000_000i64..1_000_000, 0u32..8).prop_map(|(m, k)| format!("{}", m as f64 / 10f64.powi(k as i32))),
            1 => "[-+0-9.eE]{0,6}",
            1 => prop_oneof![
                Just(String::new()), Just(" 1.5".into()), Just("2 ".into()), Just("\"3\"".into()),
                Just("nan".into()), Just("inf".into()), Just("-inf".into()), Just("1e999".into()),
                Just("1e".into()), Just("-".into()), Just(".".into()), Just("1,5".into()), Just("x".into()),
                Just("12345678901234567890123".into()), Just("1e-999".into()), Just("0x10".into()),
                Just("1\r2".into()), Just("3\r".into()),
            ],
        ]
    }

    /// A chunk's text: lines of about `nfields` fields, with `\n`, `\r\n`, blank lines, trailing
    /// separators and a last line with or without its end.
    fn chunk(nfields: usize, sep: char) -> impl Strategy<Value = String> {
        let line = (proptest::collection::vec(field(), nfields.saturating_sub(1)..nfields + 2), 0u8..10);
        (proptest::collection::vec(line, 0..8), any::<bool>()).prop_map(move |(lines, end)| {
            let mut s = String::new();
            for (fields, how) in lines {
                s.push_str(&fields.join(&sep.to_string()));
                s.push_str(match how {
                    0 => "\r\n",
                    1 => "",
                    2 => "\n\n",
                    3 => ",\n",
                    _ => "\n",
                });
                if how == 1 {
                    s.push('\n');
                    s.push_str("  \n");
                }
            }
            if !end {
                while s.ends_with('\n') || s.ends_with('\r') {
                    s.pop();
                }
            }
            s
        })
    }

    fn layout() -> impl Strategy<Value = (Layout, char)> {
        (1usize..6, any::<bool>(), any::<u64>(), prop_oneof![Just(','), Just(';')], any::<bool>()).prop_map(
            |(nfields, time, pick, sep, comma)| {
                // wanted: a seeded choice of columns in a seeded order (maybe none, maybe the time)
                let mut cols: Vec<usize> = (0..nfields).collect();
                let mut r = pick;
                for i in (1..cols.len()).rev() {
                    cols.swap(i, (r % (i as u64 + 1)) as usize);
                    r /= i as u64 + 1;
                }
                let take = (pick >> 40) as usize % (nfields + 1);
                let time = time.then_some(pick as usize % nfields);
                let wanted = cols[..take].iter().map(|&c| (c, format!("c{c}"))).collect();
                let layout = Layout {
                    file: "f.csv".into(),
                    nfields,
                    separator: sep as u8,
                    decimal_comma: comma && sep == ';',
                    time,
                    time_name: "t".into(),
                    wanted,
                };
                (layout, sep)
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 10000, failure_persistence: None, ..ProptestConfig::default() })]

        /// With and without the fast path a chunk gives the same rows, bit for bit, or the same
        /// error.
        #[test]
        fn the_fast_path_reads_what_the_general_path_reads(
            (layout, text) in layout().prop_flat_map(|(l, sep)| { let n = l.nfields; (Just(l), chunk(n, sep)) })
        ) {
            let fast = parse_chunk_with(&layout, 2, text.as_bytes(), Rows::new(&layout));
            let general = parse_chunk_with(&layout, 2, text.as_bytes(), None);
            match (fast, general) {
                (Ok(a), Ok(b)) => {
                    prop_assert_eq!(&a.lines, &b.lines);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    prop_assert_eq!(bits(&a.times), bits(&b.times));
                    prop_assert_eq!(bits(&a.values), bits(&b.values));
                }
                (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
                (a, b) => prop_assert!(false, "fast {:?} vs general {:?}", a.map(|p| p.lines), b.map(|p| p.lines)),
            }
        }
    }

    /// The fast path takes the lines it is for (else the test above compares the general path
    /// with itself): plain numbers, skipped columns, `\r\n`, a last line without its end.
    #[test]
    fn the_fast_path_takes_plain_lines() {
        let layout = Layout {
            file: "f.csv".into(),
            nfields: 4,
            separator: b',',
            decimal_comma: false,
            time: Some(0),
            time_name: "t".into(),
            wanted: vec![(3, "d".into()), (1, "b".into())],
        };
        let mut rows = Rows::new(&layout).unwrap();
        let data = b"0,1.5,skipped text,-2e-3\r\n0.001,0.30000000000000004,x,7\n0.002,1,,2";
        let mut out = Parsed { lines: vec![], times: vec![], values: vec![] };
        let mut at = 0;
        for line in 2..5 {
            at = rows.fast(data, at).expect("taken");
            rows.push(line, &mut out);
        }
        assert_eq!(at, data.len());
        assert_eq!(out.times, [0.0, 0.001, 0.002]);
        assert_eq!(out.values, [-2e-3, 1.5, 7.0, 0.30000000000000004, 2.0, 1.0]);
        for odd in [&b"0, 1,2,3\n"[..], b"0,1,2\n", b"0,1,2,3,\n", b"0,\"1\",2,3\n", b"0,1,2,nan\n", b"\n"] {
            assert_eq!(rows.fast(odd, 0), None, "{}", String::from_utf8_lossy(odd));
        }
        assert_eq!(field_end(b"abcdefghij,k", 0, b','), 10);
        assert_eq!(field_end(b"abcdefgh\nij,k", 2, b','), 8);
        assert_eq!(field_end(b"abc", 0, b','), 3);
    }
}
