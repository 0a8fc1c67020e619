//! Unit tests of [`frfkit::signal::prms`].

#![allow(unused_imports)]

pub(crate) use frfkit::rng::{SeededRng, Stream};
pub use frfkit::signal::prms::*;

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
