//! The whole mechanism as rapier2d-f64 rigid bodies: camshaft, intermediate
//! cam (lever), retainer on its slide guide, sprag cam + vane rotor, tappet/valve, and the
//! valve seat — every contact a rapier contact between colliders built from the profile
//! files.
//!
//! World frame = the sprag cam's frame (actuator axis at the origin). Bodies, joints and
//! loads:
//!
//! | body | kind | joint | loads |
//! |---|---|---|---|
//! | camshaft | velocity-driven kinematic, centre of mass on its axis `C` | — | turns at crank speed / 2 |
//! | lever | dynamic, mass `m_l`, inertia `I_l` about the pivot (centre of mass on the pivot) | revolute to the retainer at the pivot | return spring `T = T₀ + k_r·ψ'` towards the lobe |
//! | retainer | dynamic, rotation locked | prismatic to the ground along the shift direction `s` | preload `F_p` onto the sprag cam |
//! | sprag cam | dynamic, inertia of rotor + cam | revolute to the ground, limits = end stops; a motor-only joint | hydraulic torque, friction |
//! | tappet/valve | dynamic, rotation and x translation locked (a slide along y) | — | valve spring `F₀ + k·x_v` upwards |
//!
//! The retainer's slide guide is rapier's pin-slot joint (the prismatic joint without its
//! angular row: the retainer's rotation is locked on the body, so that row never
//! carried an impulse — the runs are bit for bit those with the prismatic joint), and
//! the tappet needs no joint at all, its guide along the world's y axis being the
//! body's locked axes. The hydraulics' implicit stiffness and damping act through a
//! second joint on the sprag cam that has only its angular motor (no positional rows,
//! which would repeat the hinge's). Each row removed is one fewer in every one of the
//! solver's 16 passes per step: with the valve head's single contact point (below) the
//! rapier step costs 18 % fewer instructions (docs/performance-log.md, *Fewer solver
//! rows*).
//!
//! Colliders and contact pairs ([`Pair`]; collision groups let each collider touch only
//! its partner, [`pair_groups`]): lobe polygon ↔ lever follower face (half-space) =
//! `cam_intermediate`; lever output contour polygon ↔ tappet face (half-space) =
//! `intermediate_tappet`; sprag polygon ↔ retainer face (half-space) = `retainer_sprag`;
//! valve head ↔ seat (ground half-space) = `valve_seat`. The valve head's collider is
//! a disc of the plate's thickness whose top is the plate's upper face at the stem's
//! axis: the tappet can only slide along y, so the seat is one contact point (the
//! plate's two corners were two, which split the same force) and the seat's friction
//! acts on nothing (the tappet cannot move sideways). Recordings draw the plate.
//!
//! **Friction.** Every pair has its Coulomb coefficient `μ` (`mechanism.friction.<pair>`,
//! given to both colliders; rapier's Coulomb cone per contact point, static and
//! sliding alike). The slide guide's friction is `μ_g` times its lateral reaction: the
//! guide's prismatic joint carries a velocity motor (target 0) whose force limit is
//! `μ_g·|N|`, `N` the lateral reaction of the previous step (its joint impulse over the
//! step) — a lag of one step. The rotor's seal friction is the sprag hinge's motor
//! (Coulomb, `hydraulics.rotor.coulomb_friction_nm`) plus the body's viscous damping.
//!
//! Springs are applied by hand at mid-step (`x + v·dt/2`, docs/model.md, *rapier as we use it*). The contact
//! settings are [`super::RigSettings`]' named fields. The three polygons are
//! [`FastPolygon`]s: parry's own scans every vertex for each support query and AABB.

use std::sync::Arc;

use rapier2d_f64::na::Unit;
use rapier2d_f64::prelude::*;

use super::fast_polygon::FastPolygon;
use super::frame::{Body, BodyPose, Pair, PerBody, PerPair, StepLoad, StepReading};
use super::lobe::flat_follower_outline;
use super::pose_lock::PoseLock;
use super::rig::{
    self, LOCKED_ROTATION_INERTIA, NO_MASS, add_turning_shape_at, contact_forces, penetration,
    polygon,
};
use super::setup::{
    MechanismError, MechanismSetup, Polygon, VALVE_HEAD_HALF_WIDTH_M, VALVE_HEAD_THICKNESS_M,
};
use crate::geometry::{Outline, SupportMap, Vec2, unit};
use crate::hydraulics::RotorDynamics;

/// Translational mass of the sprag cam body (kg). It turns on a revolute joint to the
/// ground, so its mass never moves anything; rapier needs a positive one.
pub const SPRAG_BODY_MASS_KG: f64 = 0.1;

/// Damping factor of the sprag hinge's velocity motor that holds the rotor at rest up
/// to the Coulomb friction torque (rapier's `motor_velocity(0, factor)`): far above the
/// rotor's own damping, so the motor sticks until its force limit is reached.
pub const COULOMB_MOTOR_GAIN: f64 = 1e6;

/// The component of a prismatic joint's impulses that is its transverse (locked linear)
/// axis: `JointAxis::LinY` in the joint frame.
const GUIDE_LATERAL_AXIS: usize = 1;

/// The lateral reaction (N, ≥ 0) of the prismatic joint `guide` over the last step: its
/// transverse impulse is the last substep's, so it is divided by the substep's length.
fn guide_reaction(world: &PhysicsWorld, guide: ImpulseJointHandle, step: f64) -> f64 {
    let ip = &world.integration_parameters;
    let substep = step / ip.num_solver_iterations.max(1) as f64;
    world
        .impulse_joints
        .get(guide)
        .map_or(0.0, |j| (j.impulses[GUIDE_LATERAL_AXIS] / substep).abs())
}

/// The collision groups of a pair's first and second collider: pair `k` owns group bits
/// `2k` (first) and `2k + 1` (second), and each collider sees only its partner's bit.
pub fn pair_groups(pair: Pair) -> [InteractionGroups; 2] {
    let (a, b) = (1u32 << (2 * pair.index()), 1u32 << (2 * pair.index() + 1));
    let groups = |member: u32, filter: u32| {
        InteractionGroups::new(
            Group::from_bits_truncate(member),
            Group::from_bits_truncate(filter),
            InteractionTestMode::And,
        )
    };
    [groups(a, b), groups(b, a)]
}

/// The rapier handles of the mechanism.
struct Handles {
    bodies: PerBody<RigidBodyHandle>,
    /// Colliders per pair: (first, second).
    pairs: PerPair<(ColliderHandle, ColliderHandle)>,
    /// The second sprag hinge whose force-based motor carries the implicit hydraulic
    /// stiffness and damping.
    linear_motor: ImpulseJointHandle,
    /// The retainer's slide guide (prismatic joint), whose motor is its friction.
    guide: ImpulseJointHandle,
}

/// The rapier mechanism.
pub struct Mechanism {
    /// The rapier world.
    pub world: PhysicsWorld,
    h: Handles,
    setup: MechanismSetup,
    map: Arc<SupportMap>,
    sprag_poly: FastPolygon,
    s: Vec2,
    tappet_y0: f64,
    /// Lobe outline (camshaft frame, m).
    pub lobe_outline: Vec<Vec2>,
    /// Output contour outline (lever frame, m).
    pub output_outline: Vec<Vec2>,
    /// Simulated time (s): steps × dt (no accumulated rounding).
    pub t: f64,
    /// Steps of the fine length `dt` (`mechanism.step_s`) taken so far.
    steps: u64,
    /// The fine step (s).
    fine_dt: f64,
    /// The next step's length in fine steps ([`Self::set_step_multiple`]).
    multiple: u64,
    /// The last step's length (s): the impulses rapier keeps are over it.
    last_dt: f64,
}

/// Adds to `body` the collider of side `side` (0: the pair's first, 1: its second) of
/// contact pair `pair`: no mass of its own, the pair's collision groups and friction.
fn attach(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
    builder: ColliderBuilder,
    (pair, side): (Pair, usize),
    body: RigidBodyHandle,
) -> ColliderHandle {
    world.colliders.insert_with_parent(
        builder
            .mass_properties(NO_MASS)
            .friction(setup.friction[pair])
            .collision_groups(pair_groups(pair)[side]),
        body,
        &mut world.bodies,
    )
}

/// Gives an existing collider the pair's groups and friction (for the colliders the
/// rigs' builders made).
fn join_pair(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
    collider: ColliderHandle,
    (pair, side): (Pair, usize),
) {
    let c = &mut world.colliders[collider];
    c.set_collision_groups(pair_groups(pair)[side]);
    c.set_friction(setup.friction[pair]);
}

fn halfspace(normal: Vec2) -> ColliderBuilder {
    ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(normal.x, normal.y)))
}

/// What the parts of the constructor hand on to each other.
struct Parts {
    ground: RigidBodyHandle,
    retainer: RigidBodyHandle,
    /// Retainer position at the start (m).
    h0: f64,
    pivot: Vec2,
}

impl Mechanism {
    /// Builds the world at rest: sprag cam at `theta0`, retainer on it, lever on the lobe
    /// at the camshaft's start angle, valve on its seat. `sprag` is the sprag cam's
    /// outline and `map` its support map (the profile check's, shared).
    pub fn new(
        setup: &MechanismSetup,
        sprag: &Outline,
        map: &Arc<SupportMap>,
        rotor: &RotorDynamics,
        theta0: f64,
    ) -> Result<Self, MechanismError> {
        let map = Arc::clone(map);
        let mut world = setup.rig.world();
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let (camshaft, lobe, lobe_outline) = add_camshaft(&mut world, setup)?;
        let (sprag, sprag_col, sprag_poly, linear_motor) =
            add_sprag(&mut world, setup, ground, sprag, rotor, theta0)?;
        let h0 = map.query(setup.shift - theta0).h;
        let (retainer, face, guide) = add_retainer(&mut world, ground, setup, h0);
        let parts = Parts {
            ground,
            retainer,
            h0,
            pivot: setup.pivot_at(h0),
        };
        let (lever, lever_face, output, output_outline) = add_lever(&mut world, setup, &parts)?;
        let (tappet, tappet_face, head, tappet_y0) = add_tappet(&mut world, setup, &parts);
        let seat = add_seat(&mut world, setup, &parts, tappet_y0);
        Ok(Self {
            world,
            h: Handles {
                bodies: PerBody([camshaft, lever, retainer, sprag, tappet]),
                pairs: PerPair([
                    (lobe, lever_face),
                    (output, tappet_face),
                    (sprag_col, face),
                    (head, seat),
                ]),
                linear_motor,
                guide,
            },
            setup: setup.clone(),
            map,
            sprag_poly,
            s: unit(setup.shift),
            tappet_y0,
            lobe_outline,
            output_outline,
            t: 0.0,
            steps: 0,
            fine_dt: setup.rig.dt,
            multiple: 1,
            last_dt: setup.rig.dt,
        })
    }
}

/// The camshaft: a velocity-driven kinematic body turning about its axis, the lobe
/// polygon its collider. Returns the body, the collider and the lobe outline.
fn add_camshaft(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
) -> Result<(RigidBodyHandle, ColliderHandle, Vec<Vec2>), MechanismError> {
    let ch = &setup.chain;
    let outline = flat_follower_outline(&ch.lobe, ch.lobe_base, setup.lobe_vertices)
        .map_err(MechanismError::Lobe)?;
    let shape = SharedShape::new(FastPolygon::new(
        polygon(&outline).ok_or(MechanismError::Polygon(Polygon::Lobe))?,
    ));
    let (body, lobe) =
        add_turning_shape_at(world, shape, ch.cam_axis, setup.cam_angle0, setup.cam_speed)
            .ok_or(MechanismError::Polygon(Polygon::Lobe))?;
    join_pair(world, setup, lobe, (Pair::CamIntermediate, 0));
    Ok((body, lobe, outline))
}

/// The sprag cam + rotor: a hinge to the ground with the end stops as its limits and
/// the Coulomb friction as its velocity motor; a second joint, with no positional rows
/// (the hinge holds the axis), carries the implicit hydraulic stiffness and damping in
/// a force-based angular motor (rapier has one motor per axis and joint). Returns the
/// body, its collider, its polygon and the second joint.
///
/// Measured and not kept: the sprag body's translations locked instead of the hinge's
/// two positional rows (−8 % of a run's instructions). The rigid axis makes the
/// collapse of a2's cavity in the high → middle switch harder (the cam swings back
/// onto it after a valve event), and its pressure pulse came out 1.5 MPa at the 5e-5 s
/// coupling step against 0.36 MPa at half of it (the hinge's rows: 0.35 and 0.28):
/// not converged in the step, so the hinge stays.
fn add_sprag(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
    ground: RigidBodyHandle,
    outline: &Outline,
    rotor: &RotorDynamics,
    theta0: f64,
) -> Result<
    (
        RigidBodyHandle,
        ColliderHandle,
        FastPolygon,
        ImpulseJointHandle,
    ),
    MechanismError,
> {
    let body = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .rotation(theta0)
            .angular_damping(rotor.viscous_nm_s / rotor.inertia_kg_m2)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                SPRAG_BODY_MASS_KG,
                rotor.inertia_kg_m2,
            )),
    );
    let poly = FastPolygon::new(
        polygon(outline.vertices()).ok_or(MechanismError::Polygon(Polygon::Sprag))?,
    );
    let collider = attach(
        world,
        setup,
        ColliderBuilder::new(SharedShape::new(poly.clone())),
        (Pair::RetainerSprag, 0),
        body,
    );
    world.impulse_joints.insert(
        ground,
        body,
        RevoluteJointBuilder::new()
            .limits([rotor.swing.0, rotor.swing.1])
            .motor_velocity(0.0, COULOMB_MOTOR_GAIN)
            .motor_max_force(rotor.coulomb_nm),
        true,
    );
    let linear_motor = world.impulse_joints.insert(
        ground,
        body,
        GenericJointBuilder::new(JointAxesMask::empty())
            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .set_motor(JointAxis::AngX, theta0, 0.0, 0.0, 0.0)
            .motor_max_force(JointAxis::AngX, f64::MAX),
        true,
    );
    Ok((body, collider, poly, linear_motor))
}

/// The retainer on the slide guide (a prismatic joint along the shift direction, whose
/// velocity motor is the guide's friction), its face a half-space on the sprag cam at
/// height `h0` ([`rig::add_retainer`]). Returns the body, the face and the guide joint.
fn add_retainer(
    world: &mut PhysicsWorld,
    ground: RigidBodyHandle,
    setup: &MechanismSetup,
    h0: f64,
) -> (RigidBodyHandle, ColliderHandle, ImpulseJointHandle) {
    let (body, face, guide) =
        rig::add_retainer(world, ground, unit(setup.shift), h0, setup.retainer_mass);
    join_pair(world, setup, face, (Pair::RetainerSprag, 1));
    if let Some(j) = world.impulse_joints.get_mut(guide, false) {
        // Friction: hold the sliding speed at 0 up to a force limit set each step.
        j.data
            .set_motor_velocity(JointAxis::LinX, 0.0, COULOMB_MOTOR_GAIN);
        j.data.set_motor_max_force(JointAxis::LinX, 0.0);
    }
    (body, face, guide)
}

/// The lever on the pivot, resting on the lobe: its flat follower face (a half-space)
/// and its output contour polygon, a revolute joint to the retainer. Returns the body,
/// the face, the output contour collider and its outline.
fn add_lever(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
    parts: &Parts,
) -> Result<(RigidBodyHandle, ColliderHandle, ColliderHandle, Vec<Vec2>), MechanismError> {
    let ch = &setup.chain;
    let pivot = parts.pivot;
    let psi0 = setup.rest_lever_angle(parts.h0)?;
    let lever = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(pivot.x, pivot.y))
            .rotation(psi0)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                setup.lever_mass,
                setup.lever_inertia,
            )),
    );
    let m = unit(ch.face_normal);
    let face = attach(
        world,
        setup,
        halfspace(m).translation(Vector::new(m.x * ch.face_offset, m.y * ch.face_offset)),
        (Pair::CamIntermediate, 1),
        lever,
    );
    let (lo, hi) = setup.output_range;
    let outline = ch
        .output_outline(lo, hi, setup.output_fine_step, setup.output_coarse_step)
        .map_err(MechanismError::OutputContour)?;
    let output = attach(
        world,
        setup,
        ColliderBuilder::new(SharedShape::new(FastPolygon::new(
            polygon(&outline).ok_or(MechanismError::Polygon(Polygon::Output))?,
        ))),
        (Pair::IntermediateTappet, 0),
        lever,
    );
    world.impulse_joints.insert(
        parts.retainer,
        lever,
        RevoluteJointBuilder::new()
            .local_anchor1(Vector::new(setup.pivot_offset.x, setup.pivot_offset.y))
            .local_anchor2(Vector::ZERO),
        true,
    );
    Ok((lever, face, output, outline))
}

/// The tappet and valve, closed: the tappet face one lash below the output contour's
/// base arc, the valve head at the end of the stem; the body's rotation and x
/// translation locked, so it slides along the valve axis (y) with no joint. Returns
/// the body, the face, the head and the face's rest height.
fn add_tappet(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
    parts: &Parts,
) -> (RigidBodyHandle, ColliderHandle, ColliderHandle, f64) {
    let ch = &setup.chain;
    let y0 = parts.pivot.y - ch.output_base - ch.lash;
    let tappet = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(setup.tappet_x, y0))
            .locked_axes(LockedAxes::ROTATION_LOCKED | LockedAxes::TRANSLATION_LOCKED_X)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                setup.tappet_mass,
                LOCKED_ROTATION_INERTIA,
            )),
    );
    let face = attach(
        world,
        setup,
        halfspace(Vec2::new(0.0, 1.0)),
        (Pair::IntermediateTappet, 1),
        tappet,
    );
    let head = attach(
        world,
        setup,
        ColliderBuilder::ball(0.5 * VALVE_HEAD_THICKNESS_M).translation(Vector::new(
            0.0,
            -setup.valve_length - 0.5 * VALVE_HEAD_THICKNESS_M,
        )),
        (Pair::ValveSeat, 0),
        tappet,
    );
    (tappet, face, head, y0)
}

/// The valve seat: a ground half-space under the closed valve head.
fn add_seat(
    world: &mut PhysicsWorld,
    setup: &MechanismSetup,
    parts: &Parts,
    tappet_y0: f64,
) -> ColliderHandle {
    attach(
        world,
        setup,
        halfspace(Vec2::new(0.0, -1.0))
            .translation(Vector::new(setup.tappet_x, tappet_y0 - setup.valve_length)),
        (Pair::ValveSeat, 1),
        parts.ground,
    )
}

/// The valve head in the tappet frame (m, counter-clockwise): a plate of
/// [`VALVE_HEAD_THICKNESS_M`] whose upper face is `valve_length` below the tappet face.
/// Recordings draw it; its collider is a disc touching the seat at the plate's upper
/// face on the stem's axis ([`Mechanism::new`]: one contact point for a body that only
/// slides along y).
pub fn valve_head(valve_length: f64) -> [Vec2; 4] {
    let (w, lv) = (VALVE_HEAD_HALF_WIDTH_M, valve_length);
    [
        Vec2::new(-w, -lv - VALVE_HEAD_THICKNESS_M),
        Vec2::new(w, -lv - VALVE_HEAD_THICKNESS_M),
        Vec2::new(w, -lv),
        Vec2::new(-w, -lv),
    ]
}

impl Mechanism {
    /// The parameters.
    pub fn setup(&self) -> &MechanismSetup {
        &self.setup
    }

    fn body(&self, b: Body) -> &RigidBody {
        &self.world.bodies[self.h.bodies[b]]
    }

    /// The sprag cam's swing angle θ (rad) and speed (rad/s).
    pub fn sprag_state(&self) -> (f64, f64) {
        let b = self.body(Body::SpragCam);
        (b.rotation().angle(), b.angvel())
    }

    /// The retainer's position along the shift direction (m).
    pub fn retainer_h(&self) -> f64 {
        let p = self.body(Body::Retainer).translation();
        p.x * self.s.x + p.y * self.s.y
    }

    /// The valve's lift above its seat (m) and its opening speed (m/s).
    fn valve(&self) -> (f64, f64) {
        let b = self.body(Body::Tappet);
        (self.tappet_y0 - b.translation().y, -b.linvel().y)
    }

    /// Sets the loads for the next step: the hydraulic torque `drive` (N·m) explicit, and
    /// its linear part `k(θ₀ − θ) + c(θ'₀ − θ')` implicit in the force-based motor
    /// (`k` N·m/rad, `c` N·m·s/rad, about the current θ₀, θ'₀); the springs at mid-step.
    pub fn apply(&mut self, drive: f64, k: f64, c: f64) {
        let dt = self.world.integration_parameters.dt;
        let (theta, omega) = self.sprag_state();
        if let Some(j) = self.world.impulse_joints.get_mut(self.h.linear_motor, true) {
            j.data.set_motor(JointAxis::AngX, theta, omega, k, c);
        }
        let guide_limit = self.setup.guide_friction * self.guide_reaction();
        if let Some(j) = self.world.impulse_joints.get_mut(self.h.guide, true) {
            j.data.set_motor_max_force(JointAxis::LinX, guide_limit);
        }
        let sp = &self.setup;
        let b = &mut self.world.bodies[self.h.bodies[Body::SpragCam]];
        b.reset_torques(true);
        b.add_torque(drive, true);
        let b = &mut self.world.bodies[self.h.bodies[Body::Retainer]];
        b.reset_forces(true);
        b.add_force(
            Vector::new(
                -self.s.x * sp.retainer_preload,
                -self.s.y * sp.retainer_preload,
            ),
            true,
        );
        // The return spring at its end's mid-step position, applied at that end.
        let b = &mut self.world.bodies[self.h.bodies[Body::IntermediateCam]];
        let p = sp.return_spring.point;
        let q = b.position() * Vector::new(p.x, p.y);
        let v = b.velocity_at_point(q);
        let q_mid = Vec2::new(q.x + 0.5 * dt * v.x, q.y + 0.5 * dt * v.y);
        let f = sp.return_spring.force(q_mid);
        b.reset_forces(true);
        b.reset_torques(true);
        b.add_force_at_point(Vector::new(f.x, f.y), q, true);
        let (x, v) = self.valve();
        let f = sp.valve_preload + sp.valve_rate * (x + 0.5 * dt * v);
        let b = &mut self.world.bodies[self.h.bodies[Body::Tappet]];
        b.reset_forces(true);
        b.add_force(Vector::new(0.0, f), true);
    }

    /// The slide guide's lateral reaction on the retainer over the last step (N, ≥ 0):
    /// the impulse of the prismatic joint's locked transverse axis, which rapier keeps
    /// per substep, over the substep's length.
    pub fn guide_reaction(&self) -> f64 {
        guide_reaction(&self.world, self.h.guide, self.last_dt)
    }

    /// Makes the next steps `n` fine steps long (`n · mechanism.step_s`; 1: the fine
    /// step). Set before [`Self::apply`]: the mid-step springs and the step use it, and
    /// [`Self::read`] divides the step's impulses by it.
    pub fn set_step_multiple(&mut self, n: u64) {
        let n = n.max(1);
        self.multiple = n;
        self.world.integration_parameters.dt = n as f64 * self.fine_dt;
    }

    /// The lever's angle ψ (rad, the chain's convention: the body's rotation).
    pub fn lever_angle(&self) -> f64 {
        self.body(Body::IntermediateCam).rotation().angle()
    }

    /// Fine steps taken so far.
    pub fn fine_steps(&self) -> u64 {
        self.steps
    }

    /// One rapier step; returns what it produced.
    pub fn step(&mut self) -> StepReading {
        let theta_before = self.step_rapier();
        self.read(theta_before)
    }

    /// One rapier step alone; returns the sprag angle at its start (for [`Self::read`]).
    pub fn step_rapier(&mut self) -> f64 {
        let (theta_before, _) = self.sprag_state();
        self.world.step();
        self.last_dt = self.world.integration_parameters.dt;
        self.steps += self.multiple;
        self.t = self.steps as f64 * self.fine_dt;
        theta_before
    }

    /// What the last step produced; `theta_before`: the sprag angle at its start.
    pub fn read(&self, theta_before: f64) -> StepReading {
        let dt = self.world.integration_parameters.dt;
        let poses = self.h.bodies.map(|h| {
            let b = &self.world.bodies[h];
            let p = b.translation();
            BodyPose {
                p: Vec2::new(p.x, p.y),
                angle: b.rotation().angle(),
            }
        });
        let contacts = self
            .h
            .pairs
            .map(|(a, b)| contact_forces(&self.world, a, b, dt));
        let pair_force = PerPair::from_fn(|p| contacts[p].iter().map(|c| c.normal).sum::<f64>());
        let pair_friction =
            PerPair::from_fn(|p| contacts[p].iter().map(|c| c.friction).sum::<f64>());
        let penetration = self.h.pairs.map(|(a, b)| penetration(&self.world, a, b));
        let (theta, omega) = self.sprag_state();
        // The sprag contact points were found at the start of the step, when the cam
        // stood at theta_before; the arm is taken there too.
        let sprag = &contacts[Pair::RetainerSprag];
        let torque: f64 = sprag
            .iter()
            .map(|c| c.point.x * c.force.y - c.point.y * c.force.x)
            .sum();
        let friction: f64 = sprag
            .iter()
            .map(|c| {
                let f = c.friction_force();
                c.point.x * f.y - c.point.y * f.x
            })
            .sum();
        let normal = pair_force[Pair::RetainerSprag];
        let arm = self.map.query(self.setup.shift - theta_before).arm;
        let (valve_lift, valve_speed) = self.valve();
        StepReading {
            t: self.t,
            lever_angle: -poses[Body::IntermediateCam].angle,
            poses,
            contacts,
            pair_force,
            pair_friction,
            penetration,
            load: StepLoad {
                contact: torque,
                friction,
                geometric: normal * arm,
                normal_force: normal,
            },
            turn: theta - theta_before,
            valve_lift,
            valve_speed,
            retainer_h: self.retainer_h(),
            theta,
            omega,
        }
    }

    /// The reading of the current state without stepping (no turn).
    pub fn reading(&self) -> StepReading {
        let (theta, _) = self.sprag_state();
        self.read(theta)
    }

    /// Self-lock from the current poses: parry's deepest contact between the retainer
    /// face (a half-space, passed first: docs/model.md, *rapier as we use it*) and the sprag polygon gives the
    /// depth and, off a facet, the contact point; the foot of the perpendicular is the
    /// axis projected onto the face; the contact set is the sprag edge lying flush on the
    /// face to within `patch_tol` (its two ends at depths within that of each other: the
    /// rapier contact is compliant and the end stop lets the cam tilt by thousandths of a
    /// degree), if it is at least `min_width` long, else parry's contact point. Locked
    /// when the foot lies inside a flush patch; margin = distance from the foot to the
    /// nearer end (negative outside). Off a lock, friction-held when the resultant's arm
    /// `−margin` is at most `μ·h` (`μ` of `retainer_sprag`, `h` the retainer position).
    pub fn lock_state(&self) -> Option<PoseLock> {
        let (theta, _) = self.sprag_state();
        let h = self.retainer_h();
        let cam = &self.world.colliders[self.h.pairs[Pair::RetainerSprag].0];
        let n = Vector::new(-self.s.x, -self.s.y);
        let face_pose = Pose::from_translation(Vector::new(self.s.x * h, self.s.y * h));
        let contact = rapier2d_f64::parry::query::contact(
            &face_pose,
            &rapier2d_f64::parry::shape::HalfSpace::new(n),
            cam.position(),
            &self.sprag_poly,
            1e-3,
        )
        .ok()??;
        // The foot: the axis projected onto the face line.
        let foot = self.s * h;
        let p = Vec2::new(contact.point2.x, contact.point2.y);
        let u = Vec2::new(-self.s.y, self.s.x);
        let mut lock = PoseLock {
            patch: vec![p],
            foot,
            locked: false,
            friction_held: false,
            margin: -(p - foot).dot(&u).abs(),
            depth: -contact.dist,
        };
        let alpha = self.setup.shift - theta;
        if let Some((e, x_lo, x_hi)) = self.map.flush_edge(alpha, self.setup.patch_tol)
            && x_hi - x_lo >= self.setup.min_width
        {
            let corners = self.map.corners();
            let n = corners.len();
            let (c, sn) = (theta.cos(), theta.sin());
            let world = |p: Vec2| Vec2::new(c * p.x - sn * p.y, sn * p.x + c * p.y);
            lock.patch = vec![world(corners[e]), world(corners[(e + 1) % n])];
            lock.margin = (-x_lo).min(x_hi);
            lock.locked = lock.margin > 0.0;
        }
        // Off a lock, static friction holds the cam while the resultant's arm (−margin)
        // is within μ·h.
        let mu = self.setup.friction[Pair::RetainerSprag];
        lock.friction_held = !lock.locked && -lock.margin <= mu * h;
        Some(lock)
    }

    /// Pins the retainer (and so the pivot) where it is: the kinematics tests' "pivot
    /// fixed" (the sprag cam then carries nothing).
    pub fn fix_pivot(&mut self) {
        let h = self.h.bodies[Body::Retainer];
        self.world.bodies[h].set_body_type(RigidBodyType::Fixed, true);
    }

    /// Holds the sprag cam where it is (the table load's lock cycles: the load of the
    /// valve train on a sprag cam that does not turn).
    pub fn fix_sprag(&mut self) {
        let h = self.h.bodies[Body::SpragCam];
        self.world.bodies[h].set_body_type(RigidBodyType::Fixed, true);
    }

    /// The pivot (world, m).
    pub fn pivot(&self) -> Vec2 {
        let p = self.body(Body::IntermediateCam).translation();
        Vec2::new(p.x, p.y)
    }

    /// The closed valve's tappet face height (m).
    pub fn tappet_rest_y(&self) -> f64 {
        self.tappet_y0
    }
}

#[cfg(test)]
mod tests {
    use super::super::rig::RigSettings;
    use super::*;

    /// The slide guide's reaction read from its joint impulse equals the lateral force
    /// applied to the retainer, whatever the number of substeps (the friction limit of the
    /// guide is set from it).
    #[test]
    fn guide_reaction_is_the_lateral_force() {
        for substeps in [1, 4] {
            let settings = RigSettings {
                dt: 5e-5,
                solver_iterations: substeps,
                pgs_iterations: 4,
                ..RigSettings::default()
            };
            let mut world = settings.world();
            let ground = world.bodies.insert(RigidBodyBuilder::fixed());
            let s = unit(180f64.to_radians());
            let (body, _, guide) = rig::add_retainer(&mut world, ground, s, 10e-3, 0.05);
            let lateral = Vec2::new(-s.y, s.x) * 37.0;
            for _ in 0..20 {
                let b = &mut world.bodies[body];
                b.reset_forces(true);
                b.add_force(Vector::new(lateral.x, lateral.y), true);
                world.step();
            }
            let reaction = super::guide_reaction(&world, guide, 5e-5);
            assert!(
                (reaction - 37.0).abs() < 1e-6 * 37.0,
                "{substeps} substeps: {reaction} N for 37 N"
            );
        }
    }
}
