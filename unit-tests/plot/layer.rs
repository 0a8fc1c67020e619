//! Unit tests of [`frfkit::plot::layer`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::Result;
pub(crate) use frfkit::plot::draw_err;
pub use frfkit::plot::layer::*;
pub(crate) use plotters::coord::CoordTranslate;
pub(crate) use plotters::prelude::*;
pub(crate) use plotters::style::RGBColor;
pub(crate) use std::fmt::Write as _;

mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_each_columns_extremes_in_order() {
        // 10 000 points over 100 px: at most 4 per column, the spike survives
        let pts: Vec<(f64, f64)> =
            (0..10_000).map(|i| (i as f64 / 100.0, if i == 4321 { 50.0 } else { (i % 7) as f64 })).collect();
        let d = decimate(&pts);
        assert!(d.len() <= 400, "{}", d.len());
        assert!(d.contains(&(43.21, 50.0)));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
        // a sparse curve is kept whole
        let sparse: Vec<(f64, f64)> = (0..50).map(|i| (3.0 * i as f64, i as f64)).collect();
        assert_eq!(decimate(&sparse), sparse);
    }

    #[test]
    fn titles_wrap_at_spaces() {
        assert_eq!(wrap("a bb ccc dddd", 6), ["a bb", "ccc", "dddd"]);
        assert_eq!(wrap("short", 40), ["short"]);
    }

    #[test]
    fn layers_replace_their_anchor_with_clipped_float_elements() {
        let mut buf = String::new();
        let mut layers = Layers::default();
        {
            let root = SVGBackend::with_string(&mut buf, (300, 200)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let mut chart = ChartBuilder::on(&root)
                .margin(5)
                .x_label_area_size(20)
                .y_label_area_size(20)
                .build_cartesian_2d((1.0..100.0).log_scale(), -1.0..1.0)
                .unwrap();
            chart.configure_mesh().draw().unwrap();
            let mut l = layers.open(&mut chart, Axis::Log(1.0, 100.0), Axis::Lin(-1.0, 1.0)).unwrap();
            // the float map agrees with plotters' own within its rounding
            for (x, y) in [(1.0, -1.0), (10.0, 0.3), (100.0, 1.0), (3.7, -0.55)] {
                let p = l.frame().map(x, y);
                let q = chart.plotting_area().map_coordinate(&(x, y));
                assert!(
                    (p.0 - f64::from(q.0)).abs() <= 1.0 && (p.1 - f64::from(q.1)).abs() <= 1.0,
                    "{p:?} {q:?}"
                );
            }
            l.line([(1.0, 0.0), (10.0, 0.5), (100.0, -0.5)], RGBColor(0, 0, 0), 2.0, 1.0, "");
            l.legend(&[("a & b".into(), Swatch::Line(RGBColor(0, 0, 0), 2.0))]);
            layers.close(l);
            root.present().unwrap();
        }
        let svg = layers.splice(buf).unwrap();
        assert!(!svg.contains("frfkitlayer"));
        assert!(svg.contains("clip-path=\"url(#frfkit-clip0)\"") && svg.contains("a &amp; b"));
        assert!(svg.contains("<polyline") && svg.contains('.'));
    }
}
