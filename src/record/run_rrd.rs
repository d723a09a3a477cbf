//! The Rerun recording of a stand-alone `vvl run` (table load), on the `sim_time`
//! (seconds) and `step` (output row) timelines; a contact-load run is recorded by
//! [`super::mechanism_rrd`] with the same blueprint.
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
//! | `plots/swing_deg`, `plots/pivot_mm`, `plots/valve_lift_mm` | Scalars |
//! | `plots/pressure_mpa/{a1,a2,b1,b2}` | Scalars |
//! | `plots/torque_nm/{drive,load_geometric}` | Scalars (the table load is geometric) |
//! | `plots/flow_lpm/{A,B,C,leak}` | Scalars |
//! | `plots/valve_mode` | Scalars: spool position (−1 high, 0 middle, +1 low) |
//! | `events` | TextLog: mode commands, check valve, lock reached, cavitation |
//!
//! The table load model has no mechanism bodies, so only the sprag cam and the retainer
//! face are drawn; the contact geometry is that of the profile check at the current θ.
//!
//! Every `record_every`-th output row is recorded (and always the last one). A blueprint
//! is sent with the recording: the mechanism view large on the left with the lift and
//! the pressures below it; swing, lock state, torques and (tabbed) the event log and
//! flows on the right; side panels collapsed; the time panel on `sim_time`, paused, with
//! the first switch selected (command → response, or 0.5 s) and looping over it.

use std::path::Path;

use rerun::{
    Angle, Arrows2D, LineStrips2D, Points2D, RecordingStream, RotationAxisAngle, Scalars,
    SeriesLines, StateChange, TextLog, Transform3D,
};

use super::check_rrd::{contact_patch, mm};
use super::csv::LPM_PER_M3_S;
use super::{finish_recording, open_recording};
use crate::coupling::{RunOutput, Summary};
use crate::error::{Error, Result};
use crate::geometry::{Vec2, unit};
use crate::scene::Scene;

/// Scale of the force arrows: newtons per millimetre of arrow.
pub const FORCE_N_PER_MM: f64 = 100.0;

/// Name of the time timeline (seconds).
pub const SIM_TIME: &str = "sim_time";
/// Name of the output row timeline.
pub const STEP: &str = "step";

/// Where a run's recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordTarget {
    /// An `.rrd` file (staged, then renamed into place).
    File(std::path::PathBuf),
    /// A running viewer's gRPC proxy, `HOST[:PORT]` (port 9876 by default).
    Connect(String),
}

/// The application id of run recordings.
pub const RUN_APP_ID: &str = "vvl_run";

/// Records a run to `target`, every `record_every`-th output row.
pub fn record_run_to(
    target: &RecordTarget,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
    record_every: usize,
) -> Result<()> {
    let rec_id = format!("run-{}", scene.setup.name);
    match target {
        RecordTarget::File(path) => {
            let (rec, staged) = open_recording(RUN_APP_ID, &rec_id, path)?;
            record_run(&rec, scene, out, summary, record_every).map_err(|e| Error::Record {
                path: path.clone(),
                message: e.to_string(),
            })?;
            finish_recording(rec, staged)
        }
        RecordTarget::Connect(addr) => {
            let rec = connect_stream(RUN_APP_ID, rec_id, addr)?;
            record_run(&rec, scene, out, summary, record_every).map_err(|e| Error::Record {
                path: addr.into(),
                message: e.to_string(),
            })?;
            flush_stream(rec, addr)
        }
    }
}

/// A recording streamed to a running viewer's gRPC proxy at `addr` (`HOST[:PORT]`,
/// port 9876 by default).
pub fn connect_stream(
    app_id: &'static str,
    recording_id: String,
    addr: &str,
) -> Result<RecordingStream> {
    let host_port = if addr.contains(':') {
        addr.to_string()
    } else {
        format!("{addr}:9876")
    };
    let rec = rerun::RecordingStreamBuilder::new(app_id)
        .recording_id(recording_id)
        .connect_grpc_opts(format!("rerun+http://{host_port}/proxy"))
        .map_err(|e| Error::Record {
            path: addr.into(),
            message: e.to_string(),
        })?;
    // Find out now whether a viewer listens: with none, a large recording fills the
    // stream's queue and blocks instead of failing.
    rec.flush_blocking().map_err(|e| Error::Record {
        path: addr.into(),
        message: e.to_string(),
    })?;
    Ok(rec)
}

/// Flushes a streamed recording (fails when no viewer took it).
pub fn flush_stream(rec: RecordingStream, addr: &str) -> Result<()> {
    rec.flush_blocking().map_err(|e| Error::Record {
        path: addr.into(),
        message: e.to_string(),
    })
}

/// Writes the recording of a run to `path` (every output row).
pub fn record_run_file(
    path: &Path,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
) -> Result<()> {
    record_run_to(
        &RecordTarget::File(path.to_path_buf()),
        scene,
        out,
        summary,
        1,
    )
}

/// The layout an engineer wants for a run (see the module docs).
pub fn run_blueprint(summary: &Summary) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::components::{LoopMode, PanelState, PlayState};
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView, Tabs,
        TextLogView, TimePanel, TimeSeriesView, Vertical,
    };
    use rerun::time::TimeInt;
    let mechanism = Spatial2DView::new("mechanism")
        .with_origin("/")
        .with_contents([
            "/mechanism/**",
            "/contacts/**",
            "/self_lock/patch",
            "/self_lock/foot",
        ]);
    let lift = TimeSeriesView::new("valve lift, pivot (mm)")
        .with_contents(["/plots/valve_lift_mm", "/plots/pivot_mm"]);
    let pressures =
        TimeSeriesView::new("pressures (MPa)").with_contents(["/plots/pressure_mpa/**"]);
    let swing = TimeSeriesView::new("swing (deg)").with_contents(["/plots/swing_deg"]);
    let lock = TimeSeriesView::new("lock state, margin (mm)")
        .with_contents(["/self_lock/locked", "/self_lock/margin_mm"]);
    let torques = TimeSeriesView::new("torques (N·m)").with_contents(["/plots/torque_nm/**"]);
    let flows = TimeSeriesView::new("flows (l/min), valve")
        .with_contents(["/plots/flow_lpm/**", "/plots/valve_mode"]);
    let events = TextLogView::new("events").with_contents(["/events"]);
    let left = Vertical::new([
        ContainerLike::from(mechanism),
        ContainerLike::from(Horizontal::new([
            ContainerLike::from(lift),
            ContainerLike::from(pressures),
        ])),
    ])
    .with_row_shares([3.0, 2.0]);
    let right = Vertical::new([
        ContainerLike::from(swing),
        ContainerLike::from(lock),
        ContainerLike::from(torques),
        ContainerLike::from(Tabs::new([
            ContainerLike::from(events),
            ContainerLike::from(flows),
        ])),
    ]);
    let root = Horizontal::new([ContainerLike::from(left), ContainerLike::from(right)])
        .with_column_shares([3.0, 2.0]);
    let mut time = TimePanel::new()
        .with_state(PanelState::Collapsed)
        .with_timeline(SIM_TIME)
        .with_play_state(PlayState::Paused);
    if let Some(w) = summary.switches.first() {
        let t1 = w.t_command_s + w.response_s.unwrap_or(0.5).max(0.05);
        time = time
            .with_time_selection(TimeInt::from_secs(w.t_command_s)..=TimeInt::from_secs(t1))
            .with_loop_mode(LoopMode::Selection);
    }
    Blueprint::new(root)
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(time)
}

/// Logs a run to `rec`.
pub fn record_run(
    rec: &RecordingStream,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
    record_every: usize,
) -> std::result::Result<(), rerun::RecordingStreamError> {
    run_blueprint(summary).send(
        rec,
        rerun::blueprint::BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    if let (Some(ms), false) = (&scene.mechanism, out.frames.is_empty()) {
        return super::mechanism_rrd::record_contact_run(rec, scene, ms, out, record_every);
    }
    let every = record_every.max(1);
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
    for (path, name) in [
        ("plots/valve_lift_mm", "valve lift (mm)"),
        ("plots/pivot_mm", "pivot (mm)"),
        ("plots/swing_deg", "swing (deg)"),
        ("plots/pressure_mpa/a1", "a1 (MPa)"),
        ("plots/pressure_mpa/a2", "a2 (MPa)"),
        ("plots/pressure_mpa/b1", "b1 (MPa)"),
        ("plots/pressure_mpa/b2", "b2 (MPa)"),
        ("plots/torque_nm/drive", "drive (N·m)"),
        ("plots/torque_nm/load_geometric", "load, geometric (N·m)"),
        ("self_lock/margin_mm", "lock margin (mm)"),
    ] {
        rec.log_static(path, &SeriesLines::new().with_names([name]))?;
    }
    let shift = chk.params.shift;
    let s = unit(shift);
    let mut was_locked: Option<bool> = None;
    let (mut times, mut steps) = (Vec::new(), Vec::new());
    let (mut rotations, mut faces, mut feet) = (Vec::new(), Vec::new(), Vec::new());
    let (mut arrows, mut arrow_origins) = (Vec::new(), Vec::new());
    let (mut patches, mut patch_lengths) = (Vec::new(), Vec::new());
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); SERIES.len()];
    let t = Vec2::new(-s.y, s.x);
    let corners = chk.map.corners();
    let mut events = out.events.iter().peekable();
    let last = out.samples.len().saturating_sub(1);
    for (k, x) in out.samples.iter().enumerate() {
        if k % every != 0 && k != last {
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
        let half = super::FACE_HALF_LENGTH_MM * 1e-3;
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
        let f = &x.out.flows;
        let values = [
            f64::from(u8::from(locked)),
            q.margin() * 1e3,
            x.theta.to_degrees(),
            x.pivot * 1e3,
            x.valve_lift * 1e3,
            x.chambers[0] * 1e-6,
            x.chambers[1] * 1e-6,
            x.chambers[2] * 1e-6,
            x.chambers[3] * 1e-6,
            x.torque_drive,
            x.torque_load,
            f.port_a * LPM_PER_M3_S,
            f.port_b * LPM_PER_M3_S,
            f.port_c * LPM_PER_M3_S,
            f.leakage * LPM_PER_M3_S,
            x.spool,
        ];
        for (col, v) in series.iter_mut().zip(values) {
            col.push(v);
        }
        log_events_until(rec, &mut events, x.t)?;
    }
    log_events_until(rec, &mut events, f64::INFINITY)?;
    // Everything per row goes as columns, one chunk per entity: far cheaper than a
    // `log` call per row and entity.
    let index = || row_index(&times, &steps);
    send_series(rec, &SERIES, series, &times, &steps)?;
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
    for path in ["contacts/retainer_sprag/points", "self_lock/patch"] {
        rec.send_columns(
            path,
            index(),
            Points2D::new(patches.iter().copied()).columns(patch_lengths.iter().copied())?,
        )?;
    }
    rec.send_columns(
        "self_lock/foot",
        index(),
        Points2D::new(feet).columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// Logs the run's events up to time `t` (all of them for `t = ∞`) to `events`.
pub(super) fn log_events_until<'a>(
    rec: &RecordingStream,
    events: &mut std::iter::Peekable<impl Iterator<Item = &'a crate::coupling::Event>>,
    t: f64,
) -> std::result::Result<(), rerun::RecordingStreamError> {
    while let Some(e) = events.next_if(|e| e.t_s <= t) {
        rec.log(
            "events",
            &TextLog::new(format!("{:.4} s {}: {}", e.t_s, e.kind, e.detail)),
        )?;
    }
    Ok(())
}

/// The `sim_time` and `step` index of the recorded rows.
pub(super) fn row_index(times: &[f64], steps: &[i64]) -> [rerun::TimeColumn; 2] {
    [
        rerun::TimeColumn::new_duration_secs(SIM_TIME, times.iter().copied()),
        rerun::TimeColumn::new_sequence(STEP, steps.iter().copied()),
    ]
}

/// Sends each scalar series as one column chunk on the rows' index.
pub(super) fn send_series(
    rec: &RecordingStream,
    paths: &[&str],
    series: Vec<Vec<f64>>,
    times: &[f64],
    steps: &[i64],
) -> std::result::Result<(), rerun::RecordingStreamError> {
    for (path, col) in paths.iter().zip(series) {
        rec.send_columns(
            *path,
            row_index(times, steps),
            Scalars::new(col).columns_of_unit_batches()?,
        )?;
    }
    Ok(())
}

/// The scalar series, in the order `record_run` fills them.
const SERIES: [&str; 16] = [
    "self_lock/locked",
    "self_lock/margin_mm",
    "plots/swing_deg",
    "plots/pivot_mm",
    "plots/valve_lift_mm",
    "plots/pressure_mpa/a1",
    "plots/pressure_mpa/a2",
    "plots/pressure_mpa/b1",
    "plots/pressure_mpa/b2",
    "plots/torque_nm/drive",
    "plots/torque_nm/load_geometric",
    "plots/flow_lpm/A",
    "plots/flow_lpm/B",
    "plots/flow_lpm/C",
    "plots/flow_lpm/leak",
    "plots/valve_mode",
];
