//! The one error type of document loading: which document, which field, which rule.

use std::fmt;

/// An invalid or unreadable document. Displayed as `SOURCE: FIELD: MESSAGE`, e.g.
/// `ctrl.json: joints[1].position_error_supports_deg: joint 2, input q~ (x1_supports):
/// support values must be strictly increasing: 5.9 then 5.1 (sectorial condition 2)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DocError {
    /// The file name (or `<embedded ...>` / `<stdin>`) the document came from.
    pub source_name: String,
    /// Dotted path of the offending field (`plant.params.m1_kg`, `joints[0].rules`); empty
    /// when the document as a whole is at fault (unreadable, not JSON).
    pub field: String,
    /// What rule was violated, with the offending values.
    pub message: String,
}

impl DocError {
    /// Builds an error for `field` of the document `source`.
    pub fn new(source: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        DocError {
            source_name: source.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// The error builder of a section's `validate`: `e("field", message)` is the error of
/// `{section}.field` of the document `source`.
pub(crate) fn in_section<'a>(
    source: &'a str,
    section: &'a str,
) -> impl Fn(&str, String) -> DocError + 'a {
    move |field, message| DocError::new(source, format!("{section}.{field}"), message)
}

impl fmt::Display for DocError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.source_name, self.message)
        } else {
            write!(f, "{}: {}: {}", self.source_name, self.field, self.message)
        }
    }
}

impl std::error::Error for DocError {}
