//! The one validator of every scene section: range checks whose errors name the file
//! and the key path (`hydraulics.rotor.length_mm`, `mechanism.step_s`).

use std::path::Path;

use super::json::short_number;
use crate::error::{Error, Result};

/// Checks values of one section of a scene file.
#[derive(Debug, Clone, Copy)]
pub(super) struct Validator<'a> {
    /// The scene file.
    pub file: &'a Path,
    /// The section's key prefix (`""` or `"mechanism."`).
    prefix: &'static str,
}

impl<'a> Validator<'a> {
    /// A validator of the top level of `file`.
    pub fn new(file: &'a Path) -> Self {
        Self { file, prefix: "" }
    }

    /// A validator of the section whose keys start with `prefix` (e.g. `"mechanism."`).
    pub fn section(&self, prefix: &'static str) -> Self {
        Self {
            file: self.file,
            prefix,
        }
    }

    /// The full key path of `key` in this section.
    pub fn key(&self, key: &str) -> String {
        format!("{}{key}", self.prefix)
    }

    /// An input error at `key`.
    pub fn err(&self, key: &str, msg: impl Into<String>) -> Error {
        Error::input(self.file, self.key(key), msg)
    }

    /// `lo ≤ x ≤ hi`, finite.
    pub fn range(&self, key: &str, x: f64, lo: f64, hi: f64) -> Result<f64> {
        if !x.is_finite() || x < lo || x > hi {
            return Err(self.err(
                key,
                format!(
                    "{} is outside the allowed range [{}, {}]",
                    short_number(x),
                    short_number(lo),
                    short_number(hi)
                ),
            ));
        }
        Ok(x)
    }

    /// `0 < x ≤ hi`, finite.
    pub fn positive(&self, key: &str, x: f64, hi: f64) -> Result<f64> {
        if !x.is_finite() || x <= 0.0 || x > hi {
            return Err(self.err(
                key,
                format!(
                    "{} must be > 0 and at most {}",
                    short_number(x),
                    short_number(hi)
                ),
            ));
        }
        Ok(x)
    }

    /// An integer in `lo..=hi`.
    pub fn count(&self, key: &str, n: usize, lo: usize, hi: usize) -> Result<usize> {
        if !(lo..=hi).contains(&n) {
            return Err(self.err(key, format!("{n}; must be {lo} to {hi}")));
        }
        Ok(n)
    }
}

/// The area of a circle of diameter `d_m` (m²).
pub(super) fn circle_area(d_m: f64) -> f64 {
    0.25 * std::f64::consts::PI * d_m * d_m
}
