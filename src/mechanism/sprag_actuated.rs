//! A reduced contact-load model: the hydraulic actuator turning the sprag cam as a
//! rapier body under the retainer, the valve train replaced by the table force `F(t)`
//! pressing the retainer onto the cam. The load torque is whatever the rapier contact
//! produces (no `x(θ)` table), so a run can be compared switch by switch with the table
//! load model — a first step of issue 4's `load.model = "contact"`; the camshaft,
//! intermediate cam and tappet are not in it.
//!
//! Each mechanical step, in this order: (1) controls (mode commands); (2) hydraulics
//! advance with the sprag body's θ, θ' ([`Actuator`]) and return the drive torque `T₀`;
//! two probe advances (θ + δθ, θ' + δω, from clones) give the hydraulic stiffness
//! `k = −∂T/∂θ` and damping `c = −∂T/∂θ'` over the step; (3) `T₀` is applied and the
//! linear part `k(θ₀ − θ) + c(θ'₀ − θ')` goes into a force-based position motor of a
//! second revolute joint, which rapier integrates implicitly — an explicit coupling is
//! unstable here: the damping time `I/c` (~3e-5 s) is shorter than the step and the
//! trapped oil behind a closed check valve is a spring with `ω_n·dt ≈ 2`; the end stops
//! are the hinge's limits and the Coulomb friction its velocity motor (target 0, maximum
//! torque `T_c`), viscous friction the body's angular damping; the retainer gets `F(t)`
//! at mid-step; (4) rapier step; (5) the contact load torque and the state are read.

use rapier2d_f64::prelude::*;

use super::rig::{NO_MASS, RETAINER_MASS_KG, RigSettings, add_retainer, contact_load_torque};
use crate::coupling::RunSetup;
use crate::geometry::{Outline, SupportMap, Vec2, unit};
use crate::hydraulics::{Actuator, IntegratorError};

/// One mechanical step's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatedSample {
    /// Time (s).
    pub t: f64,
    /// Swing angle θ (rad).
    pub theta: f64,
    /// Swing speed (rad/s).
    pub omega: f64,
    /// Drive torque (N·m).
    pub drive: f64,
    /// Hydraulic stiffness k (N·m/rad).
    pub stiffness: f64,
    /// Hydraulic damping c (N·m·s/rad).
    pub damping: f64,
    /// Contact load torque on the sprag cam (N·m).
    pub load_contact: f64,
    /// Geometric load torque F·x(θ) at the same angle (N·m), for comparison.
    pub load_table: f64,
}

/// The actuated sprag cam under the retainer.
pub struct SpragActuated {
    world: PhysicsWorld,
    sprag: RigidBodyHandle,
    cam: ColliderHandle,
    face: ColliderHandle,
    retainer: RigidBodyHandle,
    linear: ImpulseJointHandle,
    actuator: Actuator,
    setup: RunSetup,
    shift: Vec2,
    map: SupportMap,
    /// Simulated time (s).
    pub t: f64,
    next_command: usize,
}

/// Probe increments for the linearisation: angle (rad) and speed (rad/s).
const THETA_PROBE: f64 = 1e-5;
const OMEGA_PROBE: f64 = 1e-2;

impl SpragActuated {
    /// Builds the model from a validated stand-alone setup and the sprag `outline`.
    pub fn new(
        setup: &RunSetup,
        outline: &Outline,
        shift: f64,
        settings: RigSettings,
    ) -> Option<Self> {
        let mut world = settings.world();
        let s = unit(shift);
        let theta0 = setup.initial_swing;
        let r = &setup.rotor;
        let sprag = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .rotation(theta0)
                .angular_damping(r.viscous_nm_s / r.inertia_kg_m2)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    0.1,
                    r.inertia_kg_m2,
                )),
        );
        let pts: Vec<Vector> = outline
            .vertices()
            .iter()
            .map(|p| Vector::new(p.x, p.y))
            .collect();
        let poly = ConvexPolygon::from_convex_polyline_unmodified(pts)?;
        let cam = world.colliders.insert_with_parent(
            ColliderBuilder::new(SharedShape::new(poly))
                .mass_properties(NO_MASS)
                .friction(0.0),
            sprag,
            &mut world.bodies,
        );
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let hinge = RevoluteJointBuilder::new()
            .limits([r.swing.0, r.swing.1])
            .motor_velocity(0.0, 1e6)
            .motor_max_force(r.coulomb_nm);
        world.impulse_joints.insert(ground, sprag, hinge, true);
        let linear = world.impulse_joints.insert(
            ground,
            sprag,
            RevoluteJointBuilder::new()
                .motor_model(MotorModel::ForceBased)
                .motor(theta0, 0.0, 0.0, 0.0)
                .motor_max_force(f64::MAX),
            true,
        );
        let map = SupportMap::new(outline);
        let h0 = map.query(shift - theta0).h;
        let (retainer, face) = add_retainer(&mut world, ground, s, h0, RETAINER_MASS_KG);
        let actuator = Actuator::new(
            setup.circuit.clone(),
            setup.initial_mode,
            setup.integrator,
            setup.initial_step,
        );
        Some(Self {
            world,
            sprag,
            cam,
            face,
            retainer,
            linear,
            actuator,
            setup: setup.clone(),
            shift: s,
            map,
            t: 0.0,
            next_command: 0,
        })
    }

    /// One mechanical step (the phases of the module docs).
    pub fn step(&mut self) -> Result<ActuatedSample, IntegratorError> {
        let dt = self.world.integration_parameters.dt;
        // (1) controls
        while self
            .setup
            .schedule
            .get(self.next_command)
            .is_some_and(|c| c.t_s <= self.t + 1e-12)
        {
            self.actuator
                .command(self.setup.schedule[self.next_command].mode);
            self.next_command += 1;
        }
        // (2) hydraulics with the body's θ, θ', and the linearisation over the step
        let body = &self.world.bodies[self.sprag];
        let (theta, omega) = (body.rotation().angle(), body.angvel());
        let mut probe = self.actuator.clone();
        let t_w = probe
            .advance(self.t, dt, theta, omega + OMEGA_PROBE)?
            .drive_torque;
        let mut probe = self.actuator.clone();
        let t_th = probe
            .advance(self.t, dt, theta + THETA_PROBE, omega)?
            .drive_torque;
        let t0 = self
            .actuator
            .advance(self.t, dt, theta, omega)?
            .drive_torque;
        let c = ((t0 - t_w) / OMEGA_PROBE).max(0.0);
        let k = ((t0 - t_th) / THETA_PROBE).max(0.0);
        // (3) torques: T₀ explicit, the linear part implicit in the motor
        if let Some(j) = self.world.impulse_joints.get_mut(self.linear, true) {
            j.data.set_motor(JointAxis::AngX, theta, omega, k, c);
        }
        let body = &mut self.world.bodies[self.sprag];
        body.reset_torques(true);
        body.add_torque(t0, true);
        let force = self.setup.load.force(self.t + 0.5 * dt);
        let ret = &mut self.world.bodies[self.retainer];
        ret.reset_forces(true);
        ret.add_force(
            Vector::new(-self.shift.x * force, -self.shift.y * force),
            true,
        );
        // (4) rapier
        self.world.step();
        self.t += dt;
        // (5) read
        let (load_contact, _) = contact_load_torque(&self.world, self.cam, self.face, dt);
        let body = &self.world.bodies[self.sprag];
        let arm = self.map.query(self.shift.y.atan2(self.shift.x) - theta).arm;
        Ok(ActuatedSample {
            t: self.t,
            theta: body.rotation().angle(),
            omega: body.angvel(),
            drive: t0,
            stiffness: k,
            damping: c,
            load_contact,
            load_table: force * arm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::{run, summarise};
    use crate::hydraulics::Mode;
    use crate::scene::load_scene;

    #[test]
    fn contact_and_table_load_switch_alike() {
        // The reference scene's first switch (low → middle at 0.1 s), to 0.7 s, at a
        // 5e-5 s mechanical step. Measured: 0.455 s at 1e-4 s (+15 %, coupling error),
        // 0.398 s at 5e-5 s, 0.3957 s at 2e-5 s, against 0.396 s with the table load.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/reference.json");
        let scene = load_scene(&path, &["sim.t_end_s=0.7".to_string()]).unwrap();
        let table = summarise(&scene.setup, &run(&scene.setup, &mut |_| {}));
        let r_table = table.switches[0].response_s.unwrap();
        let settings = RigSettings {
            dt: 5e-5,
            ..RigSettings::default()
        };
        let mut m = SpragActuated::new(
            &scene.setup,
            &scene.profile.outline,
            scene.check.params.shift,
            settings,
        )
        .unwrap();
        let target = scene.setup.target(Mode::Middle);
        let band = scene.setup.response_band;
        let mut last_out = 0.1;
        let mut n = 0;
        while m.t < 0.7 - 1e-9 {
            let s = m.step().unwrap();
            if s.t > 0.1 && (s.theta - target).abs() > band {
                last_out = s.t;
            }
            if std::env::var_os("VVL_RIG_TRACE").is_some() && n % 100 == 0 {
                eprintln!(
                    "{:.4} θ {:.3}° ω {:.3} drive {:.4} k {:.1} c {:.4} contact {:.4} table {:.4}",
                    s.t,
                    s.theta.to_degrees(),
                    s.omega,
                    s.drive,
                    s.stiffness,
                    s.damping,
                    s.load_contact,
                    s.load_table
                );
            }
            n += 1;
        }
        let r_contact = last_out - 0.1;
        eprintln!("response: table {r_table:.4} s, contact {r_contact:.4} s");
        assert!(
            (r_contact - r_table).abs() <= 0.05 * r_table,
            "contact {r_contact} s vs table {r_table} s"
        );
    }
}
