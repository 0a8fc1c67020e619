//! Unit tests of [`frfkit::variator::kappa`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::variator::kappa::*;
pub(crate) use nalgebra::{DMatrix, DVector};
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    use crate::variator::test_curve::{dln_kappa, ln_kappa};

    #[test]
    fn noisy_steps_do_not_explode_the_derivative() {
        // 200 equilibrium steps over r_s ∈ [0.45, 2], noise of 0.03 % on κ (averaged steady segments): the smoothed slope is
        // within 5 % of the truth away from the ends (one half-width and more), where differences are off by far more
        let rs: Vec<f64> = (0..200).map(|k| 0.45 + 1.55 * k as f64 / 199.0).collect();
        let mut c = None;
        for seed in 0..10 {
            let mut r = SeededRng::new(seed, Stream::Study(80));
            let kappa: Vec<f64> = rs.iter().map(|&x| (ln_kappa(x) + 3e-4 * r.normal()).exp()).collect();
            let fit = KappaCurve::fit(&rs, &kappa, 0.2).unwrap();
            let mut worst_diff: f64 = 0.0;
            for (k, &x) in fit.rs.iter().enumerate() {
                if !(0.65..=1.8).contains(&x) {
                    continue;
                }
                let want = dln_kappa(x);
                assert!(
                    (fit.dln_kappa[k] - want).abs() < 0.05 * want,
                    "seed {seed}, r_s = {x}: {} vs {want}",
                    fit.dln_kappa[k]
                );
                if k + 1 < fit.rs.len() {
                    let diff = (kappa[k + 1].ln() - kappa[k].ln()) / (rs[k + 1] - rs[k]);
                    worst_diff = worst_diff.max((diff - want).abs() / want);
                }
            }
            assert!(worst_diff > 0.5, "plain differences would have been fine too ({worst_diff})");
            c = Some(fit);
        }
        let c = c.unwrap();
        // interpolation between points and refusal outside
        let (v, d) = c.at(1.0).unwrap();
        assert!(v.abs() < 0.01 && (d - dln_kappa(1.0)).abs() < 0.05 * dln_kappa(1.0));
        assert!(c.at(2.5).unwrap_err().to_string().contains("outside"));
        assert!(
            KappaCurve::fit(&rs, &vec![-1.0; rs.len()], 0.1).unwrap_err().to_string().contains("positive")
        );
    }
}
