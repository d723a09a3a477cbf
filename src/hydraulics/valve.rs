//! The 3-position solenoid directional control valve.
//!
//! The spool position `s ∈ [−1, 1]` follows the commanded position `s*` of the mode
//! through a first-order lag, `ds/dt = (s* − s)/τ`:
//!
//! | mode | s* | open paths |
//! |---|---|---|
//! | high | −1 | P→B, A→T (C closed) |
//! | middle | 0 | P→A, P→B, C→T |
//! | low | +1 | P→A, B→T (C closed) |
//!
//! Each path is an orifice of its full area (supply paths P→A, P→B: `A_s`; return
//! paths A→T, B→T, C→T: `A_r`) times a piecewise-linear
//! opening of `s` (a spool passes through the middle position on its way between the
//! ends): `P→A: clamp(1 + s)`, `A→T: clamp(−s)`, `P→B: clamp(1 − s)`, `B→T: clamp(s)`,
//! `C→T: clamp(1 − |s|)`, with `clamp` to [0, 1].

use serde::{Deserialize, Serialize};

/// A commanded valve position, named by the lift it selects.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// High lift: swing angle θ_min, oil to B.
    High,
    /// Middle lift: the vane stops on port C.
    Middle,
    /// Low lift: swing angle θ_max, oil to A.
    Low,
}

impl Mode {
    /// The spool position the mode commands.
    pub fn spool(self) -> f64 {
        match self {
            Mode::High => -1.0,
            Mode::Middle => 0.0,
            Mode::Low => 1.0,
        }
    }

    /// Lower-case name, as in scene files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Mode::High => "high",
            Mode::Middle => "middle",
            Mode::Low => "low",
        }
    }

    /// Index 0, 1, 2 for high, middle, low (the order of the swing angle).
    pub fn index(self) -> usize {
        match self {
            Mode::High => 0,
            Mode::Middle => 1,
            Mode::Low => 2,
        }
    }
}

/// Valve parameters (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionalValve {
    /// Full area of the supply paths P→A, P→B (m²).
    pub supply_area_m2: f64,
    /// Full area of the return paths A→T, B→T, C→T (m²).
    pub return_area_m2: f64,
    /// Time constant τ of the spool lag (s).
    pub time_constant_s: f64,
}

/// Open areas of the five paths (m²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ValveAreas {
    /// Supply → line A.
    pub p_a: f64,
    /// Line A → tank.
    pub a_t: f64,
    /// Supply → line B.
    pub p_b: f64,
    /// Line B → tank.
    pub b_t: f64,
    /// Line C → tank.
    pub c_t: f64,
}

impl DirectionalValve {
    /// Spool speed ds/dt for the spool at `s` commanded to `target`.
    pub fn spool_rate(&self, s: f64, target: f64) -> f64 {
        (target - s) / self.time_constant_s
    }

    /// Open areas at spool position `s`.
    pub fn areas(&self, s: f64) -> ValveAreas {
        let (sup, ret) = (self.supply_area_m2, self.return_area_m2);
        let c = |x: f64| x.clamp(0.0, 1.0);
        ValveAreas {
            p_a: sup * c(1.0 + s),
            a_t: ret * c(-s),
            p_b: sup * c(1.0 - s),
            b_t: ret * c(s),
            c_t: ret * c(1.0 - s.abs()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_positions_open_the_specified_paths() {
        let v = DirectionalValve {
            supply_area_m2: 1.0,
            return_area_m2: 1.0,
            time_constant_s: 5e-3,
        };
        let hi = v.areas(Mode::High.spool());
        assert_eq!(
            (hi.p_a, hi.a_t, hi.p_b, hi.b_t, hi.c_t),
            (0.0, 1.0, 1.0, 0.0, 0.0)
        );
        let mid = v.areas(Mode::Middle.spool());
        assert_eq!(
            (mid.p_a, mid.a_t, mid.p_b, mid.b_t, mid.c_t),
            (1.0, 0.0, 1.0, 0.0, 1.0)
        );
        let lo = v.areas(Mode::Low.spool());
        assert_eq!(
            (lo.p_a, lo.a_t, lo.p_b, lo.b_t, lo.c_t),
            (1.0, 0.0, 0.0, 1.0, 0.0)
        );
    }

    #[test]
    fn first_order_lag() {
        let v = DirectionalValve {
            supply_area_m2: 1.0,
            return_area_m2: 1.0,
            time_constant_s: 4e-3,
        };
        // Exact: s(t) = s* + (s0 − s*) e^{−t/τ}; explicit Euler with tiny steps agrees.
        let (mut s, dt) = (-1.0, 1e-7);
        for _ in 0..40_000 {
            s += dt * v.spool_rate(s, 1.0);
        }
        let exact = 1.0 - 2.0 * (-1f64).exp();
        assert!((s - exact).abs() < 1e-5, "{s} vs {exact}");
    }
}
