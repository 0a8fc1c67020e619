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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_and_from_roots_invert() {
        let r = [C64::new(-2.5, 9.682), C64::new(-2.5, -9.682), C64::new(-7.0, 0.0)];
        let c = from_roots(&r);
        // (s² + 5s + 2.5² + 9.682²)(s + 7)
        let w = 2.5f64.powi(2) + 9.682f64.powi(2);
        let expect = [1.0, 12.0, w + 35.0, 7.0 * w];
        for (a, b) in c.iter().zip(expect) {
            assert!((a.re - b).abs() < 1e-12 * b.abs().max(1.0) && a.im.abs() < 1e-12);
        }
        let real: Vec<f64> = c.iter().map(|v| v.re).collect();
        let mut back = roots(&real);
        back.sort_by(|a, b| a.im.partial_cmp(&b.im).unwrap());
        assert!((back[0] - r[1]).norm() < 1e-10);
        assert!((back[1] - r[2]).norm() < 1e-10);
        assert!((back[2] - r[0]).norm() < 1e-10);
        assert_eq!(back[0], back[2].conj());
    }

    #[test]
    fn add_aligns_constant_terms() {
        let a = [C64::new(1.0, 0.0), C64::new(2.0, 0.0), C64::new(3.0, 0.0)];
        let b = [C64::new(5.0, 0.0)];
        let s = add(&a, &b);
        assert_eq!(s[2], C64::new(8.0, 0.0));
        assert_eq!(eval(&s, C64::new(2.0, 0.0)), C64::new(4.0 + 4.0 + 8.0, 0.0));
    }
}
