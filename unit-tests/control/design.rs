//! Unit tests of [`frfkit::control::design`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::control::design::*;
pub(crate) use frfkit::control::{Controller, Evaluation, MimoController};
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::Frf;
pub(crate) use frfkit::lti::{DelayedSs, Domain, Method, StateSpace};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn the_state_space_of_a_design_is_its_frequency_response() {
        // T_u · diag(C_i) · T_y with an open loop, continuous and discretised (with a delay of
        // two samples), against the evaluation every analysis uses
        let loops = vec![
            Some(Controller::parse("2e3 * pole(20) * pi(0.6)").unwrap()),
            None,
            Some(Controller::parse("5 * lead(1, 10) * lp1(30) * delay(0.002)").unwrap()),
        ];
        let tu = DMatrix::from_row_slice(2, 3, &[1.0, 0.3, -0.2, 0.1, 1.0, 0.7]);
        let ty = DMatrix::from_row_slice(3, 2, &[0.9, 0.1, -0.4, 1.0, 0.2, 0.8]);
        let names = |p: &str| crate::lti::default_names(p, 2);
        let cont = Design::new(loops.clone(), tu.clone(), ty.clone(), None, vec![], 0.0).unwrap();
        assert!(cont.state_space(names("e"), names("u")).unwrap_err().to_string().contains("delay"));
        let mut no_delay = loops.clone();
        no_delay[2] = Some(Controller::parse("5 * lead(1, 10) * lp1(30)").unwrap());
        for (d, dt) in [
            (Design::new(no_delay, tu.clone(), ty.clone(), None, vec![], 0.0).unwrap(), None),
            (
                Design::new(loops, tu, ty, Some((1e-3, Method::Tustin { prewarp_hz: None })), vec![], 0.0)
                    .unwrap(),
                Some(1e-3),
            ),
        ] {
            let k = d.state_space(names("e"), names("u")).unwrap();
            let mc = d.controller().unwrap();
            for f in [0.05, 1.0, 17.0, 230.0] {
                let p = match dt {
                    None => C64::new(0.0, TAU * f),
                    Some(dt) => C64::from_polar(1.0, TAU * f * dt),
                };
                let (got, want) = (k.eval_at(p).unwrap(), mc.at(f).unwrap());
                assert!((&got - &want).norm() <= 1e-9 * want.norm(), "{dt:?} {f} Hz: {got} vs {want}");
            }
            // and as a full controller it evaluates the same
            let full = Design::full(k, 0.0).controller().unwrap();
            assert!(
                (full.at(3.0).unwrap() - mc.at(3.0).unwrap()).norm() <= 1e-9 * mc.at(3.0).unwrap().norm()
            );
        }
    }
}
