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
pub mod kung;
pub mod lm;
mod realization;
mod stage;

use crate::C64;
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::lti::{Domain, Rational, StateSpace, poly};
use basis::{ElementData, PoleSet, fit_element, sk_step};
use nalgebra::DMatrix;
pub use realization::{RealizationOutput, RealizationRequest, realization};
use serde::{Deserialize, Serialize};
pub use stage::{FitOutput, FitRequest, fit, summary};
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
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
    /// Finite zeros of this element (roots of its numerator; continuous: s-plane, discrete:
    /// z-plane); zeros beyond [`ZERO_AT_INFINITY`] are omitted.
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

/// Starting poles: complex pairs with damping 1 % at natural frequencies log-spaced over the
/// band, and one real pole at the band's geometric centre when `n` is odd (Gustavsen &
/// Semlyen 1999, §III); for discrete models the same s-plane poles mapped by `z = e^{s·dt}`.
fn starting_poles(n: usize, w_lo: f64, w_hi: f64, domain: Domain, scale: f64) -> PoleSet {
    let np = n / 2;
    let w_lo = w_lo.max(w_hi * 1e-6);
    let s_poles: Vec<C64> = (0..np)
        .map(|k| {
            let w = if np == 1 {
                (w_lo * w_hi).sqrt()
            } else {
                w_lo * (w_hi / w_lo).powf(k as f64 / (np - 1) as f64)
            };
            C64::new(-w / 100.0, w)
        })
        .collect();
    let real_s = (n % 2 == 1).then(|| -(w_lo * w_hi).sqrt());
    match domain {
        Domain::Continuous => PoleSet {
            real: real_s.map(|q| q / scale).into_iter().collect(),
            pairs: s_poles.iter().map(|q| q / scale).collect(),
        },
        Domain::Discrete { dt } => PoleSet {
            real: real_s.map(|q| (q * dt).exp()).into_iter().collect(),
            pairs: s_poles.iter().map(|q| (q * dt).exp()).collect(),
        },
    }
}

/// The residual `H − Ĥ` of `model` at the lines of `frf` (with the data's `std`, so that the
/// two can be compared), e.g. for plotting.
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

/// Fit a common-denominator rational model to every element of `frf`.
pub fn fit_frf(frf: &Frf, opts: &FitOptions) -> Result<Fit> {
    let (ny, nu, nf) = frf.shape();
    let n = opts.order;
    let rho = opts.relative_degree;
    if n == 0 {
        return Err(Error::usage("the order must be at least 1"));
    }
    if rho > n {
        return Err(Error::usage(format!("relative degree {rho} exceeds the order {n}")));
    }
    if !(opts.rank_tol >= 0.0 && opts.rank_tol < 1.0) {
        return Err(Error::usage(format!("rank tolerance {} must lie in [0, 1)", opts.rank_tol)));
    }
    let weighting = match opts.weighting {
        Weighting::Auto if frf.std.is_some() => Weighting::Std,
        Weighting::Auto => Weighting::Relative,
        Weighting::Std if frf.std.is_none() => {
            return Err(Error::usage("std weighting needs an FRF with 'std'").with_field("weighting"));
        }
        w => w,
    };
    if let Domain::Discrete { dt } = opts.domain
        && let Some(f) = frf.freq_hz.iter().find(|&&f| f * dt > 0.5 + 1e-12)
    {
        return Err(Error::usage(format!(
            "line {f} Hz lies above the Nyquist frequency {} Hz of the discrete model",
            0.5 / dt
        )));
    }
    // line weights from the bands; lines with weight 0 are not fitted
    let band_factor: Vec<f64> = frf
        .freq_hz
        .iter()
        .map(|&f| {
            opts.band_weights.iter().filter(|(lo, hi, _)| f >= *lo && f <= *hi).map(|b| b.2).product::<f64>()
        })
        .collect();
    if opts.band_weights.iter().any(|b| !(b.2 >= 0.0 && b.2.is_finite())) {
        return Err(Error::usage("band weight factors must be finite and non-negative"));
    }
    let used: Vec<usize> = (0..nf).filter(|&l| band_factor[l] > 0.0).collect();
    let nl = used.len();
    let freq: Vec<f64> = used.iter().map(|&l| frf.freq_hz[l]).collect();
    let per_element = n + usize::from(rho == 0);
    if 2 * nl < per_element + n {
        return Err(Error::usage(format!(
            "order {n} needs at least {} lines, the fit has {nl}",
            (per_element + n).div_ceil(2)
        )));
    }
    let n_linear = n - rho.saturating_sub(1) + usize::from(rho == 0);
    let n_params = n + ny * nu * n_linear;
    if 2 * nl * ny * nu <= n_params {
        return Err(Error::usage(format!(
            "order {n} has {n_params} parameters but the {nl} lines give only {} real data: \
             lower the order or fit more lines",
            2 * nl * ny * nu
        )));
    }
    let (w_lo, w_hi) = (TAU * freq[0], TAU * freq[nl - 1]);
    let scale = match opts.domain {
        Domain::Continuous => w_hi,
        Domain::Discrete { .. } => 1.0,
    };
    let points: Vec<C64> = freq
        .iter()
        .map(|&f| match opts.domain {
            Domain::Continuous => C64::new(0.0, TAU * f / scale),
            d => d.point(f),
        })
        .collect();
    let mut values: Vec<Vec<C64>> = Vec::with_capacity(ny * nu);
    let mut weights: Vec<Vec<f64>> = Vec::with_capacity(ny * nu);
    let h_max = used
        .iter()
        .flat_map(|&l| (0..ny).flat_map(move |o| (0..nu).map(move |i| (o, i, l))))
        .map(|(o, i, l)| frf.at(o, i, l).norm())
        .fold(0.0, f64::max);
    if weighting == Weighting::Relative && h_max == 0.0 {
        return Err(Error::data("the FRF is zero at every fitted line: nothing to fit"));
    }
    for o in 0..ny {
        for i in 0..nu {
            let h: Vec<C64> = used.iter().map(|&l| frf.at(o, i, l)).collect();
            let std = frf.element_std(o, i);
            let mut w = Vec::with_capacity(nl);
            for (k, &l) in used.iter().enumerate() {
                let base = match weighting {
                    Weighting::Std => {
                        let s = std.expect("checked")[l];
                        if s.is_nan() || s <= 0.0 {
                            return Err(Error::data(format!(
                                "std of {}/{} is 0 at {} Hz: cannot weight by 1/std (weight relatively instead)",
                                frf.outputs[o], frf.inputs[i], frf.freq_hz[l]
                            ))
                            .with_field("weighting"));
                        }
                        1.0 / s
                    }
                    // floored at RELATIVE_FLOOR of the largest magnitude, so that (nearly) zero
                    // elements — the off-diagonal of a decoupled plant — stay finite-weighted
                    Weighting::Relative => 1.0 / h[k].norm().max(RELATIVE_FLOOR * h_max),
                    _ => 1.0,
                };
                w.push(base * band_factor[l]);
            }
            values.push(h);
            weights.push(w);
        }
    }
    let elements: Vec<ElementData> = values
        .iter()
        .zip(&weights)
        .map(|(v, w)| ElementData { points: &points, values: v, weights: w })
        .collect();

    // stages 1–2: Levy (first pass) and SK iterations in the partial-fraction basis
    let mut warnings = Vec::new();
    let mut poles = starting_poles(n, w_lo, w_hi, opts.domain, scale);
    let mut condition_sk: f64 = 0.0;
    let mut sk_iterations = 0;
    let mut sk_converged = false;
    let mut reflected = 0;
    for _ in 0..opts.sk_iterations.max(1) {
        let (mut next, dev, cond) = sk_step(&poles, rho == 0, &elements);
        condition_sk = condition_sk.max(cond);
        sk_iterations += 1;
        if next.order() != n {
            return Err(Error::numerical(format!(
                "SK iteration {sk_iterations} lost poles ({} of {n}); the data do not support order {n}",
                next.order()
            )));
        }
        reflected = if opts.stable { next.stabilize(opts.domain) } else { 0 };
        poles = next;
        if dev < 1e-10 {
            sk_converged = true;
            break;
        }
    }
    if !sk_converged {
        warnings.push(format!(
            "SK iterations did not converge in {sk_iterations} steps; the LM refinement starts from the last poles"
        ));
    }
    if reflected > 0 {
        warnings.push(format!(
            "{reflected} unstable pole(s) were reflected into the stable region in the last SK iteration"
        ));
    }
    let cost_of = |p: &PoleSet| -> f64 {
        elements.iter().map(|e| fit_element(p, rho, *e).residual.iter().map(|r| r * r).sum::<f64>()).sum()
    };
    let cost_sk = cost_of(&poles);

    // stage 3: Levenberg–Marquardt on the variable-projection cost
    let par = lm::Parametrisation {
        discrete: matches!(opts.domain, Domain::Discrete { .. }),
        stable: opts.stable,
        n_real: poles.real.len(),
    };
    let refined = lm::refine(&par, &par.to_theta(&poles), rho, &elements, opts.lm_iterations);
    let theta = if refined.cost <= cost_sk { refined.theta.clone() } else { par.to_theta(&poles) };
    // the pole order stays that of θ (sorted after SK), so modes and parameters correspond
    poles = par.poles(&theta);
    let fits: Vec<basis::LinearFit> = elements.iter().map(|e| fit_element(&poles, rho, *e)).collect();
    let cost: f64 = fits.iter().map(|f| f.residual.iter().map(|r| r * r).sum::<f64>()).sum();
    let condition_residues = fits.iter().map(|f| f.condition).fold(0.0, f64::max);
    if condition_residues > 1e12 {
        warnings.push(format!(
            "the residue least-squares problem is ill-conditioned (condition {condition_residues:.1e}): \
             poles nearly coincide; lower the order"
        ));
    }
    let dof = 2 * nl * ny * nu - n_params; // > 0, checked above
    let normalised_cost = 2.0 * cost / dof as f64;
    // with σ estimated from ν_c complex degrees of freedom, |e|²/σ̂² ~ F(2, 2ν_c) whose mean
    // is ν_c/(ν_c − 1): that, not 1, is what a perfect model reaches
    // (SISO only: the elements of a MIMO estimate combine several experiments, each with
    // its own degrees of freedom)
    let expected_normalised_cost = match (weighting, frf.dof) {
        (Weighting::Std, _) if ny * nu > 1 => None,
        (Weighting::Std, Some(nc)) if nc > 1.0 => Some(nc / (nc - 1.0)),
        (Weighting::Std, None) => Some(1.0),
        _ => None,
    };

    // unscaled poles and residue matrices, one per real pole and per pair
    let n_modes = poles.real.len() + poles.pairs.len();
    let mode_pole: Vec<C64> = poles
        .real
        .iter()
        .map(|&q| C64::new(q, 0.0))
        .chain(poles.pairs.iter().copied())
        .map(|q| if matches!(opts.domain, Domain::Continuous) { q * scale } else { q })
        .collect();
    let residue_scale = if matches!(opts.domain, Domain::Continuous) { scale } else { 1.0 };
    let residues: Vec<DMatrix<C64>> = (0..n_modes)
        .map(|k| DMatrix::from_fn(ny, nu, |o, i| poles.residues(&fits[o * nu + i].coef)[k] * residue_scale))
        .collect();
    let d = DMatrix::from_fn(ny, nu, |o, i| fits[o * nu + i].coef[n]);

    // covariance of θ from the variable-projection Jacobian at the optimum,
    // Cov θ = s²(JᵀJ)⁻¹ with s² = V/ν (Golub & Pereyra 1973, §6; Pintelon & Schoukens §9.4)
    let theta_cov = {
        let rows = 2 * nl * ny * nu;
        let j = lm::jacobian(&par, &theta, rho, &elements, rows);
        (j.tr_mul(&j)).try_inverse().filter(|_| dof > 0).map(|m| m * (cost / dof as f64))
    };
    let mode_std = |k: usize| -> Option<(f64, f64)> {
        let cov = theta_cov.as_ref()?;
        let idx: Vec<usize> = if k < poles.real.len() {
            vec![k]
        } else {
            vec![par.n_real + 2 * (k - poles.real.len()), par.n_real + 2 * (k - poles.real.len()) + 1]
        };
        let info_at = |t: &[f64]| {
            let p = par.poles(t);
            let q = if k < p.real.len() { C64::new(p.real[k], 0.0) } else { p.pairs[k - p.real.len()] };
            let q = if matches!(opts.domain, Domain::Continuous) { q * scale } else { q };
            let i = pole_info(q, opts.domain);
            (i.f_hz, i.zeta)
        };
        // gradient of (f, ζ) by central differences over this mode's parameters
        let mut grad = Vec::with_capacity(idx.len());
        for &i in &idx {
            let h = 1e-6 * theta[i].abs().max(1.0);
            let (mut tp, mut tm) = (theta.clone(), theta.clone());
            tp[i] += h;
            tm[i] -= h;
            let (a, b) = (info_at(&tp), info_at(&tm));
            grad.push(((a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h)));
        }
        let (mut vf, mut vz) = (0.0, 0.0);
        for (a, &i) in idx.iter().enumerate() {
            for (b, &j) in idx.iter().enumerate() {
                vf += grad[a].0 * cov[(i, j)] * grad[b].0;
                vz += grad[a].1 * cov[(i, j)] * grad[b].1;
            }
        }
        Some((vf.max(0.0).sqrt(), vz.max(0.0).sqrt()))
    };

    // mode significance: the F-test of the model with one mode removed
    let fdist_dof = dof.max(1) as f64;
    let mut modes = Vec::with_capacity(n_modes);
    for k in 0..n_modes {
        let is_pair = k >= poles.real.len();
        let mut reduced = poles.clone();
        if is_pair {
            reduced.pairs.remove(k - poles.real.len());
        } else {
            reduced.real.remove(k);
        }
        let removed_order = if is_pair { 2 } else { 1 };
        let sv = singular_values(&residues[k])?;
        let info = pole_info(mode_pole[k], opts.domain);
        let (f_statistic, p_value) = if reduced.order() < rho || reduced.order() == 0 && rho > 0 {
            (None, None)
        } else {
            let reduced_cost = cost_of(&reduced);
            let kappa = (removed_order + ny * nu * removed_order) as f64;
            // capped so that a noise-free fit (V → 0) still writes a number
            let f = (((reduced_cost - cost).max(0.0) / kappa) / (cost.max(f64::MIN_POSITIVE) / fdist_dof))
                .min(f64::MAX);
            let p = FisherSnedecor::new(kappa, fdist_dof).map(|d| d.sf(f)).unwrap_or(1.0);
            (Some(f), Some(if p.is_finite() { p.clamp(0.0, 1.0) } else { 1.0 }))
        };
        if let (Some(f), Some(p)) = (f_statistic, p_value)
            && p > 0.01
        {
            warnings.push(format!(
                "the mode at {:.4} Hz (ζ = {:.3}) is not significant (F = {:.3}, p = {:.2}): the order is probably too high",
                info.f_hz, info.zeta, f, p
            ));
        }
        let (f_hz_std, zeta_std) = match mode_std(k) {
            Some((a, b)) => (Some(a), Some(b)),
            None => (None, None),
        };
        if let Some(sd) = f_hz_std.filter(|&sd| sd > 0.5 * info.f_hz) {
            warnings.push(format!(
                "the mode at {:.4} Hz is poorly determined (std of its frequency {sd:.3} Hz): the order is probably too high",
                info.f_hz
            ));
        }
        // continuous-equivalent real part against the band's top: ~0 means the stability
        // constraint holds the pole on the boundary
        let s_re = -info.zeta * TAU * info.f_hz;
        if opts.stable && s_re > -1e-9 * w_hi {
            warnings.push(format!(
                "the mode at {:.4} Hz sits on the stability boundary (the stability constraint is active): \
                 the data ask for an integrator or an unstable pole (allow unstable poles), or the order is too high",
                info.f_hz
            ));
        }
        modes.push(ModeTest {
            f_hz: info.f_hz,
            zeta: info.zeta,
            f_hz_std,
            zeta_std,
            f_statistic,
            p_value,
            residue_singular_values: sv,
        });
    }

    let model = gilbert(&mode_pole, &residues, &d, opts.rank_tol, opts.domain, frf)?;
    // nearly rank-deficient residue matrices (noise keeps them full rank): say which tolerance
    // would give the smaller realisation
    let ratios: Vec<(usize, Vec<f64>)> = modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let sv = &m.residue_singular_values;
            let s1 = sv.first().copied().unwrap_or(0.0);
            (k, sv.iter().map(|s| if s1 > 0.0 { s / s1 } else { 0.0 }).collect())
        })
        .collect();
    let small = ratios.iter().flat_map(|(_, r)| r.iter().copied()).filter(|&r| r > opts.rank_tol && r < 1e-2);
    if let Some(largest_small) = small.reduce(f64::max) {
        let tol = 10f64.powf((2.0 * largest_small).log10().ceil());
        let states: usize = ratios
            .iter()
            .map(|(k, r)| r.iter().filter(|&&x| x > tol).count() * if *k >= poles.real.len() { 2 } else { 1 })
            .sum();
        warnings.push(format!(
            "the realisation has {} states, but residue matrices are nearly of lower rank (σ_i/σ_1 ≤ {largest_small:.1e}): \
             a rank tolerance of {tol:e} gives {states} states",
            model.n_states()
        ));
    }
    let transfer_function =
        (ny == 1 && nu == 1).then(|| siso_rational(&mode_pole, &residues, d[(0, 0)], n, rho));

    // per-element errors of the realised model over the fitted lines, and zeros
    let response = model.frequency_response(&freq)?;
    let mut element_fits = Vec::with_capacity(ny * nu);
    for o in 0..ny {
        for i in 0..nu {
            let m: Vec<C64> = response.iter().map(|g| g[(o, i)]).collect();
            let (rms_rel, max_rel, rms_db, max_db, rms_deg, max_deg) =
                element_errors(&m, &values[o * nu + i]);
            let num = numerator(&mode_pole, &residues, d[(o, i)], o, i, n, rho);
            let zeros = poly::roots(&num)
                .into_iter()
                .filter(|z| z.norm() <= ZERO_AT_INFINITY * scale)
                .map(|z| Complex { re: z.re, im: z.im })
                .collect();
            element_fits.push(ElementFit {
                output: frf.outputs[o].clone(),
                input: frf.inputs[i].clone(),
                rms_rel,
                max_rel,
                rms_db,
                max_db,
                rms_deg,
                max_deg,
                zeros,
            });
        }
    }
    let all_poles: Vec<C64> =
        mode_pole.iter().flat_map(|&q| if q.im > 0.0 { vec![q, q.conj()] } else { vec![q] }).collect();
    let report = FitReport {
        method: FitMethod::SkLm,
        order: n,
        relative_degree: rho,
        states: model.n_states(),
        weighting,
        stable: opts.stable,
        lines: nl,
        freq_range_hz: [freq[0], freq[nl - 1]],
        frequency_scale_rad_s: matches!(opts.domain, Domain::Continuous).then_some(scale),
        sk_iterations,
        sk_converged,
        lm_iterations: refined.iterations,
        cost_sk,
        cost,
        dof,
        normalised_cost,
        expected_normalised_cost,
        // a singular system reports the largest finite number rather than JSON-less infinity
        condition_sk: condition_sk.min(f64::MAX),
        condition_residues: condition_residues.min(f64::MAX),
        poles: all_poles.iter().map(|&q| pole_info(q, opts.domain)).collect(),
        modes,
        elements: element_fits,
        warnings,
    };
    Ok(Fit { model, transfer_function, report })
}

/// `U_r, σ_r, V_rᴴ` of the singular values above `tol·σ₁` (largest first) of a residue matrix.
fn truncated_svd(m: &DMatrix<C64>, tol: f64) -> Result<(DMatrix<C64>, Vec<f64>, DMatrix<C64>)> {
    let svd = crate::numerics::linalg::svd_complex(m)?;
    let smax = svd.s.first().copied().unwrap_or(0.0);
    let k = svd.s.iter().filter(|&&s| s > 0.0 && s > tol * smax).count();
    Ok((svd.u.columns(0, k).into_owned(), svd.s[..k].to_vec(), svd.vt.rows(0, k).into_owned()))
}

fn singular_values(m: &DMatrix<C64>) -> Result<Vec<f64>> {
    Ok(crate::numerics::linalg::svd_complex(m)?.s)
}

/// Gilbert's realisation of `Σ_k R_k/(p − q_k) + D` (pairs: `R/(p − q) + R̄/(p − q̄)`): with
/// `R = U Σ Vᴴ` truncated to the singular values above `tol·σ₁`, a real pole contributes
/// `ẋ = q x + Σ^{½}Vᵀu`, `y = UΣ^{½}x`; a pair the real form of the complex states,
/// `A = [[αI, −βI], [βI, αI]]`, `B = [Re B_c; Im B_c]`, `C = [2 Re C_c, −2 Im C_c]` with
/// `B_c = Σ^{½}Vᴴ`, `C_c = UΣ^{½}`.
fn gilbert(
    poles: &[C64],
    residues: &[DMatrix<C64>],
    d: &DMatrix<f64>,
    tol: f64,
    domain: Domain,
    frf: &Frf,
) -> Result<StateSpace> {
    let (ny, nu) = (d.nrows(), d.ncols());
    let mut blocks: Vec<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> = Vec::new();
    for (q, r) in poles.iter().zip(residues) {
        if q.im == 0.0 {
            // a real pole has a real residue matrix: real SVD factors
            let svd = crate::numerics::linalg::svd_real(&r.map(|v| v.re))?;
            let smax = svd.s.first().copied().unwrap_or(0.0);
            let kr = svd.s.iter().filter(|&&s| s > 0.0 && s > tol * smax).count();
            if kr == 0 {
                continue;
            }
            let c = DMatrix::from_fn(ny, kr, |o, j| svd.u[(o, j)] * svd.s[j].sqrt());
            let b = DMatrix::from_fn(kr, nu, |j, i| svd.vt[(j, i)] * svd.s[j].sqrt());
            blocks.push((DMatrix::from_diagonal_element(kr, kr, q.re), b, c));
        } else {
            let (u, s, vt) = truncated_svd(r, tol)?;
            let kr = s.len();
            if kr == 0 {
                continue;
            }
            let cc = DMatrix::from_fn(ny, kr, |o, j| u[(o, j)] * s[j].sqrt());
            let bc = DMatrix::from_fn(kr, nu, |j, i| vt[(j, i)] * s[j].sqrt());
            let mut a = DMatrix::zeros(2 * kr, 2 * kr);
            for j in 0..kr {
                a[(j, j)] = q.re;
                a[(kr + j, kr + j)] = q.re;
                a[(j, kr + j)] = -q.im;
                a[(kr + j, j)] = q.im;
            }
            let mut b = DMatrix::zeros(2 * kr, nu);
            b.view_mut((0, 0), (kr, nu)).copy_from(&bc.map(|v| v.re));
            b.view_mut((kr, 0), (kr, nu)).copy_from(&bc.map(|v| v.im));
            let mut c = DMatrix::zeros(ny, 2 * kr);
            c.view_mut((0, 0), (ny, kr)).copy_from(&cc.map(|v| 2.0 * v.re));
            c.view_mut((0, kr), (ny, kr)).copy_from(&cc.map(|v| -2.0 * v.im));
            blocks.push((a, b, c));
        }
    }
    let ns: usize = blocks.iter().map(|b| b.0.nrows()).sum();
    let mut a = DMatrix::zeros(ns, ns);
    let mut b = DMatrix::zeros(ns, nu);
    let mut c = DMatrix::zeros(ny, ns);
    let mut at = 0;
    for (ak, bk, ck) in &blocks {
        let k = ak.nrows();
        a.view_mut((at, at), (k, k)).copy_from(ak);
        b.view_mut((at, 0), (k, nu)).copy_from(bk);
        c.view_mut((0, at), (ny, k)).copy_from(ck);
        at += k;
    }
    StateSpace::new(a, b, c, d.clone(), domain, frf.inputs.clone(), frf.outputs.clone())
}

/// Numerator of element `(o, i)`: `Σ_k r_k Π_{l≠k}(p − q_l) + d·Π(p − q_l)` over all poles
/// (conjugates included), real coefficients of degree `n − ρ` (higher ones are zero by the
/// constraints and dropped).
fn numerator(
    poles: &[C64],
    residues: &[DMatrix<C64>],
    d: f64,
    o: usize,
    i: usize,
    n: usize,
    rho: usize,
) -> Vec<f64> {
    let mut terms: Vec<(C64, C64)> = Vec::new(); // (pole, residue)
    for (q, r) in poles.iter().zip(residues) {
        terms.push((*q, r[(o, i)]));
        if q.im > 0.0 {
            terms.push((q.conj(), r[(o, i)].conj()));
        }
    }
    let all: Vec<C64> = terms.iter().map(|t| t.0).collect();
    let mut num = poly::from_roots(&all).into_iter().map(|c| c * d).collect::<Vec<_>>();
    for (k, (_, r)) in terms.iter().enumerate() {
        let others: Vec<C64> = all.iter().enumerate().filter(|(l, _)| *l != k).map(|(_, q)| *q).collect();
        let part: Vec<C64> = poly::from_roots(&others).into_iter().map(|c| c * r).collect();
        num = poly::add(&num, &part);
    }
    let keep = n - rho + 1;
    num[num.len() - keep..].iter().map(|c| c.re).collect()
}

fn siso_rational(poles: &[C64], residues: &[DMatrix<C64>], d: f64, n: usize, rho: usize) -> Rational {
    let all: Vec<C64> =
        poles.iter().flat_map(|&q| if q.im > 0.0 { vec![q, q.conj()] } else { vec![q] }).collect();
    let den: Vec<f64> = poly::from_roots(&all).iter().map(|c| c.re).collect();
    let num = numerator(poles, residues, d, 0, 0, n, rho);
    Rational { num, den }
}

#[cfg(test)]
mod tests;
