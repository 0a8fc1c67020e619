//! Unit tests of [`frfkit::fit::kung`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::fit::kung::*;
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub(crate) use nalgebra::DMatrix;
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    use super::*;
    use crate::lti::default_names;
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn experiments_reduce_to_unit_responses() {
        // a pulse of 2 on u2 after 3 baseline samples at 1.0; y = 5 + 2·g with g = 1, 0.5, 0.25...
        let n = 12;
        let u1 = vec![0.3; n];
        let u2: Vec<f64> = (0..n).map(|k| if k == 3 { 3.0 } else { 1.0 }).collect();
        let g: Vec<f64> = (0..n - 3).map(|k| 0.5f64.powi(k as i32)).collect();
        let y: Vec<f64> = (0..n).map(|k| if k < 3 { 5.0 } else { 5.0 + 2.0 * g[k - 3] }).collect();
        let r = extract_response(&[("u1", &u1), ("u2", &u2)], &[("y", &y)], 3, None).unwrap();
        assert_eq!((r.response, r.input, r.amplitude), (Response::Impulse, 1, 2.0));
        assert_eq!(r.outputs[0], g);
        // a step of −0.5 from sample 0
        let u: Vec<f64> = vec![-0.5; n];
        let r = extract_response(&[("u", &u)], &[("y", &y)], 0, None).unwrap();
        assert_eq!((r.response, r.amplitude), (Response::Step, -0.5));
        assert_eq!(r.outputs[0][0], -10.0);
        // refusals: two inputs moving, a ramp, a forced kind that does not fit, NaN
        let err = |e: Error| e.to_string();
        let two = extract_response(&[("a", &u2), ("b", &u2)], &[("y", &y)], 3, None).unwrap_err();
        assert!(err(two).contains("more than one input is excited (a, b)"));
        let ramp: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let e = err(extract_response(&[("u", &ramp)], &[("y", &y)], 1, None).unwrap_err());
        assert!(e.contains("column 'u' is not an impulse or a step") && e.contains("sample 2 is 2"), "{e}");
        let e = err(extract_response(&[("u", &u)], &[("y", &y)], 0, Some(Response::Impulse)).unwrap_err());
        assert!(e.contains("is not an impulse of height -0.5") && e.contains("sample 1"), "{e}");
        let mut bad = y.clone();
        bad[7] = f64::NAN;
        let e = err(extract_response(&[("u", &u)], &[("y", &bad)], 0, None).unwrap_err());
        assert!(e.contains("column 'y': sample 7 is not a finite number"), "{e}");
    }

    /// A random stable 4th-order 2×2 discrete system (poles of modulus ≤ 0.9, seeded).
    fn random_system(seed: u64) -> StateSpace {
        let mut rng = SeededRng::new(seed, Stream::Study(0));
        let mut r = || 2.0 * rng.uniform() - 1.0;
        // real block form: one pair ρe^{±jθ} and two real poles
        let (rho, th) = (0.85f64, 0.7f64);
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 0)] = rho * th.cos();
        a[(0, 1)] = rho * th.sin();
        a[(1, 0)] = -rho * th.sin();
        a[(1, 1)] = rho * th.cos();
        a[(2, 2)] = 0.6;
        a[(3, 3)] = -0.4;
        // a random similarity keeps the poles and hides the structure
        let t = DMatrix::from_fn(4, 4, |i, j| if i == j { 2.0 } else { 0.0 } + r());
        let ti = t.clone().try_inverse().unwrap();
        let a = &t * a * &ti;
        let b = &t * DMatrix::from_fn(4, 2, |_, _| r());
        let c = DMatrix::from_fn(2, 4, |_, _| r()) * &ti;
        let d = DMatrix::from_fn(2, 2, |_, _| r());
        StateSpace::new(
            a,
            b,
            c,
            d,
            Domain::Discrete { dt: 0.01 },
            default_names("u", 2),
            default_names("y", 2),
        )
        .unwrap()
    }

    fn steps(g: &[DMatrix<f64>]) -> Vec<DMatrix<f64>> {
        let mut acc = DMatrix::zeros(g[0].nrows(), g[0].ncols());
        g.iter()
            .map(|x| {
                acc += x;
                acc.clone()
            })
            .collect()
    }

    #[test]
    fn impulse_and_step_realisations_reproduce_the_markov_parameters() {
        let sys = random_system(3);
        let g = sys.impulse_response(80);
        let s = steps(&g);
        for (resp, data, tol) in [(Response::Impulse, &g, 1e-9), (Response::Step, &s, 1e-8)] {
            for rule in [OrderRule::Gap, OrderRule::Threshold(1e-8)] {
                let r = realize(resp, data, 0.01, 12, 12, rule, default_names("u", 2), default_names("y", 2))
                    .unwrap();
                assert_eq!(r.report.order, 4, "{resp:?} {rule:?}: {:?}", r.report.singular_values);
                let back = r.model.impulse_response(80);
                for (k, (a, b)) in back.iter().zip(&g).enumerate() {
                    assert!((a - b).amax() < tol, "{resp:?} g({k}): {}", (a - b).amax());
                }
            }
        }
    }

    #[test]
    fn ill_posed_requests_are_refused() {
        let sys = random_system(4);
        let g = sys.impulse_response(20);
        let names = || (default_names("u", 2), default_names("y", 2));
        let (i, o) = names();
        let e = realize(Response::Impulse, &g, 0.01, 10, 10, OrderRule::Gap, i, o).unwrap_err();
        assert!(e.to_string().contains("needs 21 samples"), "{e}");
        let (i, o) = names();
        let e = realize(Response::Impulse, &g, 0.01, 2, 2, OrderRule::Fixed(6), i, o).unwrap_err();
        assert!(e.to_string().contains("exceeds the rank"), "{e}");
        let mut bad = g.clone();
        bad[3][(1, 0)] = f64::NAN;
        let (i, o) = names();
        assert!(realize(Response::Impulse, &bad, 0.01, 5, 5, OrderRule::Gap, i, o).is_err());
    }
}

mod figure_3_14 {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    /// Step responses of G(s) = 1/(s² + 5s + 100) (ZOH, `fs`), 10 s each, with white output
    /// noise σ = 5e-3 (§3.9.1), averaged over `m` runs.
    pub(super) fn averaged_step(fs: f64, m: usize, seed: u64) -> Vec<DMatrix<f64>> {
        let g = crate::testutil::second_order_at(1.0 / fs);
        let n = (10.0 * fs) as usize;
        let exact = g.impulse_response(n);
        let mut acc = 0.0;
        let s: Vec<f64> = exact
            .iter()
            .map(|x| {
                acc += x[(0, 0)];
                acc
            })
            .collect();
        let mut rng = SeededRng::new(seed, Stream::Study(2));
        let mut mean = vec![0.0; n];
        for _ in 0..m {
            for k in 0..n {
                mean[k] += (s[k] + 5e-3 * rng.normal()) / m as f64;
            }
        }
        mean.iter().map(|&v| DMatrix::from_element(1, 1, v)).collect()
    }

    #[test]
    fn averaging_500_runs_reveals_the_second_order() {
        // Figure 3.14: with one noisy step response the largest singular-value gap is after
        // σ₁ (a wrong first-order model); the mean of M = 500 runs shows two significant values
        for seed in 1..=4 {
            for (m, want) in [(1, 1), (500, 2)] {
                let data = averaged_step(50.0, m, seed);
                let r = realize(
                    Response::Step,
                    &data,
                    0.02,
                    20,
                    20,
                    OrderRule::Gap,
                    vec!["u".into()],
                    vec!["y".into()],
                )
                .unwrap();
                assert_eq!(
                    r.report.order,
                    want,
                    "seed {seed}, M = {m}: {:?}",
                    &r.report.singular_values[..5]
                );
            }
        }
        // and the M = 500 model has the right poles within a few per cent
        let data = averaged_step(50.0, 500, 1);
        let r =
            realize(Response::Step, &data, 0.02, 20, 20, OrderRule::Gap, vec!["u".into()], vec!["y".into()])
                .unwrap();
        let truth = crate::C64::new(-2.5, 93.75f64.sqrt());
        for p in r.model.poles() {
            let s = p.ln() / 0.02;
            let t = if s.im > 0.0 { truth } else { truth.conj() };
            assert!((s - t).norm() / t.norm() < 0.05, "{s} vs {t}");
        }
    }
}
