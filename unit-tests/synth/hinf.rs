//! Unit tests of [`frfkit::synth::hinf`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::{Domain, StateSpace, default_names};
pub(crate) use frfkit::numerics::pow2_near as pow2;
pub(crate) use frfkit::numerics::riccati::ric;
pub use frfkit::synth::hinf::*;
pub(crate) use nalgebra::DMatrix;
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    pub(crate) use super::*;
    pub(crate) use crate::control::Controller;
    pub(crate) use crate::lti::norms::hinf_norm;
    pub(crate) use crate::rng::{SeededRng, Stream};
    pub(crate) use crate::synth::ncf::ncfsyn;
    pub(crate) use crate::synth::plant::{four_block, mixed_sensitivity};

    fn tf(expr: &str) -> StateSpace {
        Controller::parse(expr).unwrap().state_space().unwrap()
    }

    fn request(n_meas: usize, n_con: usize, tolerance: f64) -> HinfRequest {
        HinfRequest { n_meas, n_con, gamma_range: None, tolerance }
    }

    /// Skogestad & Postlethwaite's plant (2.62)/(9.75): 200/((10s + 1)(0.05s + 1)²).
    fn sp_plant() -> StateSpace {
        tf("tf(200; 0.025, 1.0025, 10.1, 1)")
    }

    #[test]
    fn skogestad_postlethwaite_example_2_11_has_gamma_1_37() {
        // S&P 1st ed., Example 2.11 (2nd ed. §3.x): W_P = (s/M + ω_B)/(s + ω_B A), M = 1.5,
        // ω_B = 10, A = 1e-4, W_u = 1; the book reports γ_min = 1.37 (two decimals), as does
        // python-control's test of mixsyn against it
        let g = sp_plant();
        let w1 = tf("tf(0.6666666666666666, 10; 1, 0.001)");
        let w2 = StateSpace::gain(DMatrix::identity(1, 1), Domain::Continuous);
        let p = mixed_sensitivity(&g, Some(&w1), Some(&w2), None).unwrap();
        let s = hinfsyn(&p, &request(1, 1, 1e-6)).unwrap();
        assert_eq!((s.gamma * 100.0).round(), 137.0, "γ = {}", s.gamma);
        // and SLICOT's SB10AD (python-control 0.10.2 `mixsyn` with slycot 0.7.1, run on this
        // problem 2026-12-18) gives γ = 1.3659252693690367
        let slicot = 1.3659252693690367;
        assert!(((s.gamma - slicot) / slicot).abs() <= 1e-5, "γ = {} vs SB10AD {slicot}", s.gamma);
        // the bracket's lower end is a proof: below SLICOT's optimum (to its tolerance)
        assert!(s.gamma_lower < slicot * (1.0 + 1e-6) && s.gamma_lower > 1.3, "γ_lower = {}", s.gamma_lower);
        let cl = p.lft(&s.controller).unwrap();
        assert!(cl.is_stable());
        assert!(s.achieved <= s.gamma * (1.0 + 1e-6), "{} > {}", s.achieved, s.gamma);
        assert_eq!(s.controller.n_states(), p.n_states());
    }

    #[test]
    fn the_balanced_problem_is_the_same_problem_at_any_scale() {
        // G·2^k with W_KS = 2^k is the same problem (u = 2^k ũ): γ within the bisection's
        // tolerance, the controller of the unscaled one scaled by 2^-k, over 2^±300 (the closed
        // loop checked on the unbalanced plant: plain eigenvalues of entries 2^±600 would not
        // be accurate); without the
        // balancing 2^100 was "not stabilisable" and 2^-100 had no stabilising controller
        let w1 = tf("tf(0.6666666666666666, 10; 1, 0.001)");
        let base = {
            let w2 = StateSpace::gain(DMatrix::identity(1, 1), Domain::Continuous);
            let p = mixed_sensitivity(&sp_plant(), Some(&w1), Some(&w2), None).unwrap();
            hinfsyn(&p, &request(1, 1, 1e-6)).unwrap()
        };
        for k in [-300, -100, -20, 20, 100, 300] {
            let f = 2f64.powi(k);
            let mut g = sp_plant();
            g.c *= f;
            let w2 = StateSpace::gain(DMatrix::from_element(1, 1, f), Domain::Continuous);
            let p = mixed_sensitivity(&g, Some(&w1), Some(&w2), None).unwrap();
            let s = hinfsyn(&p, &request(1, 1, 1e-6)).unwrap();
            assert!(
                ((s.gamma - base.gamma) / base.gamma).abs() <= 1e-5,
                "2^{k}: γ {} vs {}",
                s.gamma,
                base.gamma
            );
            assert!(s.gamma_lower < base.gamma && base.gamma_lower < s.gamma, "2^{k}: brackets");
            let cl = p.lft(&s.controller).unwrap();
            assert!(cl.is_stable(), "2^{k}");
            let achieved = hinf_norm(&cl).unwrap().value;
            assert!(achieved <= s.gamma * (1.0 + 1e-6), "2^{k}: {achieved} > {}", s.gamma);
            // K·2^k responds as the unscaled controller
            for w in [0.01, 1.0, 100.0] {
                let (a, b) = (
                    s.controller.eval_at(crate::C64::new(0.0, w)).unwrap()[(0, 0)] * f,
                    base.controller.eval_at(crate::C64::new(0.0, w)).unwrap()[(0, 0)],
                );
                assert!((a - b).norm() <= 1e-3 * b.norm(), "2^{k} at {w} rad/s: {a} vs {b}");
            }
        }
    }

    #[test]
    fn the_unweighted_four_block_optimum_is_glover_mcfarlane_closed_form() {
        // J = ‖T(G, C)‖∞ (eq. 5.16 with W = V = I) is the normalised-coprime-factor margin
        // problem: γ_opt = 1/ε_max = √(1 + ρ(XZ)) (McFarlane & Glover 1990)
        let mut rng = SeededRng::new(20, Stream::Study(30));
        for trial in 0..4 {
            let (n, ny, nu) = (2 + trial, 1 + trial % 2, 1 + trial % 2);
            let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
            let g = StateSpace::new(
                m(n, n, &mut rng),
                m(n, nu, &mut rng),
                m(ny, n, &mut rng),
                DMatrix::zeros(ny, nu),
                Domain::Continuous,
                default_names("u", nu),
                default_names("y", ny),
            )
            .unwrap();
            let p = four_block(&g, (None, None), (None, None)).unwrap();
            let s = hinfsyn(&p, &request(ny, nu, 1e-8)).unwrap();
            let gm = ncfsyn(&g, None, None, 1.1).unwrap();
            let want = 1.0 / gm.eps_max;
            assert!(
                ((s.gamma - want) / want).abs() <= 1e-4,
                "trial {trial}: γ_opt {} vs closed form {want}",
                s.gamma
            );
            // and the same optimum posed as [I; K](I − GK)⁻¹[I, G] directly
            let pos = ncf_plant(&g);
            let s2 = hinfsyn(&pos, &request(ny, nu, 1e-8)).unwrap();
            assert!(((s2.gamma - want) / want).abs() <= 1e-4, "trial {trial}: {} vs {want}", s2.gamma);
        }
    }

    fn ncf_plant(g: &StateSpace) -> StateSpace {
        crate::synth::ncf::ncf_plant(g).unwrap()
    }

    #[test]
    fn glover_mcfarlane_achieves_its_margin_on_skogestad_postlethwaite_example_9_3() {
        // S&P Example 9.3: G of (9.75), W₁ = (s + 2)/s, γ = 1.1·γ_min; the book reports
        // γ_min = 2.34
        let g = sp_plant();
        let w1 = tf("tf(1, 2; 1, 0)");
        let gm = ncfsyn(&g, Some(&w1), None, 1.1).unwrap();
        let gamma_min = 1.0 / gm.eps_max;
        assert_eq!((gamma_min * 100.0).round(), 234.0, "γ_min = {gamma_min}");
        // the central controller does at least as well as γ: 1/γ ≤ ε ≤ ε_max
        assert!(
            gm.eps >= 1.0 / gm.gamma * (1.0 - 1e-9) && gm.eps <= gm.eps_max,
            "ε {} vs 1/γ {}",
            gm.eps,
            1.0 / gm.gamma
        );
        // the returned ε is the margin of the closed loop, computed independently from the
        // frequency responses: b = 1/max_ω σ̄([I; K_s](I − G_sK_s)⁻¹[I, G_s]) on a dense grid
        let gs = w1.then(&g).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..=20_000 {
            let s = crate::C64::new(0.0, 10f64.powf(-3.0 + 7.0 * i as f64 / 20_000.0));
            let (gj, kj) = (gs.eval_at(s).unwrap()[(0, 0)], gm.shaped_controller.eval_at(s).unwrap()[(0, 0)]);
            let inv = 1.0 / (1.0 - gj * kj);
            // [1; k]·inv·[1, g]: rank one, σ̄ = ‖[1; k]‖·‖[1, g]‖·|inv|
            let v = (1.0 + kj.norm_sqr()).sqrt() * (1.0 + gj.norm_sqr()).sqrt() * inv.norm();
            worst = worst.max(v);
        }
        assert!(
            ((1.0 / worst - gm.eps) / gm.eps).abs() <= 1e-6,
            "grid margin {} vs ε {}",
            1.0 / worst,
            gm.eps
        );
        // the controller stabilises the plant in negative feedback: u = K(r − y)
        let p = mixed_sensitivity(
            &g,
            None,
            Some(&StateSpace::gain(DMatrix::identity(1, 1), Domain::Continuous)),
            None,
        )
        .unwrap();
        assert!(p.lft(&gm.controller).unwrap().is_stable());
        // the γ_min the H∞ solver finds for the shaped plant's margin problem
        let gs = w1.then(&g).unwrap();
        let s = hinfsyn(&ncf_plant(&gs), &request(1, 1, 1e-8)).unwrap();
        assert!(((s.gamma - gamma_min) / gamma_min).abs() <= 1e-4, "{} vs {gamma_min}", s.gamma);
    }

    fn random_plant(rng: &mut SeededRng, n: usize, m1: usize, m2: usize, p1: usize, p2: usize) -> StateSpace {
        let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
        let mut d = m(p1 + p2, m1 + m2, rng) * 0.3;
        // D12, D21 full rank
        for i in 0..m2 {
            d[(p1 - m2 + i, m1 + i)] += 1.0;
        }
        for i in 0..p2 {
            d[(p1 + i, m1 - p2 + i)] += 1.0;
        }
        // some unstable modes, but none close to uncontrollable (a moderate γ_opt)
        let a = m(n, n, rng) * 0.5 - DMatrix::identity(n, n) * 0.3;
        StateSpace::new(
            a,
            m(n, m1 + m2, rng),
            m(p1 + p2, n, rng),
            d,
            Domain::Continuous,
            default_names("w", m1 + m2),
            default_names("z", p1 + p2),
        )
        .unwrap()
    }

    #[test]
    fn random_generalised_plants_get_stabilising_controllers_within_gamma() {
        let mut rng = SeededRng::new(20, Stream::Study(31));
        let shapes = [
            (2, 2, 1, 2, 1),
            (3, 2, 1, 2, 1),
            (4, 3, 2, 3, 2),
            (5, 2, 1, 3, 1),
            (6, 3, 1, 2, 2),
            (8, 3, 2, 3, 2),
        ];
        for (trial, &(n, m1, m2, p1, p2)) in shapes.iter().enumerate() {
            let p = random_plant(&mut rng, n, m1, m2, p1, p2);
            let tight = hinfsyn(&p, &request(p2, m2, 1e-8)).unwrap_or_else(|e| panic!("trial {trial}: {e}"));
            let s = hinfsyn(&p, &request(p2, m2, 1e-4)).unwrap();
            let cl = p.lft(&s.controller).unwrap();
            assert!(cl.is_stable(), "trial {trial}: closed loop unstable");
            let norm = hinf_norm(&cl).unwrap().value;
            assert!(norm <= s.gamma * (1.0 + 1e-6), "trial {trial}: ‖T_zw‖ {norm} > γ {}", s.gamma);
            // γ within 1e-4 of the smallest feasible γ of a tight bisection
            assert!(
                s.gamma >= tight.gamma_lower && s.gamma <= tight.gamma * (1.0 + 1e-4),
                "trial {trial}: {} vs [{}, {}]",
                s.gamma,
                tight.gamma_lower,
                tight.gamma
            );
            // and nothing below the bracket is feasible
            let below = HinfRequest {
                gamma_range: Some((tight.gamma_lower * 0.99, tight.gamma_lower)),
                ..request(p2, m2, 1e-4)
            };
            if let Ok(b) = hinfsyn(&p, &below) {
                let cl = p.lft(&b.controller).unwrap();
                panic!(
                    "trial {trial}: γ below the optimum accepted: {} in [{}, {}], tight [{}, {}], steps {}, achieved {} stable {}",
                    b.gamma,
                    b.gamma_lower,
                    tight.gamma_lower,
                    tight.gamma_lower,
                    tight.gamma,
                    tight.steps,
                    b.achieved,
                    cl.is_stable()
                );
            }
            let tcl = p.lft(&tight.controller).unwrap();
            assert!(hinf_norm(&tcl).unwrap().value <= tight.gamma * (1.0 + 1e-6), "trial {trial}: tight");
        }
    }

    #[test]
    fn failed_assumptions_name_the_assumption_and_the_remedy() {
        let g = sp_plant();
        let w1 = tf("tf(0.6666666666666666, 10; 1, 0.001)");
        // no weight on KS and a strictly proper plant: D12 = 0
        let p = mixed_sensitivity(&g, Some(&w1), None, None).unwrap();
        let e = hinfsyn(&p, &request(1, 1, 1e-4)).unwrap_err().to_string();
        assert!(e.contains("D12") && e.contains("KS"), "{e}");
        // an integrator in the S weight: a pole on the axis
        let e = mixed_sensitivity(
            &g,
            Some(&tf("tf(1; 1, 0)")),
            Some(&StateSpace::gain(DMatrix::identity(1, 1), Domain::Continuous)),
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("not stable") && e.contains("−ε"), "{e}");
        // a weight of the wrong size
        let w2 = StateSpace::gain(DMatrix::identity(2, 2), Domain::Continuous);
        let e = mixed_sensitivity(&g, Some(&w1), Some(&w2), None).unwrap_err().to_string();
        assert!(e.contains("KS") && e.contains("2 input"), "{e}");
        // D21 = 0: a measurement without noise input
        let mut p = random_plant(&mut SeededRng::new(20, Stream::Study(32)), 3, 2, 1, 2, 1);
        p.d.view_mut((2, 0), (1, 2)).fill(0.0);
        let e = hinfsyn(&p, &request(1, 1, 1e-4)).unwrap_err().to_string();
        assert!(e.contains("D21"), "{e}");
        // an infeasible range
        let p = mixed_sensitivity(
            &g,
            Some(&w1),
            Some(&StateSpace::gain(DMatrix::identity(1, 1), Domain::Continuous)),
            None,
        )
        .unwrap();
        let r = HinfRequest { gamma_range: Some((0.5, 1.0)), ..request(1, 1, 1e-4) };
        let e = hinfsyn(&p, &r).unwrap_err().to_string();
        assert!(e.contains("not achievable") && e.contains("range"), "{e}");
        // no performance channel
        assert!(hinfsyn(&p, &request(3, 1, 1e-4)).unwrap_err().to_string().contains("performance channel"));
    }

    #[test]
    fn the_feasibility_test_accepts_an_exactly_zero_filter_riccati_solution() {
        // the thesis' hydraulics (discrete, 1 kHz) through Tustin with an S/KS design: Y∞ = 0
        // exactly (it comes out as ±1e-17) and must count as positive semidefinite, else every γ
        // between γ_opt and 1 looks infeasible (found on the fixture: γ stuck at 1)
        let g = StateSpace::read(std::path::Path::new("fixtures/hydraulics/plant.json")).unwrap();
        let g = g.d2c(crate::lti::Method::Tustin { prewarp_hz: None }).unwrap();
        let ws = tf("tf(0.5, 43.98; 1, 0.04398)");
        let ws = ws.append(&ws).unwrap();
        let wks = StateSpace::gain(DMatrix::identity(2, 2) * 0.05, Domain::Continuous);
        let p = mixed_sensitivity(&g, Some(&ws), Some(&wks), None).unwrap();
        let s = hinfsyn(&p, &request(2, 2, 1e-6)).unwrap();
        assert!(
            s.gamma < 0.6 && s.achieved <= s.gamma * (1.0 + 1e-6),
            "γ {} achieved {}",
            s.gamma,
            s.achieved
        );
        for gamma in [0.7, 0.8, 0.9, 0.95] {
            let r = HinfRequest { gamma_range: Some((gamma, gamma)), ..request(2, 2, 1e-4) };
            assert!(hinfsyn(&p, &r).is_ok(), "γ = {gamma} refused");
        }
    }
}
