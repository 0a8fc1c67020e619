//! Unit tests of [`frfkit::lti::connect`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::lti::connect::*;
pub(crate) use frfkit::lti::{Domain, StateSpace, default_names};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::C64;
    use crate::rng::{SeededRng, Stream};

    fn random(rng: &mut SeededRng, n: usize, nu: usize, ny: usize) -> StateSpace {
        let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
        StateSpace::new(
            m(n, n, rng),
            m(n, nu, rng),
            m(ny, n, rng),
            m(ny, nu, rng) * 0.3,
            Domain::Continuous,
            default_names("u", nu),
            default_names("y", ny),
        )
        .unwrap()
    }

    #[test]
    fn interconnections_match_their_frequency_responses() {
        let mut rng = SeededRng::new(20, Stream::Study(25));
        let p = random(&mut rng, 4, 3, 3); // w (2), u (1); z (2), y (1)
        let k = random(&mut rng, 2, 1, 1);
        let g1 = random(&mut rng, 3, 2, 2);
        let g2 = random(&mut rng, 2, 2, 1);
        for f in [0.013, 0.4, 3.0] {
            let s = C64::new(0.0, std::f64::consts::TAU * f);
            let (pp, kk) = (p.eval_at(s).unwrap(), k.eval_at(s).unwrap());
            let (p11, p12) = (pp.view((0, 0), (2, 2)).into_owned(), pp.view((0, 2), (2, 1)).into_owned());
            let (p21, p22) = (pp.view((2, 0), (1, 2)).into_owned(), pp.view((2, 2), (1, 1)).into_owned());
            let inv = (DMatrix::<C64>::identity(1, 1) - &p22 * &kk).try_inverse().unwrap();
            let want = p11 + p12 * &kk * inv * p21;
            let got = p.lft(&k).unwrap().eval_at(s).unwrap();
            assert!((got - &want).norm() <= 1e-12 * want.norm());
            let want = g2.eval_at(s).unwrap() * g1.eval_at(s).unwrap();
            assert!((g1.then(&g2).unwrap().eval_at(s).unwrap() - &want).norm() <= 1e-12 * want.norm());
            let st = g1.stack(&g1.scaled(2.0)).unwrap().eval_at(s).unwrap();
            let g = g1.eval_at(s).unwrap();
            assert!((st.rows(2, 2) - &g * C64::new(2.0, 0.0)).norm() <= 1e-12 * g.norm());
            let ap = g1.append(&g2).unwrap().eval_at(s).unwrap();
            assert!((ap.view((2, 2), (1, 2)) - g2.eval_at(s).unwrap()).norm() <= 1e-13);
            assert_eq!(ap[(2, 0)], C64::new(0.0, 0.0));
        }
        let d = StateSpace::gain(DMatrix::identity(2, 2), Domain::Discrete { dt: 0.1 });
        assert!(g1.then(&d).unwrap_err().to_string().contains("domains"));
    }
}
