//! Bode grids: for an ny × nu FRF, a magnitude panel above a phase panel for every element,
//! columns by input, several FRFs overlaid (measured data as markers, models as lines).

use super::HouseStyle;
use super::layer::{Axis, Layers, Swatch, canvas};
use super::{color, draw_err, log_axis, padded_range, tick, tick_in};
use crate::C64;
use crate::error::{Error, Result};
use plotters::prelude::*;

/// Error bars `(low, high)`, one per frequency.
type Bars = Vec<(f64, f64)>;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Markers at the lines (measurements).
    Markers,
    /// A solid line (models on a dense grid).
    Line,
}

/// A frequency response as plain arrays (`crate::frf::Frf::plot_data` gives one), indexed
/// `[output][input][frequency]` like every response in frfkit.
#[derive(Debug, Clone, Copy)]
pub struct Response<'a> {
    /// Input names (the columns of the grid).
    pub inputs: &'a [String],
    /// Output names (the rows).
    pub outputs: &'a [String],
    /// Frequencies in Hz.
    pub freq_hz: &'a [f64],
    /// Values, flat `[output][input][frequency]`.
    pub values: &'a [C64],
    /// Confidence-disc radii, same layout, drawn as error bars or a band.
    pub radius: Option<&'a [f64]>,
    /// Weak-input lines, flat `[input][frequency]`, drawn hollow.
    pub weak: Option<&'a [bool]>,
}

impl Response<'_> {
    fn range(&self, o: usize, i: usize) -> std::ops::Range<usize> {
        let nf = self.freq_hz.len();
        let start = (o * self.inputs.len() + i) * nf;
        start..start + nf
    }
    #[doc(hidden)]
    pub fn element(&self, o: usize, i: usize) -> &[C64] {
        &self.values[self.range(o, i)]
    }
    fn weak(&self, i: usize, l: usize) -> bool {
        self.weak.is_some_and(|w| w[i * self.freq_hz.len() + l])
    }
}

/// One response in a Bode plot.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The data.
    pub data: Response<'a>,
    /// Drawing style.
    pub style: Style,
}

/// Series with more points than this are drawn as a line (their confidence as a shaded band)
/// rather than as markers: thousands of markers (an LPM or H1 estimate) hide each other and
/// make huge files.
pub const DENSE: usize = 200;

/// Draw the Bode grid of all `series` (which must share inputs and outputs) as SVG.
///
/// # Errors
/// No series, series of other channels than the first, or a drawing backend error.
pub fn bode_svg(title: &str, series: &[Series]) -> Result<String> {
    bode_grid(title, series, &[], &[])
}

/// The Bode grid with a third panel per element: the magnitudes of `residual` (e.g. `|H − Ĥ|`
/// with the data's σ, so that a fit shows whether its error is at the noise level), and the
/// frequency intervals `unfitted` (Hz) shaded in every panel.
///
/// # Errors
/// No residual, and what [`bode_svg`] refuses.
pub fn bode_with_residual_svg(
    title: &str,
    series: &[Series],
    residual: &[Series],
    unfitted: &[(f64, f64)],
) -> Result<String> {
    if residual.is_empty() {
        return Err(Error::usage("no residual to plot"));
    }
    bode_grid(title, series, residual, unfitted)
}

/// Shading of the frequencies a fit did not use.
const UNFITTED: RGBColor = RGBColor(120, 120, 120);

fn bode_grid(title: &str, series: &[Series], residual: &[Series], unfitted: &[(f64, f64)]) -> Result<String> {
    let first = series.first().ok_or_else(|| Error::usage("nothing to plot"))?.data;
    let (ny, nu) = (first.outputs.len(), first.inputs.len());
    if series.iter().chain(residual).any(|s| {
        s.data.inputs.len() != nu
            || s.data.outputs.len() != ny
            || s.data.values.len() != ny * nu * s.data.freq_hz.len()
            || s.data.radius.is_some_and(|r| r.len() != s.data.values.len())
            || s.data.weak.is_some_and(|w| w.len() != nu * s.data.freq_hz.len())
    }) {
        return Err(Error::usage("all FRFs in one Bode plot need the same inputs and outputs"));
    }
    let fmin = series
        .iter()
        .flat_map(|s| s.data.freq_hz.iter().copied())
        .filter(|f| *f > 0.0)
        .fold(f64::INFINITY, f64::min);
    let fmax = series.iter().flat_map(|s| s.data.freq_hz.iter().copied()).fold(0.0, f64::max);
    if !(fmin.is_finite() && fmax > 0.0) {
        return Err(Error::usage("a Bode plot needs positive frequencies"));
    }
    let (flo, fhi) = if fmax > fmin { (fmin / 1.25, fmax * 1.25) } else { (fmin / 2.0, fmin * 2.0) };
    let (cell_w, mag_h, ph_h) = (600u32, 270u32, 200u32);
    let res_h = if residual.is_empty() { 0 } else { 190u32 };
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, cell_w * nu as u32, (mag_h + ph_h + res_h) * ny as u32, title, 20)?;
        let rows = root.split_evenly((ny, 1));
        let has_weak = series.iter().any(|s| s.data.weak.is_some_and(|w| w.iter().any(|&x| x)));
        let shade: Vec<(f64, f64)> =
            unfitted.iter().map(|&(a, b)| (a.max(flo), b.min(fhi))).filter(|(a, b)| a < b).collect();
        for (o, row) in rows.iter().enumerate() {
            let (mag_row, rest) = row.split_vertically(mag_h);
            let (ph_row, res_row) = rest.split_vertically(ph_h);
            let mags = mag_row.split_evenly((1, nu));
            let phs = ph_row.split_evenly((1, nu));
            let ress = res_row.split_evenly((1, nu));
            for i in 0..nu {
                let mag: Vec<Vec<f64>> = series
                    .iter()
                    .map(|s| s.data.element(o, i).iter().map(|c| 20.0 * c.norm().log10()).collect())
                    .collect();
                let mut ph: Vec<Vec<f64>> = series
                    .iter()
                    .map(|s| crate::numerics::phase::unwrapped_phase_deg(s.data.element(o, i)))
                    .collect();
                let freqs: Vec<&[f64]> = series.iter().map(|s| s.data.freq_hz).collect();
                align_branches(&freqs, &mut ph);
                let (mag_bars, ph_bars) = confidence_bars(series, o, i, &ph);
                let first_panel = o == 0 && i == 0;
                let caption = format!("from {} to {}", first.inputs[i], first.outputs[o]);
                let common = Common { flo, fhi, shade: &shade, column: i };
                panel(
                    &mut layers,
                    &mags[i],
                    (&caption, "Magnitude [dB]", None),
                    &common,
                    series,
                    (&mag, &mag_bars),
                    first_panel && (series.len() > 1 || !shade.is_empty() || has_weak),
                )?;
                panel(
                    &mut layers,
                    &phs[i],
                    ("", "Phase [deg]", Some("Frequency [Hz]")),
                    &common,
                    series,
                    (&ph, &ph_bars),
                    false,
                )?;
                if !residual.is_empty() {
                    let res: Vec<Vec<f64>> = residual
                        .iter()
                        .map(|s| s.data.element(o, i).iter().map(|c| 20.0 * c.norm().log10()).collect())
                        .collect();
                    let none: Vec<Option<Bars>> = vec![None; residual.len()];
                    panel(
                        &mut layers,
                        &ress[i],
                        ("", "Residual [dB]", Some("Frequency [Hz]")),
                        &common,
                        residual,
                        (&res, &none),
                        first_panel,
                    )?;
                }
            }
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

/// Confidence discs as error bars, per series (None without confidence): `|G| ± r` in dB (the
/// lower end at most 40 dB below) and phase `± asin(r/|G|)` (±180° once the disc holds 0).
fn confidence_bars(
    series: &[Series],
    o: usize,
    i: usize,
    ph: &[Vec<f64>],
) -> (Vec<Option<Bars>>, Vec<Option<Bars>>) {
    let (mut mag_bars, mut ph_bars) = (Vec::new(), Vec::new());
    for (k, s) in series.iter().enumerate() {
        let Some(all) = s.data.radius else {
            mag_bars.push(None);
            ph_bars.push(None);
            continue;
        };
        let radius = &all[s.data.range(o, i)];
        let g = s.data.element(o, i);
        mag_bars.push(Some(
            g.iter()
                .zip(radius)
                .map(|(v, r)| {
                    let m = v.norm();
                    (20.0 * (m - r).max(m * 0.01).log10(), 20.0 * (m + r).log10())
                })
                .collect(),
        ));
        ph_bars.push(Some(
            g.iter()
                .zip(radius)
                .zip(&ph[k])
                .map(|((v, r), p)| {
                    let d = if *r >= v.norm() { 180.0 } else { (r / v.norm()).asin().to_degrees() };
                    (p - d, p + d)
                })
                .collect(),
        ));
    }
    (mag_bars, ph_bars)
}

/// Shift every phase curve after the first by a multiple of 360° onto the first one's branch:
/// the multiple that is the median of the differences at every line of the first curve inside
/// the other's frequency range (the other's nearest point in log frequency), so that a model
/// drawn over its data is not 360° away from them even where a few noisy lines — at low
/// frequency, where the unwrapping starts — are.
#[doc(hidden)]
pub fn align_branches(freqs: &[&[f64]], ph: &mut [Vec<f64>]) {
    let Some((f0, rest)) = freqs.split_first() else { return };
    let Some(p0) = ph.first().cloned() else { return };
    if p0.is_empty() {
        return;
    }
    for (f, p) in rest.iter().zip(ph.iter_mut().skip(1)) {
        let (Some(&lo), Some(&hi)) = (f.first(), f.last()) else { continue };
        let nearest = |x: f64| -> usize {
            let k = f.partition_point(|v| *v < x).min(f.len() - 1);
            if k > 0 && (x.ln() - f[k - 1].ln()).abs() < (f[k].ln() - x.ln()).abs() { k - 1 } else { k }
        };
        let mut turns: Vec<f64> = f0
            .iter()
            .zip(&p0)
            .filter(|(x, v)| **x >= lo && **x <= hi && **x > 0.0 && v.is_finite())
            .map(|(x, v)| ((v - p[nearest(*x)]) / 360.0).round())
            .collect();
        if turns.is_empty() {
            // no overlap: the line of the first curve nearest to this one's start
            let fa = lo;
            let near = f0.iter().enumerate().min_by(|a, b| (a.1 - fa).abs().total_cmp(&(b.1 - fa).abs()));
            if let (Some((k, _)), Some(&pa)) = (near, p.first()) {
                turns.push(((p0[k] - pa) / 360.0).round());
            }
        }
        if turns.is_empty() {
            continue;
        }
        turns.sort_by(f64::total_cmp);
        let shift = 360.0 * turns[turns.len() / 2];
        if shift != 0.0 {
            p.iter_mut().for_each(|v| *v += shift);
        }
    }
}

/// What every panel of one grid shares.
struct Common<'a> {
    flo: f64,
    fhi: f64,
    /// Frequency intervals shaded as not fitted.
    shade: &'a [(f64, f64)],
    /// The input (column) of the element drawn: its weak-input lines are drawn grey.
    column: usize,
}

/// Colour of lines whose input is too weak.
const WEAK: RGBColor = RGBColor(185, 185, 185);

/// Maximal runs of equal values of `mask`, each as the index range and its value; a run after
/// the first starts one point early so consecutive runs join.
fn runs(mask: &[bool]) -> Vec<(std::ops::Range<usize>, bool)> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=mask.len() {
        if i == mask.len() || mask[i] != mask[start] {
            out.push((start.saturating_sub(usize::from(start > 0))..i, mask[start]));
            start = i;
        }
    }
    out
}

/// Marker radius for a series of `n` points: 3 px up to 60, 2 px up to [`DENSE`].
fn marker_radius(n: usize) -> f64 {
    if n <= 60 { 3.0 } else { 2.0 }
}

fn panel<DB: DrawingBackend>(
    layers: &mut Layers,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    (caption, y_desc, x_desc): (&str, &str, Option<&str>),
    common: &Common,
    series: &[Series],
    (values, bars): (&[Vec<f64>], &[Option<Bars>]),
    legend: bool,
) -> Result<()> {
    let (flo, fhi) = (common.flo, common.fhi);
    // the axis range follows the lines with enough input (weak ones may be wild), unless all are weak
    let strong = |k: usize, l: usize| !series[k].data.weak(common.column, l);
    let any_strong = (0..series.len()).any(|k| (0..values[k].len()).any(|l| strong(k, l)));
    let keep = |k: usize, l: usize| !any_strong || strong(k, l);
    let kept_values = values
        .iter()
        .enumerate()
        .flat_map(|(k, v)| v.iter().enumerate().filter(move |(l, _)| keep(k, *l)).map(|(_, x)| *x));
    let bar_ends =
        bars.iter().enumerate().filter_map(|(k, b)| b.as_ref().map(|b| (k, b))).flat_map(|(k, b)| {
            b.iter().enumerate().filter(move |(l, _)| keep(k, *l)).flat_map(|(_, &(a, b))| [a, b])
        });
    let (ylo, yhi) = padded_range(kept_values.chain(bar_ends), 0.08);
    let mut b = ChartBuilder::on(area);
    b.margin(6).x_label_area_size(if x_desc.is_some() { 34 } else { 20 }).y_label_area_size(58);
    if !caption.is_empty() {
        b.caption(caption, ("sans-serif", 15));
    }
    let mut chart = b.build_cartesian_2d(log_axis(flo, fhi), ylo..yhi).map_err(draw_err)?;
    let ytick = tick_in((ylo, yhi));
    let xtick = tick;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_desc).y_labels(6).house_style(&xtick, &ytick);
    if let Some(x) = x_desc {
        mesh.x_desc(x);
    }
    mesh.draw().map_err(draw_err)?;
    let mut layer = layers.open(&mut chart, Axis::Log(flo, fhi), Axis::Lin(ylo, yhi))?;
    for &(a, b) in common.shade {
        layer.shade_x(a, b, UNFITTED, 0.14);
    }
    let mut entries = Vec::new();
    let mut any_weak = false;
    for (k, (s, v)) in series.iter().zip(values).enumerate() {
        let c = color(k);
        let f = &s.data.freq_hz;
        let n = f.iter().filter(|f| **f > 0.0).count();
        let dense = n > DENSE;
        if let Some(b) = &bars[k] {
            if dense {
                let (lo, hi): (Vec<f64>, Vec<f64>) = b.iter().copied().unzip();
                layer.band(f, &lo, &hi, c, 0.22);
            } else {
                layer.bars(f.iter().zip(b).map(|(&f, &(lo, hi))| (f, lo, hi)), c, 2.0);
            }
        }
        let weak: Vec<bool> = (0..f.len()).map(|l| s.data.weak(common.column, l)).collect();
        any_weak |= weak.iter().any(|w| *w);
        // the points whose input is weak (`true`) or strong (`false`)
        let pts = |weak_ones: bool| -> Vec<(f64, f64)> {
            f.iter()
                .copied()
                .zip(v.iter().copied())
                .zip(&weak)
                .filter(|(_, w)| **w == weak_ones)
                .map(|(p, _)| p)
                .collect()
        };
        let swatch = match (s.style, dense) {
            (Style::Line, _) => {
                layer.line(f.iter().copied().zip(v.iter().copied()), c, 2.0, 1.0, "");
                Swatch::Line(c, 2.0)
            }
            (Style::Markers, true) => {
                // runs of strong lines in colour, weak runs in grey, each run its own polyline
                for (run, is_weak) in runs(&weak) {
                    let seg = f[run.clone()].iter().copied().zip(v[run].iter().copied());
                    layer.line(seg, if is_weak { WEAK } else { c }, 1.2, 1.0, "");
                }
                Swatch::Line(c, 1.2)
            }
            (Style::Markers, false) => {
                layer.markers(pts(true), marker_radius(n), WEAK);
                layer.markers(pts(false), marker_radius(n), c);
                Swatch::Marker(c)
            }
        };
        entries.push((s.label.to_string(), swatch));
    }
    if any_weak {
        entries.push(("weak input (grey)".into(), Swatch::Marker(WEAK)));
    }
    if legend {
        if !common.shade.is_empty() {
            entries.push(("not fitted".into(), Swatch::Patch(UNFITTED, 0.3)));
        }
        layer.legend(&entries);
    }
    layers.close(layer);
    Ok(())
}

/// Coherence per element (like Figure 4.2): an ny × nu grid of panels, coherence in [0, 1]
/// against log frequency, markers at the lines.
///
/// # Errors
/// A coherence of another length than the response, or no positive frequencies.
pub fn coherence_svg(title: &str, frf: Response, coh: &[f64]) -> Result<String> {
    let (ny, nu, nf) = (frf.outputs.len(), frf.inputs.len(), frf.freq_hz.len());
    if coh.len() != ny * nu * nf {
        return Err(Error::usage("the coherence does not match the response's shape"));
    }
    let fmin = frf.freq_hz.iter().copied().filter(|f| *f > 0.0).fold(f64::INFINITY, f64::min);
    let fmax = frf.freq_hz.iter().copied().fold(0.0, f64::max);
    if !fmin.is_finite() {
        return Err(Error::usage("a coherence plot needs positive frequencies"));
    }
    let (flo, fhi) = if fmax > fmin { (fmin / 1.25, fmax * 1.25) } else { (fmin / 2.0, fmin * 2.0) };
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 600 * nu as u32, 270 * ny as u32, title, 20)?;
        let cells = root.split_evenly((ny, nu));
        for o in 0..ny {
            for i in 0..nu {
                let mut chart = ChartBuilder::on(&cells[o * nu + i])
                    .margin(6)
                    .caption(format!("from {} to {}", frf.inputs[i], frf.outputs[o]), ("sans-serif", 15))
                    .x_label_area_size(34)
                    .y_label_area_size(50)
                    .build_cartesian_2d(log_axis(flo, fhi), 0.0..1.05)
                    .map_err(draw_err)?;
                let xtick = tick;
                chart
                    .configure_mesh()
                    .x_desc("Frequency [Hz]")
                    .y_desc("Coherence [-]")
                    .house_style(&xtick, &tick)
                    .draw()
                    .map_err(draw_err)?;
                let mut layer = layers.open(&mut chart, Axis::Log(flo, fhi), Axis::Lin(0.0, 1.05))?;
                let start = (o * nu + i) * nf;
                let pts = || frf.freq_hz.iter().copied().zip(coh[start..start + nf].iter().copied());
                let c = color(0);
                let n = frf.freq_hz.iter().filter(|f| **f > 0.0).count();
                if n > DENSE {
                    layer.line(pts(), c, 1.2, 1.0, "");
                } else {
                    layer.line(pts(), c, 1.0, 0.4, "");
                    layer.markers(pts(), marker_radius(n), c);
                }
                layers.close(layer);
            }
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}
