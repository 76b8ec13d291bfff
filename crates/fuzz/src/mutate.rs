//! Structural mutations of JSON documents: deleted, duplicated and unknown keys, wrong types,
//! non-finite and extreme numbers, wrong array lengths, deep nesting, long strings, swapped
//! `kind` tags, splices from other documents, truncation and byte noise. Deterministic: the
//! same generator state gives the same mutated text.

use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Map, Value};

/// Number literals written verbatim into documents: the extremes of f64, u64 and i64, just
/// beyond them, negative zero, subnormals, overflowing and huge integers.
pub const EXTREME_NUMBERS: &[&str] = &[
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e309",
    "-1e400",
    "-0",
    "-0.0",
    "0",
    "1",
    "-1",
    "2",
    "3",
    "0.5",
    "5e-324",
    "1e-300",
    "1e-12",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775808",
    "-9223372036854775809",
    "18446744073709551615",
    "18446744073709551616",
    "4294967296",
    "2305843009213693952",
    "1000000000000",
    "123456789012345678901234567890123456789",
    "1e20",
    "100000",
    "1000000",
];

/// A text-level edit applied while writing the document out.
#[derive(Clone, Debug)]
enum Raw {
    /// Write this text instead of the value at the pointer.
    Replace(String, String),
    /// Write key number `k` of the object at the pointer twice (a duplicate key).
    Duplicate(String, usize),
}

/// Mutates documents with a seeded generator.
pub struct Mutator<'a> {
    rng: &'a mut ChaCha8Rng,
    /// `kind` tags seen in the corpus, to swap in.
    kinds: &'a [String],
    /// Values from other documents of the corpus, to splice in.
    donors: &'a [Value],
}

/// The JSON pointer of every node of `v`, in document order (the root is "").
pub fn pointers(v: &Value) -> Vec<String> {
    fn walk(v: &Value, at: &str, out: &mut Vec<String>) {
        out.push(at.to_string());
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    walk(x, &format!("{at}/{}", escape(k)), out);
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{at}/{i}"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}

fn escape(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

impl<'a> Mutator<'a> {
    /// A mutator drawing from `rng`, swapping in tags of `kinds` and splicing `donors`.
    pub fn new(rng: &'a mut ChaCha8Rng, kinds: &'a [String], donors: &'a [Value]) -> Self {
        Mutator { rng, kinds, donors }
    }

    /// One mutated text of `doc`: one to three structural mutations, then maybe a text-level
    /// edit (a verbatim number, a duplicate key), then maybe truncation or byte noise.
    pub fn mutate(&mut self, doc: &Value) -> String {
        let mut v = doc.clone();
        let n = self.rng.gen_range(1..=3);
        let mut raw = None;
        for _ in 0..n {
            let ptrs = pointers(&v);
            // Repeated growth (an array of 3000 copies of an array of 3000 copies) would
            // make the harness, not the loaders, run out of memory: stop growing.
            if ptrs.len() > 100_000 {
                break;
            }
            let at = ptrs.choose(self.rng).cloned().unwrap_or_default();
            match self.rng.gen_range(0..12) {
                0 => self.delete_key(&mut v, &ptrs),
                1 => raw = self.duplicate_key(&v, &ptrs).or(raw),
                2 => self.wrong_type(&mut v, &at),
                3 | 4 => raw = self.extreme_number(&v, &ptrs).or(raw),
                5 => self.array_length(&mut v, &ptrs),
                6 => self.deep_nesting(&mut v, &at),
                7 => self.long_string(&mut v, &ptrs),
                8 => self.unknown_key(&mut v, &ptrs),
                9 => self.swap_kind(&mut v, &ptrs),
                10 => self.splice(&mut v, &at),
                _ => self.small_number(&mut v, &ptrs),
            }
        }
        let mut text = String::new();
        write(&v, "", raw.as_ref(), &mut text);
        match self.rng.gen_range(0..20) {
            0 => {
                // Truncation at a character boundary.
                let mut cut = self.rng.gen_range(0..=text.len());
                while !text.is_char_boundary(cut) {
                    cut -= 1;
                }
                text.truncate(cut);
            }
            1 => {
                // Byte noise: one ASCII character replaced.
                let mut bytes = text.into_bytes();
                if !bytes.is_empty() {
                    let i = self.rng.gen_range(0..bytes.len());
                    if bytes[i].is_ascii() {
                        const NOISE: &[u8] = b" {}[],:\"0-.eE\\ax";
                        bytes[i] = NOISE[self.rng.gen_range(0..NOISE.len())];
                    }
                }
                text = String::from_utf8(bytes).unwrap_or_default();
            }
            _ => {}
        }
        text
    }

    fn pick_where(&mut self, v: &Value, ptrs: &[String], f: fn(&Value) -> bool) -> Option<String> {
        let c: Vec<&String> = ptrs
            .iter()
            .filter(|p| v.pointer(p).is_some_and(f))
            .collect();
        c.choose(self.rng).map(|p| (*p).clone())
    }

    fn delete_key(&mut self, v: &mut Value, ptrs: &[String]) {
        if let Some(p) = self.pick_where(v, ptrs, |x| x.as_object().is_some_and(|m| !m.is_empty()))
        {
            if let Some(Value::Object(m)) = v.pointer_mut(&p) {
                let k = self.rng.gen_range(0..m.len());
                let key = m.keys().nth(k).unwrap().clone();
                m.remove(&key);
            }
        }
    }

    fn duplicate_key(&mut self, v: &Value, ptrs: &[String]) -> Option<Raw> {
        let p = self.pick_where(v, ptrs, |x| x.as_object().is_some_and(|m| !m.is_empty()))?;
        let len = v.pointer(&p)?.as_object()?.len();
        Some(Raw::Duplicate(p, self.rng.gen_range(0..len)))
    }

    fn wrong_type(&mut self, v: &mut Value, at: &str) {
        let new = match self.rng.gen_range(0..7) {
            0 => Value::Null,
            1 => Value::Bool(self.rng.gen()),
            2 => Value::String("x".into()),
            3 => Value::Array(vec![]),
            4 => Value::Object(Map::new()),
            5 => serde_json::json!(self.rng.gen_range(-3..10)),
            _ => Value::Array(vec![Value::Null; self.rng.gen_range(1..4)]),
        };
        set(v, at, new);
    }

    fn extreme_number(&mut self, v: &Value, ptrs: &[String]) -> Option<Raw> {
        let p = self
            .pick_where(v, ptrs, |x| x.is_number())
            .or_else(|| ptrs.choose(self.rng).cloned())?;
        let lit = EXTREME_NUMBERS.choose(self.rng)?;
        Some(Raw::Replace(p, lit.to_string()))
    }

    fn small_number(&mut self, v: &mut Value, ptrs: &[String]) {
        if let Some(p) = self.pick_where(v, ptrs, |x| x.is_number()) {
            let x = v.pointer(&p).and_then(|x| x.as_f64()).unwrap_or(1.0);
            let new = match self.rng.gen_range(0..6) {
                0 => -x,
                1 => x * 10.0,
                2 => x * 1e6,
                3 => x / 1e6,
                4 => x + 1.0,
                _ => 0.0,
            };
            if let Some(n) = serde_json::Number::from_f64(new) {
                set(v, &p, Value::Number(n));
            }
        }
    }

    fn array_length(&mut self, v: &mut Value, ptrs: &[String]) {
        if let Some(p) = self.pick_where(v, ptrs, |x| x.is_array()) {
            let how = self.rng.gen_range(0..5);
            let count = [2usize, 9, 100, 3000][self.rng.gen_range(0..4)];
            if let Some(Value::Array(a)) = v.pointer_mut(&p) {
                match how {
                    0 => a.clear(),
                    1 => {
                        a.pop();
                    }
                    2 if !a.is_empty() => {
                        let x = a[0].clone();
                        // At most about 4 MB of copies (the harness's memory, not the
                        // loaders', is what a huge element would exhaust).
                        let size = x.to_string().len().max(1);
                        let count = count.min((4 << 20) / size).max(1);
                        a.extend(std::iter::repeat_n(x, count));
                    }
                    3 => a.push(Value::Null),
                    _ => a.truncate(1),
                }
            }
        }
    }

    fn deep_nesting(&mut self, v: &mut Value, at: &str) {
        let depth = [10usize, 100, 127, 128, 200, 5000][self.rng.gen_range(0..6)];
        let mut x = serde_json::json!(1.0);
        let objects = self.rng.gen_bool(0.5);
        for _ in 0..depth.min(140) {
            x = if objects {
                serde_json::json!({ "a": x })
            } else {
                Value::Array(vec![x])
            };
        }
        // Deeper than serde_json's recursion limit: text beats a Value (whose drop recurses).
        if depth > 140 {
            set(v, at, Value::String(format!("\u{1}{depth}")));
        } else {
            set(v, at, x);
        }
    }

    fn long_string(&mut self, v: &mut Value, ptrs: &[String]) {
        let p = self
            .pick_where(v, ptrs, |x| x.is_string())
            .or_else(|| ptrs.choose(self.rng).cloned())
            .unwrap_or_default();
        let len = [100usize, 10_000, 200_000][self.rng.gen_range(0..3)];
        let piece = ["a", "é", "日", "\u{0}", "\"", "\\", "🦀", "/"][self.rng.gen_range(0..8)];
        set(v, &p, Value::String(piece.repeat(len)));
    }

    fn unknown_key(&mut self, v: &mut Value, ptrs: &[String]) {
        if let Some(p) = self.pick_where(v, ptrs, |x| x.is_object()) {
            let key = ["Name", "order", "zz", "", "kind ", "é"][self.rng.gen_range(0..6)];
            if let Some(Value::Object(m)) = v.pointer_mut(&p) {
                m.insert(key.to_string(), serde_json::json!(1));
            }
        }
    }

    fn swap_kind(&mut self, v: &mut Value, ptrs: &[String]) {
        let Some(p) = self.pick_where(v, ptrs, |x| x.get("kind").is_some()) else {
            return;
        };
        if let Some(k) = self.kinds.choose(self.rng).cloned() {
            if let Some(Value::Object(m)) = v.pointer_mut(&p) {
                m.insert("kind".into(), Value::String(k));
            }
        }
    }

    fn splice(&mut self, v: &mut Value, at: &str) {
        let Some(d) = self.donors.choose(self.rng) else {
            return;
        };
        let ps = pointers(d);
        if let Some(p) = ps.choose(self.rng) {
            if let Some(x) = d.pointer(p) {
                set(v, at, x.clone());
            }
        }
    }
}

/// Sets the node at pointer `at` of `v` (the whole document for "").
fn set(v: &mut Value, at: &str, new: Value) {
    if at.is_empty() {
        *v = new;
    } else if let Some(x) = v.pointer_mut(at) {
        *x = new;
    }
}

/// Writes `v` (at pointer `at`) as JSON text, applying the text-level edit `raw`. A string
/// that starts with U+0001 followed by a number N is written as N nested arrays.
fn write(v: &Value, at: &str, raw: Option<&Raw>, out: &mut String) {
    if let Some(Raw::Replace(p, text)) = raw {
        if p == at {
            out.push_str(text);
            return;
        }
    }
    match v {
        Value::Object(m) => {
            out.push('{');
            let dup = match raw {
                Some(Raw::Duplicate(p, k)) if p == at => Some(*k),
                _ => None,
            };
            let mut first = true;
            for (i, (k, x)) in m.iter().enumerate() {
                let times = if dup == Some(i) { 2 } else { 1 };
                for _ in 0..times {
                    if !first {
                        out.push(',');
                    }
                    first = false;
                    out.push_str(&serde_json::to_string(k).unwrap());
                    out.push(':');
                    write(x, &format!("{at}/{}", escape(k)), raw, out);
                }
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write(x, &format!("{at}/{i}"), raw, out);
            }
            out.push(']');
        }
        Value::String(s) if s.starts_with('\u{1}') => match s[1..].parse::<usize>() {
            Ok(depth) => {
                out.push_str(&"[".repeat(depth));
                out.push('1');
                out.push_str(&"]".repeat(depth));
            }
            Err(_) => out.push_str(&serde_json::to_string(v).unwrap()),
        },
        _ => out.push_str(&serde_json::to_string(v).unwrap()),
    }
}
