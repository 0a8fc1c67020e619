//! Unit tests of [`frfkit::lti::reduce`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::lti::reduce::*;
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub(crate) use frfkit::numerics::lyapunov::lyap_factor;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::lti::default_names;
    use crate::lti::norms::hinf_norm;
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn the_truncation_error_lies_between_the_next_hankel_value_and_twice_the_tail() {
        let mut rng = SeededRng::new(20, Stream::Study(33));
        for (trial, domain) in
            [Domain::Continuous, Domain::Continuous, Domain::Discrete { dt: 0.01 }].into_iter().enumerate()
        {
            let n = 10;
            let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
            let a = m(n, n, &mut rng);
            let ev = crate::numerics::linalg::eigenvalues(&a, "t").unwrap();
            let a = match domain {
                Domain::Continuous => {
                    let s = ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
                    a - DMatrix::identity(n, n) * (s + 0.2)
                }
                Domain::Discrete { .. } => a * (0.9 / ev.iter().map(|e| e.norm()).fold(0.0, f64::max)),
            };
            let sys = StateSpace::new(
                a,
                m(n, 2, &mut rng),
                m(2, n, &mut rng),
                m(2, 2, &mut rng),
                domain,
                default_names("u", 2),
                default_names("y", 2),
            )
            .unwrap();
            for r in [1, 2, 4, 6, 9] {
                let red = balanced_truncation(&sys, r).unwrap();
                assert!(red.model.is_stable(), "trial {trial}, r = {r}");
                let err = hinf_norm(&sys.minus(&red.model).unwrap()).unwrap().value;
                let lower = red.hankel[r];
                assert!(
                    err >= lower * (1.0 - 1e-8) && err <= red.bound * (1.0 + 1e-8),
                    "trial {trial}, r = {r}: {err} not in [{lower}, {}]",
                    red.bound
                );
            }
            // the full order reproduces the model
            let full = balanced_truncation(&sys, n).unwrap();
            assert!(
                hinf_norm(&sys.minus(&full.model).unwrap()).unwrap().value
                    <= 1e-9 * hinf_norm(&sys).unwrap().value
            );
        }
    }

    #[test]
    fn unstable_models_and_impossible_orders_are_refused() {
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
            DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        assert!(balanced_truncation(&sys, 1).unwrap_err().to_string().contains("stable"));
        assert!(balanced_truncation(&sys, 3).is_err());
        // an uncontrollable state: order 2 keeps a zero Hankel value
        let mut s2 = sys.clone();
        s2.a[(0, 0)] = -2.0;
        s2.b[(0, 0)] = 0.0;
        assert!(balanced_truncation(&s2, 2).unwrap_err().to_string().contains("Hankel"));
        assert!(balanced_truncation(&s2, 1).is_ok());
    }

    /// A diagonal system `Σ bᵢcᵢ/(s + aᵢ)` (continuous) or `/(z − aᵢ)` (discrete), one channel
    /// per state, in the coordinates of a random similarity transform of condition ~`cond`:
    /// its Hankel values are `|bᵢcᵢ|/(2aᵢ)` resp. `|bᵢcᵢ|/(1 − aᵢ²)` whatever the coordinates.
    fn diagonal_in_disguise(a: &[f64], hsv: &[f64], domain: Domain, cond: f64, seed: u64) -> StateSpace {
        let n = a.len();
        let mut rng = SeededRng::new(seed, Stream::Study(36));
        let gain = |i: usize| match domain {
            Domain::Continuous => (2.0 * a[i] * hsv[i]).sqrt(),
            Domain::Discrete { .. } => ((1.0 - a[i] * a[i]) * hsv[i]).sqrt(),
        };
        let pole = |i: usize| if matches!(domain, Domain::Continuous) { -a[i] } else { a[i] };
        let q = crate::numerics::linalg::svd_real(&DMatrix::from_fn(n, n, |_, _| rng.normal())).unwrap();
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            n,
            (0..n).map(|i| cond.powf(i as f64 / (n - 1).max(1) as f64)),
        ));
        let t = &q.u * d * &q.vt;
        let ti = t.clone().try_inverse().unwrap();
        let a_d = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(n, (0..n).map(pole)));
        let b = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(n, (0..n).map(gain)));
        StateSpace::new(
            &t * a_d * &ti,
            &t * &b,
            &b * &ti,
            DMatrix::zeros(n, n),
            domain,
            default_names("u", n),
            default_names("y", n),
        )
        .unwrap()
    }

    #[test]
    fn hankel_values_of_ill_conditioned_models_are_exact_to_1e_8() {
        // issue 36: the Gramians' square roots from eigen-decompositions left the smallest
        // Hankel value 1 % off; time constants from 1 to 1/(6·10⁴) s (a fast H∞ pole), Hankel
        // values over six decades, coordinates of condition 10³
        let hsv = [1.0, 0.1, 1e-3, 1e-5, 1e-6];
        for (a, domain) in [
            (vec![1.0, 3.0, 10.0, 300.0, 6e4], Domain::Continuous),
            (vec![0.5, 0.9, 0.99, -0.7, 0.999], Domain::Discrete { dt: 1e-3 }),
        ] {
            let sys = diagonal_in_disguise(&a, &hsv, domain, 1e3, 5);
            let red = balanced_truncation(&sys, 3).unwrap();
            let mut want = hsv.to_vec();
            want.sort_by(|x, y| y.total_cmp(x));
            for (g, w) in red.hankel.iter().zip(&want) {
                assert!((g - w).abs() < 1e-8 * w, "{domain:?}: {g} vs {w} ({:?})", red.hankel);
            }
            let err = hinf_norm(&sys.minus(&red.model).unwrap()).unwrap().value;
            assert!(
                err >= want[3] * (1.0 - 1e-6) && err <= red.bound * (1.0 + 1e-6),
                "{err} vs [{}, {}]",
                want[3],
                red.bound
            );
        }
    }

    #[test]
    fn a_near_optimal_hinf_like_controller_keeps_its_bound() {
        // a controller with one fast pole at −6·10⁴ rad/s beside lightly damped slow ones, non-normal:
        // every truncation within [σ_{r+1}, 2Σσ]
        let mut rng = SeededRng::new(11, Stream::Study(37));
        let n = 8;
        let mut a = DMatrix::from_fn(n, n, |i, j| if j > i { rng.normal() * 5.0 } else { 0.0 });
        let diag = [-6e4, -12.0, -0.5, -3.0, -40.0, -1.0, -200.0, -8.0];
        for i in 0..n {
            a[(i, i)] = diag[i];
        }
        a[(2, 3)] = 30.0;
        a[(3, 2)] = -30.0;
        a[(3, 3)] = -0.5;
        let sys = StateSpace::new(
            a,
            DMatrix::from_fn(n, 2, |_, _| rng.normal()),
            DMatrix::from_fn(2, n, |_, _| rng.normal() * 100.0),
            DMatrix::zeros(2, 2),
            Domain::Continuous,
            default_names("e", 2),
            default_names("u", 2),
        )
        .unwrap();
        for r in 1..n {
            let red = balanced_truncation(&sys, r).unwrap();
            let err = hinf_norm(&sys.minus(&red.model).unwrap()).unwrap().value;
            assert!(
                err >= red.hankel[r] * (1.0 - 1e-6) && err <= red.bound * (1.0 + 1e-6),
                "r = {r}: {err} not in [{}, {}]",
                red.hankel[r],
                red.bound
            );
        }
    }
}
