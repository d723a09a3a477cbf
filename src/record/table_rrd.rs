//! The Rerun recording of a table-load `vvl run`, on the `sim_time` (seconds) and `step`
//! (output row) timelines; a contact-load run is recorded by [`super::mechanism_rrd`]
//! with the same blueprint ([`super::run_rrd`]).
//!
//! | path | what |
//! |---|---|
//! | `mechanism/sprag_cam/outline` | LineStrips2D in the cam frame, static |
//! | `mechanism/sprag_cam` | Transform3D, rotation θ about z, each row |
//! | `mechanism/retainer/face` | LineStrips2D: the face `p·s = h(θ)` |
//! | `contacts/retainer_sprag/points`, `self_lock/patch` | Points2D: the contact set |
//! | `contacts/retainer_sprag/force` | Arrows2D: the load force on the sprag cam at the contact (centre of the patch), [`FORCE_N_PER_MM`] N per mm of arrow |
//! | `self_lock/foot` | Points2D: `h·s` |
//! | `self_lock/locked` | Scalars 0/1, and a StateChange (`locked`/`free`) when it changes |
//! | `self_lock/margin_mm` | Scalars |
//! | `plots/swing_deg`, `plots/retainer_mm`, `plots/valve_lift_mm` | Scalars |
//! | `plots/pressure_mpa_g/{a1,a2,b1,b2}` | Scalars |
//! | `plots/torque_nm/{drive,load_geometric}` | Scalars (the table load is geometric) |
//! | `plots/flow_lpm/{A,B,C,leak}` | Scalars |
//! | `plots/valve_spool` | Scalars: spool position (−1 high, 0 middle, +1 low) |
//! | `events` | TextLog: mode commands, check valve, lock reached, cavitation |
//!
//! The table load model has no mechanism bodies, so only the sprag cam and the retainer
//! face are drawn; the contact geometry is that of the profile check at the current θ.
//! Every `record_every`-th output row is recorded (and always the last one).

use rerun::{
    Angle, Arrows2D, LineStrips2D, RecordingStream, RotationAxisAngle, StateChange, Transform3D,
};

use super::recording::{
    FACE_HALF_LENGTH_MM, FORCE_N_PER_MM, RecordRows, SIM_TIME, STEP, SeriesColumns, contact_patch,
    log_events_until, log_sprag_outline, mm, row_index, send_self_lock,
};
use crate::coupling::RunOutput;
use crate::geometry::{Vec2, unit};
use crate::scene::Scene;

/// The table run's own scalar series, after the common ones, in the order of its values.
const OWN_SERIES: [super::recording::SeriesSpec; 3] = [
    ("self_lock/locked", None),
    ("self_lock/margin_mm", Some("lock margin (mm)")),
    (
        "plots/torque_nm/load_geometric",
        Some("load, geometric (N·m)"),
    ),
];

/// Records a table-load run (see the module docs).
pub fn record_table_run(
    rec: &RecordingStream,
    scene: &Scene,
    out: &RunOutput,
    rows: RecordRows,
) -> Result<(), rerun::RecordingStreamError> {
    let chk = &scene.check;
    log_sprag_outline(rec, scene.profile.outline.vertices())?;
    let mut series = SeriesColumns::new(&OWN_SERIES);
    series.log_names(rec)?;
    let shift = chk.params.shift;
    let s = unit(shift);
    let mut was_locked: Option<bool> = None;
    let (mut times, mut steps) = (Vec::new(), Vec::new());
    let (mut rotations, mut faces, mut feet) = (Vec::new(), Vec::new(), Vec::new());
    let (mut arrows, mut arrow_origins) = (Vec::new(), Vec::new());
    let (mut patches, mut patch_lengths) = (Vec::new(), Vec::new());
    let t = Vec2::new(-s.y, s.x);
    let corners = chk.map.corners();
    let mut events = out.events.iter().peekable();
    super::recording::skip_events_before(&mut events, rows.from_s);
    let last = out.samples.len().saturating_sub(1);
    for (k, x) in out.samples.iter().enumerate() {
        if !rows.keep(k, x.t, last + 1) {
            continue;
        }
        rec.set_duration_secs(SIM_TIME, x.t);
        rec.set_time_sequence(STEP, k as i64);
        let q = chk.map.query(shift - x.theta);
        rotations.push(RotationAxisAngle::new(
            [0.0, 0.0, 1.0],
            Angle::from_radians(x.theta as f32),
        ));
        let foot = s * q.h;
        let half = FACE_HALF_LENGTH_MM * 1e-3;
        faces.push([mm(foot - t * half), mm(foot + t * half)]);
        let patch = contact_patch(corners, &q, x.theta);
        let n = patch.len().max(1) as f32;
        let centre = patch
            .iter()
            .fold([0.0f32, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
        // The retainer pushes the cam towards its axis: −s.
        arrows.push(mm((s * (-x.force / FORCE_N_PER_MM)) * 1e-3));
        arrow_origins.push(centre);
        patch_lengths.push(patch.len());
        patches.extend(patch);
        feet.push(mm(foot));
        let locked = q.locked(chk.params.min_facet_width);
        if was_locked != Some(locked) {
            rec.log(
                "self_lock/locked",
                &StateChange::single(if locked { "locked" } else { "free" }),
            )?;
            was_locked = Some(locked);
        }
        times.push(x.t);
        steps.push(k as i64);
        series.push(
            x,
            &[f64::from(u8::from(locked)), q.margin() * 1e3, x.torque_load],
        );
        log_events_until(rec, &mut events, x.t)?;
    }
    log_events_until(rec, &mut events, f64::INFINITY)?;
    let index = || row_index(&times, &steps);
    series.send(rec, &times, &steps)?;
    rec.send_columns(
        "mechanism/sprag_cam",
        index(),
        Transform3D::update_fields()
            .with_many_rotation_axis_angle(rotations)
            .columns_of_unit_batches()?,
    )?;
    rec.send_columns(
        "mechanism/retainer/face",
        index(),
        LineStrips2D::new(faces).columns_of_unit_batches()?,
    )?;
    rec.send_columns(
        "contacts/retainer_sprag/force",
        index(),
        Arrows2D::from_vectors(arrows)
            .with_origins(arrow_origins)
            .columns_of_unit_batches()?,
    )?;
    send_self_lock(
        rec,
        index,
        &patches,
        &patch_lengths,
        feet,
        &["contacts/retainer_sprag/points"],
    )
}
