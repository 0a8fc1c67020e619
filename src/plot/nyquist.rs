//! Nyquist diagrams that never hide an encirclement.
//!
//! Every point is drawn: the radius is compressed beyond the unit circle, `z ↦ z·ρ(|z|)/|z|` with
//! `ρ(r) = r` for `r ≤ 1` and `ρ(r) = 1 + ln r` beyond (the idea of python-control's "scaled"
//! Nyquist plot, which compresses large radii instead of clipping them). The map keeps every
//! angle and the order of radii, and fixes the unit circle — so `−1` stays where it is and the
//! drawn curve winds around it (and around the origin) exactly as the locus does. Reference circles
//! at `|z| = 10, 100, …` show the compression. The positive frequencies are drawn solid with
//! arrows in the direction of increasing frequency, their mirror image (negative frequencies, the
//! conjugate) thin and light; the axes have equal scales; the critical point is marked, and the
//! caller's notes (the verdict: N, P, Z) are written on the plot.

use super::layer::{Axis, Layer, Layers, Swatch, canvas};
use super::{color, draw_err};
use crate::C64;
use crate::error::{Error, Result};
use plotters::prelude::*;

/// One locus (positive frequencies, increasing).
#[derive(Debug, Clone, Copy)]
pub struct Locus<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The values.
    pub values: &'a [C64],
}

/// Colour of the critical-point marker (a filled circle), distinct from the series colours.
pub const MARKER: RGBColor = RGBColor(200, 0, 0);

/// The compressed radius `ρ(r)` (module doc).
pub fn compress_radius(r: f64) -> f64 {
    if r <= 1.0 { r } else { 1.0 + r.ln() }
}

/// `z` with its radius compressed.
pub fn compress(z: C64) -> C64 {
    let r = z.norm();
    if r == 0.0 || !r.is_finite() { z } else { z * (compress_radius(r) / r) }
}

/// A disc in the complex plane (an uncertainty region at one line), labelled by its line.
#[derive(Debug, Clone)]
pub struct Disc {
    /// Centre.
    pub center: C64,
    /// Radius.
    pub radius: f64,
    /// Label written beside it (e.g. `0.1 Hz`).
    pub label: String,
}

/// How a complex-plane figure is drawn.
#[derive(Debug, Clone, Copy)]
struct Plane<'a> {
    /// The quantity (`L`, `det(I + L)`, `G`), in the axis descriptions.
    what: &'a str,
    /// The critical point on the real axis, marked.
    point: Option<f64>,
    /// Radius compression beyond 1 (module doc) and the mirror image (negative frequencies).
    nyquist: bool,
    /// Written in the top-left corner.
    notes: &'a [String],
    /// Discs drawn around points of the loci.
    discs: &'a [Disc],
    /// Index of the locus drawn emphasised (the nominal one), if any.
    emphasis: Option<usize>,
}

/// Colour of uncertainty discs.
pub const DISC: RGBColor = RGBColor(150, 30, 30);

/// The Nyquist diagram of `loci` with the critical point `(point, 0)` marked (`−1` for a loop
/// gain, `0` for `det(I + L)`) and `notes` written in the top-left corner.
///
/// # Errors
/// No locus with points, a non-finite value, or a drawing backend error.
pub fn nyquist_svg(title: &str, what: &str, loci: &[Locus], point: f64, notes: &[String]) -> Result<String> {
    let plane = Plane { what, point: Some(point), nyquist: true, notes, discs: &[], emphasis: None };
    plane_svg(title, loci, &plane)
}

/// The Nyquist curves of `loci` on linear, equally scaled axes (no compression: a plant, not a
/// loop gain) with `discs` drawn to scale and labelled (Figure 3.12); the locus `nominal` is
/// drawn emphasised.
///
/// # Errors
/// As [`nyquist_svg`], and a disc with a non-finite centre or radius.
pub fn disc_nyquist_svg(
    title: &str,
    what: &str,
    loci: &[Locus],
    nominal: usize,
    discs: &[Disc],
) -> Result<String> {
    if discs.iter().any(|d| !(d.center.is_finite() && d.radius.is_finite())) {
        return Err(Error::numerical("an uncertainty disc is not finite"));
    }
    let plane = Plane { what, point: None, nyquist: false, notes: &[], discs, emphasis: Some(nominal) };
    plane_svg(title, loci, &plane)
}

/// The points of the circle `|z − c| = r`, `n` segments.
fn circle_points(c: C64, r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|k| std::f64::consts::TAU * k as f64 / n as f64)
        .map(|t| (c.re + r * t.cos(), c.im + r * t.sin()))
        .collect()
}

fn plane_svg(title: &str, loci: &[Locus], plane: &Plane) -> Result<String> {
    if loci.iter().all(|l| l.values.is_empty()) {
        return Err(Error::usage("nothing to plot"));
    }
    if loci.iter().any(|l| l.values.iter().any(|v| !v.is_finite())) {
        return Err(Error::numerical("a Nyquist locus has a non-finite value"));
    }
    let map = |z: C64| if plane.nyquist { compress(z) } else { z };
    // a locus of more than MAX_LOCUS_POINTS lines (10⁵ noisy lines of a long record) is drawn
    // through every k-th of them: the file stays under a megabyte, and the cloud the noise
    // draws looks the same
    let drawn: Vec<Vec<(f64, f64)>> = loci
        .iter()
        .map(|l| {
            let step = l.values.len().div_ceil(MAX_LOCUS_POINTS).max(1);
            let mut pts: Vec<(f64, f64)> =
                l.values.iter().step_by(step).map(|&v| map(v)).map(|z| (z.re, z.im)).collect();
            if let Some(&last) = l.values.last()
                && (l.values.len() - 1) % step != 0
            {
                let z = map(last);
                pts.push((z.re, z.im));
            }
            pts
        })
        .collect();
    let point = plane.point.unwrap_or(0.0);
    // the box: centred on the origin for a Nyquist plot (the unit circle and −1 in view),
    // around the data (and discs) otherwise
    let disc_pts = plane.discs.iter().flat_map(|d| circle_points(d.center, d.radius, 8));
    let all: Vec<(f64, f64)> = drawn.iter().flatten().copied().chain(disc_pts).collect();
    let (cx, cy, half) = if plane.nyquist {
        let reach = all.iter().map(|(x, y)| x.hypot(*y)).fold(1.0f64, f64::max).max(point.abs() + 0.5);
        (0.0, 0.0, 1.08 * reach)
    } else {
        let (xl, xh) = super::padded_range(all.iter().map(|p| p.0), 0.05);
        let (yl, yh) = super::padded_range(all.iter().map(|p| p.1), 0.05);
        (0.5 * (xl + xh), 0.5 * (yl + yh), 0.5 * (xh - xl).max(yh - yl))
    };
    let mut buf = String::new();
    let mut layers = Layers::default();
    {
        let root = canvas(&mut buf, 760, 760, title, 17)?;
        // equal scales: the ranges in proportion to the plotting area's pixels
        let (margin, label_area) = (12u32, if plane.nyquist { 30u32 } else { 52u32 });
        let (w, h) = root.dim_in_pixel();
        let (pw, ph) = ((w - 2 * margin - label_area) as f64, (h - 2 * margin - label_area) as f64);
        let (xl, yl) = (half * pw / pw.min(ph), half * ph / pw.min(ph));
        let (x0, x1, y0, y1) = (cx - xl, cx + xl, cy - yl, cy + yl);
        let mut chart = ChartBuilder::on(&root)
            .margin(margin)
            .x_label_area_size(label_area)
            .y_label_area_size(label_area)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        let what = plane.what;
        let (xt, yt) = (super::tick_in((x0, x1)), super::tick_in((y0, y1)));
        let mut mesh = chart.configure_mesh();
        if plane.nyquist {
            mesh.disable_mesh()
                .x_labels(0)
                .y_labels(0)
                .x_desc(format!("Re {what}   (radius r > 1 drawn at 1 + ln r)"));
        } else {
            mesh.x_desc(format!("Re {what}"))
                .x_label_formatter(&xt)
                .y_label_formatter(&yt)
                .light_line_style(super::GRID);
        }
        mesh.y_desc(format!("Im {what}")).label_style(("sans-serif", 11)).draw().map_err(draw_err)?;
        let mut layer = layers.open(&mut chart, Axis::Lin(x0, x1), Axis::Lin(y0, y1))?;
        let axis = RGBColor(170, 170, 170);
        layer.line([(x0, 0.0), (x1, 0.0)], axis, 1.0, 0.9, "");
        layer.line([(0.0, y0), (0.0, y1)], axis, 1.0, 0.9, "");
        if plane.nyquist {
            compressed_ticks(&mut layer, half);
        }
        let mut entries = Vec::new();
        for d in plane.discs {
            let ring: Vec<(f64, f64)> = circle_points(d.center, d.radius, 96);
            let (xs, ys): (Vec<f64>, Vec<f64>) = ring.iter().copied().unzip();
            layer.polygon(&xs, &ys, DISC, 0.08);
            layer.line(ring, DISC, 1.2, 0.9, "");
            layer.markers([(d.center.re, d.center.im)], 2.0, DISC);
            layer.text(
                (d.center.re + d.radius * 0.72, d.center.im + d.radius * 0.72),
                (3.0, -3.0),
                &d.label,
                11.0,
                DISC,
                "start",
            );
        }
        if !plane.discs.is_empty() {
            entries.push((format!("uncertainty discs ({})", plane.discs.len()), Swatch::Patch(DISC, 0.3)));
        }
        for (k, (l, pts)) in loci.iter().zip(&drawn).enumerate() {
            let emph = plane.emphasis == Some(k);
            let col = if emph { RGBColor(0, 0, 0) } else { color(k) };
            let width = match plane.emphasis {
                Some(_) if emph => 2.6,
                Some(_) => 1.3,
                None => 2.0,
            };
            layer.line(pts.iter().copied(), col, width, 1.0, "");
            entries.push((l.label.to_string(), Swatch::Line(col, width)));
            if plane.nyquist {
                let mirror: Vec<(f64, f64)> = pts.iter().rev().map(|&(x, y)| (x, -y)).collect();
                layer.line(mirror, col, 1.0, 0.35, "");
            }
            if plane.emphasis.is_none() || emph {
                for (at, dir) in arrows(pts, 4) {
                    arrow(&mut layer, at, dir, half / 40.0, col);
                }
            }
        }
        if let Some(p) = plane.point {
            layer.markers([(p, 0.0)], 4.0, MARKER);
            let label =
                if p < 0.0 { format!("critical point −{}", -p) } else { format!("critical point {p}") };
            entries.push((label, Swatch::Marker(MARKER)));
        }
        let (left, top, _, _) = layer.frame().rect();
        for (i, n) in plane.notes.iter().enumerate() {
            layer.pixel_text(
                (left + 10.0, top + 20.0 + 17.0 * i as f64),
                n,
                13.0,
                RGBColor(0, 0, 0),
                "start",
            );
        }
        layer.legend(&entries);
        layers.close(layer);
        root.present().map_err(draw_err)?;
    }
    layers.splice(buf)
}

/// Axis ticks at the true values 0.5, 1, 10, 100, … where the compression puts them, and the
/// unit circle and the circles `|z| = 10, 100, …`.
fn compressed_ticks(layer: &mut Layer, lim: f64) {
    let axis = RGBColor(170, 170, 170);
    let mut ticks = vec![0.5, 1.0];
    while compress_radius(10.0 * ticks[ticks.len() - 1]) < lim {
        let next = 10.0 * ticks[ticks.len() - 1];
        ticks.push(next);
    }
    let grey = RGBColor(90, 90, 90);
    let d = lim / 80.0;
    for &t in &ticks {
        let p = compress_radius(t);
        for sign in [-1.0, 1.0] {
            let label = if sign < 0.0 { format!("−{}", super::tick(&t)) } else { super::tick(&t) };
            layer.line([(sign * p, -d), (sign * p, d)], axis, 1.0, 0.9, "");
            layer.text((sign * p, 0.0), (0.0, 16.0), &label, 10.0, grey, "middle");
            layer.line([(-d, sign * p), (d, sign * p)], axis, 1.0, 0.9, "");
            layer.text((0.0, sign * p), (6.0, 4.0), &format!("{label}j"), 10.0, grey, "start");
        }
    }
    let ring = |r: f64| circle_points(C64::new(0.0, 0.0), compress_radius(r), 240);
    layer.line(ring(1.0), RGBColor(150, 150, 150), 1.0, 0.9, "");
    let mut r = 10.0;
    while compress_radius(r) < lim {
        layer.line(ring(r), RGBColor(215, 215, 215), 1.0, 0.9, "");
        r *= 10.0;
    }
}

/// Most points of a locus drawn (more are thinned to every k-th line).
pub const MAX_LOCUS_POINTS: usize = 20_000;

/// `count` points spread by arc length along `pts` with the direction of travel there: the
/// chord over ±2 % of the length around each point, so that on a noisy locus the arrows follow
/// the curve, not the last step of noise.
#[doc(hidden)]
pub fn arrows(pts: &[(f64, f64)], count: usize) -> Vec<((f64, f64), (f64, f64))> {
    if pts.len() < 2 {
        return Vec::new();
    }
    let seg: Vec<f64> = pts.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).collect();
    let total: f64 = seg.iter().sum();
    if total == 0.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let (mut acc, mut k) = (0.0, 0);
    for i in 0..count {
        let target = total * (i as f64 + 0.5) / count as f64;
        while k + 1 < seg.len() && acc + seg[k] < target {
            acc += seg[k];
            k += 1;
        }
        if seg[k] == 0.0 {
            continue;
        }
        let t = ((target - acc) / seg[k]).clamp(0.0, 1.0);
        let (a, b) = (pts[k], pts[k + 1]);
        let at = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        let (p, q) = (
            point_at(pts, &seg, (target - 0.02 * total).max(0.0)),
            point_at(pts, &seg, (target + 0.02 * total).min(total)),
        );
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let len = dx.hypot(dy);
        let dir = if len > 0.0 { (dx / len, dy / len) } else { ((b.0 - a.0) / seg[k], (b.1 - a.1) / seg[k]) };
        out.push((at, dir));
    }
    out
}

/// The point at arc length `s` along `pts` (`seg`: the segments' lengths).
fn point_at(pts: &[(f64, f64)], seg: &[f64], s: f64) -> (f64, f64) {
    let mut acc = 0.0;
    for (k, &l) in seg.iter().enumerate() {
        if acc + l >= s && l > 0.0 {
            let t = ((s - acc) / l).clamp(0.0, 1.0);
            let (a, b) = (pts[k], pts[k + 1]);
            return (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        }
        acc += l;
    }
    pts[pts.len() - 1]
}

/// A filled arrowhead at `at` pointing along the unit vector `dir`, of length `size`.
fn arrow(layer: &mut Layer, at: (f64, f64), dir: (f64, f64), size: f64, col: RGBColor) {
    let (dx, dy) = dir;
    let tip = (at.0 + size * dx, at.1 + size * dy);
    let back = (at.0 - size * dx, at.1 - size * dy);
    let (nx, ny) = (-dy * size * 0.6, dx * size * 0.6);
    let (a, b) = ((back.0 + nx, back.1 + ny), (back.0 - nx, back.1 - ny));
    layer.polygon(&[tip.0, a.0, b.0], &[tip.1, a.1, b.1], col, 1.0);
}
