//! The figures of the stage: the fit: data, model and residual Bode grid (with the unfitted bands shaded).

use super::kung::Realization;
use super::{Fit, FitOptions, residual};
use crate::C64;
use crate::error::Result;
use crate::frf::{Frf, log_grid};
use crate::lti::Domain;
use crate::plot::bode::{Series, Style, bode_with_residual_svg};
use crate::plot::xy::{Curve, line_svg};

/// Bode overlay of the data (markers) and the model on a dense log grid (line), with a residual
/// panel: `|H − Ĥ|` at the lines (markers) against the data's σ (line, when present).
pub(super) fn figure(title: &str, frf: &Frf, fitted: &Fit, opts: &FitOptions) -> Result<String> {
    let model = &fitted.model;
    let fmax = frf.freq_hz.last().copied().unwrap_or(1.0);
    let fmin = frf.freq_hz.iter().copied().find(|&f| f > 0.0).unwrap_or(fmax / 1e3);
    let hi = match model.domain {
        Domain::Discrete { dt } => (fmax * 1.25).min(0.5 / dt),
        Domain::Continuous => fmax * 1.25,
    };
    let lo = fmin / 1.25;
    // the dense grid, the data's lines and every mode's natural frequency (with its half-power
    // points): a lightly damped peak narrower than the grid's spacing is drawn at its height
    let mut grid = if hi > lo { log_grid(lo, hi, 600)? } else { frf.freq_hz.clone() };
    grid.extend(frf.freq_hz.iter().copied().filter(|&f| f > 0.0));
    for m in &fitted.report.modes {
        for f in [m.f_hz * (1.0 - m.zeta), m.f_hz, m.f_hz * (1.0 + m.zeta)] {
            if f > lo && f < hi && f.is_finite() {
                grid.push(f);
            }
        }
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    let dense = Frf::from_model(model, &grid)?;
    let mut r = residual(frf, model)?;
    // weak-input lines are drawn grey and kept out of the residual panel's range too
    r.input_level = frf.input_level.clone();
    let sigma = r
        .std
        .as_ref()
        .map(|s| {
            let values = s.iter().map(|&v| C64::new(v, 0.0)).collect();
            Frf::new(r.inputs.clone(), r.outputs.clone(), r.freq_hz.clone(), values).map(|mut f| {
                f.input_level = frf.input_level.clone();
                f
            })
        })
        .transpose()?;
    let mut residual = vec![Series { label: "|H − Ĥ|", data: r.plot_data(), style: Style::Markers }];
    if let Some(s) = &sigma {
        residual.push(Series { label: "σ of H", data: s.plot_data(), style: Style::Line });
    }
    bode_with_residual_svg(
        title,
        &[
            Series { label: "data", data: frf.plot_data(), style: Style::Markers },
            Series { label: "model", data: dense.plot_data(), style: Style::Line },
        ],
        &residual,
        &unfitted(&frf.freq_hz, &opts.band_weights),
    )
}

/// The frequency intervals (Hz) of the runs of lines a fit gives weight 0, for shading: each run
/// from the geometric mean with the fitted line below it to that with the fitted line above (open
/// at the ends), so a line at a band edge is visibly in or out.
pub fn unfitted(freq: &[f64], band_weights: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    let out_of_fit = |f: f64| band_weights.iter().any(|&(lo, hi, w)| w == 0.0 && f >= lo && f <= hi);
    let mut spans = Vec::new();
    let mut k = 0;
    while k < freq.len() {
        if !out_of_fit(freq[k]) {
            k += 1;
            continue;
        }
        let start = k;
        while k < freq.len() && out_of_fit(freq[k]) {
            k += 1;
        }
        let lo = if start == 0 { 0.0 } else { (freq[start - 1] * freq[start]).sqrt() };
        let hi = if k == freq.len() { f64::INFINITY } else { (freq[k - 1] * freq[k]).sqrt() };
        spans.push((lo, hi));
    }
    spans
}

/// `log10 σ_i` of the Hankel matrix with a line between the kept and the dropped ones.
pub(super) fn hankel(r: &Realization) -> Result<String> {
    let rep = &r.report;
    let x: Vec<f64> = (1..=rep.singular_values.len()).map(|i| i as f64).collect();
    let floor = rep.singular_values[0] * 1e-16;
    let y: Vec<f64> = rep.singular_values.iter().map(|s| s.max(floor).log10()).collect();
    let (lo, hi) = y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    let cut = [rep.order as f64 + 0.5; 2];
    line_svg(
        &format!("Hankel singular values (M = {} run(s) per input)", rep.runs.iter().min().unwrap_or(&0)),
        "index i",
        "log10 σ_i",
        &[
            Curve { label: "σ_i", x: &x, y: &y },
            Curve { label: &format!("order {}", rep.order), x: &cut, y: &[lo, hi] },
        ],
    )
}
