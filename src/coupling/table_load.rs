//! The paper's table load model (`load.model = "table"`): `T_load = F(t)·x(θ)`.
//!
//! * `F(t)` is periodic over 720° of crank angle `φ = φ₀ + 360°·n·t/60` (n in rpm):
//!   `F_min` while the valve is closed and, over the open interval
//!   `[φ_open, φ_open + Δφ]`, either a half sine `F_min + (F_max − F_min)·sin(π·u)`
//!   (`u` the fraction of the interval) or a rectangle `F_max` with linear ramps of
//!   `φ_ramp` at each end.
//! * `x(θ)` is the load-torque arm of the scene's sprag profile from the geometric check
//!   (SPEC §3), tabulated every `Δθ_table` and interpolated linearly. At a flush angle
//!   the arm jumps from one end of the facet to the other; the interpolation spreads
//!   that jump over one table step, i.e. the flush contact acts as a stiff restoring
//!   spring of rate `F·(x_hi − x_lo)/Δθ_table` (a stated regularisation).
//! * The valve lift written with this model is nominal (there is no mechanism): the
//!   lift level interpolated linearly on the pivot position between the three lock
//!   positions, times a half sine over the open interval.

use crate::geometry::CheckResult;

/// Shape of the force over the valve-open interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceShape {
    /// `F_min + (F_max − F_min)·sin(π u)`.
    HalfSine,
    /// `F_max` with linear ramps of the given crank angle (rad) at each end.
    Rectangle {
        /// Ramp length (rad of crank).
        ramp: f64,
    },
}

/// Load parameters (SI, angles in radians).
#[derive(Debug, Clone, PartialEq)]
pub struct TableLoad {
    /// Force on the sprag cam while the valve is open (N).
    pub force_max_n: f64,
    /// Force while it is closed (retainer preload) (N).
    pub force_min_n: f64,
    /// Crank angle where the valve opens (rad, in [0, 4π)).
    pub open_start: f64,
    /// Open duration (rad of crank).
    pub open_duration: f64,
    /// Shape.
    pub shape: ForceShape,
    /// Crank speed (rad/s).
    pub crank_speed: f64,
    /// Crank angle at t = 0 (rad).
    pub crank_start: f64,
    /// Arm table start angle (rad) and step (rad).
    pub table_start: f64,
    /// Table step (rad).
    pub table_step: f64,
    /// Arm x(θ) (m) at `table_start + k·table_step`.
    pub arm_m: Vec<f64>,
    /// Retainer (pivot) position h(θ) (m) at the same angles.
    pub pivot_m: Vec<f64>,
    /// Nominal lift levels (m) at the (high, middle, low) lock pivot positions.
    pub lift_levels: [(f64, f64); 3],
}

const CYCLE: f64 = 4.0 * std::f64::consts::PI;

impl TableLoad {
    /// Tabulates the arm and pivot of a check's samples (taken every `table_step`).
    pub fn arm_table(result: &CheckResult) -> (f64, f64, Vec<f64>, Vec<f64>) {
        let s = &result.samples;
        let start = s.first().map_or(0.0, |x| x.theta_deg.to_radians());
        let arm = s.iter().map(|x| x.arm_mm * 1e-3).collect();
        let pivot = s.iter().map(|x| x.retainer_mm * 1e-3).collect();
        (start, result.params.step, arm, pivot)
    }

    /// Crank angle (rad, unwrapped) at time `t`.
    pub fn crank(&self, t: f64) -> f64 {
        self.crank_start + self.crank_speed * t
    }

    /// Position in the open interval: `Some(u ∈ [0, 1])` while the valve is open.
    pub fn open_fraction(&self, t: f64) -> Option<f64> {
        let phi = (self.crank(t) - self.open_start).rem_euclid(CYCLE);
        (phi <= self.open_duration).then(|| phi / self.open_duration)
    }

    /// Force F(t) (N).
    pub fn force(&self, t: f64) -> f64 {
        let (lo, hi) = (self.force_min_n, self.force_max_n);
        match self.open_fraction(t) {
            None => lo,
            Some(u) => match self.shape {
                ForceShape::HalfSine => lo + (hi - lo) * (std::f64::consts::PI * u).sin(),
                ForceShape::Rectangle { ramp } => {
                    let d = u.min(1.0 - u) * self.open_duration;
                    lo + (hi - lo) * (d / ramp.max(f64::MIN_POSITIVE)).min(1.0)
                }
            },
        }
    }

    fn interpolate(&self, v: &[f64], theta: f64) -> f64 {
        if v.is_empty() {
            return 0.0;
        }
        let u = ((theta - self.table_start) / self.table_step).clamp(0.0, (v.len() - 1) as f64);
        let k = (u.floor() as usize).min(v.len().saturating_sub(2));
        let f = u - k as f64;
        match v.get(k + 1) {
            Some(&next) => v[k] + f * (next - v[k]),
            None => v[k],
        }
    }

    /// Arm x(θ) (m); clamped to the table's ends outside it.
    pub fn arm(&self, theta: f64) -> f64 {
        self.interpolate(&self.arm_m, theta)
    }

    /// Pivot (retainer) position h(θ) (m).
    pub fn pivot(&self, theta: f64) -> f64 {
        self.interpolate(&self.pivot_m, theta)
    }

    /// Load torque (N·m) at time `t` and swing angle `theta`.
    pub fn torque(&self, t: f64, theta: f64) -> f64 {
        self.force(t) * self.arm(theta)
    }

    /// Nominal lift level (m) at pivot position `h`: linear between the lock positions.
    pub fn lift_level(&self, h: f64) -> f64 {
        let mut pts = self.lift_levels;
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        if h <= pts[0].0 {
            return pts[0].1;
        }
        for w in pts.windows(2) {
            if h <= w[1].0 {
                let f = (h - w[0].0) / (w[1].0 - w[0].0).max(f64::MIN_POSITIVE);
                return w[0].1 + f * (w[1].1 - w[0].1);
            }
        }
        pts[2].1
    }

    /// Nominal valve lift (m) at time `t` and swing angle `theta`.
    pub fn valve_lift(&self, t: f64, theta: f64) -> f64 {
        self.open_fraction(t).map_or(0.0, |u| {
            self.lift_level(self.pivot(theta)) * (std::f64::consts::PI * u).sin()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(shape: ForceShape) -> TableLoad {
        TableLoad {
            force_max_n: 600.0,
            force_min_n: 20.0,
            open_start: 0.0,
            open_duration: 240f64.to_radians(),
            shape,
            crank_speed: 2000.0 / 60.0 * std::f64::consts::TAU,
            crank_start: 0.0,
            table_start: 0.0,
            table_step: 0.1,
            arm_m: vec![0.0, 1e-3, 3e-3],
            pivot_m: vec![10e-3, 9e-3, 8e-3],
            lift_levels: [(10e-3, 6e-3), (9e-3, 3.5e-3), (8e-3, 1.5e-3)],
        }
    }

    #[test]
    fn force_is_periodic_over_720_degrees_of_crank() {
        let l = load(ForceShape::HalfSine);
        let period = CYCLE / l.crank_speed; // 60 ms at 2000 rpm
        assert!((period - 0.06).abs() < 1e-12);
        let t_peak = 0.5 * l.open_duration / l.crank_speed;
        assert!((l.force(t_peak) - 600.0).abs() < 1e-9);
        assert!((l.force(t_peak + 3.0 * period) - 600.0).abs() < 1e-6);
        assert_eq!(l.force(0.9 * period), 20.0);
        let r = load(ForceShape::Rectangle {
            ramp: 20f64.to_radians(),
        });
        assert_eq!(r.force(t_peak), 600.0);
        let t_ramp = 10f64.to_radians() / r.crank_speed;
        assert!((r.force(t_ramp) - 310.0).abs() < 1e-9);
    }

    #[test]
    fn arm_interpolates_and_clamps() {
        let l = load(ForceShape::HalfSine);
        assert!((l.arm(0.05) - 0.5e-3).abs() < 1e-15);
        assert!((l.arm(0.15) - 2e-3).abs() < 1e-15);
        assert_eq!(l.arm(-1.0), 0.0);
        assert_eq!(l.arm(1.0), 3e-3);
        assert!((l.lift_level(9.5e-3) - 4.75e-3).abs() < 1e-15);
        assert_eq!(l.lift_level(7e-3), 1.5e-3);
    }
}
