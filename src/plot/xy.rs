//! A plain x–y line plot (e.g. the convergence curves of Figure 4.3).

use super::HouseStyle;
use super::layer::{Axis, Layers, Swatch, canvas};
use super::{color, draw_err, log_axis, padded_range, tick, tick_in};
use crate::error::{Error, Result};
use plotters::prelude::*;

/// One curve.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Points.
    pub x: &'a [f64],
    /// Values.
    pub y: &'a [f64],
}

/// Draw `curves` on linear axes.
///
/// # Errors
/// No curve with points, or a drawing backend error.
pub fn line_svg(title: &str, x_desc: &str, y_desc: &str, curves: &[Curve]) -> Result<String> {
    if curves.iter().all(|c| c.x.is_empty()) {
        return Err(Error::usage("nothing to plot"));
    }
    let (xlo, xhi) = padded_range(curves.iter().flat_map(|c| c.x.iter().copied()), 0.02);
    let (ylo, yhi) = padded_range(curves.iter().flat_map(|c| c.y.iter().copied()), 0.06);
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 760, 400, title, 18)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(xlo..xhi, ylo..yhi)
            .map_err(draw_err)?;
        let ytick = tick_in((ylo, yhi));
        let xtick = tick_in((xlo, xhi));
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .house_style(&xtick, &ytick)
            .draw()
            .map_err(draw_err)?;
        let mut layer = layers.open(&mut chart, Axis::Lin(xlo, xhi), Axis::Lin(ylo, yhi))?;
        let mut entries = Vec::new();
        for (k, c) in curves.iter().enumerate() {
            let col = color(k);
            layer.line(c.x.iter().copied().zip(c.y.iter().copied()), col, 2.0, 1.0, "");
            entries.push((c.label.to_string(), Swatch::Line(col, 2.0)));
        }
        if curves.len() > 1 {
            layer.legend(&entries);
        }
        layers.close(layer);
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

/// Panels of curves against log frequency (x > 0), `cols` per row, each with a caption; the
/// legend (curve labels) is drawn in the first panel only — e.g. µ(E(ω)) per operating point
/// for each decoupling method (Figure 5.2).
///
/// # Errors
/// No curve with points, or a drawing backend error.
pub fn semilogx_panels_svg(
    title: &str,
    y_desc: &str,
    panels: &[(String, Vec<Curve>)],
    cols: usize,
) -> Result<String> {
    let xs = panels.iter().flat_map(|(_, c)| c.iter().flat_map(|c| c.x.iter().copied())).filter(|x| *x > 0.0);
    let (xlo, xhi) = xs.fold((f64::INFINITY, 0.0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if panels.is_empty() || !xlo.is_finite() {
        return Err(Error::usage("nothing to plot"));
    }
    let (xlo, xhi) = if xhi > xlo { (xlo / 1.2, xhi * 1.2) } else { (xlo / 2.0, xlo * 2.0) };
    let cols = cols.clamp(1, panels.len());
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (560u32, 320u32);
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, w * cols as u32, h * rows as u32, title, 18)?;
        let areas = root.split_evenly((rows, cols));
        for (k, (caption, curves)) in panels.iter().enumerate() {
            let values = curves.iter().flat_map(|c| c.y.iter().copied());
            let (ylo, yhi) = padded_range(values, 0.06);
            let mut chart = ChartBuilder::on(&areas[k])
                .margin(8)
                .caption(caption, ("sans-serif", 14))
                .x_label_area_size(34)
                .y_label_area_size(58)
                .build_cartesian_2d(log_axis(xlo, xhi), ylo..yhi)
                .map_err(draw_err)?;
            let ytick = tick_in((ylo, yhi));
            let xtick = tick;
            chart
                .configure_mesh()
                .x_desc("Frequency [Hz]")
                .y_desc(y_desc)
                .house_style(&xtick, &ytick)
                .draw()
                .map_err(draw_err)?;
            let mut layer = layers.open(&mut chart, Axis::Log(xlo, xhi), Axis::Lin(ylo, yhi))?;
            let mut entries = Vec::new();
            for (j, c) in curves.iter().enumerate() {
                let col = color(j);
                layer.line(c.x.iter().copied().zip(c.y.iter().copied()), col, 2.0, 1.0, "");
                entries.push((c.label.to_string(), Swatch::Line(col, 2.0)));
            }
            if k == 0 && curves.len() > 1 {
                layer.legend(&entries);
            }
            layers.close(layer);
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

/// One panel of [`panels_svg`]: caption, axis descriptions, curves drawn as lines and point
/// sets drawn as markers.
#[derive(Debug, Clone)]
pub struct XyPanel<'a> {
    /// Caption above the panel.
    pub caption: String,
    /// x-axis description.
    pub x_desc: String,
    /// y-axis description.
    pub y_desc: String,
    /// Curves (lines).
    pub lines: Vec<Curve<'a>>,
    /// Point sets (markers).
    pub points: Vec<Curve<'a>>,
}

/// Panels on linear axes side by side, `cols` per row (e.g. ln κ and ∂ln κ/∂r_s of
/// Figure 6.3, σ_CMM against r_s and F_s of Figure 6.7). Point sets and lines are coloured by their
/// order in each list, so the first point set and the first line (e.g. data and its fit) share
/// a colour.
///
/// # Errors
/// No panel, or a drawing backend error.
pub fn panels_svg(title: &str, panels: &[XyPanel], cols: usize) -> Result<String> {
    if panels.is_empty() || panels.iter().all(|p| p.lines.iter().chain(&p.points).all(|c| c.x.is_empty())) {
        return Err(Error::usage("nothing to plot"));
    }
    let cols = cols.clamp(1, panels.len());
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (560u32, 380u32);
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, w * cols as u32, h * rows as u32, title, 18)?;
        let areas = root.split_evenly((rows, cols));
        for (k, p) in panels.iter().enumerate() {
            let all = || p.lines.iter().chain(&p.points);
            let (xlo, xhi) = padded_range(all().flat_map(|c| c.x.iter().copied()), 0.04);
            let (ylo, yhi) = padded_range(all().flat_map(|c| c.y.iter().copied()), 0.08);
            let mut chart = ChartBuilder::on(&areas[k])
                .margin(10)
                .caption(&p.caption, ("sans-serif", 14))
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(xlo..xhi, ylo..yhi)
                .map_err(draw_err)?;
            let (xt, yt) = (tick_in((xlo, xhi)), tick_in((ylo, yhi)));
            chart
                .configure_mesh()
                .x_desc(p.x_desc.as_str())
                .y_desc(p.y_desc.as_str())
                .house_style(&xt, &yt)
                .draw()
                .map_err(draw_err)?;
            let mut layer = layers.open(&mut chart, Axis::Lin(xlo, xhi), Axis::Lin(ylo, yhi))?;
            let mut entries = Vec::new();
            for (j, c) in p.points.iter().enumerate() {
                let col = color(j);
                let r = if c.x.len() > 60 { 2.0 } else { 3.0 };
                layer.markers(c.x.iter().copied().zip(c.y.iter().copied()), r, col);
                entries.push((c.label.to_string(), Swatch::Marker(col)));
            }
            for (j, c) in p.lines.iter().enumerate() {
                let col = color(j);
                layer.line(c.x.iter().copied().zip(c.y.iter().copied()), col, 2.0, 1.0, "");
                entries.push((c.label.to_string(), Swatch::Line(col, 2.0)));
            }
            if entries.len() > 1 {
                layer.legend(&entries);
            }
            layers.close(layer);
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}
