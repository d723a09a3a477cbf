//! The Rerun recording of a stand-alone `vvl run` (table load), on the `sim_time`
//! (seconds) and `step` (output row) timelines.
//!
//! | path | what |
//! |---|---|
//! | `mechanism/sprag_cam/outline` | LineStrips2D in the cam frame, static |
//! | `mechanism/sprag_cam` | Transform3D, rotation θ about z, each row |
//! | `mechanism/retainer/face` | LineStrips2D: the face `p·s = h(θ)` |
//! | `contacts/retainer_sprag/points`, `self_lock/patch` | Points2D: the contact set |
//! | `self_lock/foot` | Points2D: `h·s` |
//! | `self_lock/locked`, `self_lock/margin_mm` | Scalars |
//! | `plots/swing_deg`, `plots/pivot_mm`, `plots/valve_lift_mm` | Scalars |
//! | `plots/pressure_mpa/{a1,a2,b1,b2}` | Scalars |
//! | `plots/torque_nm/{drive,load_geometric}` | Scalars (the table load is geometric) |
//! | `plots/flow_lpm/{A,B,C,leak}` | Scalars |
//! | `plots/valve_mode` | Scalars: spool position (−1 high, 0 middle, +1 low) |
//! | `events` | TextLog: mode commands, check valve, lock reached, cavitation |
//!
//! The table load model has no mechanism bodies, so only the sprag cam and the retainer
//! face are drawn; the contact geometry is that of the profile check at the current θ.

use std::path::Path;

use rerun::{
    Angle, LineStrips2D, Points2D, RecordingStream, RotationAxisAngle, Scalars, TextLog,
    Transform3D,
};

use super::{finish_recording, open_recording};
use crate::coupling::{RunOutput, Summary};
use crate::error::{Error, Result};
use crate::geometry::{Contact, Vec2, unit};
use crate::scene::Scene;

/// Name of the time timeline (seconds).
pub const SIM_TIME: &str = "sim_time";
/// Name of the output row timeline.
pub const STEP: &str = "step";

fn mm(p: Vec2) -> [f32; 2] {
    [(p.x * 1e3) as f32, (p.y * 1e3) as f32]
}

fn rotate(p: Vec2, a: f64) -> Vec2 {
    let (s, c) = a.sin_cos();
    Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// Writes the recording of a run to `path` (staged, then renamed into place).
pub fn record_run_file(
    path: &Path,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
) -> Result<()> {
    let (rec, staged) = open_recording("vvl_run", &format!("run-{}", scene.setup.name), path)?;
    record_run(&rec, scene, out, summary).map_err(|e| Error::Record {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    finish_recording(rec, staged)
}

/// Logs a run to `rec`.
pub fn record_run(
    rec: &RecordingStream,
    scene: &Scene,
    out: &RunOutput,
    _summary: &Summary,
) -> std::result::Result<(), rerun::RecordingStreamError> {
    let chk = &scene.check;
    let mut strip: Vec<[f32; 2]> = scene
        .profile
        .outline
        .vertices()
        .iter()
        .map(|&v| mm(v))
        .collect();
    if let Some(&first) = strip.first() {
        strip.push(first);
    }
    rec.log_static("mechanism/sprag_cam/outline", &LineStrips2D::new([strip]))?;
    let shift = chk.params.shift;
    let s = unit(shift);
    let t = Vec2::new(-s.y, s.x);
    let corners = chk.map.corners();
    let mut events = out.events.iter().peekable();
    for (k, x) in out.samples.iter().enumerate() {
        rec.set_duration_secs(SIM_TIME, x.t);
        rec.set_time_sequence(STEP, k as i64);
        let q = chk.map.query(shift - x.theta);
        rec.log(
            "mechanism/sprag_cam",
            &Transform3D::from_rotation(RotationAxisAngle::new(
                [0.0, 0.0, 1.0],
                Angle::from_radians(x.theta as f32),
            )),
        )?;
        let foot = s * q.h;
        let half = super::FACE_HALF_LENGTH_MM * 1e-3;
        rec.log(
            "mechanism/retainer/face",
            &LineStrips2D::new([[mm(foot - t * half), mm(foot + t * half)]]),
        )?;
        let patch: Vec<[f32; 2]> = match q.contact {
            Contact::Vertex(i) => vec![mm(rotate(corners[i], x.theta))],
            Contact::Facet(e) => vec![
                mm(rotate(corners[e], x.theta)),
                mm(rotate(corners[(e + 1) % corners.len()], x.theta)),
            ],
        };
        rec.log(
            "contacts/retainer_sprag/points",
            &Points2D::new(patch.clone()),
        )?;
        rec.log("self_lock/patch", &Points2D::new(patch))?;
        rec.log("self_lock/foot", &Points2D::new([mm(foot)]))?;
        let locked = q.locked(chk.params.min_facet_width);
        rec.log(
            "self_lock/locked",
            &Scalars::single(f64::from(u8::from(locked))),
        )?;
        rec.log("self_lock/margin_mm", &Scalars::single(q.margin() * 1e3))?;
        rec.log("plots/swing_deg", &Scalars::single(x.theta.to_degrees()))?;
        rec.log("plots/pivot_mm", &Scalars::single(x.pivot * 1e3))?;
        rec.log("plots/valve_lift_mm", &Scalars::single(x.valve_lift * 1e3))?;
        for (name, p) in ["a1", "a2", "b1", "b2"].iter().zip(x.chambers) {
            rec.log(
                format!("plots/pressure_mpa/{name}"),
                &Scalars::single(p * 1e-6),
            )?;
        }
        rec.log("plots/torque_nm/drive", &Scalars::single(x.torque_drive))?;
        rec.log(
            "plots/torque_nm/load_geometric",
            &Scalars::single(x.torque_load),
        )?;
        let f = &x.out.flows;
        for (name, q) in [
            ("A", f.port_a),
            ("B", f.port_b),
            ("C", f.port_c),
            ("leak", f.leakage),
        ] {
            rec.log(
                format!("plots/flow_lpm/{name}"),
                &Scalars::single(q * 60_000.0),
            )?;
        }
        rec.log("plots/valve_mode", &Scalars::single(x.spool))?;
        while events.peek().is_some_and(|e| e.t_s <= x.t) {
            if let Some(e) = events.next() {
                rec.log(
                    "events",
                    &TextLog::new(format!("{:.4} s {}: {}", e.t_s, e.kind, e.detail)),
                )?;
            }
        }
    }
    for e in events {
        rec.log(
            "events",
            &TextLog::new(format!("{:.4} s {}: {}", e.t_s, e.kind, e.detail)),
        )?;
    }
    Ok(())
}
