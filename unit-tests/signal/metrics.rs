//! Unit tests of [`frfkit::signal::metrics`].

#![allow(unused_imports)]

pub use frfkit::signal::metrics::*;
pub(crate) use frfkit::spectral::dft;

mod tests {
    use super::*;
    use std::f64::consts::{SQRT_2, TAU};

    #[test]
    fn single_sine_has_textbook_values() {
        // A sine: Cr = √2, all power in band, Tf = 1 (Pintelon & Schoukens' normalisation).
        let n = 1000;
        let u: Vec<f64> = (0..n).map(|i| 2.5 * (TAU * 7.0 * i as f64 / n as f64).cos()).collect();
        let m = metrics(&u, &[7]);
        assert!((m.rms - 2.5 / SQRT_2).abs() < 1e-12);
        assert!((m.crest_factor - SQRT_2).abs() < 1e-12);
        assert!((m.power_ratio - 1.0).abs() < 1e-12);
        assert!((m.crest_factor_effective - m.crest_factor).abs() < 1e-9);
        assert!((m.time_factor - 1.0).abs() < 1e-12, "Tf = {}", m.time_factor);
    }

    #[test]
    fn out_of_band_power_raises_effective_crest() {
        // Two equal sines, only one of interest: P_i/P_T = 1/2, so Cr_eff = Cr·√2.
        let n = 1024;
        let u: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                (TAU * 5.0 * t).cos() + (TAU * 40.0 * t + 1.0).cos()
            })
            .collect();
        let m = metrics(&u, &[5]);
        assert!((m.power_ratio - 0.5).abs() < 1e-12);
        assert!((m.crest_factor_effective / m.crest_factor - SQRT_2).abs() < 1e-12);
        assert!((m.power_total - 1.0).abs() < 1e-12);
    }
}
