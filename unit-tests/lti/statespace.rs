//! Unit tests of [`frfkit::lti::statespace`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::Domain;
pub use frfkit::lti::statespace::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::lti::default_names;

    fn siso(a: &[f64], b: &[f64], c: &[f64], d: f64, domain: Domain) -> StateSpace {
        let n = a.len().isqrt();
        StateSpace::new(
            DMatrix::from_row_slice(n, n, a),
            DMatrix::from_row_slice(n, 1, b),
            DMatrix::from_row_slice(1, n, c),
            DMatrix::from_element(1, 1, d),
            domain,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap()
    }

    #[test]
    fn zoh_of_first_order_is_analytic() {
        // 1/(s + a) ↦ (1 − e^{−aT})/a / (z − e^{−aT})
        let (a, t) = (3.0, 0.01);
        let g = siso(&[-a], &[1.0], &[1.0], 0.0, Domain::Continuous);
        let gd = g.c2d_zoh(t).unwrap();
        let e = (-a * t).exp();
        assert!((gd.a[(0, 0)] - e).abs() < 1e-15);
        assert!((gd.b[(0, 0)] - (1.0 - e) / a).abs() < 1e-15);
    }

    #[test]
    fn zoh_step_response_equals_continuous_step_at_samples() {
        // G(s) = 1/(s² + 5s + 100), eq. (3.46): the ZOH model driven by a unit step reproduces
        // the continuous step response exactly at the sampling instants.
        let g = siso(&[0.0, 1.0, -100.0, -5.0], &[0.0, 1.0], &[1.0, 0.0], 0.0, Domain::Continuous);
        let t = 0.02;
        let gd = g.c2d_zoh(t).unwrap();
        let (zeta, wn) = (0.25f64, 10.0f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let step = |t: f64| {
            (1.0 - (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
                / (wn * wn)
        };
        let mut x = nalgebra::DVector::zeros(2);
        for k in 0..300 {
            let y = (&gd.c * &x)[0];
            assert!((y - step(k as f64 * t)).abs() < 1e-14, "k={k}");
            x = &gd.a * x + &gd.b * 1.0;
        }
    }

    #[test]
    fn frequency_response_and_poles() {
        let g = siso(&[0.0, 1.0, -100.0, -5.0], &[0.0, 1.0], &[1.0, 0.0], 0.0, Domain::Continuous);
        for f in [0.1, 1.59, 10.0] {
            let s = C64::new(0.0, std::f64::consts::TAU * f);
            let expect = 1.0 / (s * s + 5.0 * s + 100.0);
            let got = g.eval_at(s).unwrap()[(0, 0)];
            assert!((got - expect).norm() < 1e-13 * expect.norm());
        }
        let mut p = g.poles();
        p.sort_by(|a, b| a.im.partial_cmp(&b.im).unwrap());
        assert!((p[0] - C64::new(-2.5, -(93.75f64).sqrt())).norm() < 1e-12);
        assert!(g.is_stable());
        let gd = g.c2d_zoh(0.02).unwrap();
        assert!(gd.is_stable());
        // discrete poles are e^{pT}
        for q in gd.poles() {
            assert!(p.iter().any(|pc| ((pc * 0.02).exp() - q).norm() < 1e-12));
        }
    }

    #[test]
    fn rejects_bad_dimensions_and_names() {
        let e = StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(2, 1),
            DMatrix::zeros(1, 3),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        );
        assert!(e.unwrap_err().to_string().contains("inconsistent"));
        let e = StateSpace::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, 2),
            DMatrix::zeros(1, 0),
            DMatrix::zeros(1, 2),
            Domain::Continuous,
            vec!["a".into(), "a".into()],
            default_names("y", 1),
        );
        assert!(e.unwrap_err().to_string().contains("twice"));
    }
}
