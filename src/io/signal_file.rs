//! `frfkit/signal@1`: a designed excitation — sample rate, period, lines, per-channel
//! amplitudes and phases, directions and the experiment files — as written by `design-signal`
//! and read by `estimate-frf`, `simulate` and `variator` experiments. The body is plain data
//! here; `signal::Signal::to_file` builds it.

use super::envelope::{Body, Envelope};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema tag of the signal format.
pub const SIGNAL_SCHEMA: &str = "frfkit/signal@1";

/// The kind of excitation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SignalKind {
    /// Sum of cosines at chosen lines, eq. (3.28).
    Multisine,
    /// Periodic up-and-down swept sine, eq. (3.27).
    SweptSine,
    /// Maximum-length pseudo-random binary sequence.
    Prbs,
    /// Pseudo-random multi-level signal.
    Prms,
}

/// How a multisine's phases were chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhaseRule {
    /// Schroeder phases.
    Schroeder,
    /// Independent uniform phases from the seed.
    Random,
}

/// Which requested lines a multisine excites.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineSetName {
    /// Every requested line.
    Full,
    /// Odd harmonics only.
    Odd,
    /// Odd harmonics with one random line per group left out.
    RandomOdd,
}

/// Odd or even harmonic index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Parity {
    /// `k` odd.
    Odd,
    /// `k` even.
    Even,
}

/// The body of `frfkit/signal@1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalFile {
    /// The kind of excitation.
    pub kind: SignalKind,
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Samples per period `N`.
    pub samples_per_period: usize,
    /// Period in seconds, `N/fs`.
    pub period_s: f64,
    /// Periods per experiment file.
    pub periods: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Kind-specific design parameters.
    pub design: DesignParams,
    /// Listed lines: excited lines (multisine) or the lines in band (broadband kinds).
    pub lines: LineList,
    /// Requested lines left unexcited (odd / random-odd multisines).
    pub detection_lines: DetectionList,
    /// Per-channel amplitudes, phases and metrics.
    pub channels: Vec<ChannelFile>,
    /// Direction matrix `[channel][experiment]`.
    pub directions: Vec<Vec<f64>>,
    /// Condition number of the direction matrix (absent when rank-deficient).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub directions_condition: Option<f64>,
    /// The experiment files written, one per direction.
    pub experiments: Vec<ExperimentRef>,
}

/// Kind-specific design parameters; fields that do not apply are absent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignParams {
    /// Multisine phases.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<PhaseRule>,
    /// Multisine line set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line_set: Option<LineSetName>,
    /// Random-odd group size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<usize>,
    /// Amplitude profile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// Crest-factor minimisation iterations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crest_iterations: Option<usize>,
    /// Zippered line sets (one experiment, interleaved lines per channel).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zipper: Option<bool>,
    /// Swept sine: start frequency in Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_start_hz: Option<f64>,
    /// Swept sine: stop frequency in Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_stop_hz: Option<f64>,
    /// PRBS register length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<u32>,
    /// PRBS feedback taps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taps: Option<Vec<u32>>,
    /// PRBS / PRMS samples per bit or level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clock_samples: Option<usize>,
    /// PRMS number of levels (absent: continuous).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub levels: Option<usize>,
    /// PRBS / PRMS band of the listed lines.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<[f64; 2]>,
    /// Largest `|r|` over experiments and channels, offsets excluded.
    pub peak: f64,
}

/// Lines as harmonic index and frequency.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineList {
    /// Harmonic indices `k`.
    pub k: Vec<usize>,
    /// Frequencies `k·fs/N` in Hz.
    pub freq_hz: Vec<f64>,
}

/// Detection lines.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectionList {
    /// Harmonic indices.
    pub k: Vec<usize>,
    /// Frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// Odd or even harmonic, per line.
    pub kind: Vec<Parity>,
}

/// One excitation channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelFile {
    /// Column name in the experiment CSV.
    pub name: String,
    /// Operating-point offset added to the samples.
    pub offset: f64,
    /// Cosine amplitude `A_l` per listed line.
    pub amplitude: Vec<f64>,
    /// Phase `φ_l` in radians per listed line.
    pub phase_rad: Vec<f64>,
    /// Metrics of the base waveform.
    pub metrics: Metrics,
    /// Crest-factor minimisation outcome.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crest_optimization: Option<CrestReport>,
}

/// One experiment file of the set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentRef {
    /// File name, relative to the signal JSON's directory.
    pub file: String,
    /// Direction vector (one entry per channel).
    pub direction: Vec<f64>,
}

impl Body for SignalFile {
    const SCHEMA: &'static str = SIGNAL_SCHEMA;
}

/// Quality measures of one period of one excitation channel (§3.4.4; computed by
/// `signal::metrics::metrics`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// `max |u(n)|` over the period.
    pub peak: f64,
    /// `u_RMS = sqrt(1/N Σ u(n)²)`, eq. (3.25).
    pub rms: f64,
    /// Total power `P_T = 1/N Σ u(n)² = 1/N Σ_k |U(k)|²` (eq. 3.23 with Parseval).
    pub power_total: f64,
    /// Power in the band of interest `P_i`: the lines of interest `F`, both signs of frequency.
    pub power_in_band: f64,
    /// `P_i / P_T`.
    pub power_ratio: f64,
    /// Plain crest factor `max|u| / u_RMS`.
    pub crest_factor: f64,
    /// Crest factor of eq. (3.24), `max|u| / (u_RMS·sqrt(P_i/P_T))`: the peak relative to the
    /// effective (in-band) RMS `u_RMSe`.
    pub crest_factor_effective: f64,
    /// Time factor of eq. (3.26), `max_{k∈F} 0.5·Cr²·u²_RMSe / |U_k|²`, where `|U_k|` is the RMS
    /// value of the component at line `k` (`|U_k|² = 2|U(k)|²/N` in the scaling of eq. 3.1), so
    /// that a single sine has `Tf = 1` (Pintelon & Schoukens' normalisation).
    pub time_factor: f64,
}

/// Outcome of crest-factor minimisation (the `crest_optimization` object of `frfkit/signal@1`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrestReport {
    /// Crest factor `max|u|/u_RMS` of the starting phases.
    pub before: f64,
    /// Crest factor after minimisation.
    pub after: f64,
    /// Iterations run.
    pub iterations: usize,
}

impl SignalFile {
    /// Read and check a signal file (`-`: standard input); errors name the file.
    ///
    /// # Errors
    /// When the file cannot be read, is not `frfkit/signal@1`, or is inconsistent
    /// ([`SignalFile::check`]).
    pub fn read(path: &Path) -> Result<SignalFile> {
        let s = Envelope::<SignalFile>::read(path)?.body;
        s.check().map_err(|e| e.context(path.display()))?;
        Ok(s)
    }

    /// Check the file's own consistency: lines at `k·fs/N` below fs/2, one amplitude and phase
    /// per line and channel, one direction row per channel.
    ///
    /// # Errors
    /// Invalid data naming what is inconsistent.
    pub fn check(&self) -> Result<()> {
        if !(self.fs_hz > 0.0 && self.samples_per_period >= 2) {
            return Err(Error::data("fs_hz must be positive and samples_per_period ≥ 2"));
        }
        if self.lines.k.len() != self.lines.freq_hz.len() {
            return Err(Error::data("lines.k and lines.freq_hz differ in length"));
        }
        for (&k, &f) in self.lines.k.iter().zip(&self.lines.freq_hz) {
            let expect = k as f64 * self.fs_hz / self.samples_per_period as f64;
            if (f - expect).abs() > 1e-9 * expect.max(1.0) || 2 * k >= self.samples_per_period || k == 0 {
                return Err(Error::data(format!("line k = {k} at {f} Hz is not k·fs/N below fs/2")));
            }
        }
        for c in &self.channels {
            if c.amplitude.len() != self.lines.k.len() || c.phase_rad.len() != self.lines.k.len() {
                return Err(Error::data(format!(
                    "channel '{}': one amplitude and phase per line needed",
                    c.name
                )));
            }
        }
        if self.directions.len() != self.channels.len() {
            return Err(Error::data("directions needs one row per channel"));
        }
        Ok(())
    }
}
