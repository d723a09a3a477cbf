//! The Rerun recording of a contact-load run: the whole mechanism, on the
//! `sim_time` and `step` timelines, with the blueprint of [`super::run_blueprint`].
//!
//! | path | what |
//! |---|---|
//! | `mechanism/<body>` (camshaft, intermediate_cam, retainer, sprag_cam, tappet) | Transform3D per row: the body's position and angle |
//! | `mechanism/<body>/outline` | LineStrips2D in the body frame, static (the camshaft lobe, the lever's output contour and follower face, the retainer face and block, the sprag cam, the tappet face and valve) |
//! | `mechanism/retainer/face` | LineStrips2D in the retainer frame, static: the face on the sprag cam |
//! | `mechanism/slide_guide`, `mechanism/valve_seat` | LineStrips2D in the world, static |
//! | `contacts/<pair>/points` | Points2D per row: the solver contact points that carried force (speculative points excluded), world |
//! | `contacts/<pair>/force` | Arrows2D per row: each point's force on the first body of the pair (lobe, lever, sprag cam, valve), [`FORCE_N_PER_MM`] N per mm |
//! | `self_lock/{patch,foot,locked,margin_mm}` | the lock state from the poses ([`crate::mechanism::Mechanism`]) |
//! | `plots/…` | as the table run, plus `plots/torque_nm/{load_contact,load_power}`: the three load torques of the audit |
//! | `events` | TextLog, with valve separations |
//!
//! `<pair>` is one of `cam_intermediate`, `intermediate_tappet`, `retainer_sprag`,
//! `valve_seat` ([`crate::mechanism::PAIRS`]).
//!
//! Positions are in mm with **y mirrored** (the viewer's 2D y axis points down, the
//! world's valve axis opens along −y): a world point (x, y) is logged as (x, −y) and a
//! body angle φ as −φ, so the mechanism appears as drawn on paper, valve at the bottom.

use rerun::{
    Angle, Arrows2D, LineStrips2D, Points2D, RecordingStream, RotationAxisAngle, StateChange,
    Transform3D,
};

use super::recording::{
    BODY_COLOURS, CONTACT_COLOUR, FACE_HALF_LENGTH_MM, FORCE_COLOUR, FORCE_N_PER_MM, RecordRows,
    SIM_TIME, STEP, SeriesColumns, SeriesSpec, log_events_until, row_index, send_self_lock,
};
use crate::coupling::RunOutput;
use crate::geometry::{Vec2, unit};
use crate::mechanism::{
    Body, BodyPose, MechanismSetup, Pair, PerBody, PerPair, flat_follower_outline, valve_head,
};
use crate::scene::Scene;

/// Vertices of the lobe outline drawn (the simulated one has thousands).
const DRAWN_LOBE_VERTICES: usize = 720;
/// Vertex spacing of the drawn output contour over its working range and elsewhere (deg).
const DRAWN_OUTPUT_STEPS_DEG: (f64, f64) = (0.5, 2.0);
/// Length of the drawn follower face (m), centred where the lobe touches it.
const DRAWN_FACE_LENGTH_M: f64 = 40e-3;

/// The label of each body on screen, in [`Body::ALL`]'s order.
const BODY_LABELS: [&str; 5] = [
    "camshaft",
    "intermediate cam",
    "retainer",
    "sprag cam",
    "tappet + valve",
];
/// The frame: slide guide and valve seat (dark grey).
const FRAME_COLOUR: [u8; 3] = [120, 120, 120];
/// Length of the scale bar (mm) and the force of the scale arrow (N).
const SCALE_BAR: (f64, f64) = (10.0, 250.0);
/// Where the labels of the small bodies go, from the body's position at the start
/// (world, m): beside them, so that they do not cover each other.
const LABEL_OFFSETS: [(Body, [f64; 2]); 3] = [
    (Body::IntermediateCam, [-27e-3, -19e-3]),
    (Body::Retainer, [7e-3, 16e-3]),
    (Body::SpragCam, [16e-3, 4e-3]),
];

/// The contact run's own scalar series, after the common ones, in the order of its values.
const OWN_SERIES: [SeriesSpec; 5] = [
    ("self_lock/locked", Some("locked (1) / free (0)")),
    ("self_lock/margin_mm", Some("lock margin (mm)")),
    ("plots/torque_nm/load_contact", Some("load, contact (N·m)")),
    ("plots/torque_nm/load_geometric", Some("load, F·x(θ) (N·m)")),
    (
        "plots/torque_nm/load_power",
        Some("load, power balance (N·m)"),
    ),
];

/// World (m, y up) → recording (mm, y down as the viewer draws it): the valve below the
/// camshaft on screen. Every position, vector and angle of this recording goes through
/// it (angles change sign).
fn mm(p: Vec2) -> [f32; 2] {
    [(p.x * 1e3) as f32, (-p.y * 1e3) as f32]
}

fn closed(points: &[Vec2]) -> Vec<[f32; 2]> {
    let mut v: Vec<[f32; 2]> = points.iter().map(|&p| mm(p)).collect();
    if let Some(&first) = v.first() {
        v.push(first);
    }
    v
}

fn segment(a: Vec2, b: Vec2) -> Vec<[f32; 2]> {
    vec![mm(a), mm(b)]
}

/// The static outlines of each body in its own frame (mm); `lever0`: the lever's pose at
/// the start (to draw its follower face where the lobe touches it).
fn outlines(scene: &Scene, ms: &MechanismSetup, lever0: BodyPose) -> PerBody<Vec<Vec<[f32; 2]>>> {
    let ch = &ms.chain;
    let lobe =
        flat_follower_outline(&ch.lobe, ch.lobe_base, DRAWN_LOBE_VERTICES).unwrap_or_default();
    // The lever: its output contour over the working range and two arms to the pivot
    // (the rest of the closed contour never touches anything and would hide the lobe).
    let (lo, hi) = ms.output_range;
    let (fine, coarse) = DRAWN_OUTPUT_STEPS_DEG;
    let output = ch
        .output_outline(lo, hi, fine.to_radians(), coarse.to_radians())
        .unwrap_or_default();
    let n_work = ((hi - lo) / fine.to_radians()).ceil() as usize;
    let mut lever: Vec<[f32; 2]> = vec![[0.0, 0.0]];
    lever.extend(output.iter().take(n_work + 1).map(|&p| mm(p)));
    lever.push([0.0, 0.0]);
    let m = unit(ch.face_normal);
    let t = Vec2::new(-m.y, m.x);
    let face_mid = m * ch.face_offset;
    // The follower face, drawn about where the lobe touches it.
    let d = ch.cam_axis - lever0.p;
    let (sn, c) = (-lever0.angle).sin_cos();
    let d_lever = Vec2::new(c * d.x - sn * d.y, sn * d.x + c * d.y);
    let along = d_lever.dot(&t);
    let half_face = 0.5 * DRAWN_FACE_LENGTH_M;
    let face = segment(
        face_mid + t * (along - half_face),
        face_mid + t * (along + half_face),
    );
    let s = unit(ms.shift);
    let u = Vec2::new(-s.y, s.x);
    let half = FACE_HALF_LENGTH_MM * 1e-3;
    let back = ms.pivot_offset.dot(&s) * 1.4;
    let retainer_block = vec![
        mm(u * half),
        mm(u * half + s * back),
        mm(-u * half + s * back),
        mm(-u * half),
        mm(u * half),
    ];
    let sprag = closed(scene.profile.outline.vertices());
    let lv = ms.valve_length;
    let tappet = vec![
        vec![
            mm(Vec2::new(-15e-3, 0.0)),
            mm(Vec2::new(15e-3, 0.0)),
            mm(Vec2::new(15e-3, -10e-3)),
            mm(Vec2::new(-15e-3, -10e-3)),
            mm(Vec2::new(-15e-3, 0.0)),
        ],
        segment(Vec2::new(0.0, -10e-3), Vec2::new(0.0, -lv)),
        closed(&valve_head(lv)),
    ];
    PerBody([
        vec![closed(&lobe)],
        vec![lever, face, segment(Vec2::zeros(), face_mid + t * along)],
        vec![retainer_block],
        vec![sprag],
        tappet,
    ])
}

/// Records a contact-load run (see the module docs).
pub fn record_contact_run(
    rec: &RecordingStream,
    scene: &Scene,
    ms: &MechanismSetup,
    out: &RunOutput,
    rows: RecordRows,
) -> Result<(), rerun::RecordingStreamError> {
    let lever0 = out
        .rows
        .first()
        .map_or_else(Default::default, |f| f.reading.poses[Body::IntermediateCam]);
    for (body, strips) in outlines(scene, ms, lever0).0.into_iter().enumerate() {
        rec.log_static(
            format!("mechanism/{}/outline", Body::ALL[body]),
            &LineStrips2D::new(strips)
                .with_colors([BODY_COLOURS[body]])
                .with_labels([BODY_LABELS[body]])
                .with_show_labels(!LABEL_OFFSETS.iter().any(|(b, _)| *b == Body::ALL[body])),
        )?;
    }
    // The small bodies' labels, beside them.
    if let Some(first) = out.rows.first() {
        for (b, [dx, dy]) in LABEL_OFFSETS {
            let p = first.reading.poses[b].p + Vec2::new(dx, dy);
            let i = Body::ALL.iter().position(|x| *x == b).unwrap_or(0);
            rec.log_static(
                format!("mechanism/labels/{b}"),
                &Points2D::new([mm(p)])
                    .with_radii([0.01])
                    .with_colors([BODY_COLOURS[i]])
                    .with_labels([BODY_LABELS[i]])
                    .with_show_labels(true),
            )?;
        }
    }
    let s = unit(ms.shift);
    let u = Vec2::new(-s.y, s.x);
    let half = FACE_HALF_LENGTH_MM * 1e-3;
    rec.log_static(
        "mechanism/retainer/face",
        &LineStrips2D::new([segment(-u * half, u * half)]).with_colors([BODY_COLOURS[2]]),
    )?;
    // The slide guide: two rails along the shift direction beside the retainer, over
    // its travel; the valve seat: the seat face under the closed valve.
    let h0 = out.rows.first().map_or(0.0, |f| f.reading.retainer_h);
    let (a, b) = (s * (h0 + 8e-3), s * (h0 - 12e-3) + ms.pivot_offset * 1.5);
    rec.log_static(
        "mechanism/slide_guide",
        &LineStrips2D::new([
            segment(a + u * (half + 1e-3), b + u * (half + 1e-3)),
            segment(a - u * (half + 1e-3), b - u * (half + 1e-3)),
        ])
        .with_colors([FRAME_COLOUR]),
    )?;
    let tappet0 = out
        .rows
        .first()
        .map_or(Vec2::zeros(), |f| f.reading.poses[Body::Tappet].p);
    let seat_y = tappet0.y - ms.valve_length;
    rec.log_static(
        "mechanism/valve_seat",
        &LineStrips2D::new([
            segment(
                Vec2::new(tappet0.x - 20e-3, seat_y),
                Vec2::new(tappet0.x - 8e-3, seat_y),
            ),
            segment(
                Vec2::new(tappet0.x + 8e-3, seat_y),
                Vec2::new(tappet0.x + 20e-3, seat_y),
            ),
        ])
        .with_colors([FRAME_COLOUR]),
    )?;
    // The scales, left of the valve seat: a bar of 10 mm and the arrow of 500 N.
    let (bar_mm, arrow_n) = SCALE_BAR;
    let corner = Vec2::new(tappet0.x - 35e-3, seat_y);
    rec.log_static(
        "mechanism/scale/length",
        &LineStrips2D::new([segment(corner, corner + Vec2::new(bar_mm * 1e-3, 0.0))])
            .with_colors([[255, 255, 255]])
            .with_labels([format!("{bar_mm} mm")])
            .with_show_labels(true),
    )?;
    let up = Vec2::new(0.0, arrow_n / FORCE_N_PER_MM * 1e-3);
    let origin = corner + Vec2::new(0.0, 4e-3);
    let tip = mm(origin + up);
    let o = mm(origin);
    rec.log_static(
        "mechanism/scale/force",
        &Arrows2D::from_vectors([[tip[0] - o[0], tip[1] - o[1]]])
            .with_origins([o])
            .with_colors([[255, 255, 255]])
            .with_labels([format!("{arrow_n} N")])
            .with_show_labels(true),
    )?;
    let mut series = SeriesColumns::new(&OWN_SERIES);
    series.log_names(rec)?;
    let last = out.samples.len().saturating_sub(1);
    let (mut times, mut steps) = (Vec::new(), Vec::new());
    let mut trans: PerBody<Vec<[f32; 3]>> = PerBody::from_fn(|_| Vec::new());
    let mut rots: PerBody<Vec<RotationAxisAngle>> = PerBody::from_fn(|_| Vec::new());
    let mut points: PerPair<Vec<[f32; 2]>> = PerPair::from_fn(|_| Vec::new());
    let mut vectors: PerPair<Vec<[f32; 2]>> = PerPair::from_fn(|_| Vec::new());
    let mut lengths: PerPair<Vec<usize>> = PerPair::from_fn(|_| Vec::new());
    let (mut patch, mut patch_len, mut feet) = (Vec::new(), Vec::new(), Vec::new());
    let mut was_locked: Option<bool> = None;
    let mut events = out.events.iter().peekable();
    super::recording::skip_events_before(&mut events, rows.from_s);
    for (k, (x, row)) in out.samples.iter().zip(&out.rows).enumerate() {
        let f = &row.reading;
        if !rows.keep(k, x.t, last + 1) {
            continue;
        }
        rec.set_duration_secs(SIM_TIME, x.t);
        rec.set_time_sequence(STEP, k as i64);
        times.push(x.t);
        steps.push(k as i64);
        for (b, p) in f.poses.iter() {
            let q = mm(p.p);
            trans[b].push([q[0], q[1], 0.0]);
            rots[b].push(RotationAxisAngle::new(
                [0.0, 0.0, 1.0],
                Angle::from_radians(-p.angle as f32),
            ));
        }
        for (q, contacts) in f.contacts.iter() {
            lengths[q].push(contacts.len());
            for c in contacts {
                points[q].push(mm(c.point));
                vectors[q].push(mm(c.force * (1e-3 / FORCE_N_PER_MM)));
            }
        }
        let (locked, margin) = match &row.lock {
            Some(l) => {
                patch_len.push(l.patch.len());
                patch.extend(l.patch.iter().map(|&p| mm(p)));
                feet.push(mm(l.foot));
                (l.locked, l.margin)
            }
            None => {
                patch_len.push(0);
                feet.push(mm(s * f.retainer_h));
                (false, f64::NAN)
            }
        };
        if was_locked != Some(locked) {
            rec.log(
                "self_lock/locked",
                &StateChange::single(if locked { "locked" } else { "free" }),
            )?;
            was_locked = Some(locked);
        }
        let a = &row.audit;
        series.push(
            x,
            &[
                f64::from(u8::from(locked)),
                margin * 1e3,
                a.contact,
                a.geometric,
                a.power,
            ],
        );
        log_events_until(rec, &mut events, x.t)?;
    }
    log_events_until(rec, &mut events, f64::INFINITY)?;
    let index = || row_index(&times, &steps);
    series.send(rec, &times, &steps)?;
    for &body in Body::ALL {
        rec.send_columns(
            format!("mechanism/{body}"),
            index(),
            Transform3D::update_fields()
                .with_many_translation(std::mem::take(&mut trans[body]))
                .with_many_rotation_axis_angle(std::mem::take(&mut rots[body]))
                .columns_of_unit_batches()?,
        )?;
    }
    for &q in Pair::ALL {
        rec.send_columns(
            format!("contacts/{q}/points"),
            index(),
            Points2D::new(points[q].iter().copied()).columns(lengths[q].iter().copied())?,
        )?;
        rec.log_static(
            format!("contacts/{q}/points"),
            &Points2D::update_fields()
                .with_colors([CONTACT_COLOUR])
                .with_radii([0.6]),
        )?;
        rec.log_static(
            format!("contacts/{q}/force"),
            &Arrows2D::update_fields()
                .with_colors([FORCE_COLOUR])
                .with_radii([0.25]),
        )?;
        rec.send_columns(
            format!("contacts/{q}/force"),
            index(),
            Arrows2D::from_vectors(vectors[q].iter().copied())
                .with_origins(points[q].iter().copied())
                .columns(lengths[q].iter().copied())?,
        )?;
    }
    send_self_lock(rec, index, &patch, &patch_len, feet, &[])
}
