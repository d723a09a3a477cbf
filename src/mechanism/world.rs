//! The whole mechanism as rapier2d-f64 rigid bodies (SPEC §2): camshaft, intermediate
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
//! | sprag cam | dynamic, inertia of rotor + cam | revolute to the ground, limits = end stops | hydraulic torque, friction |
//! | tappet/valve | dynamic, rotation locked | prismatic along y | valve spring `F₀ + k·x_v` upwards |
//!
//! Colliders and contact pairs (collision groups let each collider touch only its
//! partner): lobe polygon ↔ lever follower face (half-space) = `cam_intermediate`;
//! lever output contour polygon ↔ tappet face (half-space) = `intermediate_tappet`;
//! sprag polygon ↔ retainer face (half-space) = `retainer_sprag`; valve head (rectangle)
//! ↔ seat (ground half-space) = `valve_seat`. All frictionless (a simplification: the
//! retainer–sprag friction that helps the lock is left out, so lock margins are the
//! frictionless ones of `vvl check`).
//!
//! Springs are applied by hand at mid-step (`x + v·dt/2`, NOTES-rapier). The contact
//! settings are [`RigSettings`]' named fields. The three polygons are
//! [`FastPolygon`]s: parry's own scans every vertex for each support query and AABB.

use rapier2d_f64::na::Unit;
use rapier2d_f64::prelude::*;

use super::chain::Chain;
use super::fast_polygon::FastPolygon;
use super::lobe::{LobeError, flat_follower_outline};
use super::pose_lock::PoseLock;
use super::rig::{
    ContactForce, NO_MASS, RigSettings, add_turning_shape_at, contact_forces, penetration, polygon,
};
use crate::geometry::{Outline, SupportMap, Vec2, unit};
use crate::hydraulics::RotorDynamics;

/// The mechanism's parameters (SI, validated by the scene).
#[derive(Debug, Clone)]
pub struct MechanismSetup {
    /// The analytic chain (lobe, lever contours, camshaft axis, lash).
    pub chain: Chain,
    /// Vertices of the lobe polygon.
    pub lobe_vertices: usize,
    /// Output contour vertex spacing over the working range (rad of lever angle).
    pub output_fine_step: f64,
    /// Output contour vertex spacing elsewhere (rad).
    pub output_coarse_step: f64,
    /// Working range of the clockwise lever angle ψ' (rad).
    pub output_range: (f64, f64),
    /// Camshaft speed (rad/s, counter-clockwise).
    pub cam_speed: f64,
    /// Camshaft angle at t = 0 (rad).
    pub cam_angle0: f64,
    /// World angle of the shift direction `s` (rad): from the sprag axis to the retainer.
    pub shift: f64,
    /// Pivot position relative to the retainer face's point on the shift axis (m).
    pub pivot_offset: Vec2,
    /// Retainer mass (kg).
    pub retainer_mass: f64,
    /// Retainer preload spring force onto the sprag cam (N).
    pub retainer_preload: f64,
    /// Lever mass (kg).
    pub lever_mass: f64,
    /// Lever moment of inertia about the pivot (kg·m²).
    pub lever_inertia: f64,
    /// Return spring torque at ψ' = 0 (N·m, towards the lobe).
    pub return_preload: f64,
    /// Return spring rate (N·m/rad of ψ').
    pub return_rate: f64,
    /// Tappet (valve axis) x position (m).
    pub tappet_x: f64,
    /// Moving mass of tappet + valve (+ a third of the spring) (kg).
    pub tappet_mass: f64,
    /// Distance from the tappet face down to the valve head's seat face (m).
    pub valve_length: f64,
    /// Valve spring preload at zero lift (N).
    pub valve_preload: f64,
    /// Valve spring rate (N/m).
    pub valve_rate: f64,
    /// Contact and step settings.
    pub rig: RigSettings,
    /// Penetration beyond which the run is stopped as a runaway (m).
    pub max_penetration: f64,
    /// Self-lock patch tolerance (m) and narrowest lock patch (m).
    pub patch_tol: f64,
    /// Narrowest flush patch that counts as a lock (m).
    pub min_width: f64,
}

impl MechanismSetup {
    /// The pivot (world, m) with the retainer at `h` along the shift direction.
    pub fn pivot_at(&self, h: f64) -> Vec2 {
        let s = unit(self.shift);
        Vec2::new(s.x * h + self.pivot_offset.x, s.y * h + self.pivot_offset.y)
    }

    /// The analytic peak valve lift over a camshaft revolution (m) with the retainer at
    /// `h`, sampled every 0.1° of cam (NaN if the face cannot follow the lobe).
    pub fn level_lift(&self, h: f64) -> f64 {
        let pivot = self.pivot_at(h);
        let Some(mut psi) = self.chain.lever_angle(0.0, pivot, 0.0) else {
            return f64::NAN;
        };
        let mut peak: f64 = 0.0;
        for k in 0..3600 {
            let phi = k as f64 * std::f64::consts::TAU / 3600.0;
            match self.chain.lever_angle(phi, pivot, psi) {
                Some(p) => psi = p,
                None => return f64::NAN,
            }
            peak = peak.max(self.chain.valve_lift(psi));
        }
        peak
    }
}

/// The four contact pairs, in the order of [`Frame::contacts`].
pub const PAIRS: [&str; 4] = [
    "cam_intermediate",
    "intermediate_tappet",
    "retainer_sprag",
    "valve_seat",
];

/// The bodies, in the order of [`Frame::poses`].
pub const BODIES: [&str; 5] = [
    "camshaft",
    "intermediate_cam",
    "retainer",
    "sprag_cam",
    "tappet",
];

/// Why the mechanism cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MechanismError {
    /// A contour the follower cannot follow.
    #[error("{what}: {source}")]
    Contour {
        /// Which contour.
        what: &'static str,
        /// Why.
        source: LobeError,
    },
    /// rapier refused a polygon.
    #[error("{0}: rapier refused the polygon")]
    Polygon(&'static str),
    /// The follower face does not reach the lobe at the start.
    #[error(
        "the intermediate cam's follower face cannot touch the lobe at the start (pivot at ({x_mm:.3}, {y_mm:.3}) mm): check mechanism.camshaft_axis_mm and the face"
    )]
    NoRest {
        /// Pivot x (mm).
        x_mm: f64,
        /// Pivot y (mm).
        y_mm: f64,
    },
}

/// A body pose (world): position (m) and angle (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyPose {
    /// Position of the body origin.
    pub p: Vec2,
    /// Angle.
    pub angle: f64,
}

/// The load torque on the sprag cam over a step, three ways (N·m), and its normal force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadAudit {
    /// (1) Σ (p − axis) × f over the solver contact points (speculative excluded).
    pub contact: f64,
    /// (2) Normal force × arm x(θ) of the profile's support map at the current angle.
    pub geometric: f64,
    /// (3) −F_n·Δh/Δθ from the retainer's motion over the step; NaN while the sprag cam
    /// barely turns (|Δθ| below [`POWER_MIN_TURN_RAD`]: 0/0, and the change of the
    /// contact's compression with the force swamps Δh).
    pub power: f64,
    /// Normal force between retainer and sprag cam (N).
    pub normal_force: f64,
    /// (1) weighted by the rotation, `Σ T Δθ / Σ Δθ` over the same steps as (3): the
    /// work done on the sprag cam over the turn, against the work done on the retainer
    /// (over one step it is (1); over an output row it differs from the time mean when
    /// the torque and the speed vary together); NaN when (3) is.
    pub contact_over_turn: f64,
    /// Rotation of the sprag cam over the step or row (rad).
    pub turn: f64,
    /// Work done by the contact on the sprag cam, `Σ T Δθ` (J).
    pub work_on_cam: f64,
    /// Work done by the contact on the retainer, `−Σ F_n Δh` (J): equal to the work on
    /// the cam for a rigid, lossless contact.
    pub work_on_retainer: f64,
}

/// Smallest sprag rotation over which the power balance is evaluated (rad): 1e-4 rad
/// (0.006°), i.e. 0.4 rad/s over an output row of 0.25 ms.
pub const POWER_MIN_TURN_RAD: f64 = 1e-4;

/// Everything read from one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time at the end of the step (s).
    pub t: f64,
    /// Body poses in [`BODIES`] order.
    pub poses: [BodyPose; 5],
    /// Solver contact points with forces, per pair in [`PAIRS`] order; each force is the
    /// one on the first-named body (lobe, lever, sprag cam, valve).
    pub contacts: [Vec<ContactForce>; 4],
    /// Total normal force per pair (N).
    pub pair_force: [f64; 4],
    /// Deepest penetration per pair (m).
    pub penetration: [f64; 4],
    /// Load torque audit.
    pub load: LoadAudit,
    /// Self-lock from the poses (None when the retainer does not touch, and on the steps
    /// between output rows: [`Mechanism::lock_state`] is evaluated on the output grid).
    pub lock: Option<PoseLock>,
    /// Valve lift (m), from the seat.
    pub valve_lift: f64,
    /// Valve speed (m/s, opening positive).
    pub valve_speed: f64,
    /// Retainer position along the shift direction (m): the pivot position.
    pub retainer_h: f64,
    /// Clockwise lever angle ψ' (rad).
    pub lever_angle: f64,
    /// Swing angle θ (rad) and speed (rad/s) of the sprag cam.
    pub theta: f64,
    /// Swing speed (rad/s).
    pub omega: f64,
}

struct Handles {
    camshaft: RigidBodyHandle,
    lever: RigidBodyHandle,
    retainer: RigidBodyHandle,
    sprag: RigidBodyHandle,
    tappet: RigidBodyHandle,
    /// Colliders per pair: (first, second).
    pairs: [(ColliderHandle, ColliderHandle); 4],
    linear_motor: ImpulseJointHandle,
}

/// The rapier mechanism.
pub struct Mechanism {
    /// The rapier world.
    pub world: PhysicsWorld,
    h: Handles,
    setup: MechanismSetup,
    map: SupportMap,
    sprag_poly: FastPolygon,
    s: Vec2,
    tappet_y0: f64,
    /// Lobe outline (camshaft frame, m).
    pub lobe_outline: Vec<Vec2>,
    /// Output contour outline (lever frame, m).
    pub output_outline: Vec<Vec2>,
    /// Simulated time (s): steps × dt (no accumulated rounding).
    pub t: f64,
    steps: u64,
}

fn groups(member: u32, filter: u32) -> InteractionGroups {
    InteractionGroups::new(
        Group::from_bits_truncate(member),
        Group::from_bits_truncate(filter),
        InteractionTestMode::And,
    )
}

impl Mechanism {
    /// Builds the world at rest: sprag cam at `theta0`, retainer on it, lever on the lobe
    /// at the camshaft's start angle, valve on its seat.
    pub fn new(
        setup: &MechanismSetup,
        sprag: &Outline,
        rotor: &RotorDynamics,
        theta0: f64,
    ) -> Result<Self, MechanismError> {
        let mut world = setup.rig.world();
        let ch = &setup.chain;
        let s = unit(setup.shift);
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());

        // Camshaft.
        let lobe_outline = flat_follower_outline(&ch.lobe, ch.lobe_base, setup.lobe_vertices)
            .map_err(|source| MechanismError::Contour {
                what: "camshaft lobe",
                source,
            })?;
        let lobe_shape = SharedShape::new(FastPolygon::new(
            polygon(&lobe_outline).ok_or(MechanismError::Polygon("camshaft lobe"))?,
        ));
        let (camshaft, lobe) = add_turning_shape_at(
            &mut world,
            lobe_shape,
            ch.cam_axis,
            setup.cam_angle0,
            setup.cam_speed,
        )
        .ok_or(MechanismError::Polygon("camshaft lobe"))?;
        world.colliders[lobe].set_collision_groups(groups(1, 2));

        // Sprag cam + rotor: hinge with the end stops and Coulomb friction as its
        // velocity motor; a second hinge carries the implicit hydraulic stiffness/damping.
        let sprag_body = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .rotation(theta0)
                .angular_damping(rotor.viscous_nm_s / rotor.inertia_kg_m2)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    0.1,
                    rotor.inertia_kg_m2,
                )),
        );
        let sprag_poly = FastPolygon::new(
            polygon(sprag.vertices()).ok_or(MechanismError::Polygon("sprag cam"))?,
        );
        let sprag_col = world.colliders.insert_with_parent(
            ColliderBuilder::new(SharedShape::new(sprag_poly.clone()))
                .mass_properties(NO_MASS)
                .friction(0.0)
                .collision_groups(groups(1 << 4, 1 << 5)),
            sprag_body,
            &mut world.bodies,
        );
        world.impulse_joints.insert(
            ground,
            sprag_body,
            RevoluteJointBuilder::new()
                .limits([rotor.swing.0, rotor.swing.1])
                .motor_velocity(0.0, 1e6)
                .motor_max_force(rotor.coulomb_nm),
            true,
        );
        let linear_motor = world.impulse_joints.insert(
            ground,
            sprag_body,
            RevoluteJointBuilder::new()
                .motor_model(MotorModel::ForceBased)
                .motor(theta0, 0.0, 0.0, 0.0)
                .motor_max_force(f64::MAX),
            true,
        );

        // Retainer on the slide guide, its face on the sprag cam.
        let map = SupportMap::new(sprag);
        let h0 = map.query(setup.shift - theta0).h;
        let retainer = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(s.x * h0, s.y * h0))
                .lock_rotations()
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    setup.retainer_mass,
                    1.0,
                )),
        );
        let face = world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(-s.x, -s.y)))
                .mass_properties(NO_MASS)
                .friction(0.0)
                .collision_groups(groups(1 << 5, 1 << 4)),
            retainer,
            &mut world.bodies,
        );
        world.impulse_joints.insert(
            ground,
            retainer,
            PrismaticJointBuilder::new(Vector::new(s.x, s.y)),
            true,
        );

        // Lever on the pivot, resting on the lobe.
        let pivot = Vec2::new(
            s.x * h0 + setup.pivot_offset.x,
            s.y * h0 + setup.pivot_offset.y,
        );
        let psi0 = ch
            .lever_angle(setup.cam_angle0, pivot, 0.0)
            .ok_or(MechanismError::NoRest {
                x_mm: pivot.x * 1e3,
                y_mm: pivot.y * 1e3,
            })?;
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
        let lever_face = world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(m.x, m.y)))
                .translation(Vector::new(m.x * ch.face_offset, m.y * ch.face_offset))
                .mass_properties(NO_MASS)
                .friction(0.0)
                .collision_groups(groups(2, 1)),
            lever,
            &mut world.bodies,
        );
        let (lo, hi) = setup.output_range;
        let output_outline = ch
            .output_outline(lo, hi, setup.output_fine_step, setup.output_coarse_step)
            .map_err(|source| MechanismError::Contour {
                what: "intermediate cam output contour",
                source,
            })?;
        let output = world.colliders.insert_with_parent(
            ColliderBuilder::new(SharedShape::new(FastPolygon::new(
                polygon(&output_outline).ok_or(MechanismError::Polygon("output contour"))?,
            )))
            .mass_properties(NO_MASS)
            .friction(0.0)
            .collision_groups(groups(1 << 2, 1 << 3)),
            lever,
            &mut world.bodies,
        );
        world.impulse_joints.insert(
            retainer,
            lever,
            RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(setup.pivot_offset.x, setup.pivot_offset.y))
                .local_anchor2(Vector::ZERO),
            true,
        );

        // Tappet and valve, closed: the tappet face one lash below the base arc.
        let tappet_y0 = pivot.y - ch.output_base - ch.lash;
        let tappet = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(setup.tappet_x, tappet_y0))
                .lock_rotations()
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    setup.tappet_mass,
                    1.0,
                )),
        );
        let tappet_face = world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(0.0, 1.0)))
                .mass_properties(NO_MASS)
                .friction(0.0)
                .collision_groups(groups(1 << 3, 1 << 2)),
            tappet,
            &mut world.bodies,
        );
        let lv = setup.valve_length;
        let head = world.colliders.insert_with_parent(
            ColliderBuilder::new(SharedShape::new(
                polygon(&[
                    Vec2::new(-8e-3, -lv - 2e-3),
                    Vec2::new(8e-3, -lv - 2e-3),
                    Vec2::new(8e-3, -lv),
                    Vec2::new(-8e-3, -lv),
                ])
                .ok_or(MechanismError::Polygon("valve head"))?,
            ))
            .mass_properties(NO_MASS)
            .friction(0.0)
            .collision_groups(groups(1 << 6, 1 << 7)),
            tappet,
            &mut world.bodies,
        );
        let seat = world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(0.0, -1.0)))
                .translation(Vector::new(setup.tappet_x, tappet_y0 - lv))
                .mass_properties(NO_MASS)
                .friction(0.0)
                .collision_groups(groups(1 << 7, 1 << 6)),
            ground,
            &mut world.bodies,
        );
        world.impulse_joints.insert(
            ground,
            tappet,
            PrismaticJointBuilder::new(Vector::new(0.0, 1.0))
                .local_anchor1(Vector::new(setup.tappet_x, tappet_y0))
                .local_anchor2(Vector::ZERO),
            true,
        );

        Ok(Self {
            world,
            h: Handles {
                camshaft,
                lever,
                retainer,
                sprag: sprag_body,
                tappet,
                pairs: [
                    (lobe, lever_face),
                    (output, tappet_face),
                    (sprag_col, face),
                    (head, seat),
                ],
                linear_motor,
            },
            setup: setup.clone(),
            map,
            sprag_poly,
            s,
            tappet_y0,
            lobe_outline,
            output_outline,
            t: 0.0,
            steps: 0,
        })
    }

    /// The parameters.
    pub fn setup(&self) -> &MechanismSetup {
        &self.setup
    }

    /// The sprag cam's swing angle θ (rad) and speed (rad/s).
    pub fn sprag_state(&self) -> (f64, f64) {
        let b = &self.world.bodies[self.h.sprag];
        (b.rotation().angle(), b.angvel())
    }

    /// The retainer's position along the shift direction (m).
    pub fn retainer_h(&self) -> f64 {
        let p = self.world.bodies[self.h.retainer].translation();
        p.x * self.s.x + p.y * self.s.y
    }

    fn valve(&self) -> (f64, f64) {
        let b = &self.world.bodies[self.h.tappet];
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
        let sp = &self.setup;
        let b = &mut self.world.bodies[self.h.sprag];
        b.reset_torques(true);
        b.add_torque(drive, true);
        let b = &mut self.world.bodies[self.h.retainer];
        b.reset_forces(true);
        b.add_force(
            Vector::new(
                -self.s.x * sp.retainer_preload,
                -self.s.y * sp.retainer_preload,
            ),
            true,
        );
        let b = &mut self.world.bodies[self.h.lever];
        let (psi_p, rate) = (-b.rotation().angle(), -b.angvel());
        b.reset_torques(true);
        b.add_torque(
            sp.return_preload + sp.return_rate * (psi_p + 0.5 * dt * rate),
            true,
        );
        let (x, v) = {
            let t = &self.world.bodies[self.h.tappet];
            (self.tappet_y0 - t.translation().y, -t.linvel().y)
        };
        let f = sp.valve_preload + sp.valve_rate * (x + 0.5 * dt * v);
        let b = &mut self.world.bodies[self.h.tappet];
        b.reset_forces(true);
        b.add_force(Vector::new(0.0, f), true);
    }

    /// One rapier step; returns what it produced.
    pub fn step(&mut self) -> Frame {
        self.step_timed().0
    }

    /// [`Self::step`] and the wall time of the rapier step alone (s).
    pub fn step_timed(&mut self) -> (Frame, f64) {
        let dt = self.world.integration_parameters.dt;
        let (theta_before, _) = self.sprag_state();
        let h_before = self.retainer_h();
        let clock = std::time::Instant::now();
        self.world.step();
        let wall = clock.elapsed().as_secs_f64();
        self.steps += 1;
        self.t = self.steps as f64 * dt;
        (self.read(theta_before, h_before), wall)
    }

    fn read(&self, theta_before: f64, h_before: f64) -> Frame {
        let dt = self.world.integration_parameters.dt;
        let pose = |h: RigidBodyHandle| {
            let b = &self.world.bodies[h];
            let p = b.translation();
            BodyPose {
                p: Vec2::new(p.x, p.y),
                angle: b.rotation().angle(),
            }
        };
        let poses = [
            pose(self.h.camshaft),
            pose(self.h.lever),
            pose(self.h.retainer),
            pose(self.h.sprag),
            pose(self.h.tappet),
        ];
        let contacts = self
            .h
            .pairs
            .map(|(a, b)| contact_forces(&self.world, a, b, dt));
        let pair_force =
            std::array::from_fn(|k| contacts[k].iter().map(|c| c.force.norm()).sum::<f64>());
        let pen = self.h.pairs.map(|(a, b)| penetration(&self.world, a, b));
        let (theta, omega) = self.sprag_state();
        // The load audit: the sprag contact points were found at the start of the step,
        // when the cam stood at theta_before; the arm is taken there too.
        let sprag_contacts = &contacts[2];
        let torque: f64 = sprag_contacts
            .iter()
            .map(|c| c.point.x * c.force.y - c.point.y * c.force.x)
            .sum();
        let fn_ = pair_force[2];
        let arm = self.map.query(self.setup.shift - theta_before).arm;
        let dtheta = theta - theta_before;
        let h = self.retainer_h();
        let power = if dtheta.abs() >= POWER_MIN_TURN_RAD {
            -fn_ * (h - h_before) / dtheta
        } else {
            f64::NAN
        };
        let lock = None;
        let (valve_lift, valve_speed) = self.valve();
        Frame {
            t: self.t,
            poses,
            contacts,
            pair_force,
            penetration: pen,
            load: LoadAudit {
                contact: torque,
                geometric: fn_ * arm,
                power,
                normal_force: fn_,
                contact_over_turn: if power.is_finite() { torque } else { f64::NAN },
                turn: dtheta,
                work_on_cam: torque * dtheta,
                work_on_retainer: -fn_ * (h - h_before),
            },
            lock,
            valve_lift,
            valve_speed,
            retainer_h: h,
            lever_angle: -poses[1].angle,
            theta,
            omega,
        }
    }

    /// Self-lock from the current poses: parry's deepest contact between the retainer
    /// face (a half-space, passed first: NOTES-rapier) and the sprag polygon gives the
    /// depth and, off a facet, the contact point; the foot of the perpendicular is the
    /// axis projected onto the face; the contact set is the sprag edge lying flush on the
    /// face to within `patch_tol` (its two ends at depths within that of each other: the
    /// rapier contact is compliant and the end stop lets the cam tilt by thousandths of a
    /// degree), if it is at least `min_width` long, else parry's contact point. Locked
    /// when the foot lies inside a flush patch; margin = distance from the foot to the
    /// nearer end (negative outside).
    pub fn lock_state(&self) -> Option<PoseLock> {
        let (theta, _) = self.sprag_state();
        let h = self.retainer_h();
        let cam = &self.world.colliders[self.h.pairs[2].0];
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
        Some(lock)
    }

    /// The frame at the current state without stepping (the power balance is NaN).
    pub fn frame(&self) -> Frame {
        let (theta, _) = self.sprag_state();
        self.read(theta, self.retainer_h())
    }

    /// Pins the retainer (and so the pivot) where it is: the kinematics tests' "pivot
    /// fixed" (the sprag cam then carries nothing).
    pub fn fix_pivot(&mut self) {
        let b = &mut self.world.bodies[self.h.retainer];
        b.set_body_type(RigidBodyType::Fixed, true);
    }

    /// The pivot (world, m).
    pub fn pivot(&self) -> Vec2 {
        let p = self.world.bodies[self.h.lever].translation();
        Vec2::new(p.x, p.y)
    }

    /// The closed valve's tappet face height (m).
    pub fn tappet_rest_y(&self) -> f64 {
        self.tappet_y0
    }
}
