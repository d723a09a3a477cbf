//! A cam driving a flat tappet in rapier2d-f64: the contact settings of
//! The measured facts about rapier (docs/model.md, *rapier as we use it*) checked in our code before the full mechanism is built.
//!
//! The camshaft is a velocity-driven kinematic body turning at ω about its axis (its
//! centre of mass put on the axis with additional mass properties, or the axis would
//! orbit); the lobe is a convex polygon from [`super::flat_follower_outline`] (the
//! mechanism's [`FastPolygon`]: the same faces as parry's, found by binary search); the
//! tappet is a dynamic body on a prismatic joint along −y with a half-space face (normal
//! +y), pushed up by a spring `F = F₀ + k·x` evaluated at mid-step (`x + ẋ·dt/2`, which
//! removes the `k·v·dt/2` bias of a start-of-step force). Analytic reference: the lift
//! `x(t) = L(ωt + π/2)` (the cam's support towards −y) and the contact force
//! `F_c = F₀ + k·x + m·ẍ`, `ẍ = ω²·L''`.
//!
//! Contact settings: [`RigSettings`].

use rapier2d_f64::na::Unit;
use rapier2d_f64::prelude::*;

use super::fast_polygon::FastPolygon;
use super::lobe::LiftTable;
use super::rig::{LOCKED_ROTATION_INERTIA, NO_MASS, RigSettings, add_turning_shape_at, polygon};
use crate::geometry::Vec2;

/// The tappet and its spring (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tappet {
    /// Moving mass (kg).
    pub mass_kg: f64,
    /// Spring rate (N/m).
    pub rate_n_m: f64,
    /// Preload at zero lift (N).
    pub preload_n: f64,
}

/// The cam–tappet rig.
pub struct CamTappetRig {
    world: PhysicsWorld,
    cam: ColliderHandle,
    tappet_collider: ColliderHandle,
    tappet: RigidBodyHandle,
    base_radius: f64,
    spring: Tappet,
    /// Simulated time (s).
    pub t: f64,
}

impl CamTappetRig {
    /// Builds the rig: lobe outline (cam frame, m), base radius (m), cam speed (rad/s),
    /// the tappet's initial lift (m) and speed (m/s, downwards) — start it on the cam
    /// (from [`analytic_motion`]), or the first step resolves a penetration.
    pub fn new(
        outline: &[Vec2],
        base_radius: f64,
        omega: f64,
        spring: Tappet,
        initial: (f64, f64),
        s: RigSettings,
    ) -> Option<Self> {
        let mut world = s.world();
        // The mechanism's lobe shape: binary-search support queries (fast_polygon).
        let shape = SharedShape::new(FastPolygon::new(polygon(outline)?));
        let (_, cam) = add_turning_shape_at(&mut world, shape, Vec2::zeros(), 0.0, omega)?;
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let tappet = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, -base_radius - initial.0))
                .linvel(Vector::new(0.0, -initial.1))
                .lock_rotations()
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    spring.mass_kg,
                    LOCKED_ROTATION_INERTIA,
                )),
        );
        let tappet_collider = world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vector::new(0.0, 1.0)))
                .mass_properties(NO_MASS)
                .friction(0.0),
            tappet,
            &mut world.bodies,
        );
        let joint = PrismaticJointBuilder::new(Vector::new(0.0, 1.0))
            .local_anchor1(Vector::new(0.0, -base_radius))
            .local_anchor2(Vector::ZERO);
        world.impulse_joints.insert(ground, tappet, joint, true);
        Some(Self {
            world,
            cam,
            tappet_collider,
            tappet,
            base_radius,
            spring,
            t: 0.0,
        })
    }

    /// Lift of the tappet (m, downwards from the base circle).
    pub fn lift(&self) -> f64 {
        -(self.world.bodies[self.tappet].translation().y + self.base_radius)
    }

    /// One step; returns the contact normal force of the step (N).
    pub fn step(&mut self) -> f64 {
        let dt = self.world.integration_parameters.dt;
        let body = &mut self.world.bodies[self.tappet];
        let x = -(body.translation().y + self.base_radius);
        let v = -body.linvel().y;
        let f = self.spring.preload_n + self.spring.rate_n_m * (x + 0.5 * v * dt);
        body.reset_forces(true);
        body.add_force(Vector::new(0.0, f), true);
        self.world.step();
        self.t += dt;
        self.world
            .narrow_phase
            .contact_pair(self.cam, self.tappet_collider)
            .map_or(0.0, |p| p.total_impulse_magnitude() / dt)
    }
}

/// The analytic lift (m) and lift speed (m/s) at time `t`.
pub fn analytic_motion(table: &LiftTable, omega: f64, t: f64) -> (f64, f64) {
    let (l, l1, _) = table.eval(omega * t + std::f64::consts::FRAC_PI_2);
    (l, omega * l1)
}

/// The analytic lift (m) and contact force (N) at time `t`.
pub fn analytic(table: &LiftTable, omega: f64, spring: Tappet, t: f64) -> (f64, f64) {
    let (l, _, l2) = table.eval(omega * t + std::f64::consts::FRAC_PI_2);
    (
        l,
        spring.preload_n + spring.rate_n_m * l + spring.mass_kg * omega * omega * l2,
    )
}

/// The measurement rig of docs/model.md (*rapier as we use it*): a 15 mm base circle
/// with an 8 mm cycloidal lift over 120° rise + 120° fall, turning at 1000 rpm, a 50 g
/// tappet on a 30 N/mm spring with 200 N preload. Accuracy is measured against
/// [`analytic`] over one cam revolution: the largest lift error and the RMS error of
/// the contact force filtered over 0.5 ms (a centred box filter of the simulated force
/// against the analytic force at the window's middle), relative to the analytic RMS.
#[derive(Debug, Clone)]
pub struct CamRig {
    /// The lift law.
    pub table: LiftTable,
    /// Base circle radius (m).
    pub base_radius: f64,
    /// Cam speed (rad/s).
    pub omega: f64,
    /// Tappet and spring.
    pub spring: Tappet,
}

/// What one measurement of a [`CamRig`] gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigMeasurement {
    /// Largest lift error over the revolution (m).
    pub max_lift_error_m: f64,
    /// RMS error of the 0.5 ms filtered contact force, relative.
    pub force_rms_error: f64,
    /// Wall time per simulated second of the stepping alone (s/s).
    pub wall_per_sim_s: f64,
    /// Steps taken.
    pub steps: usize,
}

/// Width of the box filter of the contact force (s).
pub const FORCE_FILTER_S: f64 = 0.5e-3;

impl CamRig {
    /// The reference rig (struct docs).
    pub fn reference() -> Self {
        Self {
            // 720 rows of 0.5°: the spline's error is far below the µm.
            table: LiftTable::cycloidal(8e-3, 120f64.to_radians(), 720)
                .expect("the rig's fixed table is valid"),
            base_radius: 15e-3,
            omega: 1000.0 / 60.0 * std::f64::consts::TAU,
            spring: Tappet {
                mass_kg: 0.05,
                rate_n_m: 30e3,
                preload_n: 200.0,
            },
        }
    }

    /// One cam revolution (s).
    pub fn revolution_s(&self) -> f64 {
        std::f64::consts::TAU / self.omega
    }

    /// The lobe as a polygon of `vertices` vertices (cam frame, m).
    pub fn outline(&self, vertices: usize) -> Result<Vec<Vec2>, super::lobe::LobeError> {
        super::flat_follower_outline(&self.table, self.base_radius, vertices)
    }

    /// Runs one revolution with `settings` and a lobe of `vertices` vertices and measures
    /// it against the analytic motion (struct docs of [`CamRig`]). None when rapier
    /// refuses the outline.
    pub fn measure(&self, vertices: usize, settings: RigSettings) -> Option<RigMeasurement> {
        let outline = self.outline(vertices).ok()?;
        let start = analytic_motion(&self.table, self.omega, 0.0);
        let mut rig = CamTappetRig::new(
            &outline,
            self.base_radius,
            self.omega,
            self.spring,
            start,
            settings,
        )?;
        let steps = (self.revolution_s() / settings.dt).round() as usize;
        let mut rows = Vec::with_capacity(steps);
        let started = std::time::Instant::now();
        for _ in 0..steps {
            let f = rig.step();
            rows.push((rig.t, rig.lift(), f));
        }
        let wall = started.elapsed().as_secs_f64();
        let mut max_lift_err = 0.0f64;
        let mut forces = Vec::with_capacity(steps);
        for &(t, lift, f) in &rows {
            let (l, fa) = analytic(&self.table, self.omega, self.spring, t);
            max_lift_err = max_lift_err.max((lift - l).abs());
            forces.push((f, fa));
        }
        Some(RigMeasurement {
            max_lift_error_m: max_lift_err,
            force_rms_error: filtered_rms_error(&forces, settings.dt),
            wall_per_sim_s: wall / (steps as f64 * settings.dt),
            steps,
        })
    }
}

/// The RMS error of `(simulated, analytic)` forces per step of `dt`, the simulated one
/// box-filtered over [`FORCE_FILTER_S`] and compared with the analytic one at the
/// window's middle, relative to the analytic RMS.
pub fn filtered_rms_error(forces: &[(f64, f64)], dt: f64) -> f64 {
    let k = ((FORCE_FILTER_S / dt).round() as usize).max(1);
    let (mut sq, mut sq_ref) = (0.0, 0.0);
    for w in forces.windows(k) {
        let f = w.iter().map(|x| x.0).sum::<f64>() / k as f64;
        let fa = w[k / 2].1;
        sq += (f - fa).powi(2);
        sq_ref += fa * fa;
    }
    (sq / sq_ref).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Max lift error (m) and 0.5 ms-filtered force RMS error (relative) over one cam
    /// revolution of the measurement rig with `settings`.
    fn rig_errors(settings: RigSettings) -> (f64, f64) {
        let m = CamRig::reference().measure(3607, settings).unwrap();
        eprintln!(
            "{settings:?}: max lift error {:e} m, force RMS error {:e}, {:e} s per simulated s",
            m.max_lift_error_m, m.force_rms_error, m.wall_per_sim_s
        );
        (m.max_lift_error_m, m.force_rms_error)
    }

    #[test]
    fn stiff_settings_follow_the_analytic_cam_law() {
        let (lift, force) = rig_errors(RigSettings::default());
        assert!(lift < 5e-6, "lift error {lift:e} m");
        assert!(force < 0.01, "force RMS error {force}");
    }

    #[test]
    fn rapier_default_contact_settings_are_far_off() {
        // rapier's defaults: 30 Hz, ζ = 10, contact recycling on (docs/model.md, *rapier as we use it*: mm errors).
        let (lift, _) = rig_errors(RigSettings {
            contact_frequency_hz: 30.0,
            contact_damping_ratio: 10.0,
            contact_recycling: true,
            ..RigSettings::default()
        });
        assert!(lift > 1e-4, "defaults unexpectedly accurate: {lift:e} m");
    }
}
