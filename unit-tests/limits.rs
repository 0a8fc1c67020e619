//! Unit tests of [`frfkit::limits`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::limits::*;

mod tests {
    use super::*;

    #[test]
    fn sizes_beyond_the_limit_are_refused_naming_what_and_the_limit() {
        assert!(check_samples("a period", MAX_SAMPLES, "period_samples").is_ok());
        let e = check_samples("a period", MAX_SAMPLES + 1, "period_samples").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a period of 134217729 samples exceeds the limit of 134217728 samples (2^27) per channel"
        );
        assert_eq!(product_samples("a record", 1 << 20, 128, "periods").unwrap(), MAX_SAMPLES);
        assert!(product_samples("a record", usize::MAX, 3, "periods").is_err());
    }

    #[test]
    fn samples_beyond_the_range_and_channels_below_it_are_named() {
        assert_eq!(sample_fault(1e60), None);
        assert_eq!(sample_fault(-1e-300), None);
        assert_eq!(sample_fault(f64::NAN).unwrap(), "NaN is not a finite number");
        let why = sample_fault(-1.5e158).unwrap();
        assert!(why.starts_with("-1.5e158 is beyond the sample range ±1e60"), "{why}");
        let mut p = Peaks::new(3);
        p.push(&[0.0, 1e-70, 1.0]);
        p.push(&[0.0, -2e-61, 1e-300]);
        assert_eq!(p.too_small(), Some((1, 2e-61)));
        p.push(&[0.0, 1e-60, 0.0]);
        assert_eq!(p.too_small(), None);
    }
}

#[test]
fn the_tests_run_strict() {
    // FRFKIT_STRICT=1 comes from .cargo/config.toml: internal inconsistencies panic in tests
    assert!(frfkit::limits::strict());
}
