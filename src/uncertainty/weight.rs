//! A frequency-dependent overbound of an uncertainty radius: a stable, minimum-phase rational
//! weight `w(s) = g · Π(s/ω_zi + 1) / Π(s/ω_pi + 1)` (real, positive corners) whose magnitude is
//! at least the radius at every line and as tight as possible — MATLAB's `ucover` idea
//! (Skogestad & Postlethwaite 2005, §7.4.3; the thesis' recommendation 7.2).
//!
//! Fit: Nelder–Mead over the log corner frequencies, the gain always the smallest that bounds
//! every line (`g = max r_i/|w₁(jω_i)|`), minimising the mean squared log excess
//! `mean (ln|w| − ln r)²`, from three starts (flat, rising, falling). Certification: on a grid
//! ten times denser than the data the radius is interpolated in log–log (the larger of the
//! linear and the three-point quadratic interpolant, so concave stretches are not undercut) and
//! the gain raised until `|w|` bounds it there too.

use crate::C64;
use crate::error::{Error, Result};
use crate::lti::Rational;
use crate::numerics::optim::nelder_mead;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The weight `g · Π(s/ω_zi + 1) / Π(s/ω_pi + 1)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weight {
    /// Static gain `|w(0)|`.
    pub gain: f64,
    /// Zero corner frequencies in Hz (all positive: minimum phase).
    pub zeros_hz: Vec<f64>,
    /// Pole corner frequencies in Hz (all positive: stable).
    pub poles_hz: Vec<f64>,
}

impl Weight {
    /// `w(j2πf)`.
    pub fn at(&self, f_hz: f64) -> C64 {
        let s = C64::new(0.0, TAU * f_hz);
        let z: C64 = self.zeros_hz.iter().map(|&z| s / (TAU * z) + 1.0).product();
        let p: C64 = self.poles_hz.iter().map(|&p| s / (TAU * p) + 1.0).product();
        z / p * self.gain
    }

    /// `w(s)` as a rational function in s (descending powers).
    ///
    /// # Errors
    /// Zeros or poles that do not form a valid transfer function.
    pub fn rational(&self) -> Result<Rational> {
        let poly = |corners: &[f64]| {
            corners.iter().fold(vec![1.0], |acc, &c| {
                let mut out = vec![0.0; acc.len() + 1];
                for (i, a) in acc.iter().enumerate() {
                    out[i] += a / (TAU * c);
                    out[i + 1] += a;
                }
                out
            })
        };
        let num: Vec<f64> = poly(&self.zeros_hz).iter().map(|v| v * self.gain).collect();
        Rational::new(num, poly(&self.poles_hz))
    }
}

/// A fitted overbound and how tight it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightFit {
    /// The weight.
    pub weight: Weight,
    /// Order (number of pole–zero pairs).
    pub order: usize,
    /// Mean of `20 log10(|w|/r)` over the lines with `r > 0`.
    pub mean_excess_db: f64,
    /// Largest such excess.
    pub max_excess_db: f64,
    /// Points of the certification grid.
    pub certified_points: usize,
}

/// The certification grid (10 points per line interval, log-spaced) with the interpolated radius.
pub fn dense_radius(freq: &[f64], r: &[f64]) -> Vec<(f64, f64)> {
    let x: Vec<f64> = freq.iter().map(|f| f.ln()).collect();
    let y: Vec<f64> = r.iter().map(|v| v.max(1e-300).ln()).collect();
    let mut out = Vec::new();
    for k in 0..x.len().saturating_sub(1) {
        for m in 0..10 {
            let xm = x[k] + (x[k + 1] - x[k]) * m as f64 / 10.0;
            let lin = y[k] + (y[k + 1] - y[k]) * (xm - x[k]) / (x[k + 1] - x[k]);
            let quad = if x.len() >= 3 {
                let j = if k + 2 < x.len() { k } else { k - 1 };
                let (a, b, c) = (x[j], x[j + 1], x[j + 2]);
                y[j] * (xm - b) * (xm - c) / ((a - b) * (a - c))
                    + y[j + 1] * (xm - a) * (xm - c) / ((b - a) * (b - c))
                    + y[j + 2] * (xm - a) * (xm - b) / ((c - a) * (c - b))
            } else {
                lin
            };
            out.push((xm.exp(), lin.max(quad).exp()));
        }
    }
    if let (Some(&f), Some(&v)) = (freq.last(), r.last()) {
        out.push((f, v));
    }
    out
}

/// The tightest weight of `order` pole–zero pairs bounding `radius` at `freq` (module doc).
///
/// # Errors
/// Not one radius per line, non-positive lines or non-finite or negative radii, an order above 6,
/// or an overbound that cannot be certified.
pub fn overbound(freq: &[f64], radius: &[f64], order: usize) -> Result<WeightFit> {
    if freq.len() != radius.len() || freq.is_empty() {
        return Err(Error::usage("the overbound needs one radius per line"));
    }
    if freq.iter().any(|f| f.is_nan() || *f <= 0.0) || radius.iter().any(|r| !r.is_finite() || *r < 0.0) {
        return Err(Error::data("the overbound needs positive lines and finite, non-negative radii"));
    }
    if order > 6 {
        return Err(Error::usage(format!("weight order {order} is more than 6")));
    }
    let rmax = radius.iter().copied().fold(0.0, f64::max);
    let used: Vec<usize> = (0..freq.len()).filter(|&i| radius[i] > 1e-12 * rmax).collect();
    let (flo, fhi) = (freq[0], freq[freq.len() - 1]);
    let shape = |x: &[f64]| Weight {
        gain: 1.0,
        zeros_hz: x[..order].iter().map(|v| v.exp()).collect(),
        poles_hz: x[order..].iter().map(|v| v.exp()).collect(),
    };
    let gain_for = |w: &Weight| used.iter().map(|&i| radius[i] / w.at(freq[i]).norm()).fold(0.0, f64::max);
    let cost = |x: &[f64]| {
        // corners within two decades of the band
        let (lo, hi) = ((flo / 100.0).ln(), (fhi * 100.0).ln());
        if x.iter().any(|v| *v < lo || *v > hi) {
            return f64::INFINITY;
        }
        let w = shape(x);
        let g = gain_for(&w);
        used.iter().map(|&i| ((g * w.at(freq[i]).norm()) / radius[i]).ln().powi(2)).sum::<f64>()
            / used.len() as f64
    };
    let mut best_x = vec![0.0; 2 * order];
    if order > 0 && !used.is_empty() {
        let spread = |k: usize, a: f64, b: f64| {
            (flo.ln() + (fhi / flo).ln() * (a + (b - a) * (k as f64 + 0.5) / order as f64)).min(fhi.ln())
        };
        let starts: Vec<Vec<f64>> = [(0.0, 1.0, 0.0, 1.0), (0.0, 0.5, 0.5, 1.0), (0.5, 1.0, 0.0, 0.5)]
            .iter()
            .map(|&(za, zb, pa, pb)| {
                (0..order).map(|k| spread(k, za, zb)).chain((0..order).map(|k| spread(k, pa, pb))).collect()
            })
            .collect();
        let mut best = f64::INFINITY;
        for s in starts {
            let m = nelder_mead(cost, &s, 0.7, (1e-10, 1e-6), 3000);
            if m.f < best {
                best = m.f;
                best_x = m.x;
            }
        }
    }
    let mut w = shape(&best_x);
    let dense = dense_radius(freq, radius);
    let g_lines = gain_for(&w);
    let g_dense = dense.iter().map(|&(f, r)| r / w.at(f).norm()).fold(0.0, f64::max);
    w.gain = if order == 0 { rmax.max(g_dense) } else { g_lines.max(g_dense) };
    let ex: Vec<f64> = used.iter().map(|&i| 20.0 * (w.at(freq[i]).norm() / radius[i]).log10()).collect();
    let mean = if ex.is_empty() { 0.0 } else { ex.iter().sum::<f64>() / ex.len() as f64 };
    Ok(WeightFit {
        weight: w,
        order,
        mean_excess_db: mean,
        max_excess_db: ex.iter().copied().fold(0.0, f64::max),
        certified_points: dense.len(),
    })
}
