//! `vvl expand PROFILE`: write a profile's validated outline as a vertex list.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use vvl::record::write_atomic;
use vvl::scene::load_profile;

use super::EXIT_OK;

/// Arguments of `vvl expand`.
#[derive(Debug, Args)]
pub struct ExpandArgs {
    /// Sprag cam profile (JSON or CSV).
    profile: PathBuf,
    /// Output file: `.csv` writes `x_mm,y_mm` rows, anything else JSON with `outline_mm`.
    /// Without it, JSON goes to stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

pub fn run(a: ExpandArgs) -> anyhow::Result<u8> {
    super::checked_outputs(
        &super::run::outputs(&[("--out", &a.out)]),
        std::slice::from_ref(&a.profile),
        false,
    )?;
    let profile = load_profile(&a.profile)?;
    let pts: Vec<[f64; 2]> = profile
        .outline
        .vertices()
        .iter()
        .map(|v| [v.x * 1e3, v.y * 1e3])
        .collect();
    let csv = a
        .out
        .as_ref()
        .is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")));
    let text = if csv {
        let mut s = String::from("x_mm,y_mm\n");
        for p in &pts {
            writeln!(s, "{:?},{:?}", p[0], p[1])?;
        }
        s
    } else {
        let v = serde_json::json!({
            "name": profile.name,
            "description": format!("outline expanded from {} ({} vertices, counter-clockwise)", a.profile.display(), pts.len()),
            "outline_mm": pts,
        });
        serde_json::to_string_pretty(&v)? + "\n"
    };
    let _writing = super::write_phase();
    match &a.out {
        Some(path) => write_atomic(path, text.as_bytes())?,
        None => out!("{text}"),
    }
    Ok(EXIT_OK)
}
