//! Unit tests of [`frfkit::stage`].

#![allow(unused_imports)]

pub use frfkit::stage::*;

mod tests {
    use super::*;

    #[test]
    fn series_values_of_a_sine_are_its_amplitude_and_amplitude_over_root_two() {
        // one whole period of A sin: peak A (at a sample), rms A/√2 exactly in the limit; with
        // 400 samples per period the sampled rms equals A/√2 to rounding (Σ sin² = N/2)
        let a = 1e300;
        let n = 400;
        let c: Vec<f64> = (0..n).map(|i| a * (std::f64::consts::TAU * i as f64 / n as f64).sin()).collect();
        let v = series_values(&["y".into()], &[c]);
        assert_eq!(v["samples"], 400);
        assert!((v["y.peak"].as_f64().unwrap() / a - 1.0).abs() < 1e-15);
        assert!((v["y.rms"].as_f64().unwrap() / (a / 2f64.sqrt()) - 1.0).abs() < 1e-13);
        assert!(v["y.final"].as_f64().unwrap() < 0.0);
    }
}
