//! Unit tests of [`frfkit::loopshape::export`].

#![allow(unused_imports)]

pub(crate) use frfkit::control::DiscreteController;
pub(crate) use frfkit::control::{AnyController, ControllerKind, DiscreteControllerFile};
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::loopshape::export::*;
pub(crate) use frfkit::lti::{Domain, Method, StateSpace};
pub(crate) use frfkit::stage::Notes;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::C64;
    use crate::control::Design;
    use crate::control::controller::{Controller, Evaluation};
    use crate::control::discrete::sections_at;
    use std::f64::consts::TAU;

    fn design(exprs: &[&str]) -> Design {
        let n = exprs.len();
        Design::new(
            exprs.iter().map(|e| (!e.is_empty()).then(|| Controller::parse(e).unwrap())).collect(),
            DMatrix::identity(n, n),
            DMatrix::identity(n, n),
            None,
            vec![],
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn sections_reproduce_the_discretised_controller() {
        let exprs = [
            "1.15e6 * pole(20) * pole(40) * pi(0.25)",
            "3 * notch(50, 0.05, 0.7) * lp2(120, 0.4) * pi(2) * delay(0.003)",
            "2 * lead(1, 10) * lp1(30)",
            "tf(1, 0, 4e4; 1, 30, 1e4, 0)",
        ];
        for method in [Method::Foh, Method::Zoh, Method::Tustin { prewarp_hz: Some(50.0) }] {
            for e in exprs {
                let d = design(&[e]);
                let dc = DiscreteController::new(&d, 1e-3, method).unwrap();
                let l = dc.loops[0].as_ref().unwrap();
                let c = d.loops[0].as_ref().unwrap();
                let ev = Evaluation::new(c, Some((1e-3, method))).unwrap();
                let lines = [0.05, 1.0, 13.0, 90.0, 333.0, 499.0];
                // relative to the largest value: Tustin's double zeros at z = −1 come out of the
                // root finder to ~1e-8 (a double root), which only matters where |C| is tiny
                let scale = lines.iter().map(|&f| ev.at(c, f).unwrap().norm()).fold(0.0, f64::max);
                for f in lines {
                    let z = C64::from_polar(1.0, TAU * f * 1e-3);
                    let want = ev.at(c, f).unwrap();
                    // the delay is a ring buffer after the rational part
                    let dz = z.powi(-(l.delay_samples as i32));
                    let sos = sections_at(&l.sections, z) * dz;
                    let ss = l.model.eval_at(z).unwrap()[(0, 0)] * dz;
                    assert!((sos - want).norm() < 1e-10 * scale, "{e} {method:?} {f} Hz: {sos} vs {want}");
                    assert!((ss - want).norm() < 1e-11 * scale, "{e} {method:?} {f} Hz (ss)");
                }
                assert!(l.sections.iter().all(|s| s[3] == 1.0));
            }
        }
    }

    #[test]
    fn c_identifiers_are_checked() {
        let dc = DiscreteController::new(&design(&["2 * pi(1)"]), 1e-3, Method::Foh).unwrap();
        assert!(dc.c_source("9x", "a.h").is_err() && dc.c_source("a-b", "a.h").is_err());
        let (h, c) = dc.c_source("ctrl", "ctrl.h").unwrap();
        assert!(h.contains("void ctrl_step(ctrl_state *s") && c.contains("#include \"ctrl.h\""));
    }
}
