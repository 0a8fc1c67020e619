//! Lyapunov equations: continuous `AX + XAᵀ + Q = 0` and discrete `AXAᵀ − X + Q = 0` for a
//! stable A (Gramians, H2 norms, balanced truncation).
//!
//! Continuous: the matrix sign function of `[[A, Q], [0, −Aᵀ]]`, whose sign is
//! `[[−I, 2X], [0, I]]`; Newton's iteration on the block triangle is
//! `A ← (A/c + c·A⁻¹)/2`, `Q ← (Q/c + c·A⁻¹QA⁻ᵀ)/2` with determinant scaling c, and `X = Q/2`
//! at convergence (Roberts 1980; Benner & Quintana-Ortí, "Solving stable generalized Lyapunov
//! equations with the matrix sign function", Numer. Algorithms 20, 1999).
//! Discrete: Smith's doubling `X ← X + A_k X A_kᵀ`, `A_{k+1} = A_k²`, which sums
//! `Σ_k A^k Q (Aᵀ)^k` in log₂ steps (Smith 1968; Penzl 1999).

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Most iterations of either method.
pub const MAX_ITERATIONS: usize = 100;

fn check(a: &DMatrix<f64>, q: &DMatrix<f64>, what: &str) -> Result<usize> {
    let n = a.nrows();
    if n == 0 || a.ncols() != n || q.shape() != (n, n) {
        return Err(Error::usage(format!(
            "{what}: A must be n×n and Q n×n (A {}×{}, Q {}×{})",
            a.nrows(),
            a.ncols(),
            q.nrows(),
            q.ncols()
        )));
    }
    if a.iter().chain(q.iter()).any(|v| !v.is_finite()) {
        return Err(Error::numerical(format!("{what}: a matrix has a non-finite entry")));
    }
    Ok(n)
}

/// Solve `AX + XAᵀ + Q = 0` for a Hurwitz A; X is symmetric when Q is.
///
/// # Errors
/// Sizes that do not fit, a non-finite entry, an A that is singular or not Hurwitz (the
/// iteration meets a singular matrix, does not converge, or converges to a sign other than −I).
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check(a, q, "Lyapunov equation")?;
    let abscissa = crate::numerics::linalg::eigenvalues(a, "the Lyapunov equation's A")?
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(Error::numerical(format!(
            "Lyapunov equation: A is not stable (largest real part {abscissa})"
        )));
    }
    let fail = || {
        Error::numerical(
            "Lyapunov equation: A is not stable (an eigenvalue on or right of the imaginary axis)",
        )
    };
    let (mut s, mut x) = (a.clone(), q.clone());
    for _ in 0..MAX_ITERATIONS {
        let lu = s.clone().lu();
        let det = lu.determinant();
        let inv = lu.try_inverse().filter(|i| i.iter().all(|v| v.is_finite())).ok_or_else(fail)?;
        let c = if det.is_finite() && det != 0.0 { det.abs().powf(1.0 / n as f64) } else { 1.0 };
        let next = (&s / c + &inv * c) * 0.5;
        x = (&x / c + &inv * &x * inv.transpose() * c) * 0.5;
        let change = (&next - &s).norm() / next.norm();
        s = next;
        if change <= 1e-14 * n as f64 {
            // the sign of a Hurwitz matrix is −I
            if (&s + DMatrix::<f64>::identity(n, n)).norm() > 1e-6 * (n as f64).sqrt() {
                return Err(fail());
            }
            let x = x * 0.5;
            return Ok((&x + x.transpose()) * 0.5);
        }
    }
    Err(fail())
}

/// Solve `AXAᵀ − X + Q = 0` for a Schur-stable A (spectral radius < 1).
///
/// # Errors
/// Sizes that do not fit, a non-finite entry, or an A that is not Schur stable (the doubling
/// does not converge).
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check(a, q, "discrete Lyapunov equation")?;
    let rho = crate::numerics::linalg::eigenvalues(a, "the discrete Lyapunov equation's A")?
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    if rho.is_nan() || rho >= 1.0 {
        return Err(Error::numerical(format!(
            "discrete Lyapunov equation: A is not stable (spectral radius {rho})"
        )));
    }
    let (mut ak, mut x) = (a.clone(), q.clone());
    for _ in 0..MAX_ITERATIONS {
        let step = &ak * &x * ak.transpose();
        x += &step;
        ak = &ak * &ak;
        if !x.iter().all(|v| v.is_finite()) {
            break;
        }
        if step.amax() <= 1e-17 * x.amax() || ak.amax() == 0.0 {
            return Ok((&x + x.transpose()) * 0.5);
        }
    }
    Err(Error::numerical(
        "discrete Lyapunov equation: A is not stable (an eigenvalue on or outside the unit circle)",
    ))
}

/// A real factor `L` (n × 2n) of the solution of the continuous Lyapunov equation
/// `AP + PAᵀ + BBᵀ = 0`, `P = LLᵀ`, computed without forming `P` — Hammarling's method
/// (S. J. Hammarling, "Numerical solution of the stable, non-negative definite Lyapunov
/// equation", IMA J. Numer. Anal. 2(3), 1982; SLICOT SB03OD): with the complex Schur form
/// `A = Z T Zᴴ` (`T` upper triangular), the factor `U` of `T P̃ + P̃ Tᴴ + RRᴴ = 0`,
/// `R = ZᴴB`, is found column by column from the last: with `T = [[T₁, s], [0, λ]]`, the last
/// row `ρᵀ` of `R` and its other rows `R₁`,
/// `τ = ‖ρ‖/√(−2 Re λ)`, `(T₁ + λ̄I)·u·τ̄ = −s|τ|² − R₁ρ̄`, and the leading block solves the same
/// equation with `R₁ − u ρᵀ/τ`. Then `P = (ZU)(ZU)ᴴ`, and since `P` is real,
/// `L = [Re ZU, Im ZU]`. Small Hankel values keep their relative accuracy, where a square root
/// of a computed `P` loses everything below `ε·‖P‖`.
///
/// # Errors
/// A non-square or non-finite `A`, `B` of another row count, an `A` that is not stable
/// (`Re λ ≥ 0`), or a Schur iteration that does not converge.
pub fn lyap_factor(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    use crate::C64;
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n {
        return Err(Error::usage(format!(
            "Lyapunov factor: A must be n×n and B n×m (A {}×{}, B {}×{})",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols()
        )));
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(Error::numerical("Lyapunov factor: a matrix has a non-finite entry"));
    }
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let ac = a.map(|v| C64::new(v, 0.0));
    let schur = nalgebra::linalg::Schur::try_new(ac, f64::EPSILON, 100 * n.max(10))
        .ok_or_else(|| Error::numerical("Lyapunov factor: the Schur iteration did not converge"))?;
    let (z, t) = schur.unpack();
    let mut r: DMatrix<C64> = z.adjoint() * b.map(|v| C64::new(v, 0.0));
    let mut u = DMatrix::<C64>::zeros(n, n);
    for k in (0..n).rev() {
        let lambda = t[(k, k)];
        if lambda.re >= 0.0 {
            return Err(Error::numerical(format!(
                "Lyapunov factor: A is not stable (an eigenvalue {lambda} with Re ≥ 0)"
            )));
        }
        let rho: Vec<C64> = r.row(k).iter().copied().collect();
        let rho_norm = rho.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
        let tau = rho_norm / (-2.0 * lambda.re).sqrt();
        u[(k, k)] = C64::new(tau, 0.0);
        if k == 0 || tau == 0.0 {
            continue; // ρ = 0: u = 0 and R₁ stays
        }
        // right-hand side −s|τ|² − R₁ρ̄ over rows 0..k, then back substitution with T₁ + λ̄I
        let mut x: Vec<C64> = (0..k)
            .map(|i| {
                let r1_rho: C64 = (0..rho.len()).map(|j| r[(i, j)] * rho[j].conj()).sum();
                -t[(i, k)] * (tau * tau) - r1_rho
            })
            .collect();
        for i in (0..k).rev() {
            let mut acc = x[i];
            for j in i + 1..k {
                acc -= t[(i, j)] * x[j];
            }
            x[i] = acc / (t[(i, i)] + lambda.conj());
        }
        // u = x/τ̄ (τ is real and positive), and R₁ ← R₁ − u ρᵀ/τ
        for i in 0..k {
            let ui = x[i] / tau;
            u[(i, k)] = ui;
            for (j, rj) in rho.iter().enumerate() {
                r[(i, j)] -= ui * *rj / tau;
            }
        }
    }
    let zu = z * u;
    let mut l = DMatrix::zeros(n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            l[(i, j)] = zu[(i, j)].re;
            l[(i, n + j)] = zu[(i, j)].im;
        }
    }
    Ok(l)
}
