//! Unit tests of [`frfkit::uncertainty::weight`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::Rational;
pub(crate) use frfkit::numerics::optim::nelder_mead;
pub use frfkit::uncertainty::weight::*;
pub(crate) use serde::{Deserialize, Serialize};
pub(crate) use std::f64::consts::TAU;

mod tests {
    use super::*;
    use crate::frf::log_grid;

    #[test]
    fn a_weight_in_the_model_class_is_recovered_and_certified() {
        // r(ω) = 0.9·|0.1 (s/2π + 1)/(s/(2π·20) + 1)| on 40 lines; order 1 should fit it to
        // within a fraction of a dB and bound the true radius on a 10× denser grid
        let truth = Weight { gain: 0.09, zeros_hz: vec![1.0], poles_hz: vec![20.0] };
        let freq = log_grid(0.05, 200.0, 40).unwrap();
        let r: Vec<f64> = freq.iter().map(|&f| truth.at(f).norm()).collect();
        let fit = overbound(&freq, &r, 1).unwrap();
        assert!(fit.mean_excess_db < 0.05, "{fit:?}");
        let dense = log_grid(0.05, 200.0, 400).unwrap();
        for &f in &dense {
            assert!(fit.weight.at(f).norm() >= truth.at(f).norm() * (1.0 - 1e-9), "{f} Hz");
        }
        let w = &fit.weight;
        assert!(w.zeros_hz.iter().chain(&w.poles_hz).all(|c| *c > 0.0), "stable and minimum phase");
        // the rational form is the same function
        let tf = w.rational().unwrap();
        for &f in &[0.1, 3.0, 70.0] {
            let v = tf.eval_at(C64::new(0.0, TAU * f));
            assert!((v - w.at(f)).norm() < 1e-12 * v.norm());
        }
    }

    #[test]
    fn a_resonant_radius_is_bounded_everywhere_and_order_helps() {
        // a radius with a peak (not in the class): every order bounds it at the lines and on the
        // dense grid; more order is tighter
        let freq = log_grid(0.1, 100.0, 60).unwrap();
        let r: Vec<f64> = freq
            .iter()
            .map(|&f| {
                let s = C64::new(0.0, f / 5.0);
                (0.05 / (s * s + 0.3 * s + 1.0)).norm() + 0.01
            })
            .collect();
        let mut prev = f64::INFINITY;
        for order in 0..=3 {
            let fit = overbound(&freq, &r, order).unwrap();
            for (&f, &v) in freq.iter().zip(&r) {
                assert!(fit.weight.at(f).norm() >= v * (1.0 - 1e-12), "order {order} at {f} Hz");
            }
            for (f, v) in dense_radius(&freq, &r) {
                assert!(fit.weight.at(f).norm() >= v * (1.0 - 1e-12), "order {order} dense {f} Hz");
            }
            assert!(fit.mean_excess_db <= prev + 1e-9, "order {order}: {} vs {prev}", fit.mean_excess_db);
            prev = fit.mean_excess_db;
        }
        assert!(overbound(&freq, &r[..3], 1).is_err());
    }
}
