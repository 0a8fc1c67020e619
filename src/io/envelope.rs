//! The envelope of every frfkit JSON file: a `schema` tag naming the format and its version
//! (`"frfkit/frf@1"`), the body the format defines, and the `provenance` of the run that wrote
//! it. The body types live with the code that produces them (the interchange formats in
//! [`super::frf_file`], [`super::model_file`], [`super::signal_file`]; each stage's result
//! format beside its domain module); they implement [`Body`] and know nothing of the envelope.
//!
//! Files are written through [`super::json::to_pretty_string`] (keys in sorted order, floats in
//! shortest round-trip form). Reading checks the tag first, then deserializes the body straight
//! from the bytes with the tag and the provenance filtered out, so errors inside the body keep
//! their line and column and a body with `deny_unknown_fields` still refuses unknown keys.

use super::json;
use crate::error::{Error, Result};
use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// Where a file came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// `frfkit <version>`.
    pub tool: String,
    /// The command line's arguments after the program name (empty for a library call).
    pub command: Vec<String>,
    /// Input files as named on the command line, with their SHA-256.
    pub inputs: Vec<InputFile>,
}

impl Provenance {
    /// Provenance of this version of frfkit with `command` and `inputs`.
    pub fn new(command: Vec<String>, inputs: Vec<InputFile>) -> Provenance {
        Provenance { tool: format!("frfkit {}", env!("CARGO_PKG_VERSION")), command, inputs }
    }
}

/// One input file of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputFile {
    /// Path as given.
    pub file: String,
    /// Lowercase hex SHA-256 of its bytes.
    pub sha256: String,
}

/// The body of a versioned format: the fields besides `schema` and `provenance`.
pub trait Body: Serialize + DeserializeOwned {
    /// The schema tag, e.g. `"frfkit/frf@1"`.
    const SCHEMA: &'static str;
}

/// A body with its schema tag and provenance: one file.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope<T> {
    /// The format's content.
    pub body: T,
    /// Where it came from (absent in hand-made files).
    pub provenance: Option<Provenance>,
}

impl<T: Body> Envelope<T> {
    /// `body` with `provenance`.
    pub fn new(body: T, provenance: Option<Provenance>) -> Self {
        Envelope { body, provenance }
    }

    /// The file's text (ends with a newline).
    ///
    /// # Errors
    /// A numerical error for a non-finite number (JSON has none).
    pub fn to_json(&self) -> Result<String> {
        json::to_pretty_string(self)
    }

    /// Parse a file's bytes: the tag must be [`Body::SCHEMA`].
    ///
    /// # Errors
    /// Invalid JSON, another or no schema tag, or a body that does not match the format.
    pub fn parse(bytes: &[u8]) -> Result<Self> {
        check_schema(bytes, T::SCHEMA)?;
        serde_json::from_slice(bytes).map_err(|e| Error::data(format!("invalid {}: {e}", T::SCHEMA)))
    }

    /// Read and parse a file (`-`: standard input); errors name the file.
    ///
    /// # Errors
    /// As [`Envelope::parse`], and when the file cannot be read.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = super::read_bytes(path)?;
        Self::parse(&bytes).map_err(|e| e.context(path.display()))
    }
}

impl<T: Body> Serialize for Envelope<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        let mut v = serde_json::to_value(&self.body).map_err(S::Error::custom)?;
        let Value::Object(map) = &mut v else {
            return Err(S::Error::custom(format!("the body of {} is not an object", T::SCHEMA)));
        };
        map.insert("schema".into(), Value::String(T::SCHEMA.into()));
        if let Some(p) = &self.provenance {
            map.insert("provenance".into(), serde_json::to_value(p).map_err(S::Error::custom)?);
        }
        v.serialize(s)
    }
}

impl<'de, T: Body> Deserialize<'de> for Envelope<T> {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_map(EnvelopeVisitor::<T>::default())
    }
}

/// The schema tag of a JSON document, if it has one (to tell formats apart before reading).
pub fn schema_of(bytes: &[u8]) -> Option<String> {
    #[derive(Deserialize)]
    struct Tag {
        schema: Option<String>,
    }
    serde_json::from_slice::<Tag>(bytes).ok().and_then(|t| t.schema)
}

/// Check that `bytes` is a JSON object whose `schema` is `schema`.
fn check_schema(bytes: &[u8], schema: &str) -> Result<()> {
    let value: Value =
        serde_json::from_slice(bytes).map_err(|e| Error::data(format!("invalid JSON: {e}")))?;
    match value.get("schema").and_then(Value::as_str) {
        Some(s) if s == schema => Ok(()),
        Some(s) => Err(Error::data(format!("expected schema {schema}, found {s}"))),
        None => Err(Error::data(format!("not a {schema} file: no \"schema\" field"))),
    }
}

/// Visits the file's object: checks `schema`, takes `provenance` out and hands every other key
/// to the body's own deserializer through [`Filtered`].
struct EnvelopeVisitor<T>(std::marker::PhantomData<T>);

impl<T> Default for EnvelopeVisitor<T> {
    fn default() -> Self {
        EnvelopeVisitor(std::marker::PhantomData)
    }
}

impl<'de, T: Body> Visitor<'de> for EnvelopeVisitor<T> {
    type Value = Envelope<T>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a {} object", T::SCHEMA)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<Self::Value, A::Error> {
        let mut filtered = Filtered { inner: map, schema: T::SCHEMA, seen: false, provenance: None };
        let body = T::deserialize(de::value::MapAccessDeserializer::new(&mut filtered))?;
        // the body's visitor may stop before the end (an error ends the parse anyway)
        while (&mut filtered).next_key::<de::IgnoredAny>()?.is_some() {
            (&mut filtered).next_value::<de::IgnoredAny>()?;
        }
        if !filtered.seen {
            return Err(de::Error::missing_field("schema"));
        }
        Ok(Envelope { body, provenance: filtered.provenance })
    }
}

/// A map access that checks and skips `schema` and keeps `provenance`.
struct Filtered<A> {
    inner: A,
    schema: &'static str,
    seen: bool,
    provenance: Option<Provenance>,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for &mut Filtered<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> std::result::Result<Option<K::Value>, A::Error> {
        loop {
            let Some(key) = self.inner.next_key::<String>()? else { return Ok(None) };
            match key.as_str() {
                "schema" => {
                    let tag: String = self.inner.next_value()?;
                    if tag != self.schema {
                        return Err(de::Error::custom(format!(
                            "expected schema {}, found {tag}",
                            self.schema
                        )));
                    }
                    self.seen = true;
                }
                "provenance" => self.provenance = self.inner.next_value()?,
                _ => return seed.deserialize(key.into_deserializer()).map(Some),
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> std::result::Result<V::Value, A::Error> {
        self.inner.next_value_seed(seed)
    }
}
