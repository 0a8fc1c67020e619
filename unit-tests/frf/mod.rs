//! Unit tests of [`frfkit::frf`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::frf::*;
pub(crate) use frfkit::lti::StateSpace;
pub(crate) use std::collections::BTreeMap;
pub(crate) mod confidence;
pub(crate) mod distortion;
pub(crate) mod estimate;
pub(crate) mod exact;
pub(crate) mod file;
pub(crate) mod lpm;
pub(crate) mod periodic;
pub(crate) mod quality;
pub(crate) mod welch;

mod grid_tests {
    use super::{Frf, log_grid};
    use crate::C64;

    #[test]
    fn select_lines_keeps_every_field_aligned() {
        let f = vec![1.0, 2.0, 3.0];
        let resp: Vec<C64> = (0..12).map(|k| C64::new(k as f64, -(k as f64))).collect();
        let mut frf = Frf::new(vec!["a".into(), "b".into()], vec!["x".into(), "y".into()], f, resp).unwrap();
        frf.std = Some((0..12).map(|k| 10.0 + k as f64).collect());
        let s = frf.select_lines(&[3.0, 1.0 + 1e-12]).unwrap();
        assert_eq!(s.freq_hz, vec![1.0, 3.0]);
        for o in 0..2 {
            for i in 0..2 {
                for (k, l) in [0usize, 2].into_iter().enumerate() {
                    assert_eq!(s.at(o, i, k), frf.at(o, i, l));
                    assert_eq!(s.element_std(o, i).unwrap()[k], frf.element_std(o, i).unwrap()[l]);
                }
            }
        }
        let err = frf.select_lines(&[2.5]).unwrap_err().to_string();
        assert!(err.contains("2.5 Hz is not one of the FRF's 3 lines"), "{err}");
    }

    #[test]
    fn log_grid_has_constant_ratio_and_exact_ends() {
        let g = log_grid(0.1, 500.0, 41).unwrap();
        assert_eq!((g[0], g[40]), (0.1, 500.0));
        let r = (5000.0f64).powf(1.0 / 40.0);
        for w in g.windows(2) {
            assert!((w[1] / w[0] - r).abs() < 1e-12 * r);
        }
        assert!(log_grid(0.0, 1.0, 10).is_err());
        assert!(log_grid(1.0, 1.0, 10).is_err());
        assert!(log_grid(1.0, 2.0, 1).is_err());
    }
}
