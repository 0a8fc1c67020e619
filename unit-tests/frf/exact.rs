//! Unit tests of [`frfkit::frf::exact`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::frf::exact::*;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    fn cases() -> Vec<RelativeNoise> {
        vec![
            RelativeNoise { sigma_y: 0.3, sigma_u: 0.4, rho: C64::from_polar(0.5, 0.7) },
            RelativeNoise { sigma_y: 0.1, sigma_u: 0.5, rho: C64::new(0.0, 0.0) },
            RelativeNoise { sigma_y: 0.2, sigma_u: 0.25, rho: C64::from_polar(0.9, -2.0) },
        ]
    }

    #[test]
    fn thesis_eq_c13_as_printed_is_not_a_density() {
        // (C.13)–(C.16) verbatim, in their convention ρ_th = conj(ρ)
        let n = cases()[0];
        let printed = |z: C64| {
            let r = n.rho.conj();
            let (sy, su) = (n.sigma_y, n.sigma_u);
            let a = sy * sy - 2.0 * sy * su * (r * z).re + su * su * z.norm_sqr();
            let b = (z - 1.0) * (r * sy - z * su) * su;
            (su * su * sy * sy * (1.0 - r.norm_sqr()) / a + (b / a + 1.0).norm_sqr())
                * (-(z - 1.0).norm_sqr() / a).exp()
                / (std::f64::consts::PI * a)
        };
        let (h, span) = (0.01, 7.0);
        let steps = (2.0 * span / h) as i64;
        let (mut ours, mut theirs) = (0.0, 0.0);
        for i in 0..steps {
            for j in 0..steps {
                let z = C64::new(1.0 - span + i as f64 * h, -span + j as f64 * h);
                ours += density(&n, z) * h * h;
                theirs += printed(z) * h * h;
            }
        }
        assert!((ours - 1.0).abs() < 5e-3, "derived density integrates to {ours}");
        assert!(theirs > 1.3, "the printed form integrates to {theirs}");
    }

    #[test]
    fn density_integrates_to_one() {
        for n in cases() {
            let total = coverage(&n, 60.0);
            assert!((total - 1.0).abs() < 2e-3, "{n:?}: {total}");
        }
    }

    #[test]
    fn radius_matches_monte_carlo_of_eq_c12_at_low_input_snr() {
        let mut rng = SeededRng::new(21, Stream::OutputNoise(7));
        for n in cases() {
            // y, u jointly circular with E[y ū] = ρ σ_y σ_u: u = σ_u a, y = σ_y (ρ a + sqrt(1−|ρ|²) b)
            let c = (1.0 - n.rho.norm_sqr()).sqrt();
            let mut d: Vec<f64> = (0..200_000)
                .map(|_| {
                    let a = C64::new(rng.normal(), rng.normal()) / std::f64::consts::SQRT_2;
                    let b = C64::new(rng.normal(), rng.normal()) / std::f64::consts::SQRT_2;
                    let u = a * n.sigma_u;
                    let y = (n.rho * a + b * c) * n.sigma_y;
                    ((1.0 + y) / (1.0 + u) - 1.0).norm()
                })
                .collect();
            d.sort_by(f64::total_cmp);
            for p in [0.9, 0.95] {
                let mc = d[(p * d.len() as f64) as usize];
                let r = radius(&n, p).unwrap();
                assert!((r / mc - 1.0).abs() < 0.02, "{n:?} p = {p}: exact {r} vs Monte Carlo {mc}");
                // at this low input SNR the Gaussian start underestimates the region
                let r0 = (n.sigma_y.powi(2) + n.sigma_u.powi(2) - 2.0 * n.sigma_y * n.sigma_u * n.rho.re)
                    .sqrt()
                    * (-(1.0 - p).ln()).sqrt();
                assert!(r > r0 * 0.9, "{r} vs Gaussian {r0}");
            }
        }
    }
}
