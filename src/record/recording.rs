//! What every Rerun recording of vvl shares: where it goes (a staged `.rrd` file or a
//! live viewer), the timelines, the scale of force arrows, the run blueprint, the
//! column-wise sending of per-row series, the event log, and the drawing helpers of the
//! sprag cam's contact.

use std::path::Path;

use rerun::{RecordingStream, Scalars, SeriesLines, TextLog};

use super::atomic::Staged;
use crate::coupling::{Event, Sample, Summary};
use crate::error::{Error, Result};
use crate::geometry::{Contact, Support, Vec2};
use crate::hydraulics::{Chamber, LPM_PER_M3_S};

/// Scale of the force arrows: newtons per millimetre of arrow (the valve spring's
/// 350 N at middle lift is a 14 mm arrow, as long as the tappet is wide).
pub const FORCE_N_PER_MM: f64 = 25.0;

/// The colour of each body's outline (RGB), in [`crate::mechanism::Body::ALL`]'s order: distinct hues,
/// none of them the force arrows' magenta or the contact points' yellow.
pub const BODY_COLOURS: [[u8; 3]; 5] = [
    [235, 140, 30],  // camshaft: orange
    [70, 130, 240],  // intermediate cam: blue
    [170, 170, 170], // retainer: grey
    [225, 45, 45],   // sprag cam: red
    [60, 185, 90],   // tappet and valve: green
];
/// Contact points (yellow).
pub const CONTACT_COLOUR: [u8; 3] = [255, 215, 0];
/// Force arrows (magenta, found by colour in the screenshot test).
pub const FORCE_COLOUR: [u8; 3] = [255, 0, 255];
/// Half-length of the drawn retainer face (mm).
pub const FACE_HALF_LENGTH_MM: f64 = 12.0;

/// Name of the time timeline (seconds).
pub const SIM_TIME: &str = "sim_time";
/// Name of the output row timeline.
pub const STEP: &str = "step";

/// The application id of run recordings.
pub const RUN_APP_ID: &str = "vvl_run";

/// The default port of a viewer's gRPC proxy.
pub const VIEWER_PORT: u16 = 9876;

/// Which output rows a recording keeps: every `every`-th row from `from_s` on, and
/// always the last one. The viewer opens a recording at its first moment, so a
/// recording from the middle of a valve event shows its contact forces at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordRows {
    /// Keep every `every`-th output row (1: all of them).
    pub every: usize,
    /// Keep no row before this time (s); the events before it are left out too.
    pub from_s: f64,
}

impl Default for RecordRows {
    fn default() -> Self {
        Self {
            every: 1,
            from_s: f64::NEG_INFINITY,
        }
    }
}

impl RecordRows {
    /// Whether row `k` of `n`, at time `t`, is recorded.
    pub fn keep(&self, k: usize, t: f64, n: usize) -> bool {
        k + 1 == n || (t >= self.from_s && k.is_multiple_of(self.every.max(1)))
    }
}

/// Where a run's recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordTarget {
    /// An `.rrd` file (staged, then renamed into place).
    File(std::path::PathBuf),
    /// A running viewer's gRPC proxy, `HOST[:PORT]` (port [`VIEWER_PORT`] by default).
    Connect(String),
}

/// Opens a Rerun recording that writes to a staged file beside `target`; call
/// [`finish_recording`] to flush it and move it into place.
pub fn open_recording(
    app_id: &'static str,
    recording_id: &str,
    target: &Path,
) -> Result<(RecordingStream, Staged)> {
    let staged = Staged::new(target)?;
    let rec = rerun::RecordingStreamBuilder::new(app_id)
        .recording_id(recording_id.to_string())
        .save(staged.path())
        .map_err(|e| Error::Record {
            path: target.to_path_buf(),
            message: e.to_string(),
        })?;
    Ok((rec, staged))
}

/// Flushes and closes `rec`, then renames the staged file onto its target.
pub fn finish_recording(rec: RecordingStream, staged: Staged) -> Result<()> {
    rec.flush_blocking().map_err(|e| Error::Record {
        path: staged.target().to_path_buf(),
        message: e.to_string(),
    })?;
    drop(rec);
    staged.commit()
}

/// A recording streamed to a running viewer's gRPC proxy at `addr` (`HOST[:PORT]`,
/// port [`VIEWER_PORT`] by default).
pub fn connect_stream(
    app_id: &'static str,
    recording_id: String,
    addr: &str,
) -> Result<RecordingStream> {
    let host_port = if addr.contains(':') {
        addr.to_string()
    } else {
        format!("{addr}:{VIEWER_PORT}")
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

/// The layout an engineer wants for a run: the mechanism view large on the left with the
/// lift, the retainer position and the pressures below it; swing, lock margin, torques
/// and (tabbed) the event log, lock state, flows and valve spool on the right, one
/// quantity per plot; side panels collapsed; the time panel on `sim_time`, paused,
/// with the first switch selected (command → response, or 0.5 s) and looping over it.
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
    // One quantity (one unit) per plot.
    let lift = TimeSeriesView::new("valve lift (mm)").with_contents(["/plots/valve_lift_mm"]);
    let retainer =
        TimeSeriesView::new("retainer position (mm)").with_contents(["/plots/retainer_mm"]);
    let pressures =
        TimeSeriesView::new("pressures (MPa gauge)").with_contents(["/plots/pressure_mpa_g/**"]);
    let swing = TimeSeriesView::new("swing (deg)").with_contents(["/plots/swing_deg"]);
    let margin = TimeSeriesView::new("lock margin (mm)").with_contents(["/self_lock/margin_mm"]);
    let lock =
        TimeSeriesView::new("lock state (1 locked, 0 free)").with_contents(["/self_lock/locked"]);
    let torques = TimeSeriesView::new("torques (N·m)").with_contents(["/plots/torque_nm/**"]);
    let flows = TimeSeriesView::new("flows (l/min)").with_contents(["/plots/flow_lpm/**"]);
    let spool = TimeSeriesView::new("valve spool (−1 high, 0 middle, +1 low)")
        .with_contents(["/plots/valve_spool"]);
    let events = TextLogView::new("events").with_contents(["/events"]);
    let left = Vertical::new([
        ContainerLike::from(mechanism),
        ContainerLike::from(Horizontal::new([
            ContainerLike::from(lift),
            ContainerLike::from(retainer),
            ContainerLike::from(pressures),
        ])),
    ])
    .with_row_shares([3.0, 2.0]);
    let right = Vertical::new([
        ContainerLike::from(swing),
        ContainerLike::from(margin),
        ContainerLike::from(torques),
        ContainerLike::from(Tabs::new([
            ContainerLike::from(events),
            ContainerLike::from(lock),
            ContainerLike::from(flows),
            ContainerLike::from(spool),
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

/// Skips the events before `from_s` (the recording starts there).
pub(super) fn skip_events_before<'a>(
    events: &mut std::iter::Peekable<impl Iterator<Item = &'a Event>>,
    from_s: f64,
) {
    while events.next_if(|e| e.t_s < from_s).is_some() {}
}

/// Logs the run's events up to time `t` (all of them for `t = ∞`) to `events`.
pub(super) fn log_events_until<'a>(
    rec: &RecordingStream,
    events: &mut std::iter::Peekable<impl Iterator<Item = &'a Event>>,
    t: f64,
) -> std::result::Result<(), rerun::RecordingStreamError> {
    while let Some(e) = events.next_if(|e| e.t_s <= t) {
        rec.log(
            "events",
            &TextLog::new(format!(
                "{:.4} s {}: {}",
                e.t_s,
                e.kind.name(),
                e.kind.detail()
            )),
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

/// A scalar series of a run recording: its entity path and, where it is plotted with
/// others, its name with the unit (logged once, static).
pub(super) type SeriesSpec = (&'static str, Option<&'static str>);

/// The scalar series of every run recording, in the order of [`sample_values`].
pub(super) const SAMPLE_SERIES: [SeriesSpec; 13] = [
    ("plots/swing_deg", Some("swing (deg)")),
    ("plots/retainer_mm", Some("retainer (mm)")),
    ("plots/valve_lift_mm", Some("valve lift (mm)")),
    ("plots/pressure_mpa_g/a1", Some("a1 (MPa gauge)")),
    ("plots/pressure_mpa_g/a2", Some("a2 (MPa gauge)")),
    ("plots/pressure_mpa_g/b1", Some("b1 (MPa gauge)")),
    ("plots/pressure_mpa_g/b2", Some("b2 (MPa gauge)")),
    ("plots/torque_nm/drive", Some("drive (N·m)")),
    ("plots/flow_lpm/A", Some("port A (l/min)")),
    ("plots/flow_lpm/B", Some("port B (l/min)")),
    ("plots/flow_lpm/C", Some("port C (l/min)")),
    ("plots/flow_lpm/leak", Some("leakage a→b (l/min)")),
    ("plots/valve_spool", Some("spool (−1 high … +1 low)")),
];

/// The colour of a series that shares its plot with others, so that each line of a plot
/// has its own: the chambers a1, a2 blue and cyan, b1, b2 red and orange; the drive
/// torque green, the load torques yellow, magenta and white; the flows of ports A, B, C
/// and the leakage blue, red, green and grey.
pub(super) fn series_colour(path: &str) -> Option<[u8; 3]> {
    Some(match path.rsplit('/').next()? {
        "a1" => [70, 130, 240],
        "a2" => [0, 210, 230],
        "b1" => [230, 60, 60],
        "b2" => [245, 150, 40],
        "drive" => [60, 190, 90],
        "load_contact" => [255, 0, 255],
        "load_geometric" => [240, 220, 40],
        "load_power" => [235, 235, 235],
        "A" => [70, 130, 240],
        "B" => [230, 60, 60],
        "C" => [60, 190, 90],
        "leak" => [160, 160, 160],
        _ => return None,
    })
}

/// The values of [`SAMPLE_SERIES`] for one row.
pub(super) fn sample_values(x: &Sample) -> [f64; 13] {
    let f = &x.out.flows;
    [
        x.theta.to_degrees(),
        x.pivot * 1e3,
        x.valve_lift * 1e3,
        x.chambers[Chamber::A1] * 1e-6,
        x.chambers[Chamber::A2] * 1e-6,
        x.chambers[Chamber::B1] * 1e-6,
        x.chambers[Chamber::B2] * 1e-6,
        x.torque_drive,
        f.port_a * LPM_PER_M3_S,
        f.port_b * LPM_PER_M3_S,
        f.port_c * LPM_PER_M3_S,
        f.leakage * LPM_PER_M3_S,
        x.spool,
    ]
}

/// Per-row scalar series collected column by column: [`SAMPLE_SERIES`] followed by a
/// recording's own.
pub(super) struct SeriesColumns {
    specs: Vec<SeriesSpec>,
    columns: Vec<Vec<f64>>,
}

impl SeriesColumns {
    /// [`SAMPLE_SERIES`] and then `extra`.
    pub fn new(extra: &[SeriesSpec]) -> Self {
        let specs: Vec<SeriesSpec> = SAMPLE_SERIES.iter().chain(extra).copied().collect();
        let columns = vec![Vec::new(); specs.len()];
        Self { specs, columns }
    }

    /// Logs each named series' name (static), and its colour where several share a
    /// plot ([`series_colour`]).
    pub fn log_names(
        &self,
        rec: &RecordingStream,
    ) -> std::result::Result<(), rerun::RecordingStreamError> {
        for (path, name) in &self.specs {
            if let Some(name) = name {
                let mut lines = SeriesLines::new().with_names([*name]);
                if let Some(c) = series_colour(path) {
                    lines = lines.with_colors([c]);
                }
                rec.log_static(*path, &lines)?;
            }
        }
        Ok(())
    }

    /// Adds a row: the sample's values, then the recording's own in `extra`'s order.
    pub fn push(&mut self, x: &Sample, extra: &[f64]) {
        let values = sample_values(x).into_iter().chain(extra.iter().copied());
        for (col, v) in self.columns.iter_mut().zip(values) {
            col.push(v);
        }
    }

    /// Sends each series as one column chunk on the rows' index: far cheaper than a
    /// `log` call per row and entity.
    pub fn send(
        self,
        rec: &RecordingStream,
        times: &[f64],
        steps: &[i64],
    ) -> std::result::Result<(), rerun::RecordingStreamError> {
        for ((path, _), col) in self.specs.iter().zip(self.columns) {
            rec.send_columns(
                *path,
                row_index(times, steps),
                Scalars::new(col).columns_of_unit_batches()?,
            )?;
        }
        Ok(())
    }
}

/// Sends the per-row self-lock picture: the contact patch (`patch`, `lengths` points per
/// row) to `self_lock/patch` and to each of `also`, and the foot of the perpendicular
/// (one per row) to `self_lock/foot`.
pub(super) fn send_self_lock(
    rec: &RecordingStream,
    index: impl Fn() -> [rerun::TimeColumn; 2],
    patch: &[[f32; 2]],
    lengths: &[usize],
    feet: Vec<[f32; 2]>,
    also: &[&str],
) -> std::result::Result<(), rerun::RecordingStreamError> {
    for path in also.iter().copied().chain(["self_lock/patch"]) {
        rec.send_columns(
            path,
            index(),
            rerun::Points2D::new(patch.iter().copied()).columns(lengths.iter().copied())?,
        )?;
    }
    rec.send_columns(
        "self_lock/foot",
        index(),
        rerun::Points2D::new(feet).columns_of_unit_batches()?,
    )?;
    // The patch cyan, the foot white: apart from the bodies, contacts and forces.
    for path in also.iter().copied().chain(["self_lock/patch"]) {
        rec.log_static(
            path,
            &rerun::Points2D::update_fields()
                .with_colors([[0, 220, 220]])
                .with_radii([0.5]),
        )?;
    }
    rec.log_static(
        "self_lock/foot",
        &rerun::Points2D::update_fields()
            .with_colors([[255, 255, 255]])
            .with_radii([0.7]),
    )?;
    Ok(())
}

/// Logs the sprag cam's outline (cam frame, mm, closed) to `mechanism/sprag_cam/outline`,
/// static, red and labelled (the check's and the table run's pictures).
pub(super) fn log_sprag_outline(
    rec: &RecordingStream,
    vertices: &[Vec2],
) -> std::result::Result<(), rerun::RecordingStreamError> {
    let mut strip: Vec<[f32; 2]> = vertices.iter().map(|&v| mm(v)).collect();
    if let Some(&first) = strip.first() {
        strip.push(first);
    }
    rec.log_static(
        "mechanism/sprag_cam/outline",
        &rerun::LineStrips2D::new([strip])
            .with_colors([BODY_COLOURS[3]])
            .with_labels(["sprag cam"])
            .with_show_labels(true),
    )
}

/// A point in metres as millimetres for the viewer, not mirrored (the check's and the
/// table run's pictures: the viewer's y axis points down, so they appear upside down).
pub(super) fn mm(p: Vec2) -> [f32; 2] {
    [(p.x * 1e3) as f32, (p.y * 1e3) as f32]
}

/// The sprag cam's contact set at swing `theta` (world, mm, [`mm`]): one corner or a
/// facet's two ends.
pub(super) fn contact_patch(corners: &[Vec2], q: &Support, theta: f64) -> Vec<[f32; 2]> {
    match q.contact {
        Contact::Vertex(i) => vec![mm(rotate(corners[i], theta))],
        Contact::Facet(e) => vec![
            mm(rotate(corners[e], theta)),
            mm(rotate(corners[(e + 1) % corners.len()], theta)),
        ],
    }
}

fn rotate(p: Vec2, a: f64) -> Vec2 {
    let (s, c) = a.sin_cos();
    Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}
