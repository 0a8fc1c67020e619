//! Nonparametric FRF estimation from periodic excitation (thesis §3.5–3.7, §4.6–4.7).
//!
//! Each experiment is cut into periods of `N` samples; the first `transient` periods are
//! discarded and every remaining period is transformed (eq. 3.1) at the excited lines
//! ([`PeriodCollector`]). Per line, the period spectra give the sample means (eq. 3.8) of the
//! outputs `y`, plant inputs `u` and references `r`, and sample covariances (eq. 3.9).
//! Stacking the means of the `E` experiments as columns, `Ȳ` (ny × E), `Ū` (nu × E),
//! `R̄` (nr × E):
//!
//! * direct (open loop, §3.7.1): `G = Ȳ·Ū⁺`;
//! * indirect (closed loop, eqs. 3.37–3.38): `T = Ȳ·R̄⁺`, `CS = Ū·R̄⁺`, `G = T·CS⁻¹`;
//! * known controller (eq. 3.39): `G = T·(I − T)⁻¹·C⁻¹`;
//! * element-wise direct (§4.6): `G_ij = Ȳ_ij / Ū_jj` from the experiment exciting input `j` —
//!   what the thesis first used; in closed loop it is biased by the interaction (eqs. 4.9–4.10).
//!
//! `X⁺ = Xᴴ(X·Xᴴ)⁻¹` is the pseudo-inverse (the plain inverse when E equals the excitation
//! dimension). With E = nu, direct and indirect give the same `G` (`Ȳ R̄⁻¹ (Ū R̄⁻¹)⁻¹ = Ȳ Ū⁻¹`);
//! they differ for E > nu and in which signals must be measured.
//!
//! **Uncertainty.** Each estimate is `M = Ȳ·B` for some `B` (E × n) built from noise-free or
//! averaged quantities, and to first order its error is `δM = A·δW·B`, where column `e` of `δW`
//! is the error of the mean of the residual `w = y − G·u` (or `y − T·r`, `u − CS·r`) in
//! experiment `e`. The residual's sample covariance over the `P_e` periods, `S_e`, estimates
//! `P_e·Cov(δw̄_e)`, and experiments are independent, so
//! `Var(δM_ij) = Σ_e |B_ej|²·(A S_e Aᴴ)_ii / P_e` — first-order (linearised) covariance
//! propagation through the matrix inverse (Pintelon & Schoukens 2012, ch. 2 and ch. 7;
//! Guillaume, Pintelon & Schoukens 1996 for multisine MIMO FRFs). The residual form carries the
//! input–output noise correlation of closed-loop data automatically. Degrees of freedom of each
//! element's variance follow Welch–Satterthwaite over the experiments.
//!
//! **Noise covariance of the means**, two estimators ([`NoiseEstimate`]):
//!
//! * `Periods` — the sample covariance over the `P` periods divided by `P` (eqs. 3.8–3.9,
//!   the thesis' method), `P − 1` degrees of freedom. Exact for white measurement noise; but
//!   noise that passes through dynamics (any feedback loop, coloured disturbances) leaks into
//!   each period's DFT through the period-boundary transient `K(x_p − x_{p+1})`. That term
//!   telescopes in the mean but not in the spread over periods, so this estimate grows too
//!   large by up to a factor that increases with `P` at lines where the loop suppresses the
//!   noise (measured: ×1.8 in standard deviation at 0.1 Hz on the hydraulic loop, P = 16).
//! * `Bins(D)` (default) — the full-record DFT at the non-excited bins `kP ± d`, `d = 1..D`,
//!   next to each line `k` (the record of `P` periods has `P − 1` empty bins between two
//!   lines): there the periodic signal is exactly zero and the noise has, for a smooth noise
//!   spectrum, the covariance of the mean at the line; the only transient is the one of the
//!   whole record. `2D` complex degrees of freedom. This is the noise estimate of the robust
//!   local-polynomial method for periodic data (Pintelon, Vandersteen, Schoukens & Rolain 2011,
//!   MSSP 25(8)) without the polynomial. It is computed while streaming: per channel and
//!   offset `d`, `a_d(n) = Σ_p e^{−j2πdp/P}·x_p(n)` is accumulated, and one complex FFT of
//!   `a_d(n)·e^{−j2πdn/(PN)}` at the end gives both bins `kP ± d` for every line.

mod collector;
mod estimate;
mod robust;
#[cfg(test)]
mod tests;

pub use collector::PeriodCollector;
pub use estimate::{estimate, mean_covariance, per_period};
pub use robust::{Robust, robust, zipper_regroup};

use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Per-period spectra of one experiment at the lines, `[channel][period][line]`, and
/// optionally the full-record noise bins next to each line.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodSpectra {
    /// Number of channels.
    pub channels: usize,
    /// Number of periods kept.
    pub periods: usize,
    /// Number of lines.
    pub lines: usize,
    data: Vec<C64>,
    /// Noise bins per line: `2D` values `[channel][line][bin]` (bins `kP+1..kP+D`, then
    /// `kP−1..kP−D`), scaled like the period mean.
    noise: Option<(usize, Vec<C64>)>,
    /// Degrees of freedom of the noise bins (`2D`, less after a transient fit) and the factor
    /// by which their covariance is inflated (1, or `1 + h` after a transient fit).
    noise_dof: f64,
    noise_scale: f64,
}

impl PeriodSpectra {
    /// Build from `[channel][period][line]` data (no noise bins).
    ///
    /// # Panics
    /// If `data` does not hold `channels·periods·lines` values.
    pub fn new(channels: usize, periods: usize, lines: usize, data: Vec<C64>) -> Self {
        assert_eq!(data.len(), channels * periods * lines);
        PeriodSpectra { channels, periods, lines, data, noise: None, noise_dof: 0.0, noise_scale: 1.0 }
    }
    /// Number of full-record noise bins per line (`2D`, 0 without).
    pub fn noise_bins(&self) -> usize {
        self.noise.as_ref().map_or(0, |n| n.0)
    }
    /// Degrees of freedom of the noise-bin covariance (`2D`, or `2D − degree − 1` after a
    /// transient fit; 0 without noise bins).
    pub fn noise_dof(&self) -> f64 {
        self.noise_dof
    }
    /// Full-record noise bin `j` of `channel` next to `line`.
    ///
    /// # Panics
    /// If the spectra carry no noise bins, or `j` is out of range.
    pub fn noise_bin(&self, channel: usize, line: usize, j: usize) -> C64 {
        let (m, v) = self.noise.as_ref().expect("noise bins collected");
        v[(channel * self.lines + line) * m + j]
    }
    /// Spectrum of `channel` in `period` at `line`.
    pub fn get(&self, channel: usize, period: usize, line: usize) -> C64 {
        self.data[(channel * self.periods + period) * self.lines + line]
    }
    /// Sample mean over periods, eq. (3.8).
    pub fn mean(&self, channel: usize, line: usize) -> C64 {
        (0..self.periods).map(|p| self.get(channel, p, line)).sum::<C64>() / self.periods as f64
    }

    /// Remove the transient (leakage) term from every line: fit a polynomial of `degree` in the
    /// bin offset `r` to the full-record noise bins `kP ± 1..D` of each channel, evaluate it at
    /// `r = 0` and subtract it from the line (the periodic-data form of the local polynomial
    /// method, Pintelon, Vandersteen, Schoukens & Rolain 2011, MSSP 25(8)). The fit's
    /// residuals become the noise bins, with `2D − degree − 1` degrees of freedom, and the
    /// noise covariance is inflated by `1 + h`, `h = e₀ᵀ(AᵀA)⁻¹e₀` the variance the subtracted
    /// estimate adds (`A` the Vandermonde matrix of the offsets). With the transient removed,
    /// records that start from rest can be used without discarding periods.
    ///
    /// # Errors
    /// Spectra without noise bins, or too few of them for the degree.
    pub fn with_transient_removed(&self, degree: usize) -> Result<PeriodSpectra> {
        let Some((m, bins)) = &self.noise else {
            return Err(Error::usage("transient removal needs the full-record noise bins"));
        };
        let d = m / 2;
        let np = degree + 1;
        if *m <= np {
            return Err(Error::usage(format!(
                "a transient polynomial of degree {degree} needs more than {np} noise bins per line; {m} were collected (raise the noise bins or lower the degree)"
            ))
            .with_field("noise_bins"));
        }
        let offsets: Vec<f64> = (1..=d).map(|r| r as f64).chain((1..=d).map(|r| -(r as f64))).collect();
        let a = DMatrix::<f64>::from_fn(*m, np, |i, s| offsets[i].powi(s as i32));
        let ata_inv = (a.transpose() * &a)
            .try_inverse()
            .ok_or_else(|| Error::numerical("transient fit is singular"))?;
        let h = ata_inv[(0, 0)];
        let proj = &a * &ata_inv * a.transpose(); // hat matrix
        let mut data = self.data.clone();
        let mut resid = bins.clone();
        for ch in 0..self.channels {
            for l in 0..self.lines {
                let base = (ch * self.lines + l) * m;
                let z: Vec<C64> = bins[base..base + m].to_vec();
                // t0 = e0ᵀ (AᵀA)⁻¹ Aᵀ z
                let t0: C64 =
                    (0..*m).map(|i| (0..np).map(|s| ata_inv[(0, s)] * a[(i, s)]).sum::<f64>() * z[i]).sum();
                for p in 0..self.periods {
                    data[(ch * self.periods + p) * self.lines + l] -= t0;
                }
                for i in 0..*m {
                    let fit: C64 = (0..*m).map(|j| proj[(i, j)] * z[j]).sum();
                    resid[base + i] = z[i] - fit;
                }
            }
        }
        Ok(PeriodSpectra {
            channels: self.channels,
            periods: self.periods,
            lines: self.lines,
            data,
            noise: Some((*m, resid)),
            noise_dof: (*m - np) as f64,
            noise_scale: 1.0 + h,
        })
    }
}

/// The signals of one experiment's spectra: channels `0..ny` are outputs, then `nu` plant
/// inputs, then `nr` references.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channels {
    /// Plant outputs.
    pub ny: usize,
    /// Plant inputs (0 when not measured).
    pub nu: usize,
    /// References (0 when not measured).
    pub nr: usize,
}

/// Estimator.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// `G = Ȳ·Ū⁺` (open loop).
    Direct,
    /// `G_ij = Ȳ_ij / Ū_jj` from experiment `j` (§4.6; biased in closed loop, eqs. 4.9–4.10).
    DirectElementwise,
    /// `T = Ȳ·R̄⁺`, `CS = Ū·R̄⁺`, `G = T·CS⁻¹` (eqs. 3.37–3.38).
    Indirect,
    /// `G = T·(I − T)⁻¹·C⁻¹` with the controller's response `C` at each line (eq. 3.39).
    Controller(Vec<DMatrix<C64>>),
}

/// How the noise covariance of the period means is estimated (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseEstimate {
    /// Sample covariance over periods (eq. 3.9), `P − 1` degrees of freedom.
    Periods,
    /// Full-record non-excited bins `kP ± 1..D` (collected by the [`PeriodCollector`]).
    Bins,
}

/// Estimator settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Noise covariance estimator.
    pub noise: NoiseEstimate,
    /// Confidence level of the regions (e.g. 0.95).
    pub confidence: f64,
    /// Largest acceptable condition number of the excitation matrix at a line.
    pub max_condition: f64,
    /// Drop singular lines with a warning instead of failing.
    pub drop_singular: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { noise: NoiseEstimate::Bins, confidence: 0.95, max_condition: 1e8, drop_singular: false }
    }
}

/// An estimated response with its uncertainty, per kept line.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimated {
    /// Response matrices.
    pub value: Vec<DMatrix<C64>>,
    /// Complex standard deviation `sqrt(E|δM_ij|²)` per element.
    pub std: Vec<DMatrix<f64>>,
    /// Effective degrees of freedom of each element's variance.
    pub dof: Vec<DMatrix<f64>>,
    /// Radius of the `confidence` disc per element.
    pub radius: Vec<DMatrix<f64>>,
}

/// Result of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Indices (into the lines given) of the lines kept.
    pub kept: Vec<usize>,
    /// The plant.
    pub g: Estimated,
    /// Complementary sensitivity `T` (indirect and controller methods).
    pub t: Option<Estimated>,
    /// Control sensitivity `CS` (indirect method).
    pub cs: Option<Estimated>,
    /// Periodic coherence `|ȳ_i|² / mean_p |y_i,p|²` of output `i` in experiment `j`, as element
    /// `(i, j)` (when there is one experiment per input).
    pub coherence: Option<Vec<DMatrix<f64>>>,
    /// Condition number of the excitation matrix at each kept line.
    pub condition: Vec<f64>,
    /// Smallest number of periods minus one over the experiments.
    pub dof: f64,
    /// Lines dropped as singular, with the reason.
    pub dropped: Vec<(usize, String)>,
    /// With plant inputs and references measured: whether the data are closed loop, i.e.
    /// `CS = Ū·R̄⁺` varies over the lines (beyond 1e-6 relative); in open loop `u` is a fixed
    /// multiple of `r`.
    pub closed_loop: Option<bool>,
    /// Element-wise direct method: the largest cross input `|Ū_ij| / |Ū_jj|` (i ≠ j) over the
    /// lines — the interaction the method ignores (eqs. 4.9–4.10); 0 in a true open-loop
    /// experiment with one input excited at a time.
    pub cross_input_ratio: Option<f64>,
}
