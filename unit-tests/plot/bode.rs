//! Unit tests of [`frfkit::plot::bode`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::plot::HouseStyle;
pub use frfkit::plot::bode::*;
pub(crate) use frfkit::plot::layer::{Axis, Layers, Swatch, canvas};
pub(crate) use frfkit::plot::{color, draw_err, log_axis, padded_range, tick, tick_in};
pub(crate) use plotters::prelude::*;

mod tests {
    use super::*;

    #[test]
    fn noisy_low_frequency_lines_do_not_put_the_model_on_another_branch() {
        // issue 36: the data's first two lines are noise whose unwrapping put the data 360°
        // below where the model starts; the median over the band keeps the model on the branch
        // of most lines
        let data_f = [1.0, 1.2, 2.0, 3.0, 5.0, 8.0];
        let data = vec![-400.0, -420.0, -60.0, -80.0, -120.0, -170.0];
        let model_f: Vec<f64> = (0..100).map(|k| 10f64.powf(k as f64 / 99.0)).collect();
        let model: Vec<f64> = model_f.iter().map(|f| -20.0 * f).collect();
        let mut ph = vec![data, model.clone()];
        align_branches(&[&data_f, &model_f], &mut ph);
        assert_eq!(ph[1], model, "the model stays where most lines are");
    }

    #[test]
    fn a_model_curve_is_drawn_on_its_datas_phase_branch() {
        // the data start at low frequency near −90°, the model curve starts where its own phase
        // wrapped into (−180°, 180°] is +90° (true −270°): shifted by −360° onto the data's branch
        let data_f = [0.1, 1.0, 10.0];
        let data = vec![-95.0, -180.0, -262.0];
        let model_f = [9.0, 20.0];
        let model = vec![98.0, 95.0];
        let mut ph = vec![data, model];
        align_branches(&[&data_f, &model_f], &mut ph);
        assert_eq!(ph[1], vec![-262.0, -265.0]);
        assert_eq!(ph[0], vec![-95.0, -180.0, -262.0]);
    }
    use crate::C64;

    #[test]
    fn unwrap_removes_jumps() {
        let v: Vec<C64> = (0..50).map(|i| C64::from_polar(1.0, -0.2 * i as f64)).collect();
        let p = crate::numerics::phase::unwrapped_phase_deg(&v);
        for (i, x) in p.iter().enumerate() {
            assert!((x - (-0.2 * i as f64).to_degrees()).abs() < 1e-9);
        }
    }

    #[test]
    fn draws_a_grid_with_labels() {
        let frf = Owned::new(
            vec!["u1".into(), "u2".into()],
            vec!["y1".into(), "y2".into()],
            vec![0.1, 1.0, 10.0],
            (0..12).map(|i| C64::new(1.0 + i as f64, -0.5)).collect(),
        )
        .unwrap();
        let svg = bode_svg(
            "test",
            &[
                Series { label: "a", data: frf.data(), style: Style::Markers },
                Series { label: "b", data: frf.data(), style: Style::Line },
            ],
        )
        .unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("from u2 to y1") && svg.contains("Phase [deg]"));
        assert!(svg.matches("<circle").count() >= 12);
    }
}

/// A response owning its arrays, for the tests.
struct Owned {
    inputs: Vec<String>,
    outputs: Vec<String>,
    freq: Vec<f64>,
    values: Vec<C64>,
    radius: Option<Vec<f64>>,
}

impl Owned {
    fn new(inputs: Vec<String>, outputs: Vec<String>, freq: Vec<f64>, values: Vec<C64>) -> Result<Owned> {
        Ok(Owned { inputs, outputs, freq, values, radius: None })
    }
    fn data(&self) -> Response<'_> {
        Response {
            inputs: &self.inputs,
            outputs: &self.outputs,
            freq_hz: &self.freq,
            values: &self.values,
            radius: self.radius.as_deref(),
            weak: None,
        }
    }
}

mod dense_tests {
    use super::*;
    use crate::C64;

    #[test]
    fn a_dense_estimate_is_drawn_as_a_bounded_line_with_a_band() {
        // 20 000 bins with confidence: no marker per bin, a line and a band, a small file
        let nf = 20_000;
        let f: Vec<f64> = (1..=nf).map(|k| k as f64 * 0.01).collect();
        let g: Vec<C64> = f
            .iter()
            .map(|&f| C64::new(1.0, 0.0) / C64::new(1.0, f) * (1.0 + 0.1 * (f * 7.0).sin()))
            .collect();
        let mut frf = Owned::new(vec!["u".into()], vec!["y".into()], f, g).unwrap();
        frf.radius = Some(vec![0.05; nf]);
        let svg =
            bode_svg("dense", &[Series { label: "h1", data: frf.data(), style: Style::Markers }]).unwrap();
        assert!(!svg.contains("<circle"), "dense data drawn as markers");
        assert!(svg.contains("<polygon") && svg.contains("<polyline"));
        assert!(svg.len() < 250_000, "{} bytes", svg.len());
    }

    #[test]
    fn long_titles_are_wrapped_not_clipped() {
        let frf = Owned::new(vec!["u".into()], vec!["y".into()], vec![1.0, 2.0], vec![C64::new(1.0, 0.0); 2])
            .unwrap();
        let title = "a very long title ".repeat(8);
        let svg = bode_svg(title.trim(), &[Series { label: "a", data: frf.data(), style: Style::Markers }])
            .unwrap();
        // every word is in the document, on three lines of at most 55 characters (≈ 580 px)
        assert_eq!(svg.matches("title").count(), 8);
        let lines: Vec<&str> = svg.split("</text>").filter(|t| t.contains("title")).collect();
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert!(lines.iter().all(|l| l.rsplit('>').next().unwrap().trim().chars().count() <= 55));
    }
}
