//! Strict JSON reading shared by every sfc-tune document loader (controller, scenario,
//! tuning, checkpoint): [`parse`] rejects duplicate keys (serde_json keeps the last one
//! silently) and locates every error by the dotted field path it sits in (`a.b[2].c`), so a
//! syntax error names a field as a validation error does.

use serde::de::{DeserializeSeed, Deserializer, Error as _, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};
use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;

/// Why a text is not an acceptable JSON document: the field path (empty for the document
/// as a whole) and the rule, with the position.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonError {
    /// Dotted path of the value at fault (`ga.population`, `runs.sfc.state.costs[3]`).
    pub field: String,
    /// What is wrong, e.g. `duplicate key "population" (each key may appear once per
    /// object) at line 3 column 17` or `not valid JSON: ...`.
    pub message: String,
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for JsonError {}

/// Parses `text` as one JSON value. Errors: invalid JSON (with the field it sits in; NaN,
/// infinities and out-of-range numbers are called non-finite numbers), or a key repeated in
/// one object (with the object's path and the key).
pub fn parse(text: &str) -> Result<Value, JsonError> {
    let dup: RefCell<Option<(String, String)>> = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let result = Strict {
        path: String::new(),
        dup: &dup,
    }
    .deserialize(&mut de)
    .and_then(|v| de.end().map(|()| v));
    match result {
        Ok(v) => Ok(v),
        Err(e) => Err(match dup.into_inner() {
            Some((field, key)) => JsonError {
                field,
                message: format!(
                    "duplicate key {key:?} (each key may appear once per object) at line {} column {}",
                    e.line(),
                    e.column()
                ),
            },
            None => syntax_error(text, &e),
        }),
    }
}

fn syntax_error(text: &str, e: &serde_json::Error) -> JsonError {
    let field = path_at(text, e.line(), e.column());
    let token = token_at(text, e.line(), e.column());
    let lower = token.to_ascii_lowercase();
    let message = if lower.contains("nan") || lower.contains("inf") {
        format!(
            "must be a finite number, got {token} (JSON has no NaN or infinity) at line {} column {}",
            e.line(),
            e.column()
        )
    } else if e.to_string().contains("number out of range") {
        format!("must be a finite number: {e}")
    } else {
        format!("not valid JSON: {e}")
    };
    JsonError { field, message }
}

/// Builds a [`Value`] like serde_json's own, refusing a key seen twice in one object and
/// recording where (in `dup`, since the error type can only carry a message).
struct Strict<'a> {
    path: String,
    dup: &'a RefCell<Option<(String, String)>>,
}

impl<'de> DeserializeSeed<'de> for Strict<'_> {
    type Value = Value;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Strict<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut v = Vec::new();
        loop {
            let item = Strict {
                path: format!("{}[{}]", self.path, v.len()),
                dup: self.dup,
            };
            match seq.next_element_seed(item)? {
                Some(x) => v.push(x),
                None => return Ok(Value::Array(v)),
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut m = Map::new();
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            let path = if self.path.is_empty() {
                key.clone()
            } else {
                format!("{}.{key}", self.path)
            };
            if !seen.insert(key.clone()) {
                *self.dup.borrow_mut() = Some((path, key));
                return Err(A::Error::custom("duplicate key"));
            }
            let value = map.next_value_seed(Strict {
                path,
                dup: self.dup,
            })?;
            m.insert(key, value);
        }
        Ok(Value::Object(m))
    }
}

/// The bare token (up to a delimiter) around a 1-based line/column position.
fn token_at(text: &str, line: usize, column: usize) -> String {
    let Some(l) = text.lines().nth(line.saturating_sub(1)) else {
        return String::new();
    };
    let chars: Vec<char> = l.chars().collect();
    let delim = |c: char| c.is_whitespace() || matches!(c, ',' | ':' | '[' | ']' | '{' | '}');
    let mut start = column.saturating_sub(1).min(chars.len());
    while start > 0 && !delim(chars[start - 1]) {
        start -= 1;
    }
    let mut end = start;
    while end < chars.len() && !delim(chars[end]) {
        end += 1;
    }
    chars[start..end].iter().collect()
}

/// The dotted JSON path (`a.b[2].c`) of the value being read at a 1-based line/column of
/// `text`: a small scanner that tracks the open objects and arrays, so syntax errors (NaN,
/// infinities, stray tokens) can still name the field they sit in.
pub fn path_at(text: &str, line: usize, column: usize) -> String {
    enum Frame {
        Object { key: Option<String> },
        Array { index: usize },
    }
    let mut stack: Vec<Frame> = Vec::new();
    let (mut ln, mut col) = (1usize, 0usize);
    let mut in_string = false;
    let mut escape = false;
    let mut current = String::new();
    let mut expecting_key = false;
    for c in text.chars() {
        if c == '\n' {
            ln += 1;
            col = 0;
        } else {
            col += 1;
        }
        if ln > line || (ln == line && col >= column) {
            break;
        }
        if in_string {
            if escape {
                escape = false;
                current.push(c);
            } else if c == '\\' {
                escape = true;
            } else if c == '"' {
                in_string = false;
                if expecting_key {
                    if let Some(Frame::Object { key }) = stack.last_mut() {
                        *key = Some(std::mem::take(&mut current));
                    }
                }
            } else {
                current.push(c);
            }
            continue;
        }
        match c {
            '"' => {
                in_string = true;
                current.clear();
            }
            '{' => {
                stack.push(Frame::Object { key: None });
                expecting_key = true;
            }
            '[' => {
                stack.push(Frame::Array { index: 0 });
                expecting_key = false;
            }
            '}' | ']' => {
                stack.pop();
                expecting_key = false;
            }
            ':' => expecting_key = false,
            ',' => match stack.last_mut() {
                Some(Frame::Array { index }) => *index += 1,
                Some(Frame::Object { .. }) => expecting_key = true,
                None => {}
            },
            _ => {}
        }
    }
    let mut path = String::new();
    for f in &stack {
        match f {
            Frame::Object { key: Some(k) } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { key: None } => {}
            Frame::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    path
}

/// Reads the document file `path` as UTF-8 text, refusing anything but a regular file
/// (after following symlinks) before opening it: a FIFO would block the reader for ever
/// (`--checkpoint fifo`), a character device (`/dev/zero`) never ends, a directory is no
/// document. The error says what the path is instead; callers put the path in front.
pub fn read_document(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::Read;
    let not_regular = |meta: &std::fs::Metadata| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "not a regular file ({}); documents are read from regular files only",
                file_kind(meta)
            ),
        )
    };
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let mut file = std::fs::File::open(path)?;
    // Swapped for something else between the two calls: refuse that too.
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let mut text = String::new();
    file.read_to_string(&mut text)?;
    Ok(text)
}

/// What kind of file `meta` describes, for messages ("a FIFO", "a directory").
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// The field a serde error names, from the path `serde_path_to_error` reports (`.` for the
/// document itself) and the error's message: a missing or unknown key of the document
/// itself is that key (`joints` for "missing field `joints`"; `""` for an empty key), so
/// every error in an object names a field; elsewhere the path as given.
pub fn serde_field(path: &str, message: &str) -> String {
    if path != "." && !path.is_empty() {
        return path.to_string();
    }
    for prefix in ["missing field `", "unknown field `", "duplicate field `"] {
        if let Some(rest) = message.strip_prefix(prefix) {
            if let Some((name, _)) = rest.split_once('`') {
                return if name.is_empty() {
                    "\"\"".to_string()
                } else {
                    name.to_string()
                };
            }
        }
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_at_names_nested_fields_and_indices() {
        let text = "{\n  \"a\": {\"b\": [1, 2, NaN]},\n  \"c\": 3\n}";
        // NaN sits on line 2; find its column.
        let col = text.lines().nth(1).unwrap().find("NaN").unwrap() + 1;
        assert_eq!(path_at(text, 2, col), "a.b[2]");
        let col_c = text.lines().nth(2).unwrap().find('3').unwrap() + 1;
        assert_eq!(path_at(text, 3, col_c), "c");
    }

    #[test]
    fn duplicate_keys_are_refused_with_their_path() {
        let e = parse("{\"ga\": {\"population\": 40, \"population\": 6}}").unwrap_err();
        assert_eq!(e.field, "ga.population");
        assert!(e.message.contains("duplicate key \"population\""), "{e}");
        let e = parse("[{\"a\": 1}, {\"b\": [{\"c\": 1, \"c\": 2}]}]").unwrap_err();
        assert_eq!(e.field, "[1].b[0].c");
        // The same key in different objects is fine, and the value is serde_json's.
        let text =
            "{\"a\": {\"k\": 1.5}, \"b\": {\"k\": [true, null, \"x\", -3, 18446744073709551615]}}";
        assert_eq!(
            parse(text).unwrap(),
            serde_json::from_str::<Value>(text).unwrap()
        );
    }

    #[test]
    fn syntax_errors_name_the_field_they_sit_in() {
        let e = parse("{\"x\": {\"y\": [0.5, NaN]}}").unwrap_err();
        assert_eq!(e.field, "x.y[1]");
        assert!(e.message.contains("finite"), "{}", e.message);
        let e = parse("{\"x\": 1e999}").unwrap_err();
        assert_eq!(e.field, "x");
        assert!(e.message.contains("finite"), "{}", e.message);
        let e = parse("{\"x\": {\"y\": tru}}").unwrap_err();
        assert_eq!(e.field, "x.y");
        assert!(e.message.starts_with("not valid JSON"), "{}", e.message);
        assert!(parse("{} x").is_err());
    }
}
