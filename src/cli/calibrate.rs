//! `vvl calibrate SCENE`.

use std::path::PathBuf;

use clap::Args;

use vvl::calibrate::{Parameters, calibrate, table};
use vvl::record::write_atomic;
use vvl::scene::load_scene;

use super::{EXIT_FAILED, EXIT_OK};

/// Arguments of `vvl calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Scene file (JSON); its calibration parameters are the starting values' keys.
    scene: PathBuf,
    /// Override a scene value: `dotted.key=value`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Write the table (Markdown) to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also check that the scene holds the calibrated values: exit 1 if not.
    #[arg(long)]
    check: bool,
}

pub fn run(a: CalibrateArgs) -> anyhow::Result<u8> {
    let scene = load_scene(&a.scene, &a.sets)?;
    super::checked_outputs(
        &super::run::outputs(&[("--out", &a.out)]),
        &scene.inputs,
        false,
    )?;
    let cal = calibrate(&a.scene, &a.sets)?;
    let text = table(&cal);
    let _writing = super::write_phase();
    match &a.out {
        Some(p) => write_atomic(p, text.as_bytes())?,
        None => outln!("{text}"),
    }
    if a.check {
        let have = Parameters::of_scene(&scene);
        let want = cal.result.parameters;
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs().max(1.0);
        if !(close(have.clearance_um, want.clearance_um)
            && close(have.supply_orifice_mm, want.supply_orifice_mm)
            && close(have.port_c_mm, want.port_c_mm)
            && close(have.retainer_preload_n, want.retainer_preload_n))
        {
            eprintln!(
                "the scene's calibration parameters {have:?} differ from the calibrated {want:?}"
            );
            return Ok(EXIT_FAILED);
        }
    }
    Ok(EXIT_OK)
}
