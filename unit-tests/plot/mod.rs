//! Unit tests of [`frfkit::plot`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, ErrorKind};
pub use frfkit::plot::*;
pub(crate) use plotters::style::RGBColor;
pub(crate) mod bode;
pub(crate) mod layer;
pub(crate) mod loop_bode;
pub(crate) mod nyquist;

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

mod tick_tests {
    use super::log_ticks;

    #[test]
    fn log_axes_get_three_or_more_labels_over_any_span() {
        assert_eq!(log_ticks(0.05, 30.0), [0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0]);
        assert_eq!(log_ticks(0.01, 1000.0), [0.01, 0.1, 1.0, 10.0, 100.0, 1000.0]);
        // under a decade (issue 36: one label or none)
        assert_eq!(log_ticks(2.0, 15.0), [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]);
        assert_eq!(log_ticks(3.0, 15.0), [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]);
        for (lo, hi) in [(5.0, 9.0), (5.2, 5.8), (0.4, 1.0), (1e-3, 1.1e-3), (47.0, 53.0), (1e5, 3e5)] {
            let t = log_ticks(lo, hi);
            assert!(t.len() >= 3 && t.len() <= 10, "({lo}, {hi}): {t:?}");
            assert!(
                t.iter().all(|v| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12)),
                "({lo}, {hi}): {t:?}"
            );
        }
    }
}
