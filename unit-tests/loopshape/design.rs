//! Unit tests of [`frfkit::loopshape::design`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::control::closed_loop;
pub(crate) use frfkit::control::nyquist::{self, NyquistVerdict};
pub(crate) use frfkit::control::{Design, MimoController};
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::Frf;
pub use frfkit::loopshape::design::*;
pub(crate) use frfkit::loopshape::margins::{self, Margins, WorstCase};
pub(crate) use frfkit::loopshape::slc;
pub(crate) use frfkit::numerics::linalg::sigma_max;
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub(crate) use nalgebra::DMatrix;
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    use super::*;
    use crate::control::Controller;
    use crate::frf::log_grid;
    use std::f64::consts::TAU;

    fn siso(freq: &[f64], g: impl Fn(C64) -> C64, std: Option<f64>) -> Frf {
        let resp: Vec<C64> = freq.iter().map(|&f| g(C64::new(0.0, TAU * f))).collect();
        let mut frf = Frf::new(vec!["u".into()], vec!["y".into()], freq.to_vec(), resp).unwrap();
        frf.std = std.map(|s| frf.response.iter().map(|v| s * v.norm()).collect());
        frf
    }

    fn one_loop(expr: &str) -> Design {
        Design::new(
            vec![Some(Controller::parse(expr).unwrap())],
            DMatrix::identity(1, 1),
            DMatrix::identity(1, 1),
            None,
            vec![],
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn margin_intervals_cover_the_true_margins() {
        // G = 10/((s + 1)(s + 5)), C = 1/s: the true margins are those of the noise-free FRF;
        // estimates G + 3 %·|G| noise, each with its sampled 90 % interval: the true phase margin
        // and ‖S‖∞ must be covered in about 90 % of the runs
        let freq = log_grid(0.01, 10.0, 150).unwrap();
        let g = |s: C64| 10.0 / ((s + 1.0) * (s + 5.0));
        let d = one_loop("int");
        let truth = d.analyse_loops(&[siso(&freq, g, None)]).unwrap().remove(0).margins.remove(0);
        let pm0 = truth.phase_margin.unwrap().phase_margin_deg;
        let ms0 = truth.ms.db;
        let top = *freq.last().unwrap();
        let l_top =
            g(C64::new(0.0, std::f64::consts::TAU * top)) / C64::new(0.0, std::f64::consts::TAU * top);
        let ms_top = -20.0 * (1.0 + l_top).norm().log10();
        let mut rng = SeededRng::new(3, Stream::Study(62));
        let runs = 200;
        let (mut cover_pm, mut cover_ms) = (0, 0);
        for run in 0..runs {
            let mut est = siso(&freq, g, Some(0.03));
            let std = est.std.clone().unwrap();
            for (v, s) in est.response.iter_mut().zip(&std) {
                *v += C64::new(rng.normal(), rng.normal()) * (s * std::f64::consts::FRAC_1_SQRT_2);
            }
            let iv = d.intervals(&est, 0, 200, 0.9, run).unwrap().unwrap();
            let p = iv.phase_margin_deg.unwrap();
            cover_pm += usize::from(p[0] <= pm0 && pm0 <= p[1]);
            cover_ms += usize::from(iv.ms_db[0] <= ms0 && ms0 <= iv.ms_db[1]);
            assert!(iv.without_gain_crossover == 0);
            // every interval holds its estimate, and ‖S‖∞'s never goes below what the top line
            // proves: there |L| ≈ 0.02, so |S| ≈ 0 dB within a few σ of the 3 % noise
            let m = d.analyse_loops(std::slice::from_ref(&est)).unwrap().remove(0).margins.remove(0);
            let pme = m.phase_margin.unwrap().phase_margin_deg;
            assert!(p[0] <= pme && pme <= p[1], "{p:?} vs {pme}");
            assert!(iv.ms_db[0] <= m.ms.db && m.ms.db <= iv.ms_db[1], "{:?} vs {}", iv.ms_db, m.ms.db);
            assert!(
                iv.ms_db[0] >= ms_top - 0.3,
                "‖S‖∞ interval {:?} below the top line's |S| {ms_top} dB",
                iv.ms_db
            );
        }
        let (cp, cm) = (cover_pm as f64 / runs as f64, cover_ms as f64 / runs as f64);
        // nominal 90 %; binomial sd at p = 0.9, n = 200 is 0.021: at least 85 %, at most ~3 sd above
        assert!((0.85..0.965).contains(&cp), "phase-margin coverage {cp}");
        assert!((0.85..0.965).contains(&cm), "‖S‖∞ coverage {cm}");
        assert!(d.intervals(&siso(&freq, g, None), 0, 10, 0.9, 0).unwrap().is_none());
    }

    #[test]
    fn loop_at_a_time_equals_slc_of_the_last_loop() {
        // 2×2: loop 2 closed first, loop 1 shaped on G_eq; loop 1's loop-at-a-time margins
        // (loop 2 closed) are the same numbers, loop 2's differ (loop 1 closed now)
        let freq = log_grid(0.01, 10.0, 200).unwrap();
        let g: Vec<DMatrix<C64>> = freq
            .iter()
            .map(|&f| {
                let s = C64::new(0.0, TAU * f);
                DMatrix::from_row_slice(
                    2,
                    2,
                    &[2.0 / (s + 1.0), 0.5 / (s + 2.0), 0.3 / (s + 3.0), 1.0 / (s + 0.5)],
                )
            })
            .collect();
        let frf =
            Frf::from_matrices(vec!["a".into(), "b".into()], vec!["x".into(), "y".into()], freq.clone(), &g)
                .unwrap();
        let d = Design::new(
            vec![
                Some(Controller::parse("3 * pi(0.2)").unwrap()),
                Some(Controller::parse("2 * pi(0.1)").unwrap()),
            ],
            DMatrix::identity(2, 2),
            DMatrix::identity(2, 2),
            None,
            vec![1],
            0.0,
        )
        .unwrap();
        let slc = d.analyse_loops(std::slice::from_ref(&frf)).unwrap();
        assert_eq!((slc[0].index, slc[1].index), (1, 0));
        assert_eq!(slc[1].closed_before, vec![1]);
        let lat = d.loop_at_a_time(std::slice::from_ref(&frf)).unwrap();
        assert_eq!(lat[0].margins[0], slc[1].margins[0]);
        assert_ne!(lat[1].margins[0], slc[0].margins[0]);
        // and the full closed loop is stable with S + T = I at every line
        let cl = d.closed_loop(&frf, 0, 0).unwrap();
        assert!(cl.nyquist.stable, "{:?}", cl.nyquist);
        assert!(cl.t.iter().all(|t| t.iter().all(|v| v.re.is_finite())));
    }

    #[test]
    fn per_loop_verdicts_follow_the_closed_loop_poles() {
        // SISO: 1 + k/(s + 1)³ has two RHP roots once k > 8 (Routh)
        let freq = log_grid(1e-3, 1e3, 3000).unwrap();
        for (k, z) in [(2.0, 0), (20.0, 2), (7.5, 0), (9.0, 2)] {
            let d = one_loop(&format!("{k}"));
            let frf = siso(&freq, |s| 1.0 / ((s + 1.0) * (s + 1.0) * (s + 1.0)), None);
            let an = d.analyse_loops(std::slice::from_ref(&frf)).unwrap();
            let v = d.loop_verdicts(&an, 0, 0).unwrap();
            let v = v[0][0].as_ref().unwrap();
            assert_eq!(v.closed_loop_unstable, z, "k = {k}: {v:?}");
        }
        // 2×2 SLC: the last loop's Z is the whole closed loop's, as det(I + L) counts it
        let freq = log_grid(1e-3, 1e3, 3000).unwrap();
        let g: Vec<DMatrix<C64>> = freq
            .iter()
            .map(|&f| {
                let s = C64::new(0.0, TAU * f);
                let lag = 1.0 / ((s / 20.0 + 1.0) * (s / 20.0 + 1.0));
                DMatrix::from_row_slice(
                    2,
                    2,
                    &[2.0 * lag / (s + 1.0), 0.5 / (s + 2.0), 0.3 / (s + 3.0), lag / (s + 0.5)],
                )
            })
            .collect();
        let frf =
            Frf::from_matrices(vec!["a".into(), "b".into()], vec!["x".into(), "y".into()], freq.clone(), &g)
                .unwrap();
        let mut unstable = 0;
        for gain in [1.0, 40.0, 400.0] {
            let d = Design::new(
                vec![
                    Some(Controller::parse(&format!("{gain} * pi(0.2)")).unwrap()),
                    Some(Controller::parse("2 * pi(0.1)").unwrap()),
                ],
                DMatrix::identity(2, 2),
                DMatrix::identity(2, 2),
                None,
                vec![1, 0],
                0.0,
            )
            .unwrap();
            let an = d.analyse_loops(std::slice::from_ref(&frf)).unwrap();
            let v = d.loop_verdicts(&an, 0, 0).unwrap();
            let last = v[1][0].as_ref().expect("P known: the plant is stable");
            let cl = d.closed_loop(&frf, 0, 0).unwrap();
            assert_eq!(
                last.closed_loop_unstable, cl.nyquist.closed_loop_unstable,
                "gain {gain}: {last:?} vs {:?}",
                cl.nyquist
            );
            unstable += usize::from(cl.nyquist.closed_loop_unstable > 0);
            // with an unstable plant the MIMO loops' P is unknown
            assert!(d.loop_verdicts(&an, 0, 1).unwrap()[0][0].is_none());
        }
        assert!(unstable >= 1, "no unstable case tested");
    }
}
