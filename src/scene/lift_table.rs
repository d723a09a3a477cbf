//! Lift table files: a cam lobe's lift against cam angle, or the intermediate
//! cam's output contour lift against lever angle, as valve-train engineers exchange them.
//!
//! * CSV: rows `angle_deg,lift_mm` with an optional header that must be exactly
//!   `<angle>_deg,lift_mm` (`cam_deg` for a lobe, `lever_deg` for an output contour),
//!   blank lines and `#` comments ignored; the name is the file stem;
//! * JSON: `{"name", "description"?, "rows_deg_mm": [[angle_deg, lift_mm], …]}`.
//!
//! Angles increase and span less than one revolution; lifts are finite and ≥ 0. The
//! table is interpolated by a periodic C² cubic spline ([`LiftTable`]).

use std::path::Path;

use serde::Deserialize;

use super::profile::parse_two_columns;
use crate::error::{Error, Result};
use crate::mechanism::{LiftTable, LobeError};

#[derive(Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawTable {
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    rows_deg_mm: Vec<[f64; 2]>,
}

/// Loads a lift table; `angle` is the CSV header's angle column (`cam_deg` or
/// `lever_deg`).
pub fn load_lift_table(path: &Path, angle: &str) -> Result<LiftTable> {
    let text = super::json::read_input(path)?;
    parse_lift_table(path, &text, angle)
}

/// Parses the text of a lift table file (`path` decides the format by its extension and
/// names the file in messages).
pub fn parse_lift_table(path: &Path, text: &str, angle: &str) -> Result<LiftTable> {
    let (name, rows, location): (String, Vec<[f64; 2]>, Vec<String>) = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        let rows = parse_two_columns(
            path,
            text,
            [angle, "lift_mm"],
            "angles in degrees, lifts in millimetres",
        )?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let loc = rows.iter().map(|r| format!("line {}", r.1)).collect();
        (name, rows.into_iter().map(|r| r.0).collect(), loc)
    } else {
        let raw: RawTable = super::json::parse(path, text)?;
        if raw.name.trim().is_empty() {
            return Err(Error::input(path, "name", "must not be empty"));
        }
        let loc = (0..raw.rows_deg_mm.len())
            .map(|i| format!("rows_deg_mm[{i}]"))
            .collect();
        (raw.name, raw.rows_deg_mm, loc)
    };
    let whole = if location.is_empty() {
        "(table)".to_string()
    } else {
        "rows".to_string()
    };
    for (i, r) in rows.iter().enumerate() {
        if !r[0].is_finite() || !r[1].is_finite() {
            return Err(Error::input(path, &location[i], "not a finite number"));
        }
        if r[1] < 0.0 {
            return Err(Error::input(
                path,
                &location[i],
                format!("lift {} mm is negative", super::json::short_number(r[1])),
            ));
        }
        if i > 0 && !(r[0] > rows[i - 1][0]) {
            return Err(Error::input(
                path,
                &location[i],
                format!(
                    "angle {}° does not increase (previous row {}°)",
                    r[0],
                    rows[i - 1][0]
                ),
            ));
        }
    }
    if let (Some(first), Some(last)) = (rows.first(), rows.last())
        && last[0] - first[0] >= 360.0
    {
        return Err(Error::input(
            path,
            location.last().cloned().unwrap_or(whole),
            format!(
                "the angles span {}° … {}°: a table covers less than one revolution (the spline closes it periodically)",
                first[0], last[0]
            ),
        ));
    }
    LiftTable::new(
        &name,
        rows.iter().map(|r| r[0].to_radians()).collect(),
        rows.iter().map(|r| r[1] * 1e-3).collect(),
    )
    .map_err(|e: LobeError| Error::input(path, "rows", e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("vvl-lift-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn csv_and_json_tables_load_and_interpolate() {
        let mut csv = String::from("# a lobe\ncam_deg,lift_mm\n");
        let mut rows = Vec::new();
        for k in 0..36 {
            let a = k as f64 * 10.0;
            let l = 2.0 + (a.to_radians()).cos();
            csv.push_str(&format!("{a},{l}\n"));
            rows.push([a, l]);
        }
        let t = load_lift_table(&write("lobe.csv", &csv), "cam_deg").unwrap();
        assert_eq!(t.name, "lobe");
        let (l, _, _) = t.eval(35f64.to_radians());
        assert!(
            (l - (2.0 + 35f64.to_radians().cos()) * 1e-3).abs() < 1e-7,
            "{l}"
        );
        let json = serde_json::json!({"name": "j", "rows_deg_mm": rows}).to_string();
        let j = load_lift_table(&write("lobe.json", &json), "cam_deg").unwrap();
        // serde_json's default float parsing may differ from Rust's in the last bit.
        let (a, b) = (j.eval(1.0), t.eval(1.0));
        assert!(
            (a.0 - b.0).abs() < 1e-15 && (a.2 - b.2).abs() < 1e-12,
            "{a:?} vs {b:?}"
        );
    }

    #[test]
    fn bad_tables_name_the_line_or_key() {
        let e = load_lift_table(&write("a.csv", "lever_deg,lift_in\n0,1\n"), "lever_deg")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 1") && e.contains("lever_deg,lift_mm"),
            "{e}"
        );
        let e = load_lift_table(&write("b.csv", "0,1\n10,2\n5,1\n"), "cam_deg")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("does not increase"),
            "{e}"
        );
        let e = load_lift_table(&write("c.csv", "0,1\n10,-2\n20,1\n"), "cam_deg")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("negative"), "{e}");
        let e = load_lift_table(&write("d.csv", "0,1\n180,2\n360,1\n"), "cam_deg")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("one revolution"), "{e}");
        let e = load_lift_table(
            &write("e.json", r#"{"name":"x","rows_deg_mm":[[0,1],[10,"a"]]}"#),
            "cam_deg",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("rows_deg_mm"), "{e}");
        let e = load_lift_table(
            &write("f.json", r#"{"name":"x","rows":[[0,1]]}"#),
            "cam_deg",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("rows"), "{e}");
    }
}
