//! Unit tests of [`frfkit::numerics::riccati`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::numerics::riccati::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::C64;
    use crate::rng::{SeededRng, Stream};

    /// The stabilising solution by the eigenvector method (a second, independent method): the
    /// eigenvectors `[V₁; V₂]` of H for its n stable eigenvalues, `X = Re(V₂ V₁⁻¹)`.
    fn care_by_eigenvectors(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> DMatrix<f64> {
        let n = a.nrows();
        let g = b * r.clone().try_inverse().unwrap() * b.transpose();
        let h = DMatrix::<C64>::from_fn(2 * n, 2 * n, |i, j| {
            C64::new(
                match (i < n, j < n) {
                    (true, true) => a[(i, j)],
                    (true, false) => -g[(i, j - n)],
                    (false, true) => -q[(i - n, j)],
                    (false, false) => -a[(j - n, i - n)],
                },
                0.0,
            )
        });
        let (values, vectors) = crate::numerics::linalg::eigen_complex(&h).unwrap();
        let stable: Vec<usize> = (0..2 * n).filter(|&k| values[k].re < 0.0).collect();
        assert_eq!(stable.len(), n);
        let v1 = DMatrix::<C64>::from_fn(n, n, |i, j| vectors[(i, stable[j])]);
        let v2 = DMatrix::<C64>::from_fn(n, n, |i, j| vectors[(n + i, stable[j])]);
        let x = v2 * v1.try_inverse().unwrap();
        DMatrix::from_fn(n, n, |i, j| x[(i, j)].re)
    }

    fn random(rng: &mut SeededRng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.normal())
    }

    #[test]
    fn scalar_care_has_the_closed_form() {
        // a x + x a − x² b²/r + q = 0 → x = (a r + √(a² r² + b² q r)) / b²
        for (a, b, q, r) in [(1.0, 1.0, 1.0, 1.0), (-3.0, 0.5, 2.0, 0.1), (10.0, 2.0, 1e-3, 5.0)] {
            let s = care(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                &DMatrix::from_element(1, 1, q),
                &DMatrix::from_element(1, 1, r),
            )
            .unwrap();
            let want = (a * r + (a * a * r * r + b * b * q * r).sqrt()) / (b * b);
            assert!((s.x[(0, 0)] - want).abs() <= 1e-12 * want.abs(), "{} vs {want}", s.x[(0, 0)]);
        }
    }

    #[test]
    fn random_stabilisable_systems_to_order_40_have_tiny_residuals_and_agree_with_eigenvectors() {
        let mut rng = SeededRng::new(20, Stream::Study(20));
        for &n in &[2usize, 3, 5, 8, 12, 20, 30, 40] {
            for trial in 0..3 {
                // inputs enough for a well-conditioned problem (one input driving 20 random
                // states is the near-singular case below)
                let m = 1 + n / 4 + trial;
                let a = random(&mut rng, n, n) * (1.0 / (n as f64).sqrt());
                let b = random(&mut rng, n, m);
                let c = random(&mut rng, n.div_ceil(2), n);
                let q = c.transpose() * &c + DMatrix::identity(n, n) * 1e-3;
                let r = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(m, |i, _| 0.5 + i as f64));
                let s = care(&a, &b, &q, &r).unwrap_or_else(|e| panic!("n = {n}, trial {trial}: {e}"));
                assert!(s.residual <= 1e-10, "n = {n}, trial {trial}: residual {:e}", s.residual);
                assert!(s.closed_loop_abscissa < 0.0);
                let x2 = care_by_eigenvectors(&a, &b, &q, &r);
                let agree = (&s.x - &x2).norm() / s.x.norm();
                assert!(agree <= 1e-8, "n = {n}, trial {trial}: methods differ by {agree:e}");
                assert!((&s.x - s.x.transpose()).norm() == 0.0, "symmetric");
            }
        }
    }

    #[test]
    fn a_near_singular_problem_is_refused_or_flagged_by_its_condition() {
        // one random input for 20 random states: the controllability Gramian is nearly
        // singular, X ~ 1e12 and the least-squares matrix has condition ~1e11; the sign solution
        // loses the digits and its closed loop check refuses it
        let mut rng = SeededRng::new(20, Stream::Study(21));
        let n = 20;
        let a = random(&mut rng, n, n) * (1.0 / (n as f64).sqrt());
        let b = random(&mut rng, n, 1);
        let c = random(&mut rng, n / 2, n);
        let q = c.transpose() * &c + DMatrix::identity(n, n) * 1e-3;
        match care(&a, &b, &q, &DMatrix::identity(1, 1)) {
            Err(e) => assert!(e.to_string().contains("CARE"), "{e}"),
            Ok(s) => assert!(
                s.condition > 1e8 || s.residual <= 1e-10,
                "cond {:e}, residual {:e}",
                s.condition,
                s.residual
            ),
        }
    }

    #[test]
    fn modes_that_cannot_be_stabilised_or_seen_on_the_axis_are_errors() {
        // an unstable mode B does not reach: no stabilising solution
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        let e = care(&a, &b, &q, &r).unwrap_err().to_string();
        assert!(e.contains("CARE"), "{e}");
        // an undamped oscillator that Q does not see and B does not reach: eigenvalues ±j on
        // the axis
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[0.0, 0.0, 1.0]));
        let e = care(&a, &b, &q, &r).unwrap_err().to_string();
        assert!(e.contains("imaginary axis") || e.contains("not stabilisable"), "{e}");
        // R not positive definite, mismatched sizes
        assert!(care(&a, &b, &q, &DMatrix::from_element(1, 1, -1.0)).is_err());
        assert!(care(&a, &b, &DMatrix::identity(2, 2), &r).is_err());
    }

    /// The Riccati difference equation iterated to its fixed point (value iteration): a second,
    /// independent route to the stabilising DARE solution.
    fn dare_by_iteration(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> DMatrix<f64> {
        let mut x = q.clone();
        for _ in 0..200_000 {
            let s = r + b.transpose() * &x * b;
            let next = a.transpose() * &x * a
                - a.transpose() * &x * b * s.lu().solve(&(b.transpose() * &x * a)).unwrap()
                + q;
            let change = (&next - &x).norm() / next.norm();
            x = (&next + next.transpose()) * 0.5;
            if change < 1e-15 {
                break;
            }
        }
        x
    }

    #[test]
    fn scalar_dare_has_the_closed_form() {
        // x = a²x − a²b²x²/(r + b²x) + q  ⇔  b²x² + (r − a²r − qb²)x − qr = 0
        for (a, b, q, r) in [(1.2, 1.0, 1.0, 1.0), (0.5, 0.3, 2.0, 0.1), (-3.0, 2.0, 1e-3, 5.0)] {
            let s = dare(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                &DMatrix::from_element(1, 1, q),
                &DMatrix::from_element(1, 1, r),
            )
            .unwrap();
            let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
            let want = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
            assert!((s.x[(0, 0)] - want).abs() <= 1e-12 * want.abs(), "{} vs {want}", s.x[(0, 0)]);
            assert!(s.closed_loop_abscissa < 1.0);
        }
    }

    #[test]
    fn random_dares_to_order_40_have_tiny_residuals_and_agree_with_value_iteration() {
        let mut rng = SeededRng::new(20, Stream::Study(23));
        for &n in &[2usize, 3, 5, 8, 12, 20, 30, 40] {
            for trial in 0..2 {
                let m = 1 + n / 4 + trial;
                // spectral radius about 1.1: some unstable modes
                let a = random(&mut rng, n, n) * (1.1 / (n as f64).sqrt() / 2.0);
                let b = random(&mut rng, n, m);
                let c = random(&mut rng, n.div_ceil(2), n);
                let q = c.transpose() * &c + DMatrix::identity(n, n) * 1e-3;
                let r = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(m, |i, _| 0.5 + i as f64));
                let s = dare(&a, &b, &q, &r).unwrap_or_else(|e| panic!("n = {n}: {e}"));
                assert!(s.residual <= 1e-10, "n = {n}, trial {trial}: residual {:e}", s.residual);
                let x2 = dare_by_iteration(&a, &b, &q, &r);
                let agree = (&s.x - &x2).norm() / s.x.norm();
                assert!(agree <= 1e-8, "n = {n}, trial {trial}: methods differ by {agree:e}");
            }
        }
    }

    #[test]
    fn an_unreachable_unstable_discrete_mode_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[1.5, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let e = dare(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap_err().to_string();
        assert!(e.contains("DARE"), "{e}");
        // a rotation on the unit circle nobody sees or drives
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[0.0, 0.0, 1.0]));
        assert!(dare(&a, &b, &q, &DMatrix::identity(1, 1)).is_err());
    }

    #[test]
    fn ric_of_an_indefinite_hamiltonian_solves_its_equation() {
        // AᵀX + XA + X(γ⁻²B₁B₁ᵀ − B₂B₂ᵀ)X + CᵀC = 0: the H∞ state-feedback Riccati equation
        let mut rng = SeededRng::new(20, Stream::Study(24));
        let n = 6;
        let a = random(&mut rng, n, n) * 0.4;
        let b1 = random(&mut rng, n, 2);
        let b2 = random(&mut rng, n, 2);
        let c = random(&mut rng, 3, n);
        let gamma: f64 = 10.0;
        let g = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
        let q = c.transpose() * &c;
        let s = ric(&hamiltonian(&a, &g, &q), "H∞ X").unwrap();
        let res = a.transpose() * &s.x + &s.x * &a - &s.x * &g * &s.x + &q;
        assert!(res.norm() <= 1e-10 * s.x.norm(), "{:e}", res.norm());
        assert!(s.closed_loop_abscissa < 0.0);
    }
}
