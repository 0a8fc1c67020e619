//! Unit tests of [`frfkit::io::mcap::fields`].

#![allow(unused_imports)]

pub use frfkit::io::mcap::fields::*;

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
