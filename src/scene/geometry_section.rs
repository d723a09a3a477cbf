//! The scene's `geometry` section (the sprag cam's shift direction, swing and middle
//! lock angle) and `engine` section (crank speed and start angle).
//!
//! ```json
//! "geometry": {"shift_deg": 180.0, "swing_deg": [0.0, 105.0], "middle_deg": 52.5},
//! "engine": {"crank_speed_rpm": 2000.0, "crank_start_deg": 0.0}
//! ```

use serde::Deserialize;

use super::validate::Validator;
use crate::error::Result;

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGeometry {
    shift_deg: f64,
    swing_deg: [f64; 2],
    middle_deg: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEngine {
    crank_speed_rpm: f64,
    crank_start_deg: f64,
}

/// The validated `geometry` section (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Geometry {
    /// World direction of the shift axis.
    pub shift: f64,
    /// End stops (θ_min, θ_max).
    pub swing: (f64, f64),
    /// End stops as given (deg).
    pub swing_deg: (f64, f64),
    /// The middle lock angle.
    pub middle: f64,
}

impl Geometry {
    /// The lock target angles of high, middle, low.
    pub fn targets(&self) -> [f64; 3] {
        [self.swing.0, self.middle, self.swing.1]
    }
}

/// The validated `engine` section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Engine {
    /// Crank speed (rpm).
    pub rpm: f64,
    /// Crank speed (rad/s).
    pub crank_speed: f64,
    /// Crank angle at t = 0 (rad).
    pub crank_start: f64,
}

pub(super) fn geometry(v: &Validator, g: &RawGeometry) -> Result<Geometry> {
    v.range("geometry.shift_deg", g.shift_deg, -360.0, 360.0)?;
    let lo = v.range("geometry.swing_deg[0]", g.swing_deg[0], -360.0, 360.0)?;
    let hi = v.range("geometry.swing_deg[1]", g.swing_deg[1], -360.0, 360.0)?;
    if hi <= lo {
        return Err(v.err(
            "geometry.swing_deg",
            format!(
                "the end stops [{}, {}] must increase",
                super::json::short_number(lo),
                super::json::short_number(hi)
            ),
        ));
    }
    let mid = g.middle_deg;
    if !(mid > lo && mid < hi) {
        return Err(v.err(
            "geometry.middle_deg",
            format!(
                "{} must lie strictly between the end stops {} and {}",
                super::json::short_number(mid),
                super::json::short_number(lo),
                super::json::short_number(hi)
            ),
        ));
    }
    Ok(Geometry {
        shift: g.shift_deg.to_radians(),
        swing: (lo.to_radians(), hi.to_radians()),
        swing_deg: (lo, hi),
        middle: mid.to_radians(),
    })
}

pub(super) fn engine(v: &Validator, e: &RawEngine) -> Result<Engine> {
    let rpm = v.positive("engine.crank_speed_rpm", e.crank_speed_rpm, 20_000.0)?;
    v.range("engine.crank_start_deg", e.crank_start_deg, -720.0, 720.0)?;
    Ok(Engine {
        rpm,
        crank_speed: rpm / 60.0 * std::f64::consts::TAU,
        crank_start: e.crank_start_deg.to_radians(),
    })
}
