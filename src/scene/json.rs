//! Strict reading of the input files, with key paths in every error.
//!
//! Every input file (scene, profile, lift table, intermediate cam, golden report) is
//! read by [`read_input`]: at most [`MAX_INPUT_BYTES`], UTF-8 without a byte-order
//! mark. JSON text is then parsed in two passes:
//!
//! 1. text → [`serde_json::Value`] ([`parse_value`]), rejecting a key that appears twice
//!    in one object (serde_json keeps the last one silently) and naming `NaN` and
//!    `Infinity`, which JSON does not have, instead of serde_json's "expected value";
//! 2. value → the raw section structs ([`from_value`]) through a deserializer that builds
//!    a struct only from a JSON object (serde also accepts an array of the fields in
//!    order, which would bypass the units-in-key-names rule), with messages in the
//!    vocabulary of the file (`object`, `array`, `number`), not of Rust types.
//!
//! Raw structs use `deny_unknown_fields`; `serde_path_to_error` supplies the key path
//! (`facets[1].x_lo_mm`) of every error, serde_json the line and column of a syntax
//! error.

use std::fmt;
use std::io::Read;
use std::path::Path;

use serde::de::{
    self, DeserializeOwned, DeserializeSeed, Deserializer, IntoDeserializer, MapAccess, SeqAccess,
    Visitor,
};
use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// The largest input file read (bytes): 16 MiB, a hundred times the largest file of the
/// reference design (the 7 201-row lobe table, 150 kB). A path such as `/dev/zero` or a
/// wrong file is refused instead of exhausting memory.
pub const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

/// Reads an input file as UTF-8 text: at most [`MAX_INPUT_BYTES`], no byte-order mark.
pub fn read_input(path: &Path) -> Result<String> {
    let read_err = |cause| Error::Read {
        path: path.to_path_buf(),
        cause,
    };
    let file = std::fs::File::open(path).map_err(read_err)?;
    if let Ok(meta) = file.metadata() {
        if meta.is_dir() {
            return Err(read_err(std::io::Error::other(
                "is a directory, not a file",
            )));
        }
        if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
            return Err(Error::input(
                path,
                "(file)",
                format!(
                    "is {} bytes; input files are limited to {MAX_INPUT_BYTES} bytes (16 MiB)",
                    meta.len()
                ),
            ));
        }
    }
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(Error::input(
            path,
            "(file)",
            format!(
                "more than {MAX_INPUT_BYTES} bytes (16 MiB) were read; input files are \
                 limited to that (is it a device or a stream?)"
            ),
        ));
    }
    decode(path, bytes)
}

/// UTF-8 text from the bytes of `path`, naming a byte-order mark or a bad byte (the
/// decoding of [`read_input`], also used by the fuzz targets).
pub(crate) fn decode(path: &Path, bytes: Vec<u8>) -> Result<String> {
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        return Err(Error::input(
            path,
            "line 1 column 1",
            "the file starts with a UTF-8 byte-order mark (EF BB BF); save it as UTF-8 \
             without a byte-order mark",
        ));
    }
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err(Error::input(
            path,
            "line 1 column 1",
            "the file is UTF-16 (it starts with a UTF-16 byte-order mark); save it as UTF-8",
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let text = &e.as_bytes()[..at];
        let line = text.iter().filter(|&&b| b == b'\n').count() + 1;
        Error::input(
            path,
            format!("line {line}"),
            format!("byte {at} is not UTF-8 text; save the file as UTF-8"),
        )
    })
}

/// Parses `text` (the contents of `file`) into `T` (both passes of the module docs).
pub fn parse<T: DeserializeOwned>(file: &Path, text: &str) -> Result<T> {
    let value = parse_value(file, text)?;
    from_value(file, value)
}

/// Parses JSON text into a value: one JSON document, no duplicate keys.
pub fn parse_value(file: &Path, text: &str) -> Result<Value> {
    let mut de = serde_json::Deserializer::from_str(text);
    let tree: Tree = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let position = (e.inner().line(), e.inner().column());
        match non_json_number(text, position.0, position.1) {
            Some(token) => Error::input(
                file,
                at_line(position),
                format!(
                    "`{token}` is not a JSON number; write a finite number (JSON has no \
                     NaN or Infinity)"
                ),
            ),
            None => convert(file, e),
        }
    })?;
    de.end()
        .map_err(|e| Error::input(file, at_line((e.line(), e.column())), strip_position(&e)))?;
    Ok(tree.0)
}

/// Deserialises an already parsed JSON value (e.g. after `--set` overrides): structs
/// only from objects.
pub fn from_value<T: DeserializeOwned>(file: &Path, value: Value) -> Result<T> {
    serde_path_to_error::deserialize(Strict(value)).map_err(|e| convert(file, e))
}

/// `line L column C`.
fn at_line((line, column): (usize, usize)) -> String {
    format!("line {line} column {column}")
}

/// `NaN`, `Infinity`, `-Infinity` (and case variants) where serde_json stopped.
fn non_json_number(text: &str, line: usize, column: usize) -> Option<&'static str> {
    let l = text.lines().nth(line.checked_sub(1)?)?;
    // serde_json's column is that of the character that stopped it (1-based); a sign
    // before the word has been consumed already.
    let from = column.saturating_sub(2).min(l.len());
    let rest = l
        .get(from..)?
        .trim_start_matches([',', ':', '[', ' ', '\t']);
    let word = rest.trim_start_matches(['-', '+']);
    let lower: String = word
        .chars()
        .take(8)
        .collect::<String>()
        .to_ascii_lowercase();
    if lower.starts_with("nan") {
        Some("NaN")
    } else if lower.starts_with("infinity") || lower.starts_with("inf") {
        Some(if rest.starts_with('-') {
            "-Infinity"
        } else {
            "Infinity"
        })
    } else {
        None
    }
}

fn convert(file: &Path, e: serde_path_to_error::Error<serde_json::Error>) -> Error {
    let path = e.path().to_string();
    let inner = e.inner();
    use serde_json::error::Category;
    let message = user_words(&strip_position(inner));
    let top = |p: String| {
        if p == "." || p.is_empty() {
            None
        } else {
            Some(p)
        }
    };
    match inner.classify() {
        Category::Data => {
            // A duplicate key is found in its parent object: name the key's own path.
            if let Some(key) = message
                .strip_prefix(DUPLICATE)
                .and_then(|r| r.split('`').next())
            {
                let location = match top(path) {
                    Some(p) => format!("{p}.{key}"),
                    None => key.to_string(),
                };
                let position = if inner.line() > 0 {
                    format!(" (line {})", inner.line())
                } else {
                    String::new()
                };
                return Error::input(
                    file,
                    location,
                    format!("appears twice in one object{position}; keys must be unique"),
                );
            }
            Error::input(
                file,
                top(path).unwrap_or_else(|| "(top level)".into()),
                message,
            )
        }
        Category::Eof => Error::input(
            file,
            at_line((inner.line(), inner.column())),
            format!("{message} (the file is truncated)"),
        ),
        _ => Error::input(file, at_line((inner.line(), inner.column())), message),
    }
}

/// serde_json appends " at line L column C"; the location is reported separately.
fn strip_position(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.rfind(" at line ") {
        Some(i) if e.line() > 0 => s[..i].to_string(),
        _ => s,
    }
}

/// serde's words for types replaced by the file's (`f64` → `a number`, `sequence` →
/// `an array`, …).
fn user_words(message: &str) -> String {
    let mut m = message.to_string();
    for (from, to) in [
        ("invalid type: sequence", "invalid type: an array"),
        ("invalid type: map", "invalid type: an object"),
        ("invalid type: unit value", "invalid type: null"),
        ("invalid type: floating point", "invalid type: the number"),
        ("invalid type: integer", "invalid type: the number"),
        ("invalid value: integer", "invalid value: the number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u16", "expected a whole number ≥ 0"),
        ("expected u8", "expected a whole number ≥ 0"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected a sequence", "expected an array"),
        ("expected a map", "expected an object"),
    ] {
        m = m.replace(from, to);
    }
    m
}

/// The marker of a duplicate-key error (the key follows in backticks).
const DUPLICATE: &str = "duplicate key `";

/// A JSON value parsed with duplicate keys rejected.
struct Tree(Value);

impl<'de> de::Deserialize<'de> for Tree {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(TreeVisitor).map(Tree)
    }
}

struct TreeVisitor;

impl<'de> Visitor<'de> for TreeVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, b: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(b))
    }
    fn visit_i64<E>(self, n: i64) -> std::result::Result<Value, E> {
        Ok(Value::from(n))
    }
    fn visit_u64<E>(self, n: u64) -> std::result::Result<Value, E> {
        Ok(Value::from(n))
    }
    fn visit_f64<E>(self, x: f64) -> std::result::Result<Value, E> {
        Ok(Value::from(x))
    }
    fn visit_str<E>(self, s: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(s.to_string()))
    }
    fn visit_string<E>(self, s: String) -> std::result::Result<Value, E> {
        Ok(Value::String(s))
    }
    fn visit_unit<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Tree(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Value, A::Error> {
        let mut object = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if object.contains_key(&key) {
                return Err(de::Error::custom(format!("{DUPLICATE}{key}`")));
            }
            let Tree(v) = map.next_value()?;
            object.insert(key, v);
        }
        Ok(Value::Object(object))
    }
}

/// What a JSON value is, in the file's words.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A deserializer of a [`Value`] that builds structs and maps only from objects, and
/// lists and tuples only from arrays.
struct Strict(Value);

type JsonResult<T> = std::result::Result<T, serde_json::Error>;

impl Strict {
    fn object_expected(&self, what: String) -> serde_json::Error {
        de::Error::custom(format!("expected {what}, found {}", kind(&self.0)))
    }
}

macro_rules! forward_to_value {
    ($($method:ident)*) => {
        $(
            fn $method<V: Visitor<'de>>(self, visitor: V) -> JsonResult<V::Value> {
                self.0.$method(visitor)
            }
        )*
    };
}

impl<'de> Deserializer<'de> for Strict {
    type Error = serde_json::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> JsonResult<V::Value> {
        match self.0 {
            Value::Array(items) => visitor.visit_seq(StrictSeq(items.into_iter())),
            Value::Object(map) => visitor.visit_map(StrictMap::new(map)),
            other => other.deserialize_any(visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> JsonResult<V::Value> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            _ => visitor.visit_some(self),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> JsonResult<V::Value> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> JsonResult<V::Value> {
        match self.0 {
            Value::Object(map) => visitor.visit_map(StrictMap::new(map)),
            _ => {
                let keys: Vec<String> = fields.iter().map(|f| format!("`{f}`")).collect();
                Err(self.object_expected(format!("an object with the keys {}", keys.join(", "))))
            }
        }
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> JsonResult<V::Value> {
        match self.0 {
            Value::Object(map) => visitor.visit_map(StrictMap::new(map)),
            _ => Err(self.object_expected("an object".into())),
        }
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> JsonResult<V::Value> {
        match self.0 {
            Value::Array(items) => visitor.visit_seq(StrictSeq(items.into_iter())),
            _ => Err(self.object_expected("an array".into())),
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, visitor: V) -> JsonResult<V::Value> {
        match self.0 {
            Value::Array(items) if items.len() == len => {
                visitor.visit_seq(StrictSeq(items.into_iter()))
            }
            Value::Array(items) => Err(de::Error::custom(format!(
                "expected an array of {len} numbers, found {} item(s)",
                items.len()
            ))),
            _ => Err(self.object_expected(format!("an array of {len} items"))),
        }
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        len: usize,
        visitor: V,
    ) -> JsonResult<V::Value> {
        self.deserialize_tuple(len, visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> JsonResult<V::Value> {
        match self.0 {
            Value::String(s) => visitor.visit_enum(s.into_deserializer()),
            _ => {
                let names: Vec<String> = variants.iter().map(|v| format!("\"{v}\"")).collect();
                Err(self.object_expected(format!("one of {}", names.join(", "))))
            }
        }
    }

    forward_to_value! {
        deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64
        deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64 deserialize_f32
        deserialize_f64 deserialize_char deserialize_str deserialize_string
        deserialize_bytes deserialize_byte_buf deserialize_unit deserialize_identifier
        deserialize_ignored_any
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> JsonResult<V::Value> {
        self.0.deserialize_unit_struct(name, visitor)
    }
}

/// The items of an array, each strict.
struct StrictSeq(std::vec::IntoIter<Value>);

impl<'de> SeqAccess<'de> for StrictSeq {
    type Error = serde_json::Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> JsonResult<Option<T::Value>> {
        match self.0.next() {
            Some(v) => seed.deserialize(Strict(v)).map(Some),
            None => Ok(None),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

/// The entries of an object, each value strict.
struct StrictMap {
    entries: serde_json::map::IntoIter,
    value: Option<Value>,
}

impl StrictMap {
    fn new(map: Map<String, Value>) -> Self {
        Self {
            entries: map.into_iter(),
            value: None,
        }
    }
}

impl<'de> MapAccess<'de> for StrictMap {
    type Error = serde_json::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> JsonResult<Option<K::Value>> {
        match self.entries.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(Value::String(k)).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> JsonResult<S::Value> {
        match self.value.take() {
            Some(v) => seed.deserialize(Strict(v)),
            None => Err(de::Error::custom("a value without a key")),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len())
    }
}

/// A number in the shorter of plain and exponent notation (`1e308`, not 309 digits;
/// `0.25`, not `2.5e-1`), for messages that echo a user's value.
pub fn short_number(x: f64) -> String {
    let plain = format!("{x}");
    let exp = format!("{x:e}");
    if exp.len() < plain.len() { exp } else { plain }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        a_mm: f64,
        b_mm: f64,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        inner: Inner,
        rows: Vec<[f64; 2]>,
        #[serde(default)]
        opt: Option<Inner>,
        n: usize,
    }

    fn err(text: &str) -> String {
        parse::<Outer>(Path::new("f.json"), text)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn the_strict_parser_names_what_serde_would_accept_or_word_in_rust() {
        let ok = r#"{"inner": {"a_mm": 1, "b_mm": 2}, "rows": [[1, 2]], "n": 3}"#;
        assert!(parse::<Outer>(Path::new("f.json"), ok).is_ok());
        let e = err(r#"{"inner": {"a_mm": 1, "a_mm": 2, "b_mm": 2}, "rows": [], "n": 3}"#);
        assert!(e.contains("inner.a_mm: appears twice"), "{e}");
        let e = err(r#"{"inner": [1, 2], "rows": [], "n": 3}"#);
        assert!(
            e.contains("inner: expected an object with the keys `a_mm`, `b_mm`, found an array"),
            "{e}"
        );
        let e = err(r#"{"inner": {"a_mm": 1, "b_mm": 2}, "rows": [], "opt": [1, 2], "n": 3}"#);
        assert!(e.contains("opt: expected an object"), "{e}");
        let e = err(r#"{"inner": {"a_mm": "x", "b_mm": 2}, "rows": [], "n": 3}"#);
        assert!(e.contains("expected a number") && !e.contains("f64"), "{e}");
        let e = err(r#"{"inner": {"a_mm": 1, "b_mm": 2}, "rows": [], "n": -1}"#);
        assert!(e.contains("whole number") && !e.contains("usize"), "{e}");
        let e = err(r#"{"inner": {"a_mm": NaN, "b_mm": 2}, "rows": [], "n": 3}"#);
        assert!(e.contains("`NaN` is not a JSON number"), "{e}");
        let e = err("{\"inner\": {\"a_mm\": -Infinity, \"b_mm\": 2}, \"rows\": [], \"n\": 3}");
        assert!(e.contains("`-Infinity` is not a JSON number"), "{e}");
        let e = err(r#"{"inner": {"a_mm": 1, "b_mm": 2}, "rows": [[1, 2, 3]], "n": 3}"#);
        assert!(
            e.contains("rows[0]: expected an array of 2 numbers, found 3"),
            "{e}"
        );
        let e = err("[1, 2]");
        assert!(e.contains("(top level): expected an object"), "{e}");
    }

    #[test]
    fn input_files_are_bounded_utf8_without_a_byte_order_mark() {
        let dir = tempfile::tempdir().unwrap();
        let bom = dir.path().join("bom.json");
        std::fs::write(&bom, b"\xEF\xBB\xBF{}").unwrap();
        let e = read_input(&bom).unwrap_err().to_string();
        assert!(e.contains("byte-order mark"), "{e}");
        let latin = dir.path().join("latin.json");
        std::fs::write(&latin, b"{\n\"name\": \"Stra\xDFe\"}").unwrap();
        let e = read_input(&latin).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("not UTF-8"), "{e}");
        let big = dir.path().join("big.json");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_INPUT_BYTES + 1).unwrap();
        let e = read_input(&big).unwrap_err().to_string();
        assert!(e.contains("limited to"), "{e}");
        let e = read_input(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("more than"), "{e}");
        let e = read_input(dir.path()).unwrap_err().to_string();
        assert!(e.contains("directory"), "{e}");
    }

    #[test]
    fn short_numbers_choose_the_shorter_notation() {
        assert_eq!(short_number(1e308), "1e308");
        assert_eq!(short_number(0.25), "0.25");
        assert_eq!(short_number(1e-12), "1e-12");
        assert_eq!(short_number(1500.0), "1500");
    }
}
