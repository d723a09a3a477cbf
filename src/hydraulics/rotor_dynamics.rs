//! Rotor equation of motion for the stand-alone runs.
//!
//! `I·θ'' = T_drive + T_load − B·θ' − T_c·tanh(θ'/ω_s) + T_stop(θ, θ')`
//!
//! * viscous friction `B·θ'`; Coulomb friction `T_c` smoothed over `ω_s` (a stated
//!   regularisation: below `ω_s` the friction is viscous-like, so the rotor creeps
//!   under a torque below `T_c` instead of sticking);
//! * end stops at θ_min and θ_max as stiff one-sided spring–dampers: with the
//!   penetration `e > 0`, `T_stop = ∓max(0, K_m·e + c_m·ė)` (no pull when leaving).
//!
//! In the coupled model the rotor is the rapier body instead.

/// Rotor parameters (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorDynamics {
    /// Moment of inertia of rotor + sprag cam I (kg·m²).
    pub inertia_kg_m2: f64,
    /// Viscous friction B (N·m·s/rad).
    pub viscous_nm_s: f64,
    /// Coulomb friction T_c (N·m).
    pub coulomb_nm: f64,
    /// Speed over which the Coulomb friction is smoothed ω_s (rad/s).
    pub coulomb_speed_rad_s: f64,
    /// End stop stiffness K_m (N·m/rad).
    pub stop_stiffness_nm_rad: f64,
    /// End stop damping c_m (N·m·s/rad).
    pub stop_damping_nm_s: f64,
    /// End stops (θ_min, θ_max) (rad).
    pub swing: (f64, f64),
}

impl RotorDynamics {
    /// Friction torque (N·m), opposing `omega`.
    pub fn friction(&self, omega: f64) -> f64 {
        -self.viscous_nm_s * omega - self.coulomb_nm * (omega / self.coulomb_speed_rad_s).tanh()
    }

    /// End-stop torque (N·m).
    pub fn stop(&self, theta: f64, omega: f64) -> f64 {
        let (lo, hi) = self.swing;
        if theta < lo {
            (self.stop_stiffness_nm_rad * (lo - theta) - self.stop_damping_nm_s * omega).max(0.0)
        } else if theta > hi {
            -(self.stop_stiffness_nm_rad * (theta - hi) + self.stop_damping_nm_s * omega).max(0.0)
        } else {
            0.0
        }
    }

    /// Angular acceleration (rad/s²) under drive and load torque (N·m).
    pub fn acceleration(&self, theta: f64, omega: f64, drive: f64, load: f64) -> f64 {
        (drive + load + self.friction(omega) + self.stop(theta, omega)) / self.inertia_kg_m2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotor() -> RotorDynamics {
        RotorDynamics {
            inertia_kg_m2: 2.5e-6,
            viscous_nm_s: 1e-4,
            coulomb_nm: 0.02,
            coulomb_speed_rad_s: 0.01,
            stop_stiffness_nm_rad: 2e3,
            stop_damping_nm_s: 0.1,
            swing: (0.0, 105f64.to_radians()),
        }
    }

    #[test]
    fn friction_and_stops() {
        let r = rotor();
        assert!((r.friction(10.0) + 1e-3 + 0.02).abs() < 1e-12);
        assert_eq!(r.friction(0.0), 0.0);
        assert_eq!(r.stop(0.5, 3.0), 0.0);
        // 1 mrad into the lower stop at rest: K·e pushes up.
        assert!((r.stop(-1e-3, 0.0) - 2.0).abs() < 1e-12);
        // Leaving fast: no pull.
        assert_eq!(r.stop(-1e-3, 100.0), 0.0);
        assert!((r.stop(r.swing.1 + 1e-3, 0.0) + 2.0).abs() < 1e-12);
    }

    #[test]
    fn static_deflection_against_a_stop() {
        // T = 1.5 N·m into the stop: e = T/K_m.
        let r = rotor();
        let e = 1.5 / r.stop_stiffness_nm_rad;
        assert!(r.acceleration(r.swing.1 + e, 0.0, 1.5, 0.0).abs() < 1e-6);
    }
}
