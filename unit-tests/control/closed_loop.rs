//! Unit tests of [`frfkit::control::closed_loop`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::control::closed_loop::*;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::control::nyquist::{NyquistVerdict, Verdict, generalized_nyquist};
    use crate::control::{Controller, Evaluation, MimoController};
    use crate::frf::log_grid;
    use crate::lti::{Domain, StateSpace, default_names};
    use crate::rng::{SeededRng, Stream};

    /// Closed-loop state matrix of plant `p` with `u = K e`, `e = −y`, `K` the block-diagonal
    /// controller realisations between `T_u` and `T_y` (all strictly proper plants: D_p = 0).
    fn closed_loop_a(
        p: &StateSpace,
        ctrl: &[StateSpace],
        tu: &DMatrix<f64>,
        ty: &DMatrix<f64>,
    ) -> DMatrix<f64> {
        let nk: usize = ctrl.iter().map(|c| c.n_states()).sum();
        let n = p.n_states();
        let nl = ctrl.len();
        let (mut ak, mut bk, mut ck, mut dk) =
            (DMatrix::zeros(nk, nk), DMatrix::zeros(nk, nl), DMatrix::zeros(nl, nk), DMatrix::zeros(nl, nl));
        let mut o = 0;
        for (i, c) in ctrl.iter().enumerate() {
            let m = c.n_states();
            ak.view_mut((o, o), (m, m)).copy_from(&c.a);
            bk.view_mut((o, i), (m, 1)).copy_from(&c.b);
            ck.view_mut((i, o), (1, m)).copy_from(&c.c);
            dk[(i, i)] = c.d[(0, 0)];
            o += m;
        }
        // K: x_k' = A_k x_k + B_k T_y e, u = T_u (C_k x_k + D_k T_y e), e = −C x
        let bke = &bk * ty;
        let cku = tu * &ck;
        let dke = tu * &dk * ty;
        let mut a = DMatrix::zeros(n + nk, n + nk);
        a.view_mut((0, 0), (n, n)).copy_from(&(&p.a - &p.b * &dke * &p.c));
        a.view_mut((0, n), (n, nk)).copy_from(&(&p.b * &cku));
        a.view_mut((n, 0), (nk, n)).copy_from(&(-&bke * &p.c));
        a.view_mut((n, n), (nk, nk)).copy_from(&ak);
        a
    }

    fn rhp(a: &DMatrix<f64>) -> i64 {
        let p = StateSpace::new(
            a.clone(),
            DMatrix::zeros(a.nrows(), 1),
            DMatrix::zeros(1, a.nrows()),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        p.poles().iter().filter(|z| z.re > 0.0).count() as i64
    }

    fn verdict(p: &StateSpace, mc: &MimoController, freq: &[f64], unstable: usize) -> NyquistVerdict {
        let g = p.frequency_response(freq).unwrap();
        let det: Vec<C64> =
            g.iter().zip(freq).map(|(g, &f)| closed_loop(g, &mc.at(f).unwrap()).unwrap().det).collect();
        // P = P_plant + P_controller, as `Design::closed_loop` counts it
        generalized_nyquist(freq, &det, mc.integrators(), unstable + mc.unstable_poles()).unwrap()
    }

    /// A random 2×2 plant of order 4 with poles `poles`.
    fn plant(poles: &[f64], r: &mut SeededRng) -> StateSpace {
        let n = poles.len();
        let mut a = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(poles));
        // couple the modes a little (upper triangular: the poles stay)
        for i in 0..n {
            for j in i + 1..n {
                a[(i, j)] = 0.3 * r.normal();
            }
        }
        let b = DMatrix::from_fn(n, 2, |_, _| r.normal());
        let c = DMatrix::from_fn(2, n, |_, _| r.normal());
        StateSpace::new(
            a,
            b,
            c,
            DMatrix::zeros(2, 2),
            Domain::Continuous,
            default_names("u", 2),
            default_names("y", 2),
        )
        .unwrap()
    }

    #[test]
    fn generalized_nyquist_agrees_with_closed_loop_poles() {
        let mut r = SeededRng::new(8, Stream::Study(61));
        let freq = log_grid(1e-3, 1e4, 3000).unwrap();
        let (mut stable_seen, mut unstable_seen) = (0, 0);
        // [plant unstable][controller unstable]: cases that reached the comparison
        let mut combos = [[0usize; 2]; 2];
        for case in 0..72 {
            // stable plants (P = 0) and plants with one or two unstable poles; in every other
            // triple of cases the first loop's controller has an unstable pole (issue 37: it was
            // never counted)
            let unstable = case % 3;
            let unstable_controller = (case / 3) % 2 == 1;
            let mut poles = vec![-1.0, -3.0, -7.0, -12.0];
            for p in poles.iter_mut().take(unstable) {
                *p = -*p * 0.5;
            }
            let p = plant(&poles, &mut r);
            let tu = DMatrix::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.3 * r.normal() });
            let ty = DMatrix::identity(2, 2);
            // PI with roll-off in every other case (integrators, m = 2), static gains otherwise
            let gain = [
                (r.normal() * 2.0).exp() * r.normal().signum(),
                (r.normal() * 2.0).exp() * r.normal().signum(),
            ];
            let mut exprs: Vec<String> = gain
                .iter()
                .map(|g| {
                    if case % 2 == 0 { format!("{g} * pi(0.1) * lp1(30)") } else { format!("{g} * lp1(50)") }
                })
                .collect();
            if unstable_controller {
                let a = 0.2 + 2.0 * r.uniform();
                exprs[0] = format!("{} * tf({a};1,-{a})", exprs[0]);
            }
            let ctrls: Vec<Controller> = exprs.iter().map(|e| Controller::parse(e).unwrap()).collect();
            let ss: Vec<StateSpace> = ctrls.iter().map(|c| c.state_space().unwrap()).collect();
            let z = rhp(&closed_loop_a(&p, &ss, &tu, &ty));
            let mc = MimoController::new(
                ctrls.into_iter().map(|c| Some((c, Evaluation::Continuous))).collect(),
                tu.clone(),
                ty.clone(),
            )
            .unwrap();
            assert_eq!(mc.integrators(), if case % 2 == 0 { 2 } else { 0 });
            assert_eq!(mc.unstable_poles(), usize::from(unstable_controller));
            let v = verdict(&p, &mc, &freq, unstable);
            if v.warnings.iter().any(|w| w.contains("coarse") || w.contains("marginal")) {
                continue;
            }
            assert_eq!(v.closed_loop_unstable, z, "case {case}: {v:?}, exprs {exprs:?}");
            combos[usize::from(unstable > 0)][usize::from(unstable_controller)] += 1;
            if z == 0 {
                stable_seen += 1;
            } else {
                unstable_seen += 1;
            }
        }
        assert!(stable_seen >= 5 && unstable_seen >= 5, "{stable_seen} stable, {unstable_seen} unstable");
        assert!(combos.iter().flatten().all(|&n| n >= 4), "{combos:?}");
    }

    #[test]
    fn an_unstable_plant_is_stabilised_only_by_enough_gain() {
        // G = 1/(s − 1) with K = k/(s/100 + 1): closed loop s² + 99 s + 100(k − 1) → stable iff k > 1
        let p = crate::testutil::scalar(1.0, 1.0, 1.0, 0.0, Domain::Continuous);
        let freq = log_grid(1e-3, 1e4, 2000).unwrap();
        for (k, stable) in [(2.0, true), (0.5, false), (30.0, true)] {
            let c = Controller::parse(&format!("{k} * lp1({})", 100.0 / std::f64::consts::TAU)).unwrap();
            let ss = c.state_space().unwrap();
            let z = rhp(&closed_loop_a(&p, &[ss], &DMatrix::identity(1, 1), &DMatrix::identity(1, 1)));
            assert_eq!(z == 0, stable);
            let mc = MimoController::new(
                vec![Some((c, Evaluation::Continuous))],
                DMatrix::identity(1, 1),
                DMatrix::identity(1, 1),
            )
            .unwrap();
            let v = verdict(&p, &mc, &freq, 1);
            assert_eq!((v.stable, v.closed_loop_unstable), (stable, z), "k = {k}: {v:?}");
            assert_eq!(v.encirclements, if stable { 1 } else { 0 });
        }
    }

    #[test]
    fn a_coarse_grid_is_flagged() {
        let mut r = SeededRng::new(9, Stream::Study(61));
        let p = plant(&[-1.0, -3.0, -7.0, -12.0], &mut r);
        let c = Controller::parse("20 * lp2(1, 0.05)").unwrap();
        let mc = MimoController::new(
            vec![Some((c.clone(), Evaluation::Continuous)), Some((c, Evaluation::Continuous))],
            DMatrix::identity(2, 2),
            DMatrix::identity(2, 2),
        )
        .unwrap();
        let v = verdict(&p, &mc, &log_grid(0.01, 100.0, 12).unwrap(), 0);
        assert!(v.warnings.iter().any(|w| w.contains("too coarse")), "{v:?}");
        assert_eq!(v.verdict, Verdict::Inconclusive);
        assert!(
            !v.stable && v.headline().starts_with("inconclusive: the grid is too coarse"),
            "{}",
            v.headline()
        );
    }

    #[test]
    fn undeclared_plant_integrators_make_the_verdict_inconclusive_not_unstable() {
        // L = 30(s + 0.5)²/(s³(s/20 + 1)(s/50 + 1)): three integrators, closed loop stable
        // (Routh on s⁵/1000 + … : checked by the count with m = 3). Declared with fewer
        // integrators the count gives Z < 0, which no loop has: inconclusive, with the reason.
        let f = log_grid(1e-4, 1e3, 3000).unwrap();
        let det: Vec<C64> = f
            .iter()
            .map(|&f| {
                let s = C64::new(0.0, std::f64::consts::TAU * f);
                1.0 + 30.0 * (s + 0.5) * (s + 0.5) / (s * s * s * (s / 20.0 + 1.0) * (s / 50.0 + 1.0))
            })
            .collect();
        let right = generalized_nyquist(&f, &det, 3, 0).unwrap();
        assert_eq!(right.verdict, Verdict::Stable, "{right:?}");
        let mut negative = 0;
        for m in 0..3 {
            let v = generalized_nyquist(&f, &det, m, 0).unwrap();
            if v.closed_loop_unstable < 0 {
                negative += 1;
                assert_eq!(v.verdict, Verdict::Inconclusive, "{v:?}");
                assert!(v.headline().contains("Z < 0") && !v.stable, "{}", v.headline());
                assert!(v.warnings.iter().any(|w| w.contains("impossible")), "{:?}", v.warnings);
            } else {
                assert_ne!(v.verdict, Verdict::Stable, "m = {m}: {v:?}");
            }
        }
        assert!(negative > 0, "some undeclared count must give Z < 0");
    }

    #[test]
    fn closed_loop_matrices_satisfy_their_identities() {
        let mut r = SeededRng::new(10, Stream::Study(61));
        let g = DMatrix::from_fn(2, 3, |_, _| C64::new(r.normal(), r.normal()));
        let k = DMatrix::from_fn(3, 2, |_, _| C64::new(r.normal(), r.normal()));
        let cl = closed_loop(&g, &k).unwrap();
        let i2 = DMatrix::<C64>::identity(2, 2);
        assert!((&cl.s + &cl.t - &i2).norm() < 1e-12);
        // S G = G S_I with S_I = (I + K G)⁻¹
        let si = (DMatrix::<C64>::identity(3, 3) + &k * &g).try_inverse().unwrap();
        assert!((&cl.sg - &g * &si).norm() < 1e-12);
        assert!((cl.det - (i2 + &g * &k).determinant()).norm() < 1e-12);
        // the input side from the direct inverse: S_I, T_I = K G (I + K G)⁻¹, S_I + T_I = I,
        // and K S = S_I K (push-through)
        assert!((&cl.si - &si).norm() < 1e-12);
        assert!((&cl.ti - &k * &g * &si).norm() < 1e-12);
        assert!((&cl.ks - &si * &k).norm() < 1e-12);
        // a controller of the wrong shape is refused, not multiplied
        assert!(closed_loop(&g, &g).unwrap_err().to_string().contains("does not close the loop"));
    }
}
