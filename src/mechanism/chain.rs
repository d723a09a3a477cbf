//! The analytic kinematics of the valve train: camshaft lobe → intermediate
//! cam (lever) → tappet, the reference the rapier mechanism is tested against.
//!
//! World frame = the sprag cam's frame. The lobe turns about the camshaft axis `C`; turned
//! by `φ`, its support function in the world direction `β` is `r_b + L(φ − β)` (a
//! flat-follower lobe, [`LiftTable`]). The lever turns about the pivot `P` by `ψ`
//! (counter-clockwise positive; it lifts turning clockwise, lever angle `ψ' = −ψ`). Its
//! follower face has the lever-frame outward normal `m₀` (angle `α_f`) and offset `e`:
//! the world line `{q : m(ψ)·(q − P) = e}` with `m(ψ)` at `α_f + ψ`. The face touches the
//! lobe when the lobe's support in the direction `−m` reaches it:
//!
//! `f(ψ) = m(ψ)·(C − P) − e − r_b − L(φ − α_f − ψ − π) = 0`,
//! `f'(ψ) = t(ψ)·(C − P) + L'(φ − α_f − ψ − π)`, `t = m` turned by +90°,
//!
//! solved by Newton from the previous angle. The output contour is a flat-follower cam
//! about the pivot with lift `g(ψ')` along −y (the valve direction); with the tappet's
//! flat face perpendicular to the valve axis and a valve lash `λ`, the valve lift is
//!
//! `x_v = max(0, g(−ψ) − λ)`,
//!
//! and the contact on the tappet face lies `g'(ψ')` from the pivot along +x. Because the
//! base arc (`g = 0`) is concentric with the pivot and the shift direction is
//! perpendicular to the valve axis, the closed valve does not depend on the pivot.

use std::f64::consts::PI;

use super::lobe::{CURVATURE_SAMPLES, LiftTable};
use crate::geometry::Vec2;

/// The lobe + lever + tappet chain (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Lobe lift table.
    pub lobe: LiftTable,
    /// Lobe base circle radius (m).
    pub lobe_base: f64,
    /// Camshaft axis (world, m).
    pub cam_axis: Vec2,
    /// Follower face outward normal in the lever frame (rad).
    pub face_normal: f64,
    /// Follower face offset from the pivot along its normal (m).
    pub face_offset: f64,
    /// Output contour lift against clockwise lever angle.
    pub output: LiftTable,
    /// Output contour base radius (m).
    pub output_base: f64,
    /// Valve lash (m).
    pub lash: f64,
}

impl Chain {
    /// The residual `f(ψ)` and `f'(ψ)` of the face–lobe tangency.
    pub fn tangency(&self, phi: f64, pivot: Vec2, psi: f64) -> (f64, f64) {
        let a = self.face_normal + psi;
        let (s, c) = a.sin_cos();
        let d = Vec2::new(self.cam_axis.x - pivot.x, self.cam_axis.y - pivot.y);
        let (l, l1, _) = self.lobe.eval(phi - a - PI);
        (
            c * d.x + s * d.y - self.face_offset - self.lobe_base - l,
            -s * d.x + c * d.y + l1,
        )
    }

    /// The lever angle ψ (rad) at cam angle `phi` with the pivot at `pivot`, by Newton
    /// from `guess`; None if it does not converge (the face cannot reach the lobe).
    pub fn lever_angle(&self, phi: f64, pivot: Vec2, guess: f64) -> Option<f64> {
        let mut psi = guess;
        for _ in 0..50 {
            let (f, df) = self.tangency(phi, pivot, psi);
            if !(df.abs() > 1e-12) {
                return None;
            }
            let step = (f / df).clamp(-0.2, 0.2);
            psi -= step;
            if step.abs() < 1e-14 {
                return Some(psi);
            }
        }
        let (f, _) = self.tangency(phi, pivot, psi);
        (f.abs() < 1e-12).then_some(psi)
    }

    /// Output contour lift `g(−ψ)` and its derivatives with respect to the clockwise
    /// lever angle ψ' = −ψ (m, m/rad, m/rad²).
    pub fn contour(&self, psi: f64) -> (f64, f64, f64) {
        self.output.eval(-psi)
    }

    /// Valve lift (m) at lever angle ψ: `max(0, g(−ψ) − λ)`.
    pub fn valve_lift(&self, psi: f64) -> f64 {
        (self.contour(psi).0 - self.lash).max(0.0)
    }

    /// The lever-frame outline of the output contour (CCW), the flat-follower envelope
    /// `p(α) = h n + h' t` with `h(α) = base + g(α + 90°)`, sampled every `fine` rad for
    /// lever angles ψ' in `[lo, hi]` and every `coarse` rad elsewhere (the part that never
    /// touches the tappet). Errors name the lever angle of a non-positive radius of
    /// curvature `ρ = h + h''`.
    pub fn output_outline(
        &self,
        lo: f64,
        hi: f64,
        fine: f64,
        coarse: f64,
    ) -> Result<Vec<Vec2>, super::LobeError> {
        let mut alphas = Vec::new();
        let start = -PI / 2.0 + hi; // α of ψ' = hi, then around to ψ' = lo + 2π
        let end = -PI / 2.0 + lo + 2.0 * PI;
        let mut a = -PI / 2.0 + lo;
        while a < start {
            alphas.push(a);
            a += fine;
        }
        let mut a = start;
        while a < end {
            alphas.push(a);
            a += coarse;
        }
        let worst =
            super::lobe::min_curvature_radius(&self.output, self.output_base, CURVATURE_SAMPLES);
        if !(worst.0 > 0.0) {
            return Err(super::LobeError::Curvature {
                angle_deg: worst.1.to_degrees(),
                rho_mm: worst.0 * 1e3,
            });
        }
        Ok(alphas
            .into_iter()
            .map(|alpha| {
                let (g, g1, _) = self.output.eval(alpha + PI / 2.0);
                let h = self.output_base + g;
                let (s, c) = alpha.sin_cos();
                Vec2::new(h * c - g1 * s, h * s + g1 * c)
            })
            .collect())
    }
}
