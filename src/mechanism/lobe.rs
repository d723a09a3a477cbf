//! Cam lobes from lift tables: the convex outline a flat-faced follower sees.
//!
//! A lift table gives the follower lift `L(ψ)` against the cam angle ψ over one
//! revolution, as valve-train engineers exchange them (CSV `cam_deg,lift_mm` or JSON).
//! It is interpolated by a periodic C² cubic spline. For a flat follower face the cam's
//! support function in its own frame is `h(α) = r_b + L(−α)` (the cam turns
//! counter-clockwise: turned by ψ, the world direction β sees `r_b + L(ψ − β)`), and
//! the outline is the envelope
//!
//! `p(α) = h(α)·n(α) + h'(α)·t(α)`, `n = (cos α, sin α)`, `t = (−sin α, cos α)`,
//!
//! with radius of curvature `ρ(α) = h + h''`. A flat follower can follow the lobe only
//! where `ρ > 0` (otherwise the envelope has a cusp and the face would bridge a hollow);
//! [`flat_follower_outline`] reports the worst angle when it cannot.

use std::f64::consts::TAU;

use super::spline::PeriodicSpline;
use crate::geometry::Vec2;

/// A periodic lift table (SI: rad, m).
#[derive(Debug, Clone, PartialEq)]
pub struct LiftTable {
    /// Name.
    pub name: String,
    /// Cam angles ψ (rad), increasing within one revolution.
    pub angle: Vec<f64>,
    /// Lift L (m) at those angles.
    pub lift: Vec<f64>,
    spline: PeriodicSpline,
}

/// Why a lift table or lobe is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LobeError {
    /// The table has too few rows, is not increasing, or spans more than a revolution.
    #[error(
        "the lift table must have at least 3 rows with cam angles increasing within one revolution (360°)"
    )]
    Table,
    /// A lift is negative or not finite.
    #[error("lift {lift_mm} mm at cam angle {angle_deg}° must be finite and ≥ 0")]
    Lift {
        /// Cam angle (deg).
        angle_deg: f64,
        /// Lift (mm).
        lift_mm: f64,
    },
    /// The flat follower cannot follow the lobe.
    #[error(
        "a flat follower cannot follow this lobe: radius of curvature {rho_mm:.3} mm at cam angle {angle_deg:.2}° (base radius + lift + lift'' must stay > 0; use a larger base radius or a gentler lift)"
    )]
    Curvature {
        /// Cam angle ψ (deg) of the smallest radius of curvature.
        angle_deg: f64,
        /// That radius (mm).
        rho_mm: f64,
    },
}

impl LiftTable {
    /// A cycloidal rise and fall of `lift` (m) over `beta` (rad) each, dwell otherwise,
    /// tabulated at `n` equal steps of the revolution: `L = lift·(u − sin(2πu)/2π)`,
    /// `u` rising 0 → 1 over the rise and falling back over the fall (the measurement
    /// rig's lobe, [`super::cam_tappet::CamRig`]).
    pub fn cycloidal(lift: f64, beta: f64, n: usize) -> Result<LiftTable, LobeError> {
        let f = |psi: f64| {
            let u = if psi < beta {
                psi / beta
            } else if psi < 2.0 * beta {
                2.0 - psi / beta
            } else {
                0.0
            };
            lift * (u - (TAU * u).sin() / TAU)
        };
        let angle: Vec<f64> = (0..n).map(|k| k as f64 * TAU / n as f64).collect();
        let l = angle.iter().map(|&a| f(a)).collect();
        LiftTable::new("cycloidal", angle, l)
    }

    /// A table from cam angles (rad) and lifts (m).
    pub fn new(name: &str, angle: Vec<f64>, lift: Vec<f64>) -> Result<Self, LobeError> {
        for (a, l) in angle.iter().zip(&lift) {
            if !l.is_finite() || *l < 0.0 || !a.is_finite() {
                return Err(LobeError::Lift {
                    angle_deg: a.to_degrees(),
                    lift_mm: l * 1e3,
                });
            }
        }
        let spline = PeriodicSpline::new(&angle, &lift, TAU).ok_or(LobeError::Table)?;
        Ok(Self {
            name: name.to_string(),
            angle,
            lift,
            spline,
        })
    }

    /// Lift and its first two derivatives with respect to ψ at cam angle `psi` (rad).
    pub fn eval(&self, psi: f64) -> (f64, f64, f64) {
        self.spline.eval(psi)
    }

    /// Largest lift in the table (m).
    pub fn max_lift(&self) -> f64 {
        self.lift.iter().copied().fold(0.0, f64::max)
    }
}

/// Samples over a revolution at which a contour's radius of curvature is checked (every
/// 0.05°): fine against the lift tables' 1° rows, whose cubic spline curves smoothly
/// between them.
pub const CURVATURE_SAMPLES: usize = 7200;

/// The smallest radius of curvature of the flat-follower lobe and where (rad of ψ).
pub fn min_curvature_radius(table: &LiftTable, base_radius: f64, samples: usize) -> (f64, f64) {
    (0..samples)
        .map(|k| {
            let psi = k as f64 * TAU / samples as f64;
            let (l, _, l2) = table.eval(psi);
            (base_radius + l + l2, psi)
        })
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a })
}

/// The lobe outline (cam frame, CCW, `n` vertices) for a flat follower on base radius
/// `base_radius` (m). Errors when the follower cannot follow the lobe.
pub fn flat_follower_outline(
    table: &LiftTable,
    base_radius: f64,
    n: usize,
) -> Result<Vec<Vec2>, LobeError> {
    let (rho, psi) = min_curvature_radius(table, base_radius, n.max(CURVATURE_SAMPLES));
    if !(rho > 0.0) {
        return Err(LobeError::Curvature {
            angle_deg: psi.to_degrees(),
            rho_mm: rho * 1e3,
        });
    }
    Ok((0..n)
        .map(|k| {
            let alpha = k as f64 * TAU / n as f64;
            let (l, l1, _) = table.eval(-alpha);
            let h = base_radius + l;
            let dh = -l1;
            let (s, c) = alpha.sin_cos();
            Vec2::new(h * c - dh * s, h * s + dh * c)
        })
        .collect())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::{Outline, SupportMap};

    pub(crate) fn cycloidal(lift: f64, beta: f64, n: usize) -> LiftTable {
        LiftTable::cycloidal(lift, beta, n).unwrap()
    }

    #[test]
    fn outline_support_function_is_base_radius_plus_lift() {
        let t = cycloidal(8e-3, 120f64.to_radians(), 720);
        let rb = 15e-3;
        let pts = flat_follower_outline(&t, rb, 3607).unwrap();
        let outline = Outline::new(&pts, true).unwrap();
        let map = SupportMap::new(&outline);
        for k in 0..360 {
            let psi = k as f64 * TAU / 360.0;
            // Turned by ψ, the world x axis is the cam-frame direction −ψ.
            let h = map.query(-psi).h;
            let (l, _, _) = t.eval(psi);
            assert!((h - (rb + l)).abs() < 2e-7, "ψ = {k}°: {h} vs {}", rb + l);
        }
    }

    #[test]
    fn a_lobe_too_sharp_for_the_base_circle_is_reported() {
        let t = cycloidal(8e-3, 30f64.to_radians(), 720);
        let e = flat_follower_outline(&t, 5e-3, 2000).unwrap_err();
        match e {
            LobeError::Curvature { rho_mm, angle_deg } => {
                assert!(rho_mm < 0.0);
                // Peak deceleration of the rise is near its middle (15°) and the
                // apex (30°); either way inside the lift event.
                assert!(angle_deg > 0.0 && angle_deg < 60.0, "{angle_deg}");
            }
            other => panic!("{other:?}"),
        }
    }
}
