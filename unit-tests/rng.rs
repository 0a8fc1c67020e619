//! Unit tests of [`frfkit::rng`].

#![allow(unused_imports)]

pub use frfkit::rng::*;
pub(crate) use rand_chacha::ChaCha8Rng;
pub(crate) use rand_core::{Rng, SeedableRng};

mod tests {
    use super::*;

    #[test]
    fn same_seed_same_numbers_and_streams_differ() {
        let a: Vec<f64> = {
            let mut r = SeededRng::new(7, Stream::Phases);
            (0..5).map(|_| r.uniform()).collect()
        };
        let b: Vec<f64> = {
            let mut r = SeededRng::new(7, Stream::Phases);
            (0..5).map(|_| r.uniform()).collect()
        };
        let c: Vec<f64> = {
            let mut r = SeededRng::new(7, Stream::Prms);
            (0..5).map(|_| r.uniform()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    /// Literal draws, the same on every platform and release (a change here changes every
    /// fixture with noise or random phases). The normals are the Box–Muller pair of the first
    /// two uniforms of their stream: Python's `math` gives the same two numbers from
    /// u1 = 1 − 0.5781348819643628, u2 = 0.696022549976112.
    #[test]
    fn pinned_draws() {
        let mut r = SeededRng::new(1, Stream::Phases);
        let u: Vec<f64> = (0..3).map(|_| r.uniform()).collect();
        assert_eq!(u, [0.8519121608441852, 0.050913366002028115, 0.5587525496308465]);
        let mut r = SeededRng::new(2, Stream::LineSelection);
        let b: Vec<u64> = (0..4).map(|_| r.below(1000)).collect();
        assert_eq!(b, [791, 538, 319, 652]);
        let mut r = SeededRng::new(3, Stream::OutputNoise(0));
        let u: Vec<f64> = (0..2).map(|_| r.uniform()).collect();
        assert_eq!(u, [0.5781348819643628, 0.696022549976112]);
        let mut r = SeededRng::new(3, Stream::OutputNoise(0));
        let n: Vec<f64> = (0..4).map(|_| r.normal()).collect();
        assert_eq!(n, [-0.4370914949626583, -1.2389876141922225, 1.5518897807434164, -1.0179724891647686]);
        let mut r = SeededRng::new(u64::MAX, Stream::Study(7));
        assert_eq!([r.normal(), r.normal()], [-0.7409920959941054, 0.6208691184373663]);
    }

    #[test]
    fn normal_moments_within_statistical_bounds() {
        // n = 200_000 draws: the sample mean has sd 1/sqrt(n) = 0.0022, the sample variance
        // sd sqrt(2/n) = 0.0032 and the fourth moment sd sqrt(96/n) = 0.022; bounds are 5 sd.
        let n = 200_000;
        let mut r = SeededRng::new(3, Stream::OutputNoise(0));
        let x: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 5.0 * 0.0023, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 0.0032, "var {var}");
        assert!((m4 - 3.0).abs() < 5.0 * 0.022, "fourth moment {m4}");
    }

    #[test]
    fn below_is_uniform() {
        let mut r = SeededRng::new(11, Stream::LineSelection);
        let mut counts = [0usize; 3];
        for _ in 0..30_000 {
            counts[r.below(3) as usize] += 1;
        }
        // Each count ~ Binomial(30000, 1/3): sd = 81.6; allow 5 sd.
        for c in counts {
            assert!((c as f64 - 10_000.0).abs() < 410.0, "{counts:?}");
        }
    }
}
