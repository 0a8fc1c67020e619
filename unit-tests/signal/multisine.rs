//! Unit tests of [`frfkit::signal::multisine`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub(crate) use frfkit::signal::metrics::crest_factor;
pub use frfkit::signal::multisine::*;
pub(crate) use frfkit::spectral::{dft, idft};
pub(crate) use std::f64::consts::PI;

mod tests {
    use super::*;
    use crate::spectral::dft_naive;

    /// Direct summation of eq. (3.28): the oracle for the inverse-DFT synthesis.
    fn sum_of_cosines(n: usize, ks: &[usize], a: &[f64], p: &[f64]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                ks.iter()
                    .zip(a)
                    .zip(p)
                    .map(|((&k, &a), &p)| {
                        a * (std::f64::consts::TAU * ((k * i) % n) as f64 / n as f64 + p).cos()
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn schroeder_phase_formula() {
        let p = schroeder_phases(5);
        for (i, &v) in p.iter().enumerate() {
            let k = (i + 1) as f64;
            let expect = -k * (k - 1.0) * PI / 5.0;
            assert!((wrap(v - expect)).abs() < 1e-12);
        }
    }

    #[test]
    fn weighted_schroeder_reduces_to_eq_3_28_and_helps_shaped_spectra() {
        let flat = schroeder_phases_for(&[2.0; 7]);
        for (a, b) in flat.iter().zip(schroeder_phases(7)) {
            assert!(wrap(a - b).abs() < 1e-12);
        }
        // the general formula equals its closed form for unequal powers too
        let amp = [1.0, 2.0, 3.0, 4.0];
        let total: f64 = amp.iter().map(|a| a * a).sum();
        let p = schroeder_phases_for(&amp);
        for (k, pk) in p.iter().enumerate() {
            let direct: f64 = -std::f64::consts::TAU
                * (0..k).map(|l| (k - l) as f64 * amp[l] * amp[l] / total).sum::<f64>();
            assert!(wrap(pk - direct).abs() < 1e-12, "k={k}");
        }
        // amplitude ∝ f on 60 consecutive lines: lower crest than the flat formula's phases
        let n = 4096;
        let ks: Vec<usize> = (1..=60).collect();
        let a: Vec<f64> = ks.iter().map(|&k| k as f64).collect();
        let cf_flat = crest_factor(&synthesize(n, &ks, &a, &schroeder_phases(60)));
        let cf_weighted = crest_factor(&synthesize(n, &ks, &a, &schroeder_phases_for(&a)));
        assert!(cf_weighted < cf_flat - 0.2, "{cf_weighted} vs {cf_flat}");
    }

    #[test]
    fn schroeder_multisine_has_energy_only_at_requested_lines() {
        // §3.9.1 multisine on the 50 Hz grid with a 10 s period, amplitude x3 above 2 Hz.
        let n = 500;
        let ks: Vec<usize> =
            vec![1, 2, 3, 4, 5, 7, 9, 11, 13, 15, 17, 19, 25, 30, 40, 50, 60, 70, 80, 90, 100, 140, 200];
        let a: Vec<f64> = ks.iter().map(|&k| if k > 20 { 3.0 } else { 1.0 }).collect();
        let p = schroeder_phases(ks.len());
        let u = synthesize(n, &ks, &a, &p);
        let oracle = sum_of_cosines(n, &ks, &a, &p);
        for (x, y) in u.iter().zip(&oracle) {
            assert!((x - y).abs() < 1e-12, "synthesis vs direct sum");
        }
        let spec = dft_naive(&u);
        let peak = spec.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (k, v) in spec.iter().enumerate().take(n / 2 + 1) {
            if let Some(i) = ks.iter().position(|&kk| kk == k) {
                let expect = C64::from_polar((n as f64).sqrt() * a[i] / 2.0, p[i]);
                assert!((v - expect).norm() < 1e-12 * expect.norm(), "line {k}");
            } else {
                assert!(v.norm() < 1e-10 * peak, "bin {k} has {}", v.norm() / peak);
            }
        }
    }

    #[test]
    fn schroeder_crest_is_low_and_minimisation_lowers_it_further() {
        let n = 4096;
        let ks: Vec<usize> = (1..=64).collect();
        let a = vec![1.0; ks.len()];
        let cf_s = crest_factor(&synthesize(n, &ks, &a, &schroeder_phases(ks.len())));
        // random phases: average over 20 realisations
        let cf_r: f64 =
            (0..20).map(|s| crest_factor(&synthesize(n, &ks, &a, &random_phases(ks.len(), s)))).sum::<f64>()
                / 20.0;
        assert!(cf_s < 1.8, "Schroeder crest {cf_s}");
        assert!(cf_r > 2.5, "random-phase crest {cf_r}");
        let (p, rep) = minimize_crest(n, &ks, &a, &schroeder_phases(ks.len()), 200);
        assert!((rep.before - cf_s).abs() < 1e-12);
        let u = synthesize(n, &ks, &a, &p);
        assert!((crest_factor(&u) - rep.after).abs() < 1e-12);
        assert!(rep.after < rep.before - 0.05, "{rep:?}");
        // amplitudes untouched
        let spec = dft(&u);
        for (&k, &ak) in ks.iter().zip(&a) {
            assert!((spec[k].norm() - (n as f64).sqrt() * ak / 2.0).abs() < 1e-10);
        }
        let (_, rep_r) = minimize_crest(n, &ks, &a, &random_phases(ks.len(), 1), 200);
        assert!(rep_r.after < rep_r.before * 0.8, "{rep_r:?}");
    }
}
