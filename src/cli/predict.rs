//! `vvl predict SCENE`.

use std::path::PathBuf;

use clap::Args;

use vvl::predict::{csv, markdown, predict};
use vvl::record::write_atomic;
use vvl::scene::load_scene;
use vvl::study::default_threads;

use super::EXIT_OK;
use super::progress::StudyBar;

/// Arguments of `vvl predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Scene file (JSON); each prediction changes one of its conditions.
    scene: PathBuf,
    /// Override a scene value: `dotted.key=value`; repeatable (e.g. `load.model="table"`
    /// for the fast table load model).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Write the tables (Markdown) to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also write every point as CSV (one row per point and single step) to FILE.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(a: PredictArgs) -> anyhow::Result<u8> {
    let scene = load_scene(&a.scene, &a.sets)?;
    let dests = super::checked_outputs(
        &super::run::outputs(&[("--out", &a.out), ("--csv", &a.csv)]),
        &scene.inputs,
        false,
    )?;
    let bar = StudyBar::new("predictions", a.quiet);
    let points = predict(
        &a.scene,
        &a.sets,
        a.threads.unwrap_or_else(default_threads),
        &|k, n| bar.set(k, n),
    )?;
    bar.finish();
    let text = markdown(&points);
    // Both outputs from this run, even with another run writing the same ones.
    let _writing = super::write_phase();
    let _lock = vvl::record::lock_outputs(&dests)?;
    if let Some(p) = &a.csv {
        write_atomic(p, csv(&points).as_bytes())?;
    }
    match &a.out {
        Some(p) => write_atomic(p, text.as_bytes())?,
        None => outln!("{text}"),
    }
    Ok(EXIT_OK)
}
