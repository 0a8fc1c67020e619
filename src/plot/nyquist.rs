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

use super::{color, draw_err, draw_legend};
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

/// The Nyquist diagram of `loci` with the critical point `(point, 0)` marked (`−1` for a loop
/// gain, `0` for `det(I + L)`) and `notes` written in the top-left corner.
///
/// # Errors
/// No locus with points, a non-finite value, or a drawing backend error.
pub fn nyquist_svg(title: &str, what: &str, loci: &[Locus], point: f64, notes: &[String]) -> Result<String> {
    if loci.iter().all(|l| l.values.is_empty()) {
        return Err(Error::usage("nothing to plot"));
    }
    if loci.iter().any(|l| l.values.iter().any(|v| !v.is_finite())) {
        return Err(Error::numerical("a Nyquist locus has a non-finite value"));
    }
    let drawn: Vec<Vec<(f64, f64)>> =
        loci.iter().map(|l| l.values.iter().map(|&v| compress(v)).map(|z| (z.re, z.im)).collect()).collect();
    let reach =
        drawn.iter().flatten().map(|(x, y)| x.hypot(*y)).fold(1.0f64, f64::max).max(point.abs() + 0.5);
    let lim = 1.08 * reach;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (720, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root.titled(title, ("sans-serif", 17)).map_err(draw_err)?;
        // equal scales: the ranges in proportion to the plotting area's pixels
        let (margin, label_area) = (12u32, 30u32);
        let (w, h) = root.dim_in_pixel();
        let (pw, ph) = ((w - 2 * margin - label_area) as f64, (h - 2 * margin - label_area) as f64);
        let (xl, yl) = (lim * pw / pw.min(ph), lim * ph / pw.min(ph));
        let mut chart = ChartBuilder::on(&root)
            .margin(margin)
            .x_label_area_size(label_area)
            .y_label_area_size(label_area)
            .build_cartesian_2d(-xl..xl, -yl..yl)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_desc(format!("Re {what}   (radius r > 1 drawn at 1 + ln r)"))
            .y_desc(format!("Im {what}"))
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(draw_err)?;
        // axes through the origin, ticks at true values 0.5, 1, 10, 100, … placed where the
        // compression puts them
        let axis = RGBColor(170, 170, 170);
        chart
            .draw_series(LineSeries::new(vec![(-xl, 0.0), (xl, 0.0)], axis.stroke_width(1)))
            .map_err(draw_err)?;
        chart
            .draw_series(LineSeries::new(vec![(0.0, -yl), (0.0, yl)], axis.stroke_width(1)))
            .map_err(draw_err)?;
        let mut ticks = vec![0.5, 1.0];
        while compress_radius(10.0 * ticks[ticks.len() - 1]) < lim {
            let next = 10.0 * ticks[ticks.len() - 1];
            ticks.push(next);
        }
        let font = ("sans-serif", 10).into_font().color(&RGBColor(90, 90, 90));
        for &t in &ticks {
            let p = compress_radius(t);
            for sign in [-1.0, 1.0] {
                let label = if sign < 0.0 { format!("−{}", super::tick(&t)) } else { super::tick(&t) };
                let d = lim / 80.0;
                chart
                    .draw_series(LineSeries::new(vec![(sign * p, -d), (sign * p, d)], axis.stroke_width(1)))
                    .map_err(draw_err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        (sign * p, -2.5 * d),
                        font.clone(),
                    )))
                    .map_err(draw_err)?;
                chart
                    .draw_series(LineSeries::new(vec![(-d, sign * p), (d, sign * p)], axis.stroke_width(1)))
                    .map_err(draw_err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{label}j"),
                        (1.5 * d, sign * p),
                        font.clone(),
                    )))
                    .map_err(draw_err)?;
            }
        }
        let circle = |r: f64| -> Vec<(f64, f64)> {
            let rho = compress_radius(r);
            (0..=240)
                .map(|k| std::f64::consts::TAU * k as f64 / 240.0)
                .map(|t| (rho * t.cos(), rho * t.sin()))
                .collect()
        };
        let grey = RGBColor(150, 150, 150);
        chart.draw_series(LineSeries::new(circle(1.0), grey.stroke_width(1))).map_err(draw_err)?;
        let mut r = 10.0;
        while compress_radius(r) < lim {
            chart
                .draw_series(LineSeries::new(circle(r), RGBColor(215, 215, 215).stroke_width(1)))
                .map_err(draw_err)?;
            r *= 10.0;
        }
        for (k, (l, pts)) in loci.iter().zip(&drawn).enumerate() {
            let col = color(k);
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2)))
                .map_err(draw_err)?
                .label(l.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
            let mirror: Vec<(f64, f64)> = pts.iter().rev().map(|&(x, y)| (x, -y)).collect();
            chart.draw_series(LineSeries::new(mirror, col.mix(0.35).stroke_width(1))).map_err(draw_err)?;
            for (at, dir) in arrows(pts, 4) {
                chart.draw_series(std::iter::once(arrow(at, dir, lim / 40.0, col))).map_err(draw_err)?;
            }
        }
        chart
            .draw_series(std::iter::once(Circle::new((point, 0.0), 4, MARKER.filled())))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                if point < 0.0 { format!("−{}", -point) } else { format!("{point}") },
                (point + lim / 60.0, -lim / 25.0),
                ("sans-serif", 12).into_font().color(&MARKER),
            )))
            .map_err(draw_err)?;
        for (i, n) in notes.iter().enumerate() {
            chart
                .draw_series(std::iter::once(Text::new(
                    n.clone(),
                    (-xl * 0.97, yl * (0.95 - 0.05 * i as f64)),
                    ("sans-serif", 13).into_font(),
                )))
                .map_err(draw_err)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

/// `count` points spread by arc length along `pts` with the direction of travel there.
fn arrows(pts: &[(f64, f64)], count: usize) -> Vec<((f64, f64), (f64, f64))> {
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
        out.push((at, ((b.0 - a.0) / seg[k], (b.1 - a.1) / seg[k])));
    }
    out
}

/// A filled arrowhead at `at` pointing along the unit vector `dir`, of length `size`.
fn arrow(at: (f64, f64), dir: (f64, f64), size: f64, col: RGBColor) -> Polygon<(f64, f64)> {
    let (dx, dy) = dir;
    let tip = (at.0 + size * dx, at.1 + size * dy);
    let back = (at.0 - size * dx, at.1 - size * dy);
    let (nx, ny) = (-dy * size * 0.6, dx * size * 0.6);
    Polygon::new(vec![tip, (back.0 + nx, back.1 + ny), (back.0 - nx, back.1 - ny)], col.filled())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The `points="…"` of every `<polyline>` with stroke `hex`, in document order, in pixels.
    fn polylines(svg: &str, hex: &str) -> Vec<Vec<(f64, f64)>> {
        svg.split("<polyline")
            .skip(1)
            .filter(|p| p.split('>').next().unwrap_or("").contains(&format!("stroke=\"{hex}\"")))
            .map(|p| {
                let pts = p.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
                pts.split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect()
    }

    /// Winding number of the closed polygon `pts` around `c` (anticlockwise positive in the
    /// coordinates given).
    fn winding(pts: &[(f64, f64)], c: (f64, f64)) -> f64 {
        let mut total = 0.0;
        for k in 0..pts.len() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            let (ax, ay, bx, by) = (a.0 - c.0, a.1 - c.1, b.0 - c.0, b.1 - c.1);
            total += (ax * by - ay * bx).atan2(ax * bx + ay * by);
        }
        total / TAU
    }

    #[test]
    fn compression_keeps_angles_order_and_the_unit_circle() {
        let z = C64::from_polar(100.0, 2.0);
        let c = compress(z);
        assert!((c.arg() - 2.0).abs() < 1e-12 && (c.norm() - (1.0 + 100f64.ln())).abs() < 1e-12);
        assert_eq!(compress(C64::new(-1.0, 0.0)), C64::new(-1.0, 0.0));
        assert_eq!(compress(C64::new(0.3, 0.4)), C64::new(0.3, 0.4));
        assert!(compress_radius(9.0) < compress_radius(11.0));
    }

    #[test]
    fn a_locus_out_to_100_is_drawn_encircling_minus_one_as_the_verdict_says() {
        // L = 100/(s + 1)³: |L(0)| = 100, phase −180° at ω = √3 where |L| = 12.5: the closed
        // contour encircles −1 twice clockwise (N = −2, Z = 2); a ±5 clip would hide both
        let f: Vec<f64> = (0..2000).map(|i| 10f64.powf(-3.0 + 5.0 * i as f64 / 1999.0)).collect();
        let l: Vec<C64> = f.iter().map(|&f| 100.0 / (C64::new(1.0, TAU * f)).powi(3)).collect();
        let verdict = crate::loopshape::mimo::generalized_nyquist(
            &f,
            &l.iter().map(|v| 1.0 + v).collect::<Vec<_>>(),
            0,
            0,
        )
        .unwrap();
        assert_eq!(verdict.encirclements, -2);
        let notes = vec![format!("N = {}", verdict.encirclements)];
        let svg = nyquist_svg("test", "L", &[Locus { label: "L", values: &l }], -1.0, &notes).unwrap();
        let hex = format!("#{:02X}{:02X}{:02X}", color(0).0, color(0).1, color(0).2);
        // the locus and its mirror (the legend's sample line has two points)
        let lines: Vec<_> = polylines(&svg, &hex).into_iter().filter(|l| l.len() > 2).collect();
        assert_eq!(lines.len(), 2, "the locus and its mirror");
        assert_eq!(lines[0].len(), 2000, "every point is drawn");
        // the critical point's marker
        let marker = svg
            .split("<circle")
            .nth(1)
            .map(|c| {
                let num = |k: &str| -> f64 {
                    c.split(&format!("{k}=\"")).nth(1).unwrap().split('"').next().unwrap().parse().unwrap()
                };
                (num("cx"), num("cy"))
            })
            .unwrap();
        let closed: Vec<(f64, f64)> = lines[0].iter().chain(&lines[1]).copied().collect();
        // SVG's y axis points down: an anticlockwise turn in the plane is clockwise in pixels
        let n = -winding(&closed, marker);
        assert!(
            (n - verdict.encirclements as f64).abs() < 0.05,
            "drawn N = {n}, verdict {}",
            verdict.encirclements
        );
        assert!(svg.contains("N = -2"));
    }
}
