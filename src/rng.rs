//! Seeded, value-stable random numbers.
//!
//! Every random quantity in frfkit (random phases, PRMS levels, simulated noise) is drawn from
//! a ChaCha8 stream (`rand_chacha`), which is a fixed, portable algorithm: the same seed gives
//! the same numbers on every platform and every release. Independent quantities use separate
//! streams of the same seed ([`Stream`]), so adding a noise channel never changes the others.
//! Gaussian numbers use the Box–Muller transform written here rather than a distribution crate
//! whose sampling algorithm is allowed to change between versions (which would change fixtures).
//! The uniforms and integers are bit-identical on every platform; the normals go through the
//! platform's `ln` and `sin_cos`, whose last bit can differ between C libraries (glibc and the
//! pure-Rust `libm` crate disagree on about 10 % of draws). The tests pin literal draws of both, so
//! such a platform shows up as a failing test rather than as silently different fixtures.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// Stream identifiers: one per independent use of a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Random multisine phases.
    Phases,
    /// Random-odd detection-line selection.
    LineSelection,
    /// PRMS levels.
    Prms,
    /// Output measurement noise of channel `i`.
    OutputNoise(u32),
    /// Input measurement noise of channel `i`.
    InputNoise(u32),
    /// Test fixtures and Monte-Carlo studies (random models, repeated runs).
    Study(u32),
    /// Random starting points of multi-start optimisations.
    Multistart,
    /// Samples of an FRF's confidence region (margin intervals).
    FrfSampling,
}

impl Stream {
    fn id(self) -> u64 {
        match self {
            Stream::Phases => 1,
            Stream::LineSelection => 2,
            Stream::Prms => 3,
            Stream::OutputNoise(i) => (1 << 32) | u64::from(i),
            Stream::InputNoise(i) => (2 << 32) | u64::from(i),
            Stream::Study(i) => (3 << 32) | u64::from(i),
            Stream::Multistart => 4,
            Stream::FrfSampling => 5,
        }
    }
}

/// A seeded generator for one [`Stream`].
pub struct SeededRng {
    inner: ChaCha8Rng,
    spare_normal: Option<f64>,
}

impl SeededRng {
    /// Generator for `stream` of `seed`.
    pub fn new(seed: u64, stream: Stream) -> Self {
        let mut inner = ChaCha8Rng::seed_from_u64(seed);
        inner.set_stream(stream.id());
        SeededRng { inner, spare_normal: None }
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.inner.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in `0..n` (n > 0), by rejection so there is no modulo bias.
    ///
    /// # Panics
    /// If `n` is 0.
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0);
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let x = self.inner.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }

    /// Standard normal N(0, 1) by the Box–Muller transform (Box & Muller, 1958).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // 1 - U lies in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare_normal = Some(r * s);
        r * c
    }
}

#[cfg(test)]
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
