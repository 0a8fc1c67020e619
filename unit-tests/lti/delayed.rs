//! Unit tests of [`frfkit::lti::delayed`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::lti::delayed::*;
pub(crate) use frfkit::lti::freqresp::FrequencyEvaluator;
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub(crate) use nalgebra::{DMatrix, DVector};

mod tests {
    use super::*;
    use crate::lti::default_names;
    use crate::rng::{SeededRng, Stream};

    fn random(seed: u64, n: usize, m: usize, p: usize, delays: Vec<usize>, nu: usize) -> DelayedSs {
        let mut rng = SeededRng::new(seed, Stream::Study(0));
        let mut g = |r, c| DMatrix::from_fn(r, c, |_, _| rng.normal());
        // a stable A: scaled to spectral norm < 1
        let a0 = g(n, n);
        let a = &a0 * (0.9 / a0.norm().max(1.0));
        let r = StateSpace::new(
            a,
            g(n, m),
            g(p, n),
            g(p, m),
            Domain::Discrete { dt: 0.01 },
            default_names("e", m),
            default_names("c", p),
        )
        .unwrap();
        DelayedSs::new(r, delays, g(nu, p), default_names("u", nu)).unwrap()
    }

    #[test]
    fn frequency_response_and_ring_buffers_match_the_shift_register() {
        // the dense realisation is an independent construction: its response at z = e^{jωT}
        // (an LU solve) and its simulation (matrix steps) against the delayed forms
        for seed in 0..6 {
            let k = random(seed, 3, 2, 3, vec![0, 4, 7 + seed as usize], 2);
            let dense = k.to_dense().unwrap();
            assert_eq!(dense.n_states(), 3 + 11 + seed as usize);
            let f = [0.3, 7.0, 22.5, 49.9];
            let got = k.frequency_response(&f).unwrap();
            for (g, &fi) in got.iter().zip(&f) {
                let want = dense.eval_at(dense.domain.point(fi)).unwrap();
                assert!((g - &want).norm() < 1e-11 * want.norm().max(1.0), "seed {seed} at {fi} Hz");
                let z = k.eval_at(dense.domain.point(fi)).unwrap();
                assert!((&z - &want).norm() < 1e-11 * want.norm().max(1.0));
            }
            // simulation: 60 samples of random input
            let mut rng = SeededRng::new(seed, Stream::Study(1));
            let mut run = DelayedRun::new(&k);
            let mut x = DVector::zeros(dense.n_states());
            let (mut u, mut e) = (DVector::zeros(2), DVector::zeros(2));
            for _ in 0..60 {
                e.iter_mut().for_each(|v| *v = rng.normal());
                run.output(&k, &e, &mut u);
                let want = &dense.c * &x + &dense.d * &e;
                assert!((&u - &want).norm() < 1e-12 * want.norm().max(1.0));
                run.advance(&k, &e);
                x = &dense.a * &x + &dense.b * &e;
            }
        }
    }

    #[test]
    fn a_pure_delay_shifts_and_turns_the_phase_exactly() {
        let r = StateSpace::gain(DMatrix::from_element(1, 1, 2.5), Domain::Discrete { dt: 1e-3 });
        let k = DelayedSs::new(r, vec![10_000], DMatrix::identity(1, 1), vec!["u".into()]).unwrap();
        assert!(!k.has_feedthrough());
        assert!(k.to_dense().is_err());
        let f = 123.456;
        let g = k.frequency_response(&[f]).unwrap()[0][(0, 0)];
        let want = C64::from_polar(2.5, -std::f64::consts::TAU * f * 1e-3 * 10_000.0);
        assert!((g - want).norm() < 1e-15 * 2.5);
        let mut run = DelayedRun::new(&k);
        let mut u = DVector::zeros(1);
        for n in 0..20_005usize {
            let e = DVector::from_element(1, n as f64);
            run.output(&k, &e, &mut u);
            let want = if n >= 10_000 { 2.5 * (n - 10_000) as f64 } else { 0.0 };
            assert_eq!(u[0], want, "sample {n}");
            run.advance(&k, &e);
        }
    }

    #[test]
    fn bad_shapes_and_huge_delays_are_refused() {
        let r = StateSpace::gain(DMatrix::from_element(1, 1, 1.0), Domain::Discrete { dt: 1e-3 });
        assert!(DelayedSs::new(r.clone(), vec![1, 2], DMatrix::identity(1, 1), vec!["u".into()]).is_err());
        let e =
            DelayedSs::new(r.clone(), vec![MAX_DELAY_SAMPLES + 1], DMatrix::identity(1, 1), vec!["u".into()])
                .unwrap_err();
        assert!(e.to_string().contains("beyond the limit"), "{e}");
        let c = StateSpace::gain(DMatrix::from_element(1, 1, 1.0), Domain::Continuous);
        assert!(DelayedSs::new(c, vec![3], DMatrix::identity(1, 1), vec!["u".into()]).is_err());
    }
}
