//! Unit tests of [`frfkit::frf::estimate::detect`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::estimate::Excitation;
pub use frfkit::frf::estimate::detect::*;
pub(crate) use frfkit::io::experiment::ExperimentSource;
pub(crate) use frfkit::signal::lines::Grid;

mod tests {
    use super::*;
    use crate::signal::multisine::{schroeder_phases_for, synthesize};

    fn multisine(n: usize, ks: &[usize], amp: impl Fn(usize) -> f64) -> Vec<f64> {
        let a: Vec<f64> = ks.iter().map(|&k| amp(k)).collect();
        synthesize(n, ks, &a, &schroeder_phases_for(&a))
    }

    #[test]
    fn the_lines_of_full_odd_random_odd_and_sparse_designs_are_found() {
        let n = 1000;
        let odd: Vec<usize> = (1..200).step_by(2).collect();
        let random_odd: Vec<usize> = odd.iter().copied().filter(|k| k % 8 != 5).collect();
        let sparse: Vec<usize> = vec![1, 2, 3, 5, 8, 13, 21, 34, 55, 89, 144, 233, 377];
        let full: Vec<usize> = (1..=400).collect();
        for ks in [&odd, &random_odd, &sparse, &full] {
            // a profile of 30 dB over the band, and measurement noise 60 dB below the lines
            let x = multisine(n, ks, |k| 10f64.powf(-1.5 * k as f64 / 499.0));
            let mut rng = crate::rng::SeededRng::new(1, crate::rng::Stream::Study(38));
            let noisy: Vec<f64> = x.iter().map(|v| v + 1e-4 * rng.normal()).collect();
            for sig in [&x, &noisy] {
                let (got, gap) = excited_bins(sig).unwrap();
                assert_eq!(&got, ks, "gap {gap}");
                assert!(gap >= MIN_GAP_DB);
            }
        }
        // white noise: refused
        let mut rng = crate::rng::SeededRng::new(2, crate::rng::Stream::Study(38));
        let w: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let e = excited_bins(&w).unwrap_err().to_string();
        assert!(e.contains("no excited lines stand out"), "{e}");
    }
}
