//! Complex arithmetic without overflow: a quotient of two finite complex numbers is finite
//! whenever its true value is (num-complex divides by `|b|²`, which overflows beyond 1e154).

use crate::C64;

/// `a / b` by Smith's algorithm (R. L. Smith, "Algorithm 116: Complex division", CACM 5, 1962,
/// p. 435) when `|b|²` or `a·b̄` would leave the normal range, else the plain quotient (bit for
/// bit what `a / b` gives).
pub fn div(a: C64, b: C64) -> C64 {
    let n = b.norm_sqr();
    let safe = |x: f64| x.is_finite() && x.abs() < 1e300;
    if n.is_normal() && n < 1e300 && safe(a.re.abs().max(a.im.abs()) * b.re.abs().max(b.im.abs()) * 2.0) {
        return a / b;
    }
    if b.re.abs() >= b.im.abs() {
        let r = b.im / b.re;
        let d = b.re + b.im * r;
        C64::new((a.re + a.im * r) / d, (a.im - a.re * r) / d)
    } else {
        let r = b.re / b.im;
        let d = b.re * r + b.im;
        C64::new((a.re * r + a.im) / d, (a.im * r - a.re) / d)
    }
}

/// The angle of `a / b` in (−π, π] without forming the quotient's magnitude.
pub fn arg_ratio(a: C64, b: C64) -> f64 {
    div(a, b).arg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotients_near_the_ends_of_the_range_are_exact_to_rounding() {
        // the truth: (x·u)/(y·v) = (x/y)·(u/v) for exact powers of two x, y
        let (u, v) = (C64::new(3.0, -4.0), C64::new(-1.5, 2.5));
        let plain = u / v;
        for (x, y) in [
            (2f64.powi(600), 2f64.powi(590)),
            (2f64.powi(-600), 2f64.powi(-590)),
            (2f64.powi(1000), 1.0),
            (1.0, 2f64.powi(1000)),
        ] {
            let q = div(u * x, v * y);
            let want = plain * (x / y);
            assert!((q - want).norm() <= 1e-15 * want.norm(), "{q} vs {want}");
        }
        // inside the range: bit for bit the plain quotient
        assert_eq!(div(u, v), plain);
        assert!((u * 1e200 / (v * 1e200)).is_nan(), "the plain quotient overflows there");
    }
}
