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
//!
//! **Form error.** Either JSON form may carry `"form_error": [{"lobes", "cos_mm",
//! "sin_mm"}, …]`: harmonics of out-of-roundness, as a ground cam's form is measured
//! (2 lobes: ovality; 3: the tri-lobing of centreless grinding). Every vertex of the
//! outline (given, or generated from the facets) moves along its radius from the
//! actuator axis by
//!
//! `δr(θ) = Σ_k a_k·cos(n_k·θ) + b_k·sin(n_k·θ)`,
//!
//! θ the vertex's polar angle in the profile frame. Where that bends a flat facet
//! inwards, the flat retainer face bridges the hollow, so the outline is the convex
//! hull of the moved vertices (validated again). A profile's facets stay nominal (they name the
//! design); the outline every check and run uses carries the error. The coefficients
//! are scene keys (`sprag_profile.form_error.0.cos_mm`), which `vvl tolerance` varies.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::geometry::{
    DEFAULT_FLANK_SEGMENTS, Facet, FacetError, Outline, OutlineError, Vec2, convex_hull, expand,
};

/// Most vertices a profile may have (a guard against runaway files).
pub const MAX_VERTICES: usize = 1_000_000;

/// Largest form-error coefficient accepted (mm): a ground cam's form is held to
/// micrometres, so a coefficient of a tenth of a millimetre is a unit slip (µm written
/// as mm), refused with its key.
pub const MAX_FORM_ERROR_MM: f64 = 0.1;

/// Most lobes of a form-error harmonic.
pub const MAX_FORM_ERROR_LOBES: u32 = 64;

/// One harmonic of a profile's form error (module docs): `δr = a·cos(nθ) + b·sin(nθ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormHarmonic {
    /// Lobes `n` (1: an eccentricity, 2: ovality, 3: tri-lobing, …).
    pub lobes: u32,
    /// Cosine coefficient `a` (m).
    pub cos: f64,
    /// Sine coefficient `b` (m).
    pub sin: f64,
}

/// The radial form error `Σ a·cos(nθ) + b·sin(nθ)` (m) at polar angle `theta` (rad).
pub fn form_error_at(harmonics: &[FormHarmonic], theta: f64) -> f64 {
    harmonics
        .iter()
        .map(|h| {
            let (s, c) = (f64::from(h.lobes) * theta).sin_cos();
            h.cos * c + h.sin * s
        })
        .sum()
}

/// `points` (m, about the actuator axis) each moved along its radius by the form error.
pub fn with_form_error(points: &[Vec2], harmonics: &[FormHarmonic]) -> Vec<Vec2> {
    points
        .iter()
        .map(|p| {
            let r = p.norm();
            if r == 0.0 {
                return *p;
            }
            *p * (1.0 + form_error_at(harmonics, p.y.atan2(p.x)) / r)
        })
        .collect()
}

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
    /// The form error carried by [`Profile::outline`] (module docs); empty: none.
    pub form_error: Vec<FormHarmonic>,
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
    #[serde(default)]
    form_error: Vec<RawHarmonic>,
}

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawHarmonic {
    lobes: u32,
    cos_mm: f64,
    sin_mm: f64,
}

fn form_error(file: &Path, raw: &[RawHarmonic]) -> Result<Vec<FormHarmonic>> {
    raw.iter()
        .enumerate()
        .map(|(i, h)| {
            if h.lobes == 0 || h.lobes > MAX_FORM_ERROR_LOBES {
                return Err(Error::input(
                    file,
                    format!("form_error[{i}].lobes"),
                    format!("{}; must be 1 to {MAX_FORM_ERROR_LOBES}", h.lobes),
                ));
            }
            for (key, v) in [("cos_mm", h.cos_mm), ("sin_mm", h.sin_mm)] {
                if !v.is_finite() || v.abs() > MAX_FORM_ERROR_MM {
                    return Err(Error::input(
                        file,
                        format!("form_error[{i}].{key}"),
                        format!(
                            "{} mm; a form error is micrometres: at most {MAX_FORM_ERROR_MM} mm either way (was it given in µm?)",
                            super::json::short_number(v)
                        ),
                    ));
                }
            }
            Ok(FormHarmonic {
                lobes: h.lobes,
                cos: h.cos_mm * 1e-3,
                sin: h.sin_mm * 1e-3,
            })
        })
        .collect()
}

/// The outline of `points` with the profile's form error, validated: the nominal
/// outline first (its errors name its points, or the facets for a generated one), then
/// the moved one (its errors name `form_error`).
fn outline_with_form_error(
    file: &Path,
    points: Vec<Vec2>,
    harmonics: &[FormHarmonic],
    nominal_key: &str,
) -> Result<Outline> {
    let nominal = Outline::new(&points, true).map_err(|e| {
        if nominal_key == "facets" {
            Error::input(
                file,
                "facets",
                format!("the outline generated from the facets is invalid: {e}"),
            )
        } else {
            outline_error(file, e, |i| format!("outline_mm[{i}]"))
        }
    })?;
    if harmonics.is_empty() {
        return Ok(nominal);
    }
    // A hollow the form error makes (on a flat facet, any harmonic bends the facet one
    // way or the other) is bridged by the flat retainer face: the outline is the
    // moved vertices' convex hull.
    Outline::new(&convex_hull(&with_form_error(&points, harmonics)), true).map_err(|e| {
        Error::input(
            file,
            "form_error",
            format!("the outline with its form error is invalid: {e}"),
        )
    })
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
            form_error: Vec::new(),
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
    let harmonics = form_error(file, &raw.form_error)?;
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
            let outline = outline_with_form_error(file, pts, &harmonics, "outline_mm")?;
            Ok(Profile {
                name: raw.name,
                description: raw.description,
                outline,
                form: ProfileForm::Outline,
                geometry,
                form_error: harmonics,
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
            let outline = outline_with_form_error(file, pts, &harmonics, "facets")?;
            Ok(Profile {
                name: raw.name,
                description: raw.description,
                outline,
                form: ProfileForm::Facets(fs),
                geometry,
                form_error: harmonics,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A regular 72-gon of radius 10 mm about the axis, with `extra` JSON keys.
    fn polygon(extra: &str) -> String {
        let pts: Vec<String> = (0..72)
            .map(|k| {
                let a = (k as f64 * 5.0).to_radians();
                format!("[{}, {}]", 10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        format!(
            r#"{{"name": "round", "outline_mm": [{}]{extra}}}"#,
            pts.join(", ")
        )
    }

    fn parse(text: &str) -> Result<Profile> {
        parse_profile_json(Path::new("p.json"), text)
    }

    #[test]
    fn the_form_error_moves_each_vertex_along_its_radius_by_the_harmonics() {
        let p = parse(&polygon(
            r#", "form_error": [{"lobes": 3, "cos_mm": 0.005, "sin_mm": -0.002}, {"lobes": 2, "cos_mm": 0.001, "sin_mm": 0.0}]"#,
        ))
        .unwrap();
        assert_eq!(p.form_error.len(), 2);
        for v in p.outline.vertices() {
            let th = v.y.atan2(v.x);
            let want = 5e-6 * (3.0 * th).cos() - 2e-6 * (3.0 * th).sin() + 1e-6 * (2.0 * th).cos();
            assert!(
                (v.norm() - 10e-3 - want).abs() < 1e-12,
                "at {:.1}°: {} vs {}",
                th.to_degrees(),
                v.norm() - 10e-3,
                want
            );
        }
        // 36 lobes of 0.09 mm on 5° vertices: every other vertex falls into a hollow,
        // which the flat retainer bridges: the outline is the 36 outer vertices.
        let bridged = parse(&polygon(
            r#", "form_error": [{"lobes": 36, "cos_mm": 0.09, "sin_mm": 0.0}]"#,
        ))
        .unwrap();
        assert_eq!(bridged.outline.vertices().len(), 36);
        assert!(
            bridged
                .outline
                .vertices()
                .iter()
                .all(|v| (v.norm() - 10.09e-3).abs() < 1e-12)
        );
        // Without one the outline is the nominal.
        let nominal = parse(&polygon("")).unwrap();
        assert!(nominal.form_error.is_empty());
        assert!(
            nominal
                .outline
                .vertices()
                .iter()
                .all(|v| (v.norm() - 10e-3).abs() < 1e-12)
        );
    }

    #[test]
    fn a_bad_form_error_is_refused_with_its_key() {
        let cases = [
            (
                r#"{"lobes": 0, "cos_mm": 0.001, "sin_mm": 0}"#,
                "form_error[0].lobes",
            ),
            // 5 µm written as mm.
            (
                r#"{"lobes": 3, "cos_mm": 5, "sin_mm": 0}"#,
                "form_error[0].cos_mm",
            ),
            (
                r#"{"lobes": 3, "cos_mm": 0, "sin_mm": -0.2}"#,
                "form_error[0].sin_mm",
            ),
        ];
        for (h, key) in cases {
            let e = parse(&polygon(&format!(r#", "form_error": [{h}]"#)))
                .expect_err(h)
                .to_string();
            assert!(e.contains(key), "{h}: {e}");
        }
        let e = parse(&polygon(
            r#", "form_error": [{"lobes": 3, "cos": 0.001, "sin_mm": 0}]"#,
        ))
        .expect_err("unknown key")
        .to_string();
        assert!(e.contains("cos"), "{e}");
    }
}
