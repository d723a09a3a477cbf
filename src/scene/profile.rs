//! Sprag cam profile files: JSON with `outline_mm` or `facets`, or CSV.
//!
//! * `{"name", "description"?, "outline_mm": [[x, y], …]}` — convex, closed implicitly,
//!   either vertex order, actuator axis at the origin;
//! * `{"name", "description"?, "facets": [{"normal_deg", "distance_mm", "x_lo_mm",
//!   "x_hi_mm", "label"?}, …], "flank_segments"?}` — expanded by
//!   [`crate::geometry::expand`] (quadratic Bézier flanks between facets);
//! * CSV: rows `x_mm,y_mm`, an optional header that must be exactly `x_mm,y_mm`, blank
//!   lines and `#` comments ignored; the name is the file stem.
//!
//! A JSON profile may carry the geometry it is drawn for, `"geometry": {"shift_deg",
//! "swing_deg": [lo, hi], "middle_deg", "dead_band_deg"?}`, which `vvl check` uses
//! unless a flag or `--scene` says otherwise.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::geometry::{
    DEFAULT_FLANK_SEGMENTS, Facet, FacetError, Outline, OutlineError, Vec2, expand,
};

/// Most vertices a profile may have (a guard against runaway files).
pub const MAX_VERTICES: usize = 1_000_000;

/// How the profile was given.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileForm {
    /// A vertex list.
    Outline,
    /// The facet generator.
    Facets(Vec<Facet>),
}

/// A loaded, validated sprag cam profile.
#[derive(Debug, Clone)]
pub struct Profile {
    /// Its name.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The validated outline (m, CCW, axis at the origin).
    pub outline: Outline,
    /// How it was given.
    pub form: ProfileForm,
    /// The geometry the profile is drawn for, if the file states it.
    pub geometry: Option<ProfileGeometry>,
}

/// The geometry a profile is drawn for (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileGeometry {
    /// World direction of the shift axis.
    pub shift: f64,
    /// End stops.
    pub swing: (f64, f64),
    /// Middle lock angle.
    pub middle: f64,
    /// Half-width of port C's dead band, if stated.
    pub dead_band: Option<f64>,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawProfileGeometry {
    shift_deg: f64,
    swing_deg: [f64; 2],
    middle_deg: f64,
    #[serde(default)]
    dead_band_deg: Option<f64>,
}

fn profile_geometry(file: &Path, g: &RawProfileGeometry) -> Result<ProfileGeometry> {
    let angle = |key: &str, x: f64, lo: f64, hi: f64| {
        if x.is_finite() && (lo..=hi).contains(&x) {
            Ok(x.to_radians())
        } else {
            Err(Error::input(
                file,
                format!("geometry.{key}"),
                format!(
                    "{} is outside the allowed range [{lo}, {hi}]",
                    super::json::short_number(x)
                ),
            ))
        }
    };
    let shift = angle("shift_deg", g.shift_deg, -360.0, 360.0)?;
    let lo = angle("swing_deg[0]", g.swing_deg[0], -360.0, 360.0)?;
    let hi = angle("swing_deg[1]", g.swing_deg[1], -360.0, 360.0)?;
    if hi <= lo {
        return Err(Error::input(
            file,
            "geometry.swing_deg",
            "the end stops must increase",
        ));
    }
    let middle = angle("middle_deg", g.middle_deg, -360.0, 360.0)?;
    if middle <= lo || middle >= hi {
        return Err(Error::input(
            file,
            "geometry.middle_deg",
            "must lie strictly between the end stops",
        ));
    }
    let dead_band = match g.dead_band_deg {
        Some(d) => Some(angle("dead_band_deg", d, 0.0, 45.0)?),
        None => None,
    };
    Ok(ProfileGeometry {
        shift,
        swing: (lo, hi),
        middle,
        dead_band,
    })
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    name: String,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    outline_mm: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    facets: Option<Vec<RawFacet>>,
    #[serde(default)]
    flank_segments: Option<usize>,
    #[serde(default)]
    geometry: Option<RawProfileGeometry>,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawFacet {
    normal_deg: f64,
    distance_mm: f64,
    x_lo_mm: f64,
    x_hi_mm: f64,
    #[serde(default)]
    #[allow(dead_code)]
    label: Option<String>,
}

/// The JSON Schema (draft 2020-12) of JSON profile files, generated from the parser's
/// own types (structure only: convexity and the facets' geometry are the parser's).
pub fn profile_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(RawProfile)).unwrap_or(serde_json::Value::Null)
}

/// Loads a profile file (`.csv` as CSV, anything else as JSON).
pub fn load_profile(path: &Path) -> Result<Profile> {
    let text = super::json::read_input(path)?;
    parse_profile(path, &text)
}

/// Parses the text of a profile file (`.csv` as CSV, anything else as JSON; `path`
/// names the file in messages).
pub fn parse_profile(path: &Path, text: &str) -> Result<Profile> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let rows = parse_csv(path, text)?;
        let points: Vec<Vec2> = rows.iter().map(|r| r.0).collect();
        let outline = Outline::new(&points, true).map_err(|e| {
            outline_error(path, e, |i| {
                rows.get(i)
                    .map_or("outline".into(), |r| format!("line {}", r.1))
            })
        })?;
        return Ok(Profile {
            name,
            description: None,
            outline,
            form: ProfileForm::Outline,
            geometry: None,
        });
    }
    parse_profile_json(path, text)
}

/// Parses the JSON text of a profile (`file` is used in messages).
pub fn parse_profile_json(file: &Path, text: &str) -> Result<Profile> {
    let raw: RawProfile = super::json::parse(file, text)?;
    if raw.name.trim().is_empty() {
        return Err(Error::input(file, "name", "must not be empty"));
    }
    let geometry = match &raw.geometry {
        Some(g) => Some(profile_geometry(file, g)?),
        None => None,
    };
    match (raw.outline_mm, raw.facets) {
        (Some(_), Some(_)) => Err(Error::input(
            file,
            "(top level)",
            "give either `outline_mm` or `facets`, not both",
        )),
        (None, None) => Err(Error::input(
            file,
            "(top level)",
            "missing field `outline_mm` or `facets`",
        )),
        (Some(points), None) => {
            if raw.flank_segments.is_some() {
                return Err(Error::input(
                    file,
                    "flank_segments",
                    "only applies to the `facets` form",
                ));
            }
            if points.len() > MAX_VERTICES {
                return Err(Error::input(
                    file,
                    "outline_mm",
                    format!("{} points; at most {MAX_VERTICES}", points.len()),
                ));
            }
            for (i, p) in points.iter().enumerate() {
                if p.len() != 2 {
                    return Err(Error::input(
                        file,
                        format!("outline_mm[{i}]"),
                        format!("expected a point [x, y], found {} numbers", p.len()),
                    ));
                }
                for (k, v) in p.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(Error::input(
                            file,
                            format!("outline_mm[{i}][{k}]"),
                            "not a finite number",
                        ));
                    }
                }
            }
            let pts: Vec<Vec2> = points
                .iter()
                .map(|p| Vec2::new(p[0] * 1e-3, p[1] * 1e-3))
                .collect();
            let outline = Outline::new(&pts, true)
                .map_err(|e| outline_error(file, e, |i| format!("outline_mm[{i}]")))?;
            Ok(Profile {
                name: raw.name,
                description: raw.description,
                outline,
                form: ProfileForm::Outline,
                geometry,
            })
        }
        (None, Some(facets)) => {
            let segments = raw.flank_segments.unwrap_or(DEFAULT_FLANK_SEGMENTS);
            if segments == 0 || segments > 10_000 {
                return Err(Error::input(
                    file,
                    "flank_segments",
                    format!("{segments}; must be 1 to 10000"),
                ));
            }
            let mut fs = Vec::with_capacity(facets.len());
            for (i, f) in facets.iter().enumerate() {
                for (key, v) in [
                    ("normal_deg", f.normal_deg),
                    ("distance_mm", f.distance_mm),
                    ("x_lo_mm", f.x_lo_mm),
                    ("x_hi_mm", f.x_hi_mm),
                ] {
                    if !v.is_finite() {
                        return Err(Error::input(
                            file,
                            format!("facets[{i}].{key}"),
                            "not a finite number",
                        ));
                    }
                }
                fs.push(Facet {
                    normal: f.normal_deg.to_radians(),
                    distance: f.distance_mm * 1e-3,
                    x_lo: f.x_lo_mm * 1e-3,
                    x_hi: f.x_hi_mm * 1e-3,
                });
            }
            let pts = expand(&fs, segments).map_err(|e| facet_error(file, e))?;
            let outline = Outline::new(&pts, true).map_err(|e| {
                Error::input(
                    file,
                    "facets",
                    format!("the outline generated from the facets is invalid: {e}"),
                )
            })?;
            Ok(Profile {
                name: raw.name,
                description: raw.description,
                outline,
                form: ProfileForm::Facets(fs),
                geometry,
            })
        }
    }
}

fn facet_error(file: &Path, e: FacetError) -> Error {
    let location = match &e {
        FacetError::TooFew { .. } | FacetError::Gap { .. } | FacetError::SameNormal { .. } => {
            "facets".to_string()
        }
        FacetError::Distance { index, .. } => format!("facets[{index}].distance_mm"),
        FacetError::Span { index, .. } => format!("facets[{index}].x_hi_mm"),
        FacetError::PastCorner { index, key, .. } => format!("facets[{index}].{key}"),
    };
    Error::input(file, location, e.to_string())
}

/// Maps an outline error to the place of the offending point (`point(i)`: the JSON key
/// `outline_mm[i]` or the CSV line).
fn outline_error(file: &Path, e: OutlineError, point: impl Fn(usize) -> String) -> Error {
    let location = match &e {
        OutlineError::NonConvex { index, .. }
        | OutlineError::AxisOutside { index, .. }
        | OutlineError::NonFinite { index } => point(*index),
        OutlineError::SelfIntersecting { edge_a, .. } => point(*edge_a),
        _ => "outline".to_string(),
    };
    Error::input(file, location, e.to_string())
}

/// Parses an outline CSV (mm) into points (m), each with its 1-based line number.
pub fn parse_csv(file: &Path, text: &str) -> Result<Vec<(Vec2, usize)>> {
    Ok(parse_two_columns(
        file,
        text,
        ["x_mm", "y_mm"],
        "coordinates must be in millimetres",
    )?
    .into_iter()
    .map(|(v, line)| (Vec2::new(v[0] * 1e-3, v[1] * 1e-3), line))
    .collect())
}

/// Parses a two-column CSV of finite numbers: an optional header that must be exactly
/// `header` (case-insensitive; `unit_hint` says why when it is not), blank lines and `#`
/// comments ignored. Returns the rows as given, each with its 1-based line number.
pub fn parse_two_columns(
    file: &Path,
    text: &str,
    header: [&str; 2],
    unit_hint: &str,
) -> Result<Vec<([f64; 2], usize)>> {
    let mut rows = Vec::new();
    let mut seen_data = false;
    let names = format!("{},{}", header[0], header[1]);
    for (ln, line) in text.lines().enumerate() {
        let line_no = ln + 1;
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        let here = || format!("line {line_no}");
        if fields.len() != 2 {
            return Err(Error::input(
                file,
                here(),
                format!("expected 2 fields `{names}`, found {}", fields.len()),
            ));
        }
        let parsed: Vec<std::result::Result<f64, _>> =
            fields.iter().map(|f| f.parse::<f64>()).collect();
        if !seen_data && parsed.iter().any(|p| p.is_err()) {
            // A header line: only the expected one is accepted, so a unit mix-up is caught.
            if fields[0].eq_ignore_ascii_case(header[0])
                && fields[1].eq_ignore_ascii_case(header[1])
            {
                seen_data = true;
                continue;
            }
            return Err(Error::input(
                file,
                here(),
                format!("header `{l}` is not `{names}` ({unit_hint})"),
            ));
        }
        seen_data = true;
        let mut xy = [0.0; 2];
        for (k, p) in parsed.into_iter().enumerate() {
            match p {
                Ok(v) if v.is_finite() => xy[k] = v,
                Ok(_) => {
                    return Err(Error::input(
                        file,
                        here(),
                        format!("field {} `{}` is not a finite number", k + 1, fields[k]),
                    ));
                }
                Err(_) => {
                    return Err(Error::input(
                        file,
                        here(),
                        format!("field {} `{}` is not a number", k + 1, fields[k]),
                    ));
                }
            }
        }
        if rows.len() >= MAX_VERTICES {
            return Err(Error::input(
                file,
                here(),
                format!("more than {MAX_VERTICES} rows"),
            ));
        }
        rows.push((xy, line_no));
    }
    Ok(rows)
}
