//! Self-lock from the actual poses (the geometric check's test applied to the rapier state): the contact
//! set between the sprag cam and the retainer face, the foot of the perpendicular from
//! the actuator axis onto the face, locked or not, and the margin.
//!
//! parry gives the deepest contact between the face (a half-space, passed first: with
//! the polygon first parry 0.31 returned a wrong normal, docs/model.md, *rapier as we use it*) and the cam
//! polygon; the contact set is every cam vertex within `patch_tol` of that depth along
//! the contact normal. With `u` the face direction (the normal turned +90°) and the
//! patch's extreme coordinates `u_lo ≤ u_hi` along it, the foot `f` (the axis projected
//! onto the face line) is locked when `u_lo < f·u < u_hi` for a patch wider than
//! `min_width`; the margin is `min(f·u − u_lo, u_hi − f·u)` (negative outside, and for
//! a single-vertex contact minus the distance from the foot to that vertex).

use rapier2d_f64::parry::query;
use rapier2d_f64::parry::shape::{ConvexPolygon, HalfSpace};
use rapier2d_f64::prelude::*;

use crate::geometry::Vec2;

impl PoseLock {
    /// Held in place by the geometry (self-lock) or by static friction.
    pub fn held(&self) -> bool {
        self.locked || self.friction_held
    }
}

/// Lock state from poses (world frame, m).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseLock {
    /// The contact set on the cam (world points), ordered along the face.
    pub patch: Vec<Vec2>,
    /// Foot of the perpendicular from the axis onto the face.
    pub foot: Vec2,
    /// Whether the foot lies inside a flush patch at least `min_width` wide (self-lock).
    pub locked: bool,
    /// Whether static friction at the face holds the cam where it does not self-lock:
    /// the resultant's arm from the foot (the distance to the contact point, or to the
    /// nearer end of a flush patch) is at most `μ·h` (as `vvl check --friction`; `h` the foot's distance
    /// from the axis). False when `locked`, and without friction.
    pub friction_held: bool,
    /// Distance from the foot to the nearer end of the patch along the face (m).
    pub margin: f64,
    /// Penetration depth at the deepest point (m, positive when touching).
    pub depth: f64,
}

/// Computes the lock state of the cam polygon `poly` (cam frame; the rapier collider's
/// shape) at `cam_pose`, against a face through `face_point` with outward normal
/// `face_normal` (unit, pointing away from the retainer, i.e. towards the cam), about the
/// axis `axis`. Returns None when parry finds no contact within `prediction` (m).
#[allow(clippy::too_many_arguments)]
pub fn pose_lock(
    poly: &ConvexPolygon,
    cam_pose: &Pose,
    face_point: Vec2,
    face_normal: Vec2,
    axis: Vec2,
    prediction: f64,
    patch_tol: f64,
    min_width: f64,
) -> Option<PoseLock> {
    let n = Vector::new(face_normal.x, face_normal.y);
    let half = HalfSpace::new(n);
    let face_pose = Pose::from_translation(Vector::new(face_point.x, face_point.y));
    let contact = query::contact(&face_pose, &half, cam_pose, poly, prediction).ok()??;
    let depth = -contact.dist;
    // Signed distance of each cam vertex above the face plane, along the normal.
    let world: Vec<Vec2> = poly
        .points()
        .iter()
        .map(|p| {
            let w = cam_pose * *p;
            Vec2::new(w.x, w.y)
        })
        .collect();
    let d = |p: &Vec2| (p.x - face_point.x) * n.x + (p.y - face_point.y) * n.y;
    let dmin = world.iter().map(d).fold(f64::INFINITY, f64::min);
    let u = Vec2::new(-n.y, n.x);
    let along = |p: &Vec2| p.x * u.x + p.y * u.y;
    let mut patch: Vec<Vec2> = world
        .into_iter()
        .filter(|p| d(p) <= dmin + patch_tol)
        .collect();
    patch.sort_by(|a, b| along(a).total_cmp(&along(b)));
    // Foot: the axis projected onto the face line.
    let s_axis = (axis.x - face_point.x) * n.x + (axis.y - face_point.y) * n.y;
    let foot = Vec2::new(axis.x - s_axis * n.x, axis.y - s_axis * n.y);
    let (lo, hi) = (along(patch.first()?), along(patch.last()?));
    let f = along(&foot);
    let margin = (f - lo).min(hi - f);
    Some(PoseLock {
        locked: hi - lo >= min_width && margin > 0.0,
        friction_held: false,
        margin,
        foot,
        patch,
        depth,
    })
}
