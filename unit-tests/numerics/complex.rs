//! Unit tests of [`frfkit::numerics::complex`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::numerics::complex::*;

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
