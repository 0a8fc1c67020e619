//! Unit tests of [`frfkit::signal::sweep`].

#![allow(unused_imports)]

pub use frfkit::signal::sweep::*;

mod tests {
    use super::*;
    use crate::spectral::dft;

    #[test]
    fn is_periodic_and_smooth_at_the_joins() {
        let u = swept_sine(2000, 2, 30);
        assert!(u[0].abs() < 1e-15 && u[1000].abs() < 1e-12);
        // slope continuity: first differences on both sides of each join agree
        let d_before = u[1000] - u[999];
        let d_after = u[1001] - u[1000];
        assert!((d_before - d_after).abs() < 1e-3 * d_before.abs().max(1e-3));
        let d_wrap = u[0] - u[1999];
        let d_start = u[1] - u[0];
        assert!((d_wrap - d_start).abs() < 1e-3 * d_start.abs().max(1e-3));
    }

    #[test]
    fn spectrum_lies_in_the_swept_band() {
        // fs = 1000 Hz, T0 = 5 s, f0 = 0.2 Hz, sweep 1 Hz .. 15 Hz (k1 = 5, k2 = 75).
        let n = 10_000;
        let (k1, k2) = (5, 75);
        let u = swept_sine(n, k1, k2);
        let spec = dft(&u);
        // bins of the 2T0 period are f0/2 apart: the band is bins 2k1..=2k2
        let total: f64 = spec.iter().skip(1).map(|v| v.norm_sqr()).sum();
        let in_band: f64 = spec[2 * k1..=2 * k2].iter().map(|v| v.norm_sqr()).sum();
        assert!(in_band / total > 0.99, "in-band fraction {}", in_band / total);
        // and there is essentially nothing far outside (beyond 2x the top frequency)
        let far: f64 = spec[4 * k2..].iter().map(|v| v.norm_sqr()).sum();
        assert!(far / total < 1e-6, "far out of band {}", far / total);
    }
}
