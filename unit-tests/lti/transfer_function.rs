//! Unit tests of [`frfkit::lti::transfer_function`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::lti::transfer_function::*;
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::lti::default_names;

    #[test]
    fn realisation_matches_rational_everywhere() {
        // a proper element with feed-through, a strictly proper one, a constant and a PI
        let el = [
            Rational::new(vec![2.0, 3.0, 1.0], vec![1.0, 5.0, 100.0]).unwrap(),
            Rational::new(vec![1.0], vec![0.5, 3.0]).unwrap(),
            Rational::new(vec![4.0], vec![2.0]).unwrap(),
            Rational::new(vec![0.01, 0.2], vec![1.0, 0.0]).unwrap(),
        ];
        let tf = TransferFunction {
            elements: vec![vec![el[0].clone(), el[1].clone()], vec![el[2].clone(), el[3].clone()]],
            domain: Domain::Continuous,
            inputs: default_names("u", 2),
            outputs: default_names("y", 2),
        };
        let ss = tf.to_state_space().unwrap();
        assert_eq!(ss.n_states(), (2 + 1) + 1);
        for f in [0.05, 0.7, 3.0, 40.0] {
            let p = C64::new(0.0, std::f64::consts::TAU * f);
            let a = tf.eval_at(p);
            let b = ss.eval_at(p).unwrap();
            for (x, y) in a.iter().zip(b.iter()) {
                assert!((x - y).norm() < 1e-12 * x.norm().max(1.0), "f={f}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn rejects_improper_and_zero_denominator() {
        assert!(
            Rational::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0]).unwrap_err().to_string().contains("improper")
        );
        assert!(Rational::new(vec![1.0], vec![0.0, 0.0]).is_err());
        assert!(Rational::new(vec![f64::NAN], vec![1.0]).is_err());
        // leading zeros are trimmed, so [0, 1] / [1, 2] is fine
        assert!(Rational::new(vec![0.0, 1.0], vec![1.0, 2.0]).is_ok());
    }
}
