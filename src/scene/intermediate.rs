//! Intermediate cam (lever) profile files.
//!
//! `{"name", "description"?, "follower_face": {"normal_deg", "offset_mm"},
//! "output_contour": {"base_radius_mm", "lift_table"}}`
//!
//! In the lever's own frame (origin at the pivot; equal to the world frame at lever
//! angle 0): the follower face the camshaft lobe pushes is the line
//! `{q : m·q = offset}` with outward unit normal `m` at `normal_deg`; the output contour
//! that pushes the tappet is a flat-follower cam about the pivot: its support function
//! in the lever-frame direction `α` is `base_radius + g(α + 90°)`, where the lift table
//! `g` (CSV `lever_deg,lift_mm`, path relative to this file) gives the contour's lift
//! along −y when the lever has turned clockwise by `lever_deg`. `g = 0` is the base arc
//! concentric with the pivot: while the tappet is on it the valve does not move.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::lift_table::load_lift_table;
use crate::error::{Error, Result};
use crate::mechanism::LiftTable;

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawIntermediate {
    name: String,
    #[serde(default)]
    description: Option<String>,
    follower_face: RawFace,
    output_contour: RawOutput,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawFace {
    normal_deg: f64,
    offset_mm: f64,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    base_radius_mm: f64,
    lift_table: String,
}

/// A loaded intermediate cam (SI).
#[derive(Debug, Clone)]
pub struct IntermediateCam {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// Outward normal of the follower face in the lever frame (rad).
    pub face_normal: f64,
    /// Signed distance of the follower face from the pivot along its normal (m).
    pub face_offset: f64,
    /// Base arc radius of the output contour (m).
    pub base_radius: f64,
    /// Output contour lift against clockwise lever angle (rad → m).
    pub output: LiftTable,
    /// The output contour's lift table file (as read).
    pub output_file: PathBuf,
}

/// Loads an intermediate cam profile.
pub fn load_intermediate(path: &Path) -> Result<IntermediateCam> {
    let text = super::json::read_input(path)?;
    let raw: RawIntermediate = super::json::parse(path, &text)?;
    if raw.name.trim().is_empty() {
        return Err(Error::input(path, "name", "must not be empty"));
    }
    let f = &raw.follower_face;
    if !f.normal_deg.is_finite() {
        return Err(Error::input(
            path,
            "follower_face.normal_deg",
            "not a finite number",
        ));
    }
    if !(f.offset_mm.is_finite() && f.offset_mm.abs() <= 1000.0) {
        return Err(Error::input(
            path,
            "follower_face.offset_mm",
            format!("{} must be finite and within ±1000 mm", f.offset_mm),
        ));
    }
    let o = &raw.output_contour;
    if !(o.base_radius_mm.is_finite() && o.base_radius_mm > 0.0 && o.base_radius_mm <= 1000.0) {
        return Err(Error::input(
            path,
            "output_contour.base_radius_mm",
            format!(
                "{} must be > 0 and at most 1000 mm",
                super::json::short_number(o.base_radius_mm)
            ),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let output_file = base.join(&o.lift_table);
    let output = load_lift_table(&output_file, "lever_deg")?;
    Ok(IntermediateCam {
        name: raw.name,
        description: raw.description,
        face_normal: f.normal_deg.to_radians(),
        face_offset: f.offset_mm * 1e-3,
        base_radius: o.base_radius_mm * 1e-3,
        output,
        output_file,
    })
}
