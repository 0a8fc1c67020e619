//! Unit tests of [`frfkit::loopshape::time`].

#![allow(unused_imports)]

pub(crate) use frfkit::control::Design;
pub(crate) use frfkit::control::DiscreteController;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::loopshape::time::*;
pub(crate) use frfkit::lti::delayed::DENSE_DELAY_LIMIT;
pub(crate) use frfkit::lti::{DelayedRun, DelayedSs, Domain, Method, StateSpace};
pub(crate) use frfkit::numerics::optim::nelder_mead;
pub(crate) use nalgebra::{DMatrix, DVector};
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    use super::*;
    use crate::control::controller::Controller;
    use crate::testutil::scalar;

    #[test]
    fn first_order_loop_steps_like_its_closed_form() {
        // plant y⁺ = a y + b u, controller u = k e: closed loop y⁺ = (a − bk) y + bk r, step
        // y[n] = bk(1 − pⁿ)/(1 − p) with p = a − bk
        let dt = 0.01;
        let (a, b, k) = (0.95, 0.1, 2.0);
        let plant = scalar(a, b, 1.0, 0.0, Domain::Discrete { dt });
        let ctrl = scalar(0.0, 0.0, 0.0, k, Domain::Discrete { dt });
        let cl = plant.feedback(&ctrl).unwrap();
        let m = step_matrix(&cl, 400).unwrap();
        let p = a - b * k;
        for (n, y) in m.y[0][0].iter().enumerate() {
            let want = b * k * (1.0 - p.powi(n as i32)) / (1.0 - p);
            assert!((y - want).abs() < 1e-13, "sample {n}");
        }
        let fin = b * k / (1.0 - p);
        let e = &m.metrics[0][0];
        assert!((e.final_value - fin).abs() < 1e-9);
        assert_eq!(e.overshoot_pct, Some(0.0));
        // 10 → 90 %: pⁿ = 0.9 and 0.1, rise = ln 9/|ln p| samples (± one sample's interpolation)
        let rise = 9f64.ln() / p.ln().abs() * dt;
        assert!((e.rise_time_s.unwrap() - rise).abs() < 0.1 * dt, "{e:?} vs {rise}");
    }

    #[test]
    fn step_matrix_matches_the_closed_loop_simulator() {
        // the hydraulic plant with the fixture's PI: every column of the step matrix against
        // crate::sim's sample-by-sample loop (a separate implementation)
        let plant = crate::testutil::hydraulics();
        let ctrl = crate::testutil::hydraulic_pi();
        let m = step_matrix(&plant.feedback(&ctrl).unwrap(), 600).unwrap();
        for j in 0..2 {
            let r: Vec<Vec<f64>> = (0..2).map(|k| vec![if k == j { 1.0 } else { 0.0 }; 600]).collect();
            let out = crate::sim::simulate(&plant, Some(&ctrl), &r, &crate::sim::SimConfig::noise_free(2, 2))
                .unwrap();
            for i in 0..2 {
                let scale = out.y[i].iter().map(|v| v.abs()).fold(1e-300, f64::max);
                for (a, b) in m.y[i][j].iter().zip(&out.y[i]) {
                    assert!((a - b).abs() < 1e-12 * scale, "y{i} r{j}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn controller_feedthrough_with_plant_feedthrough_solves_the_loop() {
        // static plant y = d_p u and controller u = k e: y = d_p k/(1 + d_p k) r
        let dt = 0.01;
        let plant = scalar(0.5, 0.0, 0.0, 2.0, Domain::Discrete { dt });
        let ctrl = scalar(0.0, 0.0, 0.0, 3.0, Domain::Discrete { dt });
        let m = step_matrix(&plant.feedback(&ctrl).unwrap(), 3).unwrap();
        assert!((m.y[0][0][0] - 6.0 / 7.0).abs() < 1e-15);
    }

    #[test]
    fn tuning_finds_the_analytic_optimum_gain() {
        // y⁺ = a y + b u with u = k·e: for a ≤ 1, ‖1 − y‖₂ (over a long horizon) is smallest
        // at dead-beat, p = a − bk = 0 → k = a/b (the response is 1 from sample 1 on; the
        // steady-state error of P control makes it exact only for a = 1)
        let dt = 0.01;
        let (a, b) = (1.0, 0.2);
        let plant = scalar(a, b, 1.0, 0.0, Domain::Discrete { dt });
        let design = Design::new(
            vec![Some(Controller::parse("2").unwrap())],
            DMatrix::identity(1, 1),
            DMatrix::identity(1, 1),
            None,
            vec![],
            0.0,
        )
        .unwrap();
        let t = tune_gains(&design, &plant, Method::Zoh, &[1.0], 200, &|_| Ok(0.0)).unwrap();
        let k = 2.0 * t.gains[0];
        assert!((k - a / b).abs() < 1e-3 * a / b, "k = {k}");
        assert!(t.cost < t.cost_start);
        // a penalty that forbids k > 3 moves the optimum to the boundary
        let t = tune_gains(&design, &plant, Method::Zoh, &[1.0], 200, &|d| {
            let k = d.loops[0].as_ref().unwrap().tf.num[0];
            Ok(100.0 * (k - 3.0).max(0.0))
        })
        .unwrap();
        assert!((2.0 * t.gains[0] - 3.0).abs() < 0.05, "{}", 2.0 * t.gains[0]);
        assert!(tune_gains(&design, &plant, Method::Zoh, &[1.0, 2.0], 200, &|_| Ok(0.0)).is_err());
    }

    #[test]
    fn long_delay_steps_and_stability_match_the_shift_register() {
        // ring buffers (300 samples, beyond the dense limit) against the realised shift
        // register: the same step matrix and the same stability verdict, stable and unstable
        let dt = 0.001;
        let plant = crate::testutil::hydraulics();
        for gain in [0.5, 60.0] {
            let r = scalar(0.0, 0.0, 0.0, gain, Domain::Discrete { dt });
            let mut r2 = r.append(&r).unwrap();
            r2.inputs = crate::lti::default_names("e", 2);
            let k =
                DelayedSs::new(r2, vec![300, 0], DMatrix::identity(2, 2), crate::lti::default_names("u", 2))
                    .unwrap();
            let long = TimeLoop::new(&plant, k.clone()).unwrap();
            assert!(long.dense().is_none());
            let cl = plant.feedback(&k.realise().unwrap()).unwrap();
            let radius = cl.poles().iter().map(|p| p.norm()).fold(0.0, f64::max);
            let LoopStability::Nyquist(v) = long.stability().unwrap() else { panic!("a Nyquist verdict") };
            assert_eq!(v.stable, radius < 1.0, "gain {gain}: |z| = {radius}, {}", v.headline());
            let n = if radius < 1.0 { 900 } else { 400 };
            let (a, b) = (long.step_matrix(n).unwrap(), step_matrix(&cl, n).unwrap());
            for i in 0..2 {
                for j in 0..2 {
                    let m = a.y[i][j].len();
                    assert!(m >= 2 && m <= n);
                    let scale = b.y[i][j][..m].iter().fold(1e-300f64, |s, v| s.max(v.abs()));
                    for (p, q) in a.y[i][j].iter().zip(&b.y[i][j]) {
                        assert!((p - q).abs() <= 1e-10 * scale, "gain {gain} y{i}r{j}: {p} vs {q}");
                    }
                }
            }
        }
    }
}
