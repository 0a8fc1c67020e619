//! Unit tests of [`frfkit::frf::lpm`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::confidence::radius_factor;
pub use frfkit::frf::lpm::*;
pub(crate) use frfkit::frf::periodic::Estimated;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};
    use crate::sim::{SimConfig, simulate};
    use crate::spectral::dft;
    use crate::testutil::second_order as plant;

    /// Random (non-periodic) excitation from rest: returns (Y, U, bins, truth).
    fn record(noise: f64, seed: u64) -> (Vec<C64>, Vec<C64>, Vec<usize>, Vec<C64>) {
        let g = plant();
        let n = 4000; // 80 s at 50 Hz, resolution 0.0125 Hz
        let mut rng = SeededRng::new(seed, Stream::Prms);
        let u: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.output_noise_std = vec![noise];
        cfg.seed = seed;
        let out = simulate(&g, None, std::slice::from_ref(&u), &cfg).unwrap();
        let (yf, uf) = (dft(&out.y[0]), dft(&out.u[0]));
        let bins: Vec<usize> = (8..=800).collect(); // 0.1 .. 10 Hz
        let truth = bins
            .iter()
            .map(|&k| g.eval_at(g.domain.point(k as f64 * 50.0 / n as f64)).unwrap()[(0, 0)])
            .collect();
        (yf, uf, bins, truth)
    }

    #[test]
    fn lpm_removes_the_leakage_that_biases_the_plain_dft_ratio() {
        let (y, u, bins, truth) = record(0.0, 3);
        let plain: f64 =
            bins.iter().zip(&truth).map(|(&k, t)| (y[k] / u[k] - t).norm() / t.norm()).sum::<f64>()
                / bins.len() as f64;
        let est = lpm(&[y], &[u], &bins, LpmOptions::default_for(1, 2), 0.95).unwrap();
        let ours: f64 =
            est.g.value.iter().zip(&truth).map(|(g, t)| (g[(0, 0)] - t).norm() / t.norm()).sum::<f64>()
                / bins.len() as f64;
        eprintln!("mean relative error: plain DFT ratio {plain:.4}, LPM {ours:.2e}");
        assert!(plain > 0.02, "the plain ratio should be visibly biased by leakage: {plain}");
        assert!(ours < plain / 20.0, "LPM mean relative error {ours} vs plain {plain}");
        // the transient term is what the plain ratio mistook for the plant
        assert!(est.transient.iter().any(|t| t[0].norm() > 0.0));
    }

    #[test]
    fn lpm_noise_level_and_confidence_hold_on_noisy_data() {
        let sigma = 0.002;
        let (y, u, bins, truth) = record(sigma, 11);
        let est = lpm(&[y], &[u], &bins, LpmOptions::default_for(1, 2), 0.95).unwrap();
        // the output noise variance per bin of the 1/√N-scaled DFT is σ²
        let mean_cv = est.noise.iter().map(|c| c[(0, 0)].re).sum::<f64>() / est.noise.len() as f64;
        assert!(
            (mean_cv / (sigma * sigma) - 1.0).abs() < 0.15,
            "noise variance {mean_cv} vs {}",
            sigma * sigma
        );
        let inside = est
            .g
            .value
            .iter()
            .zip(&est.g.radius)
            .zip(&truth)
            .filter(|((g, r), t)| (g[(0, 0)] - **t).norm() <= r[(0, 0)])
            .count();
        let coverage = inside as f64 / bins.len() as f64;
        assert!((0.88..=0.995).contains(&coverage), "coverage {coverage}");
    }
}
