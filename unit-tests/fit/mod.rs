//! Unit tests of [`frfkit::fit`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::fit::*;
pub(crate) use frfkit::frf::Frf;
pub(crate) use frfkit::lti::{Domain, Rational, StateSpace};
pub(crate) use serde::{Deserialize, Serialize};
pub(crate) use std::f64::consts::TAU;
pub(crate) mod basis;
pub(crate) mod figures;
pub(crate) mod kung;
pub(crate) mod lm;

mod tests {
    pub(crate) use super::*;
    pub(crate) use crate::lti::default_names;

    fn siso_frf(freq: &[f64], h: impl Fn(C64) -> C64, domain: Domain) -> Frf {
        let resp: Vec<C64> = freq.iter().map(|&f| h(domain.point(f))).collect();
        Frf::new(default_names("u", 1), default_names("y", 1), freq.to_vec(), resp).unwrap()
    }

    /// The §3.9.1 line set.
    fn lines_391() -> Vec<f64> {
        crate::signal::lines::parse_list("0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20,30,40").unwrap()
    }

    #[test]
    fn noise_free_second_order_is_recovered() {
        // G(s) = 1/(s² + 5s + 100), eq. (3.46)
        let frf = siso_frf(&lines_391(), |s| 1.0 / (s * s + 5.0 * s + 100.0), Domain::Continuous);
        let fit = fit_frf(&frf, &FitOptions::new(2, Domain::Continuous)).unwrap();
        let truth = C64::new(-2.5, 93.75f64.sqrt());
        let p = fit.model.poles();
        assert_eq!(p.len(), 2);
        for q in &p {
            let t = if q.im > 0.0 { truth } else { truth.conj() };
            assert!((q - t).norm() < 1e-6 * t.norm(), "{q} vs {t}");
        }
        let tf = fit.transfer_function.unwrap();
        assert!((tf.den[2] / tf.den[0] - 100.0).abs() < 1e-6, "{tf:?}");
        assert!(fit.report.warnings.is_empty(), "{:?}", fit.report.warnings);
        println!("{:#?}", fit.report);
    }

    fn model_frf(m: &StateSpace, freq: &[f64]) -> Frf {
        Frf::from_model(m, freq).unwrap()
    }

    #[test]
    fn hydraulic_mimo_model_is_recovered_with_two_states() {
        // eqs. (4.11)–(4.12) on the §4.7 grid extended to 200 Hz
        let truth = crate::testutil::hydraulics();
        let freq = crate::signal::lines::parse_list("0.1:0.1:1.5,2:15,20:10:200").unwrap();
        let frf = model_frf(&truth, &freq);
        let dt = 0.001;
        let fit = fit_frf(&frf, &FitOptions::new(2, Domain::Discrete { dt })).unwrap();
        assert_eq!(fit.model.n_states(), 2, "{:#?}", fit.report);
        let mut got: Vec<f64> = fit.model.poles().iter().map(|p| p.re).collect();
        let mut want: Vec<f64> = truth.poles().iter().map(|p| p.re).collect();
        got.sort_by(f64::total_cmp);
        want.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-6 * w.abs(), "{g} vs {w}");
        }
        assert!((want[0] - 0.98173).abs() < 1e-5 && (want[1] - 0.99467).abs() < 1e-5, "{want:?}");
        let back = model_frf(&fit.model, &freq);
        for (a, b) in back.response.iter().zip(&frf.response) {
            assert!((a - b).norm() < 1e-6 * b.norm(), "{a} vs {b}");
        }
        assert!(fit.report.warnings.is_empty(), "{:?}", fit.report.warnings);
    }

    #[test]
    fn order_eight_over_four_decades_keeps_precision() {
        // four lightly damped modes between 0.5 and 300 Hz, 2000 log-spaced lines 0.1–500 Hz
        let modes = [(0.5, 0.05), (7.0, 0.02), (60.0, 0.1), (300.0, 0.03)];
        let h = |s: C64| -> C64 {
            modes
                .iter()
                .enumerate()
                .map(|(k, &(f, z)): (usize, &(f64, f64))| {
                    let w = TAU * f;
                    (k as f64 + 1.0) * w * w / (s * s + 2.0 * z * w * s + w * w)
                })
                .sum()
        };
        let freq: Vec<f64> = (0..2000).map(|k| 0.1 * 5000f64.powf(k as f64 / 1999.0)).collect();
        let frf = siso_frf(&freq, h, Domain::Continuous);
        let mut opts = FitOptions::new(8, Domain::Continuous);
        opts.relative_degree = 1;
        let t0 = std::time::Instant::now();
        let fit = fit_frf(&frf, &opts).unwrap();
        let elapsed = t0.elapsed();
        for &(f, z) in &modes {
            let w = TAU * f;
            let q = C64::new(-z * w, w * (1.0 - z * z).sqrt());
            let best =
                fit.model.poles().iter().map(|p| (p - q).norm() / q.norm()).fold(f64::INFINITY, f64::min);
            assert!(best < 1e-8, "mode {f} Hz: {best:e}");
        }
        let e = &fit.report.elements[0];
        assert!(e.max_rel < 1e-8, "{e:?}");
        assert!(fit.report.condition_residues < 1e6, "{}", fit.report.condition_residues);
        eprintln!("order-8 fit on 2000 lines: {elapsed:?}, {:?}", fit.report);
    }

    /// The estimated FRF of the §3.9.1 fixture (σ = 5e-3 output noise, 500 s, fs = 50 Hz).
    fn fixture_estimate() -> Frf {
        crate::testutil::frf_fixture(include_str!("../../fixtures/second-order/estimated-frf.json"))
    }

    fn g391(s: C64) -> C64 {
        1.0 / (s * s + 5.0 * s + 100.0)
    }

    #[test]
    fn monte_carlo_noisy_fits_are_within_two_percent_and_consistent() {
        // the continuous G(s) at the fixture's lines plus circular complex Gaussian noise with the
        // fixture estimate's std (E|n|² = σ²): every fit's poles within 2 %, the normalised cost
        // 2V/ν averages 1 (2V ~ χ²(ν) for a correct model with 1/σ weights), no warnings
        use crate::rng::{SeededRng, Stream};
        let est = fixture_estimate();
        let std = est.std.clone().unwrap();
        let truth = C64::new(-2.5, 93.75f64.sqrt());
        let mut rng = SeededRng::new(7, Stream::Study(1));
        let runs = 200;
        let (mut cost_sum, mut worst, mut bias, mut ms) = (0.0, 0.0f64, C64::new(0.0, 0.0), 0.0);
        let (mut fs, mut zs, mut fstd, mut zstd) = (Vec::new(), Vec::new(), 0.0, 0.0);
        for _ in 0..runs {
            let resp: Vec<C64> = est
                .freq_hz
                .iter()
                .zip(&std)
                .map(|(&f, &s)| {
                    let n = C64::new(rng.normal(), rng.normal()) * (s / 2f64.sqrt());
                    g391(Domain::Continuous.point(f)) + n
                })
                .collect();
            let mut frf =
                Frf::new(est.inputs.clone(), est.outputs.clone(), est.freq_hz.clone(), resp).unwrap();
            frf.std = Some(std.clone());
            let fit = fit_frf(&frf, &FitOptions::new(2, Domain::Continuous)).unwrap();
            assert_eq!(fit.report.weighting, Weighting::Std);
            let q = fit.model.poles().into_iter().find(|p| p.im > 0.0).expect("a complex pair");
            let e = (q - truth).norm() / truth.norm();
            worst = worst.max(e);
            ms += e * e / runs as f64;
            bias += (q - truth) / runs as f64;
            cost_sum += fit.report.normalised_cost;
            let m = &fit.report.modes[0];
            fs.push(m.f_hz);
            zs.push(m.zeta);
            fstd += m.f_hz_std.unwrap() / runs as f64;
            zstd += m.zeta_std.unwrap() / runs as f64;
            assert!(fit.report.warnings.is_empty(), "{:?}", fit.report.warnings);
        }
        let mean_cost = cost_sum / runs as f64;
        // ν = 2·23 − 6 = 40: the mean of 200 values of χ²(40)/40 has std √(2/40/200) = 0.016
        assert!((mean_cost - 1.0).abs() < 0.06, "mean normalised cost {mean_cost}");
        // the reported pole uncertainty matches the Monte-Carlo spread (the std of a std
        // estimated from 200 samples is 5 %)
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
        };
        let (ef, ez) = (sd(&fs), sd(&zs));
        eprintln!(
            "relative pole error: rms {:.4}, worst {worst:.4}; bias {bias}; f std {ef:.5} (reported {fstd:.5}), \
         ζ std {ez:.5} (reported {zstd:.5})",
            ms.sqrt()
        );
        assert!((fstd / ef - 1.0).abs() < 0.2, "f std: reported {fstd}, Monte Carlo {ef}");
        assert!((zstd / ez - 1.0).abs() < 0.2, "ζ std: reported {zstd}, Monte Carlo {ez}");
        assert!(ms.sqrt() < 0.02, "rms relative pole error {}", ms.sqrt());
        assert!(bias.norm() / truth.norm() < 0.002, "bias {bias}");
    }

    #[test]
    fn normalised_cost_with_an_estimated_std_has_the_predicted_mean() {
        // σ̂² from ν_c = 6 complex degrees of freedom (σ² χ²(12)/12) instead of the true σ: each
        // |e|²/σ̂² is F(2, 12)-distributed with mean 6/5, so a correct model reaches 2V/ν ≈ 1.2,
        // which the report predicts from the FRF's dof; 200 runs put the mean within ±0.03 (1σ)
        use crate::rng::{SeededRng, Stream};
        let est = fixture_estimate();
        let std = est.std.clone().unwrap();
        let nc = 6usize;
        let mut rng = SeededRng::new(11, Stream::Study(2));
        let runs = 200;
        let mut sum = 0.0;
        let mut expected = None;
        for _ in 0..runs {
            let mut cgauss = |s: f64| C64::new(rng.normal(), rng.normal()) * (s / 2f64.sqrt());
            let resp: Vec<C64> = est
                .freq_hz
                .iter()
                .zip(&std)
                .map(|(&f, &s)| g391(Domain::Continuous.point(f)) + cgauss(s))
                .collect();
            let shat: Vec<f64> = std
                .iter()
                .map(|&s| ((0..nc).map(|_| cgauss(s).norm_sqr()).sum::<f64>() / nc as f64).sqrt())
                .collect();
            let mut frf =
                Frf::new(est.inputs.clone(), est.outputs.clone(), est.freq_hz.clone(), resp).unwrap();
            frf.std = Some(shat);
            frf.dof = Some(nc as f64);
            let fit = fit_frf(&frf, &FitOptions::new(2, Domain::Continuous)).unwrap();
            sum += fit.report.normalised_cost / runs as f64;
            expected = fit.report.expected_normalised_cost;
        }
        let expected = expected.unwrap();
        assert!((expected - 1.2).abs() < 1e-15);
        eprintln!("mean 2V/ν with σ̂ from {nc} dof: {sum:.4} (predicted {expected})");
        assert!((sum - expected).abs() < 0.06, "mean normalised cost {sum}, predicted {expected}");
        assert!(sum > 1.08, "indistinguishable from the known-σ value 1: {sum}");
    }

    #[test]
    fn too_high_order_stays_stable_and_warns() {
        let est = fixture_estimate();
        // the fixture is the ZOH-sampled plant at 50 Hz: fit it in its own domain
        let dt = 0.02;
        let fit2 = fit_frf(&est, &FitOptions::new(2, Domain::Discrete { dt })).unwrap();
        let truth = C64::new(-2.5, 93.75f64.sqrt());
        let zt = (truth * dt).exp();
        let q = fit2.model.poles().into_iter().find(|p| p.im > 0.0).unwrap();
        assert!((q.ln() / dt - truth).norm() / truth.norm() < 0.02, "{q} vs {zt}");
        assert!(fit2.report.warnings.is_empty(), "{:?}", fit2.report.warnings);
        for order in [6, 8] {
            let fit = fit_frf(&est, &FitOptions::new(order, Domain::Discrete { dt })).unwrap();
            assert!(fit.model.is_stable(), "order {order}: {:?}", fit.model.poles());
            assert!(
                fit.report.warnings.iter().any(|w| w.contains("not significant")),
                "order {order}: {:?}",
                fit.report.warnings
            );
            // the true mode is still there and still significant
            let best = fit
                .report
                .modes
                .iter()
                .min_by(|a, b| (a.f_hz - 1.5915).abs().total_cmp(&(b.f_hz - 1.5915).abs()));
            assert!(best.unwrap().p_value.unwrap() < 1e-6, "{:?}", fit.report.modes);
        }
    }

    #[test]
    fn noisy_mimo_estimate_suggests_and_gives_the_minimal_realisation() {
        // the §4.7 closed-loop estimate of the 2-state plant: noise keeps both order-2 residue
        // matrices at rank 2 (4 states); the warning names the tolerance that gives 2 states, and
        // with it the eigenvalues of eq. (4.11) come back within 1e-4
        let est = crate::testutil::frf_fixture(include_str!("../../fixtures/hydraulics/estimated-frf.json"));
        let mut opts = FitOptions::new(2, Domain::Discrete { dt: 1e-3 });
        let full = fit_frf(&est, &opts).unwrap();
        assert_eq!(full.model.n_states(), 4);
        let w =
            full.report.warnings.iter().find(|w| w.contains("nearly of lower rank")).expect("rank warning");
        assert!(w.contains("a rank tolerance of 1e-2 gives 2 states"), "{w}");
        opts.rank_tol = 1e-2;
        let minimal = fit_frf(&est, &opts).unwrap();
        assert_eq!(minimal.model.n_states(), 2);
        assert!(minimal.report.warnings.is_empty(), "{:?}", minimal.report.warnings);
        let a = crate::testutil::hydraulics().a;
        let (tr, det) = (a.trace(), a.determinant());
        let disc = (tr * tr / 4.0 - det).sqrt();
        let mut want = [tr / 2.0 - disc, tr / 2.0 + disc];
        let mut got: Vec<f64> = minimal.model.poles().iter().map(|p| p.re).collect();
        got.sort_by(f64::total_cmp);
        want.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-4, "{g} vs {w}");
        }
    }

    /// A lightly damped structure, one force in, three outputs: `H_o(s) = k_o·Π(s − z)/D(s)` with the
    /// modes `(f, ζ)` as `D`'s roots and every output's own zeros (conjugate pairs given by one
    /// member) — poles and zeros known exactly.
    fn structure(freq: &[f64], modes: &[(f64, f64)], zeros: &[Vec<C64>], gains: &[f64]) -> Frf {
        let poles: Vec<C64> = modes
            .iter()
            .flat_map(|&(f, z)| {
                let w = std::f64::consts::TAU * f;
                let q = C64::new(-z * w, w * (1.0 - z * z).sqrt());
                [q, q.conj()]
            })
            .collect();
        let mut resp = Vec::new();
        for (zo, k) in zeros.iter().zip(gains) {
            let all: Vec<C64> =
                zo.iter().flat_map(|&z| if z.im != 0.0 { vec![z, z.conj()] } else { vec![z] }).collect();
            for &f in freq {
                let s = C64::new(0.0, std::f64::consts::TAU * f);
                let num: C64 = all.iter().map(|z| s - z).product();
                let den: C64 = poles.iter().map(|q| s - q).product();
                resp.push(k * num / den);
            }
        }
        Frf::new(default_names("force", 1), default_names("a", zeros.len()), freq.to_vec(), resp).unwrap()
    }

    fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
        (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect()
    }

    /// Sorted for comparison: by imaginary part, then real part; the upper half plane only.
    fn upper(z: &[C64]) -> Vec<C64> {
        let mut v: Vec<C64> = z.iter().copied().filter(|z| z.im >= 0.0).collect();
        v.sort_by(|a, b| a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re)));
        v
    }

    #[test]
    fn structural_zeros_come_from_the_model_and_equal_the_analytic_ones() {
        // three modes 5.3, 7.1, 8.7 Hz (ζ 0.8–1.5 %), outputs with antiresonances between them
        // (relative degree 0: three pairs of zeros; relative degree 2: two pairs), 267 lines 2–15 Hz
        let freq = linspace(2.0, 15.0, 267);
        let modes = [(5.3, 0.012), (7.1, 0.008), (8.7, 0.015)];
        let w = |f: f64, z: f64| {
            let w = std::f64::consts::TAU * f;
            C64::new(-z * w, w * (1.0 - z * z).sqrt())
        };
        for (rho, zeros) in [
            (
                0,
                vec![
                    vec![w(6.2, 0.01), w(8.0, 0.02), w(12.0, 0.03)],
                    vec![w(3.0, 0.05), w(6.5, 0.01), w(9.5, 0.02)],
                ],
            ),
            (2, vec![vec![w(6.2, 0.01), w(8.0, 0.02)], vec![C64::new(-20.0, 0.0), C64::new(35.0, 0.0)]]),
        ] {
            let frf = structure(&freq, &modes, &zeros, &[0.1, -0.07]);
            let mut opts = FitOptions::new(6, Domain::Continuous);
            opts.relative_degree = rho;
            let fit = fit_frf(&frf, &opts).unwrap();
            let verdict = fit.report.verdict.as_ref().unwrap();
            assert_eq!(verdict.grade, Grade::Good, "{verdict:?}");
            assert!(verdict.median_rel < 1e-9, "{verdict:?}");
            for (e, want) in fit.report.elements.iter().zip(&zeros) {
                let got: Vec<C64> = e.zeros.iter().map(|z| C64::new(z.re, z.im)).collect();
                let want: Vec<C64> = want
                    .iter()
                    .flat_map(|&z| if z.im != 0.0 { vec![z, z.conj()] } else { vec![z] })
                    .collect();
                assert_eq!(got.len(), want.len(), "ρ = {rho}: {got:?} vs {want:?}");
                for (g, t) in upper(&got).iter().zip(&upper(&want)) {
                    assert!((g - t).norm() < 1e-8 * t.norm(), "ρ = {rho}: zero {g} vs {t}");
                }
            }
        }
    }

    #[test]
    fn an_accelerance_with_a_double_zero_at_dc_reports_it_at_dc() {
        // H = s²·Σ r_k/(s² + 2ζωs + ω²): two zeros at s = 0 (a double root: perturbed by ~√ε·ω₀),
        // the others at the antiresonances, here computed from the numerator in rad/s
        let freq = linspace(2.0, 15.0, 300);
        let zeros =
            vec![vec![C64::new(0.0, 0.0), C64::new(0.0, 0.0), C64::new(-0.2, 40.0), C64::new(-0.1, 60.0)]];
        let frf = structure(&freq, &[(5.3, 0.012), (7.1, 0.008), (8.7, 0.015)], &zeros, &[0.1]);
        let mut opts = FitOptions::new(6, Domain::Continuous);
        opts.relative_degree = 0;
        let fit = fit_frf(&frf, &opts).unwrap();
        let z = &fit.report.elements[0].zeros;
        assert_eq!(z.len(), 6, "{z:?}");
        let scale = fit.report.frequency_scale_rad_s.unwrap();
        let near_dc = z.iter().filter(|z| z.re.hypot(z.im) < 1e-6 * scale).count();
        assert_eq!(near_dc, 2, "{z:?}");
        let rest: Vec<C64> = z.iter().map(|z| C64::new(z.re, z.im)).filter(|z| z.norm() > 1.0).collect();
        for (g, t) in upper(&rest).iter().zip(&upper(&[C64::new(-0.2, 40.0), C64::new(-0.1, 60.0)])) {
            assert!((g - t).norm() < 1e-8 * t.norm(), "{g} vs {t}");
        }
    }

    /// `H` plus complex Gaussian noise of `level` times the mean magnitude, seeded.
    fn with_noise(frf: &Frf, level: f64, seed: u64) -> Frf {
        let mut rng = crate::rng::SeededRng::new(seed, crate::rng::Stream::Study(36));
        let mean = frf.response.iter().map(|h| h.norm()).sum::<f64>() / frf.response.len() as f64;
        let mut out = frf.clone();
        for h in &mut out.response {
            *h += C64::new(rng.normal(), rng.normal()) * (level * mean);
        }
        out
    }

    #[test]
    fn a_noisy_accelerance_fits_at_the_right_structure_and_the_wrong_one_is_graded_with_a_suggestion() {
        // the measured-structure case of issue 36: 3 outputs, lightly damped modes, 1 % noise, no
        // std. At relative degree 0 the relative-weighting SK iterations wander (the antiresonances
        // are noise); the second start finds the modes. At the default relative degree 1 (wrong for
        // an accelerance) the verdict says so and suggests relative degree 0.
        let freq = linspace(2.0, 15.0, 267);
        let w = |f: f64, z: f64| {
            let w = std::f64::consts::TAU * f;
            C64::new(-z * w, w * (1.0 - z * z).sqrt())
        };
        let dc = C64::new(0.0, 0.0);
        let zeros = vec![
            vec![dc, dc, w(6.2, 0.01), w(9.5, 0.02)],
            vec![dc, dc, w(4.0, 0.03), w(7.9, 0.01)],
            vec![dc, dc, w(6.0, 0.02), w(8.0, 0.02)],
        ];
        let modes = [(5.3, 0.012), (7.1, 0.008), (8.7, 0.015)];
        let truth = structure(&freq, &modes, &zeros, &[0.1, 0.06, -0.08]);
        let data = with_noise(&truth, 0.01, 7);
        let mut opts = FitOptions::new(6, Domain::Continuous);
        opts.relative_degree = 0;
        let fit = fit_frf(&data, &opts).unwrap();
        let mut got: Vec<(f64, f64)> = fit.report.modes.iter().map(|m| (m.f_hz, m.zeta)).collect();
        got.sort_by(|a, b| a.0.total_cmp(&b.0));
        for ((f, z), (ft, zt)) in got.iter().zip(&modes) {
            assert!((f - ft).abs() < 2e-3 * ft && (z - zt).abs() < 0.15 * zt, "{got:?}");
        }
        assert_ne!(fit.report.verdict.as_ref().unwrap().grade, Grade::Poor, "{:?}", fit.report.verdict);
        opts.relative_degree = 1;
        let wrong = fit_frf(&data, &opts).unwrap();
        let v = wrong.report.verdict.as_ref().unwrap();
        assert_ne!(v.grade, Grade::Good, "{v:?}");
        let s = v.suggestion.as_ref().expect("a suggestion");
        assert_eq!(s.relative_degree, 0, "{v:?}");
        assert!(
            wrong.report.warnings.iter().any(|w| w.contains("fits better")),
            "{:?}",
            wrong.report.warnings
        );
    }

    mod never_panics {
        //! Property: `fit_frf` on random lightly damped structures with noise, any order 2–40 and
        //! relative degree 0–2, returns a model or an error — never a panic — and every model it
        //! returns is finite and stable. The test command runs 24 cases of 100–600 lines;
        //! `PROPTEST_CASES=N` runs N cases of 100–2000 lines (`just fit-proptest`).
        use super::*;
        use proptest::prelude::*;

        fn long() -> Option<u32> {
            std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok())
        }
        fn cases() -> u32 {
            long().unwrap_or(24)
        }
        fn max_lines() -> usize {
            if long().is_some() { 2001 } else { 600 }
        }

        proptest! {
            #![proptest_config(ProptestConfig {
                cases: cases(),
                failure_persistence: None,
                // the test command's run is the same every time; the long run draws new cases
                rng_seed: if long().is_some() { proptest::test_runner::RngSeed::Random } else { proptest::test_runner::RngSeed::Fixed(36) },
                ..ProptestConfig::default()
            })]
            #[test]
            fn random_structures_orders_and_line_sets(
                modes in proptest::collection::vec((0.0f64..1.0, 0.001f64..0.2), 1..6),
                outputs in 1usize..4,
                lines in 100usize..max_lines(),
                order in 2usize..41,
                rho in 0usize..3,
                noise in prop_oneof![Just(0.0), 1e-4f64..0.1],
                seed in 0u64..1000,
                log_spaced in any::<bool>(),
            ) {
                let (lo, hi) = (2.0f64, 15.0f64);
                let freq: Vec<f64> = if log_spaced {
                    (0..lines).map(|k| lo * (hi / lo).powf(k as f64 / (lines - 1) as f64)).collect()
                } else {
                    linspace(lo, hi, lines)
                };
                let modes: Vec<(f64, f64)> = modes.iter().map(|&(u, z)| (lo * (hi / lo).powf(u), z)).collect();
                let mut rng = crate::rng::SeededRng::new(seed, crate::rng::Stream::Study(37));
                let zeros: Vec<Vec<C64>> = (0..outputs)
                    .map(|_| {
                        (0..modes.len().saturating_sub(1))
                            .map(|_| {
                                let w = std::f64::consts::TAU * (lo * (hi / lo).powf(rng.uniform()));
                                C64::new(-0.02 * w, w)
                            })
                            .collect()
                    })
                    .collect();
                let gains: Vec<f64> = (0..outputs).map(|_| rng.normal()).collect();
                let truth = structure(&freq, &modes, &zeros, &gains);
                let data = if noise > 0.0 { with_noise(&truth, noise, seed) } else { truth };
                let mut opts = FitOptions::new(order, Domain::Continuous);
                opts.relative_degree = rho;
                if let Ok(fit) = fit_frf(&data, &opts) {
                    prop_assert!(fit.model.a.iter().chain(fit.model.b.iter()).chain(fit.model.c.iter()).all(|v| v.is_finite()));
                    prop_assert!(fit.model.is_stable(), "{:?}", fit.model.poles());
                    prop_assert!(fit.report.verdict.is_some());
                }
            }
        }
    }
}
