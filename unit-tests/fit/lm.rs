//! Unit tests of [`frfkit::fit::lm`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::Result;
pub(crate) use frfkit::fit::basis::{ElementData, PoleSet, Solved, fit_element, solve_element};
pub use frfkit::fit::lm::*;
pub(crate) use nalgebra::{DMatrix, DVector};
pub(crate) use std::f64::consts::PI;

mod tests {
    use super::*;

    #[test]
    fn parametrisation_round_trips() {
        let poles = PoleSet { real: vec![-0.3], pairs: vec![C64::new(-0.2, 1.5)] };
        for stable in [true, false] {
            let par = Parametrisation { discrete: false, stable, n_real: 1 };
            let back = par.poles(&par.to_theta(&poles));
            assert!((back.real[0] - poles.real[0]).abs() < 1e-14);
            assert!((back.pairs[0] - poles.pairs[0]).norm() < 1e-14);
        }
        let dpoles = PoleSet { real: vec![0.95], pairs: vec![C64::from_polar(0.99, 0.1)] };
        for stable in [true, false] {
            let par = Parametrisation { discrete: true, stable, n_real: 1 };
            let back = par.poles(&par.to_theta(&dpoles));
            assert!((back.real[0] - 0.95).abs() < 1e-13);
            assert!((back.pairs[0] - dpoles.pairs[0]).norm() < 1e-13);
        }
    }

    #[test]
    fn refinement_finds_the_true_poles_from_a_perturbed_start() {
        // H(s) = 1/((s + 0.5)(s² + 0.4 s + 1.04)) sampled noise-free: the cost minimum is at
        // the true poles, reached from 10 % off.
        let truth = PoleSet { real: vec![-0.5], pairs: vec![C64::new(-0.2, 1.0)] };
        let points: Vec<C64> = (1..60).map(|k| C64::new(0.0, 0.05 * k as f64)).collect();
        let values: Vec<C64> = points.iter().map(|&s| 1.0 / ((s + 0.5) * (s * s + 0.4 * s + 1.04))).collect();
        let weights = vec![1.0; points.len()];
        let data = [ElementData { points: &points, values: &values, weights: &weights }];
        let par = Parametrisation { discrete: false, stable: true, n_real: 1 };
        let start = PoleSet { real: vec![-0.55], pairs: vec![C64::new(-0.25, 1.08)] };
        let out = refine(&par, &par.to_theta(&start), 3, &data, 100);
        let got = par.poles(&out.theta);
        assert!((got.real[0] - truth.real[0]).abs() < 1e-8, "{got:?}");
        assert!((got.pairs[0] - truth.pairs[0]).norm() < 1e-8, "{got:?}");
        assert!(out.cost < 1e-20 && out.cost < out.cost_start);
    }

    /// Two elements of data no model of the order fits: a partial-fraction sum over a real
    /// pole and two pairs plus a non-rational part (the square root of a product of the same
    /// factors) and noise (continuous: `s/ω₀` on the imaginary axis; discrete: `z` on the
    /// unit circle), with starting poles off the sum's, so the residual is far from zero and
    /// both Golub–Pereyra terms matter.
    fn jacobian_case(discrete: bool) -> (Vec<C64>, Vec<Vec<C64>>, Vec<f64>, PoleSet) {
        let points: Vec<C64> = if discrete {
            (1..80).map(|k| C64::from_polar(1.0, 0.039 * k as f64)).collect()
        } else {
            (1..80).map(|k| C64::new(0.0, 0.03 * k as f64)).collect()
        };
        let truth = if discrete {
            PoleSet { real: vec![0.7], pairs: vec![C64::from_polar(0.95, 0.4), C64::from_polar(0.9, 1.7)] }
        } else {
            PoleSet { real: vec![-0.4], pairs: vec![C64::new(-0.1, 0.8), C64::new(-0.3, 1.9)] }
        };
        let mut seed = 0x2545f491u64;
        let mut noise = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let all = truth.all();
        let values: Vec<Vec<C64>> = (0..2)
            .map(|e| {
                points
                    .iter()
                    .map(|&p| {
                        let h: C64 = all
                            .iter()
                            .enumerate()
                            .map(|(k, &q)| C64::new(1.0 + (e + k) as f64 * 0.3, 0.0) / (p - q))
                            .product::<C64>()
                            .sqrt()
                            + all.iter().map(|&q| 1.0 / (p - q)).sum::<C64>() * (e as f64 + 1.0);
                        h + C64::new(noise(), noise()) * 0.05
                    })
                    .collect()
            })
            .collect();
        let weights: Vec<f64> = (0..points.len()).map(|k| 0.5 + (k % 7) as f64 * 0.2).collect();
        let start = if discrete {
            PoleSet { real: vec![0.6], pairs: vec![C64::from_polar(0.93, 0.45), C64::from_polar(0.85, 1.6)] }
        } else {
            PoleSet { real: vec![-0.5], pairs: vec![C64::new(-0.15, 0.75), C64::new(-0.25, 2.0)] }
        };
        (points, values, weights, start)
    }

    #[test]
    fn analytic_jacobian_equals_the_differences() {
        // every parametrisation and relative degree 0 … 3: the Golub–Pereyra derivative
        // (both terms, and the null-space derivative for ρ ≥ 2) against central differences,
        // whose own error is O(h²) ≈ 1e-10 of the entries
        for discrete in [false, true] {
            let (points, values, weights, start) = jacobian_case(discrete);
            let data: Vec<ElementData> = values
                .iter()
                .map(|v| ElementData { points: &points, values: v, weights: &weights })
                .collect();
            for stable in [true, false] {
                let par = Parametrisation { discrete, stable, n_real: 1 };
                let t = par.to_theta(&start);
                for rho in 0..4 {
                    let r = residual(&par, &t, rho, &data).unwrap();
                    assert!(r.norm() > 0.1, "the residual is not small: {}", r.norm());
                    let ja = jacobian(&par, &t, rho, &data).unwrap();
                    let jd = jacobian_differences(&par, &t, rho, &data).unwrap();
                    let scale = jd.amax();
                    let err = (&ja - &jd).amax();
                    assert!(
                        err <= 1e-7 * scale,
                        "discrete {discrete} stable {stable} ρ {rho}: |J − J_fd| = {err:.2e} of {scale:.2e}"
                    );
                    // (mutation-checked: dropping the second Golub–Pereyra term, the ∂G·c or
                    // the ∂Gᵀ term each fails this by 1e-2 … 0.3 of the scale)
                }
            }
        }
    }
}
