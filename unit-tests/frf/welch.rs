//! Unit tests of [`frfkit::frf::welch`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::confidence::radius_factor;
pub(crate) use frfkit::frf::periodic::Estimated;
pub use frfkit::frf::welch::*;
pub(crate) use frfkit::spectral::Window;
pub(crate) use nalgebra::DMatrix;
pub(crate) use realfft::RealFftPlanner;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};
    use crate::sim::{SimConfig, simulate};
    use crate::testutil::second_order as plant;

    fn run(noise: f64, seed: u64) -> (H1, Vec<C64>, Vec<usize>) {
        let g = plant();
        let mut rng = SeededRng::new(seed, Stream::Prms);
        let u: Vec<f64> = (0..60_000).map(|_| rng.normal()).collect();
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.output_noise_std = vec![noise];
        cfg.seed = seed;
        let out = simulate(&g, None, std::slice::from_ref(&u), &cfg).unwrap();
        let l = 1000;
        let bins: Vec<usize> = (2..=400).collect(); // 0.1 .. 20 Hz at 0.05 Hz
        let mut c = WelchCollector::new(l, 0.5, Window::Hann, &bins, 2).unwrap();
        for i in 0..u.len() {
            c.push(&[out.y[0][i], out.u[0][i]]);
        }
        let cs = c.finish(0).unwrap();
        let truth = bins
            .iter()
            .map(|&k| g.eval_at(g.domain.point(k as f64 * 50.0 / l as f64)).unwrap()[(0, 0)])
            .collect();
        (h1(&cs, 1, 1, 0, 0.95).unwrap(), truth, bins)
    }

    #[test]
    fn noise_free_white_noise_gives_coherence_near_one_and_a_small_leakage_bias() {
        let (est, truth, _) = run(0.0, 1);
        let worst_coh = est.coherence.iter().map(|c| c[(0, 0)]).fold(1.0, f64::min);
        assert!(worst_coh > 0.99, "coherence {worst_coh}");
        let worst = est
            .g
            .value
            .iter()
            .zip(&truth)
            .map(|(g, t)| (g[(0, 0)] - t).norm() / t.norm())
            .fold(0.0, f64::max);
        assert!(worst < 0.02, "H1 leakage bias with 20 s Hann segments: {worst}");
    }

    #[test]
    fn noisy_errors_stay_within_the_coherence_bound() {
        // output noise at about the output's level near 10 Hz: the coherence drops and the
        // reported std (from coherence / residual spectrum) must cover the actual errors
        let (est, truth, _) = run(0.01, 7);
        let (mut inside, mut total) = (0, 0);
        let mut ratio = 0.0;
        for ((g, r), (s, t)) in est.g.value.iter().zip(&est.g.radius).zip(est.g.std.iter().zip(&truth)) {
            total += 1;
            if (g[(0, 0)] - t).norm() <= r[(0, 0)] {
                inside += 1;
            }
            ratio += ((g[(0, 0)] - t).norm() / s[(0, 0)]).powi(2);
        }
        let coverage = inside as f64 / total as f64;
        let rms = (ratio / total as f64).sqrt();
        assert!((0.90..=0.99).contains(&coverage), "95 % discs cover {coverage}");
        assert!((0.8..1.25).contains(&rms), "RMS of error/std {rms}");
        // and the bound is the classical one: σ²|G|⁻² ≈ (1 − γ²)/(γ²·n_d) for SISO H1
        for ((g, s), c) in est.g.value.iter().zip(&est.g.std).zip(&est.coherence) {
            let gamma2 = c[(0, 0)];
            let classical = g[(0, 0)].norm_sqr() * (1.0 - gamma2) / gamma2;
            let ours = s[(0, 0)].powi(2) * est.g.dof[0][(0, 0)];
            assert!((ours - classical).abs() < 1e-9 * classical.max(1e-30), "{ours} vs {classical}");
        }
    }
}
