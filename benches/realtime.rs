//! Real-time factor of the reference mechanism with the contact load, what friction
//! costs, and what the quiet step saves.
//!
//! `cargo bench --bench realtime` runs `scenes/reference.json` for 1 s of simulated time
//! (the low → middle switch and its valve events) at the scene's mechanical step (the
//! step the accuracy tests use) on one core, three times, and prints the best
//! real-time factor (simulated seconds per wall second), the wall time by phase
//! (the coupled step's named phases), the cost of the
//! recording (an .rrd of every row, to a temporary file), the same run with every
//! friction coefficient set to 0 (friction adds a tangential row per contact point to
//! the solver: the ratio is its cost), the same run with the fine step throughout (no
//! quiet step), and the table-load run of the same scene for comparison.

use std::time::Instant;

use vvl::coupling::PhaseSeconds;
use vvl::run::{run_scene, summarise_scene};
use vvl::scene::load_scene;

/// The best of three runs of `scene`: wall time (s), its phases, and the last output.
fn best_of_three(scene: &vvl::scene::Scene) -> (f64, PhaseSeconds, vvl::coupling::RunOutput) {
    let mut best: Option<(f64, PhaseSeconds)> = None;
    let mut last = None;
    for _ in 0..3 {
        let t = Instant::now();
        let out = run_scene(scene, &mut |_| true).expect("run");
        let wall = t.elapsed().as_secs_f64();
        let phases = out.phase_seconds.unwrap_or_default();
        if best.is_none_or(|b| wall < b.0) {
            best = Some((wall, phases));
        }
        last = Some(out);
    }
    let (wall, p) = best.expect("ran");
    (wall, p, last.expect("ran"))
}

fn main() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/reference.json");
    let t_sim = 1.0;
    let scene = load_scene(&path, &[format!("sim.t_end_s={t_sim}")]).expect("scene");
    let steps = (t_sim / scene.mechanism.rig.dt).round();
    let (wall, p, out) = best_of_three(&scene);
    let mut frictionless = vec![format!("sim.t_end_s={t_sim}")];
    frictionless.extend(
        vvl::mechanism::Pair::ALL
            .iter()
            .map(|p| format!("mechanism.friction.{p}=0"))
            .chain(["mechanism.friction.slide_guide=0".to_string()]),
    );
    let (wall_free, _, _) = best_of_three(&load_scene(&path, &frictionless).expect("scene"));
    let fine_throughout = load_scene(
        &path,
        &[
            format!("sim.t_end_s={t_sim}"),
            format!("mechanism.quiet_step_s={}", scene.mechanism.rig.dt),
        ],
    )
    .expect("scene");
    let (wall_fine, _, _) = best_of_three(&fine_throughout);
    let summary = summarise_scene(&scene, &out);
    let dir = tempfile::tempdir().expect("tempdir");
    let rrd = dir.path().join("bench.rrd");
    let t = Instant::now();
    vvl::record::record_run_file(&rrd, &scene, &out, &summary).expect("record");
    let rec = t.elapsed().as_secs_f64();
    let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
    let table = load_scene(
        &path,
        &[format!("sim.t_end_s={t_sim}"), "load.model=table".into()],
    )
    .expect("scene");
    let t = Instant::now();
    run_scene(&table, &mut |_| true).expect("table run");
    let wall_table = t.elapsed().as_secs_f64();
    println!(
        "contact load, {t_sim} s simulated in {wall:.3} s wall: real-time factor {:.3} ({:.1} µs per mechanical step, {steps} steps)",
        t_sim / wall,
        wall / steps * 1e6
    );
    for (name, v) in p.named() {
        println!("  {name:<38} {v:7.3} s  {:5.1} %", 100.0 * v / wall);
    }
    println!(
        "  recording every row: {rec:.3} s ({:.1} % of the run), {:.2} MB per simulated second",
        100.0 * rec / wall,
        size as f64 / 1e6 / t_sim
    );
    println!(
        "without friction (every μ = 0): {wall_free:.3} s wall; friction costs {:+.1} % of the run's wall time",
        100.0 * (wall / wall_free - 1.0)
    );
    println!(
        "the fine step throughout (no quiet step): {wall_fine:.3} s wall, real-time factor {:.3}; the quiet step saves {:.1} %",
        t_sim / wall_fine,
        100.0 * (1.0 - wall / wall_fine)
    );
    println!(
        "table load, same scene: {wall_table:.3} s wall, real-time factor {:.1}",
        t_sim / wall_table
    );
}
