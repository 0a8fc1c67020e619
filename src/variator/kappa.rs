//! The thrust-ratio curve `κ(r_s)` from equilibrium experiments (thesis §6.3.2, Figure 6.3) and
//! its derivative `∂ln κ/∂r_s`, which sets the CMM pole (eq. 6.6).
//!
//! Differentiating noisy equilibrium points by differences explodes the noise (a step of `Δr_s`
//! turns a noise `ε` on `ln κ` into `ε/Δr_s`). Instead both `ln κ` and its derivative come from a
//! local cubic regression (LOESS, Cleveland 1979) at every point: weights
//! `(1 − (|r − r₀|/h)³)³` within the half-width `h`, least squares on `1, (r − r₀), (r − r₀)², (r − r₀)³`;
//! the value and slope of that cubic at `r₀`. The noise on the slope falls like `ε/(h√n_h)`, the
//! bias like `h³` (a quadratic's slope is biased like `h²`, too much where the curve bends fast). Between points the curve is interpolated linearly (as the
//! thesis does, §6.3.3); outside them it is refused.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The curve at its equilibrium points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KappaCurve {
    /// Speed ratios, increasing.
    pub rs: Vec<f64>,
    /// Smoothed `ln κ` there.
    pub ln_kappa: Vec<f64>,
    /// Smoothed `∂ln κ/∂r_s` there.
    pub dln_kappa: Vec<f64>,
    /// Half-width `h` of the local regression when one was fixed; `None` for an exact
    /// (unsmoothed) table or an adaptive fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
    /// Adaptive fit: the half-width used at each point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandwidth: Option<Vec<f64>>,
    /// Standard deviation of `∂ln κ/∂r_s` at each point (from the local fit's weights and the
    /// residual noise of `ln κ`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dln_kappa_std: Option<Vec<f64>>,
}

/// Where an adaptive fit rests on one side only (the curve's ends).
#[derive(Debug, Clone, PartialEq)]
pub struct Adaptive {
    /// Per point: fewer than a quarter of its window's points lie on one side.
    pub one_sided: Vec<bool>,
    /// Noise standard deviation of `ln κ` about the curve.
    pub noise: f64,
}

/// One local cubic fit at `x0` over the points `near`: value, slope, the weight of each
/// point in the value (hat row) and in the slope.
struct Local {
    value: f64,
    slope: f64,
    /// `(index, weight in the value, weight in the slope)`.
    weights: Vec<(usize, f64, f64)>,
}

/// Tricube-weighted least-squares cubic in `x − x0` through the points `near` within `h`.
fn local_cubic(x: &[f64], y: &[f64], x0: f64, h: f64, near: &[usize]) -> Option<Local> {
    let m = near.len();
    let mut a = DMatrix::zeros(m, 4);
    let mut w = Vec::with_capacity(m);
    for (row, &j) in near.iter().enumerate() {
        let u = ((x[j] - x0).abs() / h).min(1.0);
        let wt = (1.0 - u * u * u).powi(3).sqrt().max(1e-6);
        let t = (x[j] - x0) / h; // scaled for conditioning
        w.push(wt);
        for c in 0..4 {
            a[(row, c)] = wt * t.powi(c as i32);
        }
    }
    // (AᵀA)⁻¹Aᵀ rows 0 and 1 give the value and the (scaled) slope weights
    let ata = a.transpose() * &a;
    let inv = ata.try_inverse()?;
    let rows = &inv * a.transpose();
    let weights: Vec<(usize, f64, f64)> =
        near.iter().enumerate().map(|(r, &j)| (j, rows[(0, r)] * w[r], rows[(1, r)] * w[r] / h)).collect();
    let value = weights.iter().map(|&(j, a, _)| a * y[j]).sum();
    let slope = weights.iter().map(|&(j, _, b)| b * y[j]).sum();
    Some(Local { value, slope, weights })
}

/// The `k` points nearest to `x[i]` (by distance, then index) and the half-width that holds
/// them (just beyond the farthest).
fn neighbours(x: &[f64], i: usize, k: usize) -> (Vec<usize>, f64) {
    // x is sorted: grow a window around i
    let (mut lo, mut hi) = (i, i + 1);
    while hi - lo < k {
        let left = (lo > 0).then(|| x[i] - x[lo - 1]);
        let right = (hi < x.len()).then(|| x[hi] - x[i]);
        match (left, right) {
            (Some(l), Some(r)) if l <= r => lo -= 1,
            (Some(_), None) => lo -= 1,
            (_, Some(_)) => hi += 1,
            (None, None) => break,
        }
    }
    let far = (x[i] - x[lo]).max(x[hi - 1] - x[i]);
    ((lo..hi).collect(), far * 1.05 + 1e-12)
}

impl KappaCurve {
    /// Fit from equilibrium points `(r_s, κ)` (any order; κ > 0) with half-width `h` in `r_s`.
    ///
    /// # Errors
    /// Fewer than three points, arrays of unequal length, non-positive ratios, a non-positive
    /// half-width, a local fit that is singular (too few points near a ratio).
    pub fn fit(rs: &[f64], kappa: &[f64], h: f64) -> Result<KappaCurve> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::usage(format!("half-width {h} must be positive")));
        }
        let (x, y) = sorted_points(rs, kappa)?;
        let (mut v, mut d) = (Vec::new(), Vec::new());
        for &x0 in &x {
            let near: Vec<usize> = (0..x.len()).filter(|&j| (x[j] - x0).abs() < h).collect();
            if near.len() < 6 {
                return Err(Error::data(format!(
                    "fewer than six equilibrium points within ±{h} of r_s = {x0}: widen the half-width"
                )));
            }
            let mut a = DMatrix::zeros(near.len(), 4);
            let mut b = DVector::zeros(near.len());
            for (row, &j) in near.iter().enumerate() {
                let u = (x[j] - x0).abs() / h;
                let w = (1.0 - u * u * u).powi(3).sqrt();
                let t = x[j] - x0;
                a[(row, 0)] = w;
                a[(row, 1)] = w * t;
                a[(row, 2)] = w * t * t;
                a[(row, 3)] = w * t * t * t;
                b[row] = w * y[j];
            }
            let c = crate::numerics::linalg::lstsq_full_rank(&a, &b, 1e-12)
                .map_err(|_| Error::numerical(format!("the local fit at r_s = {x0} is singular")))?;
            v.push(c[0]);
            d.push(c[1]);
        }
        Ok(KappaCurve {
            rs: x,
            ln_kappa: v,
            dln_kappa: d,
            half_width: Some(h),
            bandwidth: None,
            dln_kappa_std: None,
        })
    }

    /// Fit from equilibrium points with a bandwidth chosen at every point by local
    /// cross-validation (Cleveland & Loader 1996, *Smoothing by local regression*; Hall &
    /// Schucany 1989): for each candidate number of neighbours `k` (7, then ×1.25 up to all
    /// points) the local cubic of [`KappaCurve::fit`] over the `k` nearest points gives
    /// leave-one-out residuals `e_i = (y_i − ŷ_i)/(1 − H_ii)`; at each point the `k` whose
    /// residuals are smallest over the point's 9 nearest neighbours is used. Dense, gently
    /// curved stretches get wide windows (low noise), sharp bends and sparse stretches narrow
    /// ones in points (low bias); no point fails for lack of neighbours. The slope's standard
    /// deviation is `σ·sqrt(Σ b_j²)` with `b` the slope weights and `σ² = RSS/(n − Σ H_ii)`.
    ///
    /// # Errors
    /// Fewer than eight points, arrays of unequal length, non-positive ratios or κ, two points
    /// at the same ratio only.
    ///
    /// # Panics
    /// Never: the candidate list is never empty.
    pub fn fit_adaptive(rs: &[f64], kappa: &[f64]) -> Result<(KappaCurve, Adaptive)> {
        let (x, y) = sorted_points(rs, kappa)?;
        let n = x.len();
        if n < 8 {
            return Err(Error::data(format!(
                "the adaptive κ fit needs eight or more equilibrium points, {n} were found"
            )));
        }
        let mut ks = vec![7usize];
        while *ks.last().expect("one") < n {
            let next = ((*ks.last().expect("one") as f64 * 1.25).ceil() as usize).min(n);
            ks.push(next);
        }
        // per candidate: the local fit at every point and its leave-one-out residual
        let mut fits: Vec<Vec<Option<(Local, f64)>>> = Vec::new();
        let mut loo: Vec<Vec<f64>> = Vec::new();
        for &k in &ks {
            let (mut f, mut e) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for i in 0..n {
                let (near, h) = neighbours(&x, i, k);
                match local_cubic(&x, &y, x[i], h, &near) {
                    Some(l) => {
                        let hii = l.weights.iter().find(|w| w.0 == i).map_or(0.0, |w| w.1);
                        e.push(if hii < 1.0 - 1e-9 {
                            ((y[i] - l.value) / (1.0 - hii)).powi(2)
                        } else {
                            f64::INFINITY
                        });
                        f.push(Some((l, h)));
                    }
                    None => {
                        e.push(f64::INFINITY);
                        f.push(None);
                    }
                }
            }
            fits.push(f);
            loo.push(e);
        }
        let (mut v, mut d, mut bw, mut rss, mut trace) = (Vec::new(), Vec::new(), Vec::new(), 0.0, 0.0);
        let mut slope_w: Vec<Vec<(usize, f64, f64)>> = Vec::new();
        let mut one_sided = Vec::new();
        for i in 0..n {
            let (around, _) = neighbours(&x, i, 9.min(n));
            let score = |c: usize| around.iter().map(|&j| loo[c][j]).sum::<f64>();
            let best = (0..ks.len())
                .filter(|&c| fits[c][i].is_some())
                .min_by(|&a, &b| score(a).total_cmp(&score(b)))
                .ok_or_else(|| Error::numerical(format!("the local fit at r_s = {} is singular", x[i])))?;
            let (l, h) = fits[best][i].take().expect("filtered");
            let hii = l.weights.iter().find(|w| w.0 == i).map_or(0.0, |w| w.1);
            rss += (y[i] - l.value).powi(2);
            trace += hii;
            let left = l.weights.iter().filter(|w| x[w.0] < x[i]).count();
            let right = l.weights.iter().filter(|w| x[w.0] > x[i]).count();
            one_sided.push(4 * left.min(right) < left + right);
            v.push(l.value);
            d.push(l.slope);
            bw.push(h);
            slope_w.push(l.weights);
        }
        let noise = (rss / (n as f64 - trace).max(1.0)).sqrt();
        let std = slope_w.iter().map(|w| noise * w.iter().map(|t| t.2 * t.2).sum::<f64>().sqrt()).collect();
        Ok((
            KappaCurve {
                rs: x,
                ln_kappa: v,
                dln_kappa: d,
                half_width: None,
                bandwidth: Some(bw),
                dln_kappa_std: Some(std),
            },
            Adaptive { one_sided, noise },
        ))
    }

    /// `(ln κ, ∂ln κ/∂r_s)` at `rs`, linear between the points; an error outside them.
    ///
    /// # Errors
    /// A ratio outside the curve's range.
    pub fn at(&self, rs: f64) -> Result<(f64, f64)> {
        let (lo, hi) = (self.rs[0], self.rs[self.rs.len() - 1]);
        if !(rs >= lo && rs <= hi) {
            return Err(Error::data(format!("r_s = {rs} lies outside the κ curve's range [{lo}, {hi}]")));
        }
        let k = self.rs.partition_point(|&r| r <= rs).clamp(1, self.rs.len() - 1);
        let (x0, x1) = (self.rs[k - 1], self.rs[k]);
        let t = if x1 > x0 { (rs - x0) / (x1 - x0) } else { 0.0 };
        let lerp = |v: &[f64]| v[k - 1] + t * (v[k] - v[k - 1]);
        Ok((lerp(&self.ln_kappa), lerp(&self.dln_kappa)))
    }
}

/// The points `(r_s, ln κ)` checked and sorted by ratio.
fn sorted_points(rs: &[f64], kappa: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
    if rs.len() != kappa.len() || rs.len() < 3 {
        return Err(Error::data("the κ curve needs three or more equilibrium points"));
    }
    if let Some((i, k)) = kappa.iter().enumerate().find(|(_, k)| !(k.is_finite() && **k > 0.0)) {
        return Err(Error::data(format!(
            "equilibrium point {}: κ = {k} must be positive (non-positive forces?)",
            i + 1
        )));
    }
    if let Some((i, r)) = rs.iter().enumerate().find(|(_, r)| !(r.is_finite() && **r > 0.0)) {
        return Err(Error::data(format!("equilibrium point {}: r_s = {r} must be positive", i + 1)));
    }
    let mut pts: Vec<(f64, f64)> = rs.iter().zip(kappa).map(|(&r, &k)| (r, k.ln())).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(pts.into_iter().unzip())
}
