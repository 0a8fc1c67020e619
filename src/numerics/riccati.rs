//! The continuous algebraic Riccati equation (CARE)
//!
//! ```text
//! AᵀX + XA − XGX + Q = 0,   G = B R⁻¹ Bᵀ,
//! ```
//!
//! solved for the stabilising X (A − GX Hurwitz) by the matrix sign function of the
//! Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]`: Newton's iteration `Z ← (Z/c + c·Z⁻¹)/2` with the
//! determinant scaling `c = |det Z|^{1/2n}` (Byers, "Solving the algebraic Riccati equation
//! with the matrix sign function", Linear Algebra Appl. 85, 1987; Roberts 1980). With
//! `W = sign(H)`, the stable invariant subspace `[I; X]` satisfies `(W + I)[I; X] = 0`, so X
//! is the least-squares solution of `[W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁]` (Byers 1987, §3),
//! symmetrised. The method is backward stable in practice for well-conditioned Hamiltonians;
//! the residual and the conditioning of that least-squares problem are reported so a caller
//! sees a near-singular case instead of trusting it.
//!
//! Near-singular cases: eigenvalues of H on or near the imaginary axis (a mode that is not
//! stabilisable through B or not detectable through Q lies on the axis) make the sign iteration
//! stall; after [`MAX_ITERATIONS`] steps, or when Z becomes singular, the solve fails with an
//! error that says so. A solution whose closed loop `A − GX` is not stable is refused.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Most Newton steps of the sign iteration (quadratic convergence needs about 10–20).
pub const MAX_ITERATIONS: usize = 100;

/// The stabilising solution of a CARE and how much to trust it.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// The symmetric solution X.
    pub x: DMatrix<f64>,
    /// `‖AᵀX + XA − XGX + Q‖_F / ‖X‖_F` (or the absolute residual for X = 0).
    pub residual: f64,
    /// Condition number (2-norm) of the least-squares matrix `[W₁₂; W₂₂ + I]` that gives X
    /// from the sign: large values (beyond ~1e8) mean X is ill-determined.
    pub condition: f64,
    /// Newton steps of the sign iteration.
    pub iterations: usize,
    /// Largest real part of the closed-loop eigenvalues `eig(A − GX)` (< 0).
    pub closed_loop_abscissa: f64,
}

/// Solve `AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0` (n states, m inputs; Q n×n symmetric, R m×m
/// symmetric positive definite) for the stabilising X.
///
/// # Errors
/// Mismatched sizes, a non-finite entry, R not positive definite, a Hamiltonian with
/// eigenvalues on the imaginary axis (the sign iteration does not converge: a mode not
/// stabilisable or not detectable on the axis), or a result whose closed loop is not stable.
pub fn care(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<CareSolution> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) || n == 0 {
        return Err(Error::usage(format!(
            "CARE: A must be n×n, B n×m, Q n×n, R m×m (A {}×{}, B {}×{}, Q {}×{}, R {}×{})",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols(),
            q.nrows(),
            q.ncols(),
            r.nrows(),
            r.ncols()
        )));
    }
    if [a, b, q, r].iter().any(|x| x.iter().any(|v| !v.is_finite())) {
        return Err(Error::numerical("CARE: a matrix has a non-finite entry"));
    }
    let r_sym = (r + r.transpose()) * 0.5;
    let chol =
        r_sym.clone().cholesky().ok_or_else(|| Error::numerical("CARE: R is not positive definite"))?;
    let g = b * chol.solve(&b.transpose());
    let g = (&g + g.transpose()) * 0.5;
    let q = (q + q.transpose()) * 0.5;
    // the Hamiltonian
    let mut z = DMatrix::<f64>::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-&g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-&q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let axis = || {
        Error::numerical(
            "CARE: the Hamiltonian has eigenvalues on or near the imaginary axis — a mode of A that B cannot stabilise or Q does not see lies on the axis (check stabilisability and detectability, or add a small weight)",
        )
    };
    let mut iterations = 0;
    loop {
        if iterations == MAX_ITERATIONS {
            return Err(axis());
        }
        iterations += 1;
        let lu = z.clone().lu();
        let det = lu.determinant();
        let inv = lu.try_inverse().filter(|i| i.iter().all(|v| v.is_finite())).ok_or_else(axis)?;
        let c = if det.is_finite() && det != 0.0 { det.abs().powf(1.0 / (2 * n) as f64) } else { 1.0 };
        let next = (&z / c + inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change <= 1e-14 * (2 * n) as f64 {
            break;
        }
        // scaling only while far from convergence (it slows the final quadratic phase)
        if change < 1e-2 && iterations > 1 {
            let lu = z.clone().lu();
            let inv = lu.try_inverse().ok_or_else(axis)?;
            let next = (&z + inv) * 0.5;
            let change = (&next - &z).norm() / next.norm();
            z = next;
            iterations += 1;
            if change <= 1e-14 * (2 * n) as f64 {
                break;
            }
        }
    }
    // (W + I)[I; X] = 0
    let w = z;

    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w.view((0, 0), (n, n)) + DMatrix::identity(n, n))));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w.view((n, 0), (n, n))));
    let svd = lhs.svd(true, true);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    let condition = if smin > 0.0 { smax / smin } else { f64::INFINITY };
    if condition.is_nan() || condition >= 1e14 {
        return Err(axis());
    }
    let x = svd.solve(&rhs, 0.0).map_err(|e| Error::numerical(format!("CARE: {e}")))?;
    let x = (&x + x.transpose()) * 0.5;
    let closed = a - &g * &x;

    let abscissa = crate::numerics::linalg::eigenvalues(&closed, "the CARE closed loop A − GX")?
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(Error::numerical(format!(
            "CARE: the solution does not stabilise A − GX (largest real part {abscissa:e}): (A, B) is not stabilisable"
        )));
    }
    let res = a.transpose() * &x + &x * a - &x * &g * &x + &q;
    let residual = res.norm() / if x.norm() > 0.0 { x.norm() } else { 1.0 };
    Ok(CareSolution { x, residual, condition, iterations, closed_loop_abscissa: abscissa })
}

#[cfg(test)]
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
}
