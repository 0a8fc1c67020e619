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
    /// Half-width `h` of the local regression; `None` for an exact (unsmoothed) table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
}

impl KappaCurve {
    /// Fit from equilibrium points `(r_s, κ)` (any order; κ > 0) with half-width `h` in `r_s`.
    ///
    /// # Errors
    /// Fewer than three points, arrays of unequal length, non-positive ratios, a non-positive
    /// half-width, a local fit that is singular (too few points near a ratio).
    pub fn fit(rs: &[f64], kappa: &[f64], h: f64) -> Result<KappaCurve> {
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
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::usage(format!("half-width {h} must be positive")));
        }
        let mut pts: Vec<(f64, f64)> = rs.iter().zip(kappa).map(|(&r, &k)| (r, k.ln())).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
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
        Ok(KappaCurve { rs: x, ln_kappa: v, dln_kappa: d, half_width: Some(h) })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    use crate::variator::test_curve::{dln_kappa, ln_kappa};

    #[test]
    fn noisy_steps_do_not_explode_the_derivative() {
        // 200 equilibrium steps over r_s ∈ [0.45, 2], noise of 0.03 % on κ (averaged steady segments): the smoothed slope is
        // within 5 % of the truth away from the ends (one half-width and more), where differences are off by far more
        let rs: Vec<f64> = (0..200).map(|k| 0.45 + 1.55 * k as f64 / 199.0).collect();
        let mut c = None;
        for seed in 0..10 {
            let mut r = SeededRng::new(seed, Stream::Study(80));
            let kappa: Vec<f64> = rs.iter().map(|&x| (ln_kappa(x) + 3e-4 * r.normal()).exp()).collect();
            let fit = KappaCurve::fit(&rs, &kappa, 0.2).unwrap();
            let mut worst_diff: f64 = 0.0;
            for (k, &x) in fit.rs.iter().enumerate() {
                if !(0.65..=1.8).contains(&x) {
                    continue;
                }
                let want = dln_kappa(x);
                assert!(
                    (fit.dln_kappa[k] - want).abs() < 0.05 * want,
                    "seed {seed}, r_s = {x}: {} vs {want}",
                    fit.dln_kappa[k]
                );
                if k + 1 < fit.rs.len() {
                    let diff = (kappa[k + 1].ln() - kappa[k].ln()) / (rs[k + 1] - rs[k]);
                    worst_diff = worst_diff.max((diff - want).abs() / want);
                }
            }
            assert!(worst_diff > 0.5, "plain differences would have been fine too ({worst_diff})");
            c = Some(fit);
        }
        let c = c.unwrap();
        // interpolation between points and refusal outside
        let (v, d) = c.at(1.0).unwrap();
        assert!(v.abs() < 0.01 && (d - dln_kappa(1.0)).abs() < 0.05 * dln_kappa(1.0));
        assert!(c.at(2.5).unwrap_err().to_string().contains("outside"));
        assert!(
            KappaCurve::fit(&rs, &vec![-1.0; rs.len()], 0.1).unwrap_err().to_string().contains("positive")
        );
    }
}
