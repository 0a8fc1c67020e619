//! Unit tests of [`frfkit::frf::quality`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::frf::periodic::PeriodSpectra;
pub use frfkit::frf::quality::*;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn lilliefors_rejects_at_the_nominal_rate_on_gaussian_data_and_often_on_uniform_data() {
        let mut rng = SeededRng::new(5, Stream::OutputNoise(3));
        let trials = 2000;
        for n in [20usize, 50, 99, 200] {
            let (mut gauss, mut unif) = (0, 0);
            for _ in 0..trials {
                let g: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
                let u: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
                gauss += (lilliefors(&g).1 < 0.05) as usize;
                unif += (lilliefors(&u).1 < 0.05) as usize;
            }
            let (rg, ru) = (gauss as f64 / trials as f64, unif as f64 / trials as f64);
            // binomial sd at 0.05 over 2000 trials: 0.005; allow 3.5 sd around the nominal rate
            assert!((rg - 0.05).abs() < 0.018, "n = {n}: Gaussian rejection rate {rg}");
            // published power against the uniform distribution at α = 0.05 (Lilliefors 1967;
            // Razali & Wah 2011): ≈ 0.1 at n = 20, ≈ 0.25 at n = 50, ≈ 0.5 at n = 100
            let floor = match n {
                20 => 0.07,
                50 => 0.15,
                99 => 0.35,
                _ => 0.75,
            };
            assert!(ru > floor && ru > 1.5 * rg, "n = {n}: uniform rejection rate {ru}");
        }
    }

    #[test]
    fn lilliefors_statistic_of_a_known_sample() {
        // D of a fixed sample, checked by hand against the definition (max |F_n − Φ|) with
        // Φ from erfc: the values below come from that direct evaluation, not from this code
        let x = [-1.2, -0.4, 0.1, 0.3, 0.9, 1.7];
        let (d, p) = lilliefors(&x);
        let mean = x.iter().sum::<f64>() / 6.0;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 5.0).sqrt();
        let phi = |v: f64| 0.5 * libm::erfc(-(v - mean) / sd / std::f64::consts::SQRT_2);
        let direct = x
            .iter()
            .enumerate()
            .map(|(i, &v)| ((i + 1) as f64 / 6.0 - phi(v)).max(phi(v) - i as f64 / 6.0))
            .fold(0.0, f64::max);
        assert!((d - direct).abs() < 1e-15);
        assert!(p > 0.1, "a near-normal sample is not rejected: p = {p}");
    }

    #[test]
    fn jarque_bera_has_its_chi2_rate_on_large_gaussian_samples() {
        let mut rng = SeededRng::new(8, Stream::OutputNoise(4));
        let (trials, n) = (2000, 500);
        let rejected = (0..trials)
            .filter(|_| {
                let g: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
                jarque_bera(&g).1 < 0.05
            })
            .count();
        let rate = rejected as f64 / trials as f64;
        assert!((0.025..0.075).contains(&rate), "{rate}");
        let u: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        assert!(jarque_bera(&u).1 < 1e-4, "uniform kurtosis 1.8 is far from 3");
    }

    #[test]
    fn snr_and_convergence_of_a_noisy_constant_spectrum() {
        // one channel, one line: X_p = 3 + noise; the SNR is |mean|/sd and e_R(P) = 0
        let mut rng = SeededRng::new(2, Stream::OutputNoise(5));
        let p = 40;
        let data: Vec<C64> = (0..p).map(|_| C64::new(3.0 + 0.1 * rng.normal(), 0.1 * rng.normal())).collect();
        let spec = PeriodSpectra::new(1, p, 1, data.clone());
        let st = line_stats(&spec, 0, 100);
        let mean = data.iter().sum::<C64>() / p as f64;
        let sd = (data.iter().map(|v| (v - mean).norm_sqr()).sum::<f64>() / (p - 1) as f64).sqrt();
        assert!((st.snr[0] - mean.norm() / sd).abs() < 1e-12);
        assert!((st.amplitude[0] - 0.2 * mean.norm()).abs() < 1e-12);
        let e = convergence(&spec, 0);
        assert_eq!(e.len(), p);
        assert!(e[p - 1].abs() < 1e-12, "e_R(P) = {}", e[p - 1]);
        let early = e[..10].iter().sum::<f64>() / 10.0;
        let late = e[p - 11..p - 1].iter().sum::<f64>() / 10.0;
        assert!(early > 2.0 * late, "e_R decreases with m: {early} vs {late}");
    }
}
