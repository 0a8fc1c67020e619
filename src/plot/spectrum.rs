//! An excitation at a glance (like Figures 3.7–3.8): one period in time and its amplitude
//! spectrum `20·log10(2|U(k)|/√N)` (the cosine amplitude per bin) in dB on a log frequency
//! axis. Listed lines are drawn as stems with markers; every other bin as a small grey dot,
//! so leakage or unexcited-bin power would show at once.

use super::HouseStyle;
use super::layer::{Axis, Layers, Swatch, canvas};
use super::{color, draw_err, envelope, log_axis, padded_range, tick, tick_in};
use crate::error::{Error, Result};
use crate::spectral::dft;
use plotters::prelude::*;

/// One channel's period and its listed lines.
#[derive(Debug, Clone, Copy)]
pub struct Channel<'a> {
    /// Name for the legend.
    pub label: &'a str,
    /// One period of samples.
    pub period: &'a [f64],
    /// Harmonic indices of the lines to mark.
    pub lines: &'a [usize],
}

/// Floor of the spectrum panel below its highest bin, in dB.
const FLOOR_DB: f64 = 160.0;
/// Above this many listed lines, draw markers without stems.
const MAX_STEMS: usize = 300;

/// Largest value per logarithmically spaced frequency bucket of the given bins.
fn log_buckets(bins: &[(f64, f64)], lo: f64, hi: f64, buckets: usize) -> Vec<(f64, f64)> {
    if bins.len() <= buckets {
        return bins.to_vec();
    }
    let mut best: Vec<Option<(f64, f64)>> = vec![None; buckets];
    let span = (hi / lo).ln();
    for &(f, v) in bins {
        let b = (((f / lo).ln() / span) * buckets as f64).clamp(0.0, buckets as f64 - 1.0) as usize;
        if best[b].is_none_or(|(_, w)| v > w) {
            best[b] = Some((f, v));
        }
    }
    best.into_iter().flatten().collect()
}

/// Draw the time trace and spectrum of one period of each channel.
///
/// # Errors
/// Periods of unequal length or shorter than 2, or a drawing backend error.
pub fn signal_svg(title: &str, fs_hz: f64, channels: &[Channel]) -> Result<String> {
    let n = channels.first().map_or(0, |c| c.period.len());
    if n < 2 || channels.iter().any(|c| c.period.len() != n) {
        return Err(Error::usage("signal plot needs periods of equal length ≥ 2"));
    }
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs_hz).collect();
    let res = fs_hz / n as f64;
    let root_n = (n as f64).sqrt();
    let spectra: Vec<Vec<f64>> = channels
        .iter()
        .map(|c| dft(c.period).iter().map(|v| 20.0 * (2.0 * v.norm() / root_n).log10()).collect())
        .collect();
    let top = spectra
        .iter()
        .flat_map(|s| s.iter().skip(1).copied())
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let floor = top - FLOOR_DB;
    let kmax_line = channels.iter().flat_map(|c| c.lines.iter().copied()).max().unwrap_or(n / 2);
    let kmax = (4 * kmax_line).clamp(2, n / 2);
    let (flo, fhi) = (res * 0.8, kmax as f64 * res * 1.1);
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 900, 600, title, 20)?;
        let (upper, lower) = root.split_vertically(290);
        // one period in time
        let traces: Vec<Vec<(f64, f64)>> = channels.iter().map(|c| envelope(&t, c.period, 900)).collect();
        let (ylo, yhi) = padded_range(traces.iter().flatten().map(|p| p.1), 0.06);
        let mut chart = ChartBuilder::on(&upper)
            .margin(8)
            .caption("One period", ("sans-serif", 15))
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t[n - 1], ylo..yhi)
            .map_err(draw_err)?;
        let ytick = tick_in((ylo, yhi));
        chart
            .configure_mesh()
            .x_desc("Time [s]")
            .y_desc("Amplitude")
            .y_labels(6)
            .house_style(&tick, &ytick)
            .draw()
            .map_err(draw_err)?;
        let mut layer = layers.open(&mut chart, Axis::Lin(0.0, t[n - 1]), Axis::Lin(ylo, yhi))?;
        let mut entries = Vec::new();
        for (j, (c, pts)) in channels.iter().zip(traces).enumerate() {
            let col = color(j);
            layer.line(pts, col, 1.0, 1.0, "");
            entries.push((c.label.to_string(), Swatch::Line(col, 2.0)));
        }
        if entries.len() > 1 {
            layer.legend(&entries);
        }
        layers.close(layer);
        // amplitude spectrum
        let mut chart = ChartBuilder::on(&lower)
            .margin(8)
            .caption(
                "Amplitude spectrum of one period (stems: listed lines; grey: all other bins)",
                ("sans-serif", 15),
            )
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(log_axis(flo, fhi), (floor - 5.0)..(top + 10.0))
            .map_err(draw_err)?;
        let dbtick = tick_in((floor - 5.0, top + 10.0));
        chart
            .configure_mesh()
            .x_desc("Frequency [Hz]")
            .y_desc("Amplitude [dB]")
            .y_labels(8)
            .house_style(&tick, &dbtick)
            .draw()
            .map_err(draw_err)?;
        let mut layer = layers.open(&mut chart, Axis::Log(flo, fhi), Axis::Lin(floor - 5.0, top + 10.0))?;
        for (j, (c, s)) in channels.iter().zip(&spectra).enumerate() {
            let col = color(j);
            let listed: std::collections::HashSet<usize> = c.lines.iter().copied().collect();
            let others: Vec<(f64, f64)> = (1..=kmax)
                .filter(|k| !listed.contains(k))
                .map(|k| (k as f64 * res, s[k].max(floor)))
                .collect();
            layer.markers(log_buckets(&others, flo, fhi, 800), 1.0, RGBColor(150, 150, 150));
            let pts: Vec<(f64, f64)> = c.lines.iter().map(|&k| (k as f64 * res, s[k].max(floor))).collect();
            if pts.len() <= MAX_STEMS {
                layer.bars(pts.iter().map(|&(f, v)| (f, floor - 5.0, v)), col, 1.0);
            }
            let size = if pts.len() <= MAX_STEMS { 3.0 } else { 2.0 };
            layer.markers(log_buckets(&pts, flo, fhi, 1500), size, col);
        }
        layers.close(layer);
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

/// One panel of [`distortion_svg`]: points `(Hz, cosine amplitude)` per kind of bin.
#[derive(Debug, Clone, Default)]
pub struct DistortionPanel {
    /// Caption (the channel and its verdict).
    pub caption: String,
    /// The excited lines.
    pub excited: Vec<(f64, f64)>,
    /// Odd non-excited bins.
    pub odd: Vec<(f64, f64)>,
    /// Even bins.
    pub even: Vec<(f64, f64)>,
    /// Noise level of the period mean per non-excited bin (two or more periods).
    pub noise: Vec<(f64, f64)>,
    /// Where the excited band ends (Hz): the bins beyond are shaded.
    pub band_top_hz: f64,
}

/// The nonlinear-distortion picture of an odd design (Pintelon & Schoukens 2012, Fig. 4.6
/// style): output amplitude in dB at the excited lines, the odd and the even non-excited bins,
/// and the noise level, on a log frequency axis; the region above the excited band (where the
/// harmonics land) shaded. One panel per channel, stacked.
///
/// # Errors
/// No panel with points, or a drawing backend error.
pub fn distortion_svg(title: &str, panels: &[DistortionPanel]) -> Result<String> {
    let all = || panels.iter().flat_map(|p| p.excited.iter().chain(&p.odd).chain(&p.even).chain(&p.noise));
    let fs: Vec<f64> = all().map(|p| p.0).filter(|f| *f > 0.0).collect();
    if panels.is_empty() || fs.is_empty() {
        return Err(Error::usage("nothing to plot"));
    }
    let (flo, fhi) = fs.iter().fold((f64::INFINITY, 0.0f64), |(a, b), f| (a.min(*f), b.max(*f)));
    let (flo, fhi) = (flo / 1.15, fhi * 1.15);
    let db = |a: f64| 20.0 * a.max(1e-300).log10();
    let h = 330u32;
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 900, h * panels.len() as u32, title, 18)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (area, p) in areas.iter().zip(panels) {
            let pts = || p.excited.iter().chain(&p.odd).chain(&p.even).chain(&p.noise);
            let top = pts().map(|v| db(v.1)).fold(f64::NEG_INFINITY, f64::max);
            let low = pts().map(|v| db(v.1)).filter(|v| *v > top - 200.0).fold(f64::INFINITY, f64::min);
            let (ylo, yhi) = (low.max(top - 200.0) - 5.0, top + 8.0);
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .caption(&p.caption, ("sans-serif", 14))
                .x_label_area_size(34)
                .y_label_area_size(60)
                .build_cartesian_2d(log_axis(flo, fhi), ylo..yhi)
                .map_err(draw_err)?;
            let dbtick = tick_in((ylo, yhi));
            chart
                .configure_mesh()
                .x_desc("Frequency [Hz]")
                .y_desc("Amplitude [dB]")
                .y_labels(8)
                .house_style(&tick, &dbtick)
                .draw()
                .map_err(draw_err)?;
            let mut layer = layers.open(&mut chart, Axis::Log(flo, fhi), Axis::Lin(ylo, yhi))?;
            if p.band_top_hz < fhi {
                layer.shade_x(p.band_top_hz, fhi, RGBColor(120, 120, 120), 0.08);
            }
            let clip = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
                v.iter().map(|&(f, a)| (f, db(a).max(ylo))).collect()
            };
            let grey = RGBColor(150, 150, 150);
            let red = RGBColor(214, 39, 40);
            let blue = RGBColor(31, 119, 180);
            let mut noise = clip(&p.noise);
            noise.sort_by(|a, b| a.0.total_cmp(&b.0));
            layer.line(noise, grey, 1.5, 1.0, "");
            layer.markers(clip(&p.even), 2.0, blue);
            layer.markers(clip(&p.odd), 2.5, red);
            layer.markers(clip(&p.excited), 2.5, RGBColor(0, 0, 0));
            let mut entries = vec![
                ("excited lines".to_string(), Swatch::Marker(RGBColor(0, 0, 0))),
                ("odd non-excited".to_string(), Swatch::Marker(red)),
                ("even".to_string(), Swatch::Marker(blue)),
            ];
            if !p.noise.is_empty() {
                entries.push(("noise (std of the mean)".to_string(), Swatch::Line(grey, 1.5)));
            }
            entries
                .push(("above the excited band".to_string(), Swatch::Patch(RGBColor(120, 120, 120), 0.15)));
            layer.legend(&entries);
            layers.close(layer);
        }
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}
