//! Unit tests of [`frfkit::io::json`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::json::*;
pub(crate) use serde::Serialize;
pub(crate) use serde_json::Value;

mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_and_layout_is_stable() {
        let xs = vec![0.1, 1.0 / 3.0, 1e-300, -2.5e17, 5e-324, 0.30000000000000004];
        let s =
            to_pretty_string(&serde_json::json!({"x": xs, "m": [[1.0, 2.0], [3.0, 4.0]], "e": []})).unwrap();
        let back: Value = serde_json::from_str(&s).unwrap();
        let got: Vec<f64> = back["x"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(got, xs);
        assert!(s.contains("\"m\": [\n    [1.0, 2.0],\n    [3.0, 4.0]\n  ]"), "{s}");
        assert!(to_pretty_string(&serde_json::json!({"x": f64::NAN})).is_err());
        assert!(to_pretty_string(&vec![f64::INFINITY]).is_err());
    }
}
