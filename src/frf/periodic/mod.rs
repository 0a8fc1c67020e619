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
mod estimators;
mod robust;

pub use collector::PeriodCollector;
pub use estimators::{estimate, mean_covariance, per_period};
pub use robust::{Robust, robust, zipper_regroup};

use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Noise bins of every channel and line: `m` values per (channel, line) at known offsets
/// from the line (in bins of the full-record DFT), with their degrees of freedom and the
/// factor by which their covariance is inflated (per line).
#[derive(Debug, Clone, PartialEq)]
struct NoiseBins {
    m: usize,
    /// `[channel][line][bin]`, scaled like the period mean.
    values: Vec<C64>,
    /// `[line][bin]`: offset of each bin from its line, in full-record bins.
    offsets: Vec<f64>,
    /// Per line: `1`, or `1 + h` after a transient fit.
    scale: Vec<f64>,
    /// `m`, or `m − degree − 1` after a transient fit.
    dof: f64,
}

/// Per-period spectra of one experiment at the lines, `[channel][period][line]`, and
/// optionally the noise bins next to each line: the full-record non-excited bins `kP ± d`
/// (two or more periods), or the nearest non-excited bins of the period DFT (one period).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodSpectra {
    /// Number of channels.
    pub channels: usize,
    /// Number of periods kept.
    pub periods: usize,
    /// Number of lines.
    pub lines: usize,
    data: Vec<C64>,
    noise: Option<NoiseBins>,
    /// Each channel's mean square over the kept samples (= its mean power per DFT bin, eq.
    /// (3.1) scaling and Parseval), when the collector measured it.
    mean_square: Option<Vec<f64>>,
}

impl PeriodSpectra {
    /// Build from `[channel][period][line]` data (no noise bins).
    ///
    /// # Panics
    /// If `data` does not hold `channels·periods·lines` values.
    pub fn new(channels: usize, periods: usize, lines: usize, data: Vec<C64>) -> Self {
        assert_eq!(data.len(), channels * periods * lines);
        PeriodSpectra { channels, periods, lines, data, noise: None, mean_square: None }
    }

    /// Attach full-record noise bins `[channel][line][bin]`, `m = 2D` per line at the offsets
    /// `+1..+D, −1..−D`.
    fn with_record_noise(mut self, m: usize, values: Vec<C64>) -> Self {
        let d = m / 2;
        let one: Vec<f64> = (1..=d).map(|r| r as f64).chain((1..=d).map(|r| -(r as f64))).collect();
        let offsets = (0..self.lines).flat_map(|_| one.iter().copied()).collect();
        self.noise = Some(NoiseBins { m, values, offsets, scale: vec![1.0; self.lines], dof: m as f64 });
        self
    }

    /// One-period spectra with the noise taken from non-excited bins of the same period DFT:
    /// `self` holds one period at the lines (DFT bins `line_bins`), `aux` one period at the
    /// non-excited bins `aux_bins`; each line gets the `m` bins of `aux_bins` nearest to it
    /// (ties to the lower bin). For a smooth noise spectrum the noise DFT at those bins has the
    /// covariance of the noise at the line and there the periodic signal is zero (a linear
    /// system does not respond at unexcited lines), so they estimate the line's noise with
    /// `m` complex degrees of freedom — the one-period form of the noise estimate of Pintelon,
    /// Vandersteen, Schoukens & Rolain (2011, MSSP 25(8)) and of Pintelon & Schoukens (2012,
    /// §7.2.3: noise from the non-excited lines of an odd multisine). Even non-excited bins of
    /// an odd design also carry even nonlinear distortion, which is then counted as noise.
    ///
    /// # Errors
    /// Spectra of more than one period, mismatched channels or bins, or fewer than `m`
    /// non-excited bins.
    pub fn with_neighbour_noise(
        mut self,
        line_bins: &[usize],
        aux: &PeriodSpectra,
        aux_bins: &[usize],
        m: usize,
    ) -> Result<PeriodSpectra> {
        if self.periods != 1 || aux.periods != 1 || aux.channels != self.channels {
            return Err(Error::usage("neighbour noise bins are for one-period spectra"));
        }
        if line_bins.len() != self.lines || aux_bins.len() != aux.lines {
            return Err(Error::usage("one DFT bin per line and per non-excited bin is needed"));
        }
        if m == 0 || aux_bins.len() < m {
            return Err(Error::data(format!(
                "one period per record: the noise comes from the non-excited bins, but the design leaves {} of them and {m} are needed per line (excite fewer lines, or lower the noise bins)",
                aux_bins.len()
            ))
            .with_field("noise_bins"));
        }
        let mut values = vec![C64::new(0.0, 0.0); self.channels * self.lines * m];
        let mut offsets = Vec::with_capacity(self.lines * m);
        for (l, &k) in line_bins.iter().enumerate() {
            let mut near: Vec<usize> = (0..aux_bins.len()).collect();
            near.sort_by_key(|&j| (aux_bins[j].abs_diff(k), aux_bins[j]));
            near.truncate(m);
            near.sort_unstable();
            for (i, &j) in near.iter().enumerate() {
                offsets.push(aux_bins[j] as f64 - k as f64);
                for ch in 0..self.channels {
                    values[(ch * self.lines + l) * m + i] = aux.get(ch, 0, j);
                }
            }
        }
        self.noise = Some(NoiseBins { m, values, offsets, scale: vec![1.0; self.lines], dof: m as f64 });
        Ok(self)
    }

    /// Number of noise bins per line (`2D`, 0 without).
    pub fn noise_bins(&self) -> usize {
        self.noise.as_ref().map_or(0, |n| n.m)
    }
    /// Degrees of freedom of the noise-bin covariance (the number of bins, or that less
    /// `degree + 1` after a transient fit; 0 without noise bins).
    pub fn noise_dof(&self) -> f64 {
        self.noise.as_ref().map_or(0.0, |n| n.dof)
    }
    /// Factor by which the noise bins' covariance is inflated at `line` (1, or `1 + h` after a
    /// transient fit).
    ///
    /// # Panics
    /// If the spectra carry no noise bins.
    pub fn noise_scale(&self, line: usize) -> f64 {
        self.noise.as_ref().expect("noise bins collected").scale[line]
    }
    /// Noise bin `j` of `channel` next to `line`.
    ///
    /// # Panics
    /// If the spectra carry no noise bins, or `j` is out of range.
    pub fn noise_bin(&self, channel: usize, line: usize, j: usize) -> C64 {
        let n = self.noise.as_ref().expect("noise bins collected");
        n.values[(channel * self.lines + line) * n.m + j]
    }
    /// Offset of noise bin `j` from `line`, in bins of the full-record DFT.
    ///
    /// # Panics
    /// If the spectra carry no noise bins, or `j` is out of range.
    pub fn noise_offset(&self, line: usize, j: usize) -> f64 {
        let n = self.noise.as_ref().expect("noise bins collected");
        n.offsets[line * n.m + j]
    }
    /// Spectrum of `channel` in `period` at `line`.
    pub fn get(&self, channel: usize, period: usize, line: usize) -> C64 {
        self.data[(channel * self.periods + period) * self.lines + line]
    }
    /// Attach each channel's mean square over the kept samples (its mean power per bin).
    ///
    /// # Panics
    /// If `ms` does not hold one value per channel.
    #[must_use]
    pub fn with_mean_square(mut self, ms: Vec<f64>) -> Self {
        assert_eq!(ms.len(), self.channels);
        self.mean_square = Some(ms);
        self
    }

    /// Channel `ch`'s mean square over the kept samples, if measured.
    pub fn mean_square(&self, ch: usize) -> Option<f64> {
        self.mean_square.as_ref().map(|m| m[ch])
    }

    /// Sample mean over periods, eq. (3.8).
    pub fn mean(&self, channel: usize, line: usize) -> C64 {
        (0..self.periods).map(|p| self.get(channel, p, line)).sum::<C64>() / self.periods as f64
    }
    /// The spectra of the lines `pick` (indices, in that order), noise bins included.
    ///
    /// # Panics
    /// If an index is out of range.
    pub fn select(&self, pick: &[usize]) -> PeriodSpectra {
        let lines = pick.len();
        let mut data = Vec::with_capacity(self.channels * self.periods * lines);
        for ch in 0..self.channels {
            for p in 0..self.periods {
                data.extend(pick.iter().map(|&l| self.get(ch, p, l)));
            }
        }
        let noise = self.noise.as_ref().map(|n| {
            let mut values = Vec::with_capacity(self.channels * lines * n.m);
            for ch in 0..self.channels {
                for &l in pick {
                    let base = (ch * self.lines + l) * n.m;
                    values.extend_from_slice(&n.values[base..base + n.m]);
                }
            }
            NoiseBins {
                m: n.m,
                values,
                offsets: pick
                    .iter()
                    .flat_map(|&l| n.offsets[l * n.m..(l + 1) * n.m].iter().copied())
                    .collect(),
                scale: pick.iter().map(|&l| n.scale[l]).collect(),
                dof: n.dof,
            }
        });
        PeriodSpectra {
            channels: self.channels,
            periods: self.periods,
            lines,
            data,
            noise,
            mean_square: self.mean_square.clone(),
        }
    }

    /// Remove the transient (leakage) term from every line: fit a polynomial of `degree` in the
    /// bin offset `r` to the noise bins of each channel (full-record bins `kP ± 1..D`, or the
    /// non-excited neighbours of a one-period record), evaluate it at `r = 0` and subtract it
    /// from the line (the periodic-data form of the local polynomial method, Pintelon,
    /// Vandersteen, Schoukens & Rolain 2011, MSSP 25(8)). The fit's residuals become the noise
    /// bins, with `m − degree − 1` degrees of freedom, and the noise covariance at the line is
    /// inflated by `1 + h`, `h = e₀ᵀ(AᵀA)⁻¹e₀` the variance the subtracted estimate adds (`A`
    /// the Vandermonde matrix of the line's offsets). With the transient removed, records that
    /// start from rest can be used without discarding periods.
    ///
    /// # Errors
    /// Spectra without noise bins, or too few of them for the degree.
    pub fn with_transient_removed(&self, degree: usize) -> Result<PeriodSpectra> {
        let Some(noise) = &self.noise else {
            return Err(Error::usage("transient removal needs the noise bins"));
        };
        let m = noise.m;
        let np = degree + 1;
        if m <= np {
            return Err(Error::usage(format!(
                "a transient polynomial of degree {degree} needs more than {np} noise bins per line; {m} were collected (raise the noise bins or lower the degree)"
            ))
            .with_field("noise_bins"));
        }
        let mut data = self.data.clone();
        let mut resid = noise.values.clone();
        let mut scale = noise.scale.clone();
        for l in 0..self.lines {
            let fit = PolyFit::new(&noise.offsets[l * m..(l + 1) * m], degree)?;
            scale[l] *= 1.0 + fit.h;
            for ch in 0..self.channels {
                let base = (ch * self.lines + l) * m;
                let z = &noise.values[base..base + m];
                let t0 = fit.at_zero(z);
                for p in 0..self.periods {
                    data[(ch * self.periods + p) * self.lines + l] -= t0;
                }
                let r = fit.residual(z);
                resid[base..base + m].copy_from_slice(&r);
            }
        }
        Ok(PeriodSpectra {
            channels: self.channels,
            periods: self.periods,
            lines: self.lines,
            data,
            noise: Some(NoiseBins {
                m,
                values: resid,
                offsets: noise.offsets.clone(),
                scale,
                dof: noise.dof - np as f64,
            }),
            mean_square: self.mean_square.clone(),
        })
    }

    /// Per line, the variance inflation `h = e₀ᵀ(AᵀA)⁻¹e₀` of a transient polynomial of
    /// `degree` fitted to its noise bins (see [`PeriodSpectra::with_transient_removed`]) —
    /// small (≈ `(degree + 1)/m`) when the bins surround the line, large when the polynomial
    /// is extrapolated to a line far from its bins — and whether the bins lie on one side of
    /// the line only. `None` without noise bins, or with too few for the degree.
    pub fn transient_geometry(&self, degree: usize) -> Option<Vec<(f64, bool)>> {
        let noise = self.noise.as_ref()?;
        let m = noise.m;
        if m <= degree + 1 {
            return None;
        }
        (0..self.lines)
            .map(|l| {
                let off = &noise.offsets[l * m..(l + 1) * m];
                let one_sided = off.iter().all(|&o| o > 0.0) || off.iter().all(|&o| o < 0.0);
                PolyFit::new(off, degree).ok().map(|f| (f.h, one_sided))
            })
            .collect()
    }

    /// Transient check of a one-period record: per line and channel `ch`, a polynomial of
    /// degree 1 in the offset is fitted to the noise bins; a transient (leakage) term is smooth
    /// in frequency and shows up as explained energy, noise does not. Returns
    /// `F = (E/q)/(R/(m − q))` pooled over the lines (E the explained, R the residual energy,
    /// `q = 2` parameters per line) and its degrees of freedom `(qL, (m − q)L)` in complex
    /// units; under steady state `F ≈ 1` (F-distributed), and `F − 1` estimates the transient's
    /// energy at the bins relative to the noise; also the noise power per bin `R/(m − q)L`.
    /// `None` with fewer than 3 noise bins.
    pub fn smooth_leakage(&self, ch: usize) -> Option<(f64, f64, f64, f64)> {
        let noise = self.noise.as_ref()?;
        let m = noise.m;
        let q = 2;
        if m <= q {
            return None;
        }
        let (mut e, mut r) = (0.0, 0.0);
        for l in 0..self.lines {
            let fit = PolyFit::new(&noise.offsets[l * m..(l + 1) * m], q - 1).ok()?;
            let base = (ch * self.lines + l) * m;
            let z = &noise.values[base..base + m];
            let res = fit.residual(z);
            let total: f64 = z.iter().map(|v| v.norm_sqr()).sum();
            let rr: f64 = res.iter().map(|v| v.norm_sqr()).sum();
            e += total - rr;
            r += rr;
        }
        let (d1, d2) = ((q * self.lines) as f64, ((m - q) * self.lines) as f64);
        (r > 0.0).then(|| ((e / d1) / (r / d2), d1, d2, r / d2))
    }
}

/// The largest variance inflation `h` of the transient polynomial at a line
/// ([`PeriodSpectra::transient_geometry`]) at which the transient is removed: beyond it the
/// polynomial is extrapolated from bins far from the line (`h` of a degree-1 fit is 0.68 for the
/// first line of an odd multisine, 0.87 for the last line of a full grid, 9.1 ten bins inside a
/// full grid, 216 sixty bins inside), so the design cannot support the removal there.
pub const MAX_TRANSIENT_INFLATION: f64 = 4.0;

/// Least-squares polynomial in the bin offset through `m` complex values.
struct PolyFit {
    /// `(AᵀA)⁻¹Aᵀ` row 0: the weights that give the value at offset 0.
    w0: Vec<f64>,
    /// Hat matrix `A(AᵀA)⁻¹Aᵀ`.
    hat: DMatrix<f64>,
    /// `e₀ᵀ(AᵀA)⁻¹e₀`.
    h: f64,
}

impl PolyFit {
    fn new(offsets: &[f64], degree: usize) -> Result<PolyFit> {
        let (m, np) = (offsets.len(), degree + 1);
        let a = DMatrix::<f64>::from_fn(m, np, |i, s| offsets[i].powi(s as i32));
        let ata_inv = (a.transpose() * &a)
            .try_inverse()
            .ok_or_else(|| Error::numerical("transient fit is singular"))?;
        let w = &ata_inv * a.transpose();
        Ok(PolyFit { w0: w.row(0).iter().copied().collect(), hat: &a * w, h: ata_inv[(0, 0)] })
    }
    fn at_zero(&self, z: &[C64]) -> C64 {
        self.w0.iter().zip(z).map(|(w, v)| v * *w).sum()
    }
    fn residual(&self, z: &[C64]) -> Vec<C64> {
        (0..z.len()).map(|i| z[i] - (0..z.len()).map(|j| z[j] * self.hat[(i, j)]).sum::<C64>()).collect()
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
