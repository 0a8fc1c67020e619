//! SVG plots (plotters' SVG backend, which writes real `<text>` elements and needs no font
//! library). Compute is separate from drawing: callers pass data, these functions return the
//! SVG document as a string, and the CLI writes it through an `OutputSet`.
//!
//! * [`bode`] — ny × nu grids of magnitude and phase panels, log frequency, overlays + legend.
//! * [`time`] — stacked time-series panels, decimated to a min/max envelope for long records.
//! * [`spectrum`] — one period of an excitation and its amplitude spectrum in dB.
//! * [`nyquist`] — Nyquist diagrams (radius-compressed, never clipped) and uncertainty discs.
//! * [`loop_bode`] — a loop gain's Bode plot with its margins marked.
//! * [`xy`] — line and marker panels on linear or log-x axes.
//!
//! plotters draws axes, mesh and tick labels; curves, markers, bands, labels and legends go
//! through `layer`, which writes them with sub-pixel coordinates, decimated to the pixel grid
//! (bounded file size however dense the data), clipped to the plotting area, with each legend in
//! the corner of its panel that covers the fewest drawn points, and titles wrapped to the
//! canvas width.

pub mod bode;
pub(crate) mod layer;
pub mod loop_bode;
pub mod nyquist;
pub mod spectrum;
pub mod time;
pub mod xy;

use crate::error::{Error, ErrorKind};
use plotters::style::RGBColor;

/// Series colours (colour-blind friendly, Okabe & Ito 2008).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

/// Colour of series `i`.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> Error {
    Error::new(ErrorKind::Io, format!("cannot draw plot: {e}"))
}

/// Tick label without a trailing `.0` and without float noise (`0.30000000000000004` → `0.3`).
pub(crate) fn tick(v: &f64) -> String {
    let r = format!("{:.6e}", v).parse::<f64>().unwrap_or(*v);
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

/// Tick labeller for an axis spanning `(lo, hi)`: like [`tick`], and a tick within 1e-9 of
/// the span from zero (e.g. `-3.5e-18`, rounding in the tick positions) reads `0`.
pub(crate) fn tick_in((lo, hi): (f64, f64)) -> impl Fn(&f64) -> String {
    let eps = 1e-9 * (hi - lo).abs();
    move |v: &f64| if v.abs() <= eps { "0".into() } else { tick(v) }
}

/// Tick labeller for a log axis spanning `(lo, hi)`: over more than a factor 3 only the
/// mantissas 1, 2 and 5 are labelled (plotters puts a tick at every 0.1, 0.2, … 0.9, whose labels
/// run into each other near the top of each decade); the grid lines stay.
pub(crate) fn log_tick_in((lo, hi): (f64, f64)) -> impl Fn(&f64) -> String {
    let sparse = hi > 3.0 * lo;
    move |v: &f64| {
        if !sparse || *v <= 0.0 {
            return tick(v);
        }
        let m = v / 10f64.powf(v.log10().floor());
        if [1.0, 2.0, 5.0, 10.0].iter().any(|k| (m - k).abs() < 1e-6 * k) { tick(v) } else { String::new() }
    }
}

/// A padded `(lo, hi)` range covering `values` (finite ones, clamped to ±1e100 so that a
/// diverging response still gives a finite span), never empty.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()).map(|v| v.clamp(-1e100, 1e100)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-12 * lo.abs().max(1.0));
    if hi - lo < 1e-12 * lo.abs().max(1.0) {
        let c = 0.5 * (lo + hi);
        let half = (0.1 * c.abs()).max(0.5);
        return (c - half, c + half);
    }
    (lo - pad * span, hi + pad * span)
}

/// Reduce `(x, y)` to at most about `2·buckets` points by keeping each bucket's minimum and
/// maximum in their original order, so peaks survive decimation.
pub(crate) fn envelope(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * buckets {
        return x.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for b in 0..buckets {
        let (s, e) = (b * n / buckets, ((b + 1) * n / buckets).max(b * n / buckets + 1));
        let (mut imin, mut imax) = (s, s);
        for i in s..e {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b2) = if imin <= imax { (imin, imax) } else { (imax, imin) };
        out.push((x[a], y[a]));
        if b2 != a {
            out.push((x[b2], y[b2]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_extremes() {
        let x: Vec<f64> = (0..10_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; 10_000];
        y[1234] = 5.0;
        y[8000] = -3.0;
        let e = envelope(&x, &y, 100);
        assert!(e.len() <= 200);
        assert!(e.contains(&(1234.0, 5.0)) && e.contains(&(8000.0, -3.0)));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
    }
}

#[cfg(test)]
mod tick_tests {
    use super::log_tick_in;

    #[test]
    fn log_axes_label_one_two_five_per_decade() {
        let wide = log_tick_in((0.05, 30.0));
        let labelled: Vec<String> =
            [0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0, 2.0, 4.0, 5.0, 20.0].iter().map(&wide).collect();
        assert_eq!(labelled, ["0.1", "0.2", "", "0.5", "", "", "1", "2", "", "5", "20"]);
        let narrow = log_tick_in((0.4, 1.0));
        assert_eq!(narrow(&0.7), "0.7");
    }
}
