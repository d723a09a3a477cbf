//! `vvl map SCENE`.

use std::path::PathBuf;

use clap::Args;

use vvl::map::operating_map;
use vvl::record::heatmap::draw;
use vvl::record::write_atomic;
use vvl::scene::load_scene;
use vvl::study::default_threads;
use vvl::sweep::Axis;

use super::EXIT_OK;
use super::progress::StudyBar;

/// Arguments of `vvl map`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// Scene file (JSON; docs/files.md).
    scene: PathBuf,
    /// Override a scene value for every run: `dotted.key=value`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Supply pressures (MPa gauge): `LO..HI:N` or `v1,v2,…`.
    #[arg(long, default_value = "0.1..0.3:5", value_name = "VALUES")]
    pressure_mpa: String,
    /// Engine speeds (rpm): `LO..HI:N` or `v1,v2,…`.
    #[arg(long, default_value = "1000..6000:6", value_name = "VALUES")]
    rpm: String,
    /// Oil temperatures (°C), `LO..HI:N` or `v1,v2,…`: a row of panels each (default:
    /// the scene's).
    #[arg(long, value_name = "VALUES")]
    temperature_c: Option<String>,
    /// The map as CSV (atomically).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// The heat maps as a PNG (atomically).
    #[arg(long, value_name = "FILE")]
    png: Option<PathBuf>,
    /// The heat maps as images in a Rerun recording.
    #[arg(long, value_name = "FILE")]
    rrd: Option<PathBuf>,
    /// Threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(a: MapArgs) -> anyhow::Result<u8> {
    let axis = |key: &str, v: &str| Axis::parse(&format!("{key}={v}"));
    let pressure = axis("hydraulics.supply_pressure_mpa_g", &a.pressure_mpa)?;
    let speed = axis("engine.crank_speed_rpm", &a.rpm)?;
    let temperature = a
        .temperature_c
        .as_deref()
        .map(|t| axis("hydraulics.oil_temperature_c", t))
        .transpose()?;
    let scene = load_scene(&a.scene, &a.sets)?;
    super::checked_outputs(
        &super::run::outputs(&[
            ("--out", &Some(a.out.clone())),
            ("--png", &a.png),
            ("--rrd", &a.rrd),
        ]),
        &scene.inputs,
        false,
    )?;
    let threads = a.threads.unwrap_or_else(default_threads);
    let bar = StudyBar::new("map", a.quiet);
    let map = operating_map(
        &a.scene,
        &a.sets,
        &pressure,
        &speed,
        temperature.as_ref(),
        threads,
        &|k, n| bar.set(k, n),
    )?;
    bar.finish();
    // A row of panels per oil temperature, a panel per switch.
    let picture = draw(&map.heat_map(&scene.setup.name), map.switches.len().max(1));
    let _writing = super::write_phase();
    write_atomic(&a.out, map.csv().as_bytes())?;
    if let Some(p) = &a.png {
        write_atomic(p, &picture.png()?)?;
    }
    if let Some(p) = &a.rrd {
        let (rec, staged) = vvl::record::open_recording("vvl_map", "map", p)?;
        let image =
            rerun::Image::from_rgb24(picture.rgb(), [picture.width as u32, picture.height as u32]);
        rec.log_static("map/heat_map", &image)
            .map_err(|e| vvl::Error::Record {
                path: p.clone(),
                message: e.to_string(),
            })?;
        let text = vvl::record::json_text(&map)?;
        rec.log_static(
            "map/points",
            &rerun::TextDocument::from_markdown(format!("```json\n{text}\n```")),
        )
        .map_err(|e| vvl::Error::Record {
            path: p.clone(),
            message: e.to_string(),
        })?;
        vvl::record::finish_recording(rec, staged)?;
    }
    let failed = map
        .points
        .iter()
        .filter(|p| p.responses.iter().any(Option::is_none))
        .count();
    outln!(
        "{}: {} points, {failed} with a switch not reached; {}",
        scene.setup.name,
        map.points.len(),
        a.out.display()
    );
    Ok(EXIT_OK)
}
