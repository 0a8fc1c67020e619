//! The side outputs of FRF estimation: the measurement report (`frfkit/estimate-report@1`), the
//! convergence curves of eq. (4.4) (`frfkit/convergence@1`) and the local polynomial method's
//! transient and noise (`frfkit/lpm@1`).

use crate::io::envelope::Body;
use serde::{Deserialize, Serialize};

/// What a signal is to an estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// A plant output.
    Output,
    /// A plant input.
    Input,
    /// A reference (closed-loop excitation).
    Reference,
}

/// Schema tag of the estimation report.
pub const REPORT_SCHEMA: &str = "frfkit/estimate-report@1";
/// Schema tag of the convergence file.
pub const CONVERGENCE_SCHEMA: &str = "frfkit/convergence@1";

/// Largest SNR written: a noise-free line (σ = 0) reads as this value.
pub const SNR_CAP: f64 = 1e15;

/// The body of `frfkit/estimate-report@1`: what the measurement looked like, per experiment and signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportFile {
    /// Sample rate in Hz.
    pub fs_hz: f64,
    /// Samples per period.
    pub samples_per_period: usize,
    /// The estimated lines in Hz.
    pub lines_hz: Vec<f64>,
    /// One entry per experiment file.
    pub experiments: Vec<ReportExperiment>,
    /// Normality of the per-period estimates (when asked for).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normality: Option<NormalityReport>,
    /// Noise versus nonlinear distortion of the best linear approximation (with several
    /// realisations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustReport>,
}

/// The robust method's split of the BLA's variance, `[output][input][frequency]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustReport {
    /// Number of random-phase realisations.
    pub realisations: usize,
    /// The estimated lines in Hz.
    pub freq_hz: Vec<f64>,
    /// Standard deviation of the BLA due to noise.
    pub noise_std: Vec<Vec<Vec<f64>>>,
    /// Standard deviation of the BLA due to stochastic nonlinear distortions.
    pub nonlinear_std: Vec<Vec<Vec<f64>>>,
}

/// One experiment of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportExperiment {
    /// The file.
    pub file: String,
    /// Periods used.
    pub periods: usize,
    /// Periods discarded at the start.
    pub transient_periods: usize,
    /// Per signal, at the lines: amplitude, spread and SNR (eqs. 3.7–3.9).
    pub channels: Vec<ReportChannel>,
    /// Frequencies of the non-excited bins up to the highest line.
    pub non_excited_hz: Vec<f64>,
    /// Frequencies of the detection lines of an odd / random-odd design.
    pub detection_hz: Vec<f64>,
    /// Steady-state check of the record (when there was something to compare).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transient: Option<TransientReport>,
    /// Nonlinear-distortion summary per output (odd and random-odd designs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distortion: Vec<DistortionReport>,
}

/// Which steady-state check was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransientKind {
    /// First kept period against the later ones at the non-excited bins.
    FirstPeriod,
    /// One period: a smooth component fitted to the noise bins.
    OnePeriod,
}

/// The steady-state check of one record: the worst channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransientReport {
    /// Which check.
    pub check: TransientKind,
    /// The channel with the largest level relative to its critical value.
    pub channel: String,
    /// First period over later ones (dB), or the smooth component over the noise (dB).
    pub level_db: f64,
    /// The level noise alone exceeds with probability ≈ 0.001, in dB.
    pub critical_db: f64,
    /// The transient's power per non-excited bin over the lines' mean power, in dB.
    pub relative_db: f64,
    /// `false` when the record is clearly not in steady state (the warning).
    pub steady: bool,
}

/// Verdict of a distortion summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistortionVerdict {
    /// No significant distortion.
    Linear,
    /// Distortion detected below the threshold.
    LinearEnough,
    /// Odd-order distortion dominates.
    OddDominates,
    /// Even-order distortion dominates.
    EvenDominates,
}

/// The nonlinear-distortion summary of one output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistortionReport {
    /// Column name.
    pub channel: String,
    /// The verdict.
    pub verdict: DistortionVerdict,
    /// Excess odd power over the output at the excited lines, dB (absent: not significant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub odd_db: Option<f64>,
    /// Excess even power over the output at the excited lines, dB (absent: not significant,
    /// or not separable with one period).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub even_db: Option<f64>,
    /// The threshold of "linear enough", dB.
    pub threshold_db: f64,
    /// Why.
    pub reason: String,
    /// Levels per band.
    pub bands: Vec<DistortionBand>,
}

/// Levels in one band: RMS cosine amplitudes (absent where the band has no such bin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistortionBand {
    /// Lowest frequency, Hz.
    pub f_lo_hz: f64,
    /// Highest frequency, Hz.
    pub f_hi_hz: f64,
    /// Above the excited band (where the harmonics land).
    pub above_band: bool,
    /// At the excited lines.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excited_level: Option<f64>,
    /// At the odd non-excited bins.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub odd_level: Option<f64>,
    /// At the even bins.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub even_level: Option<f64>,
    /// Noise level of the period mean (two or more periods).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_level: Option<f64>,
    /// Number of odd non-excited bins.
    pub odd_bins: usize,
    /// Number of even bins.
    pub even_bins: usize,
}

/// One signal of one experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportChannel {
    /// Column name.
    pub name: String,
    /// What the signal is to the estimate.
    pub role: Role,
    /// Cosine amplitude of the period mean `2|X̄|/√N` per line.
    pub amplitude: Vec<f64>,
    /// Sample standard deviation over periods (eq. 3.9), same scale.
    pub std: Vec<f64>,
    /// `|X̄|/σ_X` per line (eq. 3.7), capped at [`SNR_CAP`].
    pub snr: Vec<f64>,
    /// RMS over periods of the amplitude at each non-excited bin (noise, leakage, distortion).
    pub non_excited_level: Vec<f64>,
    /// Amplitude of the period mean at each detection line.
    pub detection_level: Vec<f64>,
    /// Standard deviation of that mean from the spread over periods (the noise floor there).
    pub detection_noise: Vec<f64>,
}

/// Lilliefors (and, with many periods, Jarque–Bera) tests of the per-period estimates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalityReport {
    /// Significance level.
    pub alpha: f64,
    /// Per line: `[output][input]` p-values of the real and imaginary parts.
    pub lines: Vec<NormalityLine>,
    /// Number of (line, element) cases where either part is rejected.
    pub rejected: usize,
    /// Number of (line, element) cases tested.
    pub tested: usize,
}

/// Normality at one line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalityLine {
    /// Line frequency in Hz.
    pub freq_hz: f64,
    /// Lilliefors p-values of the real parts, `[output][input]`.
    pub lilliefors_re: Vec<Vec<f64>>,
    /// Lilliefors p-values of the imaginary parts.
    pub lilliefors_im: Vec<Vec<f64>>,
    /// Jarque–Bera p-values of the real parts (30 periods or more).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jarque_bera_re: Option<Vec<Vec<f64>>>,
    /// Jarque–Bera p-values of the imaginary parts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jarque_bera_im: Option<Vec<Vec<f64>>>,
}

/// The body of `frfkit/convergence@1`: `e_R(m)` of eq. (4.4) per experiment and signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceFile {
    /// One series per experiment and output.
    pub series: Vec<ConvergenceSeries>,
}

/// One `e_R(m)` curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceSeries {
    /// Experiment file.
    pub file: String,
    /// Signal.
    pub channel: String,
    /// `e_R(m)` for `m = 1..P`.
    pub e_r: Vec<f64>,
}

/// Schema tag of the LPM side output.
pub const LPM_SCHEMA: &str = "frfkit/lpm@1";

/// The body of `frfkit/lpm@1`: the transient term and output noise level the local polynomial method
/// separated from the FRF, per output and bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LpmFile {
    /// Output names.
    pub outputs: Vec<String>,
    /// Frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// Transient term `T(k)` (scaled like the DFT of eq. 3.1), real part `[output][frequency]`.
    pub transient_re: Vec<Vec<f64>>,
    /// Imaginary part.
    pub transient_im: Vec<Vec<f64>>,
    /// Standard deviation of the output noise per bin, `sqrt(C_v,ii)`, same scale.
    pub noise_std: Vec<Vec<f64>>,
    /// Polynomial degree.
    pub degree: usize,
    /// Half-width of the local window.
    pub half_width: usize,
    /// Noise degrees of freedom per window.
    pub dof: f64,
}

impl Body for ReportFile {
    const SCHEMA: &'static str = REPORT_SCHEMA;
}

impl Body for ConvergenceFile {
    const SCHEMA: &'static str = CONVERGENCE_SCHEMA;
}

impl Body for LpmFile {
    const SCHEMA: &'static str = LPM_SCHEMA;
}
