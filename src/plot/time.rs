//! Stacked time-series panels sharing the time axis.

use super::HouseStyle;
use super::layer::{Axis, Layers, Swatch, canvas};
use super::{color, draw_err, envelope, padded_range, tick, tick_in};
use crate::error::{Error, Result};
use plotters::prelude::*;

/// One signal in a panel, uniformly sampled.
#[derive(Debug, Clone, Copy)]
pub struct Trace<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Samples.
    pub values: &'a [f64],
}

/// One panel: a y-axis label and the traces drawn in it.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Y-axis description.
    pub y_desc: String,
    /// Traces.
    pub traces: Vec<Trace<'a>>,
}

/// Draw `panels` stacked vertically against time `t0 + n/fs` seconds.
///
/// # Errors
/// A drawing backend error.
pub fn time_series_svg(title: &str, fs_hz: f64, t0: f64, panels: &[Panel]) -> Result<String> {
    let t = time_axis(fs_hz, t0, panels)?;
    let h = if panels.len() > 3 { 150u32 } else { 190 };
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 900, h * panels.len() as u32, title, 20)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (area, p)) in areas.iter().zip(panels).enumerate() {
            draw_panel(&mut layers, area, p, &t, (None, k + 1 == panels.len()), 900)?;
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

/// Draw `panels` (row-major, `rows × cols`, each with a caption) in a grid against time
/// `t0 + n/fs` seconds — e.g. the step responses of a MIMO model, from input j (column) to
/// output i (row).
///
/// # Errors
/// A grid that does not match the panels, or a drawing backend error.
pub fn time_grid_svg(
    title: &str,
    fs_hz: f64,
    t0: f64,
    (rows, cols): (usize, usize),
    panels: &[(String, Panel)],
) -> Result<String> {
    if rows * cols != panels.len() {
        return Err(Error::usage("the grid does not match the number of panels"));
    }
    let only: Vec<Panel> = panels.iter().map(|(_, p)| p.clone()).collect();
    let t = time_axis(fs_hz, t0, &only)?;
    let (w, h) = (520u32, 270u32);
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, w * cols as u32, h * rows as u32, title, 20)?;
        let areas = root.split_evenly((rows, cols));
        for (area, (caption, p)) in areas.iter().zip(panels) {
            draw_panel(&mut layers, area, p, &t, (Some(caption), true), w as usize)?;
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

fn time_axis(fs_hz: f64, t0: f64, panels: &[Panel]) -> Result<Vec<f64>> {
    let n = panels.iter().flat_map(|p| p.traces.iter().map(|t| t.values.len())).max().unwrap_or(0);
    if n == 0 {
        return Err(Error::usage("nothing to plot"));
    }
    Ok((0..n).map(|i| t0 + i as f64 / fs_hz).collect())
}

fn draw_panel<DB: DrawingBackend>(
    layers: &mut Layers,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
    t: &[f64],
    (caption, time_label): (Option<&str>, bool),
    width: usize,
) -> Result<()> {
    let n = t.len();
    let (tlo, thi) = (t[0], t[n - 1].max(t[0] + if n > 1 { t[1] - t[0] } else { 1.0 }));
    let data: Vec<Vec<(f64, f64)>> = p.traces.iter().map(|tr| envelope(t, tr.values, width)).collect();
    let (ylo, yhi) = padded_range(data.iter().flatten().map(|q| q.1), 0.06);
    let mut b = ChartBuilder::on(area);
    b.margin(6).x_label_area_size(if time_label { 34 } else { 18 }).y_label_area_size(64);
    if let Some(c) = caption {
        b.caption(c, ("sans-serif", 15));
    }
    let mut chart = b.build_cartesian_2d(tlo..thi, ylo..yhi).map_err(draw_err)?;
    let ytick = tick_in((ylo, yhi));
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(p.y_desc.as_str()).y_labels(5).house_style(&tick, &ytick);
    if time_label {
        mesh.x_desc("Time [s]");
    }
    mesh.draw().map_err(draw_err)?;
    let mut layer = layers.open(&mut chart, Axis::Lin(tlo, thi), Axis::Lin(ylo, yhi))?;
    let mut entries = Vec::new();
    for (j, (tr, pts)) in p.traces.iter().zip(data).enumerate() {
        let c = color(j);
        layer.line(pts, c, 1.2, 1.0, "");
        entries.push((tr.label.to_string(), Swatch::Line(c, 2.0)));
    }
    // a captioned panel with one trace says everything in its caption
    if !(caption.is_some() && p.traces.len() == 1) {
        layer.legend(&entries);
    }
    layers.close(layer);
    Ok(())
}
