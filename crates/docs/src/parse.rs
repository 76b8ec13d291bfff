//! Shared JSON plumbing: read a file, parse strictly (`sfc_json`: duplicate keys refused, field
//! paths in errors), check the format tag, and the canonical digest used by provenance and
//! checkpoints.

use crate::DocError;
use serde::de::DeserializeOwned;
use sha2::{Digest, Sha256};
use std::path::Path;

/// Reads a whole document; an unreadable file is a `DocError` with an empty field.
pub(crate) fn read_file(path: &Path) -> Result<String, DocError> {
    sfc_json::read_document(path).map_err(|e| {
        DocError::new(
            &path.display().to_string(),
            "",
            format!("cannot read file: {e}"),
        )
    })
}

/// Parses `text` as JSON into a generic value, strictly ([`sfc_json::parse`]): syntax errors
/// carry line and column and name the field they sit in, and a key repeated in one object is
/// refused, naming it.
pub(crate) fn parse_value(text: &str, source: &str) -> Result<serde_json::Value, DocError> {
    sfc_json::parse(text).map_err(|e| DocError::new(source, e.field, e.message))
}

/// [`parse_value`] of a document that must be a JSON object (`what` names it in the error,
/// `"a scenario"`) declaring the format `format`.
pub(crate) fn parse_object(
    text: &str,
    source: &str,
    what: &str,
    format: &str,
) -> Result<serde_json::Value, DocError> {
    let value = parse_value(text, source)?;
    if !value.is_object() {
        return Err(DocError::new(
            source,
            "",
            format!("{what} must be a JSON object"),
        ));
    }
    check_format(&value, format, source)?;
    Ok(value)
}

/// Deserializes `text` into `T`, reporting the dotted path of the failing field.
pub(crate) fn parse_typed<T: DeserializeOwned>(text: &str, source: &str) -> Result<T, DocError> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let message = e.into_inner().to_string();
        let field = sfc_json::serde_field(&path, &message);
        DocError::new(source, field, strip_position(&message))
    })
}

/// serde_json appends " at line L column C"; keep it (it helps), but tidy the wording.
fn strip_position(msg: &str) -> String {
    msg.replace("invalid type: ", "wrong type: ")
}

/// Checks the `"format"` tag of a document against the expected `name@version`.
pub(crate) fn check_format(
    value: &serde_json::Value,
    expected: &str,
    source: &str,
) -> Result<(), DocError> {
    match value.get("format") {
        None => Err(DocError::new(
            source,
            "format",
            format!("missing; this document must declare \"format\": \"{expected}\""),
        )),
        Some(serde_json::Value::String(s)) if s == expected => Ok(()),
        Some(other) => Err(DocError::new(
            source,
            "format",
            format!("unsupported format {other}; expected \"{expected}\""),
        )),
    }
}

/// SHA-256 (hex) of the canonical form of a JSON value: keys sorted, compact, numbers in
/// shortest round-trip form. Two documents that differ only in whitespace or key order have
/// the same digest.
pub fn canonical_digest(value: &serde_json::Value) -> String {
    // serde_json's default Map is a BTreeMap, so to_string emits sorted keys.
    let text = serde_json::to_string(value).expect("a Value always serializes");
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Rejects non-finite numbers (they cannot come from JSON, but can from code).
pub(crate) fn finite(source: &str, field: &str, x: f64) -> Result<f64, DocError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(DocError::new(
            source,
            field,
            format!("must be a finite number, got {x}"),
        ))
    }
}

/// Requires `x > 0` (and finite).
pub(crate) fn positive(source: &str, field: &str, x: f64) -> Result<f64, DocError> {
    finite(source, field, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(DocError::new(
            source,
            field,
            format!("must be positive, got {x}"),
        ))
    }
}

/// Requires `x >= 0` (and finite).
pub(crate) fn non_negative(source: &str, field: &str, x: f64) -> Result<f64, DocError> {
    finite(source, field, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(DocError::new(
            source,
            field,
            format!("must not be negative, got {x}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicate_keys_are_refused_naming_the_key() {
        let e = parse_value("{\"a\": {\"k\": 1, \"k\": 2}}", "f.json").unwrap_err();
        assert_eq!(
            (e.source_name.as_str(), e.field.as_str()),
            ("f.json", "a.k")
        );
        assert!(e.message.contains("duplicate key \"k\""), "{e}");
    }

    #[test]
    fn nan_in_a_document_is_reported_with_its_field() {
        let text = "{\"x\": {\"y\": [0.5, NaN]}}";
        let e = parse_value(text, "f.json").unwrap_err();
        assert_eq!(e.field, "x.y[1]");
        assert!(e.message.contains("finite"), "{}", e.message);
        let text = "{\"x\": -Infinity}";
        let e = parse_value(text, "f.json").unwrap_err();
        assert_eq!(e.field, "x");
        let text = "{\"x\": 1e999}";
        let e = parse_value(text, "f.json").unwrap_err();
        assert_eq!(e.field, "x");
        assert!(e.message.contains("finite"), "{}", e.message);
    }

    #[test]
    fn digest_ignores_whitespace_and_key_order() {
        let a: serde_json::Value = serde_json::from_str("{\"a\": 1, \"b\": [1.5, 2]}").unwrap();
        let b: serde_json::Value = serde_json::from_str("{ \"b\": [1.5,2],\n \"a\":1 }").unwrap();
        let c: serde_json::Value = serde_json::from_str("{\"a\": 2, \"b\": [1.5, 2]}").unwrap();
        assert_eq!(canonical_digest(&a), canonical_digest(&b));
        assert_ne!(canonical_digest(&a), canonical_digest(&c));
        assert_eq!(canonical_digest(&a).len(), 64);
    }
}
