//! The Bode plot of a loop gain with its margins marked, as MATLAB's `margin` draws it: the 0 dB
//! and −180° lines, at every gain crossover a vertical line and the phase-margin bar from −180° to
//! the phase, at every phase crossover the gain-margin bar from `|L|` to 0 dB, the critical
//! margins labelled.

use super::HouseStyle;
use super::layer::{Axis, Layers, Swatch, canvas};
use super::{color, draw_err, log_axis, padded_range, tick, tick_in};
use crate::C64;
use crate::error::{Error, Result};
use plotters::prelude::*;

/// Most crossings of a loop marked one by one (more: only the critical ones).
const MAX_MARKED: usize = 40;

/// One loop gain at its lines.
#[derive(Debug, Clone)]
pub struct LoopCurve<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Lines in Hz (positive, increasing).
    pub freq_hz: &'a [f64],
    /// `L` there.
    pub l: &'a [C64],
    /// Gain crossovers `(f Hz, PM°)`.
    pub gain_crossings: Vec<(f64, f64)>,
    /// Phase crossovers `(f Hz, GM dB)`.
    pub phase_crossings: Vec<(f64, f64)>,
    /// Which gain / phase crossover is the critical one (labelled).
    pub critical: (Option<usize>, Option<usize>),
}

/// Magnitude and phase of `loops` with their margins marked (module doc); labels for the first
/// loop's critical margins.
///
/// # Errors
/// No loop with positive lines, or a drawing backend error.
pub fn loop_bode_svg(title: &str, loops: &[LoopCurve]) -> Result<String> {
    let f_all = loops.iter().flat_map(|c| c.freq_hz.iter().copied()).filter(|f| *f > 0.0);
    let (fmin, fmax) = f_all.fold((f64::INFINITY, 0.0f64), |(a, b), f| (a.min(f), b.max(f)));
    if !fmin.is_finite() {
        return Err(Error::usage("a loop Bode plot needs positive frequencies"));
    }
    let (flo, fhi) = if fmax > fmin { (fmin / 1.25, fmax * 1.25) } else { (fmin / 2.0, fmin * 2.0) };
    let mags: Vec<Vec<f64>> =
        loops.iter().map(|c| c.l.iter().map(|v| 20.0 * v.norm().max(1e-300).log10()).collect()).collect();
    let phs: Vec<Vec<f64>> = loops.iter().map(|c| crate::numerics::phase::unwrapped_phase_deg(c.l)).collect();
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 820, 610, title, 18)?;
        let (top, bottom) = root.split_vertically(320);
        // magnitude
        let (ylo, yhi) = padded_range(mags.iter().flatten().copied().chain([0.0]), 0.08);
        let mut mag = ChartBuilder::on(&top)
            .margin(8)
            .x_label_area_size(22)
            .y_label_area_size(60)
            .build_cartesian_2d(log_axis(flo, fhi), ylo..yhi)
            .map_err(draw_err)?;
        let (xt, yt) = (tick, tick_in((ylo, yhi)));
        mag.configure_mesh().y_desc("|L| [dB]").house_style(&xt, &yt).draw().map_err(draw_err)?;
        let grey = RGBColor(120, 120, 120);
        let mut lm = layers.open(&mut mag, Axis::Log(flo, fhi), Axis::Lin(ylo, yhi))?;
        lm.line([(flo, 0.0), (fhi, 0.0)], grey, 1.0, 0.9, "");
        // phase
        let lines180 = |lo: f64, hi: f64| -> Vec<f64> {
            let k0 = ((lo + 180.0) / 360.0).floor() as i64;
            let k1 = ((hi + 180.0) / 360.0).ceil() as i64;
            (k0..=k1).map(|k| -180.0 + 360.0 * k as f64).filter(|v| *v >= lo && *v <= hi).collect()
        };
        let (plo, phi) = padded_range(phs.iter().flatten().copied().chain([-180.0]), 0.08);
        let mut ph = ChartBuilder::on(&bottom)
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(60)
            .build_cartesian_2d(log_axis(flo, fhi), plo..phi)
            .map_err(draw_err)?;
        let pt = tick_in((plo, phi));
        ph.configure_mesh()
            .y_desc("∠L [deg]")
            .x_desc("Frequency [Hz]")
            .house_style(&xt, &pt)
            .draw()
            .map_err(draw_err)?;
        let mut lp = layers.open(&mut ph, Axis::Log(flo, fhi), Axis::Lin(plo, phi))?;
        for v in lines180(plo, phi) {
            lp.line([(flo, v), (fhi, v)], grey, 1.0, 0.9, "");
        }
        let mut entries = Vec::new();
        for (k, c) in loops.iter().enumerate() {
            let col = color(k);
            let pts = |v: &[f64]| c.freq_hz.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>();
            lm.line(pts(&mags[k]), col, 2.0, 1.0, "");
            lp.line(pts(&phs[k]), col, 2.0, 1.0, "");
            entries.push((c.label.to_string(), Swatch::Line(col, 2.0)));
            // many crossings (noisy lines crossing 0 dB or −180° again and again: a noise band,
            // which the analysis warns of) are not marked one by one: only the critical one
            let marks = |n: usize, critical: Option<usize>, j: usize| n <= MAX_MARKED || critical == Some(j);
            let ng = c.gain_crossings.len();
            for (j, &(f, pm)) in c.gain_crossings.iter().enumerate() {
                if !marks(ng, c.critical.0, j) {
                    continue;
                }
                // the phase at the crossover on the plotted branch: the −180° line nearest to it
                // plus the margin
                let p = phase_at(c.freq_hz, &phs[k], f);
                let base = p - pm;
                lm.line([(f, ylo), (f, yhi)], col, 1.0, 0.35, "4 3");
                lp.line([(f, base), (f, p)], col, 3.0, 1.0, "");
                if k == 0 && c.critical.0 == Some(j) {
                    let label = format!("PM {pm:.1}° @ {}", hz(f));
                    lp.text((f, 0.5 * (base + p)), (6.0, 4.0), &label, 11.0, col, "start");
                }
            }
            let np = c.phase_crossings.len();
            for (j, &(f, gm)) in c.phase_crossings.iter().enumerate() {
                if !marks(np, c.critical.1, j) {
                    continue;
                }
                lp.line([(f, plo), (f, phi)], col, 1.0, 0.35, "4 3");
                lm.line([(f, -gm), (f, 0.0)], col, 3.0, 1.0, "");
                if k == 0 && c.critical.1 == Some(j) {
                    let label = format!("GM {gm:.2} dB @ {}", hz(f));
                    lm.text((f, -0.5 * gm), (6.0, 4.0), &label, 11.0, col, "start");
                }
            }
        }
        if loops.len() > 1 {
            lm.legend(&entries);
        }
        layers.close(lm);
        layers.close(lp);
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

fn hz(f: f64) -> String {
    format!("{f:.3} Hz")
}

/// The plotted (unwrapped) phase at `f`, linear in `ln f` between the lines around it.
fn phase_at(freq: &[f64], ph: &[f64], f: f64) -> f64 {
    let k = freq.partition_point(|&x| x < f).clamp(1, freq.len().max(2) - 1);
    if freq.len() < 2 {
        return ph[0];
    }
    let (a, b) = (freq[k - 1], freq[k]);
    let t = ((f / a).ln() / (b / a).ln()).clamp(0.0, 1.0);
    ph[k - 1] + t * (ph[k] - ph[k - 1])
}
