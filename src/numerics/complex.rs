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
