//! Real and complex polynomials in descending powers (MATLAB `poly`/`roots` convention).

use crate::C64;
use nalgebra::DMatrix;

/// Monic polynomial with the given roots, `Π (p − rᵢ)`, complex coefficients, highest power
/// first (MATLAB `poly`).
pub fn from_roots(roots: &[C64]) -> Vec<C64> {
    let mut c = vec![C64::new(1.0, 0.0)];
    for &r in roots {
        c.push(C64::new(0.0, 0.0));
        for i in (1..c.len()).rev() {
            let prev = c[i - 1];
            c[i] -= r * prev;
        }
    }
    c
}

/// Sum of two polynomials, aligned at the constant term.
pub fn add(a: &[C64], b: &[C64]) -> Vec<C64> {
    let n = a.len().max(b.len());
    let mut out = vec![C64::new(0.0, 0.0); n];
    for (i, v) in a.iter().enumerate() {
        out[n - a.len() + i] += v;
    }
    for (i, v) in b.iter().enumerate() {
        out[n - b.len() + i] += v;
    }
    out
}

/// Roots of a real polynomial (highest power first) as the eigenvalues of its companion
/// matrix (MATLAB `roots`; Edelman & Murakami 1995), from the real Schur form so that complex
/// roots come out as exact conjugate pairs. Leading zeros are dropped.
pub fn roots(c: &[f64]) -> Vec<C64> {
    let first = c.iter().position(|&v| v != 0.0).unwrap_or(c.len());
    let c = &c[first..];
    if c.len() < 2 {
        return Vec::new();
    }
    let n = c.len() - 1;
    let mut m = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        m[(0, j)] = -c[j + 1] / c[0];
    }
    for i in 1..n {
        m[(i, i - 1)] = 1.0;
    }
    // a companion matrix of finite coefficients: the limited iteration converges in practice;
    // a failure leaves NaN roots rather than spinning
    crate::numerics::linalg::eigenvalues(&m, "polynomial roots")
        .unwrap_or_else(|_| vec![C64::new(f64::NAN, f64::NAN); n])
}

/// Value at `p` by Horner's rule.
pub fn eval(c: &[C64], p: C64) -> C64 {
    c.iter().fold(C64::new(0.0, 0.0), |acc, &v| acc * p + v)
}
