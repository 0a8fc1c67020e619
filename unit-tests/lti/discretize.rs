//! Unit tests of [`frfkit::lti::discretize`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::lti::discretize::*;
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::C64;
    use crate::lti::default_names;

    #[test]
    fn response_horizon_covers_the_slowest_mode() {
        // 1/((s + 1)(s + 10)): τ_max = 1 s → 8 s; discretised at 0.01 s the same
        let g = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -10.0]),
            DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, -1.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            vec!["u".into()],
            vec!["y".into()],
        )
        .unwrap();
        assert!((g.response_horizon() - 8.0).abs() < 1e-12);
        let gd = g.c2d(0.01, Method::Zoh).unwrap();
        assert!((gd.response_horizon() - 8.0).abs() < 1e-9);
    }

    fn second_order() -> StateSpace {
        StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -100.0, -5.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.3]),
            DMatrix::from_element(1, 1, 0.2),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap()
    }

    #[test]
    fn tustin_maps_the_frequency_axis() {
        let g = second_order();
        let dt = 0.01;
        for prewarp in [None, Some(3.0)] {
            let gd = g.c2d(dt, Method::Tustin { prewarp_hz: prewarp }).unwrap();
            let k = tustin_k(dt, prewarp).unwrap();
            for f in [0.1, 1.0, 3.0, 20.0] {
                let z = gd.domain.point(f);
                let s = k * (z - 1.0) / (z + 1.0);
                let a = gd.eval_at(z).unwrap()[(0, 0)];
                let b = g.eval_at(s).unwrap()[(0, 0)];
                assert!((a - b).norm() < 1e-12 * b.norm(), "{f}: {a} vs {b}");
            }
            if let Some(f) = prewarp {
                // exact at the prewarp frequency
                let a = gd.eval_at(gd.domain.point(f)).unwrap()[(0, 0)];
                let b = g.eval_at(Domain::Continuous.point(f)).unwrap()[(0, 0)];
                assert!((a - b).norm() < 1e-12 * b.norm());
            }
            let back = gd.d2c(Method::Tustin { prewarp_hz: prewarp }).unwrap();
            for f in [0.2, 2.0, 15.0] {
                let a = back.eval_at(Domain::Continuous.point(f)).unwrap()[(0, 0)];
                let b = g.eval_at(Domain::Continuous.point(f)).unwrap()[(0, 0)];
                assert!((a - b).norm() < 1e-11 * b.norm());
            }
        }
    }

    #[test]
    fn foh_is_exact_for_ramps() {
        // 1/(s + a) driven by u = t: y = t/a − (1 − e^{−at})/a²
        let a = 3.0;
        let g = crate::testutil::scalar(-a, 1.0, 1.0, 0.0, Domain::Continuous);
        let dt = 0.05;
        let gd = g.c2d(dt, Method::Foh).unwrap();
        let mut x = 0.0;
        for k in 0..100 {
            let t = k as f64 * dt;
            let y = gd.c[(0, 0)] * x + gd.d[(0, 0)] * t;
            let want = t / a - (1.0 - (-a * t).exp()) / (a * a);
            assert!((y - want).abs() < 1e-14, "k={k}: {y} vs {want}");
            x = gd.a[(0, 0)] * x + gd.b[(0, 0)] * t;
        }
        // the integrator's FOH equivalent is the trapezoidal rule T/2·(z + 1)/(z − 1)
        let integ = StateSpace::new(
            DMatrix::zeros(1, 1),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        let id = integ.c2d(dt, Method::Foh).unwrap();
        let z = C64::new(0.3, 0.8);
        let want = dt / 2.0 * (z + 1.0) / (z - 1.0);
        assert!((id.eval_at(z).unwrap()[(0, 0)] - want).norm() < 1e-15);
    }

    #[test]
    fn d2c_zoh_inverts_c2d() {
        let g = second_order();
        for dt in [0.001, 0.02, 0.2] {
            let back = g.c2d_zoh(dt).unwrap().d2c(Method::Zoh).unwrap();
            assert!((&back.a - &g.a).amax() < 1e-9 * 100.0, "dt {dt}: {}", back.a);
            assert!((&back.b - &g.b).amax() < 1e-9);
            assert_eq!(back.d, g.d);
        }
        // a pole on the negative real axis has no ZOH preimage
        let neg = crate::testutil::scalar(-0.5, 1.0, 1.0, 0.0, Domain::Discrete { dt: 0.1 });
        assert!(neg.d2c(Method::Zoh).unwrap_err().to_string().contains("negative real axis"));
    }

    #[test]
    fn logm_of_rotation_is_analytic() {
        let th = 1.2f64;
        let r = DMatrix::from_row_slice(2, 2, &[th.cos(), -th.sin(), th.sin(), th.cos()]) * 3.0;
        let l = logm(&r).unwrap();
        let want = DMatrix::from_row_slice(2, 2, &[3f64.ln(), -th, th, 3f64.ln()]);
        assert!((l - want).amax() < 1e-13);
    }

    #[test]
    fn step_response_is_the_sum_of_markov_parameters() {
        let gd = second_order().c2d_zoh(0.02).unwrap();
        let s = gd.step_response(400);
        // final value = DC gain D + C(−A)⁻¹B of the continuous model = 0.2 + 0.01
        assert!((s[399][(0, 0)] - 0.21).abs() < 1e-6);
        assert_eq!(s[0], gd.d);
    }
}
