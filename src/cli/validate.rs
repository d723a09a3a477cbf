//! `vvl validate PROFILE [--scene SCENE]`.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;

use vvl::record::write_atomic;
use vvl::scene::load_profile;
use vvl::study::default_threads;
use vvl::validate::validate;

use super::{EXIT_FAILED, EXIT_OK};

/// Arguments of `vvl validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Sprag cam profile (JSON or CSV outline; docs/files.md).
    profile: PathBuf,
    /// The mechanism to validate it in: its geometry and port C dead band for the check,
    /// its schedule and load model for the switching and tolerance criteria (the
    /// profile replaces the scene's `sprag_profile`). Without it only the geometry is
    /// checked (with the profile's own `geometry`) and the verdict is FAIL: the
    /// dynamic criteria are not evaluated.
    #[arg(long, value_name = "SCENE")]
    scene: Option<PathBuf>,
    /// Monte Carlo samples of the tolerance criterion (0: none).
    #[arg(long, default_value_t = 8)]
    samples: usize,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Write the report as JSON to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write the report as a Markdown page to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    markdown: Option<PathBuf>,
    /// Print the JSON report on stdout instead of the Markdown page.
    #[arg(long)]
    json: bool,
}

pub fn run(a: ValidateArgs) -> anyhow::Result<u8> {
    let profile = load_profile(&a.profile)?;
    // The check's geometry: the scene's, else the profile's own, else the defaults.
    let mut params = super::check::default_params(&profile);
    if let Some(path) = &a.scene {
        super::check::scene_geometry(&mut params, path)?;
    }
    params.validate().map_err(vvl::Error::from)?;
    let mut inputs = vec![a.profile.clone()];
    inputs.extend(a.scene.clone());
    super::checked_outputs(
        &super::run::outputs(&[("--out", &a.out), ("--markdown", &a.markdown)]),
        &inputs,
        a.json,
    )?;
    let threads = a.threads.unwrap_or_else(default_threads);
    let report = validate(
        &profile,
        &a.profile,
        &params,
        a.scene.as_deref(),
        a.samples,
        a.seed,
        threads,
    )?;
    let json = vvl::record::json_text(&report).context("serialising the report")?;
    let md = report.markdown();
    let _writing = super::write_phase();
    if let Some(p) = &a.out {
        write_atomic(p, json.as_bytes())?;
    }
    if let Some(p) = &a.markdown {
        write_atomic(p, md.as_bytes())?;
    }
    if a.json {
        out!("{json}");
    } else {
        outln!("{md}");
    }
    Ok(if report.pass { EXIT_OK } else { EXIT_FAILED })
}
