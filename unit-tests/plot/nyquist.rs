//! Unit tests of [`frfkit::plot::nyquist`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::plot::layer::{Axis, Layer, Layers, Swatch, canvas};
pub use frfkit::plot::nyquist::*;
pub(crate) use frfkit::plot::{color, draw_err};
pub(crate) use plotters::prelude::*;

mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The `points="…"` of every `<polyline>` with stroke `rgb`, in document order, in pixels.
    fn polylines(svg: &str, rgb: &str) -> Vec<Vec<(f64, f64)>> {
        svg.split("<polyline")
            .skip(1)
            .filter(|p| p.split('>').next().unwrap_or("").contains(&format!("stroke=\"{rgb}\"")))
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
        let verdict = crate::control::nyquist::generalized_nyquist(
            &f,
            &l.iter().map(|v| 1.0 + v).collect::<Vec<_>>(),
            0,
            0,
        )
        .unwrap();
        assert_eq!(verdict.encirclements, -2);
        let notes = vec![format!("N = {}", verdict.encirclements)];
        let svg = nyquist_svg("test", "L", &[Locus { label: "L", values: &l }], -1.0, &notes).unwrap();
        let rgb = format!("rgb({},{},{})", color(0).0, color(0).1, color(0).2);
        let lines = polylines(&svg, &rgb);
        assert_eq!(lines.len(), 2, "the locus and its mirror");
        // every point is drawn (decimated to the pixel grid only)
        assert!(lines[0].len() > 300, "{} points drawn", lines[0].len());
        // the critical point's marker
        let red = format!("<g fill=\"rgb({},{},{})\">", MARKER.0, MARKER.1, MARKER.2);
        let marker = svg
            .split(&red)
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

    #[test]
    fn the_legend_never_covers_the_verdict() {
        // issue 36: the legend took the top-left corner, where the verdict is written; a small
        // locus leaves every corner empty but for the verdict's
        let f: Vec<f64> = (0..400).map(|i| 10f64.powf(-2.0 + 3.0 * i as f64 / 399.0)).collect();
        let l: Vec<C64> = f.iter().map(|&f| 0.5 / C64::new(1.0, TAU * f)).collect();
        let notes =
            vec!["generalised Nyquist: N = 0, P = 0, Z = 0: stable".to_string(), "second line".to_string()];
        let svg = nyquist_svg("test", "L", &[Locus { label: "a loop", values: &l }], -1.0, &notes).unwrap();
        let attr = |tag: &str, k: &str| -> f64 {
            tag.split(&format!(" {k}=\"")).nth(1).unwrap().split('"').next().unwrap().parse().unwrap()
        };
        let rect = svg
            .split("<rect")
            .find(|r| r.contains("fill=\"white\" fill-opacity=\"0.9\""))
            .expect("legend box");
        let (x, y, w, h) = (attr(rect, "x"), attr(rect, "y"), attr(rect, "width"), attr(rect, "height"));
        for n in &notes {
            let at = svg.find(&format!(">{n}</text>")).unwrap();
            let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
            let (tx, ty) = (attr(tag, "x"), attr(tag, "y"));
            let tw = crate::plot::layer::text_width(n, 13.0);
            let overlaps = tx < x + w && tx + tw > x && ty - 13.0 < y + h && ty > y;
            assert!(!overlaps, "legend ({x}, {y}, {w}, {h}) covers '{n}' at ({tx}, {ty})");
        }
    }

    #[test]
    fn a_dense_noisy_locus_stays_under_a_megabyte_and_its_arrows_follow_the_curve() {
        // issue 36: 10⁵ noisy lines gave a 1.24 MB SVG whose arrows followed the noise (half
        // pointed backwards)
        let n = 100_000;
        let mut rng = crate::rng::SeededRng::new(4, crate::rng::Stream::Study(39));
        let l: Vec<C64> = (0..n)
            .map(|k| {
                let th = -std::f64::consts::PI * k as f64 / n as f64;
                C64::from_polar(0.8, th) + C64::new(rng.normal(), rng.normal()) * 0.02
            })
            .collect();
        let svg = nyquist_svg("dense", "L", &[Locus { label: "L", values: &l }], -1.0, &[]).unwrap();
        assert!(svg.len() < 1_000_000, "{} bytes", svg.len());
        // the arrows: along the clockwise half circle, each within 30° of the true tangent
        let pts: Vec<(f64, f64)> = l.iter().map(|z| (z.re, z.im)).collect();
        for (at, dir) in arrows(&pts, 4) {
            let th = at.1.atan2(at.0);
            let tangent = (th.sin(), -th.cos());
            let cos = dir.0 * tangent.0 + dir.1 * tangent.1;
            assert!(cos > 30f64.to_radians().cos(), "arrow at {at:?} points {dir:?}");
        }
    }
}
