//! Fitting `σ_CMM` (or Shafai's `c_r`) of the linearised variator model to one FRF element at an
//! operating point (thesis §6.4): a bounded one-dimensional minimisation of the weighted complex
//! log error `Σ_k w_k |ln(H_model(θ, f_k)/H_k)|²` over `ln θ` (golden-section search on a grid-
//! bracketed minimum), with `w_k = |H_k|²/σ_k²` when the FRF carries std (`δ ln H ≈ δH/H`), else 1.

use crate::C64;
use crate::error::{Error, Result};

/// A fitted parameter and its error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamFit {
    /// The parameter.
    pub value: f64,
    /// The cost at it.
    pub cost: f64,
    /// RMS of `|ln(H_model/H)|` over the lines (unweighted): the fit error.
    pub rms_log_error: f64,
}

/// The complex log error of `model(θ)` against `h` (std optional) (module doc).
pub fn cost(
    model: &dyn Fn(f64) -> Result<Vec<C64>>,
    theta: f64,
    h: &[C64],
    std: Option<&[f64]>,
) -> Result<(f64, f64)> {
    let m = model(theta)?;
    let (mut c, mut plain) = (0.0, 0.0);
    for (k, (mk, hk)) in m.iter().zip(h).enumerate() {
        let e = (mk / hk).ln();
        let e2 = e.norm_sqr();
        let w = std.map_or(1.0, |s| hk.norm_sqr() / (s[k] * s[k]).max(1e-300));
        c += w * e2;
        plain += e2;
    }
    Ok((c, (plain / h.len() as f64).sqrt()))
}

/// Fit `θ ∈ [lo, hi]` (log scale) minimising [`cost`].
pub fn fit_parameter(
    model: &dyn Fn(f64) -> Result<Vec<C64>>,
    h: &[C64],
    std: Option<&[f64]>,
    (lo, hi): (f64, f64),
) -> Result<ParamFit> {
    if !(lo > 0.0 && hi > lo) {
        return Err(Error::usage(format!("parameter bounds [{lo}, {hi}] must be positive and increasing")));
    }
    if h.is_empty() || h.iter().any(|v| v.norm() == 0.0 || !v.re.is_finite() || !v.im.is_finite()) {
        return Err(Error::data("the FRF element to fit must be finite and non-zero at every line"));
    }
    let f = |x: f64| cost(model, x.exp(), h, std).map(|c| c.0);
    // coarse grid, then golden section around the best grid point
    let (a, b) = (lo.ln(), hi.ln());
    let n = 60;
    let grid: Vec<f64> = (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect();
    let vals: Vec<f64> = grid.iter().map(|&x| f(x)).collect::<Result<_>>()?;
    let kb = (0..=n).min_by(|&i, &j| vals[i].total_cmp(&vals[j])).expect("grid");
    let (mut l, mut r) = (grid[kb.saturating_sub(1)], grid[(kb + 1).min(n)]);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (r - g * (r - l), l + g * (r - l));
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    for _ in 0..100 {
        if f1 < f2 {
            r = x2;
            x2 = x1;
            f2 = f1;
            x1 = r - g * (r - l);
            f1 = f(x1)?;
        } else {
            l = x1;
            x1 = x2;
            f1 = f2;
            x2 = l + g * (r - l);
            f2 = f(x2)?;
        }
        if r - l < 1e-12 {
            break;
        }
    }
    let x = 0.5 * (l + r);
    let (c, rms) = cost(model, x.exp(), h, std)?;
    Ok(ParamFit { value: x.exp(), cost: c, rms_log_error: rms })
}
