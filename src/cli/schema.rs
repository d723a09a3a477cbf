//! `vvl schema scene|profile`: the JSON Schema of scene or profile files, generated
//! from the parser's types, for editors that complete and check JSON (VS Code's
//! `json.schemas` setting).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use vvl::record::write_atomic;

use super::EXIT_OK;

/// Which file kind.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Kind {
    /// Scene files (`scenes/*.json`).
    Scene,
    /// Sprag cam profiles in JSON (`profiles/*.json`).
    Profile,
}

/// Arguments of `vvl schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// The file kind.
    kind: Kind,
    /// Write the schema to FILE (default: stdout).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

pub fn run(a: SchemaArgs) -> anyhow::Result<u8> {
    super::checked_outputs(&super::run::outputs(&[("--out", &a.out)]), &[], false)?;
    let schema = match a.kind {
        Kind::Scene => vvl::scene::scene_schema(),
        Kind::Profile => vvl::scene::profile_schema(),
    };
    let text = serde_json::to_string_pretty(&schema)? + "\n";
    let _writing = super::write_phase();
    match &a.out {
        Some(p) => write_atomic(p, text.as_bytes())?,
        None => out!("{text}"),
    }
    Ok(EXIT_OK)
}
