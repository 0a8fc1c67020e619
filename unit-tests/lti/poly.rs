//! Unit tests of [`frfkit::lti::poly`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::lti::poly::*;
pub(crate) use nalgebra::DMatrix;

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
