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
#[doc(hidden)]
pub mod layer;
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

/// Grid lines of every panel.
pub(crate) const GRID: RGBColor = RGBColor(240, 240, 240);

/// The one mesh style of every figure: tick labels by the given formatters in 12-px
/// sans-serif, and a light grid (axis descriptions and label counts stay the caller's).
#[doc(hidden)]
pub trait HouseStyle<'b> {
    /// Apply the style.
    fn house_style(&mut self, x: &'b dyn Fn(&f64) -> String, y: &'b dyn Fn(&f64) -> String) -> &mut Self;
}

impl<'a, 'b, X, Y, DB> HouseStyle<'b> for plotters::chart::MeshStyle<'a, 'b, X, Y, DB>
where
    X: plotters::coord::ranged1d::Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    DB: plotters::prelude::DrawingBackend,
{
    fn house_style(&mut self, x: &'b dyn Fn(&f64) -> String, y: &'b dyn Fn(&f64) -> String) -> &mut Self {
        self.x_label_formatter(x).y_label_formatter(y).label_style(("sans-serif", 12)).light_line_style(GRID)
    }
}

#[doc(hidden)]
pub fn draw_err<E: std::fmt::Display>(e: E) -> Error {
    Error::new(ErrorKind::Io, format!("cannot draw plot: {e}"))
}

/// Tick label without a trailing `.0` and without float noise (`0.30000000000000004` → `0.3`).
#[doc(hidden)]
pub fn tick(v: &f64) -> String {
    let r = format!("{:.6e}", v).parse::<f64>().unwrap_or(*v);
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

/// Tick labeller for an axis spanning `(lo, hi)`: like [`tick`], and a tick within 1e-9 of
/// the span from zero (e.g. `-3.5e-18`, rounding in the tick positions) reads `0`.
#[doc(hidden)]
pub fn tick_in((lo, hi): (f64, f64)) -> impl Fn(&f64) -> String {
    let eps = 1e-9 * (hi - lo).abs();
    move |v: &f64| if v.abs() <= eps { "0".into() } else { tick(v) }
}

/// The labelled ticks of a log axis over `(lo, hi)`: the densest of the mantissa sets
/// {1, 2, …, 9}, {1, 2, 5}, {1} per decade that puts at most 10 labels in the range; when that
/// leaves fewer than 3 (a span under about a factor 3), evenly spaced "nice" ticks (steps of
/// 1, 2 or 5 × 10ᵏ, at least 3 of them).
#[doc(hidden)]
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let within = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    for set in [&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0][..], &[1.0, 2.0, 5.0], &[1.0]] {
        let ticks: Vec<f64> = (d0..=d1)
            .flat_map(|d| set.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| within(*v))
            .collect();
        if ticks.len() <= 10 {
            if ticks.len() >= 3 {
                return ticks;
            }
            break;
        }
    }
    // evenly spaced nice ticks
    let mut step = nice_step((hi - lo) / 4.0);
    loop {
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        if last - first + 1 >= 3 || step < (hi - lo) * 1e-6 {
            return (first..=last).map(|k| k as f64 * step).filter(|v| *v > 0.0).collect();
        }
        step = nice_step(step / 2.0);
    }
}

/// The largest of 1, 2, 5 × 10ᵏ not above `x`.
fn nice_step(x: f64) -> f64 {
    let e = 10f64.powf(x.log10().floor());
    let m = x / e;
    e * if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    }
}

/// A log frequency axis over `(lo, hi)` whose labelled ticks are [`log_ticks`] and whose grid
/// also has every mantissa 1…9 of each decade (plotters' own log axis labels only its powers of
/// ten and integer mantissas: one label, or none, on a span under a decade).
#[doc(hidden)]
pub fn log_axis(
    lo: f64,
    hi: f64,
) -> plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>> {
    use plotters::prelude::{BindKeyPoints, IntoLogRange};
    let bold = log_ticks(lo, hi);
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let light: Vec<f64> = (d0..=d1)
        .flat_map(|d| (1..=9).map(move |m| m as f64 * 10f64.powi(d)))
        .filter(|v| *v >= lo && *v <= hi)
        .collect();
    (lo..hi).log_scale().with_key_points(bold).with_light_points(light)
}

/// A padded `(lo, hi)` range covering `values` (finite ones, clamped to ±1e100 so that a
/// diverging response still gives a finite span), never empty.
#[doc(hidden)]
pub fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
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
#[doc(hidden)]
pub fn envelope(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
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
