//! Quality of periodic measurements: signal-to-noise ratio per line (eqs. 3.7–3.9), the
//! convergence of the averaged spectra with the number of periods (eq. 4.4), levels at
//! non-excited and detection lines, and normality tests of per-period estimates (§3.8.3).

use super::periodic::PeriodSpectra;
use crate::C64;

/// Per line of one channel: the mean spectrum as a cosine amplitude `2|X̄|/√N`, the sample
/// standard deviation over periods (eq. 3.9; from the noise bins for one period) on the same scale, and `SNR = |X̄|/σ_X`
/// (eq. 3.7, with the sample mean of eq. 3.8).
#[derive(Debug, Clone, PartialEq)]
pub struct LineStats {
    /// `2|X̄(k)|/√N` per line.
    pub amplitude: Vec<f64>,
    /// `2σ_X(k)/√N` per line.
    pub std: Vec<f64>,
    /// `|X̄(k)|/σ_X(k)` per line (infinite without noise).
    pub snr: Vec<f64>,
}

/// [`LineStats`] of `channel` over the periods of `spec` (`n` samples per period).
pub fn line_stats(spec: &PeriodSpectra, channel: usize, n: usize) -> LineStats {
    let scale = 2.0 / (n as f64).sqrt();
    let p = spec.periods;
    let mut out = LineStats { amplitude: Vec::new(), std: Vec::new(), snr: Vec::new() };
    for l in 0..spec.lines {
        let mean = spec.mean(channel, l);
        let var = if p >= 2 {
            (0..p).map(|k| (spec.get(channel, k, l) - mean).norm_sqr()).sum::<f64>() / (p - 1) as f64
        } else {
            one_period_variance(spec, channel, l)
        };
        let sd = var.sqrt();
        out.amplitude.push(scale * mean.norm());
        out.std.push(scale * sd);
        out.snr.push(if sd > 0.0 { mean.norm() / sd } else { f64::INFINITY });
    }
    out
}

/// Variance of one period's DFT at `line` from its noise bins (one-period records), 0 without.
pub fn one_period_variance(spec: &PeriodSpectra, channel: usize, line: usize) -> f64 {
    let m = spec.noise_bins();
    if m == 0 {
        return 0.0;
    }
    let sum: f64 = (0..m).map(|j| spec.noise_bin(channel, line, j).norm_sqr()).sum();
    sum * spec.noise_scale(line) / spec.noise_dof()
}

/// `e_R(m) = Σ_i |X_best(ω_i) − X_m(ω_i)| / |X_best(ω_i)|` for `m = 1..P` (eq. 4.4): the
/// summed relative error of the mean of the first `m` periods against the mean of all `P`.
pub fn convergence(spec: &PeriodSpectra, channel: usize) -> Vec<f64> {
    let p = spec.periods;
    let best: Vec<C64> = (0..spec.lines).map(|l| spec.mean(channel, l)).collect();
    let mut sums = vec![C64::new(0.0, 0.0); spec.lines];
    (1..=p)
        .map(|m| {
            for (l, s) in sums.iter_mut().enumerate() {
                *s += spec.get(channel, m - 1, l);
            }
            sums.iter().zip(&best).map(|(s, b)| (s / m as f64 - b).norm() / b.norm()).sum()
        })
        .collect()
}

/// Lilliefors' test of normality (Lilliefors 1967; the Kolmogorov–Smirnov distance to the
/// normal distribution with the sample's own mean and standard deviation). Returns the
/// statistic `D = max(D⁺, D⁻)` and its p-value by the analytic approximation of Dallal &
/// Wilkinson (1986, *The American Statistician* 40(4)), which is accurate below 0.1 — the
/// region that decides a test at α = 0.05; larger values are capped at 1. `n ≥ 5`.
///
/// # Panics
/// With fewer than 5 samples.
pub fn lilliefors(x: &[f64]) -> (f64, f64) {
    let n = x.len();
    assert!(n >= 5, "Lilliefors' test needs at least 5 samples");
    let nf = n as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
    let mut z: Vec<f64> = x.iter().map(|v| (v - mean) / sd).collect();
    z.sort_by(f64::total_cmp);
    let mut d: f64 = 0.0;
    for (i, zi) in z.iter().enumerate() {
        let p = 0.5 * libm::erfc(-zi / std::f64::consts::SQRT_2);
        d = d.max((i + 1) as f64 / nf - p).max(p - i as f64 / nf);
    }
    // Dallal–Wilkinson: for n > 100 the statistic is rescaled to n = 100
    let (dk, nk) = if n <= 100 { (d, nf) } else { (d * (nf / 100.0).powf(0.49), 100.0) };
    let p = (-7.01256 * dk * dk * (nk + 2.78019) + 2.99587 * dk * (nk + 2.78019).sqrt() - 0.122119
        + 0.974598 / nk.sqrt()
        + 1.67997 / nk)
        .exp();
    (d, p.min(1.0))
}

/// Jarque–Bera test (Jarque & Bera 1980): `JB = n/6·(S² + (K − 3)²/4)` from the sample
/// skewness `S` and kurtosis `K`, asymptotically χ²(2), so `p = e^{−JB/2}`. Meant for large
/// samples (the thesis uses it only when many periods are available).
pub fn jarque_bera(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let m2 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let m3 = x.iter().map(|v| (v - mean).powi(3)).sum::<f64>() / n;
    let m4 = x.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n;
    let s = m3 / m2.powf(1.5);
    let k = m4 / (m2 * m2);
    let jb = n / 6.0 * (s * s + (k - 3.0).powi(2) / 4.0);
    (jb, (-jb / 2.0).exp())
}
