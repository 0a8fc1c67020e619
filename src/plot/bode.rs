//! Bode grids: for an ny × nu FRF, a magnitude panel above a phase panel for every element,
//! columns by input, several FRFs overlaid (measured data as markers, models as lines).

use super::{color, draw_err, draw_legend, log_tick_in, padded_range, tick, tick_in};
use crate::error::{Error, Result};
use crate::frf::Frf;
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

/// One FRF in a Bode plot.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The data.
    pub frf: &'a Frf,
    /// Drawing style.
    pub style: Style,
}

/// Draw the Bode grid of all `series` (which must share inputs and outputs) as SVG.
///
/// # Errors
/// No series, series of other channels than the first, or a drawing backend error.
pub fn bode_svg(title: &str, series: &[Series]) -> Result<String> {
    bode_grid(title, series, &[])
}

/// The Bode grid with a third panel per element: the magnitudes of `residual` (e.g. `|H − Ĥ|`
/// with the data's σ, so that a fit shows whether its error is at the noise level).
///
/// # Errors
/// No residual, and what [`bode_svg`] refuses.
pub fn bode_with_residual_svg(title: &str, series: &[Series], residual: &[Series]) -> Result<String> {
    if residual.is_empty() {
        return Err(Error::usage("no residual to plot"));
    }
    bode_grid(title, series, residual)
}

fn bode_grid(title: &str, series: &[Series], residual: &[Series]) -> Result<String> {
    let first = series.first().ok_or_else(|| Error::usage("nothing to plot"))?.frf;
    let (ny, nu, _) = first.shape();
    if series.iter().chain(residual).any(|s| s.frf.inputs.len() != nu || s.frf.outputs.len() != ny) {
        return Err(Error::usage("all FRFs in one Bode plot need the same inputs and outputs"));
    }
    let fmin = series
        .iter()
        .flat_map(|s| s.frf.freq_hz.iter().copied())
        .filter(|f| *f > 0.0)
        .fold(f64::INFINITY, f64::min);
    let fmax = series.iter().flat_map(|s| s.frf.freq_hz.iter().copied()).fold(0.0, f64::max);
    if !(fmin.is_finite() && fmax > 0.0) {
        return Err(Error::usage("a Bode plot needs positive frequencies"));
    }
    let (flo, fhi) = if fmax > fmin { (fmin / 1.25, fmax * 1.25) } else { (fmin / 2.0, fmin * 2.0) };
    let (cell_w, mag_h, ph_h, top) = (460u32, 230u32, 170u32, 40u32);
    let res_h = if residual.is_empty() { 0 } else { 170u32 };
    let size = (cell_w * nu as u32, top + (mag_h + ph_h + res_h) * ny as u32);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(draw_err)?;
        let rows = root.split_evenly((ny, 1));
        for (o, row) in rows.iter().enumerate() {
            let (mag_row, rest) = row.split_vertically(mag_h);
            let (ph_row, res_row) = rest.split_vertically(ph_h);
            let mags = mag_row.split_evenly((1, nu));
            let phs = ph_row.split_evenly((1, nu));
            let ress = res_row.split_evenly((1, nu));
            for i in 0..nu {
                let mag: Vec<Vec<f64>> = series
                    .iter()
                    .map(|s| s.frf.element(o, i).iter().map(|c| 20.0 * c.norm().log10()).collect())
                    .collect();
                let mut ph: Vec<Vec<f64>> = series
                    .iter()
                    .map(|s| crate::numerics::phase::unwrapped_phase_deg(s.frf.element(o, i)))
                    .collect();
                let freqs: Vec<&[f64]> = series.iter().map(|s| s.frf.freq_hz.as_slice()).collect();
                align_branches(&freqs, &mut ph);
                // confidence discs as error bars: |G| ± r in dB (the lower end at most 40 dB
                // below), phase ± asin(r/|G|)
                let (mut mag_bars, mut ph_bars) = (Vec::new(), Vec::new());
                for (k, s) in series.iter().enumerate() {
                    let Some(conf) = &s.frf.confidence else {
                        mag_bars.push(None);
                        ph_bars.push(None);
                        continue;
                    };
                    let nf = s.frf.freq_hz.len();
                    let start = (o * s.frf.inputs.len() + i) * nf;
                    let radius = &conf.radius[start..start + nf];
                    let g = s.frf.element(o, i);
                    mag_bars.push(Some(
                        g.iter()
                            .zip(radius)
                            .map(|(v, r)| {
                                let m = v.norm();
                                let lo = 20.0 * (m - r).max(m * 0.01).log10();
                                (lo, 20.0 * (m + r).log10())
                            })
                            .collect::<Vec<_>>(),
                    ));
                    ph_bars.push(Some(
                        g.iter()
                            .zip(radius)
                            .zip(&ph[k])
                            .map(|((v, r), p)| {
                                let d = (r / v.norm()).min(1.0).asin().to_degrees();
                                let d = if r >= &v.norm() { 180.0 } else { d };
                                (p - d, p + d)
                            })
                            .collect::<Vec<_>>(),
                    ));
                }
                let caption = format!("from {} to {}", first.inputs[i], first.outputs[o]);
                panel(
                    &mags[i],
                    &caption,
                    "Magnitude [dB]",
                    None,
                    (flo, fhi),
                    series,
                    (&mag, &mag_bars),
                    o == 0 && i == 0 && series.len() > 1,
                )?;
                panel(
                    &phs[i],
                    "",
                    "Phase [deg]",
                    Some("Frequency [Hz]"),
                    (flo, fhi),
                    series,
                    (&ph, &ph_bars),
                    false,
                )?;
                if !residual.is_empty() {
                    let res: Vec<Vec<f64>> = residual
                        .iter()
                        .map(|s| s.frf.element(o, i).iter().map(|c| 20.0 * c.norm().log10()).collect())
                        .collect();
                    let none: Vec<Option<Bars>> = vec![None; residual.len()];
                    panel(
                        &ress[i],
                        "",
                        "Residual [dB]",
                        Some("Frequency [Hz]"),
                        (flo, fhi),
                        residual,
                        (&res, &none),
                        o == 0 && i == 0,
                    )?;
                }
            }
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

/// Shift every phase curve after the first by a multiple of 360° onto the first one's branch
/// (compared at the first curve's line nearest to the curve's own first line), so that a model
/// drawn over its data is not 360° away from them.
fn align_branches(freqs: &[&[f64]], ph: &mut [Vec<f64>]) {
    let Some((f0, rest)) = freqs.split_first() else { return };
    let Some(p0) = ph.first().cloned() else { return };
    if p0.is_empty() {
        return;
    }
    for (f, p) in rest.iter().zip(ph.iter_mut().skip(1)) {
        let (Some(&fa), Some(&pa)) = (f.first(), p.first()) else { continue };
        let near = f0
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - fa).abs().total_cmp(&(b.1 - fa).abs()))
            .map_or(0, |(k, _)| k);
        let shift = 360.0 * ((p0[near] - pa) / 360.0).round();
        if shift != 0.0 {
            p.iter_mut().for_each(|v| *v += shift);
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    y_desc: &str,
    x_desc: Option<&str>,
    (flo, fhi): (f64, f64),
    series: &[Series],
    (values, bars): (&[Vec<f64>], &[Option<Bars>]),
    legend: bool,
) -> Result<()> {
    let bar_ends = bars.iter().flatten().flatten().flat_map(|&(a, b)| [a, b]);
    let (ylo, yhi) = padded_range(values.iter().flatten().copied().chain(bar_ends), 0.08);
    let mut b = ChartBuilder::on(area);
    b.margin(6).x_label_area_size(if x_desc.is_some() { 34 } else { 20 }).y_label_area_size(58);
    if !caption.is_empty() {
        b.caption(caption, ("sans-serif", 15));
    }
    let mut chart = b.build_cartesian_2d((flo..fhi).log_scale(), ylo..yhi).map_err(draw_err)?;
    let ytick = tick_in((ylo, yhi));
    let xtick = log_tick_in((flo, fhi));
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_desc)
        .y_labels(6)
        .x_label_formatter(&xtick)
        .y_label_formatter(&ytick)
        .label_style(("sans-serif", 12))
        .light_line_style(RGBColor(240, 240, 240));
    if let Some(x) = x_desc {
        mesh.x_desc(x);
    }
    mesh.draw().map_err(draw_err)?;
    for (k, (s, v)) in series.iter().zip(values).enumerate() {
        let c = color(k);
        if let Some(b) = &bars[k] {
            chart
                .draw_series(s.frf.freq_hz.iter().zip(b).filter(|(f, _)| **f > 0.0).map(|(&f, &(lo, hi))| {
                    PathElement::new(vec![(f, lo), (f, hi)], c.mix(0.45).stroke_width(2))
                }))
                .map_err(draw_err)?;
        }
        let pts: Vec<(f64, f64)> = s
            .frf
            .freq_hz
            .iter()
            .copied()
            .zip(v.iter().copied())
            .filter(|(f, y)| *f > 0.0 && y.is_finite())
            .collect();
        let drawn = match s.style {
            Style::Line => chart.draw_series(LineSeries::new(pts, c.stroke_width(2))).map_err(draw_err)?,
            Style::Markers => {
                chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled()))).map_err(draw_err)?
            }
        };
        if legend {
            let style = s.style;
            drawn.label(s.label).legend(move |(x, y)| -> DynElement<'static, _, _> {
                match style {
                    Style::Line => PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)).into_dyn(),
                    Style::Markers => Circle::new((x + 9, y), 3, c.filled()).into_dyn(),
                }
            });
        }
    }
    if legend {
        draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
    }
    Ok(())
}

/// Coherence per element (like Figure 4.2): an ny × nu grid of panels, coherence in [0, 1]
/// against log frequency, markers at the lines.
///
/// # Errors
/// An FRF without coherence, or without positive frequencies.
pub fn coherence_svg(title: &str, frf: &Frf) -> Result<String> {
    let coh = frf.coherence.as_ref().ok_or_else(|| Error::usage("the FRF carries no coherence"))?;
    let (ny, nu, nf) = frf.shape();
    let fmin = frf.freq_hz.iter().copied().filter(|f| *f > 0.0).fold(f64::INFINITY, f64::min);
    let fmax = frf.freq_hz.iter().copied().fold(0.0, f64::max);
    if !fmin.is_finite() {
        return Err(Error::usage("a coherence plot needs positive frequencies"));
    }
    let (flo, fhi) = if fmax > fmin { (fmin / 1.25, fmax * 1.25) } else { (fmin / 2.0, fmin * 2.0) };
    let mut buf = String::new();
    {
        let root =
            SVGBackend::with_string(&mut buf, (460 * nu as u32, 40 + 230 * ny as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(draw_err)?;
        let cells = root.split_evenly((ny, nu));
        for o in 0..ny {
            for i in 0..nu {
                let mut chart = ChartBuilder::on(&cells[o * nu + i])
                    .margin(6)
                    .caption(format!("from {} to {}", frf.inputs[i], frf.outputs[o]), ("sans-serif", 15))
                    .x_label_area_size(34)
                    .y_label_area_size(50)
                    .build_cartesian_2d((flo..fhi).log_scale(), 0.0..1.05)
                    .map_err(draw_err)?;
                let xtick = log_tick_in((flo, fhi));
                chart
                    .configure_mesh()
                    .x_desc("Frequency [Hz]")
                    .y_desc("Coherence [-]")
                    .x_label_formatter(&xtick)
                    .y_label_formatter(&tick)
                    .label_style(("sans-serif", 12))
                    .light_line_style(RGBColor(240, 240, 240))
                    .draw()
                    .map_err(draw_err)?;
                let start = (o * nu + i) * nf;
                let pts: Vec<(f64, f64)> = frf
                    .freq_hz
                    .iter()
                    .copied()
                    .zip(coh[start..start + nf].iter().copied())
                    .filter(|(f, _)| *f > 0.0)
                    .collect();
                let c = color(0);
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.mix(0.4).stroke_width(1)))
                    .map_err(draw_err)?;
                chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                    .map_err(draw_err)?;
            }
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_curve_is_drawn_on_its_datas_phase_branch() {
        // the data start at low frequency near −90°, the model curve starts where its own phase
        // wrapped into (−180°, 180°] is +90° (true −270°): shifted by −360° onto the data's branch
        let data_f = [0.1, 1.0, 10.0];
        let data = vec![-95.0, -180.0, -262.0];
        let model_f = [9.0, 20.0];
        let model = vec![98.0, 95.0];
        let mut ph = vec![data, model];
        align_branches(&[&data_f, &model_f], &mut ph);
        assert_eq!(ph[1], vec![-262.0, -265.0]);
        assert_eq!(ph[0], vec![-95.0, -180.0, -262.0]);
    }
    use crate::C64;

    #[test]
    fn unwrap_removes_jumps() {
        let v: Vec<C64> = (0..50).map(|i| C64::from_polar(1.0, -0.2 * i as f64)).collect();
        let p = crate::numerics::phase::unwrapped_phase_deg(&v);
        for (i, x) in p.iter().enumerate() {
            assert!((x - (-0.2 * i as f64).to_degrees()).abs() < 1e-9);
        }
    }

    #[test]
    fn draws_a_grid_with_labels() {
        let frf = Frf::new(
            vec!["u1".into(), "u2".into()],
            vec!["y1".into(), "y2".into()],
            vec![0.1, 1.0, 10.0],
            (0..12).map(|i| C64::new(1.0 + i as f64, -0.5)).collect(),
        )
        .unwrap();
        let svg = bode_svg(
            "test",
            &[
                Series { label: "a", frf: &frf, style: Style::Markers },
                Series { label: "b", frf: &frf, style: Style::Line },
            ],
        )
        .unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("from u2 to y1") && svg.contains("Phase [deg]"));
        assert!(svg.matches("<circle").count() >= 12);
    }
}
