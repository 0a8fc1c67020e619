//! Unit tests of [`frfkit::decouple::align`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::decouple::align::*;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    #[test]
    fn align_is_exact_when_a_real_solution_exists() {
        // Z = R⁻¹·diag(e^{jφ}) with real R: ALIGN returns R up to row scaling and sign
        let r = DMatrix::from_row_slice(3, 3, &[2.0, -1.0, 0.5, 0.3, 1.5, -0.7, -0.4, 0.2, 1.1]);
        let phases = [0.3, -1.2, 2.5];
        let z = r.clone().try_inverse().unwrap().map(|v| c(v, 0.0))
            * DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
                3,
                phases.iter().map(|&p| C64::from_polar(1.0, p)),
            ));
        let k = align(&z).unwrap();
        let kz = k.map(|v| c(v, 0.0)) * &z;
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((kz[(i, j)].norm() - want).abs() < 1e-12, "{kz}");
            }
        }
    }

    #[test]
    fn decouplers_are_exact_for_real_diagonalisable_plants() {
        let g1 = c(0.8, -0.6);
        let g2 = c(-0.2, 1.4);
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![g1, g2]));
        let off =
            |m: &DMatrix<C64>| (m[(0, 1)].norm() + m[(1, 0)].norm()) / (m[(0, 0)].norm() + m[(1, 1)].norm());
        // eigen: G = P D P⁻¹, P real
        let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.6, -0.4, 1.2]);
        let g = p.map(|v| c(v, 0.0)) * &d * p.clone().try_inverse().unwrap().map(|v| c(v, 0.0));
        let t = align_eig(&g).unwrap();
        assert!(off(&t.apply(&g)) < 1e-12, "eig: {}", t.apply(&g));
        // svd: G = P D Q with P, Q orthogonal
        let (a, b) = (0.7f64, -0.3f64);
        let rot = |t: f64| DMatrix::from_row_slice(2, 2, &[t.cos(), -t.sin(), t.sin(), t.cos()]);
        let g = rot(a).map(|v| c(v, 0.0)) * &d * rot(b).map(|v| c(v, 0.0));
        let t = svd(&g).unwrap();
        assert!(off(&t.apply(&g)) < 1e-12, "svd: {}", t.apply(&g));
        // direct: G = D Q (no output mixing): T_u ≈ Q⁻¹
        let q = DMatrix::from_row_slice(2, 2, &[1.0, -0.5, 0.8, 2.0]);
        let g = &d * q.map(|v| c(v, 0.0));
        let t = align_direct(&g).unwrap();
        assert!(off(&t.apply(&g)) < 1e-12, "direct: {}", t.apply(&g));
        assert_eq!(t.ty, DMatrix::identity(2, 2));
        // normalisation: unit rows of T_y, unit columns of T_u
        for i in 0..2 {
            assert!((t.tu.column(i).norm() - 1.0).abs() < 1e-15);
        }
    }
}
