//! JSON parsing with key paths in every error.
//!
//! Raw serde structs use `deny_unknown_fields`; `serde_path_to_error` supplies the key
//! path (`facets[1].x_lo_mm`) of a type or unknown-key error, and serde_json the line
//! and column of a syntax error.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// Parses `text` (the contents of `file`) into `T`.
pub fn parse<T: DeserializeOwned>(file: &Path, text: &str) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| convert(file, e))?;
    de.end().map_err(|e| {
        Error::input(
            file,
            format!("line {} column {}", e.line(), e.column()),
            strip_position(&e),
        )
    })?;
    Ok(value)
}

/// Deserialises an already parsed JSON value (e.g. after `--set` overrides).
pub fn from_value<T: DeserializeOwned>(file: &Path, value: serde_json::Value) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| convert(file, e))
}

fn convert(file: &Path, e: serde_path_to_error::Error<serde_json::Error>) -> Error {
    let path = e.path().to_string();
    let inner = e.inner();
    use serde_json::error::Category;
    match inner.classify() {
        Category::Data if path != "." && !path.is_empty() => {
            Error::input(file, path, strip_position(inner))
        }
        Category::Data => Error::input(file, "(top level)", strip_position(inner)),
        Category::Eof => Error::input(
            file,
            format!("line {} column {}", inner.line(), inner.column()),
            format!("{} (the file is truncated)", strip_position(inner)),
        ),
        _ => Error::input(
            file,
            format!("line {} column {}", inner.line(), inner.column()),
            strip_position(inner),
        ),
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
