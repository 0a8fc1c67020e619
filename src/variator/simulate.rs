//! The nonlinear CMM variator driven by pressures (thesis eq. 6.1 with eqs. 2.4–2.5): for test
//! data and fixtures.
//!
//! `ṙ_s = σ(r_s) ω_p (ln(F_p/F_s) − ln κ(r_s))` with `F_p = A_p p_p + f_c,p N_p²` and
//! `F_s = A_s p_s + f_c,s (r_s N_p)² + C_spring (R_s,max − R_s(r_s)) + F_spring,0` at constant primary
//! speed `N_p` (no slip: `R_s` from the geometry at `r_g = r_s`), integrated by classical RK4 with
//! `substeps` steps per sample and the pressures interpolated linearly between samples (the
//! rig's pressures are continuous signals; a zero-order hold would add a half-sample delay
//! the continuous models of §6.3.3 do not have — the sampled system is then the FOH
//! discretisation of the linearised model). Outputs per sample: `r_s` and
//! `x_s = 2 tan β (R_s − R_s,min)`.

use super::kappa::KappaCurve;
use super::{Params, geometry};
use crate::error::{Error, Result};
use crate::rng::{SeededRng, Stream};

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

/// A solved equilibrium pressure, refused when negative (a hydraulic cylinder cannot pull).
fn non_negative(side: &str, p: f64, rs: f64) -> Result<f64> {
    if p >= 0.0 {
        Ok(p)
    } else {
        Err(Error::data(format!(
            "no equilibrium at r_s = {rs}: the {side} pressure would be {p:.0} Pa (the centrifugal and spring forces alone exceed the force needed); change the other pressure or the speed"
        )))
    }
}

/// A progress callback: samples done so far.
pub type Progress<'a> = dyn Fn(usize) + 'a;

/// How often (in samples) a long simulation reports its progress.
pub const PROGRESS_EVERY: usize = 8192;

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
    /// `ṙ_s` at `r_s` for pressures `(p_p, p_s)` \[Pa\].
    ///
    /// # Errors
    /// A ratio outside the geometry or the κ curve, or non-positive clamping forces.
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
    ///
    /// # Errors
    /// A ratio outside the geometry or the κ curve, or a negative solved pressure.
    pub fn equilibrium_pp(&self, rs: f64, ps: f64) -> Result<f64> {
        let (_, rsm) = geometry::radii(self.params, rs)?;
        let fs = self.params.secondary_force(ps, rs * self.np_rpm, rsm);
        let (lk, _) = self.kappa.at(rs)?;
        let fp = lk.exp() * fs;
        let pp =
            (fp - self.params.centrifugal_primary * self.np_rpm * self.np_rpm) / self.params.area_primary_m2;
        non_negative("primary", pp, rs)
    }

    /// The secondary pressure that holds `r_s` at primary pressure `pp` (an equilibrium).
    ///
    /// # Errors
    /// A ratio outside the geometry or the κ curve, or a negative solved pressure.
    pub fn equilibrium_ps(&self, rs: f64, pp: f64) -> Result<f64> {
        let (_, rsm) = geometry::radii(self.params, rs)?;
        let (lk, _) = self.kappa.at(rs)?;
        let fs = self.params.primary_force(pp, self.np_rpm) / lk.exp();
        let rest = self.params.secondary_force(0.0, rs * self.np_rpm, rsm);
        non_negative("secondary", (fs - rest) / self.params.area_secondary_m2, rs)
    }

    /// Simulate like [`Cmm::simulate`] and log what a rig logs: pressures, speeds (no slip:
    /// `N_s = r_s N_p`), the clamping forces of eqs. (2.4)–(2.5) and the outputs.
    ///
    /// # Errors
    /// As [`Cmm::rate`] anywhere along the record.
    pub fn record(&self, rs0: f64, pp: &[f64], ps: &[f64], dt: f64, substeps: usize) -> Result<Record> {
        self.record_with_progress(rs0, pp, ps, (dt, substeps), &|_| {})
    }

    /// [`Cmm::record`], calling `progress(samples done)` every [`PROGRESS_EVERY`] samples
    /// (the command line draws a bar with it).
    ///
    /// # Errors
    /// As [`Cmm::rate`] anywhere along the record.
    pub fn record_with_progress(
        &self,
        rs0: f64,
        pp: &[f64],
        ps: &[f64],
        (dt, substeps): (f64, usize),
        progress: &Progress<'_>,
    ) -> Result<Record> {
        let (mut rs, mut xs) = (Vec::with_capacity(pp.len()), Vec::with_capacity(pp.len()));
        self.run(rs0, (pp, ps), (dt, substeps), false, Some((&mut rs, &mut xs)), progress)?;
        let np = vec![self.np_rpm; rs.len()];
        let ns: Vec<f64> = rs.iter().map(|r| r * self.np_rpm).collect();
        let fp: Vec<f64> = pp.iter().map(|&p| self.params.primary_force(p, self.np_rpm)).collect();
        let fs = ps
            .iter()
            .zip(&rs)
            .zip(&ns)
            .map(|((&p, &r), &n)| Ok(self.params.secondary_force(p, n, geometry::radii(self.params, r)?.1)))
            .collect::<Result<Vec<f64>>>()?;
        Ok(Record { pp: pp.to_vec(), ps: ps.to_vec(), np, ns, fp, fs, xs, rs })
    }

    /// The start `r_s(0)` of the periodic steady state under pressures repeating with the
    /// period of `pp`, `ps` (one period each): the fixed point of the period map
    /// `r ↦ r_s(T; r)` by secant steps from `guess` (the map is a contraction for a stable
    /// operating point, slope `e^{AT}`). An error if it does not settle to `1e-13` in 50 steps.
    ///
    /// # Errors
    /// As [`Cmm::rate`], or a fixed point that does not settle in 50 steps.
    pub fn periodic_start(
        &self,
        guess: f64,
        pp: &[f64],
        ps: &[f64],
        dt: f64,
        substeps: usize,
    ) -> Result<f64> {
        let g =
            |r: f64| -> Result<f64> { Ok(self.run(r, (pp, ps), (dt, substeps), true, None, &|_| {})? - r) };
        let (mut x0, mut x1) = (guess, guess * (1.0 + 1e-4));
        let (mut g0, mut g1) = (g(x0)?, g(x1)?);
        for _ in 0..50 {
            if g1.abs() <= 1e-13 * x1.abs() {
                return Ok(x1);
            }
            let x2 = if g1 != g0 { x1 - g1 * (x1 - x0) / (g1 - g0) } else { x1 + g1 };
            (x0, g0) = (x1, g1);
            x1 = x2;
            g1 = g(x1)?;
        }
        Err(Error::numerical(format!(
            "no periodic steady state near r_s = {guess}: the period map did not settle (is the operating point stable?)"
        )))
    }

    /// RK4 from `r` over the samples, logging `(r_s, x_s)` per sample into `log` when given:
    /// the state after the last sample. The pressures are interpolated linearly between samples
    /// (a rig's pressures are continuous signals); after the last sample they move towards the
    /// first one when `wrap` (one period of a periodic record), else they are held.
    fn run(
        &self,
        mut r: f64,
        (pp, ps): (&[f64], &[f64]),
        (dt, substeps): (f64, usize),
        wrap: bool,
        mut log: Option<(&mut Vec<f64>, &mut Vec<f64>)>,
        progress: &Progress<'_>,
    ) -> Result<f64> {
        if pp.len() != ps.len() || pp.is_empty() || dt.is_nan() || dt <= 0.0 || substeps == 0 {
            return Err(Error::usage(
                "the variator simulation needs equal, non-empty pressure records, dt > 0 and substeps ≥ 1",
            ));
        }
        let n = pp.len();
        let h = 1.0 / substeps as f64;
        for k in 0..n {
            if k % PROGRESS_EVERY == 0 && k > 0 {
                progress(k);
            }
            if let Some((rs_out, xs_out)) = log.as_mut() {
                let (_, rsm) =
                    geometry::radii(self.params, r).map_err(|e| e.context(format!("sample {k}")))?;
                rs_out.push(r);
                xs_out.push(geometry::sheave_position(self.params, rsm));
            }
            let next = if k + 1 < n {
                k + 1
            } else if wrap {
                0
            } else {
                k
            };
            let (a0, da, b0, db) = (pp[k], pp[next] - pp[k], ps[k], ps[next] - ps[k]);
            let f = |r: f64, tau: f64| self.rate(r, a0 + tau * da, b0 + tau * db);
            for j in 0..substeps {
                let t = j as f64 * h;
                let k1 = f(r, t)?;
                let k2 = f(r + 0.5 * h * dt * k1, t + 0.5 * h)?;
                let k3 = f(r + 0.5 * h * dt * k2, t + 0.5 * h)?;
                let k4 = f(r + h * dt * k3, t + h)?;
                r += h * dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
        }
        Ok(r)
    }

    /// Simulate from `rs0` with pressures `pp`, `ps` per sample of `dt`: `(r_s, x_s)` per sample.
    ///
    /// # Errors
    /// As [`Cmm::rate`] anywhere along the record, or pressures of unequal length.
    pub fn simulate(
        &self,
        rs0: f64,
        pp: &[f64],
        ps: &[f64],
        dt: f64,
        substeps: usize,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let (mut rs_out, mut xs_out) = (Vec::with_capacity(pp.len()), Vec::with_capacity(pp.len()));
        self.run(rs0, (pp, ps), (dt, substeps), false, Some((&mut rs_out, &mut xs_out)), &|_| {})?;
        Ok((rs_out, xs_out))
    }
}

/// A simulated record, sample by sample: pressures \[Pa\], speeds \[rpm\], forces \[N\], `x_s` \[m\],
/// `r_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Primary pressure.
    pub pp: Vec<f64>,
    /// Secondary pressure.
    pub ps: Vec<f64>,
    /// Primary speed.
    pub np: Vec<f64>,
    /// Secondary speed.
    pub ns: Vec<f64>,
    /// Primary clamping force, eq. (2.4).
    pub fp: Vec<f64>,
    /// Secondary clamping force, eq. (2.5).
    pub fs: Vec<f64>,
    /// Secondary sheave position.
    pub xs: Vec<f64>,
    /// Speed ratio.
    pub rs: Vec<f64>,
}

impl Record {
    /// The column names, in the order of [`Record::columns`].
    pub const NAMES: [&'static str; 8] = ["pp", "ps", "Np", "Ns", "Fp", "Fs", "xs", "rs"];

    /// The columns, named by [`Record::NAMES`].
    pub fn columns(&self) -> [&[f64]; 8] {
        [&self.pp, &self.ps, &self.np, &self.ns, &self.fp, &self.fs, &self.xs, &self.rs]
    }

    /// Add white Gaussian measurement noise of std `sd[i]` to column `Record::NAMES[i]` (the
    /// forces stay those of the true pressures and radius), from the output-noise stream `i` of
    /// `seed`. A noisy `r_s` is logged through `N_s = r_s N_p`, so `N_s` follows it.
    pub fn add_noise(&mut self, sd: &[f64; 8], seed: u64) {
        let cols: [&mut Vec<f64>; 8] = [
            &mut self.pp,
            &mut self.ps,
            &mut self.np,
            &mut self.ns,
            &mut self.fp,
            &mut self.fs,
            &mut self.xs,
            &mut self.rs,
        ];
        for (i, (c, &s)) in cols.into_iter().zip(sd).enumerate() {
            if s > 0.0 {
                let mut g = SeededRng::new(seed, Stream::OutputNoise(i as u32));
                for v in c.iter_mut() {
                    *v += s * g.normal();
                }
            }
        }
        if sd[7] > 0.0 {
            for ((ns, np), r) in self.ns.iter_mut().zip(&self.np).zip(&self.rs) {
                *ns = r * np;
            }
        }
    }
}

/// An equilibrium experiment (§6.3.2): the primary pressure stepped at constant secondary
/// pressure `ps` through the equilibria of `ratios`, each held `hold` samples: `p_p` per sample.
///
/// # Errors
/// A ratio without an equilibrium (see [`Cmm::equilibrium_pp`]).
pub fn stepped_primary_pressure(cmm: &Cmm, ratios: &[f64], ps: f64, hold: usize) -> Result<Vec<f64>> {
    let mut pp = Vec::with_capacity(ratios.len() * hold);
    for &r in ratios {
        pp.extend(std::iter::repeat_n(cmm.equilibrium_pp(r, ps)?, hold));
    }
    Ok(pp)
}
