//! Stacked time-series panels sharing the time axis.

use super::{color, draw_err, draw_legend, envelope, padded_range, tick, tick_in};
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
pub fn time_series_svg(title: &str, fs_hz: f64, t0: f64, panels: &[Panel]) -> Result<String> {
    if panels.is_empty() {
        return Err(Error::usage("nothing to plot"));
    }
    let n = panels.iter().flat_map(|p| p.traces.iter().map(|t| t.values.len())).max().unwrap_or(0);
    if n == 0 {
        return Err(Error::usage("nothing to plot"));
    }
    let t: Vec<f64> = (0..n).map(|i| t0 + i as f64 / fs_hz).collect();
    let (tlo, thi) = (t[0], t[n - 1].max(t[0] + 1.0 / fs_hz));
    let h = if panels.len() > 3 { 150u32 } else { 190 };
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (900, 40 + h * panels.len() as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(draw_err)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (area, p)) in areas.iter().zip(panels).enumerate() {
            let last = k + 1 == panels.len();
            let data: Vec<Vec<(f64, f64)>> = p.traces.iter().map(|tr| envelope(&t, tr.values, 900)).collect();
            let (ylo, yhi) = padded_range(data.iter().flatten().map(|q| q.1), 0.06);
            let mut chart = ChartBuilder::on(area)
                .margin(6)
                .x_label_area_size(if last { 34 } else { 18 })
                .y_label_area_size(64)
                .build_cartesian_2d(tlo..thi, ylo..yhi)
                .map_err(draw_err)?;
            let ytick = tick_in((ylo, yhi));
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(p.y_desc.as_str())
                .y_labels(5)
                .x_label_formatter(&tick)
                .y_label_formatter(&ytick)
                .label_style(("sans-serif", 12))
                .light_line_style(RGBColor(240, 240, 240));
            if last {
                mesh.x_desc("Time [s]");
            }
            mesh.draw().map_err(draw_err)?;
            for (j, (tr, pts)) in p.traces.iter().zip(data).enumerate() {
                let c = color(j);
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(1)))
                    .map_err(draw_err)?
                    .label(tr.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}
