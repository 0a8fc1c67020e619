//! The nonlinear CMM variator driven by pressures (thesis eq. 6.1 with eqs. 2.4–2.5): for test
//! data and fixtures.
//!
//! `ṙ_s = σ(r_s) ω_p (ln(F_p/F_s) − ln κ(r_s))` with `F_p = A_p p_p + f_c,p N_p²` and
//! `F_s = A_s p_s + f_c,s (r_s N_p)² + C_spring (R_s,max − R_s(r_s)) + F_spring,0` at constant primary
//! speed `N_p` (no slip: `R_s` from the geometry at `r_g = r_s`), integrated by classical RK4 with
//! `substeps` steps per sample and the pressures held over each sample (ZOH, as a sampled rig
//! applies them). Outputs per sample: `r_s` and `x_s = 2 tan β (R_s − R_s,min)`.

use super::kappa::KappaCurve;
use super::{Params, geometry};
use crate::error::{Error, Result};

/// `σ_CMM(r_s)` as a table, linear between points and constant beyond them.
#[derive(Debug, Clone, PartialEq)]
pub struct SigmaCurve {
    /// Speed ratios, increasing.
    pub rs: Vec<f64>,
    /// `σ_CMM` there.
    pub sigma: Vec<f64>,
}

impl SigmaCurve {
    /// `σ(r_s)`.
    pub fn at(&self, rs: f64) -> f64 {
        let n = self.rs.len();
        if rs <= self.rs[0] {
            return self.sigma[0];
        }
        if rs >= self.rs[n - 1] {
            return self.sigma[n - 1];
        }
        let k = self.rs.partition_point(|&r| r <= rs);
        let t = (rs - self.rs[k - 1]) / (self.rs[k] - self.rs[k - 1]);
        self.sigma[k - 1] + t * (self.sigma[k] - self.sigma[k - 1])
    }
}

/// The simulated variator.
pub struct Cmm<'a> {
    /// Parameters.
    pub params: &'a Params,
    /// Thrust-ratio curve.
    pub kappa: &'a KappaCurve,
    /// `σ_CMM(r_s)`.
    pub sigma: &'a SigmaCurve,
    /// Primary speed in rpm.
    pub np_rpm: f64,
}

impl Cmm<'_> {
    /// `ṙ_s` at `r_s` for pressures `(p_p, p_s)` [Pa].
    pub fn rate(&self, rs: f64, pp: f64, ps: f64) -> Result<f64> {
        let (_, rsm) = geometry::radii(self.params, rs)?;
        let fp = self.params.primary_force(pp, self.np_rpm);
        let fs = self.params.secondary_force(ps, rs * self.np_rpm, rsm);
        if !(fp > 0.0 && fs > 0.0) {
            return Err(Error::data(format!(
                "non-positive clamping force (F_p = {fp} N, F_s = {fs} N) at r_s = {rs}"
            )));
        }
        let (lk, _) = self.kappa.at(rs)?;
        let wp = self.np_rpm / 60.0 * std::f64::consts::TAU;
        Ok(self.sigma.at(rs) * wp * ((fp / fs).ln() - lk))
    }

    /// The primary pressure that holds `r_s` at secondary pressure `ps` (an equilibrium).
    pub fn equilibrium_pp(&self, rs: f64, ps: f64) -> Result<f64> {
        let (_, rsm) = geometry::radii(self.params, rs)?;
        let fs = self.params.secondary_force(ps, rs * self.np_rpm, rsm);
        let (lk, _) = self.kappa.at(rs)?;
        let fp = lk.exp() * fs;
        Ok((fp - self.params.centrifugal_primary * self.np_rpm * self.np_rpm) / self.params.area_primary_m2)
    }

    /// Simulate from `rs0` with pressures `pp`, `ps` per sample of `dt`: `(r_s, x_s)` per sample.
    pub fn simulate(
        &self,
        rs0: f64,
        pp: &[f64],
        ps: &[f64],
        dt: f64,
        substeps: usize,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        if pp.len() != ps.len() || dt.is_nan() || dt <= 0.0 || substeps == 0 {
            return Err(Error::usage(
                "the variator simulation needs equal pressure records, dt > 0 and substeps ≥ 1",
            ));
        }
        let h = dt / substeps as f64;
        let mut r = rs0;
        let (mut rs_out, mut xs_out) = (Vec::with_capacity(pp.len()), Vec::with_capacity(pp.len()));
        for (k, (&a, &b)) in pp.iter().zip(ps).enumerate() {
            let (_, rsm) = geometry::radii(self.params, r).map_err(|e| e.context(format!("sample {k}")))?;
            rs_out.push(r);
            xs_out.push(geometry::sheave_position(self.params, rsm));
            for _ in 0..substeps {
                let k1 = self.rate(r, a, b)?;
                let k2 = self.rate(r + 0.5 * h * k1, a, b)?;
                let k3 = self.rate(r + 0.5 * h * k2, a, b)?;
                let k4 = self.rate(r + h * k3, a, b)?;
                r += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
        }
        Ok((rs_out, xs_out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::C64;
    use crate::rng::{SeededRng, Stream};
    use crate::variator::example;
    use crate::variator::fit::fit_parameter;
    use crate::variator::transient::{self, OperatingPoint};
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
        let ps0 = 7e5;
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

    /// The linearised CMM model p_p → x_s (ZOH at dt) at the lines.
    fn model(cmm: &Cmm, r: &Run, sigma: f64) -> Result<Vec<C64>> {
        let m = transient::cmm(cmm.params, &r.op, sigma)?;
        let m = transient::pressure_inputs(cmm.params, &m, r.op.rs, cmm.np_rpm)?.c2d_zoh(r.dt)?;
        r.lines
            .iter()
            .map(|&k| Ok(m.eval_at(m.domain.point(k as f64 / (r.n as f64 * r.dt)))?[(0, 0)]))
            .collect()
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
