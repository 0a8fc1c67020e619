//! Unit tests of [`frfkit::io::frf_table`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::io::csv::{parse_number, push_f64};
pub(crate) use frfkit::io::frf_file::FrfFile;
pub use frfkit::io::frf_table::*;
pub(crate) use std::collections::HashMap;

mod tests {
    use super::*;

    fn cube(ny: usize, nu: usize, nf: usize, f: impl Fn(usize, usize, usize) -> f64) -> Vec<Vec<Vec<f64>>> {
        (0..ny).map(|o| (0..nu).map(|i| (0..nf).map(|k| f(o, i, k)).collect()).collect()).collect()
    }

    fn sample(std: bool, coherence: bool) -> FrfFile {
        // doubles whose shortest forms have 17 digits, subnormal-free but odd
        let odd = |o: usize, i: usize, k: usize| {
            ((o * 7 + i * 3 + k) as f64 + 0.1).sqrt() * (-1f64).powi(k as i32) / 3.0
        };
        FrfFile {
            std: std.then(|| cube(2, 3, 5, |o, i, k| odd(o, i, k).abs() * 1e-3)),
            coherence: coherence.then(|| cube(2, 3, 5, |o, i, k| 1.0 / (1.0 + (o + i + k) as f64))),
            ..FrfFile::response(
                vec!["u.1".into(), "us".into(), "w".into()],
                vec!["sensors/pp".into(), "ps".into()],
                (0..5).map(|k| 0.1 * k as f64 + 1.0 / 3.0).collect(),
                cube(2, 3, 5, odd),
                cube(2, 3, 5, |o, i, k| odd(i, o, k) * 1e-7),
            )
        }
    }

    #[test]
    fn tables_round_trip_bit_for_bit() {
        for (std, coherence) in [(false, false), (true, false), (false, true), (true, true)] {
            let f = sample(std, coherence);
            let text = write_table(&f).unwrap();
            let first = text.lines().next().unwrap();
            assert!(first.starts_with("freq_hz,sensors/pp/u.1.re,sensors/pp/u.1.im,"), "{first}");
            let back = read_table("t.csv", text.as_bytes()).unwrap();
            assert_eq!(back, f, "std {std}, coherence {coherence}");
        }
    }

    #[test]
    fn magnitude_and_phase_read_as_the_complex_value() {
        // exact cases: 20 dB is 10, 0° and 90°, 180° in radians; then any value written both ways
        let text = "freq_hz,y/u.mag_db,y/u.phase_deg,y/v.mag,y/v.phase_rad\n\
                    1,20,0,2,3.141592653589793\n\
                    2,0,90,0.5,0\n";
        let f = read_table("p.csv", text.as_bytes()).unwrap();
        assert_eq!(f.re[0][0], [10.0, 6.123233995736766e-17]);
        assert_eq!(f.im[0][0], [0.0, 1.0]);
        assert_eq!(f.re[0][1], [-2.0, 0.5]);
        assert!((f.im[0][1][0] - 2.0 * std::f64::consts::PI.sin()).abs() < 1e-300);
        let g = sample(false, false);
        let mut polar = String::from("freq_hz");
        for o in &g.outputs {
            for i in &g.inputs {
                polar.push_str(&format!(",{o}/{i}.mag_db,{o}/{i}.phase_deg"));
            }
        }
        polar.push('\n');
        for k in 0..g.freq_hz.len() {
            polar.push_str(&format!("{}", g.freq_hz[k]));
            for o in 0..2 {
                for i in 0..3 {
                    let (re, im) = (g.re[o][i][k], g.im[o][i][k]);
                    polar.push_str(&format!(
                        ",{},{}",
                        20.0 * re.hypot(im).log10(),
                        im.atan2(re).to_degrees()
                    ));
                }
            }
            polar.push('\n');
        }
        let p = read_table("p.csv", polar.as_bytes()).unwrap();
        for o in 0..2 {
            for i in 0..3 {
                for k in 0..5 {
                    let (a, b) = ((p.re[o][i][k], p.im[o][i][k]), (g.re[o][i][k], g.im[o][i][k]));
                    let err = (a.0 - b.0).hypot(a.1 - b.1) / b.0.hypot(b.1);
                    assert!(err < 1e-14, "{o} {i} {k}: {a:?} vs {b:?}");
                }
            }
        }
    }

    #[test]
    fn bad_tables_are_refused_naming_file_line_and_column() {
        let cases: &[(&str, &str)] = &[
            ("", "empty file"),
            ("f,y/u.re,y/u.im\n1,1,1\n", "the first column must be 'freq_hz'"),
            ("freq_hz\n1\n", "no response columns"),
            ("freq_hz,y/u.real,y/u.im\n1,1,1\n", "column 2 'y/u.real': unknown part"),
            ("freq_hz,yu.re,yu.im\n1,1,1\n", "column 2 'yu.re': no OUTPUT/INPUT"),
            ("freq_hz,y/u,y/u.im\n1,1,1\n", "column 2 'y/u': no .PART"),
            ("freq_hz,y/u.re,y/u.re,y/u.im\n1,1,1,1\n", "column 3 'y/u.re': given twice"),
            ("freq_hz,y/u.re\n1,1\n", "y/u needs either y/u.re and y/u.im"),
            ("freq_hz,y/u.re,y/u.im,y/u.mag\n1,1,1,1\n", "y/u needs either"),
            ("freq_hz,y/u.mag,y/u.mag_db,y/u.phase_deg\n1,1,1,1\n", "y/u needs either"),
            ("freq_hz,y/u.re,y/u.im,z/v.re,z/v.im\n1,1,1,1,1\n", "no columns for y/v"),
            (
                "freq_hz,y/u.re,y/u.im,y/u.std,y/v.re,y/v.im\n1,1,1,1,1,1\n",
                "'std' columns for 1 of 2 elements",
            ),
            ("freq_hz,y/u.re,y/u.im\n1,1,1\n2,1\n", "line 3 has 2 fields but the header has 3"),
            (
                "freq_hz,y/u.re,y/u.im\n1,1,1\n2,1,nan\n",
                "line 3, column 'y/u.im': 'nan' is not a finite number",
            ),
            ("freq_hz,y/u.re,y/u.im\n1,1,x\n", "line 2, column 'y/u.im': 'x' is not a finite number"),
            ("freq_hz,y/u.re,y/u.im\n2,1,1\n1,1,1\n", "line 3: freq_hz 1 is not above"),
            ("freq_hz,y/u.re,y/u.im\n-1,1,1\n", "line 2: freq_hz -1 is not above"),
            ("freq_hz,y/u.mag,y/u.phase_deg\n1,-1,0\n", "line 2, column 'y/u.mag': a magnitude below zero"),
            ("freq_hz,y/u.re,y/u.im,y/u.std\n1,1,1,-1\n", "line 2, column 'y/u.std': a std below zero"),
            ("freq_hz,y/u.re,y/u.im\n", "no data lines"),
        ];
        for (text, want) in cases {
            let e = read_table("bad.csv", text.as_bytes()).unwrap_err().to_string();
            assert!(e.starts_with("bad.csv") && e.contains(want), "{text:?}: {e}");
            assert!(!e.contains('\n'), "one line: {e}");
        }
        // names that would not read back are refused when writing
        for (o, i) in [("y", "a/b"), (" y", "u"), ("y,1", "u"), ("y", ""), ("y\"", "u")] {
            let mut f = sample(false, false);
            f.outputs[0] = o.into();
            f.inputs[0] = i.into();
            assert!(write_table(&f).unwrap_err().to_string().contains("rename it"), "{o:?} {i:?}");
        }
    }

    #[test]
    fn a_header_of_many_distinct_pairs_is_refused_without_a_quadratic_grid() {
        // 200 000 columns naming 100 000 outputs and 100 000 inputs: 10¹⁰ pairs if allocated
        let mut text = String::from(FREQ);
        for k in 0..100_000 {
            text.push_str(&format!(",o{k}/i{k}.re,o{k}/i{k}.im"));
        }
        text.push('\n');
        let e = read_table("wide.csv", text.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("no columns for o0/i1"), "{}", &e[..e.len().min(200)]);
    }

    #[test]
    fn blank_lines_and_crlf_are_read() {
        let f = read_table("c.csv", b"freq_hz,y/u.re,y/u.im\r\n1,2,3\r\n\r\n2,4,5\r\n").unwrap();
        assert_eq!(
            (f.freq_hz, f.re, f.im),
            (vec![1.0, 2.0], vec![vec![vec![2.0, 4.0]]], vec![vec![vec![3.0, 5.0]]])
        );
    }
}
