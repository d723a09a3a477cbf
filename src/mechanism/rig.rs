//! What the rapier rigs share: the contact settings and the turning cam body.
//!
//! Contact settings (docs/model.md, *rapier as we use it*; each a named field of [`RigSettings`]): stiff contact
//! softness (natural frequency in the kHz, damping ratio 1; rapier's default of 30 Hz
//! lets a contact sink by millimetres under hundreds of newtons), no contact recycling
//! (it reuses contact geometry over degrees of cam rotation), one solver iteration (as
//! accurate as more for one contact; the lobe → lever → tappet chain needs inner
//! Gauss–Seidel iterations, [`RigSettings::pgs_iterations`]), no continuous collision
//! detection (nothing moves more than micrometres per step), no gravity (the
//! mechanism's loads are all named).

use rapier2d_f64::na::Unit;
use rapier2d_f64::prelude::*;

use crate::geometry::Vec2;

/// Mass properties of every collider: none (each body's mass and inertia are given
/// explicitly). Given as properties rather than a zero density, or rapier recomputes a
/// polygon's mass properties from its thousands of vertices every step.
pub const NO_MASS: MassProperties = MassProperties {
    local_com: Vector::ZERO,
    inv_mass: 0.0,
    inv_principal_inertia: 0.0,
};

/// Rotational inertia given to bodies whose rotation is locked (the retainer, the
/// tappet; kg·m²): never used, rapier needs a positive one.
pub const LOCKED_ROTATION_INERTIA: f64 = 1.0;

/// Mass and inertia given to a velocity-driven kinematic body (kg, kg·m²): its motion is
/// prescribed, so they are never used — they are given only to put its centre of mass on
/// its axis (measured: else it turns about the outline's centroid).
pub const KINEMATIC_MASS: f64 = 1.0;

/// How far apart two colliders may be for rapier to keep their speculative contact
/// points (m): rapier's `normalized_prediction_distance`, whose default of 0.02 (20 mm
/// with its length unit of 1 m) kept every pair's contact rows in the solve across the
/// whole valve lift (6 mm) and lash (20 µm), where they carry nothing but cost the
/// solver's 16 passes of every step. 0.5 mm is eight fine steps (5e-5 s) of the fastest
/// approach of two bodies in the reference, the valve landing on its seat at 1.24 m/s,
/// so no contact can close unseen within a step. Measured: the reference's contact,
/// every-switch and table-load CSVs are bit for bit the same as with rapier's 20 mm,
/// and a study sample costs 2.3 % fewer instructions (docs/performance-log.md, *Fewer
/// solver rows*).
pub const PREDICTION_DISTANCE_M: f64 = 5e-4;

/// Settings of the rig (SI); defaults in each field's doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigSettings {
    /// Step length (s). Default 1e-4.
    pub dt: f64,
    /// Contact natural frequency (Hz). Default 20 000 (measured: 10–30 kHz).
    pub contact_frequency_hz: f64,
    /// Contact damping ratio. Default 1.
    pub contact_damping_ratio: f64,
    /// Contact recycling (reuse of contact geometry). Default false.
    pub contact_recycling: bool,
    /// Solver iterations (substeps). Default 1.
    pub solver_iterations: usize,
    /// Projected Gauss–Seidel iterations inside each solver iteration. Default 1; a
    /// chain of contacts and joints (lobe → lever → tappet) needs several to converge.
    pub pgs_iterations: usize,
}

impl Default for RigSettings {
    fn default() -> Self {
        Self {
            dt: 1e-4,
            contact_frequency_hz: 20_000.0,
            contact_damping_ratio: 1.0,
            contact_recycling: false,
            solver_iterations: 1,
            pgs_iterations: 1,
        }
    }
}

impl RigSettings {
    /// An empty world with these settings and no gravity.
    pub fn world(&self) -> PhysicsWorld {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        let ip = &mut world.integration_parameters;
        ip.dt = self.dt;
        ip.contact_softness =
            SpringCoefficients::new(self.contact_frequency_hz, self.contact_damping_ratio);
        ip.static_contact_softness = ip.contact_softness;
        ip.contact_recycling = self.contact_recycling;
        ip.num_solver_iterations = self.solver_iterations;
        ip.num_internal_pgs_iterations = self.pgs_iterations;
        ip.normalized_prediction_distance = PREDICTION_DISTANCE_M / ip.length_unit;
        // No continuous collision detection: every body moves micrometres per step, and
        // rapier's automatic CCD recomputed each polygon's centroid from its thousands of
        // vertices every step (8 % of a mechanism run).
        ip.max_ccd_substeps = 0;
        world
    }
}

/// Adds a cam turning at `omega` (rad/s) from angle `theta0` (rad) about the origin
/// ([`add_turning_cam_at`]); returns the collider.
pub fn add_turning_cam(
    world: &mut PhysicsWorld,
    outline: &[Vec2],
    theta0: f64,
    omega: f64,
) -> Option<ColliderHandle> {
    add_turning_cam_at(world, outline, Vec2::zeros(), theta0, omega).map(|(_, c)| c)
}

/// Adds a cam turning at `omega` (rad/s) from angle `theta0` (rad) about `axis` (m): a
/// velocity-driven kinematic body whose centre of mass is put on the axis (else it
/// would turn about the outline's centroid), with the convex `outline` (body frame, m,
/// every vertex kept) as a collider without friction (a caller that wants friction sets
/// it on the returned collider). Returns the body and the collider, or None for an
/// outline rapier refuses.
pub fn add_turning_cam_at(
    world: &mut PhysicsWorld,
    outline: &[Vec2],
    axis: Vec2,
    theta0: f64,
    omega: f64,
) -> Option<(RigidBodyHandle, ColliderHandle)> {
    add_turning_shape_at(
        world,
        SharedShape::new(polygon(outline)?),
        axis,
        theta0,
        omega,
    )
}

/// [`add_turning_cam_at`] with any collider shape.
pub fn add_turning_shape_at(
    world: &mut PhysicsWorld,
    shape: SharedShape,
    axis: Vec2,
    theta0: f64,
    omega: f64,
) -> Option<(RigidBodyHandle, ColliderHandle)> {
    let body = world.bodies.insert(
        RigidBodyBuilder::kinematic_velocity_based()
            .translation(Vector::new(axis.x, axis.y))
            .rotation(theta0)
            .angvel(omega)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                KINEMATIC_MASS,
                KINEMATIC_MASS,
            )),
    );
    let collider = world.colliders.insert_with_parent(
        ColliderBuilder::new(shape)
            .mass_properties(NO_MASS)
            .friction(0.0),
        body,
        &mut world.bodies,
    );
    Some((body, collider))
}

/// A rapier convex polygon keeping every vertex of `outline` (m).
pub fn polygon(outline: &[Vec2]) -> Option<ConvexPolygon> {
    let pts: Vec<Vector> = outline.iter().map(|p| Vector::new(p.x, p.y)).collect();
    ConvexPolygon::from_convex_polyline_unmodified(pts)
}

/// Mass of the retainer in the rigs (kg): an assumption, 50 g of steel.
pub const RETAINER_MASS_KG: f64 = 0.05;

/// Adds the retainer: a dynamic body, its rotation locked, on a prismatic joint to
/// `ground` along the unit shift direction `s` (rapier's pin-slot joint, which is the
/// prismatic joint without its angular row: the locked rotation makes that row carry
/// nothing, and the results are bit for bit the prismatic joint's), its face a half-space without friction (set it on the returned
/// collider for a friction rig) with outward normal `−s` (towards the cam), starting at height `h0` (m) along `s`. Returns the body, the face
/// collider and the prismatic joint.
pub fn add_retainer(
    world: &mut PhysicsWorld,
    ground: RigidBodyHandle,
    s: Vec2,
    h0: f64,
    mass_kg: f64,
) -> (RigidBodyHandle, ColliderHandle, ImpulseJointHandle) {
    let body = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(s.x * h0, s.y * h0))
            .lock_rotations()
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                mass_kg,
                LOCKED_ROTATION_INERTIA,
            )),
    );
    let face = world.colliders.insert_with_parent(
        ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(-s.x, -s.y)))
            .mass_properties(NO_MASS)
            .friction(0.0),
        body,
        &mut world.bodies,
    );
    let joint = world.impulse_joints.insert(
        ground,
        body,
        PinSlotJointBuilder::new(Vector::new(s.x, s.y)),
        true,
    );
    (body, face, joint)
}

/// One solver contact point that carried force over the last step (world, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// The point on the first collider's surface.
    pub point: Vec2,
    /// The force on the first collider: normal plus friction (impulses / dt).
    pub force: Vec2,
    /// The normal part of `force` (N, ≥ 0: contacts only push).
    pub normal: f64,
    /// The friction part of `force` along the contact's tangent `t = perp(n_a)`, `n_a`
    /// the direction the normal force pushes the first collider in (N, signed).
    pub friction: f64,
    /// The unit direction of the normal force on the first collider.
    pub normal_dir: Vec2,
    /// Signed distance between the surfaces at the point (m; negative = penetration).
    pub dist: f64,
}

impl ContactForce {
    /// The friction force vector on the first collider.
    pub fn friction_force(&self) -> Vec2 {
        Vec2::new(-self.normal_dir.y, self.normal_dir.x) * self.friction
    }
}

/// The solver contact points between colliders `a` and `b` over the last step of length
/// `dt`, seen from `a`: each point on `a`'s surface with the force on `a` — its normal
/// impulse along the manifold normal and its friction impulse along the tangent, over
/// `dt`. rapier's contact data give both as applied to the pair's first collider, with
/// the normal force along `−n` (`n` the manifold normal from collider 1 to collider 2)
/// and the friction along `perp(−n)` (its 2-D tangent basis); seen from the second
/// collider both change sign. Points without normal impulse (speculative: predicted, not
/// touching) are excluded.
pub fn contact_forces(
    world: &PhysicsWorld,
    a: ColliderHandle,
    b: ColliderHandle,
    dt: f64,
) -> Vec<ContactForce> {
    let mut out = Vec::new();
    let Some(pair) = world.narrow_phase.contact_pair(a, b) else {
        return out;
    };
    let a_first = pair.collider1 == a;
    let (c1, c2) = (
        &world.colliders[pair.collider1],
        &world.colliders[pair.collider2],
    );
    let sign = if a_first { 1.0 } else { -1.0 };
    if let PairContacts::Rigid(rigid) = &pair.contacts {
        for m in rigid.solver_manifolds() {
            let n = m.data.normal; // from collider 1 to collider 2
            // The normal force on collider 1 pushes it away from collider 2: along −n.
            let dir = Vec2::new(-n.x, -n.y) * sign;
            for c in &m.points {
                if c.data.impulse <= 0.0 {
                    continue; // speculative or separating: no force
                }
                let p = if a_first {
                    c1.position() * c.local_p1
                } else {
                    c2.position() * c.local_p2
                };
                let normal = c.data.impulse / dt;
                let friction = c.data.tangent_impulse[0] / dt;
                let tangent = Vec2::new(-dir.y, dir.x);
                out.push(ContactForce {
                    point: Vec2::new(p.x, p.y),
                    force: dir * normal + tangent * friction,
                    normal,
                    friction,
                    normal_dir: dir,
                    dist: c.dist,
                });
            }
        }
    }
    out
}

/// The deepest penetration (m, ≥ 0) between colliders `a` and `b` over the solver and
/// speculative points of their manifolds.
pub fn penetration(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle) -> f64 {
    let Some(pair) = world.narrow_phase.contact_pair(a, b) else {
        return 0.0;
    };
    let mut depth: f64 = 0.0;
    if let PairContacts::Rigid(rigid) = &pair.contacts {
        for m in &rigid.manifolds {
            for c in &m.points {
                depth = depth.max(-c.dist);
            }
        }
    }
    depth
}

/// The load torque about the origin on the body of collider `cam` from its contact
/// with `other` over the last step of length `dt`, and the total normal force:
/// `Σ (p − axis) × f` over the solver contact points ([`contact_forces`]), friction
/// included.
pub fn contact_load_torque(
    world: &PhysicsWorld,
    cam: ColliderHandle,
    other: ColliderHandle,
    dt: f64,
) -> (f64, f64) {
    contact_forces(world, cam, other, dt)
        .iter()
        .fold((0.0, 0.0), |(t, n), c| {
            (
                t + c.point.x * c.force.y - c.point.y * c.force.x,
                n + c.normal,
            )
        })
}
