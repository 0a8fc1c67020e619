//! Streaming records into period spectra at the lines, with the full-record noise bins (module
//! doc of [`super`]).

use super::PeriodSpectra;
use crate::C64;
use crate::error::{Error, Result};
use crate::spectral::PeriodDft;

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
    /// Noise bins `D` asked for.
    noise_bins: usize,
    /// Noise-bin accumulators `a_d(n)`, `[d−1][channel][n]`: `min(D, P − 1)` of them, made
    /// when `P` is set (empty without noise bins).
    acc: Vec<Vec<Vec<C64>>>,
    /// Number of kept periods `P`, needed from the second kept period on.
    kept_periods: Option<usize>,
    /// Sum of squares of each channel's kept samples.
    squares: Vec<f64>,
}

impl PeriodCollector {
    /// Periods of `n` samples, DFT bins `bins`, `channels` values per row, the first
    /// `transient` periods discarded. With `noise_bins = D > 0`, also collect the
    /// full-record noise bins `kP ± 1..D` (at most `P − 1` are used, and only those are
    /// allocated: memory `16·min(D, P − 1)·channels·n` bytes, at most 16 bytes per sample of the
    /// record); this needs the number of kept periods `P`
    /// ([`PeriodCollector::set_kept_periods`]) before the first kept period completes.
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
            noise_bins,
            acc: Vec::new(),
            kept_periods: None,
            squares: vec![0.0; channels],
        }
    }

    /// Tell the collector how many periods will be kept (`rows/N − transient`).
    pub fn set_kept_periods(&mut self, p: usize) {
        self.kept_periods = Some(p);
        let d = self.noise_bins.min(p.saturating_sub(1));
        self.acc = vec![vec![vec![C64::new(0.0, 0.0); self.n]; self.buf.len()]; d];
    }

    /// `true` when the next row completes a kept period that needs `P` and `P` is unknown.
    pub fn wants_kept_periods(&self) -> bool {
        self.noise_bins > 0
            && self.kept_periods.is_none()
            && self.fill + 1 == self.n
            && self.seen >= self.skip
    }

    /// Add one row (one value per channel).
    ///
    /// # Panics
    /// When noise bins are collected and the kept periods were not set
    /// ([`PeriodCollector::set_kept_periods`]) before the first kept period completes.
    pub fn push(&mut self, row: &[f64]) {
        if self.seen >= self.skip {
            for ((b, &v), s) in self.buf.iter_mut().zip(row).zip(self.squares.iter_mut()) {
                b[self.fill] = v;
                *s += v * v;
            }
        }
        self.fill += 1;
        if self.fill == self.n {
            if self.seen >= self.skip {
                assert!(
                    self.noise_bins == 0 || self.kept_periods.is_some(),
                    "set_kept_periods before the first kept period"
                );
                for (b, o) in self.buf.iter().zip(self.out.iter_mut()) {
                    self.dft.transform(b, o);
                }
                let kept = self.seen - self.skip;
                for (d0, acc_d) in self.acc.iter_mut().enumerate() {
                    // a_d(n) += e^{−j2πdp/P}·x_p(n); the first kept period has phase 1
                    let ph = if kept == 0 {
                        C64::new(1.0, 0.0)
                    } else {
                        let p = self.kept_periods.expect("set_kept_periods before the first kept period");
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

    /// Finish: the record must hold a whole number of periods and at least `transient + 1`
    /// of them (one kept period needs its noise from non-excited bins).
    ///
    /// # Errors
    /// A record that is not a whole number of periods, or that keeps no period after the
    /// transient.
    pub fn finish(self) -> Result<PeriodSpectra> {
        let rows = self.seen * self.n + self.fill;
        if self.fill != 0 {
            return Err(Error::data(format!(
                "{rows} samples are not a whole number of periods of {} samples ({} periods and {} samples); trim the record or check the period",
                self.n, self.seen, self.fill
            ))
            .with_field("period_samples"));
        }
        if self.seen < self.skip + 1 {
            return Err(Error::data(format!(
                "{} period(s) of {} samples and {} transient period(s) to discard: none remains",
                self.seen, self.n, self.skip
            )));
        }
        let periods = self.seen - self.skip;
        let channels = self.out.len();
        let lines = self.bins.len();
        let noise = if self.noise_bins == 0 {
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
        let kept_samples = (periods * self.n) as f64;
        let ms = self.squares.iter().map(|s| s / kept_samples).collect();
        let spec = PeriodSpectra::new(channels, periods, lines, data).with_mean_square(ms);
        Ok(match noise {
            Some((m, values)) if m > 0 => spec.with_record_noise(m, values),
            _ => spec,
        })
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
