//! Unit tests of [`frfkit::signal::lines`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub use frfkit::signal::lines::*;

mod tests {
    use super::*;
    #[test]
    fn lines_by_bin_equal_lines_by_hz_and_errors_tell_values_apart() {
        // fs = 610.35 Hz, N = 1024: lines typed in Hz need many digits, bins do not
        let g = Grid { fs_hz: 610.35, samples_per_period: 1024 };
        let by_bin = Lines::parse("bins:1:2:11").unwrap();
        let hz: Vec<f64> = [1, 3, 5, 7, 9, 11].iter().map(|&k| g.freq_hz(k)).collect();
        assert_eq!(by_bin.harmonics(&g).unwrap(), Lines::Hz(hz).harmonics(&g).unwrap());
        assert_eq!(by_bin.harmonics(&g).unwrap(), [1, 3, 5, 7, 9, 11]);
        assert!(
            Lines::parse("bins:3,3")
                .unwrap()
                .harmonics(&g)
                .unwrap_err()
                .to_string()
                .contains("bin 3 is listed")
        );
        assert!(Lines::parse("bins:512").unwrap().harmonics(&g).is_err());
        // an off-grid value close to a valid one: both printed so they differ
        let near = g.freq_hz(5) * (1.0 + 1e-5);
        let e = g.harmonic(near).unwrap_err().to_string();
        assert!(
            e.contains(&format!("line {near} Hz")) && e.contains(&format!("bin 5 = {} Hz", g.freq_hz(5))),
            "{e}"
        );
        assert!(e.contains("'bins:5,6'") || e.contains("'bins:4,5'"), "{e}");
    }

    #[test]
    fn parses_matlab_ranges() {
        let v = parse_list("0.1:0.1:1.5,2:15").unwrap();
        assert_eq!(v.len(), 15 + 14);
        assert!((v[14] - 1.5).abs() < 1e-12);
        assert_eq!(v[15], 2.0);
        assert_eq!(*v.last().unwrap(), 15.0);
        assert_eq!(parse_list("3").unwrap(), vec![3.0]);
        assert!(parse_list("1:0:3").is_err());
        assert!(parse_list("1,,3").is_err());
        assert!(parse_list("a:2").is_err());
        assert!(parse_list("5:1").is_err());
        // found by the fuzzer: a count beyond usize wrapped to an empty range
        for huge in ["1:15e77", "-1e308:1e308", "0:1e-300:1"] {
            let e = parse_list(huge).unwrap_err().to_string();
            assert!(e.contains("too many values"), "{huge}: {e}");
        }
        assert_eq!(parse_list("0:1:9999999").unwrap().len(), 10_000_000);
    }

    #[test]
    fn grid_accepts_thesis_lines_and_names_nearest_valid() {
        let g = Grid { fs_hz: 1000.0, samples_per_period: 10_000 };
        let ks = g.harmonics(&parse_list("0.1:0.1:1.5,2:15").unwrap()).unwrap();
        assert_eq!(ks[0], 1);
        assert_eq!(ks[14], 15);
        assert_eq!(*ks.last().unwrap(), 150);
        let e = g.harmonic(0.15).unwrap_err().to_string();
        assert!(e.contains("0.15 Hz") && e.contains("bin 1 = 0.1 Hz, bin 2 = 0.2 Hz"), "{e}");
        let e = g.harmonic(500.0).unwrap_err().to_string();
        assert!(e.contains("Nyquist"), "{e}");
        assert!(g.harmonic(0.0).is_err());
        assert!(g.harmonics(&[1.0, 1.0]).unwrap_err().to_string().contains("more than once"));
    }

    #[test]
    fn odd_and_random_odd_sets() {
        let ks: Vec<usize> = (1..=24).collect();
        let (exc, det) = apply_line_set(&ks, LineSet::Odd, 0).unwrap();
        assert!(exc.iter().all(|k| k % 2 == 1));
        assert_eq!(exc.len(), 12);
        assert_eq!(det.len(), 12);
        let (exc, det) = apply_line_set(&ks, LineSet::RandomOdd { group: 3 }, 5).unwrap();
        assert_eq!(exc.len(), 8);
        let odd_det: Vec<usize> = det.iter().filter(|d| d.odd).map(|d| d.k).collect();
        assert_eq!(odd_det.len(), 4);
        // exactly one odd detection line in each group of three consecutive odd harmonics
        for (g, chunk) in [1usize, 7, 13, 19].iter().enumerate() {
            let in_group = odd_det.iter().filter(|&&k| k >= *chunk && k < chunk + 6).count();
            assert_eq!(in_group, 1, "group {g}");
        }
        assert!(apply_line_set(&[2, 4], LineSet::Odd, 0).is_err());
    }
}
