//! Float-precision drawing over plotters' charts.
//!
//! plotters' backend coordinates are whole pixels, so a smooth model curve on a few hundred
//! pixels shows steps, and it writes every point it is given (an LPM estimate with 8000 bins
//! becomes a 10 MB SVG). Curves, markers, bands, shading, labels and legends are therefore
//! drawn here instead: plotters draws the axes, mesh and tick labels and an invisible anchor
//! text per chart; [`Layers::splice`] replaces each anchor by that chart's [`Layer`] — SVG
//! elements with coordinates to 0.01 px, clipped to the plotting area, in drawing order.
//!
//! What is drawn is decimated to the pixel grid, never the data: a run of consecutive points
//! in one pixel column keeps its first, lowest, highest and last point (so peaks and the
//! noise band survive), which bounds a curve to about four points per pixel of width.

use super::draw_err;
use crate::error::Result;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use plotters::style::RGBColor;
use std::fmt::Write as _;

/// How one axis maps a value to the unit interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Axis {
    /// Linear over `(lo, hi)`.
    Lin(f64, f64),
    /// Logarithmic over `(lo, hi)`, both positive.
    Log(f64, f64),
}

impl Axis {
    fn unit(&self, v: f64) -> f64 {
        match *self {
            Axis::Lin(lo, hi) => (v - lo) / (hi - lo),
            Axis::Log(lo, hi) => (v / lo).ln() / (hi / lo).ln(),
        }
    }

    fn ends(&self) -> (f64, f64) {
        match *self {
            Axis::Lin(lo, hi) | Axis::Log(lo, hi) => (lo, hi),
        }
    }

    /// Whether `v` can be placed on this axis (finite; positive on a log axis).
    pub(crate) fn admits(&self, v: f64) -> bool {
        v.is_finite() && (matches!(self, Axis::Lin(..)) || v > 0.0)
    }
}

/// A chart's plotting area in pixels with the float map of its coordinates: the same affine
/// (or log-affine) map plotters uses, before plotters rounds it to whole pixels.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    x: Axis,
    y: Axis,
    /// Pixel of the x range's ends.
    px: (f64, f64),
    /// Pixel of the y range's ends (`py.0` is the bottom).
    py: (f64, f64),
}

impl Frame {
    /// The frame of `chart`, whose ranges are `x` and `y`.
    pub(crate) fn of<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
        chart: &ChartContext<'_, DB, CT>,
        x: Axis,
        y: Axis,
    ) -> Frame {
        let ((x0, x1), (y0, y1)) = (x.ends(), y.ends());
        let a = chart.plotting_area().map_coordinate(&(x0, y0));
        let b = chart.plotting_area().map_coordinate(&(x1, y1));
        Frame { x, y, px: (f64::from(a.0), f64::from(b.0)), py: (f64::from(a.1), f64::from(b.1)) }
    }

    /// Pixel position of `(x, y)`.
    pub fn map(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.px.0 + (self.px.1 - self.px.0) * self.x.unit(x),
            self.py.0 + (self.py.1 - self.py.0) * self.y.unit(y),
        )
    }

    /// Whether both coordinates can be placed.
    pub(crate) fn admits(&self, x: f64, y: f64) -> bool {
        self.x.admits(x) && self.y.admits(y)
    }

    /// The plotting area `(left, top, right, bottom)` in pixels.
    pub(crate) fn rect(&self) -> (f64, f64, f64, f64) {
        (
            self.px.0.min(self.px.1),
            self.py.0.min(self.py.1),
            self.px.0.max(self.px.1),
            self.py.0.max(self.py.1),
        )
    }
}

/// A legend swatch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A line of this colour and width.
    Line(RGBColor, f64),
    /// A filled marker.
    Marker(RGBColor),
    /// A filled rectangle (a shaded band).
    Patch(RGBColor, f64),
}

/// SVG colour `rgb(r,g,b)`.
fn rgb(c: RGBColor) -> String {
    format!("rgb({},{},{})", c.0, c.1, c.2)
}

/// `s` with the characters XML gives a meaning escaped.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The width of `text` at font size `size` px, estimated (≈ 0.56 em per character for the
/// sans-serif faces renderers use; exact metrics would need a font library).
pub fn text_width(text: &str, size: f64) -> f64 {
    0.56 * size * text.chars().count() as f64
}

/// What one chart draws in float precision (module doc).
#[derive(Debug)]
pub struct Layer {
    id: usize,
    frame: Frame,
    body: String,
    /// Drawn pixels (sampled along lines), for placing the legend where it hides nothing.
    occupied: Vec<(f64, f64)>,
}

/// Decimate pixel points to the pixel grid (module doc): consecutive points in one pixel
/// column keep their first, lowest, highest and last, in their order.
pub fn decimate(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len().min(4096));
    let mut k = 0;
    while k < pts.len() {
        let col = pts[k].0.floor();
        let mut e = k + 1;
        while e < pts.len() && pts[e].0.floor() == col {
            e += 1;
        }
        let run = &pts[k..e];
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in run.iter().enumerate() {
            if p.1 < run[lo].1 {
                lo = i;
            }
            if p.1 > run[hi].1 {
                hi = i;
            }
        }
        let mut keep = [0, lo, hi, run.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for i in keep {
            if i != last {
                out.push(run[i]);
                last = i;
            }
        }
        k = e;
    }
    out
}

impl Layer {
    /// The chart's frame.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    fn points_attr(pts: &[(f64, f64)]) -> String {
        let mut s = String::with_capacity(pts.len() * 14);
        for (i, (x, y)) in pts.iter().enumerate() {
            if i > 0 {
                s.push(' ');
            }
            let _ = write!(s, "{x:.2},{y:.2}");
        }
        s
    }

    fn occupy_path(&mut self, pts: &[(f64, f64)]) {
        for w in pts.windows(2) {
            let n = ((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) / 4.0).ceil().min(400.0) as usize;
            for k in 0..n.max(1) {
                let t = k as f64 / n.max(1) as f64;
                self.occupied.push((w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1)));
            }
        }
        if let Some(&p) = pts.last() {
            self.occupied.push(p);
        }
    }

    /// Map data points to pixels, dropping those the axes cannot place; a non-placeable point
    /// breaks the curve.
    fn runs(&self, pts: impl IntoIterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
        let mut runs = vec![Vec::new()];
        for (x, y) in pts {
            if self.frame.admits(x, y) {
                runs.last_mut().expect("one run").push(self.frame.map(x, y));
            } else if !runs.last().expect("one run").is_empty() {
                runs.push(Vec::new());
            }
        }
        runs.retain(|r| !r.is_empty());
        runs
    }

    /// A line through `pts` (data coordinates), decimated to the pixel grid; `opacity` in
    /// (0, 1], `dash` an SVG dash array or empty.
    pub fn line(
        &mut self,
        pts: impl IntoIterator<Item = (f64, f64)>,
        color: RGBColor,
        width: f64,
        opacity: f64,
        dash: &str,
    ) {
        for run in self.runs(pts) {
            let run = decimate(&run);
            let dash = if dash.is_empty() { String::new() } else { format!(" stroke-dasharray=\"{dash}\"") };
            let _ = writeln!(
                self.body,
                "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\" stroke-opacity=\"{opacity}\" \
                 stroke-linejoin=\"round\"{dash} points=\"{}\"/>",
                rgb(color),
                Self::points_attr(&run)
            );
            if opacity > 0.5 {
                self.occupy_path(&run);
            }
        }
    }

    /// Filled circles of radius `r` px at `pts`.
    pub(crate) fn markers(&mut self, pts: impl IntoIterator<Item = (f64, f64)>, r: f64, color: RGBColor) {
        let pts: Vec<(f64, f64)> = self.runs(pts).into_iter().flatten().collect();
        let _ = write!(self.body, "<g fill=\"{}\">", rgb(color));
        for &(x, y) in &pts {
            let _ = write!(self.body, "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"{r}\"/>");
        }
        self.body.push_str("</g>\n");
        self.occupied.extend(pts);
    }

    /// Vertical bars `(x, lo, hi)` (error bars), one path.
    pub(crate) fn bars(
        &mut self,
        bars: impl IntoIterator<Item = (f64, f64, f64)>,
        color: RGBColor,
        width: f64,
    ) {
        let mut d = String::new();
        for (x, lo, hi) in bars {
            if self.frame.admits(x, lo) && self.frame.admits(x, hi) {
                let (a, b) = (self.frame.map(x, lo), self.frame.map(x, hi));
                let _ = write!(d, "M{:.2},{:.2}V{:.2}", a.0, a.1, b.1);
            }
        }
        if !d.is_empty() {
            let _ = writeln!(
                self.body,
                "<path fill=\"none\" stroke=\"{}\" stroke-opacity=\"0.45\" stroke-width=\"{width}\" d=\"{d}\"/>",
                rgb(color)
            );
        }
    }

    /// A shaded band between `lo` and `hi` over `x` (e.g. confidence bounds of a dense
    /// estimate), decimated like a line.
    pub(crate) fn band(&mut self, x: &[f64], lo: &[f64], hi: &[f64], color: RGBColor, opacity: f64) {
        let upper: Vec<(f64, f64)> = self.runs(x.iter().copied().zip(hi.iter().copied())).concat();
        let lower: Vec<(f64, f64)> = self.runs(x.iter().copied().zip(lo.iter().copied())).concat();
        if upper.len() < 2 || lower.len() < 2 {
            return;
        }
        let mut ring = decimate(&upper);
        ring.extend(decimate(&lower).into_iter().rev());
        let _ = writeln!(
            self.body,
            "<polygon fill=\"{}\" fill-opacity=\"{opacity}\" stroke=\"none\" points=\"{}\"/>",
            rgb(color),
            Self::points_attr(&ring)
        );
    }

    /// A filled polygon through `(x, y)` (data coordinates).
    pub(crate) fn polygon(&mut self, x: &[f64], y: &[f64], color: RGBColor, opacity: f64) {
        let ring: Vec<(f64, f64)> = self.runs(x.iter().copied().zip(y.iter().copied())).concat();
        if ring.len() < 3 {
            return;
        }
        let _ = writeln!(
            self.body,
            "<polygon fill=\"{}\" fill-opacity=\"{opacity}\" stroke=\"none\" points=\"{}\"/>",
            rgb(color),
            Self::points_attr(&ring)
        );
    }

    /// Shade the full height of the plotting area between `x0` and `x1` (data coordinates).
    pub(crate) fn shade_x(&mut self, x0: f64, x1: f64, color: RGBColor, opacity: f64) {
        let (_, top, _, bottom) = self.frame.rect();
        let (a, b) = (self.frame.map(x0, 0.0).0, self.frame.map(x1, 0.0).0);
        if !(a.is_finite() && b.is_finite()) {
            return;
        }
        let _ = writeln!(
            self.body,
            "<rect x=\"{:.2}\" y=\"{top:.2}\" width=\"{:.2}\" height=\"{:.2}\" fill=\"{}\" fill-opacity=\"{opacity}\"/>",
            a.min(b),
            (b - a).abs(),
            bottom - top,
            rgb(color)
        );
    }

    /// Text at data position `(x, y)`, offset by `(dx, dy)` px, of size `size` px;
    /// `anchor` is `start`, `middle` or `end`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn text(
        &mut self,
        (x, y): (f64, f64),
        (dx, dy): (f64, f64),
        text: &str,
        size: f64,
        color: RGBColor,
        anchor: &str,
    ) {
        if !self.frame.admits(x, y) {
            return;
        }
        let (px, py) = self.frame.map(x, y);
        self.pixel_text((px + dx, py + dy), text, size, color, anchor);
    }

    /// Text at pixel position `(px, py)` (baseline), white halo behind it so it stays legible
    /// over lines.
    pub(crate) fn pixel_text(
        &mut self,
        (px, py): (f64, f64),
        text: &str,
        size: f64,
        color: RGBColor,
        anchor: &str,
    ) {
        // the text's box counts as drawn, densely (a grid every 2 px), so that a legend is
        // never placed over it (the Nyquist plot's verdict)
        let w = text_width(text, size);
        let x0 = match anchor {
            "middle" => px - w / 2.0,
            "end" => px - w,
            _ => px,
        };
        let (nx, ny) = ((w / 2.0).ceil() as usize, (size / 2.0).ceil() as usize);
        for i in 0..=nx {
            for j in 0..=ny {
                self.occupied.push((x0 + 2.0 * i as f64, py - size + 2.0 * j as f64));
            }
        }
        let _ = writeln!(
            self.body,
            "<text x=\"{px:.2}\" y=\"{py:.2}\" text-anchor=\"{anchor}\" font-family=\"sans-serif\" \
             font-size=\"{size}\" fill=\"{}\" stroke=\"white\" stroke-width=\"3\" stroke-opacity=\"0.8\" \
             paint-order=\"stroke\">{}</text>",
            rgb(color),
            escape(text)
        );
    }

    /// The legend box of `entries`, in the corner of the plotting area that covers the fewest
    /// drawn pixels (matplotlib's `loc="best"` idea). Nothing is drawn for no entry.
    pub fn legend(&mut self, entries: &[(String, Swatch)]) {
        if entries.is_empty() {
            return;
        }
        let size = 11.0;
        let row = 16.0;
        let w = 40.0 + entries.iter().map(|(l, _)| text_width(l, size)).fold(0.0, f64::max);
        let h = 8.0 + row * entries.len() as f64;
        let (left, top, right, bottom) = self.frame.rect();
        let pad = 6.0;
        let corners = [
            (right - pad - w, top + pad),
            (left + pad, top + pad),
            (right - pad - w, bottom - pad - h),
            (left + pad, bottom - pad - h),
        ];
        let cover = |&(x, y): &(f64, f64)| {
            self.occupied
                .iter()
                .filter(|p| p.0 >= x - 2.0 && p.0 <= x + w + 2.0 && p.1 >= y - 2.0 && p.1 <= y + h + 2.0)
                .count()
        };
        let (x, y) = corners.iter().copied().min_by_key(|c| cover(c)).expect("four corners");
        let _ = writeln!(
            self.body,
            "<rect x=\"{x:.2}\" y=\"{y:.2}\" width=\"{w:.2}\" height=\"{h:.2}\" fill=\"white\" fill-opacity=\"0.9\" \
             stroke=\"rgb(160,160,160)\"/>"
        );
        for (k, (label, swatch)) in entries.iter().enumerate() {
            let cy = y + 4.0 + row * (k as f64 + 0.5);
            let sx = x + 8.0;
            match *swatch {
                Swatch::Line(c, width) => {
                    let _ = writeln!(
                        self.body,
                        "<line x1=\"{sx:.2}\" y1=\"{cy:.2}\" x2=\"{:.2}\" y2=\"{cy:.2}\" stroke=\"{}\" stroke-width=\"{width}\"/>",
                        sx + 20.0,
                        rgb(c)
                    );
                }
                Swatch::Marker(c) => {
                    let _ = writeln!(
                        self.body,
                        "<circle cx=\"{:.2}\" cy=\"{cy:.2}\" r=\"3\" fill=\"{}\"/>",
                        sx + 10.0,
                        rgb(c)
                    );
                }
                Swatch::Patch(c, o) => {
                    let _ = writeln!(
                        self.body,
                        "<rect x=\"{sx:.2}\" y=\"{:.2}\" width=\"20\" height=\"8\" fill=\"{}\" fill-opacity=\"{o}\"/>",
                        cy - 4.0,
                        rgb(c)
                    );
                }
            }
            let _ = writeln!(
                self.body,
                "<text x=\"{:.2}\" y=\"{:.2}\" font-family=\"sans-serif\" font-size=\"{size}\" fill=\"black\">{}</text>",
                sx + 28.0,
                cy + 0.36 * size,
                escape(label)
            );
        }
    }
}

/// The layers of one SVG document (module doc).
#[derive(Debug, Default)]
pub struct Layers {
    done: Vec<(usize, String)>,
    next: usize,
}

fn anchor_text(id: usize) -> String {
    format!("frfkitlayer{id}x")
}

impl Layers {
    /// Start a layer for `chart`, whose ranges are `x` and `y`: draws the anchor where the
    /// layer will go (so plotters elements drawn later, if any, stay on top).
    ///
    /// # Errors
    /// A drawing backend error.
    pub fn open<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
        &mut self,
        chart: &mut ChartContext<'_, DB, CT>,
        x: Axis,
        y: Axis,
    ) -> Result<Layer> {
        let frame = Frame::of(chart, x, y);
        let id = self.next;
        self.next += 1;
        let at = (x.ends().0, y.ends().0);
        chart
            .draw_series(std::iter::once(Text::new(anchor_text(id), at, ("sans-serif", 1))))
            .map_err(draw_err)?;
        Ok(Layer { id, frame, body: String::new(), occupied: Vec::new() })
    }

    /// Finish `layer`.
    pub fn close(&mut self, layer: Layer) {
        let (l, t, r, b) = layer.frame.rect();
        let body = format!(
            "<clipPath id=\"frfkit-clip{id}\"><rect x=\"{l:.2}\" y=\"{t:.2}\" width=\"{:.2}\" height=\"{:.2}\"/></clipPath>\n\
             <g clip-path=\"url(#frfkit-clip{id})\">\n{}</g>\n",
            r - l + 1.0,
            b - t + 1.0,
            layer.body,
            id = layer.id
        );
        self.done.push((layer.id, body));
    }

    /// Replace every closed layer's anchor in `svg` by the layer.
    ///
    /// # Errors
    /// An anchor not found (an internal error: the layer was opened on another document).
    pub fn splice(self, mut svg: String) -> Result<String> {
        for (id, body) in self.done {
            // plotters writes `<text …>\n{content}\n</text>`
            let tag = anchor_text(id);
            let at = svg.find(&tag).ok_or_else(|| draw_err(format!("plot layer {id} has no anchor")))?;
            let start =
                svg[..at].rfind("<text").ok_or_else(|| draw_err("plot layer anchor is not a text"))?;
            let end = svg[at..].find("</text>").map(|e| at + e + "</text>".len());
            let end = end.ok_or_else(|| draw_err("plot layer anchor is not a text"))?;
            svg.replace_range(start..end, &body);
        }
        Ok(svg)
    }
}

/// The lines `title` takes at font size `size` on a canvas `width` px wide.
fn title_lines(title: &str, width: u32, size: u32) -> Vec<String> {
    wrap(title, ((f64::from(width) - 20.0) / (0.52 * f64::from(size))).max(10.0) as usize)
}

/// The height in pixels [`titled`] takes for `title` on a canvas `width` px wide.
pub(crate) fn title_height(title: &str, width: u32, size: u32) -> u32 {
    (12.0 + f64::from(size) * 1.25 * title_lines(title, width, size).len() as f64).ceil() as u32
}

/// A white SVG canvas `width` px wide writing into `buf`: `title` wrapped at the top
/// (`titled`) and `body` px below it, which is the area returned.
///
/// # Errors
/// A drawing backend error.
pub fn canvas<'a>(
    buf: &'a mut String,
    width: u32,
    body: u32,
    title: &str,
    size: u32,
) -> Result<DrawingArea<SVGBackend<'a>, plotters::coord::Shift>> {
    let root =
        SVGBackend::with_string(buf, (width, body + title_height(title, width, size))).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    titled(&root, title, size)
}

/// Draw `title` centred at the top of `area`, wrapped to its width, and return the area below.
///
/// # Errors
/// A drawing backend error.
pub(crate) fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    size: u32,
) -> Result<DrawingArea<DB, plotters::coord::Shift>> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, _) = area.dim_in_pixel();
    let lines = title_lines(title, w, size);
    let line_h = f64::from(size) * 1.25;
    let style = ("sans-serif", size).into_font().into_text_style(area).pos(Pos::new(HPos::Center, VPos::Top));
    for (k, l) in lines.iter().enumerate() {
        area.draw_text(l, &style, ((w / 2) as i32, (8.0 + line_h * k as f64) as i32)).map_err(draw_err)?;
    }
    Ok(area.split_vertically(title_height(title, w, size)).1)
}

/// `text` broken at spaces into lines of at most `width` characters (a longer word gets a line
/// of its own).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    if !cur.is_empty() || lines.is_empty() {
        lines.push(cur);
    }
    lines
}
