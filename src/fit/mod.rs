//! Parametric models from data: rational fits of FRFs ([`fit_frf`]) and Kung's approximate
//! realisation from impulse or step responses ([`kung`]).
//!
//! # Rational fit of an FRF (§3.1, §3.9.1, §4.7)
//!
//! All elements of an `ny × nu` FRF share one denominator of degree `n` (common poles, one `A`);
//! every element has its own numerator of degree `n − ρ` (relative degree `ρ`). The fit
//! minimises the weighted complex error
//!
//! ```text
//! V = Σ_e Σ_l |w_el · (H_e(f_l) − Ĥ_e(f_l))|²,   w = 1/σ (ML-like) or 1/|H| (relative error)
//! ```
//!
//! in three stages (Pintelon & Schoukens, *System Identification: A Frequency Domain
//! Approach*, 2nd ed. 2012, §9.8–9.11):
//!
//! 1. **Levy's linearisation** `min Σ |w (N_e − H_e D)|²` — carried out, as the first
//!    iteration of stage 2, in a partial-fraction basis over starting poles spread over the
//!    band, instead of the ill-conditioned monomial basis;
//! 2. **Sanathanan–Koerner iterations**: the linearised problem re-weighted by the previous
//!    denominator, `min Σ |w (N_e − H_e D)/D_prev|²`. In the partial-fraction basis of the
//!    previous poles this is the pole identification of *vector fitting* (Gustavsen & Semlyen
//!    1999), whose equivalence to SK is shown by Hendrickx & Dhaene, IEEE Trans. Power Delivery
//!    21(1), 2006. Unstable poles are reflected after every iteration when stability is forced;
//! 3. **Levenberg–Marquardt** on the true weighted cost `V`, with the residues projected out
//!    (variable projection, [`lm`]).
//!
//! **Conditioning.** Continuous models are fitted in the scaled variable `s/ω₀`
//! (`ω₀ = 2π·f_max`), discrete models in `z` on the unit circle; the basis `1/(p − q)` over
//! poles inside the band has columns of comparable size, every least-squares matrix is
//! column-scaled and solved by QR, and the 2-norm condition numbers of the scaled matrices are
//! reported ([`FitReport::condition_sk`], [`FitReport::condition_residues`]).
//!
//! **Realisation.** The fitted model `Σ_k R_k/(p − q_k) + D` is realised by Gilbert's method:
//! every pole contributes `rank R_k` states, from the SVD of its residue matrix (Kailath,
//! *Linear Systems*, 1980, §6.1), which is minimal for distinct poles. Singular values below
//! `rank_tol·σ₁` are dropped (a model-reduction choice reported in the file).

pub mod basis;
#[doc(hidden)]
pub mod figures;
mod init;
pub mod kung;
pub mod lm;
mod realise;
mod realization;
mod report;
mod stage;

use crate::C64;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::{Domain, Rational, StateSpace};

pub use realization::{RealizationOutput, RealizationRequest, realization};
use serde::{Deserialize, Serialize};
pub use stage::{FitOutput, FitRequest, fit, summary};

use std::f64::consts::TAU;

/// Zeros farther than this multiple of the frequency scale (continuous: `ω₀` in rad/s;
/// discrete: 1) are numerically at infinity — a vanishing leading numerator coefficient —
/// and are not reported.
pub const ZERO_AT_INFINITY: f64 = 1e6;

/// Floor of the relative weighting, relative to the largest magnitude in the FRF.
pub const RELATIVE_FLOOR: f64 = 1e-6;

/// How the complex error of each line is weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// `1/σ` when the FRF carries `std`, else relative.
    Auto,
    /// `1/σ` (maximum-likelihood-like for Gaussian noise on the FRF).
    Std,
    /// `1/max(|H|, 1e-6·max|H|)` (relative error; equal weight for every decade of magnitude,
    /// floored at [`RELATIVE_FLOOR`] of the largest magnitude of all elements and lines).
    Relative,
    /// 1 (absolute error).
    Uniform,
}

impl Weighting {
    /// Name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Auto => "auto",
            Weighting::Std => "std",
            Weighting::Relative => "relative",
            Weighting::Uniform => "uniform",
        }
    }
}

/// Options of [`fit_frf`].
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// Degree `n` of the common denominator.
    pub order: usize,
    /// Continuous, or discrete with the sample time.
    pub domain: Domain,
    /// Relative degree `ρ = n − deg(numerator)`; 0 allows a feed-through `D`.
    pub relative_degree: usize,
    /// Keep every pole stable (reflect in SK, constrained parametrisation in LM).
    pub stable: bool,
    /// Line weighting.
    pub weighting: Weighting,
    /// Extra weight factors `(f_lo, f_hi, factor)` for lines in `[f_lo, f_hi]` Hz (0 drops them).
    pub band_weights: Vec<(f64, f64, f64)>,
    /// Maximum SK iterations.
    pub sk_iterations: usize,
    /// Maximum accepted LM steps (0: no refinement).
    pub lm_iterations: usize,
    /// Relative singular-value threshold of the residue matrices in the realisation.
    pub rank_tol: f64,
}

impl FitOptions {
    /// Defaults for an order and a domain: strictly proper (`ρ = 1`), stable, auto weighting,
    /// 50 SK iterations, 200 LM steps, rank tolerance 1e-8.
    pub fn new(order: usize, domain: Domain) -> Self {
        FitOptions {
            order,
            domain,
            relative_degree: 1,
            stable: true,
            weighting: Weighting::Auto,
            band_weights: Vec::new(),
            sk_iterations: 50,
            lm_iterations: 200,
            rank_tol: 1e-8,
        }
    }
}

/// A pole as reported: value, and the natural frequency and damping of the equivalent
/// continuous pole (`s = ln(z)/dt` for discrete models).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoleInfo {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// Natural frequency `|s|/2π` in Hz.
    pub f_hz: f64,
    /// Damping ratio `−Re(s)/|s|`.
    pub zeta: f64,
}

/// A complex number in a file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// How well one element is fitted, over the fitted lines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementFit {
    /// Output name.
    pub output: String,
    /// Input name.
    pub input: String,
    /// RMS of `|Ĥ − H|/|H|`.
    pub rms_rel: f64,
    /// Maximum of `|Ĥ − H|/|H|`.
    pub max_rel: f64,
    /// RMS of the magnitude error `20·log10|Ĥ/H|` in dB.
    pub rms_db: f64,
    /// Largest absolute magnitude error in dB.
    pub max_db: f64,
    /// RMS of the phase error `arg(Ĥ/H)` in degrees.
    pub rms_deg: f64,
    /// Largest absolute phase error in degrees.
    pub max_deg: f64,
    /// Finite zeros of this element of the realised model (the reduction of its system
    /// pencil, [`StateSpace::element_zeros`]; continuous: s-plane, discrete: z-plane); zeros
    /// beyond [`ZERO_AT_INFINITY`] are omitted.
    pub zeros: Vec<Complex>,
}

/// One mode (real pole or complex pair): its uncertainty and the F-test of the model
/// without it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeTest {
    /// Natural frequency of the mode in Hz.
    pub f_hz: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Standard deviation of `f_hz` from the linearised covariance of the pole parameters,
    /// `s²(JᵀJ)⁻¹` with `s² = V/ν` (absent when `JᵀJ` is singular).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_hz_std: Option<f64>,
    /// Standard deviation of `zeta`, likewise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zeta_std: Option<f64>,
    /// `F = (ΔV/κ)/(V/ν)`: cost increase per removed parameter over the residual variance
    /// (absent when the mode cannot be removed: fewer poles than the relative degree).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_statistic: Option<f64>,
    /// `P(F(κ, ν) ≥ F)`: large values mean the mode is not supported by the data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_value: Option<f64>,
    /// Singular values of the mode's residue matrix (their count above the rank tolerance is
    /// the number of states the mode contributes, twice that for a pair).
    pub residue_singular_values: Vec<f64>,
}

/// How well a fitted model follows the data, in three grades.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Grade {
    /// The model follows the data to the noise (with `std`) or to a few per cent.
    Good,
    /// Visible model error.
    Fair,
    /// The model does not follow the data: the fit failed at this order or relative degree.
    Poor,
}

/// Thresholds of [`FitVerdict`]: `2V/ν` over its error-free value with `std` weighting
/// (good ≤ 2, poor > 10), and the median relative error `|Ĥ − H|/|H|` otherwise (good ≤ 5 %,
/// poor > 20 %). The median, not the rms: at the antiresonances of a lightly damped structure
/// the data are mostly noise, so even the true system has a large rms relative error there.
pub const VERDICT_THRESHOLDS: [(f64, f64); 2] = [(2.0, 10.0), (0.05, 0.2)];

/// The fit's verdict: the grade, the number it is read from and its thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitVerdict {
    /// `good`, `fair` or `poor`.
    pub grade: Grade,
    /// What `value` is: `normalised-cost-ratio` (`2V/ν` over its error-free value; std
    /// weighting) or `median-relative-error` (every other weighting).
    pub criterion: String,
    /// The number graded.
    pub value: f64,
    /// At or below: good.
    pub good_below: f64,
    /// Above: poor.
    pub poor_above: f64,
    /// The median over elements and fitted lines of `|Ĥ − H|/|H|`.
    pub median_rel: f64,
    /// When the grade is not good: the order and relative degree that did best among those
    /// tried (the order + 2 and + 4, and relative degree 0), if one did better.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub suggestion: Option<OrderSuggestion>,
}

/// An order and relative degree that fit better (see [`FitVerdict::suggestion`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrderSuggestion {
    /// The order.
    pub order: usize,
    /// The relative degree.
    pub relative_degree: usize,
    /// Its verdict's value (same criterion).
    pub value: f64,
    /// Its grade.
    pub grade: Grade,
}

impl FitVerdict {
    /// Grade `value` by the criterion's thresholds ([`VERDICT_THRESHOLDS`]).
    pub fn grade_of(std_weighted: bool, value: f64) -> Grade {
        let (good, poor) = VERDICT_THRESHOLDS[usize::from(!std_weighted)];
        if value <= good {
            Grade::Good
        } else if value <= poor || value.is_nan() {
            Grade::Fair
        } else {
            Grade::Poor
        }
    }
}

/// How a model was fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FitMethod {
    /// Levy's linearisation, Sanathanan–Koerner iterations, Levenberg–Marquardt.
    #[serde(rename = "sk+lm")]
    SkLm,
}

/// Everything `fit` reports next to the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitReport {
    /// The method: Levy → Sanathanan–Koerner (partial-fraction basis) → Levenberg–Marquardt.
    pub method: FitMethod,
    /// Degree of the common denominator.
    pub order: usize,
    /// Relative degree of every element.
    pub relative_degree: usize,
    /// Number of states of the realisation.
    pub states: usize,
    /// Weighting used: `std`, `relative` or `uniform` (never `auto`: it is resolved).
    pub weighting: Weighting,
    /// Whether the poles were kept stable.
    pub stable: bool,
    /// Lines fitted (weight > 0).
    pub lines: usize,
    /// Fitted frequency range in Hz.
    pub freq_range_hz: [f64; 2],
    /// Frequency scale `ω₀` in rad/s (continuous fits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_scale_rad_s: Option<f64>,
    /// SK iterations run, and whether `max|σ − 1| < 1e-10` was reached.
    pub sk_iterations: usize,
    /// SK converged.
    pub sk_converged: bool,
    /// Accepted LM steps.
    pub lm_iterations: usize,
    /// Weighted cost `V` after SK.
    pub cost_sk: f64,
    /// Weighted cost `V` of the final model.
    pub cost: f64,
    /// Real degrees of freedom `ν = 2·lines·elements − parameters`.
    pub dof: usize,
    /// `2V/ν`: about 1 when `std` weighting is used and the model explains the data up to
    /// the noise; much larger means model error.
    pub normalised_cost: f64,
    /// What `2V/ν` of a model without error is expected to be with `std` weighting: 1 for a
    /// known σ, `ν_c/(ν_c − 1)` for σ estimated with `ν_c` complex degrees of freedom (the
    /// FRF's `dof`), since `|e|²/σ̂² ~ F(2, 2ν_c)` has that mean. SISO fits only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_normalised_cost: Option<f64>,
    /// Largest condition number of the (column-scaled) SK least-squares systems.
    pub condition_sk: f64,
    /// Largest condition number of the residue least-squares systems of the final poles.
    pub condition_residues: f64,
    /// Poles of the model.
    pub poles: Vec<PoleInfo>,
    /// Significance of every mode.
    pub modes: Vec<ModeTest>,
    /// Per-element fit quality and zeros, `[output][input]` order.
    pub elements: Vec<ElementFit>,
    /// The verdict: good, fair or poor, with an order suggestion when not good (absent in
    /// files written before it was added).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<FitVerdict>,
    /// Warnings (also printed by the CLI).
    pub warnings: Vec<String>,
}

/// A fitted model.
#[derive(Debug, Clone)]
pub struct Fit {
    /// Minimal (Gilbert) state-space realisation.
    pub model: StateSpace,
    /// The transfer function for a SISO fit.
    pub transfer_function: Option<Rational>,
    /// Diagnostics.
    pub report: FitReport,
}

impl Fit {
    /// The model file: the state space, the SISO transfer function and the report.
    pub fn to_file(&self, description: Option<String>) -> crate::io::model_file::ModelFile {
        let mut file = self.model.to_file(description);
        file.transfer_function = self.transfer_function.as_ref().map(Rational::to_file);
        file.fit = serde_json::to_value(&self.report).ok();
        file
    }
}

/// Natural frequency (Hz) and damping of a pole in `domain`.
pub fn pole_info(q: C64, domain: Domain) -> PoleInfo {
    let s = match domain {
        Domain::Continuous => q,
        Domain::Discrete { dt } => q.ln() / dt,
    };
    let wn = s.norm();
    PoleInfo { re: q.re, im: q.im, f_hz: wn / TAU, zeta: if wn > 0.0 { -s.re / wn } else { 1.0 } }
}

/// Relative, dB and degree errors of a model response against data.
pub fn element_errors(model: &[C64], data: &[C64]) -> (f64, f64, f64, f64, f64, f64) {
    let (mut sr, mut mr, mut sd, mut md, mut sp, mut mp) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut count = 0usize;
    // lines where the data are exactly zero have no relative error; they are skipped
    for (m, d) in model.iter().zip(data).filter(|(_, d)| d.norm() > 0.0) {
        count += 1;
        let ratio = m / d;
        let rel = (m - d).norm() / d.norm();
        let db = 20.0 * ratio.norm().max(1e-300).log10();
        let deg = ratio.arg().to_degrees();
        sr += rel * rel;
        sd += db * db;
        sp += deg * deg;
        mr = mr.max(rel);
        md = md.max(db.abs());
        mp = mp.max(deg.abs());
    }
    let n = count.max(1) as f64;
    ((sr / n).sqrt(), mr, (sd / n).sqrt(), md, (sp / n).sqrt(), mp)
}

/// The residual `H − Ĥ` of `model` at the lines of `frf` (with the data's `std`, so that the
/// two can be compared), e.g. for plotting.
///
/// # Errors
/// A model that cannot be evaluated at the lines or maps other channels.
pub fn residual(frf: &Frf, model: &StateSpace) -> Result<Frf> {
    let m = Frf::from_model(model, &frf.freq_hz)?;
    if m.shape() != frf.shape() {
        return Err(Error::usage("the model and the FRF have different inputs or outputs"));
    }
    let mut r = Frf::new(
        frf.inputs.clone(),
        frf.outputs.clone(),
        frf.freq_hz.clone(),
        frf.response.iter().zip(&m.response).map(|(h, g)| h - g).collect(),
    )?;
    r.std = frf.std.clone();
    Ok(r)
}

/// Fit a common-denominator rational model to every element of `frf` (module doc): the
/// problem set up and Levy/SK from the starting poles, the poles refined by
/// Levenberg–Marquardt ([`lm`]), realised by Gilbert's method and reported with their
/// uncertainty and significance (in the private stages `init`, `lm::polish`, `realise`,
/// `report`).
///
/// # Errors
/// An order or relative degree the lines cannot support, a line above the Nyquist frequency of
/// a discrete model, std weighting without (or with zero) std, an FRF that is zero at every
/// fitted line, SK losing poles, and a realisation that fails.
pub fn fit_frf(frf: &Frf, opts: &FitOptions) -> Result<Fit> {
    let mut fit = fit_once(frf, opts)?;
    let Some(verdict) = fit.report.verdict.as_mut() else { return Ok(fit) };
    if verdict.grade == Grade::Good {
        return Ok(fit);
    }
    // an order suggestion: the simplest of the neighbouring structures with the best grade
    // (or, at an equal grade, a value at most half the fit's)
    let (n, rho) = (opts.order, opts.relative_degree);
    let mut candidates = Vec::new();
    for order in [n, n + 2, n + 4] {
        for r in [rho, 0] {
            if (order, r) != (n, rho) && !candidates.contains(&(order, r)) {
                candidates.push((order, r));
            }
        }
    }
    let std_weighted = fit.report.weighting == Weighting::Std;
    let mut best: Option<OrderSuggestion> = None;
    for (order, relative_degree) in candidates {
        let trial = FitOptions { order, relative_degree, ..opts.clone() };
        let Ok(other) = fit_once(frf, &trial) else { continue };
        let Some(v) = other.report.verdict else { continue };
        let beats = |s: &OrderSuggestion| {
            (v.grade as u8) < (s.grade as u8) || (v.grade == s.grade && v.value <= 0.5 * s.value)
        };
        let current =
            OrderSuggestion { order: n, relative_degree: rho, value: verdict.value, grade: verdict.grade };
        if beats(best.as_ref().unwrap_or(&current)) {
            best = Some(OrderSuggestion {
                order,
                relative_degree,
                value: v.value,
                grade: FitVerdict::grade_of(std_weighted, v.value),
            });
        }
    }
    if let Some(s) = &best {
        fit.report.warnings.push(format!(
            "order {} with relative degree {} fits better ({}: {} {}, against {})",
            s.order,
            s.relative_degree,
            match s.grade {
                Grade::Good => "good",
                Grade::Fair => "fair",
                Grade::Poor => "poor",
            },
            verdict.criterion,
            crate::error::show_rounded(s.value, 4),
            crate::error::show_rounded(verdict.value, 4)
        ));
    }
    verdict.suggestion = best;
    Ok(fit)
}

/// [`fit_frf`] at one order and relative degree, without the order suggestion.
fn fit_once(frf: &Frf, opts: &FitOptions) -> Result<Fit> {
    let problem = init::Problem::new(frf, opts)?;
    let elements = problem.elements();
    let mut warnings = Vec::new();
    let mut sk = init::sanathanan_koerner(&problem, &elements, &elements, &mut warnings)?;
    let mut refined = lm::polish(&problem, &elements, &sk, &mut warnings)?;
    // Second start. With noisy data and a relative or 1/σ weighting, the SK iterates can wander
    // (noisy lines of small magnitude, antiresonances, dominate the linearised problem) and the
    // refinement then ends in a poor local minimum. SK with every element's absolute error
    // (resonances dominate, where the noise is relatively small) finds the modes; the
    // refinement from its poles, of the same cost V, is kept when it ends lower
    // (Pintelon & Schoukens 2012, §9.8: the starting values decide which minimum is found).
    if !sk.converged && problem.weighting != Weighting::Uniform {
        let normalised = problem.normalised_elements();
        let mut second_warnings = Vec::new();
        let second = init::sanathanan_koerner(&problem, &normalised, &elements, &mut second_warnings)
            .and_then(|sk2| Ok((lm::polish(&problem, &elements, &sk2, &mut second_warnings)?, sk2)));
        if let Ok((refined2, sk2)) = second
            && refined2.cost < refined.cost
        {
            second_warnings.retain(|w| !w.starts_with("SK iterations did not converge"));
            second_warnings.push(format!(
                "the SK iterations in the {} weighting did not converge; the model starts from SK poles \
                 fitted to every element's absolute error instead (cost V {:.4e} against {:.4e})",
                problem.weighting.name(),
                refined2.cost,
                refined.cost
            ));
            warnings = second_warnings;
            sk = sk2;
            refined = refined2;
        }
    }
    let realised = realise::realise(&problem, &refined)?;
    report::report(&problem, &elements, &sk, &refined, realised, warnings)
}
