//! The sprag cam under the retainer face in rapier2d-f64: the contact-derived load
//! torque checked against the geometric `F·x(θ)` of the profile check, the
//! quasi-static sweep, before the whole mechanism exists.
//!
//! The sprag cam is a velocity-driven kinematic body turning slowly about its axis (the
//! origin, centre of mass put there); the retainer is a dynamic body on a prismatic
//! joint along the shift direction `s`, its face a half-space with outward normal `−s`,
//! pressed onto the cam by a constant force `F`. Each step the load torque on the cam is
//! `Σ (p − axis) × f` over the solver contact points, `f` = the point's normal impulse
//! divided by the step along the manifold normal; points that carry no impulse
//! (speculative: predicted, not touching) contribute nothing and are excluded.
//!
//! The solver audit, three ways ([`LoadTorque`]): (1) that contact torque;
//! (2) geometric: the contact's normal force times the arm `x(θ)` of the support map at
//! the cam's angle; (3) power balance: `T = −F_n·Δh/Δθ` from the retainer's motion over
//! the step (`dh/dθ = −x`, so for a rigid contact it equals (2)).

use rapier2d_f64::prelude::*;

use super::pose_lock::{PoseLock, pose_lock};
use super::rig::{
    RETAINER_MASS_KG, RigSettings, add_retainer, add_turning_cam, contact_load_torque,
};
use crate::geometry::{Outline, SupportMap, Vec2, unit};

/// The load torque on the sprag cam over one step, three ways (N·m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadTorque {
    /// Σ (p − axis) × f over the solver contact points.
    pub contact: f64,
    /// Normal force × arm x(θ) of the support map.
    pub geometric: f64,
    /// −F_n·Δh/Δθ from the retainer's motion.
    pub power: f64,
    /// The contact normal force F_n (N).
    pub normal_force: f64,
}

/// The rig.
pub struct SpragRetainerRig {
    map: SupportMap,
    theta0: f64,
    omega: f64,
    world: PhysicsWorld,
    cam: ColliderHandle,
    face: ColliderHandle,
    retainer: RigidBodyHandle,
    shift: Vec2,
    force: f64,
    /// Simulated time (s).
    pub t: f64,
}

impl SpragRetainerRig {
    /// Builds the rig: sprag outline (cam frame, m), world shift direction (rad), the
    /// cam's initial angle and speed (rad, rad/s), the retainer's start height `h0` (m,
    /// its face on the cam: the support at the initial angle) and the pressing force (N).
    pub fn new(
        outline: &Outline,
        shift: f64,
        theta0: f64,
        omega: f64,
        h0: f64,
        force: f64,
        settings: RigSettings,
    ) -> Option<Self> {
        let mut world = settings.world();
        let s = unit(shift);
        let cam = add_turning_cam(&mut world, outline.vertices(), theta0, omega)?;
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        let (retainer, face, _) = add_retainer(&mut world, ground, s, h0, RETAINER_MASS_KG);
        Some(Self {
            map: SupportMap::new(outline),
            theta0,
            omega,
            world,
            cam,
            face,
            retainer,
            shift: s,
            force,
            t: 0.0,
        })
    }

    /// The retainer face's distance from the axis along the shift direction (m).
    pub fn retainer_h(&self) -> f64 {
        let p = self.world.bodies[self.retainer].translation();
        p.x * self.shift.x + p.y * self.shift.y
    }

    /// One step; returns the load torque on the sprag cam, three ways.
    pub fn step(&mut self) -> LoadTorque {
        let dt = self.world.integration_parameters.dt;
        // Contact points come from the poses at the start of the step.
        let theta = self.theta0 + self.omega * self.t;
        let h_before = self.retainer_h();
        let body = &mut self.world.bodies[self.retainer];
        body.reset_forces(true);
        body.add_force(
            Vector::new(-self.shift.x * self.force, -self.shift.y * self.force),
            true,
        );
        self.world.step();
        self.t += dt;
        let (contact, normal_force) = contact_load_torque(&self.world, self.cam, self.face, dt);
        let arm = self.map.query(self.shift.y.atan2(self.shift.x) - theta).arm;
        LoadTorque {
            contact,
            geometric: normal_force * arm,
            // Undefined while the cam does not turn.
            power: if self.omega == 0.0 {
                f64::NAN
            } else {
                -normal_force * (self.retainer_h() - h_before) / (self.omega * dt)
            },
            normal_force,
        }
    }

    /// Self-lock from the current poses ([`pose_lock`]): contact set within `patch_tol`
    /// (m) of the deepest point, locked for a patch at least `min_width` (m) wide.
    pub fn lock_state(&self, patch_tol: f64, min_width: f64) -> Option<PoseLock> {
        let cam = &self.world.colliders[self.cam];
        let shape = cam.shape().as_convex_polygon()?;
        let h = self.retainer_h();
        pose_lock(
            shape,
            cam.position(),
            self.shift * h,
            -self.shift,
            Vec2::zeros(),
            1e-3,
            patch_tol,
            min_width,
        )
    }
}

/// Whether static friction at the retainer face alone holds the sprag cam at `theta0`
/// (rad): the cam is a free body on a hinge at the axis with the inertia `inertia`
/// (kg·m²), the retainer pressed on it by `force` (N), both colliders with the friction
/// coefficient `mu`, no torque applied. Returns how far the cam turned by `hold_s` and by
/// twice that (rad, signed): a held cam turns a little as the friction builds up in the
/// compliant contact and then stands still; a cam friction cannot hold slides on.
#[allow(clippy::too_many_arguments)]
pub fn friction_hold_turn(
    outline: &Outline,
    shift: f64,
    theta0: f64,
    force: f64,
    mu: f64,
    inertia: f64,
    hold_s: f64,
    settings: RigSettings,
) -> Option<(f64, f64)> {
    let mut world = settings.world();
    let s = unit(shift);
    let ground = world.bodies.insert(RigidBodyBuilder::fixed());
    let cam_body = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .rotation(theta0)
            .additional_mass_properties(MassProperties::new(Vector::ZERO, 1.0, inertia)),
    );
    let cam = world.colliders.insert_with_parent(
        ColliderBuilder::new(SharedShape::new(super::rig::polygon(outline.vertices())?))
            .mass_properties(super::rig::NO_MASS)
            .friction(mu),
        cam_body,
        &mut world.bodies,
    );
    world
        .impulse_joints
        .insert(ground, cam_body, RevoluteJointBuilder::new(), true);
    let h0 = SupportMap::new(outline).query(shift - theta0).h;
    let (retainer, face, _) = add_retainer(&mut world, ground, s, h0, RETAINER_MASS_KG);
    world.colliders[face].set_friction(mu);
    let _ = cam;
    // Quasi-static: the force rises linearly over the first half of `hold_s`, so that
    // no impact of the contact building up kicks the cam.
    let steps = (hold_s / settings.dt).round() as usize;
    let ramp = (steps / 2).max(1);
    let mut turns = [0.0; 2];
    let mut k = 0usize;
    for turn in &mut turns {
        for _ in 0..steps {
            k += 1;
            let f = force * (k as f64 / ramp as f64).min(1.0);
            let body = &mut world.bodies[retainer];
            body.reset_forces(true);
            body.add_force(Vector::new(-s.x * f, -s.y * f), true);
            world.step();
        }
        *turn = world.bodies[cam_body].rotation().angle() - theta0;
    }
    Some((turns[0], turns[1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CheckParams, FLUSH_TOL_M, Outline, SupportMap, expand};
    use crate::scene::{ProfileForm, load_profile};

    /// Sweeps `profile` (flanks expanded with 1 024 segments) from `from_deg` over 20°
    /// at 0.5 rad/s under 500 N with the shift direction at `shift_deg`; returns the RMS
    /// errors (contact vs F·x(θ), contact vs geometric, power vs geometric over 2 ms) and
    /// the largest retainer height error (m).
    fn sweep(profile: &str, shift_deg: f64, from_deg: f64) -> (f64, f64, f64, f64) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(profile);
        let profile = load_profile(&path).unwrap();
        let ProfileForm::Facets(facets) = &profile.form else {
            panic!("the profile is in facet form")
        };
        let outline = Outline::new(&expand(facets, 1024).unwrap(), true).unwrap();
        let shift = shift_deg.to_radians();
        let map = SupportMap::new(&outline);
        let (theta0, omega, force) = (from_deg.to_radians(), 0.5, 500.0);
        let h0 = map.query(shift - theta0).h;
        let settings = RigSettings {
            dt: 1e-4,
            ..RigSettings::default()
        };
        let mut rig =
            SpragRetainerRig::new(&outline, shift, theta0, omega, h0, force, settings).unwrap();
        let steps = (20f64.to_radians() / omega / settings.dt) as usize;
        let (mut sq, mut sq_ref, mut max_h) = (0.0, 0.0, 0.0f64);
        let (mut sq_geo, mut sq_win) = (0.0, 0.0);
        // Power balance over 2 ms windows: per step the retainer moves by ~0.1 µm and
        // its contact-compliance jitter dominates Δh.
        const WINDOW: usize = 20;
        let (mut win_pow, mut win_geo) = (0.0, 0.0);
        for k in 0..steps {
            let lt = rig.step();
            let theta = theta0 + omega * rig.t;
            let q = map.query(shift - theta);
            max_h = max_h.max((rig.retainer_h() - q.h).abs());
            if k > 100 {
                let t_geom = force * q.arm;
                sq += (lt.contact - t_geom).powi(2);
                sq_ref += t_geom.powi(2);
                sq_geo += (lt.contact - lt.geometric).powi(2);
                win_pow += lt.power;
                win_geo += lt.geometric;
                if (k - 100) % WINDOW == 0 {
                    sq_win += WINDOW as f64 * ((win_pow - win_geo) / WINDOW as f64).powi(2);
                    win_pow = 0.0;
                    win_geo = 0.0;
                }
            }
        }
        (
            (sq / sq_ref).sqrt(),
            (sq_geo / sq_ref).sqrt(),
            (sq_win / sq_ref).sqrt(),
            max_h,
        )
    }

    #[test]
    fn quasi_static_sweep_reproduces_f_times_arm() {
        // Vertex contact on a flank under a constant 500 N: the reference sprag cam from
        // 20° to 40° (between the high and middle locks), the mechanism's from 65° to 85°
        // (between the middle and low locks). With the file's 64 flank segments the
        // contact-point arm is quantised to about half an edge (docs/model.md, *rapier as we use it*): 2 % at 64.
        for (profile, shift, from) in [
            ("profiles/reference_sprag.json", 90.0, 20.0),
            ("profiles/mechanism_sprag.json", 180.0, 65.0),
        ] {
            let (rms, rms_geo, rms_win, max_h) = sweep(profile, shift, from);
            eprintln!(
                "{profile}: torque RMS error {rms:e}, retainer height error {max_h:e} m; audit: contact vs geometric {rms_geo:e}, power vs geometric {rms_win:e} over 2 ms"
            );
            // The three estimates of the solver audit agree within 2 % RMS (the power
            // balance over 2 ms windows).
            assert!(
                rms_geo < 0.02 && rms_win < 0.02,
                "{profile}: audit {rms_geo}, {rms_win}"
            );
            assert!(rms < 0.01, "{profile}: contact torque vs F·x(θ): {rms}");
            assert!(
                max_h < 5e-6,
                "{profile}: retainer height vs h(θ): {max_h:e} m"
            );
        }
    }

    #[test]
    fn friction_holds_the_cam_exactly_where_the_check_says_its_arm_is_within_mu_h() {
        // A quasi-static sweep over the mechanism's sprag cam between the middle and the
        // low lock, every 0.5°: the free cam under 500 N, μ = 0.1, for 40 ms. The check
        // says friction alone holds it where |x| ≤ μ·h; rapier must agree at every angle
        // but those within one sweep step of where that condition changes.
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/mechanism_sprag.json");
        let profile = load_profile(&path).unwrap();
        let ProfileForm::Facets(facets) = &profile.form else {
            panic!("the profile is in facet form")
        };
        let outline = Outline::new(&expand(facets, 1024).unwrap(), true).unwrap();
        let (shift, mu, step) = (180f64.to_radians(), 0.1, 0.5f64.to_radians());
        let map = SupportMap::new(&outline);
        let settings = RigSettings {
            dt: 1e-4,
            ..RigSettings::default()
        };
        let angles: Vec<f64> = (0..=80)
            .map(|k| 56f64.to_radians() + k as f64 * step)
            .collect();
        let check_held = |theta: f64| {
            let q = map.query(shift - theta);
            q.arm.abs() <= mu * q.h
        };
        let (mut agree, mut compared, mut transitions) = (0, 0, 0);
        for (k, &theta) in angles.iter().enumerate() {
            let (turned, later) =
                friction_hold_turn(&outline, shift, theta, 500.0, mu, 2.5e-6, 0.02, settings)
                    .unwrap();
            // Held: it stands still between 20 and 40 ms (the turn before is the friction
            // building up in the compliant contact as the force rises, under a degree).
            let held = (later - turned).abs() < 1e-4 && turned.abs() < 1f64.to_radians();
            let want = check_held(theta);
            let near = [theta - step, theta + step]
                .iter()
                .any(|&t| check_held(t) != want);
            if near {
                transitions += 1;
                continue;
            }
            compared += 1;
            if held == want {
                agree += 1;
            } else {
                eprintln!(
                    "{:.2}°: rapier turned {:.4}°, check says held = {want} (arm {:.4} mm, μh {:.4} mm)",
                    theta.to_degrees(),
                    turned.to_degrees(),
                    map.query(shift - theta).arm * 1e3,
                    mu * map.query(shift - theta).h * 1e3
                );
            }
            let _ = k;
        }
        eprintln!("{agree} of {compared} angles agree; {transitions} next to a change left out");
        assert!(transitions >= 2, "the sweep crosses the hold boundary");
        assert_eq!(agree, compared);
    }

    #[test]
    fn lock_state_from_the_poses_matches_the_check() {
        // The cam held at the middle lock (flush facet) and on the flank at 30°.
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/reference_sprag.json");
        let profile = load_profile(&path).unwrap();
        let params = CheckParams::default();
        let map = SupportMap::new(&profile.outline);
        for (deg, locked) in [(52.5, true), (30.0, false)] {
            let theta = f64::to_radians(deg);
            let q = map.query(params.shift - theta);
            let mut rig = SpragRetainerRig::new(
                &profile.outline,
                params.shift,
                theta,
                0.0,
                q.h,
                500.0,
                RigSettings::default(),
            )
            .unwrap();
            for _ in 0..50 {
                rig.step();
            }
            let lock = rig.lock_state(FLUSH_TOL_M, params.min_facet_width).unwrap();
            assert_eq!(lock.locked, locked, "{deg}°: {lock:?}");
            assert!(
                lock.depth > 0.0 && lock.depth < 1e-6,
                "{deg}°: depth {}",
                lock.depth
            );
            // Margin: the check's at the flush facet; minus the arm on a flank.
            let expect = if locked { q.margin() } else { -q.arm.abs() };
            assert!(
                (lock.margin - expect).abs() < 2e-6,
                "{deg}°: margin {} vs {expect}",
                lock.margin
            );
            assert!(
                (lock.foot.norm() - q.h).abs() < 2e-6,
                "{deg}°: foot {:?}",
                lock.foot
            );
        }
    }
}
