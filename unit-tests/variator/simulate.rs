//! Unit tests of [`frfkit::variator::simulate`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub(crate) use frfkit::variator::kappa::KappaCurve;
pub use frfkit::variator::simulate::*;
pub(crate) use frfkit::variator::{Params, geometry};

mod tests {
    use super::*;
    use crate::C64;
    use crate::variator::example;
    use crate::variator::transient::{self, OperatingPoint};
    use frfkit::variator::fit::fit_parameter;
    use std::f64::consts::{PI, TAU};

    struct Run {
        lines: Vec<usize>,
        h: Vec<C64>,
        op: OperatingPoint,
        dt: f64,
        n: usize,
    }

    /// Multisine on p_p around the equilibrium at `rs0`: the FRF p_p → x_s from the last period.
    fn run(cmm: &Cmm, rs0: f64, rel_amp: f64, noise: f64) -> Run {
        let (dt, n, periods) = (0.01, 2000, 4);
        let ps0 = 20e5;
        let pp0 = cmm.equilibrium_pp(rs0, ps0).unwrap();
        let lines: Vec<usize> = (1..=40).collect();
        let kk = lines.len() as f64;
        let amp = rel_amp * pp0 / kk.sqrt();
        let pp: Vec<f64> = (0..n * periods)
            .map(|t| {
                pp0 + lines
                    .iter()
                    .map(|&k| {
                        let ph = -PI * (k * (k - 1)) as f64 / kk;
                        amp * (TAU * (k * t) as f64 / n as f64 + ph).cos()
                    })
                    .sum::<f64>()
            })
            .collect();
        let ps = vec![ps0; pp.len()];
        let (_, mut xs) = cmm.simulate(rs0, &pp, &ps, dt, 10).unwrap();
        let mut r = SeededRng::new(3, Stream::Study(81));
        let scale = {
            let last = &xs[n * (periods - 1)..];
            let m = last.iter().sum::<f64>() / n as f64;
            (last.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64).sqrt()
        };
        for v in xs.iter_mut() {
            *v += noise * scale * r.normal();
        }
        let tail = n * (periods - 1);
        let u = crate::spectral::dft_bins(&pp[tail..], &lines);
        let y = crate::spectral::dft_bins(&xs[tail..], &lines);
        let (_, rsm) = geometry::radii(cmm.params, rs0).unwrap();
        let fs = cmm.params.secondary_force(ps0, rs0 * cmm.np_rpm, rsm);
        let (lk, dlk) = cmm.kappa.at(rs0).unwrap();
        let op = OperatingPoint {
            rs: rs0,
            fs_n: fs,
            omega_p: cmm.np_rpm / 60.0 * TAU,
            ln_kappa: lk,
            dln_kappa: dlk,
        };
        Run { lines, h: y.iter().zip(&u).map(|(a, b)| a / b).collect(), op, dt, n }
    }

    /// The linearised CMM model p_p → x_s (FOH at dt: linear pressures between samples) at the lines.
    fn model(cmm: &Cmm, r: &Run, sigma: f64) -> Result<Vec<C64>> {
        let m = transient::cmm(cmm.params, &r.op, sigma)?;
        let m = transient::pressure_inputs(cmm.params, &m, r.op.rs, cmm.np_rpm)?
            .c2d(r.dt, crate::lti::Method::Foh)?;
        r.lines
            .iter()
            .map(|&k| Ok(m.eval_at(m.domain.point(k as f64 / (r.n as f64 * r.dt)))?[(0, 0)]))
            .collect()
    }

    #[test]
    fn equilibrium_pressures_are_inverse_to_each_other() {
        let p = example();
        let kappa = crate::variator::test_curve::table();
        let sigma = SigmaCurve { rs: vec![1.0], sigma: vec![0.003] };
        let cmm = Cmm { params: &p, kappa: &kappa, sigma: &sigma, np_rpm: 1500.0 };
        for rs in [0.5, 0.95, 1.7] {
            let ps = cmm.equilibrium_ps(rs, 20e5).unwrap();
            assert!((cmm.equilibrium_pp(rs, ps).unwrap() - 20e5).abs() < 1e-6, "{rs}");
            assert!(cmm.rate(rs, 20e5, ps).unwrap().abs() < 1e-12);
            // the periodic start repeats itself period after period
            let n = 500;
            let pp: Vec<f64> =
                (0..n).map(|k| 20e5 * (1.0 + 0.03 * (TAU * k as f64 / n as f64).sin())).collect();
            let ps = vec![ps; n];
            let r0 = cmm.periodic_start(rs, &pp, &ps, 0.01, 2).unwrap();
            let two: Vec<f64> = pp.iter().chain(&pp).copied().collect();
            let (r, _) = cmm.simulate(r0, &two, &[ps.clone(), ps.clone()].concat(), 0.01, 2).unwrap();
            let worst = (0..n).map(|k| (r[k + n] - r[k]).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-12, "r_s = {rs}: periodic to {worst}");
            assert!((r0 - rs).abs() > 1e-4, "the excitation moves the start away from the equilibrium");
        }
        // a pressure that would have to be negative is refused
        let e = cmm.equilibrium_ps(1.9, 1e5).unwrap_err().to_string();
        assert!(e.contains("secondary pressure would be"), "{e}");
    }

    #[test]
    fn small_signal_response_is_the_linearised_model_and_sigma_is_recovered() {
        let p = example();
        let kappa = crate::variator::test_curve::table();
        let sigma = SigmaCurve { rs: vec![0.5, 1.0, 1.9], sigma: vec![0.0015, 0.003, 0.002] };
        let cmm = Cmm { params: &p, kappa: &kappa, sigma: &sigma, np_rpm: 2000.0 };
        for rs0 in [0.5, 1.0, 1.5] {
            // noise-free, 0.2 % excitation: the nonlinear loop matches the linearisation to ~1e-3
            let r = run(&cmm, rs0, 0.002, 0.0);
            let want = model(&cmm, &r, sigma.at(rs0)).unwrap();
            let err = r.h.iter().zip(&want).map(|(a, b)| ((a - b) / b).norm()).fold(0.0, f64::max);
            assert!(err < 2e-3, "r_s = {rs0}: small-signal error {err}");
            // σ from the noise-free linear model itself: exact
            let exact = fit_parameter(&|s| model(&cmm, &r, s), &want, None, (1e-4, 1e-1)).unwrap();
            assert!((exact.value - sigma.at(rs0)).abs() < 1e-6 * sigma.at(rs0), "{exact:?}");
            // σ from the simulated FRF with 1 % output noise: within 3 %
            let noisy = run(&cmm, rs0, 0.02, 0.01);
            let fit = fit_parameter(&|s| model(&cmm, &noisy, s), &noisy.h, None, (1e-4, 1e-1)).unwrap();
            assert!(
                (fit.value / sigma.at(rs0) - 1.0).abs() < 0.03,
                "r_s = {rs0}: σ {} vs {}",
                fit.value,
                sigma.at(rs0)
            );
        }
    }
}
