//! Where the valve train is quiet, so that the coupled run may take a longer step there.
//!
//! Most of a run is quiet: the valve is on its seat about three quarters of each crank
//! cycle at the reference, and between switches the sprag cam rests in its lock. The
//! analytic chain says where the valve stays closed: with the pivot where the retainer
//! now holds it, the lever's angle `ψ(φ)` on the lobe at camshaft angle `φ` solves the
//! face–lobe tangency (`Chain::lever_angle`), and the valve stays closed while the
//! output contour's lift `g(−ψ)` stays below the lash `λ`. A step from `t₀` to `t₁` is
//! **quiet** when at [`QUIET_SAMPLES`] camshaft angles from `φ(t₀)` to `φ(t₁)` plus
//! [`QUIET_MARGIN_RAD`] the contour's lift stays below `(1 − QUIET_LASH_FRACTION)·λ`
//! — the valve closed by half the lash to spare — and the lever's inertia torque
//! `I_l·ψ''` (second differences of those angles) stays below
//! [`QUIET_INERTIA_FRACTION`] of the return spring's closing torque, so that the lobe's
//! contact carries nearly the spring's static force. The coupling also asks that the valve
//! is seated at the start and the sprag cam at rest
//! ([`super::contact::QUIET_SWING_SPEED_RAD_S`]).
//!
//! The run then steps `mechanism.quiet_step_s` (a whole number of fine steps, dividing
//! the output step) instead of `mechanism.step_s`; the valve events and every step that
//! starts or ends near one keep the fine step the accuracy tests need. A test
//! (`tests/it/mechanism.rs`) checks that the quiet step changes no switch response,
//! lock margin or peak lift by more than 1 %.

use crate::geometry::Vec2;
use crate::mechanism::MechanismSetup;

/// Camshaft angles sampled over a quiet step (its ends included).
pub const QUIET_SAMPLES: usize = 5;
/// Camshaft angle beyond the step's end that must be quiet too (rad): 2°.
pub const QUIET_MARGIN_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// The part of the lash that must be left between the output contour and the tappet.
pub const QUIET_LASH_FRACTION: f64 = 0.5;
/// The largest share of the return spring's closing torque that the lever's inertia
/// torque `I_l·ψ''` may take over a quiet step: the lobe's contact then carries nearly
/// the spring's static force, which the longer step resolves (at 9000 rpm the lever's
/// inertia on the lobe's flanks sank the contact 0.13 mm within a quiet step).
pub const QUIET_INERTIA_FRACTION: f64 = 0.1;

/// Whether the valve stays closed, by the analytic chain, from `t0` to `t1` (s)
/// with the pivot at `pivot` (world, m) and the lever now at `psi` (rad).
pub fn valve_stays_closed(ms: &MechanismSetup, pivot: Vec2, psi: f64, t0: f64, t1: f64) -> bool {
    let ch = &ms.chain;
    let phi0 = ms.cam_angle0 + ms.cam_speed * t0;
    let phi1 = ms.cam_angle0 + ms.cam_speed * t1 + QUIET_MARGIN_RAD;
    let limit = (1.0 - QUIET_LASH_FRACTION) * ch.lash;
    let dphi = (phi1 - phi0) / (QUIET_SAMPLES - 1) as f64;
    let mut angles = [0.0; QUIET_SAMPLES];
    let mut guess = psi;
    for (k, slot) in angles.iter_mut().enumerate() {
        match ch.lever_angle(phi0 + dphi * k as f64, pivot, guess) {
            Some(p) if ch.contour(p).0 < limit => (guess, *slot) = (p, p),
            _ => return false,
        }
    }
    // The lever's angular acceleration on the lobe, against the return spring.
    let w2 = ms.cam_speed * ms.cam_speed;
    for k in 1..QUIET_SAMPLES - 1 {
        let alpha = (angles[k + 1] - 2.0 * angles[k] + angles[k - 1]) / (dphi * dphi) * w2;
        let spring = ms.return_spring.torque(pivot, angles[k]).abs();
        if ms.lever_inertia * alpha.abs() > QUIET_INERTIA_FRACTION * spring {
            return false;
        }
    }
    true
}
