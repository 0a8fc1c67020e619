//! Unit tests of [`frfkit::loopshape::interp`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::loopshape::interp::*;
pub(crate) use nalgebra::{DMatrix, DVector};

mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn the_rational_interpolant_is_exact_for_loops_of_its_degree() {
        // degree 3 (integrator, two lags) through three lines, degree 4 (a resonance and two
        // integrators' worth of phase) through four: exact to rounding anywhere in between
        let l3 = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let l4 = |s: C64| 40.0 * (s + 2.0) / (s * (s + 0.5) * (s * s + 0.4 * s + 16.0));
        for (l, p) in [(&l3 as &dyn Fn(C64) -> C64, 3usize), (&l4, 4)] {
            let f = [0.1, 0.25, 0.6, 1.5][..p].to_vec();
            let v: Vec<C64> = f.iter().map(|&f| l(C64::new(0.0, TAU * f))).collect();
            let pts: Vec<(f64, C64)> = f.iter().zip(&v).map(|(&f, &v)| (TAU * f, v)).collect();
            let r = Rational::through(&pts, TAU * 0.4).unwrap();
            for fq in [0.12, 0.3, 0.45, 0.59] {
                let truth = l(C64::new(0.0, TAU * fq));
                let e = (r.eval(TAU * fq) - truth).norm() / truth.norm();
                assert!(e < 1e-9, "p = {p}, f = {fq}: relative error {e:e}");
            }
        }
    }

    #[test]
    fn windows_stay_in_the_band_and_around_the_interval() {
        let x: Vec<f64> = (0..10).map(|i| i as f64).collect();
        assert_eq!(window(10, 0, 4, &x), vec![0, 1, 2, 3]);
        assert_eq!(window(10, 4, 4, &x), vec![3, 4, 5, 6]);
        assert_eq!(window(10, 8, 4, &x), vec![6, 7, 8, 9]);
        assert_eq!(window(10, 0, 3, &x), vec![0, 1, 2]);
        assert_eq!(window(10, 8, 3, &x), vec![7, 8, 9]);
        let w = window(10, 4, 3, &x);
        assert!(w == vec![3, 4, 5] || w == vec![4, 5, 6]);
        assert_eq!(window(2, 0, 4, &x), vec![0, 1]);
    }
}
