//! Unit tests of [`frfkit::numerics::lyapunov`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::numerics::lyapunov::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    /// The Kronecker form `(I⊗A + A⊗I) vec X = −vec Q` (or `(A⊗A − I) vec X = −vec Q`), solved
    /// densely: an independent method for small n.
    fn by_kronecker(a: &DMatrix<f64>, q: &DMatrix<f64>, discrete: bool) -> DMatrix<f64> {
        let n = a.nrows();
        let eye = DMatrix::<f64>::identity(n, n);
        let k = if discrete {
            a.kronecker(a) - DMatrix::<f64>::identity(n * n, n * n)
        } else {
            eye.kronecker(a) + a.kronecker(&eye)
        };
        let v = k.lu().solve(&(-DMatrix::from_column_slice(n * n, 1, q.as_slice()))).unwrap();
        DMatrix::from_column_slice(n, n, v.as_slice())
    }

    fn stable(rng: &mut SeededRng, n: usize, discrete: bool) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |_, _| rng.normal());
        let ev = crate::numerics::linalg::eigenvalues(&a, "test").unwrap();
        if discrete {
            let rho = ev.iter().map(|e| e.norm()).fold(0.0, f64::max);
            a * (0.95 / rho)
        } else {
            let shift = ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
            a - DMatrix::identity(n, n) * (shift + 0.1)
        }
    }

    #[test]
    fn scalar_equations_have_closed_forms() {
        let x = lyap(&DMatrix::from_element(1, 1, -2.0), &DMatrix::from_element(1, 1, 3.0)).unwrap();
        assert!((x[(0, 0)] - 0.75).abs() <= 1e-15);
        let x = dlyap(&DMatrix::from_element(1, 1, 0.5), &DMatrix::from_element(1, 1, 3.0)).unwrap();
        assert!((x[(0, 0)] - 4.0).abs() <= 1e-14);
    }

    #[test]
    fn random_stable_systems_agree_with_the_kronecker_solution() {
        let mut rng = SeededRng::new(20, Stream::Study(22));
        for &n in &[2usize, 4, 7, 12, 20] {
            for discrete in [false, true] {
                let a = stable(&mut rng, n, discrete);
                let b = DMatrix::from_fn(n, 2, |_, _| rng.normal());
                let q = &b * b.transpose();
                let x = if discrete { dlyap(&a, &q) } else { lyap(&a, &q) }.unwrap();
                let want = by_kronecker(&a, &q, discrete);
                let err = (&x - &want).norm() / want.norm();
                assert!(err <= 1e-10, "n = {n}, discrete {discrete}: {err:e}");
                let res = if discrete {
                    &a * &x * a.transpose() - &x + &q
                } else {
                    &a * &x + &x * a.transpose() + &q
                };
                assert!(res.norm() <= 1e-10 * x.norm() * a.norm().max(1.0), "residual {:e}", res.norm());
            }
        }
    }

    #[test]
    fn unstable_matrices_are_refused() {
        let q = DMatrix::identity(2, 2);
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert!(lyap(&a, &q).unwrap_err().to_string().contains("not stable"));
        let a = DMatrix::from_row_slice(2, 2, &[1.5, 0.0, 0.0, 0.2]);
        assert!(dlyap(&a, &q).unwrap_err().to_string().contains("not stable"));
        // a pole on the axis: singular A
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
        assert!(lyap(&a, &q).is_err());
    }
}

mod factor_tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn the_factor_solves_the_equation_and_matches_the_direct_solution() {
        let mut rng = SeededRng::new(3, Stream::Study(36));
        for (n, m) in [(1, 1), (4, 2), (9, 3), (20, 1)] {
            let a0 = DMatrix::from_fn(n, n, |_, _| rng.normal());
            let shift = crate::numerics::linalg::eigenvalues(&a0, "t")
                .unwrap()
                .iter()
                .map(|e| e.re)
                .fold(f64::NEG_INFINITY, f64::max);
            let a = a0 - DMatrix::identity(n, n) * (shift + 0.3);
            let b = DMatrix::from_fn(n, m, |_, _| rng.normal());
            let l = lyap_factor(&a, &b).unwrap();
            let p = &l * l.transpose();
            let res = &a * &p + &p * a.transpose() + &b * b.transpose();
            assert!(res.norm() < 1e-12 * p.norm() * a.norm(), "n = {n}: residual {}", res.norm());
            let direct = lyap(&a, &(&b * b.transpose())).unwrap();
            assert!((&p - &direct).norm() < 1e-10 * direct.norm(), "n = {n}");
        }
        // unstable: refused
        let a = DMatrix::from_row_slice(2, 2, &[0.1, 1.0, 0.0, -1.0]);
        assert!(lyap_factor(&a, &DMatrix::identity(2, 1)).is_err());
    }
}
