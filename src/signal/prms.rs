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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_levels_within_bounds() {
        let u = prms(3000, 10, None, 4);
        assert!(u.iter().all(|v| (-1.0..=1.0).contains(v)));
        assert!(u.chunks(10).all(|c| c.iter().all(|&v| v == c[0])));
        // uniform on [−1, 1]: mean 0 (sd 0.577/√300 = 0.033), variance 1/3 (sd ≈ 0.017)
        let held: Vec<f64> = u.chunks(10).map(|c| c[0]).collect();
        let mean = held.iter().sum::<f64>() / held.len() as f64;
        let var = held.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (held.len() - 1) as f64;
        assert!(mean.abs() < 0.17, "{mean}");
        assert!((var - 1.0 / 3.0).abs() < 0.09, "{var}");
        let l = prms(400, 4, Some(3), 1);
        assert!(l.iter().all(|&v| v == -1.0 || v == 0.0 || v == 1.0));
        assert_eq!(prms(400, 4, Some(3), 1), l, "seeded");
    }
}
