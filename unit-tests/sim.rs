//! Unit tests of [`frfkit::sim`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::delayed::DENSE_DELAY_LIMIT;
pub(crate) use frfkit::lti::{DelayedRun, DelayedSs, Domain, StateSpace};
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub use frfkit::sim::*;
pub(crate) use nalgebra::{DMatrix, DVector};

mod tests {
    use super::*;
    use crate::C64;
    use crate::lti::{Rational, TransferFunction, default_names};
    use crate::signal::multisine::{schroeder_phases, synthesize};
    use crate::spectral::dft_bins;
    use crate::testutil::{hydraulic_pi as fixture_pi, hydraulics, second_order};

    /// Diagonal PI `(P s + I)/s` per channel, ZOH at 1 kHz.
    fn pi_controller(p: f64, i: f64) -> StateSpace {
        let pi = Rational::new(vec![p, i], vec![1.0, 0.0]).unwrap();
        let zero = Rational::new(vec![0.0], vec![1.0]).unwrap();
        TransferFunction {
            elements: vec![vec![pi.clone(), zero.clone()], vec![zero, pi]],
            domain: Domain::Continuous,
            inputs: default_names("e", 2),
            outputs: default_names("u", 2),
        }
        .to_state_space()
        .unwrap()
        .c2d_zoh(0.001)
        .unwrap()
    }

    fn max_rel_err(a: &[C64], b: &[C64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).norm() / y.norm()).fold(0.0, f64::max)
    }

    #[test]
    fn open_loop_noise_free_output_over_input_is_g_at_every_line() {
        let g = second_order();
        let n = 500; // 10 s at 50 Hz
        let ks: Vec<usize> = vec![1, 2, 3, 5, 7, 9, 13, 19, 25, 30, 50, 100, 200];
        let amp = vec![1.0; ks.len()];
        let one = synthesize(n, &ks, &amp, &schroeder_phases(ks.len()));
        let r: Vec<f64> = (0..4 * n).map(|i| one[i % n]).collect();
        let out = simulate(&g, None, &[r], &SimConfig::noise_free(1, 1)).unwrap();
        // last period, after the transient (poles e^{−2.5 t}: 30 s ≫ 8 s for 1e−9)
        let last = 3 * n..4 * n;
        let uf = dft_bins(&out.u[0][last.clone()], &ks);
        let yf = dft_bins(&out.y[0][last], &ks);
        let est: Vec<C64> = yf.iter().zip(&uf).map(|(y, u)| y / u).collect();
        let truth: Vec<C64> = ks
            .iter()
            .map(|&k| g.eval_at(g.domain.point(k as f64 * 50.0 / n as f64)).unwrap()[(0, 0)])
            .collect();
        assert!(max_rel_err(&est, &truth) < 1e-9, "{}", max_rel_err(&est, &truth));
    }

    #[test]
    fn closed_loop_noise_free_recovers_g_and_t_from_the_first_sample_with_periodic_start() {
        let g = hydraulics();
        let c = fixture_pi();
        let n = 10_000;
        let ks: Vec<usize> = (1..=15).chain((20..=150).step_by(10)).collect();
        let amp: Vec<f64> = ks.iter().map(|&k| k as f64).collect();
        let one = synthesize(n, &ks, &amp, &schroeder_phases(ks.len()));
        let scale = 1.0 / one.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let s: Vec<f64> = one.iter().map(|v| v * scale).collect();
        let mut cfg = SimConfig::noise_free(2, 2);
        cfg.y_offset = vec![7.0, 15.0];
        cfg.u_offset = vec![0.3, 0.5];
        cfg.start = Start::Periodic { period: n };
        // two experiments with directions [1 0] and [0 1]
        let mut yk = Vec::new();
        let mut uk = Vec::new();
        let mut rk = Vec::new();
        for e in 0..2 {
            let refs: Vec<Vec<f64>> = (0..2)
                .map(|ch| {
                    (0..2 * n).map(|i| cfg.y_offset[ch] + if ch == e { s[i % n] } else { 0.0 }).collect()
                })
                .collect();
            let out = simulate(&g, Some(&c), &refs, &cfg).unwrap();
            // periodic from the start: the first period equals the second to rounding
            for ch in 0..2 {
                for i in 0..n {
                    assert!((out.y[ch][i] - out.y[ch][i + n]).abs() < 1e-9, "y{ch} not periodic at {i}");
                }
            }
            // first period only
            let take = |x: &Vec<f64>| dft_bins(&x[..n], &ks);
            yk.push([take(&out.y[0]), take(&out.y[1])]);
            uk.push([take(&out.u[0]), take(&out.u[1])]);
            rk.push([take(&refs[0]), take(&refs[1])]);
        }
        let mut worst_g: f64 = 0.0;
        let mut worst_t: f64 = 0.0;
        for (l, &k) in ks.iter().enumerate() {
            let f = k as f64 * 1000.0 / n as f64;
            let ymat = DMatrix::from_fn(2, 2, |i, e| yk[e][i][l]);
            let umat = DMatrix::from_fn(2, 2, |i, e| uk[e][i][l]);
            let rmat = DMatrix::from_fn(2, 2, |i, e| rk[e][i][l]);
            let gest = &ymat * umat.try_inverse().unwrap();
            let test = &ymat * rmat.try_inverse().unwrap();
            let gt = g.eval_at(g.domain.point(f)).unwrap();
            let ct = c.eval_at(c.domain.point(f)).unwrap();
            let gc = &gt * &ct;
            let tt = &gc * (DMatrix::<C64>::identity(2, 2) + &gc).try_inverse().unwrap();
            worst_g = worst_g.max((&gest - &gt).norm() / gt.norm());
            worst_t = worst_t.max((&test - &tt).norm() / tt.norm());
        }
        assert!(worst_g < 1e-9, "G: {worst_g}");
        assert!(worst_t < 1e-9, "T: {worst_t}");
    }

    #[test]
    fn noise_has_requested_level_and_is_seeded() {
        let g = second_order();
        let r = vec![vec![0.0; 50_000]];
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.output_noise_std = vec![5e-3];
        cfg.seed = 9;
        let a = simulate(&g, None, &r, &cfg).unwrap();
        let b = simulate(&g, None, &r, &cfg).unwrap();
        assert_eq!(a, b);
        let var = a.y[0].iter().map(|v| v * v).sum::<f64>() / 50_000.0;
        // sample variance of 50 000 N(0, σ²): relative sd sqrt(2/n) = 0.63 %, bound 5 sd
        assert!((var / 25e-6 - 1.0).abs() < 0.032, "{var}");
    }

    #[test]
    fn periodic_start_needs_a_periodic_reference_and_no_pole_on_the_unit_circle() {
        let g = second_order();
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.start = Start::Periodic { period: 4 };
        let r = vec![vec![0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.5, -1.0]];
        let e = simulate(&g, None, &r, &cfg).unwrap_err();
        assert!(e.to_string().contains("not periodic with 4 samples: sample 7 differs from sample 3"), "{e}");
        // a summing integrator x+ = x + u has a pole at z = 1: no periodic steady state
        let integ = crate::testutil::scalar(1.0, 1.0, 1.0, 0.0, Domain::Discrete { dt: 0.02 });
        let r = vec![vec![1.0, -1.0, 1.0, -1.0]];
        cfg.start = Start::Periodic { period: 2 };
        let e = simulate(&integ, None, &r, &cfg).unwrap_err();
        assert!(e.to_string().contains("no periodic steady state"), "{e}");
        // from rest the marginally stable integrator simulates fine
        cfg.start = Start::Zero;
        assert_eq!(simulate(&integ, None, &r, &cfg).unwrap().y[0], vec![0.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn fixture_pi_stabilises_the_hydraulic_model() {
        // The closed-loop transition matrix built column by column from the loop's own step
        // equals the block matrix [[A − B·Dc·C, B·Cc], [−Bc·C, Ac]] of the loop equations; its
        // spectral radius was cross-checked with numpy.linalg.eigvals: 0.99622969569.
        let (g, c) = (hydraulics(), fixture_pi());
        let lp = Loop { p: &g, c: Some(&c), cubic: &[] };
        let m = lp.transition(2, 2);
        let mut block = DMatrix::zeros(4, 4);
        block.view_mut((0, 0), (2, 2)).copy_from(&(&g.a - &g.b * &c.d * &g.c));
        block.view_mut((0, 2), (2, 2)).copy_from(&(&g.b * &c.c));
        block.view_mut((2, 0), (2, 2)).copy_from(&(-&c.b * &g.c));
        block.view_mut((2, 2), (2, 2)).copy_from(&c.a);
        assert!((&m - &block).norm() < 1e-15);
        let radius = crate::numerics::linalg::eigenvalues(&m, "test")
            .unwrap()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        assert!((radius - 0.99622969569).abs() < 1e-10, "{radius}");
    }

    #[test]
    fn plant_feedthrough_with_strictly_proper_controller_matches_hand_recursion() {
        // y = 2u (static plant), u = x_c with x_c[n+1] = x_c[n] + 0.1·e[n], e = r − (y + v)
        let plant = StateSpace::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, 1),
            DMatrix::zeros(1, 0),
            DMatrix::from_element(1, 1, 2.0),
            Domain::Discrete { dt: 0.01 },
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        let ctrl = StateSpace::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.1),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
            Domain::Discrete { dt: 0.01 },
            default_names("e", 1),
            default_names("u", 1),
        )
        .unwrap();
        let r: Vec<f64> = (0..50).map(|i| (i as f64 * 0.3).sin() + 1.0).collect();
        let out =
            simulate(&plant, Some(&ctrl), std::slice::from_ref(&r), &SimConfig::noise_free(1, 1)).unwrap();
        let mut xc = 0.0;
        for (n, rn) in r.iter().enumerate() {
            let u = xc;
            let y = 2.0 * u;
            assert_eq!(out.u[0][n], u);
            assert_eq!(out.y[0][n], y);
            xc += 0.1 * (rn - y);
        }
    }

    #[test]
    fn rejects_algebraic_loop_and_instability() {
        let g = hydraulics();
        let mut gd = g.clone();
        gd.d[(0, 0)] = 1.0;
        let c = fixture_pi(); // P ≠ 0: direct feed-through
        let r = vec![vec![0.0; 10]; 2];
        let e = simulate(&gd, Some(&c), &r, &SimConfig::noise_free(2, 2)).unwrap_err();
        assert!(e.to_string().contains("algebraic loop"), "{e}");
        let hot = pi_controller(-0.5, -50.0); // wrong sign, large gain
        let e = simulate(&g, Some(&hot), &r, &SimConfig::noise_free(2, 2)).unwrap_err();
        assert!(e.to_string().contains("unstable"), "{e}");
    }

    #[test]
    fn long_delays_in_ring_buffers_simulate_as_their_shift_register() {
        // a 2×2 plant and a controller with 300 + 40 samples of delay (beyond the dense
        // limit): the ring-buffer loop against the shift-register realisation through
        // `simulate`, from rest and from the periodic steady state
        use crate::lti::DelayedSs;
        let dt = 0.001;
        let plant = crate::testutil::hydraulics();
        let r = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.9, 0.0, 0.0, 0.8]),
            DMatrix::from_row_slice(2, 2, &[0.05, 0.0, 0.0, 0.04]),
            DMatrix::from_row_slice(2, 2, &[0.3, 0.1, -0.1, 0.2]),
            DMatrix::from_row_slice(2, 2, &[0.02, 0.0, 0.0, 0.01]),
            Domain::Discrete { dt },
            default_names("e", 2),
            default_names("c", 2),
        )
        .unwrap();
        let k0 = DelayedSs::new(
            r,
            vec![300, 40],
            DMatrix::from_row_slice(2, 2, &[1.0, 0.2, -0.1, 1.0]),
            default_names("u", 2),
        )
        .unwrap();
        let period = 200;
        let refs: Vec<Vec<f64>> = (0..2)
            .map(|i| (0..1200).map(|n| ((n % period) as f64 * 0.1 * (i + 1) as f64).sin()).collect())
            .collect();
        let mut stable = 0;
        for scale in [1.0, 0.05, 0.002] {
            let k = k0.map_rational(|r| Ok(r.scaled(scale))).unwrap();
            let dense = k.realise().unwrap();
            assert!(k.to_dense().is_err());
            for start in [Start::Zero, Start::Periodic { period }] {
                let mut cfg = SimConfig::noise_free(2, 2);
                cfg.start = start;
                cfg.output_noise_std = vec![1e-3, 2e-3];
                let (a, b) = (
                    simulate_delayed(&plant, Some(&k), &refs, &cfg),
                    simulate(&plant, Some(&dense), &refs, &cfg),
                );
                // stability from the Nyquist count and from the eigenvalues agree
                assert_eq!(a.is_ok(), b.is_ok(), "scale {scale}: {a:?} vs {b:?}");
                let (Ok(a), Ok(b)) = (a, b) else { continue };
                stable += 1;
                for (x, y) in a.u.iter().chain(&a.y).zip(b.u.iter().chain(&b.y)) {
                    let m = y.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
                    for (p, q) in x.iter().zip(y) {
                        assert!((p - q).abs() <= 1e-11 * m, "{start:?}: {p} vs {q}");
                    }
                }
            }
        }
        assert!((2..6).contains(&stable), "{stable} stable cases");
        let k = k0;
        // a loop that the count shows unstable is refused
        let hot = k.map_rational(|r| Ok(r.scaled(400.0))).unwrap();
        let e = simulate_delayed(&plant, Some(&hot), &refs, &SimConfig::noise_free(2, 2)).unwrap_err();
        assert!(e.to_string().contains("not shown stable"), "{e}");
    }
}
