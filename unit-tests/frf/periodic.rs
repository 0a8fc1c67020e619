//! Unit tests of [`frfkit::frf::periodic`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::frf::periodic::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    //! Tests of the periodic estimators against exact FRFs of simulated systems.

    pub(crate) use super::*;
    pub(crate) use crate::lti::StateSpace;
    pub(crate) use crate::signal::multisine::{schroeder_phases_for, synthesize};
    pub(crate) use crate::sim::{SimConfig, Start, simulate};
    pub(crate) use crate::testutil::second_order;

    fn hydraulics() -> (StateSpace, StateSpace) {
        (crate::testutil::hydraulics(), crate::testutil::hydraulic_pi())
    }

    /// One period of a Schroeder multisine at harmonics `ks`, unit peak.
    fn multisine(n: usize, ks: &[usize]) -> Vec<f64> {
        let a = vec![1.0; ks.len()];
        let x = synthesize(n, ks, &a, &schroeder_phases_for(&a));
        let peak = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        x.iter().map(|v| v / peak).collect()
    }

    /// Run rows (channels given as columns) through a collector, with 3 noise bins a side
    /// (fewer when there are few periods).
    fn collect(cols: &[&[f64]], n: usize, ks: &[usize], transient: usize) -> PeriodSpectra {
        let kept = cols[0].len() / n - transient;
        let mut c = PeriodCollector::new(n, ks, cols.len(), transient, 3);
        c.set_kept_periods(kept);
        let mut row = vec![0.0; cols.len()];
        for i in 0..cols[0].len() {
            for (r, col) in row.iter_mut().zip(cols) {
                *r = col[i];
            }
            c.push(&row);
        }
        c.finish().unwrap()
    }

    fn names(ks: &[usize], res: f64) -> Vec<String> {
        ks.iter().map(|&k| format!("{} Hz", k as f64 * res)).collect()
    }

    /// SISO open loop, §3.9.1 plant: returns the spectra (y, u) of one noisy experiment.
    fn siso_experiment(seed: u64, noise_y: f64, noise_u: f64, periods: usize) -> (PeriodSpectra, Vec<usize>) {
        let g = second_order();
        let n = 500;
        let ks: Vec<usize> = vec![1, 2, 3, 5, 7, 9, 13, 19, 25, 30, 50, 100, 200];
        let s = multisine(n, &ks);
        let r: Vec<f64> = (0..(periods + 1) * n).map(|i| s[i % n]).collect();
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.output_noise_std = vec![noise_y];
        cfg.input_noise_std = vec![noise_u];
        cfg.seed = seed;
        let out = simulate(&g, None, &[r], &cfg).unwrap();
        (collect(&[&out.y[0], &out.u[0]], n, &ks, 1), ks)
    }

    /// 2×2 hydraulic closed loop, identity directions, periodic start: spectra (y, u, r).
    /// The period is the thesis' 10 s: much longer than the loop's slowest time constant
    /// (0.26 s), so the leakage of the noise-driven response per period stays small.
    fn closed_loop_experiments(seed: u64, noise: f64, periods: usize) -> (Vec<PeriodSpectra>, Vec<usize>) {
        let (g, c) = hydraulics();
        let n = 10_000;
        let ks: Vec<usize> = (1..=15).chain((20..=150).step_by(10)).collect();
        let s = multisine(n, &ks);
        let mut cfg = SimConfig::noise_free(2, 2);
        cfg.output_noise_std = vec![noise, noise];
        cfg.start = Start::Periodic { period: n };
        let exps = (0..2)
            .map(|e| {
                cfg.seed = seed * 2 + e as u64;
                let refs: Vec<Vec<f64>> = (0..2)
                    .map(|ch| (0..periods * n).map(|i| if ch == e { s[i % n] } else { 0.0 }).collect())
                    .collect();
                let out = simulate(&g, Some(&c), &refs, &cfg).unwrap();
                collect(&[&out.y[0], &out.y[1], &out.u[0], &out.u[1], &refs[0], &refs[1]], n, &ks, 0)
            })
            .collect();
        (exps, ks)
    }

    fn g_true_siso(ks: &[usize]) -> Vec<C64> {
        let g = second_order();
        ks.iter().map(|&k| g.eval_at(g.domain.point(k as f64 * 0.1)).unwrap()[(0, 0)]).collect()
    }

    type Responses = Vec<DMatrix<C64>>;
    /// One Monte-Carlo run: estimates, reported std and disc radius per line.
    type Run = (Vec<DMatrix<C64>>, Vec<DMatrix<f64>>, Vec<DMatrix<f64>>);

    fn hyd_true(ks: &[usize]) -> (Responses, Responses, Responses) {
        let (g, c) = hydraulics();
        let mut gs = Vec::new();
        let mut ts = Vec::new();
        let mut cs = Vec::new();
        for &k in ks {
            let f = k as f64 * 0.1;
            let gm = g.eval_at(g.domain.point(f)).unwrap();
            let cm = c.eval_at(c.domain.point(f)).unwrap();
            let gc = &gm * &cm;
            let s_inv = (DMatrix::<C64>::identity(2, 2) + &gc).try_inverse().unwrap();
            ts.push(&gc * &s_inv);
            cs.push(&cm * &s_inv);
            gs.push(gm);
            let _ = &cs;
        }
        (gs, ts, cs)
    }

    fn rel(a: &DMatrix<C64>, b: &DMatrix<C64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn noise_free_siso_and_closed_loop_estimates_are_exact() {
        let (spec, ks) = siso_experiment(0, 0.0, 0.0, 3);
        let est = estimate(
            &[spec],
            Channels { ny: 1, nu: 1, nr: 0 },
            &Method::Direct,
            &names(&ks, 0.1),
            &Options::default(),
        )
        .unwrap();
        for (g, t) in est.g.value.iter().zip(g_true_siso(&ks)) {
            assert!((g[(0, 0)] - t).norm() < 1e-9 * t.norm());
        }
        let (exps, ks) = closed_loop_experiments(0, 0.0, 2);
        let (gt, tt, cst) = hyd_true(&ks);
        let ch = Channels { ny: 2, nu: 2, nr: 2 };
        let nm = names(&ks, 0.1);
        let ind = estimate(&exps, ch, &Method::Indirect, &nm, &Options::default()).unwrap();
        let dir = estimate(&exps, ch, &Method::Direct, &nm, &Options::default()).unwrap();
        let (_, c) = hydraulics();
        let cl: Vec<DMatrix<C64>> =
            ks.iter().map(|&k| c.eval_at(c.domain.point(k as f64 * 0.1)).unwrap()).collect();
        let ctl = estimate(&exps, ch, &Method::Controller(cl), &nm, &Options::default()).unwrap();
        for l in 0..ks.len() {
            assert!(rel(&ind.g.value[l], &gt[l]) < 1e-9, "indirect G line {l}");
            assert!(rel(&dir.g.value[l], &gt[l]) < 1e-9, "direct G line {l}");
            assert!(rel(&ctl.g.value[l], &gt[l]) < 1e-9, "controller G line {l}");
            assert!(rel(&ind.t.as_ref().unwrap().value[l], &tt[l]) < 1e-9, "T line {l}");
            assert!(rel(&ind.cs.as_ref().unwrap().value[l], &cst[l]) < 1e-9, "CS line {l}");
            // noise-free: the reported std is zero to rounding
            assert!(ind.g.std[l].max() < 1e-9 * gt[l].norm());
        }
    }

    #[test]
    fn elementwise_direct_method_is_biased_in_closed_loop() {
        // eqs. (4.9)–(4.10): y1/u1 = G11 + G12·u2/u1, and u2 ≠ 0 when only r1 is excited
        let (exps, ks) = closed_loop_experiments(0, 0.0, 2);
        let (gt, _, _) = hyd_true(&ks);
        let est = estimate(
            &exps,
            Channels { ny: 2, nu: 2, nr: 2 },
            &Method::DirectElementwise,
            &names(&ks, 0.1),
            &Options::default(),
        )
        .unwrap();
        let worst = (0..ks.len()).map(|l| rel(&est.g.value[l], &gt[l])).fold(0.0, f64::max);
        assert!(worst > 0.01, "element-wise direct error only {worst}");
    }

    /// Monte-Carlo check of the reported std and of the coverage of the p = 0.95 discs.
    fn monte_carlo(runs: &[Run], truth: &[DMatrix<C64>]) -> (f64, f64) {
        let (mut hits, mut cases) = (0usize, 0usize);
        let mut worst_ratio: f64 = 0.0;
        let (rows, cols) = truth[0].shape();
        for (l, truth_l) in truth.iter().enumerate() {
            for i in 0..rows {
                for j in 0..cols {
                    let mse = runs.iter().map(|r| (r.0[l][(i, j)] - truth_l[(i, j)]).norm_sqr()).sum::<f64>()
                        / runs.len() as f64;
                    let reported =
                        runs.iter().map(|r| r.1[l][(i, j)].powi(2)).sum::<f64>() / runs.len() as f64;
                    worst_ratio = worst_ratio.max((reported.sqrt() / mse.sqrt() - 1.0).abs());
                    for r in runs {
                        cases += 1;
                        if (r.0[l][(i, j)] - truth_l[(i, j)]).norm() <= r.2[l][(i, j)] {
                            hits += 1;
                        }
                    }
                }
            }
        }
        eprintln!(
            "Monte Carlo: worst |reported std / spread − 1| = {worst_ratio:.3}, coverage {:.4} over {cases} cases",
            hits as f64 / cases as f64
        );
        (worst_ratio, hits as f64 / cases as f64)
    }

    #[test]
    fn siso_std_and_confidence_match_monte_carlo() {
        let mut runs = Vec::new();
        let mut ks = Vec::new();
        for seed in 0..200 {
            let (spec, k) = siso_experiment(seed + 1, 2e-4, 5e-3, 6);
            let est = estimate(
                &[spec],
                Channels { ny: 1, nu: 1, nr: 0 },
                &Method::Direct,
                &names(&k, 0.1),
                &Options::default(),
            )
            .unwrap();
            runs.push((est.g.value, est.g.std, est.g.radius));
            ks = k;
        }
        let truth: Vec<DMatrix<C64>> =
            g_true_siso(&ks).into_iter().map(|v| DMatrix::from_element(1, 1, v)).collect();
        let (ratio, coverage) = monte_carlo(&runs, &truth);
        assert!(ratio < 0.15, "reported std off by {:.1} % from the Monte-Carlo spread", 100.0 * ratio);
        assert!((0.92..=0.98).contains(&coverage), "coverage {coverage}");
    }

    #[test]
    fn closed_loop_std_and_confidence_match_monte_carlo() {
        let mut runs_g = Vec::new();
        let mut runs_t = Vec::new();
        let mut ks = Vec::new();
        for seed in 0..200 {
            let (exps, k) = closed_loop_experiments(seed + 1, 0.02, 4);
            let est = estimate(
                &exps,
                Channels { ny: 2, nu: 2, nr: 2 },
                &Method::Indirect,
                &names(&k, 0.1),
                &Options::default(),
            )
            .unwrap();
            let t = est.t.unwrap();
            runs_g.push((est.g.value, est.g.std, est.g.radius));
            runs_t.push((t.value, t.std, t.radius));
            ks = k;
        }
        let (gt, tt, _) = hyd_true(&ks);
        let (ratio, coverage) = monte_carlo(&runs_g, &gt);
        assert!(ratio < 0.15, "G: reported std off by {:.1} %", 100.0 * ratio);
        assert!((0.92..=0.98).contains(&coverage), "G coverage {coverage}");
        let (ratio, coverage) = monte_carlo(&runs_t, &tt);
        assert!(ratio < 0.15, "T: reported std off by {:.1} %", 100.0 * ratio);
        assert!((0.92..=0.98).contains(&coverage), "T coverage {coverage}");
    }

    #[test]
    fn noise_bins_equal_the_full_record_dft_between_the_lines() {
        // oracle: the naive DFT of the whole kept record (P·N samples) at bins kP ± d
        let (n, p, skip) = (40usize, 5usize, 1usize);
        let x: Vec<f64> = (0..(p + skip) * n)
            .map(|i| ((i * 7919) % 97) as f64 / 48.0 - 1.0 + (i as f64 * 0.13).sin())
            .collect();
        let ks = [1usize, 3, 7, 19];
        let mut c = PeriodCollector::new(n, &ks, 1, skip, 2);
        c.set_kept_periods(p);
        for v in &x {
            c.push(&[*v]);
        }
        let spec = c.finish().unwrap();
        let kept = &x[skip * n..];
        let full = crate::spectral::dft_naive(kept);
        let scale = 1.0 / (p as f64).sqrt(); // full-record DFT (1/√(PN)) → scale of the period mean
        for (l, &k) in ks.iter().enumerate() {
            for (j, d) in [1i64, 2, -1, -2].iter().enumerate() {
                let bin = (k as i64 * p as i64 + d) as usize;
                let expect = full[bin] * scale;
                assert!((spec.noise_bin(0, l, j) - expect).norm() < 1e-12, "k={k} d={d}");
            }
            // and the mean at the line is the full-record bin kP
            assert!((spec.mean(0, l) - full[k * p] * scale).norm() < 1e-12);
        }
    }

    #[test]
    fn period_spread_overestimates_loop_noise_that_noise_bins_get_right() {
        // closed loop, 16 periods: at the lowest line the loop filters the fed-back noise, and
        // the period-boundary transients inflate the spread over periods (see module docs)
        let (mut periods, mut bins) = (Vec::new(), Vec::new());
        let mut ks = Vec::new();
        for seed in 0..60 {
            let (exps, k) = closed_loop_experiments(seed + 1, 0.02, 16);
            let ch = Channels { ny: 2, nu: 2, nr: 2 };
            for (how, runs) in [(NoiseEstimate::Periods, &mut periods), (NoiseEstimate::Bins, &mut bins)] {
                let opts = Options { noise: how, ..Options::default() };
                let t = estimate(&exps, ch, &Method::Indirect, &names(&k, 0.1), &opts).unwrap().t.unwrap();
                runs.push((t.value, t.std, t.radius));
            }
            ks = k;
        }
        let (_, tt, _) = hyd_true(&ks);
        let first = |runs: &Vec<Run>| {
            let mse = runs.iter().map(|r| (r.0[0][(0, 0)] - tt[0][(0, 0)]).norm_sqr()).sum::<f64>()
                / runs.len() as f64;
            let rep = runs.iter().map(|r| r.1[0][(0, 0)].powi(2)).sum::<f64>() / runs.len() as f64;
            (rep / mse).sqrt()
        };
        let (rp, rb) = (first(&periods), first(&bins));
        assert!(rp > 1.4, "period spread should overestimate at 0.1 Hz: ratio {rp}");
        assert!((rb - 1.0).abs() < 0.25, "noise bins: ratio {rb}");
    }

    #[test]
    fn transient_removal_recovers_g_from_a_record_that_starts_from_rest() {
        // 4 periods of 10 s from rest, nothing discarded: the transient of the first period
        // biases the plain average; the polynomial fit over the noise bins removes it
        let g = second_order();
        let n = 500;
        let ks: Vec<usize> = vec![1, 2, 3, 5, 7, 9, 13, 19, 25, 30, 50, 100];
        let s = multisine(n, &ks);
        let r: Vec<f64> = (0..4 * n).map(|i| s[i % n]).collect();
        let out = simulate(&g, None, &[r], &SimConfig::noise_free(1, 1)).unwrap();
        let spec = collect(&[&out.y[0], &out.u[0]], n, &ks, 0);
        let truth = g_true_siso(&ks);
        let ch = Channels { ny: 1, nu: 1, nr: 0 };
        let nm = names(&ks, 0.1);
        let plain =
            estimate(std::slice::from_ref(&spec), ch, &Method::Direct, &nm, &Options::default()).unwrap();
        let fixed = spec.with_transient_removed(2).unwrap();
        let corrected = estimate(&[fixed], ch, &Method::Direct, &nm, &Options::default()).unwrap();
        let err = |e: &Estimate| {
            e.g.value.iter().zip(&truth).map(|(g, t)| (g[(0, 0)] - t).norm() / t.norm()).fold(0.0, f64::max)
        };
        let (ep, ec) = (err(&plain), err(&corrected));
        assert!(ep > 1e-3, "plain average biased by the transient: {ep}");
        assert!(ec < ep / 50.0, "transient removed: {ec} vs {ep}");
        assert!(spec.with_transient_removed(5).is_err(), "degree 5 needs more than 6 bins");
        eprintln!("transient from rest: plain max error {ep:.2e}, transient removed {ec:.2e}");
        // noisy, 200 seeds: the reported std (inflated by 1 + h, 3 dof) covers the errors
        let mut runs = Vec::new();
        for seed in 0..200 {
            let mut cfg = SimConfig::noise_free(1, 1);
            cfg.output_noise_std = vec![2e-4];
            cfg.seed = seed + 1;
            let r: Vec<f64> = (0..4 * n).map(|i| s[i % n]).collect();
            let out = simulate(&g, None, &[r], &cfg).unwrap();
            let spec = collect(&[&out.y[0], &out.u[0]], n, &ks, 0).with_transient_removed(2).unwrap();
            let est = estimate(&[spec], ch, &Method::Direct, &nm, &Options::default()).unwrap();
            runs.push((est.g.value, est.g.std, est.g.radius));
        }
        let truth_m: Vec<DMatrix<C64>> = truth.iter().map(|v| DMatrix::from_element(1, 1, *v)).collect();
        let (ratio, coverage) = monte_carlo(&runs, &truth_m);
        assert!(ratio < 0.2, "std off by {ratio}");
        assert!((0.92..=0.98).contains(&coverage), "coverage {coverage}");
    }

    #[test]
    fn robust_method_separates_nonlinear_distortion_from_noise() {
        use crate::signal::multisine::random_phases;
        let g = second_order();
        let n = 500;
        let ks: Vec<usize> = (1..=60).collect(); // 0.1 .. 6 Hz, every bin
        let nm = names(&ks, 0.1);
        let ch = Channels { ny: 1, nu: 1, nr: 0 };
        let run = |cubic: f64| -> Robust {
            let parts: Vec<Estimate> = (0..8u64)
                .map(|m| {
                    let a = vec![1.0; ks.len()];
                    let x = synthesize(n, &ks, &a, &random_phases(ks.len(), 100 + m));
                    let peak = x.iter().fold(0.0f64, |q, v| q.max(v.abs()));
                    let r: Vec<f64> = (0..5 * n).map(|i| 20.0 * x[i % n] / peak).collect();
                    let mut cfg = SimConfig::noise_free(1, 1);
                    cfg.output_noise_std = vec![1e-4];
                    cfg.output_cubic = vec![cubic];
                    cfg.seed = m;
                    let out = simulate(&g, None, &[r], &cfg).unwrap();
                    let spec = collect(&[&out.y[0], &out.u[0]], n, &ks, 1);
                    estimate(&[spec], ch, &Method::Direct, &nm, &Options::default()).unwrap()
                })
                .collect();
            robust(&parts, 0.95).unwrap()
        };
        let ratios = |r: &Robust| -> Vec<f64> {
            r.nonlinear_std.iter().zip(&r.noise_std).map(|(a, b)| a[(0, 0)] / b[(0, 0)]).collect()
        };
        // linear plant: the spread over realisations is noise only, so total/noise variance
        // averages 1 (each line's ratio is F-distributed with 14 and 48 dof: the mean of 60
        // lines has sd ≈ 0.06)
        let lin = run(0.0);
        let var_ratio: f64 =
            lin.bla.std.iter().zip(&lin.noise_std).map(|(t, n)| (t[(0, 0)] / n[(0, 0)]).powi(2)).sum::<f64>()
                / ks.len() as f64;
        assert!((0.8..1.25).contains(&var_ratio), "linear plant: total/noise variance {var_ratio}");
        let linear = ratios(&lin);
        let above = linear.iter().filter(|x| **x > 1.0).count() as f64 / linear.len() as f64;
        let mut cubic = ratios(&run(2.0));
        cubic.sort_by(f64::total_cmp);
        let median = cubic[cubic.len() / 2];
        assert!(median > 3.0, "cubic plant: nonlinear std / noise std median {median}");
        eprintln!(
            "robust method: linear plant total/noise variance {var_ratio:.2}, NL>noise at {:.0} % of lines; cubic median NL/noise {median:.1}",
            100.0 * above
        );
    }

    #[test]
    fn record_length_and_period_count_are_checked() {
        let mut c = PeriodCollector::new(10, &[1], 1, 1, 0);
        for _ in 0..25 {
            c.push(&[1.0]);
        }
        let e = c.finish().unwrap_err().to_string();
        assert!(
            e.contains(
                "25 samples are not a whole number of periods of 10 samples (2 periods and 5 samples)"
            ),
            "{e}"
        );
        let mut c = PeriodCollector::new(10, &[1], 1, 1, 0);
        for _ in 0..10 {
            c.push(&[1.0]);
        }
        let e = c.finish().unwrap_err().to_string();
        assert!(e.contains("1 transient period(s) to discard: none remains"), "{e}");
    }

    #[test]
    fn singular_lines_are_named_or_dropped() {
        let (spec, ks) = siso_experiment(0, 1e-3, 0.0, 3);
        // an unexcited bin among the lines: 4 is not in the multisine
        let mut with_hole = ks.clone();
        with_hole.insert(3, 4);
        let (g, n) = (second_order(), 500);
        let s = multisine(n, &ks);
        let r: Vec<f64> = (0..4 * n).map(|i| s[i % n]).collect();
        let out = simulate(&g, None, &[r], &SimConfig::noise_free(1, 1)).unwrap();
        let spec2 = collect(&[&out.y[0], &out.u[0]], n, &with_hole, 1);
        let nm = names(&with_hole, 0.1);
        let e = estimate(
            std::slice::from_ref(&spec2),
            Channels { ny: 1, nu: 1, nr: 0 },
            &Method::Direct,
            &nm,
            &Options::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("line 0.4 Hz: no plant input excitation"), "{e}");
        let opts = Options { drop_singular: true, ..Options::default() };
        let est = estimate(&[spec2], Channels { ny: 1, nu: 1, nr: 0 }, &Method::Direct, &nm, &opts).unwrap();
        assert_eq!(est.dropped.len(), 1);
        assert_eq!(est.kept.len(), ks.len());
        let _ = spec;
    }

    /// One period of `(y, u)` at the odd lines `ks`, with the noise from the even bins next to
    /// them (what `estimate-frf` does for a one-period record).
    fn one_period(y: &[f64], u: &[f64], n: usize, ks: &[usize], d: usize) -> PeriodSpectra {
        let top = (n - 1) / 2;
        let even: Vec<usize> = (1..=top).filter(|k| k % 2 == 0).collect();
        let bins: Vec<usize> = ks.iter().chain(&even).copied().collect();
        let mut c = PeriodCollector::new(n, &bins, 2, 0, 0);
        for (a, b) in y.iter().zip(u) {
            c.push(&[*a, *b]);
        }
        let all = c.finish().unwrap();
        let lines = all.select(&(0..ks.len()).collect::<Vec<_>>());
        let aux = all.select(&(ks.len()..bins.len()).collect::<Vec<_>>());
        lines.with_neighbour_noise(ks, &aux, &even, 2 * d).unwrap()
    }

    /// Periodic steady state of the §3.9.1 plant driven by `r` (one period of `n` samples).
    fn steady_period(r: &[f64], noise_y: f64, noise_u: f64, cubic: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.output_noise_std = vec![noise_y];
        cfg.input_noise_std = vec![noise_u];
        cfg.output_cubic = vec![cubic];
        cfg.seed = seed;
        let n = r.len();
        if cubic == 0.0 {
            cfg.start = Start::Periodic { period: n };
            let out = simulate(&second_order(), None, &[r.to_vec()], &cfg).unwrap();
            return (out.y[0].clone(), out.u[0].clone());
        }
        // the periodic start is for linear loops: settle for 8 periods (the slowest pole decays
        // by e^{-40} in them), keep the last
        let long: Vec<f64> = (0..9 * n).map(|i| r[i % n]).collect();
        let out = simulate(&second_order(), None, &[long], &cfg).unwrap();
        (out.y[0][8 * n..].to_vec(), out.u[0][8 * n..].to_vec())
    }

    #[test]
    fn one_period_std_and_discs_have_their_nominal_coverage() {
        // 400 one-period records of an odd multisine in steady state, noise on input and output:
        // the noise from the 6 even bins next to each line (6 complex dof) must give std and
        // 95 % discs that cover the true G at their nominal rates
        let n = 500;
        let ks: Vec<usize> = (1..=99).step_by(2).collect();
        let r = multisine(n, &ks);
        let truth = g_true_siso(&ks);
        let ch = Channels { ny: 1, nu: 1, nr: 0 };
        let nm = names(&ks, 0.1);
        let (mut in_disc, mut in_std, mut total, mut z2) = (0usize, 0usize, 0usize, 0.0);
        for seed in 0..400u64 {
            let (y, u) = steady_period(&r, 2e-3, 5e-4, 0.0, seed);
            let spec = one_period(&y, &u, n, &ks, 3);
            assert_eq!(spec.noise_dof(), 6.0);
            let est = estimate(&[spec], ch, &Method::Direct, &nm, &Options::default()).unwrap();
            for (l, g) in truth.iter().enumerate() {
                let e = (est.g.value[l][(0, 0)] - g).norm();
                let sd = est.g.std[l][(0, 0)];
                in_disc += (e <= est.g.radius[l][(0, 0)]) as usize;
                in_std += (e <= sd) as usize;
                total += 1;
                z2 += e * e / (sd * sd);
            }
        }
        let disc = in_disc as f64 / total as f64;
        let std = in_std as f64 / total as f64;
        // |e|²/σ̂² ~ F(2, 2ν): P(|e| ≤ σ̂) = 1 − (1 + 1/ν)^(−ν) = 0.6034 for ν = 6
        let nominal_std = 1.0 - (1.0 + 1.0 / 6.0f64).powf(-6.0);
        eprintln!(
            "one period: disc coverage {disc:.4} (0.95), std coverage {std:.4} ({nominal_std:.4}), mean |e|²/σ̂² {:.3} (ν/(ν−1) = 1.2)",
            z2 / total as f64
        );
        assert!((disc - 0.95).abs() < 0.03 * 0.95, "95 % disc coverage {disc}");
        assert!((std - nominal_std).abs() < 0.03 * nominal_std, "std coverage {std} vs {nominal_std}");
    }

    #[test]
    fn one_period_smooth_leakage_flags_a_record_from_rest_and_not_a_steady_one() {
        let n = 500;
        let ks: Vec<usize> = (1..=99).step_by(2).collect();
        let r = multisine(n, &ks);
        let mut false_alarms = 0;
        for seed in 0..50u64 {
            let (y, u) = steady_period(&r, 2e-3, 0.0, 0.0, seed);
            let (f, d1, d2, _) = one_period(&y, &u, n, &ks, 3).smooth_leakage(0).unwrap();
            // the pooled F has mean d2/(d2 − 1) ≈ 1 under steady state
            false_alarms += (f > (3.09 * (1.0 / d1 + 1.0 / d2).sqrt()).exp()) as usize;
        }
        assert!(false_alarms <= 2, "{false_alarms} of 50 steady records flagged");
        // the same period simulated from rest: the transient leaks into the even bins
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.output_noise_std = vec![1e-5];
        let out = simulate(&second_order(), None, std::slice::from_ref(&r), &cfg).unwrap();
        let (f, _, _, _) = one_period(&out.y[0], &out.u[0], n, &ks, 3).smooth_leakage(0).unwrap();
        assert!(f > 10.0, "from rest: F = {f}");
        // and the degree-1 transient fit then recovers G better than leaving it
        let truth = g_true_siso(&ks);
        let ch = Channels { ny: 1, nu: 1, nr: 0 };
        let nm = names(&ks, 0.1);
        let spec = one_period(&out.y[0], &out.u[0], n, &ks, 3);
        let raw =
            estimate(std::slice::from_ref(&spec), ch, &Method::Direct, &nm, &Options::default()).unwrap();
        let fixed = estimate(
            &[spec.with_transient_removed(1).unwrap()],
            ch,
            &Method::Direct,
            &nm,
            &Options::default(),
        )
        .unwrap();
        let err = |e: &Estimate| {
            truth
                .iter()
                .enumerate()
                .map(|(l, g)| (e.g.value[l][(0, 0)] - g).norm() / g.norm())
                .fold(0.0, f64::max)
        };
        assert!(err(&fixed) < 0.2 * err(&raw), "transient fit: {} vs {}", err(&fixed), err(&raw));
    }

    #[test]
    fn robust_method_on_one_period_realisations_separates_noise_and_nonlinear_variance() {
        // M = 10 random-phase odd multisines, one steady period each, through the plant with a
        // static cubic on the output (odd: its distortion falls on odd bins only, so the even
        // noise bins see noise alone)
        use crate::signal::multisine::random_phases;
        let n = 500;
        let ks: Vec<usize> = (1..=99).step_by(2).collect();
        let nm = names(&ks, 0.1);
        let ch = Channels { ny: 1, nu: 1, nr: 0 };
        let m = 10u64;
        let run = |cubic: f64, noise: f64, seed: u64| -> Robust {
            let parts: Vec<Estimate> = (0..m)
                .map(|k| {
                    let a = vec![1.0; ks.len()];
                    let x = synthesize(n, &ks, &a, &random_phases(ks.len(), 1000 * seed + k));
                    let peak = x.iter().fold(0.0f64, |q, v| q.max(v.abs()));
                    let r: Vec<f64> = x.iter().map(|v| 20.0 * v / peak).collect();
                    let (y, u) = steady_period(&r, noise, 0.0, cubic, 7 * seed + k);
                    estimate(&[one_period(&y, &u, n, &ks, 3)], ch, &Method::Direct, &nm, &Options::default())
                        .unwrap()
                })
                .collect();
            robust(&parts, 0.95).unwrap()
        };
        let mean_sq = |v: &[DMatrix<f64>]| v.iter().map(|s| s[(0, 0)].powi(2)).sum::<f64>() / v.len() as f64;
        // noise only: total variance ≈ noise variance (60 lines, each F(18, 120)-like)
        let lin = run(0.0, 2e-4, 1);
        let ratio = mean_sq(&lin.bla.std) / mean_sq(&lin.noise_std);
        assert!((0.8..1.25).contains(&ratio), "noise only: total/noise variance {ratio}");
        // cubic, no noise: the spread over realisations is the nonlinear variance alone
        let nl_truth = mean_sq(&run(2.0, 0.0, 2).bla.std);
        let cubic = run(2.0, 2e-4, 2);
        let nl = mean_sq(&cubic.nonlinear_std);
        let noise = mean_sq(&cubic.noise_std);
        eprintln!(
            "one-period robust: noise-only total/noise {ratio:.3}; cubic NL var {nl:.3e} (noise-free spread {nl_truth:.3e}), noise var {noise:.3e} (noise-only run {:.3e})",
            mean_sq(&lin.noise_std)
        );
        assert!(nl > 10.0 * noise, "cubic: nonlinear {nl:.3e} vs noise {noise:.3e}");
        assert!(
            (nl / nl_truth - 1.0).abs() < 0.25,
            "nonlinear variance {nl:.3e} vs noise-free spread {nl_truth:.3e}"
        );
        // the noise estimate is not inflated by the odd distortion
        let noise_lin = mean_sq(&lin.noise_std);
        assert!(
            (noise / noise_lin - 1.0).abs() < 0.25,
            "noise variance with cubic {noise:.3e} vs without {noise_lin:.3e}"
        );
    }

    #[test]
    fn indirect_estimate_of_a_single_input_loop_with_three_outputs_is_exact() {
        // issue 36: a shaker test — one reference, one measured (fed-back) input, three responses —
        // was refused as "not a square loop"; G = T·CS⁻¹ needs only CS square. The loop: the
        // §3.9.1 plant (ZOH, 50 Hz) under the discrete PI-like controller u = 0.5(r − y) + x,
        // x⁺ = x + 0.02(r − y); two more outputs from u through known filters, all in periodic
        // steady state: G = [G₁; G₂; G₃] within 1e-9 of the truth at every line
        let g1 = second_order();
        let dt = crate::lti::Domain::Discrete { dt: 0.02 };
        let c = crate::testutil::scalar(1.0, 0.02, 1.0, 0.5, dt);
        let g2 = crate::testutil::scalar(0.9, 1.0, 0.3, 0.0, dt);
        let g3 = crate::testutil::scalar(-0.5, 2.0, 1.0, 0.1, dt);
        let n = 500;
        let ks: Vec<usize> = vec![1, 2, 3, 5, 7, 9, 13, 19, 25, 30, 50, 100, 200];
        let s = multisine(n, &ks);
        let r: Vec<f64> = (0..3 * n).map(|i| s[i % n]).collect();
        let mut cfg = SimConfig::noise_free(1, 1);
        cfg.start = Start::Periodic { period: n };
        let out = simulate(&g1, Some(&c), std::slice::from_ref(&r), &cfg).unwrap();
        let u = &out.u[0];
        let y2 = simulate(&g2, None, std::slice::from_ref(u), &cfg).unwrap().y[0].clone();
        let y3 = simulate(&g3, None, std::slice::from_ref(u), &cfg).unwrap().y[0].clone();
        let spec = collect(&[&out.y[0], &y2, &y3, u, &r], n, &ks, 1);
        let ch = Channels { ny: 3, nu: 1, nr: 1 };
        let est = estimate(&[spec], ch, &Method::Indirect, &names(&ks, 0.1), &Options::default()).unwrap();
        assert_eq!(est.g.value[0].shape(), (3, 1));
        for (l, &k) in ks.iter().enumerate() {
            let z = dt.point(k as f64 * 0.1);
            for (o, m) in [&g1, &g2, &g3].iter().enumerate() {
                let truth = m.eval_at(z).unwrap()[(0, 0)];
                let got = est.g.value[l][(o, 0)];
                assert!((got - truth).norm() < 1e-9 * truth.norm(), "line {k}, output {o}: {got} vs {truth}");
            }
            // T is the loop's reference → output responses (3 × 1), CS the reference → input
            let cs = est.cs.as_ref().unwrap().value[l][(0, 0)];
            let (gz, cz) = (g1.eval_at(z).unwrap()[(0, 0)], c.eval_at(z).unwrap()[(0, 0)]);
            let want = cz / (1.0 + gz * cz);
            assert!((cs - want).norm() < 1e-9 * want.norm(), "CS at line {k}");
        }
        // the inputs and references must still match in number
        let spec = collect(&[&out.y[0], u, &r, &r], n, &ks, 1);
        let e = estimate(
            &[spec],
            Channels { ny: 1, nu: 1, nr: 2 },
            &Method::Indirect,
            &names(&ks, 0.1),
            &Options::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("as many references as plant inputs"), "{e}");
    }
}
