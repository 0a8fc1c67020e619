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
