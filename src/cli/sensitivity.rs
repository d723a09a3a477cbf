//! `vvl sensitivity SCENE`.

use std::path::PathBuf;

use clap::Args;

use vvl::record::write_atomic;
use vvl::scene::load_scene;
use vvl::sensitivity::{markdown, one_at_a_time};
use vvl::study::default_threads;

use super::progress::StudyBar;
use super::{EXIT_FAILED, EXIT_OK};

/// Arguments of `vvl sensitivity`.
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// Scene file (JSON); its assumptions name the parameters varied.
    scene: PathBuf,
    /// Override a scene value: `dotted.key=value`; repeatable (e.g. `load.model="table"`
    /// for the fast table load model).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Relative change of each parameter, both ways.
    #[arg(long, default_value_t = 0.2)]
    delta: f64,
    /// Supply pressures (MPa), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.1, 0.2])]
    pressure_mpa: Vec<f64>,
    /// Threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Write the table (Markdown) to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(a: SensitivityArgs) -> anyhow::Result<u8> {
    if !(a.delta > 0.0 && a.delta < 1.0) {
        anyhow::bail!(vvl::Error::Param(format!(
            "--delta {}: must lie between 0 and 1",
            a.delta
        )));
    }
    let scene = load_scene(&a.scene, &a.sets)?;
    super::checked_outputs(
        &super::run::outputs(&[("--out", &a.out)]),
        &scene.inputs,
        false,
    )?;
    let threads = a.threads.unwrap_or_else(default_threads);
    let bar = StudyBar::new("sensitivity", a.quiet);
    let rows = one_at_a_time(
        &a.scene,
        &a.sets,
        a.delta,
        &a.pressure_mpa,
        threads,
        &|k, n| bar.set(k, n),
    )?;
    bar.finish();
    let text = markdown(&rows, a.delta);
    let _writing = super::write_phase();
    match &a.out {
        Some(p) => write_atomic(p, text.as_bytes())?,
        None => outln!("{text}"),
    }
    // Exit 1 when a neighbour of the reference loses a single step.
    let lost = rows.iter().any(|r| {
        !r.outcome.all_reached() && !matches!(r.outcome, vvl::sensitivity::Outcome::Invalid(_))
    });
    Ok(if lost { EXIT_FAILED } else { EXIT_OK })
}
