//! Unit tests of [`frfkit::loopshape::slc`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::loopshape::slc::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    fn random(n: usize, r: &mut SeededRng) -> DMatrix<C64> {
        DMatrix::from_fn(n, n, |_, _| C64::new(r.normal(), r.normal()))
    }

    /// The map from the open loops' inputs to their outputs with the other loops closed, by
    /// brute force: solve the whole loop `y = G u`, `u_c = −C_c y_c`, `u_o` given, as one linear
    /// system in (u, y) for unit excitation of each open input.
    fn brute_force(g: &DMatrix<C64>, open: &[usize], closed: &[usize], c: &[C64]) -> DMatrix<C64> {
        let n = g.nrows();
        let mut out = DMatrix::zeros(open.len(), open.len());
        for (col, &j) in open.iter().enumerate() {
            // unknowns x = [u; y] (2n); equations: y − G u = 0 (n), u_c + C y_c = 0, u_o = e_j
            let mut a = DMatrix::<C64>::zeros(2 * n, 2 * n);
            let mut b = nalgebra::DVector::<C64>::zeros(2 * n);
            for i in 0..n {
                a[(i, n + i)] = C64::new(1.0, 0.0);
                for k in 0..n {
                    a[(i, k)] = -g[(i, k)];
                }
            }
            for (r, &k) in closed.iter().enumerate() {
                a[(n + r, k)] = C64::new(1.0, 0.0);
                a[(n + r, n + k)] = c[r];
            }
            for (r, &k) in open.iter().enumerate() {
                a[(n + closed.len() + r, k)] = C64::new(1.0, 0.0);
                if k == j {
                    b[n + closed.len() + r] = C64::new(1.0, 0.0);
                }
            }
            let x = a.lu().solve(&b).unwrap();
            for (row, &i) in open.iter().enumerate() {
                out[(row, col)] = x[n + i];
            }
        }
        out
    }

    #[test]
    fn equivalent_plant_is_the_closed_loop_map() {
        let mut r = SeededRng::new(5, Stream::Study(60));
        // eq. (5.13) for 2×2 with loop 2 closed, written out
        let g = random(2, &mut r);
        let c22 = C64::new(0.7, -1.3);
        let geq = equivalent_plant(&g, &[0], &[1], &[c22]).unwrap();
        let want = g[(0, 0)] - g[(0, 1)] * c22 * g[(1, 0)] / (1.0 + g[(1, 1)] * c22);
        assert!((geq[(0, 0)] - want).norm() < 1e-12 * want.norm());
        assert!((geq[(0, 0)] - brute_force(&g, &[0], &[1], &[c22])[(0, 0)]).norm() < 1e-12 * want.norm());
        // n×n blocks: 4×4 with loops 1 and 3 closed, 0 and 2 open
        for _ in 0..20 {
            let g = random(4, &mut r);
            let c = [C64::new(r.normal(), r.normal()), C64::new(r.normal(), r.normal())];
            let geq = equivalent_plant(&g, &[0, 2], &[1, 3], &c).unwrap();
            let bf = brute_force(&g, &[0, 2], &[1, 3], &c);
            let scale = bf.iter().map(|v| v.norm()).fold(0.0, f64::max);
            assert!((geq - bf).iter().all(|v| v.norm() < 1e-12 * scale));
        }
        assert!(equivalent_plant(&g, &[0], &[0], &[c22]).is_err());
    }
}
