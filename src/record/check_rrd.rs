//! The Rerun recording of `vvl check` (a `swing` timeline).
//!
//! Entities (lengths in mm, world frame with the shift direction `s`; Rerun's 2-D
//! views draw y downwards, so the picture is mirrored top to bottom):
//!
//! | path | what | when |
//! |---|---|---|
//! | `mechanism/sprag_cam/outline` | LineStrips2D, cam frame | static |
//! | `mechanism/sprag_cam` | Transform3D: rotation +θ about z | each sample |
//! | `mechanism/retainer/face` | LineStrips2D: the face line `p·s = h` | each sample |
//! | `contacts/retainer_sprag/points` | Points2D: the contact set (1 corner or 2 facet ends) | each sample |
//! | `self_lock/patch` | Points2D: same contact set (the patch) | each sample |
//! | `self_lock/foot` | Points2D: `h·s` | each sample |
//! | `self_lock/locked` | Scalars 0/1 | each sample |
//! | `self_lock/margin_mm` | Scalars | each sample |
//! | `plots/retainer_mm`, `plots/arm_mm` | Scalars | each sample |
//! | `events` | TextLog: locks and unstable points | at their angles |
//!
//! | `self_lock/perpendicular` | LineStrips2D: from the cam's axis to the foot | each sample |
//!
//! The `swing` timeline is a sequence counting millidegrees of swing (θ·1000, rounded).
//! The recording carries its blueprint ([`check_blueprint`]): the self-lock picture
//! large, one quantity per plot, the event log of the locks and unstable points.

use rerun::{
    Angle, LineStrips2D, Points2D, RecordingStream, RotationAxisAngle, Scalars, TextLog,
    Transform3D,
};

use super::recording::{FACE_HALF_LENGTH_MM, contact_patch, log_sprag_outline, mm};
use crate::geometry::{CheckResult, Vec2, unit};

/// Name of the swing timeline.
pub const SWING_TIMELINE: &str = "swing";

/// The `swing` timeline value of an angle: millidegrees.
pub fn swing_tick(theta_rad: f64) -> i64 {
    (theta_rad.to_degrees() * 1000.0).round() as i64
}

/// The layout of a check recording: the self-lock picture (sprag cam red, retainer face
/// grey, contact patch cyan, foot of the perpendicular white) large on the left; the
/// retainer position h(θ), the arm x(θ), the margin and the lock state, one per plot,
/// and the event log on the right; side panels collapsed.
pub fn check_blueprint() -> rerun::blueprint::Blueprint {
    use rerun::blueprint::components::PanelState;
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
        TextLogView, TimePanel, TimeSeriesView, Vertical,
    };
    let picture = Spatial2DView::new("self-lock: sprag cam at the retainer face (mm)")
        .with_origin("/")
        .with_contents([
            "/mechanism/**",
            "/contacts/**",
            "/self_lock/patch",
            "/self_lock/foot",
            "/self_lock/perpendicular",
        ]);
    let plots = Vertical::new([
        ContainerLike::from(
            TimeSeriesView::new("retainer position h (mm)").with_contents(["/plots/retainer_mm"]),
        ),
        ContainerLike::from(TimeSeriesView::new("arm x (mm)").with_contents(["/plots/arm_mm"])),
        ContainerLike::from(
            TimeSeriesView::new("lock margin (mm)").with_contents(["/self_lock/margin_mm"]),
        ),
        ContainerLike::from(
            TimeSeriesView::new("lock state (1 locked, 0 free)")
                .with_contents(["/self_lock/locked"]),
        ),
        ContainerLike::from(
            TextLogView::new("locks and unstable points").with_contents(["/events"]),
        ),
    ]);
    Blueprint::new(
        Horizontal::new([ContainerLike::from(picture), ContainerLike::from(plots)])
            .with_column_shares([3.0, 2.0]),
    )
    .with_auto_views(false)
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed))
}

/// Logs the check result to `rec`.
pub fn record_check(
    rec: &RecordingStream,
    result: &CheckResult,
    outline_vertices: &[Vec2],
) -> Result<(), rerun::RecordingStreamError> {
    let params = &result.params;
    check_blueprint().send(
        rec,
        rerun::blueprint::BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    log_sprag_outline(rec, outline_vertices)?;
    rec.log_static(
        "mechanism/sprag_cam/axis",
        &Points2D::new([[0.0f32, 0.0]]).with_colors([[255, 255, 255]]),
    )?;
    rec.log_static(
        "mechanism/retainer/face",
        &LineStrips2D::update_fields()
            .with_colors([super::recording::BODY_COLOURS[2]])
            .with_labels(["retainer face"])
            .with_show_labels(true),
    )?;
    rec.log_static(
        "contacts/retainer_sprag/points",
        &Points2D::update_fields()
            .with_colors([super::recording::CONTACT_COLOUR])
            .with_radii([0.4]),
    )?;
    rec.log_static(
        "self_lock/patch",
        &Points2D::update_fields()
            .with_colors([[0, 220, 220]])
            .with_radii([0.3]),
    )?;
    rec.log_static(
        "self_lock/foot",
        &Points2D::update_fields()
            .with_colors([[255, 255, 255]])
            .with_radii([0.3]),
    )?;
    rec.log_static(
        "self_lock/perpendicular",
        &LineStrips2D::update_fields().with_colors([[255, 255, 255]]),
    )?;
    for (path, name) in [
        ("plots/retainer_mm", "h (mm)"),
        ("plots/arm_mm", "x (mm)"),
        ("self_lock/margin_mm", "margin (mm)"),
        ("self_lock/locked", "locked (1) / free (0)"),
    ] {
        rec.log_static(path, &rerun::SeriesLines::new().with_names([name]))?;
    }

    let s = unit(params.shift);
    let t = Vec2::new(-s.y, s.x);
    let corners = result.map.corners();
    for &(theta, q) in &result.supports {
        rec.set_time_sequence(SWING_TIMELINE, swing_tick(theta));
        rec.log(
            "mechanism/sprag_cam",
            &Transform3D::from_rotation(RotationAxisAngle::new(
                [0.0, 0.0, 1.0],
                Angle::from_radians(theta as f32),
            )),
        )?;
        let foot = s * q.h;
        let half = FACE_HALF_LENGTH_MM * 1e-3;
        rec.log(
            "mechanism/retainer/face",
            &LineStrips2D::new([[mm(foot - t * half), mm(foot + t * half)]]),
        )?;
        let patch = contact_patch(corners, &q, theta);
        rec.log(
            "contacts/retainer_sprag/points",
            &Points2D::new(patch.clone()),
        )?;
        rec.log("self_lock/patch", &Points2D::new(patch))?;
        rec.log("self_lock/foot", &Points2D::new([mm(foot)]))?;
        rec.log(
            "self_lock/perpendicular",
            &LineStrips2D::new([[[0.0f32, 0.0], mm(foot)]]),
        )?;
        rec.log(
            "self_lock/locked",
            &Scalars::single(if q.locked(params.min_facet_width) {
                1.0
            } else {
                0.0
            }),
        )?;
        rec.log("self_lock/margin_mm", &Scalars::single(q.margin() * 1e3))?;
        rec.log("plots/retainer_mm", &Scalars::single(q.h * 1e3))?;
        rec.log("plots/arm_mm", &Scalars::single(q.arm * 1e3))?;
    }
    for l in &result.analysis.locks {
        rec.set_time_sequence(SWING_TIMELINE, swing_tick(l.theta));
        rec.log(
            "events",
            &TextLog::new(format!(
                "lock at {:.4}°: retainer {:.4} mm, margin {:.4} mm, basin {:.3}°…{:.3}°",
                l.theta.to_degrees(),
                l.h * 1e3,
                l.margin() * 1e3,
                l.basin.0.to_degrees(),
                l.basin.1.to_degrees()
            )),
        )?;
    }
    for &u in &result.analysis.unstable {
        rec.set_time_sequence(SWING_TIMELINE, swing_tick(u));
        rec.log(
            "events",
            &TextLog::new(format!("unstable point at {:.4}°", u.to_degrees())),
        )?;
    }
    Ok(())
}
