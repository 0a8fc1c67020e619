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

/// Sizes and finiteness of `(A, B, Q, R)`; returns n.
fn check_sizes(
    name: &str,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<usize> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) || n == 0 {
        return Err(Error::usage(format!(
            "{name}: A must be n×n, B n×m, Q n×n, R m×m (A {}×{}, B {}×{}, Q {}×{}, R {}×{})",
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
        return Err(Error::numerical(format!("{name}: a matrix has a non-finite entry")));
    }
    Ok(n)
}

/// Solve `AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0` (n states, m inputs; Q n×n symmetric, R m×m
/// symmetric positive definite) for the stabilising X.
///
/// # Errors
/// Mismatched sizes, a non-finite entry, R not positive definite, a Hamiltonian with
/// eigenvalues on the imaginary axis (the sign iteration does not converge: a mode not
/// stabilisable or not detectable on the axis), or a result whose closed loop is not stable.
pub fn care(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<CareSolution> {
    check_sizes("CARE", a, b, q, r)?;
    let r_sym = (r + r.transpose()) * 0.5;
    let chol =
        r_sym.clone().cholesky().ok_or_else(|| Error::numerical("CARE: R is not positive definite"))?;
    let g = b * chol.solve(&b.transpose());
    let g = (&g + g.transpose()) * 0.5;
    let q = (q + q.transpose()) * 0.5;
    let h = hamiltonian(a, &g, &q);
    let s = ric(&h, "CARE")?;
    let res = a.transpose() * &s.x + &s.x * a - &s.x * &g * &s.x + &q;
    let residual = res.norm() / if s.x.norm() > 0.0 { s.x.norm() } else { 1.0 };
    Ok(CareSolution {
        x: s.x,
        residual,
        condition: s.condition,
        iterations: s.iterations,
        closed_loop_abscissa: s.closed_loop_abscissa,
    })
}

/// The Hamiltonian `[[A, −G], [−Q, −Aᵀ]]` of `AᵀX + XA − XGX + Q = 0`.
pub fn hamiltonian(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// `X = Ric(H)` for a Hamiltonian `H = [[H₁₁, H₁₂], [H₂₁, H₂₂]]` (2n × 2n): the symmetric X
/// with `H [I; X] = [I; X] (H₁₁ + H₁₂X)` and `H₁₁ + H₁₂X` Hurwitz (Zhou, Doyle & Glover,
/// *Robust and Optimal Control*, 1996, §13.1), by the matrix sign function of H as in
/// [`care`]. Unlike [`care`], `H₁₂` may be indefinite (the H∞ Riccati equations).
#[derive(Debug, Clone, PartialEq)]
pub struct RicSolution {
    /// The symmetric solution.
    pub x: DMatrix<f64>,
    /// Condition number of the least-squares problem that gives X (see [`CareSolution`]).
    pub condition: f64,
    /// Newton steps of the sign iteration.
    pub iterations: usize,
    /// Largest real part of `eig(H₁₁ + H₁₂X)` (< 0).
    pub closed_loop_abscissa: f64,
}

/// Solve `X = Ric(H)`; `what` names the equation in errors.
///
/// # Errors
/// H not 2n × 2n or not finite, eigenvalues of H on or near the imaginary axis (the sign
/// iteration does not converge in [`MAX_ITERATIONS`] steps or meets a singular iterate), an
/// ill-determined X (condition ≥ 1e14), or an X whose `H₁₁ + H₁₂X` is not Hurwitz.
pub fn ric(h: &DMatrix<f64>, what: &str) -> Result<RicSolution> {
    let n2 = h.nrows();
    if n2 == 0 || !n2.is_multiple_of(2) || h.ncols() != n2 {
        return Err(Error::usage(format!(
            "{what}: the Hamiltonian must be 2n×2n (is {}×{})",
            h.nrows(),
            h.ncols()
        )));
    }
    if h.iter().any(|v| !v.is_finite()) {
        return Err(Error::numerical(format!("{what}: the Hamiltonian has a non-finite entry")));
    }
    let n = n2 / 2;
    let axis = || {
        Error::numerical(format!(
            "{what}: the Hamiltonian has eigenvalues on or near the imaginary axis — a mode of A that B cannot stabilise or Q does not see lies on the axis (check stabilisability and detectability, or add a small weight)"
        ))
    };
    let tol = 1e-14 * n2 as f64;
    let mut z = h.clone();
    let mut iterations = 0;
    loop {
        if iterations >= MAX_ITERATIONS {
            return Err(axis());
        }
        iterations += 1;
        let (inv, log_det) = crate::numerics::linalg::inverse_and_log_det(&z).ok_or_else(axis)?;
        // determinant scaling |det Z|^{1/2n} (Byers 1987), from the LU's log-determinant (no
        // overflow), only while far from convergence (it slows the final quadratic phase)
        let c = (log_det / n2 as f64).exp();
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let next = (&z / c + inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change <= tol {
            break;
        }
        if change < 1e-2 && iterations > 1 {
            let (inv, _) = crate::numerics::linalg::inverse_and_log_det(&z).ok_or_else(axis)?;
            let next = (&z + inv) * 0.5;
            let change = (&next - &z).norm() / next.norm();
            z = next;
            iterations += 1;
            if change <= tol {
                break;
            }
        }
    }
    // (W + I)[I; X] = 0 (Byers 1987, §3)
    let w = z;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(n2, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(n2, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w.view((n, 0), (n, n))));
    let svd = lhs.svd(true, true);
    let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
    let condition = if smin > 0.0 { smax / smin } else { f64::INFINITY };
    if condition.is_nan() || condition >= 1e14 {
        return Err(axis());
    }
    let x = svd.solve(&rhs, 0.0).map_err(|e| Error::numerical(format!("{what}: {e}")))?;
    let x = (&x + x.transpose()) * 0.5;
    let closed = h.view((0, 0), (n, n)) + h.view((0, n), (n, n)) * &x;
    let abscissa = crate::numerics::linalg::eigenvalues(&closed, &format!("the {what} closed loop"))?
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(Error::numerical(format!(
            "{what}: the solution does not stabilise the closed loop (largest real part {abscissa:e}): (A, B) is not stabilisable"
        )));
    }
    Ok(RicSolution { x, condition, iterations, closed_loop_abscissa: abscissa })
}

/// The stabilising solution of the discrete algebraic Riccati equation (DARE)
///
/// ```text
/// X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q
/// ```
///
/// (closed loop `A − B(R + BᵀXB)⁻¹BᵀXA` Schur stable) by the structure-preserving doubling
/// algorithm (Chu, Fan, Lin & Wang, "Structure-preserving algorithms for periodic discrete-time
/// algebraic Riccati equations", Int. J. Control 77, 2004, SDA with `A₀ = A, G₀ = BR⁻¹Bᵀ,
/// H₀ = Q`):
///
/// ```text
/// W = I + G_k H_k,  A_{k+1} = A_k W⁻¹ A_k,  G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
/// H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k  →  H_k → X quadratically.
/// ```
///
/// The residual is `‖X − (AᵀXA − …) ‖_F / ‖X‖_F`; `condition` is that of `W` at the last step.
///
/// # Errors
/// Mismatched sizes, a non-finite entry, R not positive definite, no convergence in
/// [`MAX_ITERATIONS`] steps (a mode on the unit circle that B cannot stabilise or Q does not
/// see), or a result whose closed loop is not Schur stable.
pub fn dare(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<CareSolution> {
    let n = check_sizes("DARE", a, b, q, r)?;
    let r = (r + r.transpose()) * 0.5;
    let chol = r.clone().cholesky().ok_or_else(|| Error::numerical("DARE: R is not positive definite"))?;
    let q = (q + q.transpose()) * 0.5;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = b * chol.solve(&b.transpose());
    gk = (&gk + gk.transpose()) * 0.5;
    let mut hk = q.clone();
    let unit = || {
        Error::numerical(
            "DARE: no convergence — a mode of A on the unit circle that B cannot stabilise or Q does not see (check stabilisability and detectability)",
        )
    };
    let mut iterations = 0;
    let mut condition;
    loop {
        if iterations >= MAX_ITERATIONS {
            return Err(unit());
        }
        iterations += 1;
        let w = &eye + &gk * &hk;
        let lu = w.clone().lu();
        let wa = lu.solve(&ak).ok_or_else(unit)?; // W⁻¹A_k
        let wg = lu.solve(&gk).ok_or_else(unit)?; // W⁻¹G_k
        let svd = w.singular_values();
        condition = svd.max() / svd.min();
        let a_next = &ak * &wa;
        let g_next = &gk + &ak * &wg * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &wa;
        let change = (&h_next - &hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(unit());
        }
        if change <= 1e-15 * n as f64 || ak.amax() == 0.0 {
            break;
        }
    }
    let x = hk;
    let s = &r + b.transpose() * &x * b;
    let gain = s
        .clone()
        .lu()
        .solve(&(b.transpose() * &x * a))
        .ok_or_else(|| Error::numerical("DARE: R + BᵀXB is singular"))?;
    let closed = a - b * &gain;
    let radius = crate::numerics::linalg::eigenvalues(&closed, "the DARE closed loop")?
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    if radius.is_nan() || radius >= 1.0 {
        return Err(Error::numerical(format!(
            "DARE: the solution does not stabilise the closed loop (spectral radius {radius}): (A, B) is not stabilisable"
        )));
    }
    let res = a.transpose() * &x * a - a.transpose() * &x * b * &gain + &q - &x;
    let residual = res.norm() / if x.norm() > 0.0 { x.norm() } else { 1.0 };
    Ok(CareSolution { x, residual, condition, iterations, closed_loop_abscissa: radius })
}
