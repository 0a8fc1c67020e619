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

use super::confidence::{radius_factor, satterthwaite};
use crate::C64;
use crate::error::{Error, Result};
use crate::spectral::PeriodDft;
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
    pub fn new(channels: usize, periods: usize, lines: usize, data: Vec<C64>) -> Self {
        assert_eq!(data.len(), channels * periods * lines);
        PeriodSpectra { channels, periods, lines, data, noise: None, noise_dof: 0.0, noise_scale: 1.0 }
    }
    /// Number of full-record noise bins per line (`2D`, 0 without).
    pub fn noise_bins(&self) -> usize {
        self.noise.as_ref().map_or(0, |n| n.0)
    }
    /// Full-record noise bin `j` of `channel` next to `line`.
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

/// Cuts a stream of rows into periods and transforms each kept period at the lines.
pub struct PeriodCollector {
    n: usize,
    skip: usize,
    bins: Vec<usize>,
    dft: PeriodDft,
    buf: Vec<Vec<f64>>,
    fill: usize,
    seen: usize,
    /// `[channel][kept period][line]`, grown per period
    out: Vec<Vec<C64>>,
    /// Noise-bin accumulators `a_d(n)`, `[d−1][channel][n]` (empty without noise bins).
    acc: Vec<Vec<Vec<C64>>>,
    /// Number of kept periods `P`, needed from the second kept period on.
    kept_periods: Option<usize>,
}

impl PeriodCollector {
    /// Periods of `n` samples, DFT bins `bins`, `channels` values per row, the first
    /// `transient` periods discarded. With `noise_bins = D > 0`, also collect the
    /// full-record noise bins `kP ± 1..D` (at most `P − 1` are used); this needs the number
    /// of kept periods `P` ([`PeriodCollector::set_kept_periods`]) before the second kept
    /// period completes ([`PeriodCollector::wants_kept_periods`] says when).
    pub fn new(n: usize, bins: &[usize], channels: usize, transient: usize, noise_bins: usize) -> Self {
        PeriodCollector {
            n,
            skip: transient,
            bins: bins.to_vec(),
            dft: PeriodDft::new(n, bins),
            buf: vec![vec![0.0; n]; channels],
            fill: 0,
            seen: 0,
            out: vec![Vec::new(); channels],
            acc: vec![vec![vec![C64::new(0.0, 0.0); n]; channels]; noise_bins],
            kept_periods: None,
        }
    }

    /// Tell the collector how many periods will be kept (`rows/N − transient`).
    pub fn set_kept_periods(&mut self, p: usize) {
        self.kept_periods = Some(p);
    }

    /// `true` when the next row completes a kept period that needs `P` and `P` is unknown.
    pub fn wants_kept_periods(&self) -> bool {
        !self.acc.is_empty()
            && self.kept_periods.is_none()
            && self.fill + 1 == self.n
            && self.seen > self.skip
    }

    /// Add one row (one value per channel).
    pub fn push(&mut self, row: &[f64]) {
        if self.seen >= self.skip {
            for (b, &v) in self.buf.iter_mut().zip(row) {
                b[self.fill] = v;
            }
        }
        self.fill += 1;
        if self.fill == self.n {
            if self.seen >= self.skip {
                for (b, o) in self.buf.iter().zip(self.out.iter_mut()) {
                    self.dft.transform(b, o);
                }
                let kept = self.seen - self.skip;
                for (d0, acc_d) in self.acc.iter_mut().enumerate() {
                    // a_d(n) += e^{−j2πdp/P}·x_p(n); the first kept period has phase 1
                    let ph = if kept == 0 {
                        C64::new(1.0, 0.0)
                    } else {
                        let p = self.kept_periods.expect("set_kept_periods before the second kept period");
                        C64::from_polar(
                            1.0,
                            -std::f64::consts::TAU * (d0 + 1) as f64 * kept as f64 / p as f64,
                        )
                    };
                    for (a, b) in acc_d.iter_mut().zip(&self.buf) {
                        for (ai, &bi) in a.iter_mut().zip(b) {
                            *ai += ph * bi;
                        }
                    }
                }
            }
            self.seen += 1;
            self.fill = 0;
        }
    }

    /// Finish: the record must hold a whole number of periods and at least `transient + 2`
    /// of them (two kept periods are the minimum for a variance).
    pub fn finish(self) -> Result<PeriodSpectra> {
        let rows = self.seen * self.n + self.fill;
        if self.fill != 0 {
            return Err(Error::data(format!(
                "{rows} samples are not a whole number of periods of {} samples ({} periods and {} samples); trim the record or check the period",
                self.n, self.seen, self.fill
            ))
            .with_field("period_samples"));
        }
        if self.seen < self.skip + 2 {
            return Err(Error::data(format!(
                "{} period(s) of {} samples, but {} transient period(s) are discarded and at least 2 must remain to estimate the noise",
                self.seen, self.n, self.skip
            )));
        }
        let periods = self.seen - self.skip;
        let channels = self.out.len();
        let lines = self.bins.len();
        let noise = if self.acc.is_empty() {
            None
        } else {
            if self.kept_periods.is_some_and(|p| p != periods) {
                return Err(Error::data(format!(
                    "expected {} periods after the transient, read {periods}",
                    self.kept_periods.unwrap_or(0)
                )));
            }
            let mut acc = self.acc;
            acc.truncate(periods - 1); // bins kP ± d need d < P
            Some(noise_bins(acc, self.n, periods, &self.bins, channels))
        };
        let data = self.out.into_iter().flatten().collect();
        let mut spec = PeriodSpectra::new(channels, periods, lines, data);
        spec.noise_dof = noise.as_ref().map_or(0.0, |n| n.0 as f64);
        spec.noise = noise;
        Ok(spec)
    }
}

/// Full-record bins `kP ± d` from the accumulators `a_d(n)`: `Z_{+d}(k) = F_d[k]/(P√N)` and
/// `Z_{−d}(k) = conj(F_d[N − k])/(P√N)` with `F_d` the FFT of `a_d(n)·e^{−j2πdn/(PN)}` (the
/// second because `a_{−d} = conj(a_d)` for real signals).
fn noise_bins(
    acc: Vec<Vec<Vec<C64>>>,
    n: usize,
    p: usize,
    bins: &[usize],
    channels: usize,
) -> (usize, Vec<C64>) {
    let d_max = acc.len();
    let m = 2 * d_max;
    let fft = rustfft::FftPlanner::<f64>::new().plan_fft_forward(n);
    let scale = 1.0 / (p as f64 * (n as f64).sqrt());
    let mut out = vec![C64::new(0.0, 0.0); channels * bins.len() * m];
    for (d0, acc_d) in acc.into_iter().enumerate() {
        let d = (d0 + 1) as f64;
        for (ch, mut a) in acc_d.into_iter().enumerate() {
            for (i, v) in a.iter_mut().enumerate() {
                *v *= C64::from_polar(1.0, -std::f64::consts::TAU * d * i as f64 / (p * n) as f64);
            }
            fft.process(&mut a);
            for (l, &k) in bins.iter().enumerate() {
                let base = (ch * bins.len() + l) * m;
                out[base + d0] = a[k] * scale;
                out[base + d_max + d0] = a[(n - k) % n].conj() * scale;
            }
        }
    }
    (m, out)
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

/// Per-period estimates at `line`: the method applied to period `p` of every experiment alone
/// (all experiments need the same number of periods) — the samples a normality test of the
/// FRF measurement looks at (§3.8.3).
pub fn per_period(
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    line: usize,
) -> Result<Vec<DMatrix<C64>>> {
    let p = exps.first().map_or(0, |e| e.periods);
    if exps.iter().any(|e| e.periods != p) {
        return Err(Error::usage("per-period estimates need the same number of periods in every experiment"));
    }
    let (ny, nu, nr) = (ch.ny, ch.nu, ch.nr);
    let (u0, r0) = (ny, ny + nu);
    let ne = exps.len();
    let at = |first: usize, count: usize, k: usize| {
        DMatrix::from_fn(count, ne, |i, e| exps[e].get(first + i, k, line))
    };
    (0..p)
        .map(|k| {
            let y = at(0, ny, k);
            let fail = || Error::numerical(format!("period {}: singular excitation", k + 1));
            Ok(match method {
                Method::Direct | Method::Indirect => &y * pinv(&at(u0, nu, k)).ok_or_else(fail)?,
                Method::DirectElementwise => {
                    let u = at(u0, nu, k);
                    DMatrix::from_fn(ny, nu, |i, j| y[(i, j)] / u[(j, j)])
                }
                Method::Controller(c) => {
                    let t = &y * pinv(&at(r0, nr, k)).ok_or_else(fail)?;
                    let imt = (DMatrix::<C64>::identity(ny, ny) - &t).try_inverse().ok_or_else(fail)?;
                    let ci = c[line].clone().try_inverse().ok_or_else(fail)?;
                    t * imt * ci
                }
            })
        })
        .collect()
}

fn pinv(x: &DMatrix<C64>) -> Option<DMatrix<C64>> {
    if x.nrows() == x.ncols() {
        x.clone().try_inverse()
    } else {
        let xh = x.adjoint();
        (x * &xh).try_inverse().map(|inv| xh * inv)
    }
}

fn condition(x: &DMatrix<C64>) -> (f64, f64) {
    let sv = crate::numerics::linalg::svd_complex(x).map(|d| d.s).unwrap_or_default();
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    (if smin > 0.0 { smax / smin } else { f64::INFINITY }, smax)
}

/// Matrix of the means of channels `range` over the experiments at `line`.
fn means(exps: &[PeriodSpectra], first: usize, count: usize, line: usize) -> DMatrix<C64> {
    DMatrix::from_fn(count, exps.len(), |i, e| exps[e].mean(first + i, line))
}

/// Covariance of the mean of the residual `w = v − M·x` in one experiment and its degrees of
/// freedom; `v` are the channels `v0..v0+nv`, `x` the channels `x0..x0+M.ncols()`.
struct MeanCov {
    cov: DMatrix<C64>,
    dof: f64,
}

fn residual_cov(
    exp: &PeriodSpectra,
    line: usize,
    v0: usize,
    nv: usize,
    m: &DMatrix<C64>,
    x0: usize,
    how: NoiseEstimate,
) -> MeanCov {
    let nx = m.ncols();
    let residual = |get: &dyn Fn(usize) -> C64, x_get: &dyn Fn(usize) -> C64| -> nalgebra::DVector<C64> {
        let v = nalgebra::DVector::from_fn(nv, |i, _| get(v0 + i));
        let x = nalgebra::DVector::from_fn(nx, |i, _| x_get(x0 + i));
        v - m * x
    };
    let outer =
        |w: &[nalgebra::DVector<C64>]| w.iter().fold(DMatrix::zeros(nv, nv), |s, d| s + d * d.adjoint());
    match how {
        NoiseEstimate::Periods => {
            let p = exp.periods;
            let w: Vec<_> =
                (0..p).map(|k| residual(&|c| exp.get(c, k, line), &|c| exp.get(c, k, line))).collect();
            let mean = w.iter().fold(nalgebra::DVector::zeros(nv), |a, b| a + b) / C64::new(p as f64, 0.0);
            let dev: Vec<_> = w.iter().map(|wk| wk - &mean).collect();
            // eq. (3.9) for the spread, divided by P for the covariance of the mean
            MeanCov { cov: outer(&dev) / C64::new(((p - 1) * p) as f64, 0.0), dof: (p - 1) as f64 }
        }
        NoiseEstimate::Bins => {
            let m2 = exp.noise_bins();
            let w: Vec<_> = (0..m2)
                .map(|j| residual(&|c| exp.noise_bin(c, line, j), &|c| exp.noise_bin(c, line, j)))
                .collect();
            MeanCov { cov: outer(&w) * C64::new(exp.noise_scale / exp.noise_dof, 0.0), dof: exp.noise_dof }
        }
    }
}

/// Covariance of the period means of channels `first..first+count` of one experiment at
/// `line`, by the chosen noise estimate, and its degrees of freedom.
pub fn mean_covariance(
    exp: &PeriodSpectra,
    line: usize,
    first: usize,
    count: usize,
    how: NoiseEstimate,
) -> (DMatrix<C64>, f64) {
    let c = residual_cov(exp, line, first, count, &DMatrix::zeros(count, 0), 0, how);
    (c.cov, c.dof)
}

/// `Var(δM_ij) = Σ_e |B_ej|²·(A C_e Aᴴ)_ii` with `C_e` the covariance of experiment `e`'s
/// mean residual, Satterthwaite dof, and the p-disc radius.
fn propagate(
    a: Option<&DMatrix<C64>>,
    covs: &[MeanCov],
    b: &DMatrix<C64>,
    p: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let ace: Vec<DMatrix<C64>> = covs
        .iter()
        .map(|c| match a {
            Some(a) => a * &c.cov * a.adjoint(),
            None => c.cov.clone(),
        })
        .collect();
    let (rows, cols) = (ace[0].nrows(), b.ncols());
    let mut std = DMatrix::zeros(rows, cols);
    let mut dof = DMatrix::zeros(rows, cols);
    let mut radius = DMatrix::zeros(rows, cols);
    for i in 0..rows {
        for j in 0..cols {
            let terms: Vec<(f64, f64)> = covs
                .iter()
                .enumerate()
                .map(|(e, c)| (b[(e, j)].norm_sqr() * ace[e][(i, i)].re.max(0.0), c.dof))
                .collect();
            let var: f64 = terms.iter().map(|t| t.0).sum();
            let nu = satterthwaite(&terms);
            std[(i, j)] = var.sqrt();
            dof[(i, j)] = nu;
            radius[(i, j)] = var.sqrt() * radius_factor(p, nu);
        }
    }
    (std, dof, radius)
}

fn push(
    est: &mut Estimated,
    value: DMatrix<C64>,
    (std, dof, radius): (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
) {
    est.value.push(value);
    est.std.push(std);
    est.dof.push(dof);
    est.radius.push(radius);
}

fn empty() -> Estimated {
    Estimated { value: Vec::new(), std: Vec::new(), dof: Vec::new(), radius: Vec::new() }
}

/// Estimate the FRF from the period spectra of `exps` (all with the same [`Channels`] and
/// lines). `line_names[l]` names line `l` in messages (e.g. `"2.5 Hz"`).
pub fn estimate(
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    line_names: &[String],
    opts: &Options,
) -> Result<Estimate> {
    let ne = exps.len();
    let lines = line_names.len();
    if ne == 0 {
        return Err(Error::usage("no experiment given"));
    }
    if exps.iter().any(|e| e.channels != ch.ny + ch.nu + ch.nr || e.lines != lines) {
        return Err(Error::usage("every experiment needs the same channels and lines"));
    }
    if opts.noise == NoiseEstimate::Bins && exps.iter().any(|e| e.noise_bins() == 0) {
        return Err(Error::usage(
            "the noise-bin estimate needs the bins collected (PeriodCollector with noise bins, P ≥ 2)",
        ));
    }
    let (ny, nu, nr) = (ch.ny, ch.nu, ch.nr);
    let (u0, r0) = (ny, ny + nu);
    let need = |ok: bool, what: &str| if ok { Ok(()) } else { Err(Error::usage(what.to_string())) };
    let need_field =
        |ok: bool, what: &str, field: &'static str| need(ok, what).map_err(|e| e.with_field(field));
    let (excitation, xdim, what) = match method {
        Method::Direct => {
            need_field(nu > 0, "the direct method needs the plant inputs", "inputs")?;
            (u0, nu, "plant input")
        }
        Method::DirectElementwise => {
            need_field(nu > 0, "the element-wise direct method needs the plant inputs", "inputs")?;
            need(
                ne == nu,
                &format!("the element-wise direct method needs one experiment per input ({nu}), not {ne}"),
            )?;
            (u0, nu, "plant input")
        }
        Method::Indirect => {
            need_field(nu > 0, "the indirect method needs the plant inputs", "inputs")?;
            need_field(nr > 0, "the indirect method needs the references", "references")?;
            need(
                ny == nu && nr == ny,
                &format!(
                    "the indirect method needs a square loop: {ny} outputs, {nu} inputs, {nr} references"
                ),
            )?;
            (r0, nr, "reference")
        }
        Method::Controller(c) => {
            need_field(nr > 0, "the controller method needs the references", "references")?;
            need(
                nr == ny && c.len() == lines,
                "the controller method needs one reference per output and the controller at every line",
            )?;
            need(
                c.iter().all(|m| m.nrows() == m.ncols() && m.nrows() == ny),
                "the controller must be square (ny × ny) for eq. (3.39)",
            )?;
            (r0, nr, "reference")
        }
    };
    if ne < xdim {
        return Err(Error::usage(format!(
            "{ne} experiment(s) cannot identify {xdim} {what} direction(s): give one experiment per direction"
        )));
    }
    let p = opts.confidence;
    let scale = (0..lines).map(|l| condition(&means(exps, excitation, xdim, l)).1).fold(0.0, f64::max);
    let mut out = Estimate {
        kept: Vec::new(),
        g: empty(),
        t: matches!(method, Method::Indirect | Method::Controller(_)).then(empty),
        cs: matches!(method, Method::Indirect).then(empty),
        coherence: (ne == xdim).then(Vec::new),
        condition: Vec::new(),
        dof: exps.iter().map(|e| (e.periods - 1) as f64).fold(f64::INFINITY, f64::min),
        dropped: Vec::new(),
        closed_loop: None,
        cross_input_ratio: None,
    };
    for l in 0..lines {
        let x = means(exps, excitation, xdim, l);
        let (kappa, smax) = match method {
            Method::DirectElementwise => {
                let d = DMatrix::from_fn(nu, nu, |i, j| if i == j { x[(i, j)] } else { C64::new(0.0, 0.0) });
                condition(&d)
            }
            _ => condition(&x),
        };
        let singular = if smax <= 1e-12 * scale {
            Some((
                format!(
                    "line {}: no {what} excitation (|X| = {smax:.3e}, {:.1e} of the strongest line)",
                    line_names[l],
                    smax / scale
                ),
                None,
            ))
        } else if kappa > opts.max_condition {
            Some((
                format!(
                    "line {}: the {what} excitation matrix is singular (condition number {kappa:.3e} > the largest allowed, {:.1e})",
                    line_names[l], opts.max_condition
                ),
                Some("max_condition"),
            ))
        } else {
            None
        };
        if let Some((reason, field)) = singular {
            if opts.drop_singular {
                out.dropped.push((l, reason));
                continue;
            }
            let e = Error::numerical(reason);
            return Err(field.map_or(e.clone(), |f| e.with_field(f)));
        }
        let ybar = means(exps, 0, ny, l);
        let xp = pinv(&x).ok_or_else(|| {
            Error::numerical(format!("line {}: cannot invert the {what} excitation", line_names[l]))
        })?;
        let cov = |v0: usize, nv: usize, m: &DMatrix<C64>, x0: usize| -> Vec<MeanCov> {
            exps.iter().map(|e| residual_cov(e, l, v0, nv, m, x0, opts.noise)).collect()
        };
        match method {
            Method::Direct => {
                let g = &ybar * &xp;
                let s = cov(0, ny, &g, u0);
                let prop = propagate(None, &s, &xp, p);
                push(&mut out.g, g, prop);
            }
            Method::DirectElementwise => {
                let g = DMatrix::from_fn(ny, nu, |i, j| ybar[(i, j)] / x[(j, j)]);
                let mut std = DMatrix::zeros(ny, nu);
                let mut dof = DMatrix::zeros(ny, nu);
                let mut radius = DMatrix::zeros(ny, nu);
                for j in 0..nu {
                    let e = &exps[j];
                    let m = DMatrix::from_fn(ny, 1, |i, _| g[(i, j)]);
                    // residual y_i − G_ij u_j, channel x = u_j alone
                    let s = residual_cov(e, l, 0, ny, &m, u0 + j, opts.noise);
                    for i in 0..ny {
                        let var = s.cov[(i, i)].re.max(0.0) / x[(j, j)].norm_sqr();
                        let nu_e = s.dof;
                        std[(i, j)] = var.sqrt();
                        dof[(i, j)] = nu_e;
                        radius[(i, j)] = var.sqrt() * radius_factor(p, nu_e);
                    }
                }
                push(&mut out.g, g, (std, dof, radius));
            }
            Method::Indirect => {
                let ubar = means(exps, u0, nu, l);
                let t = &ybar * &xp;
                let cs = &ubar * &xp;
                let (kcs, _) = condition(&cs);
                if kcs > opts.max_condition {
                    let reason = format!(
                        "line {}: CS is singular (condition number {kcs:.3e}), G = T·CS⁻¹ undefined",
                        line_names[l]
                    );
                    if opts.drop_singular {
                        out.dropped.push((l, reason));
                        continue;
                    }
                    return Err(Error::numerical(reason));
                }
                let cs_inv = cs
                    .clone()
                    .try_inverse()
                    .ok_or_else(|| Error::numerical(format!("line {}: CS is singular", line_names[l])))?;
                let g = &t * &cs_inv;
                let pt = propagate(None, &cov(0, ny, &t, r0), &xp, p);
                let pcs = propagate(None, &cov(u0, nu, &cs, r0), &xp, p);
                let pg = propagate(None, &cov(0, ny, &g, u0), &(&xp * &cs_inv), p);
                push(out.t.as_mut().expect("indirect has T"), t, pt);
                push(out.cs.as_mut().expect("indirect has CS"), cs, pcs);
                push(&mut out.g, g, pg);
            }
            Method::Controller(c) => {
                let t = &ybar * &xp;
                let eye = DMatrix::<C64>::identity(ny, ny);
                let imt_inv = (&eye - &t)
                    .try_inverse()
                    .ok_or_else(|| Error::numerical(format!("line {}: I − T is singular", line_names[l])))?;
                let c_inv = c[l].clone().try_inverse().ok_or_else(|| {
                    Error::numerical(format!("line {}: the controller is singular", line_names[l]))
                })?;
                let g = &t * &imt_inv * &c_inv;
                let s = cov(0, ny, &t, r0);
                let pt = propagate(None, &s, &xp, p);
                // δG = (I − T)⁻¹ δT (I − T)⁻¹ C⁻¹ with δT = δW R̄⁺
                let pg = propagate(Some(&imt_inv), &s, &(&xp * &imt_inv * &c_inv), p);
                push(out.t.as_mut().expect("controller method has T"), t, pt);
                push(&mut out.g, g, pg);
            }
        }
        if let Some(coh) = out.coherence.as_mut() {
            coh.push(DMatrix::from_fn(ny, ne, |i, e| {
                let m = exps[e].mean(i, l).norm_sqr();
                let power = (0..exps[e].periods).map(|k| exps[e].get(i, k, l).norm_sqr()).sum::<f64>()
                    / exps[e].periods as f64;
                if power > 0.0 { (m / power).min(1.0) } else { 0.0 }
            }));
        }
        out.condition.push(kappa);
        out.kept.push(l);
    }
    if out.kept.is_empty() {
        return Err(Error::numerical("every line is singular: nothing to estimate"));
    }
    if nu > 0 && nr > 0 && ne >= nr {
        let cs: Vec<DMatrix<C64>> = out
            .kept
            .iter()
            .filter_map(|&l| pinv(&means(exps, r0, nr, l)).map(|rp| means(exps, u0, nu, l) * rp))
            .collect();
        let varies = cs.iter().any(|m| (m - &cs[0]).norm() > 1e-6 * cs[0].norm());
        out.closed_loop = Some(varies);
    }
    if matches!(method, Method::DirectElementwise) {
        let mut worst: f64 = 0.0;
        for &l in &out.kept {
            let x = means(exps, u0, nu, l);
            for j in 0..nu {
                for i in (0..nu).filter(|&i| i != j) {
                    worst = worst.max(x[(i, j)].norm() / x[(j, j)].norm());
                }
            }
        }
        out.cross_input_ratio = Some(worst);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::StateSpace;
    use crate::signal::multisine::{schroeder_phases_for, synthesize};
    use crate::sim::{SimConfig, Start, simulate};
    use crate::testutil::second_order;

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
        for _ in 0..20 {
            c.push(&[1.0]);
        }
        let e = c.finish().unwrap_err().to_string();
        assert!(e.contains("1 transient period(s) are discarded and at least 2 must remain"), "{e}");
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
}

/// The robust method for the best linear approximation (Pintelon & Schoukens 2012, §4.3 and
/// ch. 3 on nonlinear systems): `M` random-phase realisations, each estimated from its
/// periods. The BLA is the mean over realisations; the spread over realisations estimates the
/// total variance (noise + stochastic nonlinear distortion), the realisations' own noise
/// estimates the noise variance, and their difference the nonlinear-distortion variance.
#[derive(Debug, Clone, PartialEq)]
pub struct Robust {
    /// BLA with the total standard deviation (`M − 1` dof) and confidence discs.
    pub bla: Estimated,
    /// Standard deviation of the BLA due to noise alone, `sqrt(Σ_m σ²_m) / M`.
    pub noise_std: Vec<DMatrix<f64>>,
    /// Standard deviation of the BLA due to the stochastic nonlinear distortions,
    /// `sqrt(max(σ²_total − σ²_noise, 0))`.
    pub nonlinear_std: Vec<DMatrix<f64>>,
}

/// Combine the estimates of `M ≥ 2` realisations (same lines kept in each).
pub fn robust(parts: &[Estimate], p: f64) -> Result<Robust> {
    let m = parts.len();
    if m < 2 {
        return Err(Error::usage("the robust method needs at least 2 realisations"));
    }
    if parts.iter().any(|e| e.kept != parts[0].kept) {
        return Err(Error::numerical(
            "the realisations kept different lines (a singular line in one of them)",
        ));
    }
    let lines = parts[0].kept.len();
    let (rows, cols) = parts[0].g.value[0].shape();
    let mf = m as f64;
    let mut out = Robust { bla: empty(), noise_std: Vec::new(), nonlinear_std: Vec::new() };
    for l in 0..lines {
        let mean = parts.iter().fold(DMatrix::<C64>::zeros(rows, cols), |a, e| a + &e.g.value[l])
            / C64::new(mf, 0.0);
        let mut total = DMatrix::zeros(rows, cols);
        let mut noise = DMatrix::zeros(rows, cols);
        for e in parts {
            for i in 0..rows {
                for j in 0..cols {
                    total[(i, j)] += (e.g.value[l][(i, j)] - mean[(i, j)]).norm_sqr() / (mf * (mf - 1.0));
                    noise[(i, j)] += e.g.std[l][(i, j)].powi(2) / (mf * mf);
                }
            }
        }
        let std = total.map(|v: f64| v.sqrt());
        let radius = std.map(|s| s * radius_factor(p, mf - 1.0));
        out.nonlinear_std.push(total.zip_map(&noise, |t: f64, n: f64| (t - n).max(0.0).sqrt()));
        out.noise_std.push(noise.map(|v: f64| v.sqrt()));
        push(&mut out.bla, mean, (std, DMatrix::from_element(rows, cols, mf - 1.0), radius));
    }
    Ok(out)
}

/// Zippered excitation (one experiment whose `n` inputs excite interleaved line sets): turn
/// one experiment's spectra into `n` virtual experiments over groups of lines. Group `g`
/// takes one line per input, `groups[g][e]` the line excited by input `e`, and virtual
/// experiment `e` holds the data of that line — so the usual multi-experiment estimators see
/// an excitation matrix with one dominant direction per column. Column `e` of the estimate at
/// group `g` is then measured at the frequency of line `groups[g][e]`: exact in open loop,
/// and an approximation where the estimator mixes columns (`G = T·CS⁻¹` in closed loop) as far
/// as the response changes between neighbouring lines.
pub fn zipper_regroup(spec: &PeriodSpectra, groups: &[Vec<usize>]) -> Result<Vec<PeriodSpectra>> {
    let n = groups.first().map_or(0, Vec::len);
    if n == 0 || groups.iter().any(|g| g.len() != n || g.iter().any(|&l| l >= spec.lines)) {
        return Err(Error::usage("zipper groups need one valid line per input"));
    }
    Ok((0..n)
        .map(|e| {
            let lines = groups.len();
            let mut data = Vec::with_capacity(spec.channels * spec.periods * lines);
            for ch in 0..spec.channels {
                for p in 0..spec.periods {
                    data.extend(groups.iter().map(|g| spec.get(ch, p, g[e])));
                }
            }
            let mut out = PeriodSpectra::new(spec.channels, spec.periods, lines, data);
            if let Some((m, bins)) = &spec.noise {
                let mut nb = Vec::with_capacity(spec.channels * lines * m);
                for ch in 0..spec.channels {
                    for g in groups {
                        let base = (ch * spec.lines + g[e]) * m;
                        nb.extend_from_slice(&bins[base..base + m]);
                    }
                }
                out.noise = Some((*m, nb));
                out.noise_dof = spec.noise_dof;
                out.noise_scale = spec.noise_scale;
            }
            out
        })
        .collect())
}
