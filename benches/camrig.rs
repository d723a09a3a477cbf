//! The cam–tappet measurement rig (`vvl::mechanism::cam_tappet::CamRig`: 15 mm base
//! circle, 8 mm cycloidal lift, 1000 rpm, 50 g tappet, 30 N/mm + 200 N) in rapier at
//! several step lengths and lobe vertex counts: the largest lift error, the 0.5 ms
//! filtered contact force's RMS error and the wall time per simulated second, against
//! the analytic cam law; and the cheapest setting that holds 5 µm and 1 %.
//!
//! ```text
//! cargo bench --bench camrig                      # the table
//! cargo bench --bench camrig -- --json            # one JSON object per setting
//! cargo bench --bench camrig -- --dump-rig N FILE # the rig for a peer (tools/camrig_mujoco.py)
//! ```
//!
//! `--dump-rig` writes the lobe with N vertices (cam frame, m), the rig's parameters and
//! the analytic lift and contact force every microsecond over one revolution, so that
//! another engine simulates the same polygon against the same reference.

use std::io::Write;

use vvl::mechanism::RigSettings;
use vvl::mechanism::cam_tappet::{CamRig, analytic, analytic_motion};

/// Step lengths tried (s).
const STEPS_S: [f64; 4] = [2e-4, 1e-4, 5e-5, 2.5e-5];
/// Lobe vertex counts tried.
const VERTICES: [usize; 4] = [901, 1801, 3607, 7201];
/// The accuracy a setting must hold: lift (m) and relative force RMS error.
const LIFT_GOAL_M: f64 = 5e-6;
const FORCE_GOAL: f64 = 0.01;
/// Grid of the dumped analytic reference (s).
const REFERENCE_STEP_S: f64 = 1e-6;

fn dump(vertices: usize, path: &str) -> Result<(), String> {
    let rig = CamRig::reference();
    let outline = rig.outline(vertices).map_err(|e| e.to_string())?;
    let n = (rig.revolution_s() / REFERENCE_STEP_S).round() as usize;
    let (mut lift, mut force) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    for k in 0..=n {
        let (l, f) = analytic(
            &rig.table,
            rig.omega,
            rig.spring,
            k as f64 * REFERENCE_STEP_S,
        );
        lift.push(l);
        force.push(f);
    }
    let (x0, v0) = analytic_motion(&rig.table, rig.omega, 0.0);
    let json = serde_json::json!({
        "description": "cam-tappet rig: the lobe turns counter-clockwise about the origin at omega from angle 0; the tappet's flat face (normal +y) sits at y = -(base_radius + lift), pushed up by preload + rate * lift",
        "vertices": vertices,
        "outline_m": outline.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        "base_radius_m": rig.base_radius,
        "omega_rad_s": rig.omega,
        "tappet_mass_kg": rig.spring.mass_kg,
        "spring_rate_n_per_m": rig.spring.rate_n_m,
        "spring_preload_n": rig.spring.preload_n,
        "initial_lift_m": x0,
        "initial_lift_speed_m_s": v0,
        "revolution_s": rig.revolution_s(),
        "force_filter_s": vvl::mechanism::cam_tappet::FORCE_FILTER_S,
        "reference_step_s": REFERENCE_STEP_S,
        "reference_lift_m": lift,
        "reference_force_n": force,
    });
    std::fs::write(path, json.to_string()).map_err(|e| format!("{path}: {e}"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--dump-rig") {
        let (Some(n), Some(path)) = (args.get(i + 1), args.get(i + 2)) else {
            eprintln!("usage: camrig --dump-rig VERTICES FILE");
            std::process::exit(2);
        };
        let Ok(n) = n.parse::<usize>() else {
            eprintln!("camrig: VERTICES must be a whole number, got {n:?}");
            std::process::exit(2);
        };
        if let Err(e) = dump(n, path) {
            eprintln!("camrig: {e}");
            std::process::exit(1);
        }
        return;
    }
    let json = args.iter().any(|a| a == "--json");
    let rig = CamRig::reference();
    let mut rows = Vec::new();
    for &dt in &STEPS_S {
        for &vertices in &VERTICES {
            let settings = RigSettings {
                dt,
                ..RigSettings::default()
            };
            // Best of three for the wall time; the errors are the same each time.
            let mut best: Option<vvl::mechanism::cam_tappet::RigMeasurement> = None;
            for _ in 0..3 {
                let Some(m) = rig.measure(vertices, settings) else {
                    break;
                };
                if best.is_none_or(|b| m.wall_per_sim_s < b.wall_per_sim_s) {
                    best = Some(m);
                }
            }
            let Some(m) = best else {
                eprintln!("camrig: rapier refused the {vertices}-vertex lobe");
                continue;
            };
            let ok = m.max_lift_error_m <= LIFT_GOAL_M && m.force_rms_error <= FORCE_GOAL;
            rows.push((dt, vertices, m, ok));
            if json {
                println!(
                    "{}",
                    serde_json::json!({
                        "engine": "vvl (rapier2d-f64)",
                        "step_s": dt,
                        "vertices": vertices,
                        "max_lift_error_um": m.max_lift_error_m * 1e6,
                        "force_rms_error_percent": m.force_rms_error * 100.0,
                        "wall_s_per_simulated_s": m.wall_per_sim_s,
                        "meets_goal": ok,
                    })
                );
                let _ = std::io::stdout().flush();
            }
        }
    }
    if json {
        return;
    }
    println!(
        "cam rig in rapier ({} N/mm, {} N, {} g, {:.0} rpm), one revolution; goal {} µm / {} %",
        rig.spring.rate_n_m / 1e3,
        rig.spring.preload_n,
        rig.spring.mass_kg * 1e3,
        rig.omega * 60.0 / std::f64::consts::TAU,
        LIFT_GOAL_M * 1e6,
        FORCE_GOAL * 100.0
    );
    println!(
        "| step (s) | vertices | max lift error (µm) | force RMS error (%) | wall per simulated s (s) | goal |"
    );
    println!("|---|---|---|---|---|---|");
    for (dt, v, m, ok) in &rows {
        println!(
            "| {dt:e} | {v} | {:.2} | {:.3} | {:.4} | {} |",
            m.max_lift_error_m * 1e6,
            m.force_rms_error * 100.0,
            m.wall_per_sim_s,
            if *ok { "yes" } else { "no" }
        );
    }
    match rows
        .iter()
        .filter(|r| r.3)
        .min_by(|a, b| a.2.wall_per_sim_s.total_cmp(&b.2.wall_per_sim_s))
    {
        Some((dt, v, m, _)) => println!(
            "cheapest setting that meets the goal: step {dt:e} s, {v} vertices, {:.4} s wall per simulated s",
            m.wall_per_sim_s
        ),
        None => println!("no setting tried meets the goal"),
    }
}
