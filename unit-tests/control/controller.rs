//! Unit tests of [`frfkit::control::controller`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::control::controller::*;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::{Domain, Method, Rational, StateSpace, TransferFunction};
pub(crate) use std::f64::consts::TAU;

mod tests {
    use super::*;

    #[test]
    fn blocks_multiply_to_the_hand_written_transfer_function() {
        // eq. (5.12): 1.15e6 · 1/(s + 40π) · 1/(s + 80π) · (s/(2π·0.25) + 1)/s
        let c = Controller::parse("1.15e6 * pole(20) * pole(40) * pi(0.25)").unwrap();
        for f in [0.1, 1.0, 7.0, 50.0] {
            let s = C64::new(0.0, TAU * f);
            let want = 1.15e6 / (s + 40.0 * std::f64::consts::PI) / (s + 80.0 * std::f64::consts::PI)
                * (s / (TAU * 0.25) + 1.0)
                / s;
            assert!((c.eval_continuous(s) - want).norm() < 1e-13 * want.norm(), "{f} Hz");
        }
        let n = Controller::parse(
            "notch(10, 0.05, 0.5) * lead(1, 5) * lp2(30, 0.7) * tf(1, 2; 1, 3) * delay(0.002)",
        )
        .unwrap();
        let s = C64::new(0.0, TAU * 10.0);
        let w = TAU * 10.0;
        let notch = (s * s / (w * w) + 0.1 * s / w + 1.0) / (s * s / (w * w) + 1.0 * s / w + 1.0);
        let lead = (s / TAU + 1.0) / (s / (TAU * 5.0) + 1.0);
        let w2 = TAU * 30.0;
        let lp2 = 1.0 / (s * s / (w2 * w2) + 1.4 * s / w2 + 1.0);
        let tf = (s + 2.0) / (s + 3.0);
        let want = notch * lead * lp2 * tf * (-s * 0.002).exp();
        assert!((n.eval_continuous(s) - want).norm() < 1e-13 * want.norm());
        assert_eq!(n.delay_s, 0.002);
    }

    #[test]
    fn bad_expressions_say_what_is_wrong() {
        let e = |x: &str| Controller::parse(x).unwrap_err().to_string();
        assert!(e("polee(3)").contains("unknown block 'polee'"));
        assert!(e("pole(3, 4)").contains("pole takes 1 argument"));
        assert!(e("pi(x)").contains("'x' is not a number"));
        assert!(e("2 * (pole(3)").contains("unbalanced"));
        assert!(e("2 ** pole(3)").contains("empty factor"));
        assert!(e("tf(1, 2, 3; 1, 1)").contains("improper"));
        assert!(e("pole(-1)").contains("positive"));
    }

    #[test]
    fn discretised_blocks_match_their_closed_forms() {
        // independent derivations (Franklin, Powell & Workman §6.3), T = 1 ms:
        // pi(f) = K/ω + K/s → ZOH: K/ω + K·T/(z − 1); Tustin: K/ω + K·T/2·(z + 1)/(z − 1)
        // pole(f) = 1/(s + a) → FOH: 1/a − (1 − e^{−aT})(z − 1)/(a²T(z − e^{−aT}))
        let t = 1e-3;
        let (k, f) = (3.0, 2.0);
        let w = TAU * f;
        let pi = Controller::parse(&format!("{k} * pi({f})")).unwrap();
        let pole = Controller::parse("pole(25)").unwrap();
        let a = TAU * 25.0;
        let e = (-a * t).exp();
        for hz in [0.3, 4.0, 60.0, 310.0] {
            let z = C64::from_polar(1.0, TAU * hz * t);
            let zoh = Evaluation::new(&pi, Some((t, Method::Zoh))).unwrap().at(&pi, hz).unwrap();
            let want = k / w + k * t / (z - 1.0);
            assert!((zoh - want).norm() < 1e-12 * want.norm(), "ZOH at {hz} Hz: {zoh} vs {want}");
            let tus = Evaluation::new(&pi, Some((t, Method::Tustin { prewarp_hz: None })))
                .unwrap()
                .at(&pi, hz)
                .unwrap();
            let want = k / w + k * t / 2.0 * (z + 1.0) / (z - 1.0);
            assert!((tus - want).norm() < 1e-12 * want.norm(), "Tustin at {hz} Hz");
            let foh = Evaluation::new(&pole, Some((t, Method::Foh))).unwrap().at(&pole, hz).unwrap();
            let want = 1.0 / a - (1.0 - e) * (z - 1.0) / (a * a * t * (z - e));
            assert!((foh - want).norm() < 1e-12 * want.norm(), "FOH at {hz} Hz: {foh} vs {want}");
        }
    }

    #[test]
    fn discrete_evaluation_uses_the_discretised_model() {
        let c = Controller::parse("100 * pi(2) * delay(0.003)").unwrap();
        let ev = Evaluation::new(&c, Some((0.001, Method::Tustin { prewarp_hz: None }))).unwrap();
        // Tustin: C_d(z) = C(2/T·(z − 1)/(z + 1)) · z⁻³
        let f = 5.0;
        let z = C64::from_polar(1.0, TAU * f * 0.001);
        let s = (z - 1.0) / (z + 1.0) * 2000.0;
        let want = c.tf.eval_at(s) * z.powi(-3);
        assert!((ev.at(&c, f).unwrap() - want).norm() < 1e-10 * want.norm());
        assert!(
            Evaluation::new(&c, Some((0.002, Method::Zoh))).unwrap_err().to_string().contains("whole number")
        );
    }
}
