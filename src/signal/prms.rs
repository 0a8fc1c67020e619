//! Pseudo-random multi-level signal (PRMS), §3.4.4 (Jelali & Kroll 2003): a seeded sequence
//! that holds a level for `clock_samples` samples and then jumps to a new one, the levels lying
//! within the bounds `[−1, 1]` (scaled to `--peak` afterwards).

use crate::rng::{SeededRng, Stream};

/// One period of `n` samples (`n` a multiple of `clock_samples`). With `levels = None` every
/// held value is uniform in `[−1, 1]`; with `Some(L)` (L ≥ 2) it is one of `L` equally spaced
/// levels `−1 + 2i/(L−1)`, chosen uniformly.
///
/// # Panics
/// If `clock_samples` is 0 or does not divide `n`.
pub fn prms(n: usize, clock_samples: usize, levels: Option<usize>, seed: u64) -> Vec<f64> {
    assert!(clock_samples > 0 && n.is_multiple_of(clock_samples));
    let mut rng = SeededRng::new(seed, Stream::Prms);
    (0..n / clock_samples)
        .flat_map(|_| {
            let v = match levels {
                None => 2.0 * rng.uniform() - 1.0,
                Some(l) => -1.0 + 2.0 * rng.below(l as u64) as f64 / (l - 1) as f64,
            };
            std::iter::repeat_n(v, clock_samples)
        })
        .collect()
}
