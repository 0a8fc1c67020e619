//! Unit tests of [`frfkit::io::envelope`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::envelope::*;
pub(crate) use frfkit::io::json;
pub(crate) use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, MapAccess, Visitor};
pub(crate) use serde::{Deserialize, Serialize};
pub(crate) use serde_json::Value;
pub(crate) use std::path::Path;

mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Thing {
        x: Vec<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        note: Option<String>,
    }
    impl Body for Thing {
        const SCHEMA: &'static str = "frfkit/thing@1";
    }

    #[test]
    fn bodies_round_trip_inside_the_envelope() {
        let prov =
            Provenance::new(vec!["fit".into()], vec![InputFile { file: "a".into(), sha256: "0".into() }]);
        let e = Envelope::new(Thing { x: vec![0.1, 1.0 / 3.0], note: None }, Some(prov));
        let text = e.to_json().unwrap();
        assert!(text.contains("\"schema\": \"frfkit/thing@1\""), "{text}");
        assert_eq!(Envelope::<Thing>::parse(text.as_bytes()).unwrap(), e);
        let bare = Envelope::new(Thing { x: vec![], note: Some("n".into()) }, None);
        assert_eq!(Envelope::<Thing>::parse(bare.to_json().unwrap().as_bytes()).unwrap(), bare);
        assert_eq!(schema_of(text.as_bytes()).as_deref(), Some("frfkit/thing@1"));
    }

    #[test]
    fn tags_unknown_fields_and_bad_values_are_refused_with_their_place() {
        let err = |s: &str| Envelope::<Thing>::parse(s.as_bytes()).unwrap_err().to_string();
        assert!(
            err(r#"{"schema": "frfkit/frf@1", "x": []}"#)
                .contains("expected schema frfkit/thing@1, found frfkit/frf@1")
        );
        assert!(err(r#"{"x": []}"#).contains("no \"schema\" field"));
        assert!(err(r#"{"schema": "frfkit/thing@1", "x": [], "y": 1}"#).contains("unknown field `y`"));
        let e = err("{\"schema\": \"frfkit/thing@1\",\n \"x\": [1, \"a\"]}");
        assert!(e.contains("invalid frfkit/thing@1") && e.contains("line 2"), "{e}");
        assert!(err(r#"{"schema": "frfkit/thing@1"}"#).contains("missing field `x`"));
        assert!(err(r#"{"schema": "frfkit/thing@1", "x": [], "provenance": 3}"#).contains("invalid"));
    }

    #[test]
    fn an_envelope_nests_inside_another_format() {
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Outer {
            inner: Envelope<Thing>,
        }
        let o = Outer { inner: Envelope::new(Thing { x: vec![2.0], note: None }, None) };
        let text = json::to_pretty_string(&o).unwrap();
        assert!(text.contains("\"schema\": \"frfkit/thing@1\""), "{text}");
        assert_eq!(serde_json::from_str::<Outer>(&text).unwrap(), o);
        let wrong = text.replace("thing@1", "thing@2");
        assert!(serde_json::from_str::<Outer>(&wrong).unwrap_err().to_string().contains("expected schema"));
        let none = r#"{"inner": {"x": []}}"#;
        assert!(
            serde_json::from_str::<Outer>(none).unwrap_err().to_string().contains("missing field `schema`")
        );
    }
}
