//! Unit tests of [`frfkit::lti::freqresp`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::StateSpace;
pub use frfkit::lti::freqresp::*;
pub(crate) use nalgebra::DMatrix;
pub(crate) use rayon::prelude::*;

mod tests {
    use super::*;
    use crate::lti::{Domain, default_names};
    use crate::rng::{SeededRng, Stream};

    fn random(n: usize, m: usize, p: usize, r: &mut SeededRng) -> StateSpace {
        // a stable random model: A = −(I·2) + random/√n
        let a =
            DMatrix::from_fn(n, n, |i, j| r.normal() / (n as f64).sqrt() - if i == j { 2.0 } else { 0.0 });
        StateSpace::new(
            a,
            DMatrix::from_fn(n, m, |_, _| r.normal()),
            DMatrix::from_fn(p, n, |_, _| r.normal()),
            DMatrix::from_fn(p, m, |_, _| r.normal()),
            Domain::Continuous,
            default_names("u", m),
            default_names("y", p),
        )
        .unwrap()
    }

    #[test]
    fn hessenberg_evaluation_equals_a_dense_solve() {
        let mut r = SeededRng::new(37, Stream::Study(4));
        for (n, m, p) in [(1, 1, 1), (2, 1, 1), (5, 2, 3), (17, 3, 2), (60, 2, 2), (120, 1, 1)] {
            let ss = random(n, m, p, &mut r);
            let ev = FrequencyEvaluator::new(&ss);
            let pts: Vec<C64> =
                [0.0, 0.01, 0.3, 1.0, 7.0, 100.0, 1e4].iter().map(|&w| C64::new(0.0, w)).collect();
            let all = ev.at_all(&pts).unwrap();
            for (k, &pt) in pts.iter().enumerate() {
                let want = ss.eval_at(pt).unwrap(); // a dense LU of pI − A
                let err = (&all[k] - &want).norm() / want.norm().max(1e-300);
                assert!(err < 1e-12, "n = {n} at {pt}: {err:e}");
            }
        }
    }

    #[test]
    fn a_point_on_a_pole_is_an_error() {
        // diag(−1, −2, 3 ± 4j) in a rotated basis: poles exactly at −1 and −2 within rounding
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -6.0, -11.0, -6.0]);
        let ss = StateSpace::new(
            a,
            DMatrix::from_column_slice(3, 1, &[0.0, 0.0, 1.0]),
            DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        let ev = FrequencyEvaluator::new(&ss);
        // 1/((s+1)(s+2)(s+3)) at s = 1: 1/24
        assert!((ev.at(C64::new(1.0, 0.0)).unwrap()[(0, 0)] - 1.0 / 24.0).norm() < 1e-15);
        let zero_state = StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::from_column_slice(2, 1, &[1.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        let e = FrequencyEvaluator::new(&zero_state).at(C64::new(0.0, 0.0)).unwrap_err();
        assert!(e.to_string().contains("pole at the evaluation point"), "{e}");
    }
}
