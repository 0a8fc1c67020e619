//! Kung's approximate realisation (Kung 1978; thesis §3.4.1–3.4.2): a discrete state-space
//! model from a measured impulse response (Markov parameters) or step response, MIMO.
//!
//! With `q` outputs and `p` inputs, `g(n) ∈ R^{q×p}` is the response to a unit pulse on each
//! input at `n = 0` (eq. 3.14: `g(0) = D`, `g(n) = C A^{n−1} B`), `s(n) = Σ_{k≤n} g(k)` the
//! response to a unit step.
//!
//! 1. Block Hankel matrix `H = [g(i+j−1)]`, `i = 1…n_r`, `j = 1…n_c` (eq. 3.16); for a step
//!    response the modified Hankel matrix `R = [s(i+j−1) − s(i−1)]` (eq. 3.20), which factors
//!    as `O·W` with `W_j = (I + A + … + A^{j−1})B`, so no differencing of the noisy data is
//!    needed.
//! 2. SVD `H = U Σ Vᵀ`.
//! 3. Order `r`: fixed, all `σ_i > ε`, or (default) the largest gap `σ_i/σ_{i+1}`.
//! 4. `H₁ = U_r Σ_r^{½}` (observability), `H₂ = Σ_r^{½} V_rᵀ` (controllability), eqs. 3.17–3.18;
//!    `C` = first `q` rows of `H₁`, `B` = first `p` columns of `H₂`.
//! 5. `A = Σ_r^{−½} U_rᵀ H← V_r Σ_r^{−½}` with `H←` the Hankel matrix shifted one block column
//!    (for a step: `R↑`, `R` shifted one block row up).
//! 6. `D = g(0)` (impulse) or `s(0)` (step).

use crate::error::{Error, Result};
use crate::lti::{Domain, StateSpace};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// What the data are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Response {
    /// Unit-pulse responses `g(n)` (Markov parameters).
    Impulse,
    /// Unit-step responses `s(n)`.
    Step,
}

impl Response {
    /// Name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Response::Impulse => "impulse",
            Response::Step => "step",
        }
    }
}

/// How the order is chosen from the singular values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OrderRule {
    /// A given order.
    Fixed(usize),
    /// Every singular value above the threshold.
    Threshold(f64),
    /// The largest ratio `σ_i/σ_{i+1}`.
    Gap,
}

impl std::fmt::Display for Response {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// How the order was chosen, as files name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrderRuleKind {
    /// A given order.
    Fixed,
    /// Every singular value above a threshold.
    Threshold,
    /// The largest gap.
    Gap,
}

impl std::fmt::Display for OrderRuleKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            OrderRuleKind::Fixed => "fixed",
            OrderRuleKind::Threshold => "threshold",
            OrderRuleKind::Gap => "gap",
        })
    }
}

/// The realisation algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RealizationMethod {
    /// Kung (1978).
    Kung,
}

/// Diagnostics of a realisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealizationReport {
    /// The algorithm.
    pub method: RealizationMethod,
    /// Impulse or step responses.
    pub response: Response,
    /// Block rows `n_r` and columns `n_c` of the Hankel matrix.
    pub hankel_block_rows: usize,
    /// Block columns.
    pub hankel_block_cols: usize,
    /// Samples per response used.
    pub samples: usize,
    /// Runs averaged per input.
    pub runs: Vec<usize>,
    /// Singular values of the Hankel matrix, largest first.
    pub singular_values: Vec<f64>,
    /// How the order was chosen.
    pub order_rule: OrderRuleKind,
    /// The threshold, for `threshold`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// Chosen order.
    pub order: usize,
}

/// A realised model and its diagnostics.
#[derive(Debug, Clone)]
pub struct Realization {
    /// The discrete model.
    pub model: StateSpace,
    /// Singular values (largest first) and the choice made.
    pub report: RealizationReport,
}

impl Realization {
    /// The model file: the discrete state space and the report.
    pub fn to_file(&self, description: Option<String>) -> crate::io::model_file::ModelFile {
        let mut file = self.model.to_file(description);
        file.realization = serde_json::to_value(&self.report).ok();
        file
    }
}

/// One impulse or step experiment reduced to a unit response: which input was excited, how,
/// and `(y(n₀ + n) − ȳ)/A` per output.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseRecord {
    /// Impulse or step.
    pub response: Response,
    /// Index of the excited input.
    pub input: usize,
    /// Pulse height or step size `A`.
    pub amplitude: f64,
    /// Unit response per output, from the excitation sample on.
    pub outputs: Vec<Vec<f64>>,
}

/// Relative tolerance with which the non-excited samples must equal the baseline.
pub const EXCITATION_TOL: f64 = 1e-9;

/// Reduce one experiment to a unit impulse or step response (§3.4, §3.9.1). The first
/// `pretrigger` samples are the baseline: their mean is subtracted from every signal (with
/// none, the baseline is 0 and the excitation starts at sample 0). Exactly one input may
/// move: as a single pulse at sample `pretrigger` (impulse) or a constant from there on
/// (step), within [`EXCITATION_TOL`] of its amplitude; `want` forces the kind.
///
/// # Errors
/// Too few samples after the pre-trigger, a non-finite sample, no or several excited inputs, an
/// excitation that does not start at the pre-trigger or is neither the wanted pulse nor step.
pub fn extract_response(
    inputs: &[(&str, &[f64])],
    outputs: &[(&str, &[f64])],
    pretrigger: usize,
    want: Option<Response>,
) -> Result<ResponseRecord> {
    let len = inputs.first().map_or(0, |c| c.1.len());
    if len < pretrigger + 2 {
        return Err(Error::data(format!(
            "{len} samples leave no response after a pre-trigger of {pretrigger} samples"
        )));
    }
    let baseline = |v: &[f64]| {
        if pretrigger == 0 { 0.0 } else { v[..pretrigger].iter().sum::<f64>() / pretrigger as f64 }
    };
    if let Some((name, k)) =
        inputs.iter().chain(outputs).find_map(|(n, v)| v.iter().position(|x| !x.is_finite()).map(|k| (*n, k)))
    {
        return Err(Error::data(format!("column '{name}': sample {k} is not a finite number")));
    }
    // the excited input moves most; the others must stay at their baseline (relative to it)
    let deviation: Vec<f64> = inputs
        .iter()
        .map(|(_, u)| {
            let b = baseline(u);
            u[pretrigger..].iter().map(|&x| (x - b).abs()).fold(0.0, f64::max)
        })
        .collect();
    let largest = deviation.iter().copied().fold(0.0, f64::max);
    if largest == 0.0 {
        return Err(Error::data("no input is excited after the pre-trigger"));
    }
    let moved: Vec<usize> = (0..inputs.len()).filter(|&i| deviation[i] > EXCITATION_TOL * largest).collect();
    let input = match moved[..] {
        [i] => i,
        _ => {
            let names: Vec<&str> = moved.iter().map(|&i| inputs[i].0).collect();
            return Err(Error::data(format!(
                "more than one input is excited ({}): realize needs one experiment per input",
                names.join(", ")
            )));
        }
    };
    let (name, u) = inputs[input];
    let b = baseline(u);
    let amplitude = u[pretrigger] - b;
    if amplitude == 0.0 {
        return Err(Error::data(format!(
            "column '{name}': the excitation must start at sample {pretrigger} (the end of the pre-trigger)"
        )));
    }
    let tol = EXCITATION_TOL * amplitude.abs();
    let is_impulse = u[pretrigger + 1..].iter().all(|&x| (x - b).abs() <= tol);
    let is_step = u[pretrigger + 1..].iter().all(|&x| (x - b - amplitude).abs() <= tol);
    let response = match (want, is_impulse, is_step) {
        (None | Some(Response::Impulse), true, _) => Response::Impulse,
        (None | Some(Response::Step), _, true) => Response::Step,
        (w, _, _) => {
            // the first sample that breaks the wanted (or either) pattern
            let bad = |expect: f64| u[pretrigger + 1..].iter().position(|&x| (x - b - expect).abs() > tol);
            let (kind, k) = match w {
                Some(Response::Impulse) => ("an impulse", bad(0.0)),
                Some(Response::Step) => ("a step", bad(amplitude)),
                None => ("an impulse or a step", bad(0.0).max(bad(amplitude))),
            };
            let k = k.map_or(pretrigger, |k| k + pretrigger + 1);
            return Err(Error::data(format!(
                "column '{name}' is not {kind} of height {amplitude} starting at sample {pretrigger}: sample {k} is {}",
                u[k]
            )));
        }
    };
    let outputs = outputs
        .iter()
        .map(|(_, y)| {
            let yb = baseline(y);
            y[pretrigger..].iter().map(|&v| (v - yb) / amplitude).collect()
        })
        .collect();
    Ok(ResponseRecord { response, input, amplitude, outputs })
}

/// Sample-wise mean of repeated runs (all of the same length) — the M-run averaging of §3.9.1.
///
/// # Errors
/// No runs, or runs of different lengths.
pub fn average(runs: &[Vec<DMatrix<f64>>]) -> Result<Vec<DMatrix<f64>>> {
    let first = runs.first().ok_or_else(|| Error::usage("no runs to average"))?;
    if runs.iter().any(|r| r.len() != first.len()) {
        return Err(Error::data("runs to average must have the same number of samples"));
    }
    let m = runs.len() as f64;
    Ok((0..first.len())
        .map(|n| {
            runs.iter().map(|r| &r[n]).fold(DMatrix::zeros(first[n].nrows(), first[n].ncols()), |a, b| a + b)
                / m
        })
        .collect())
}

/// Realise a discrete model with sample time `dt` from `data[n]` (`q × p`, `n = 0…N−1`).
///
/// # Errors
/// No or inconsistent samples, a non-finite value, a Hankel matrix larger than the record or
/// without rows, a Hankel SVD that fails, an order of 0 or above the rank.
#[allow(clippy::too_many_arguments)]
pub fn realize(
    response: Response,
    data: &[DMatrix<f64>],
    dt: f64,
    rows: usize,
    cols: usize,
    rule: OrderRule,
    inputs: Vec<String>,
    outputs: Vec<String>,
) -> Result<Realization> {
    let nsamp = data.len();
    let (q, p) =
        data.first().map(|g| (g.nrows(), g.ncols())).ok_or_else(|| Error::data("no response samples"))?;
    if data.iter().any(|g| g.nrows() != q || g.ncols() != p) {
        return Err(Error::data("every response sample must be a q × p matrix of the same size"));
    }
    if let Some((k, i)) =
        data.iter().enumerate().find_map(|(k, g)| g.iter().position(|v| !v.is_finite()).map(|i| (k, i)))
    {
        return Err(Error::data(format!(
            "response sample {k}, output {} ← input {}: not a finite number",
            i % q + 1,
            i / q + 1
        )));
    }
    if rows == 0 || cols == 0 {
        return Err(Error::usage("the Hankel matrix needs at least one block row and column"));
    }
    if rows + cols + 1 > nsamp {
        return Err(Error::usage(format!(
            "a Hankel matrix of {rows} block rows and {cols} block columns needs {} samples, the record has {nsamp}",
            rows + cols + 1
        )));
    }
    // eq. (3.16) / (3.20) and their shifted versions
    let block = |i: usize, j: usize, shift: usize| -> DMatrix<f64> {
        match response {
            Response::Impulse => data[i + j + 1 + shift].clone(),
            Response::Step => &data[i + j + 1 + shift] - &data[i + shift],
        }
    };
    let build = |shift: usize| {
        let mut h = DMatrix::zeros(q * rows, p * cols);
        for i in 0..rows {
            for j in 0..cols {
                h.view_mut((i * q, j * p), (q, p)).copy_from(&block(i, j, shift));
            }
        }
        h
    };
    let h = build(0);
    let shifted = build(1);
    let svd = crate::numerics::linalg::svd_real(&h)?;
    let sv = svd.s.clone();
    let max_order = sv.len();
    let (order, rule_name, threshold) = match rule {
        OrderRule::Fixed(r) => (r, OrderRuleKind::Fixed, None),
        OrderRule::Threshold(eps) => {
            (sv.iter().filter(|&&s| s > eps).count(), OrderRuleKind::Threshold, Some(eps))
        }
        OrderRule::Gap => {
            // singular values below the rounding level count as that level, so the tail of an
            // exact low-order response does not produce spurious gaps
            let floor = f64::EPSILON * (q * rows).max(p * cols) as f64 * sv[0];
            // only the upper half is searched: the smallest singular values of a noise matrix
            // spread widely and would produce spurious gaps at the bottom
            let mut best = (0, 0.0);
            for i in 0..(max_order / 2).max(1).min(max_order.saturating_sub(1)) {
                let ratio = sv[i].max(floor) / sv[i + 1].max(floor);
                if ratio > best.1 {
                    best = (i + 1, ratio);
                }
            }
            (best.0.max(1), OrderRuleKind::Gap, None)
        }
    };
    if order == 0 {
        return Err(Error::numerical("no singular value lies above the threshold: order 0"));
    }
    if order > max_order || sv[order - 1] <= 0.0 {
        return Err(Error::usage(format!(
            "order {order} exceeds the rank the {}×{} Hankel matrix supports (singular values above 0: {}); \
             enlarge the Hankel matrix or lower the order",
            q * rows,
            p * cols,
            sv.iter().filter(|&&s| s > 0.0).count()
        )));
    }
    let sqrt_s: Vec<f64> = sv[..order].iter().map(|s| s.sqrt()).collect();
    let ur = svd.u.columns(0, order).into_owned();
    let vr = svd.vt.rows(0, order).transpose();
    let h1 = DMatrix::from_fn(q * rows, order, |i, j| ur[(i, j)] * sqrt_s[j]); // eq. (3.17)
    let h2 = DMatrix::from_fn(order, p * cols, |i, j| vr[(j, i)] * sqrt_s[i]); // eq. (3.18)
    let c = h1.rows(0, q).into_owned();
    let b = h2.columns(0, p).into_owned();
    let mut a = ur.tr_mul(&shifted) * &vr;
    for i in 0..order {
        for j in 0..order {
            a[(i, j)] /= sqrt_s[i] * sqrt_s[j];
        }
    }
    let d = data[0].clone();
    let model = StateSpace::new(a, b, c, d, Domain::Discrete { dt }, inputs, outputs)?;
    Ok(Realization {
        model,
        report: RealizationReport {
            method: RealizationMethod::Kung,
            response,
            hankel_block_rows: rows,
            hankel_block_cols: cols,
            samples: nsamp,
            runs: Vec::new(),
            singular_values: sv,
            order_rule: rule_name,
            threshold,
            order,
        },
    })
}
