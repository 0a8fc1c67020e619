//! Unit tests of [`frfkit::synth::lqr`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::numerics::riccati::{CareSolution, care, dare};
pub use frfkit::synth::lqr::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::numerics::lyapunov::{dlyap, lyap};
    use crate::rng::{SeededRng, Stream};

    fn random(rng: &mut SeededRng, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| rng.normal())
    }

    #[test]
    fn the_optimal_cost_of_the_closed_loop_is_the_riccati_solution() {
        // the cost-to-go of u = −Kx is xᵀPx with P from a Lyapunov equation of the closed loop
        // (an independent computation); for the optimal K, P = X
        let mut rng = SeededRng::new(20, Stream::Study(34));
        for n in [2usize, 5, 9] {
            let a = random(&mut rng, n, n) * 0.5;
            let b = random(&mut rng, n, 2);
            let c = random(&mut rng, 2, n);
            let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.1;
            let r = DMatrix::identity(2, 2) * 0.7;
            let k = lqr(&a, &b, &q, &r).unwrap();
            let acl = &a - &b * &k.gain;
            let p = lyap(&acl.transpose(), &(&q + k.gain.transpose() * &r * &k.gain)).unwrap();
            assert!((&p - &k.riccati.x).norm() <= 1e-9 * p.norm(), "n = {n}");
            // discrete
            let ad = &a * (0.6 / a.norm());
            let ad = ad + DMatrix::identity(n, n) * 0.5;
            let k = dlqr(&ad, &b, &q, &r).unwrap();
            let acl = &ad - &b * &k.gain;
            let p = dlyap(&acl.transpose(), &(&q + k.gain.transpose() * &r * &k.gain)).unwrap();
            assert!((&p - &k.riccati.x).norm() <= 1e-9 * p.norm(), "n = {n} (discrete)");
            // Kalman: the error covariance of the observer is P (dual Lyapunov equation)
            let w = &b * b.transpose() + DMatrix::identity(n, n) * 0.01;
            let v = DMatrix::identity(2, 2) * 0.2;
            let l = kalman(&a, &c, &w, &v).unwrap();
            let ae = &a - &l.gain * &c;
            let p = lyap(&ae, &(&w + &l.gain * &v * l.gain.transpose())).unwrap();
            assert!((&p - &l.riccati.x).norm() <= 1e-9 * p.norm(), "n = {n} (Kalman)");
        }
    }
}
