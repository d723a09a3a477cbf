//! The paper's table load model (`load.model = "table"`): `T_load = F(t, h)·x(θ)` and the
//! friction at the retainer face, with the force taken from the mechanism itself.
//!
//! * `F(t, h)` — the normal force of the retainer on the sprag cam over the 720° engine
//!   cycle, one curve per sprag angle from the rapier mechanism with the sprag cam held
//!   there ([`crate::mechanism::lock_cycle`], computed once per scene: at the locks and
//!   at a few angles between them), interpolated linearly in the retainer position
//!   `h(θ)` between the two curves that bracket it (clamped outside them) and linearly
//!   in crank angle between samples.
//! * `x(θ)`, `h(θ)` — the load-torque arm and the retainer position of the scene's sprag
//!   profile from the geometric check, tabulated every `Δθ_table` and
//!   interpolated linearly. At a flush angle the arm jumps from one end of the facet to
//!   the other; the interpolation spreads that jump over one table step, i.e. the flush
//!   contact acts as a stiff restoring spring of rate `F·(x_hi − x_lo)/Δθ_table` (a
//!   stated regularisation).
//! * Friction at the retainer face: `−μ·F·h·tanh(θ'/ω_s)`, Coulomb friction of
//!   coefficient `μ` with the arm `h` (the face lies `h` from the axis), smoothed over
//!   the rotor's Coulomb smoothing speed `ω_s`.
//! * The valve lift is the lock curves' lift interpolated the same way.
//!
//! What the table leaves out, against the contact model: the valve train's response to
//! the moving pivot (the curves are taken with the pivot held still; between them they
//! are interpolated), the slide guide's friction, and the compliance of the contacts.

use super::run::{Crank, VALVE_OPEN_M};
use crate::geometry::CheckResult;
use crate::mechanism::LockCycle;

/// One engine cycle: 720° of crank (rad).
pub const CYCLE_RAD: f64 = 4.0 * std::f64::consts::PI;

/// Load parameters (SI, angles in radians).
#[derive(Debug, Clone, PartialEq)]
pub struct TableLoad {
    /// The engine.
    pub crank: Crank,
    /// The valve-train cycles (at the locks and between them), in order of increasing
    /// retainer position.
    pub locks: Vec<LockCycle>,
    /// Friction coefficient at the retainer face.
    pub friction: f64,
    /// Speed over which the face's Coulomb friction is smoothed (rad/s).
    pub friction_speed: f64,
    /// Arm table start angle (rad).
    pub table_start: f64,
    /// Table step (rad).
    pub table_step: f64,
    /// Arm x(θ) (m) at `table_start + k·table_step`.
    pub arm_m: Vec<f64>,
    /// Retainer (pivot) position h(θ) (m) at the same angles.
    pub pivot_m: Vec<f64>,
}

/// Linear interpolation in a table starting at `start` with step `step`, clamped to its
/// ends.
fn interpolate(v: &[f64], start: f64, step: f64, x: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let u = ((x - start) / step).clamp(0.0, (v.len() - 1) as f64);
    let k = (u.floor() as usize).min(v.len().saturating_sub(2));
    let f = u - k as f64;
    match v.get(k + 1) {
        Some(&next) => v[k] + f * (next - v[k]),
        None => v[k],
    }
}

/// Where crank angle `phi` falls on a lock cycle's sample grid: the angle past the
/// cycle's first sample, reduced to [0, [`CYCLE_RAD`]), and the sample below it.
#[derive(Clone, Copy)]
struct GridPoint {
    rel: f64,
    u: f64,
    k: usize,
}

impl GridPoint {
    fn new(c: &LockCycle, n: usize, phi: f64) -> Self {
        let rel = (phi - c.crank0).rem_euclid(CYCLE_RAD);
        let u = rel / c.crank_step;
        let k = (u.floor() as usize).min(n - 1);
        GridPoint { rel, u, k }
    }
}

/// A lock cycle's curve `v` (of `n ≥ 1` samples) at grid point `g`: linear between
/// samples, and between the last sample and the first one a cycle later (periodic over
/// [`CYCLE_RAD`]).
fn periodic_at(c: &LockCycle, v: &[f64], g: GridPoint) -> f64 {
    let (n, k) = (v.len(), g.k);
    if k + 1 < n {
        v[k] + (g.u - k as f64) * (v[k + 1] - v[k])
    } else {
        // From the last sample to the first one, one cycle after it.
        let span = CYCLE_RAD - k as f64 * c.crank_step;
        let f = ((g.rel - k as f64 * c.crank_step) / span).clamp(0.0, 1.0);
        v[k] + f * (v[0] - v[k])
    }
}

/// A lock cycle's curve `v` at crank angle `phi`: periodic over [`CYCLE_RAD`], linear
/// between samples (and between the last sample and the first one a cycle later).
fn periodic(c: &LockCycle, v: &[f64], phi: f64) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    periodic_at(c, v, GridPoint::new(c, n, phi))
}

impl TableLoad {
    /// Tabulates the arm and pivot of a check's samples (taken every `table_step`).
    pub fn arm_table(result: &CheckResult) -> (f64, f64, Vec<f64>, Vec<f64>) {
        let s = &result.samples;
        let start = s.first().map_or(0.0, |x| x.theta_deg.to_radians());
        let arm = s.iter().map(|x| x.arm_mm * 1e-3).collect();
        let pivot = s.iter().map(|x| x.retainer_mm * 1e-3).collect();
        (start, result.params.step, arm, pivot)
    }

    /// The two lock cycles bracketing retainer position `h` and the weight of the
    /// second (clamped to [0, 1]).
    fn bracket(&self, h: f64) -> (&LockCycle, &LockCycle, f64) {
        let n = self.locks.len();
        let k = self.locks[..n - 1]
            .iter()
            .rposition(|c| c.retainer_h <= h)
            .unwrap_or(0)
            .min(n.saturating_sub(2));
        let (a, b) = (&self.locks[k], &self.locks[(k + 1).min(n - 1)]);
        let span = b.retainer_h - a.retainer_h;
        let w = if span > 0.0 {
            ((h - a.retainer_h) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a, b, w)
    }

    /// A lock-cycle quantity at time `t` with the retainer at `h`.
    fn cycle_value(&self, t: f64, h: f64, pick: impl Fn(&LockCycle) -> &[f64]) -> f64 {
        let phi = self.crank.angle(t);
        let (a, b, w) = self.bracket(h);
        let (pa, pb) = (pick(a), pick(b));
        // The lock cycles are sampled on one crank grid (one engine, one mechanical
        // step): the angle is reduced onto it once for both.
        let (va, vb) = if !pa.is_empty()
            && pa.len() == pb.len()
            && a.crank0 == b.crank0
            && a.crank_step == b.crank_step
        {
            let g = GridPoint::new(a, pa.len(), phi);
            (periodic_at(a, pa, g), periodic_at(b, pb, g))
        } else {
            (periodic(a, pa, phi), periodic(b, pb, phi))
        };
        va + w * (vb - va)
    }

    /// Normal force on the sprag cam F (N) at time `t` with the retainer at `h`.
    pub fn force(&self, t: f64, h: f64) -> f64 {
        self.cycle_value(t, h, |c| &c.force_n)
    }

    /// Valve lift (m) at time `t` with the retainer at `h`.
    pub fn valve_lift(&self, t: f64, h: f64) -> f64 {
        self.cycle_value(t, h, |c| &c.lift_m)
    }

    /// Whether the valve is open at time `t` with the retainer at `h`.
    pub fn valve_open(&self, t: f64, h: f64) -> bool {
        self.valve_lift(t, h) > VALVE_OPEN_M
    }

    /// The peak lift over the cycle (m) with the retainer at `h`.
    pub fn level(&self, h: f64) -> f64 {
        let (a, b, w) = self.bracket(h);
        let peak = |c: &LockCycle| c.lift_m.iter().copied().fold(0.0, f64::max);
        peak(a) + w * (peak(b) - peak(a))
    }

    /// The shortest valve event of the lock cycles (s): the shortest run of samples with
    /// the valve open (lift above `VALVE_OPEN_M`, periodic over the cycle) times the
    /// sample spacing, at the engine's crank speed; `None` when no cycle opens the valve.
    pub fn shortest_valve_event_s(&self) -> Option<f64> {
        let mut shortest: Option<f64> = None;
        for c in &self.locks {
            let open: Vec<bool> = c.lift_m.iter().map(|&l| l > VALVE_OPEN_M).collect();
            let n = open.len();
            // Start from a closed sample, so that an event across the cycle's end is one.
            let Some(closed) = open.iter().position(|&o| !o) else {
                continue;
            };
            let mut run = 0usize;
            for k in 1..=n {
                if open[(closed + k) % n] {
                    run += 1;
                } else if run > 0 {
                    let s = run as f64 * c.crank_step / self.crank.speed.abs();
                    shortest = Some(shortest.map_or(s, |x: f64| x.min(s)));
                    run = 0;
                }
            }
        }
        shortest
    }

    /// The longest integrator step for this forcing (s): half the shortest valve event,
    /// so that every event holds at least one whole step and its stages sample the
    /// force. A state at rest (the rotor held in its lock) otherwise lets the error
    /// control grow the step past a whole valve event, which it then never sees (ESDIRK3
    /// at rtol 1e-7 stepped from 0.5965 s to past 0.63 s over the event at 0.607 s:
    /// the swing 3.4e-4° off there, against 1.3e-5° elsewhere). Unbounded when no
    /// cycle opens the valve.
    pub fn longest_step(&self) -> f64 {
        self.shortest_valve_event_s()
            .map_or(f64::INFINITY, |s| 0.5 * s)
    }

    /// Arm x(θ) (m); clamped to the table's ends outside it.
    pub fn arm(&self, theta: f64) -> f64 {
        interpolate(&self.arm_m, self.table_start, self.table_step, theta)
    }

    /// Pivot (retainer) position h(θ) (m).
    pub fn pivot(&self, theta: f64) -> f64 {
        interpolate(&self.pivot_m, self.table_start, self.table_step, theta)
    }

    /// Load torque (N·m) at time `t`, swing angle `theta` and speed `omega`: the normal
    /// force's `F·x(θ)` and the face's friction `−μ·F·h·tanh(θ'/ω_s)`.
    pub fn torque(&self, t: f64, theta: f64, omega: f64) -> f64 {
        let h = self.pivot(theta);
        let f = self.force(t, h);
        f * self.arm(theta) - self.friction * f * h * (omega / self.friction_speed).tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(h: f64, peak: f64, n: usize) -> LockCycle {
        let step = CYCLE_RAD / n as f64;
        LockCycle {
            theta: 0.0,
            retainer_h: h,
            crank0: 0.0,
            crank_step: step,
            // One event over the first half of the cycle, peaking at crank 180°.
            force_n: (0..n)
                .map(|k| 20.0 + peak * (0.5 * k as f64 * step).sin().max(0.0))
                .collect(),
            lift_m: (0..n)
                .map(|k| 1e-3 * (0.5 * k as f64 * step).sin().max(0.0))
                .collect(),
            lift_off_m: 0.0,
        }
    }

    fn load() -> TableLoad {
        TableLoad {
            crank: Crank {
                speed: 2000.0 / 60.0 * std::f64::consts::TAU,
                start: 0.0,
            },
            locks: vec![
                cycle(8e-3, 200.0, 720),
                cycle(10e-3, 400.0, 720),
                cycle(12e-3, 700.0, 720),
            ],
            friction: 0.1,
            friction_speed: 0.01,
            table_start: 0.0,
            table_step: 0.1,
            arm_m: vec![0.0, 1e-3, 3e-3],
            pivot_m: vec![10e-3, 9e-3, 8e-3],
        }
    }

    #[test]
    fn the_longest_step_is_half_the_shortest_valve_event() {
        let mut l = load();
        // 1e-3·sin(φ/2) > VALVE_OPEN_M = 1e-5 from crank 2° to 358° on the 1° samples:
        // 357 open samples, each 1° of crank.
        let degree = CYCLE_RAD / 720.0 / l.crank.speed;
        let event = l.shortest_valve_event_s().expect("the valve opens");
        assert!((event - 357.0 * degree).abs() < 1e-12, "{event}");
        assert!((l.longest_step() - 0.5 * 357.0 * degree).abs() < 1e-12);
        // An event across the cycle's end is one event, not two short ones.
        l.locks[0].lift_m.rotate_left(100);
        assert!((l.shortest_valve_event_s().unwrap() - 357.0 * degree).abs() < 1e-12);
        // A cycle with a shorter event (the low lift) sets it.
        for (k, v) in l.locks[1].lift_m.iter_mut().enumerate() {
            *v = if (10..40).contains(&k) { 2e-4 } else { 0.0 };
        }
        assert!((l.shortest_valve_event_s().unwrap() - 30.0 * degree).abs() < 1e-12);
        // No event: no bound.
        for c in &mut l.locks {
            c.lift_m.fill(0.0);
        }
        assert_eq!(l.shortest_valve_event_s(), None);
        assert_eq!(l.longest_step(), f64::INFINITY);
    }

    #[test]
    fn force_is_periodic_over_720_degrees_and_interpolated_between_locks() {
        let l = load();
        let period = CYCLE_RAD / l.crank.speed; // 60 ms at 2000 rpm
        assert!((period - 0.06).abs() < 1e-12);
        let t_peak = 0.25 * period; // crank 180°: the event's peak
        assert!((l.force(t_peak, 10e-3) - 420.0).abs() < 1e-6);
        assert!((l.force(t_peak + 3.0 * period, 10e-3) - 420.0).abs() < 1e-6);
        // Half way between the middle and the high lock.
        assert!((l.force(t_peak, 11e-3) - 570.0).abs() < 1e-6);
        // Clamped outside the locks.
        assert!((l.force(t_peak, 13e-3) - 720.0).abs() < 1e-6);
        assert!((l.force(t_peak, 7e-3) - 220.0).abs() < 1e-6);
        // Between events: the closed load.
        assert!((l.force(0.75 * period, 10e-3) - 20.0).abs() < 1e-9);
        // Across the wrap from the last sample to the first.
        let last = CYCLE_RAD * (719.5 / 720.0) / l.crank.speed;
        assert!((l.force(last, 10e-3) - 20.0).abs() < 1e-9);
    }

    #[test]
    fn arm_interpolates_and_clamps_and_friction_opposes_the_motion() {
        let l = load();
        assert!((l.arm(0.05) - 0.5e-3).abs() < 1e-15);
        assert!((l.arm(0.15) - 2e-3).abs() < 1e-15);
        assert_eq!(l.arm(-1.0), 0.0);
        assert_eq!(l.arm(1.0), 3e-3);
        assert!((l.level(9e-3) - 1e-3).abs() < 1e-6);
        // At θ = 0 the arm is 0: only friction, opposing ω, of size μ·F·h.
        let t = 0.25 * CYCLE_RAD / l.crank.speed / 2.0;
        let f = l.force(t, 10e-3);
        assert!((l.torque(t, 0.0, 10.0) + 0.1 * f * 10e-3).abs() < 1e-9);
        assert!((l.torque(t, 0.0, -10.0) - 0.1 * f * 10e-3).abs() < 1e-9);
        assert_eq!(l.torque(t, 0.0, 0.0), 0.0);
    }

    #[test]
    fn cycles_on_one_grid_and_on_two_give_the_same_force() {
        // The shared grid's shortcut (one angle reduction for both cycles) is each
        // cycle's own interpolation to the bit; cycles sampled on different grids
        // (another number of samples) take the general path and agree to rounding.
        let l = load();
        let mut mixed = load();
        mixed.locks[1] = cycle(10e-3, 400.0, 1440);
        for k in 0..500 {
            let t = 1e-4 * k as f64 + 3e-6;
            for h in [8.5e-3, 10e-3, 11.3e-3] {
                let (a, b, w) = l.bracket(h);
                let phi = l.crank.angle(t);
                let va = periodic(a, &a.force_n, phi);
                let vb = periodic(b, &b.force_n, phi);
                assert_eq!(l.force(t, h), va + w * (vb - va), "t {t}, h {h}");
                // The finer cycle follows the same curve, up to its chords' sag.
                assert!(
                    (mixed.force(t, h) - l.force(t, h)).abs() < 0.02,
                    "t {t}, h {h}"
                );
            }
        }
    }
}
