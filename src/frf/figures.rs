//! The figures of the FRF stages: an estimate's Bode plot with its confidence and overlays,
//! its coherence, and a model's frequency response. Plain arrays go to [`crate::plot`].

use super::Frf;
use crate::error::{Error, Result};
use crate::plot::bode::{Series, Style, bode_svg, coherence_svg};
use std::path::Path;

/// One Bode series per FRF, labelled in order (the FRFs of several operating points or methods
/// on one figure).
pub fn labelled<'a>(frfs: &'a [Frf], labels: &'a [String], style: Style) -> Vec<Series<'a>> {
    frfs.iter().zip(labels).map(|(f, l)| Series { label: l, data: f.plot_data(), style }).collect()
}

/// The Bode plot of the estimate `g` (markers, labelled `label`) by `method` at confidence
/// `confidence`, with `overlays` (e.g. the true system) as lines.
///
/// # Errors
/// When the plot cannot be drawn.
pub fn estimate(
    g: &Frf,
    label: &str,
    overlays: &[(String, Frf)],
    method: &str,
    confidence: f64,
) -> Result<String> {
    let mut series = vec![Series { label, data: g.plot_data(), style: Style::Markers }];
    for (name, f) in overlays {
        series.push(Series { label: name, data: f.plot_data(), style: Style::Line });
    }
    let title = format!("FRF estimate ({method} method), {:.0} % confidence", 100.0 * confidence);
    bode_svg(&title, &series)
}

/// The coherence of the estimate `g` by `method`.
///
/// # Errors
/// An FRF without coherence, or when the plot cannot be drawn.
pub fn coherence(g: &Frf, method: &str) -> Result<String> {
    let coh = g.coherence.as_deref().ok_or_else(|| Error::usage("the FRF carries no coherence"))?;
    coherence_svg(&format!("Coherence ({method} method)"), g.plot_data(), coh)
}

/// The frequency response `frf` of the model read from `source`.
///
/// # Errors
/// When the plot cannot be drawn.
pub fn model(frf: &Frf, source: &str) -> Result<String> {
    let name = Path::new(source).file_name().map_or(source.to_string(), |n| n.to_string_lossy().into());
    bode_svg(
        &format!("Frequency response of {name}"),
        &[Series { label: "model", data: frf.plot_data(), style: Style::Line }],
    )
}
