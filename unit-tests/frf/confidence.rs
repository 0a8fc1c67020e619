//! Unit tests of [`frfkit::frf::confidence`].

#![allow(unused_imports)]

pub use frfkit::frf::confidence::*;

mod tests {
    use super::*;

    #[test]
    fn satterthwaite_is_exact_under_scaling_and_survives_huge_variances() {
        let terms = [(0.3, 4.0), (1.7, 9.0), (0.0, 2.0), (2.2, 5.0)];
        let plain = {
            let total: f64 = terms.iter().map(|t| t.0).sum();
            let d: f64 = terms.iter().filter(|t| t.0 > 0.0).map(|t| t.0 * t.0 / t.1).sum();
            total * total / d
        };
        assert_eq!(satterthwaite(&terms), plain);
        for k in [-1000, -300, 300, 1020] {
            let f = 2f64.powi(k);
            let scaled: Vec<(f64, f64)> = terms.iter().map(|t| (t.0 * f, t.1)).collect();
            assert_eq!(satterthwaite(&scaled), plain, "2^{k}");
        }
        for x in [1.0, 1.5, 3.0, 1e300, 1e-300, f64::MAX] {
            let y = x * pow2_scale(x);
            assert!((1.0..4.0).contains(&y), "{x}: {y}");
        }
    }
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn f2_quantile_inverts_its_cdf_and_has_the_chi2_limit() {
        for d2 in [1.0, 2.0, 6.0, 40.0] {
            for p in [0.5, 0.9, 0.95, 0.99] {
                let x = f2_quantile(p, d2);
                let cdf = 1.0 - (1.0 + 2.0 * x / d2).powf(-d2 / 2.0);
                assert!((cdf - p).abs() < 1e-12);
            }
        }
        // published table value: F(0.95; 2, 10) = 4.1028 (e.g. NIST/SEMATECH F table)
        assert!((f2_quantile(0.95, 10.0) - 4.1028).abs() < 1e-4);
        assert!((radius_factor(0.95, 1e9) - (-(0.05f64).ln()).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn disc_covers_the_truth_at_the_nominal_rate_by_monte_carlo() {
        // ν + 1 complex normal samples per trial; the mean's disc from the sample variance
        let mut rng = SeededRng::new(17, Stream::OutputNoise(0));
        for m in [2usize, 3, 8] {
            let nu = (m - 1) as f64;
            let k = radius_factor(0.95, nu);
            let trials = 20_000;
            let mut hit = 0;
            for _ in 0..trials {
                let z: Vec<(f64, f64)> = (0..m).map(|_| (rng.normal(), rng.normal())).collect();
                let mean = (
                    z.iter().map(|v| v.0).sum::<f64>() / m as f64,
                    z.iter().map(|v| v.1).sum::<f64>() / m as f64,
                );
                let var = z.iter().map(|v| (v.0 - mean.0).powi(2) + (v.1 - mean.1).powi(2)).sum::<f64>() / nu;
                let sd_mean = (var / m as f64).sqrt();
                if (mean.0 * mean.0 + mean.1 * mean.1).sqrt() <= k * sd_mean {
                    hit += 1;
                }
            }
            let rate = hit as f64 / trials as f64;
            // binomial sd at p = 0.95 over 20 000 trials: 0.0015; allow 4 sd
            assert!((rate - 0.95).abs() < 0.006, "m = {m}: coverage {rate}");
        }
    }
}
