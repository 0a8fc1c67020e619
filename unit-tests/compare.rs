//! Unit tests of [`frfkit::compare`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::compare::*;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use serde_json::Value;

mod tests {
    use super::*;
    use serde_json::json;

    fn tol(rtol: f64) -> Tolerances {
        Tolerances { rtol, atol: 0.0, mag_db: None, phase_deg: None }
    }

    #[test]
    fn numbers_structure_and_provenance() {
        let a = json!({"schema": "frfkit/model@1", "x": [1.0, 2.0], "s": "a", "provenance": {"tool": "1"}});
        let same = compare(&a, &a, &tol(0.0)).unwrap();
        assert!(same.differences.is_empty() && same.compared == 2 && same.worst_ratio == 0.0);
        let b = json!({"schema": "frfkit/model@1", "x": [1.0, 2.02], "s": "a", "provenance": {"tool": "2"}});
        let r = compare(&a, &b, &tol(1e-3)).unwrap();
        assert_eq!(r.differences.len(), 1);
        assert_eq!(r.differences[0].path, "x[1]");
        // |2 − 2.02| / (1e-3 · 2.02) ≈ 9.9
        assert!((r.differences[0].excess - 0.02 / 2.02e-3).abs() < 1e-9);
        assert!(compare(&a, &b, &tol(0.011)).unwrap().differences.is_empty());
        let c = json!({"schema": "frfkit/model@1", "x": [1.0], "t": true});
        let r = compare(&a, &c, &tol(1.0)).unwrap();
        let paths: Vec<&str> = r.differences.iter().map(|d| d.path.as_str()).collect();
        assert_eq!(paths, vec!["s", "t", "x"], "{r:?}");
        let d = json!({"schema": "frfkit/frf@1"});
        assert!(compare(&a, &d, &tol(1.0)).unwrap_err().to_string().contains("different schemas"));
    }

    #[test]
    fn frf_responses_compare_as_complex_numbers() {
        let a = json!({"schema": "frfkit/frf@1", "freq_hz": [1.0, 2.0], "re": [[[1.0, 0.0]]], "im": [[[0.0, 1.0]]]});
        // 1 % in magnitude at the first line, 0.5° of phase at the second
        let g = C64::from_polar(1.0, 0.5f64.to_radians()) * C64::new(0.0, 1.0);
        let b = json!({"schema": "frfkit/frf@1", "freq_hz": [1.0, 2.0], "re": [[[1.01, g.re]]], "im": [[[0.0, g.im]]]});
        let r = compare(&a, &b, &tol(1e-3)).unwrap();
        assert_eq!(r.compared, 4); // two complex values and two frequencies
        assert_eq!(r.differences.len(), 2);
        assert_eq!(r.differences[0].path, "response[0][0][0]"); // 1 % is the larger
        let polar = Tolerances { rtol: 1e-3, atol: 0.0, mag_db: Some(0.09), phase_deg: Some(0.6) };
        assert!(compare(&a, &b, &polar).unwrap().differences.is_empty());
        let tight = Tolerances { mag_db: Some(0.08), ..polar };
        let r = compare(&a, &b, &tight).unwrap();
        assert_eq!(r.differences.len(), 1);
        assert!(r.differences[0].a.contains("dB"));
    }
}
