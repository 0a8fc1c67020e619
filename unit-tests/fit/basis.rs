//! Unit tests of [`frfkit::fit::basis`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::fit::basis::*;
pub(crate) use frfkit::lti::Domain;
pub(crate) use frfkit::numerics::linalg::svd_real;
pub(crate) use nalgebra::{DMatrix, DVector};

mod tests {
    use super::*;

    #[test]
    fn pair_basis_is_residue_form() {
        let poles = PoleSet { real: vec![-3.0], pairs: vec![C64::new(-0.5, 2.0)] };
        let p = C64::new(0.1, 1.3);
        let mut phi = Vec::new();
        poles.basis(p, &mut phi);
        let (c1, c2) = (0.7, -0.4);
        let r = C64::new(c1, c2);
        let q = poles.pairs[0];
        let direct = r / (p - q) + r.conj() / (p - q.conj());
        assert!((c1 * phi[1] + c2 * phi[2] - direct).norm() < 1e-14);
        assert_eq!(poles.residues(&[1.0, c1, c2])[1], r);
        // σ zeros: eig(A − b c̃ᵀ) are the roots of 1 + c̃ᵀ(pI − A)⁻¹ b
        let ct = DVector::from_vec(vec![0.3, -0.2, 0.5]);
        let (a, b) = poles.sigma_realisation();
        let z = crate::numerics::linalg::eigenvalues(&(a - &b * ct.transpose()), "test").unwrap();
        for zk in z.iter() {
            poles.basis(*zk, &mut phi);
            let s: C64 = 1.0 + phi.iter().zip(ct.iter()).map(|(f, c)| f * c).sum::<C64>();
            assert!(s.norm() < 1e-12, "σ({zk}) = {s}");
        }
    }

    #[test]
    fn moment_constraints_give_relative_degree() {
        // with Σ r q^0 = 0 the sum Σ r/(p − q) decays as p^-2
        let poles = PoleSet { real: vec![-1.0, -4.0], pairs: vec![C64::new(-1.0, 3.0)] };
        let (z, _) = null_space(&poles.moment_constraints(2)).unwrap();
        assert_eq!(z.ncols(), 3);
        let coef: Vec<f64> = (&z * DVector::from_vec(vec![1.0, -2.0, 0.5])).iter().copied().collect();
        let mut phi = Vec::new();
        for big in [1e3, 1e5] {
            let p = C64::new(0.0, big);
            poles.basis(p, &mut phi);
            let h: C64 = phi.iter().zip(&coef).map(|(f, c)| f * c).sum();
            assert!(h.norm() * big * big < 100.0, "{}", h.norm() * big * big);
        }
    }

    #[test]
    fn stabilize_reflects() {
        let mut c = PoleSet { real: vec![2.0, -1.0], pairs: vec![C64::new(0.5, 3.0)] };
        assert_eq!(c.stabilize(Domain::Continuous), 2);
        assert!(c.real.iter().all(|&q| q < 0.0) && c.pairs[0].re == -0.5);
        let mut d = PoleSet { real: vec![2.0], pairs: vec![C64::new(0.0, 0.5)] };
        assert_eq!(d.stabilize(Domain::Discrete { dt: 1.0 }), 1);
        assert_eq!(d.real[0], 0.5);
    }

    #[test]
    fn lstsq_handles_rank_deficiency() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
        let b = DVector::from_vec(vec![2.0, 4.0, 6.0]);
        let (x, cond) = lstsq(a, &b).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12);
        assert!(cond > 1e12);
    }
}
