//! `vvl check`: is a sprag cam profile valid for the mechanism?
//!
//! The analysis range is the swing range widened by the angle tolerance on both sides,
//! so a lock whose flush angle lies within tolerance outside an end stop is found.
//! The criteria, each reported with its number:
//!
//! | check | value | passes when |
//! |---|---|---|
//! | `lock_at_{high,middle,low}_offset_deg` | \|θ_lock − θ_target\| of the nearest lock | ≤ `angle_tol_deg` |
//! | `margin_at_{high,middle,low}_mm` | margin of that lock | ≥ `min_margin_mm` |
//! | `retainer_drop_min_mm` | min of `h(lock_i) − h(lock_{i+1})`, low θ to high θ | > 0 |
//! | `middle_basin_clearance_deg` | min distance of the dead band's ends inside the middle basin | ≥ 0 |
//! | `other_locks_count` | locks in the range not matched to a target | ≤ 0 |
//!
//! Why `retainer_drop_min_mm` compares the locks and not every angle: `dh/dθ = −x`,
//! and a lock needs `x > 0` below it and `x < 0` above it, so `h` has a local minimum
//! at every lock and a maximum at every unstable point. A profile whose `h` fell
//! strictly at every angle could not lock anywhere inside the range; what the
//! mechanism needs is that the three held positions are ordered high → middle → low.

use serde::Serialize;

use super::outline::Outline;
use super::selflock::{Analysis, Bound, analyse};
use super::support::{Contact, Support, SupportMap};

/// Parameters of a check (SI: radians, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckParams {
    /// World direction of the shift axis (rad). Default 90°.
    pub shift: f64,
    /// End stops (rad). Default (0°, 105°).
    pub swing: (f64, f64),
    /// Middle lock target (rad). Default: the reference actuator's port C angle.
    pub middle: f64,
    /// Required lock margin (m). Default 0.5 mm.
    pub min_margin: f64,
    /// Half-width of the port-C dead band (rad). Default: the reference actuator's.
    pub dead_band: f64,
    /// Static friction coefficient μ at the retainer face. Default 0.
    pub friction: f64,
    /// Sampling step of the reported curve (rad). Default 0.01°.
    pub step: f64,
    /// Tolerance on lock angles (rad). Default 0.5°.
    pub angle_tol: f64,
    /// Narrowest flush facet that counts as a lock (m); narrower ones are discretised
    /// curvature of a flank. Default 0.2 mm.
    pub min_facet_width: f64,
}

/// Default required margin (m).
pub const DEFAULT_MIN_MARGIN_M: f64 = 0.5e-3;
/// Default narrowest lock facet (m).
pub const DEFAULT_MIN_FACET_WIDTH_M: f64 = 0.2e-3;
/// Default lock angle tolerance (deg).
pub const DEFAULT_ANGLE_TOL_DEG: f64 = 0.5;
/// Most samples a check will compute (guards against a tiny `--step-deg`).
pub const MAX_SAMPLES: usize = 10_000_000;

impl Default for CheckParams {
    fn default() -> Self {
        let port = crate::hydraulics::PortCGeometry::reference();
        Self {
            shift: 90f64.to_radians(),
            swing: (0.0, 105f64.to_radians()),
            middle: port.center,
            min_margin: DEFAULT_MIN_MARGIN_M,
            dead_band: port.dead_band_half_width(),
            friction: 0.0,
            step: 0.01f64.to_radians(),
            angle_tol: DEFAULT_ANGLE_TOL_DEG.to_radians(),
            min_facet_width: DEFAULT_MIN_FACET_WIDTH_M,
        }
    }
}

/// Impossible check parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A parameter is NaN or infinite.
    #[error("{name}: must be a finite number")]
    NonFinite {
        /// The flag.
        name: &'static str,
    },
    /// A parameter is out of its range.
    #[error("{name}: {value} {reason}")]
    Range {
        /// The flag.
        name: &'static str,
        /// Its value in the flag's unit.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
}

impl CheckParams {
    /// Checks the parameters for consistency.
    pub fn validate(&self) -> Result<(), ParamError> {
        let all = [
            ("--shift-deg", self.shift),
            ("--swing-deg", self.swing.0),
            ("--swing-deg", self.swing.1),
            ("--middle-deg", self.middle),
            ("--min-margin-mm", self.min_margin),
            ("--dead-band-deg", self.dead_band),
            ("--friction", self.friction),
            ("--step-deg", self.step),
            ("--angle-tol-deg", self.angle_tol),
            ("--min-facet-mm", self.min_facet_width),
        ];
        for (name, v) in all {
            if !v.is_finite() {
                return Err(ParamError::NonFinite { name });
            }
        }
        let range = |name, value: f64, reason| {
            Err(ParamError::Range {
                name,
                value,
                reason,
            })
        };
        if self.swing.1 <= self.swing.0 {
            return range(
                "--swing-deg",
                self.swing.1.to_degrees(),
                "(HI) must be greater than LO",
            );
        }
        if self.swing.1 - self.swing.0 >= std::f64::consts::TAU {
            return range(
                "--swing-deg",
                (self.swing.1 - self.swing.0).to_degrees(),
                "(HI − LO) must be less than 360°",
            );
        }
        if self.middle <= self.swing.0 || self.middle >= self.swing.1 {
            return range(
                "--middle-deg",
                self.middle.to_degrees(),
                "must lie strictly inside the swing range",
            );
        }
        if self.step <= 0.0 {
            return range("--step-deg", self.step.to_degrees(), "must be positive");
        }
        if (self.swing.1 - self.swing.0) / self.step > MAX_SAMPLES as f64 {
            return range(
                "--step-deg",
                self.step.to_degrees(),
                "gives more than 10 million samples",
            );
        }
        if self.min_margin < 0.0 {
            return range(
                "--min-margin-mm",
                self.min_margin * 1e3,
                "must not be negative",
            );
        }
        if self.dead_band < 0.0 {
            return range(
                "--dead-band-deg",
                self.dead_band.to_degrees(),
                "must not be negative",
            );
        }
        if self.min_facet_width < 0.0 {
            return range(
                "--min-facet-mm",
                self.min_facet_width * 1e3,
                "must not be negative",
            );
        }
        if self.friction < 0.0 {
            return range("--friction", self.friction, "must not be negative");
        }
        if self.angle_tol <= 0.0 || self.angle_tol >= 0.25 * (self.swing.1 - self.swing.0) {
            return range(
                "--angle-tol-deg",
                self.angle_tol.to_degrees(),
                "must be positive and well below the swing",
            );
        }
        Ok(())
    }
}

/// One lock in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LockReport {
    /// Flush angle (deg).
    pub theta_deg: f64,
    /// Retainer position h (mm).
    pub retainer_mm: f64,
    /// Margin (mm).
    pub margin_mm: f64,
    /// Facet width (mm).
    pub facet_width_mm: f64,
    /// Basin (deg).
    pub basin_deg: [f64; 2],
    /// What bounds each side of the basin: an unstable point or the end of the range.
    pub basin_bounds: [Bound; 2],
    /// Friction-extended hold range (deg), null when μ = 0.
    pub friction_hold_deg: Option<[f64; 2]>,
    /// Which target it matches, named by the lift it holds: "high" (the swing's start),
    /// "middle", "low" (the swing's end), or null for another lock.
    pub target: Option<&'static str>,
}

/// One criterion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckItem {
    /// Name; the suffix gives the unit of `value` and `limit`.
    pub name: &'static str,
    /// Whether it passes.
    pub ok: bool,
    /// Measured value (null when there is nothing to measure, e.g. no lock).
    pub value: Option<f64>,
    /// Limit it is compared with.
    pub limit: f64,
}

/// One sample of the curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Swing angle (deg).
    pub theta_deg: f64,
    /// Retainer position h (mm).
    pub retainer_mm: f64,
    /// Load-torque arm x (mm).
    pub arm_mm: f64,
    /// "vertex" or "facet".
    pub contact: &'static str,
    /// Self-locked (flush facet with the foot inside).
    pub locked: bool,
    /// Static friction alone holds: |x| ≤ μ·h.
    pub friction_locked: bool,
}

/// The report of `vvl check` (the JSON written by `--json` / `--out`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    /// Profile name.
    pub profile: String,
    /// Shift direction (deg).
    pub shift_deg: f64,
    /// Swing range (deg).
    pub swing_deg: [f64; 2],
    /// Middle target (deg).
    pub middle_deg: f64,
    /// Dead band half-width (deg).
    pub dead_band_deg: f64,
    /// Required margin (mm).
    pub min_margin_mm: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Lock angle tolerance (deg).
    pub angle_tol_deg: f64,
    /// Narrowest flush facet counted as a lock (mm).
    pub min_facet_width_mm: f64,
    /// Number of distinct vertices.
    pub vertices: usize,
    /// "ccw" or "cw-normalised".
    pub orientation: &'static str,
    /// Locks in increasing θ.
    pub locks: Vec<LockReport>,
    /// Unstable points (deg).
    pub unstable_deg: Vec<f64>,
    /// Criteria.
    pub checks: Vec<CheckItem>,
    /// All criteria pass.
    pub valid: bool,
    /// The sampled curve (only with `--samples`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<Vec<Sample>>,
}

/// The full result of a check, for the report and the recording.
#[derive(Debug, Clone)]
pub struct CheckResult {
    /// Parameters used.
    pub params: CheckParams,
    /// Support table.
    pub map: std::sync::Arc<SupportMap>,
    /// Closed-form analysis.
    pub analysis: Analysis,
    /// Sampled curve.
    pub samples: Vec<Sample>,
    /// The support query behind each sample: (θ in rad, result), in the same order.
    pub supports: Vec<(f64, Support)>,
    /// The report (samples not attached).
    pub report: CheckReport,
}

fn deg(r: f64) -> f64 {
    r.to_degrees()
}

/// An echoed parameter in degrees, without the noise of the deg → rad → deg round trip.
fn deg_param(r: f64) -> f64 {
    (r.to_degrees() * 1e9).round() / 1e9
}

/// Sampling grid over the swing range: `lo + i·step`, plus `hi` when not on the grid.
pub fn sample_angles(params: &CheckParams) -> Vec<f64> {
    let (lo, hi) = params.swing;
    let n = ((hi - lo) / params.step + 1e-9).floor() as usize;
    let mut v: Vec<f64> = (0..=n).map(|i| lo + i as f64 * params.step).collect();
    if v.last().is_some_and(|&l| l < hi - 1e-12) {
        v.push(hi);
    }
    v
}

/// Runs the check of `outline` with `params` (validated first).
pub fn check(
    name: &str,
    outline: &Outline,
    params: &CheckParams,
) -> Result<CheckResult, ParamError> {
    params.validate()?;
    let map = SupportMap::new(outline);
    let (lo, hi) = params.swing;
    let analysis = analyse(
        &map,
        params.shift,
        lo - params.angle_tol,
        hi + params.angle_tol,
        params.friction,
        params.min_facet_width,
    );

    // Match targets to the nearest lock within tolerance.
    // Named by the lift each lock holds: the swing's start holds high lift, its end
    // low lift (the valve modes of a run, `hydraulics::Mode`).
    let targets = [("high", lo), ("middle", params.middle), ("low", hi)];
    let nearest: Vec<Option<usize>> = targets
        .iter()
        .map(|&(_, t)| {
            analysis
                .locks
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1.theta - t).abs().total_cmp(&(b.1.theta - t).abs()))
                .map(|(i, _)| i)
        })
        .collect();
    let matched = |i: usize| {
        targets.iter().zip(&nearest).find_map(|(&(name, t), &n)| {
            (n == Some(i) && (analysis.locks[i].theta - t).abs() <= params.angle_tol)
                .then_some(name)
        })
    };
    let locks: Vec<LockReport> = analysis
        .locks
        .iter()
        .enumerate()
        .map(|(i, l)| LockReport {
            theta_deg: deg(l.theta),
            retainer_mm: l.h * 1e3,
            margin_mm: l.margin() * 1e3,
            facet_width_mm: l.width() * 1e3,
            basin_deg: [deg(l.basin.0), deg(l.basin.1)],
            basin_bounds: [l.basin_bounds.0, l.basin_bounds.1],
            friction_hold_deg: l.friction_hold.map(|(a, b)| [deg(a), deg(b)]),
            target: matched(i),
        })
        .collect();

    let mut checks = Vec::new();
    let tol_deg = deg_param(params.angle_tol);
    let offset_names = [
        "lock_at_high_offset_deg",
        "lock_at_middle_offset_deg",
        "lock_at_low_offset_deg",
    ];
    let margin_names = [
        "margin_at_high_mm",
        "margin_at_middle_mm",
        "margin_at_low_mm",
    ];
    let mut target_locks = Vec::new();
    for (k, (&(_, t), &n)) in targets.iter().zip(&nearest).enumerate() {
        let off = n.map(|i| deg((analysis.locks[i].theta - t).abs()));
        let ok = off.is_some_and(|o| o <= tol_deg);
        checks.push(CheckItem {
            name: offset_names[k],
            ok,
            value: off,
            limit: tol_deg,
        });
        let lock = n.filter(|_| ok).map(|i| &analysis.locks[i]);
        target_locks.push(lock);
        let margin = lock.map(|l| l.margin() * 1e3);
        let min_mm = params.min_margin * 1e3;
        checks.push(CheckItem {
            name: margin_names[k],
            ok: margin.is_some_and(|m| m >= min_mm),
            value: margin,
            limit: min_mm,
        });
    }
    let drop = match (target_locks[0], target_locks[1], target_locks[2]) {
        (Some(a), Some(b), Some(c)) => Some(((a.h - b.h).min(b.h - c.h)) * 1e3),
        _ => None,
    };
    checks.push(CheckItem {
        name: "retainer_drop_min_mm",
        ok: drop.is_some_and(|d| d > 0.0),
        value: drop,
        limit: 0.0,
    });
    let clearance = target_locks[1].map(|l| {
        let (dl, dh) = (
            params.middle - params.dead_band,
            params.middle + params.dead_band,
        );
        deg((dl - l.basin.0).min(l.basin.1 - dh))
    });
    checks.push(CheckItem {
        name: "middle_basin_clearance_deg",
        ok: clearance.is_some_and(|c| c >= 0.0),
        value: clearance,
        limit: 0.0,
    });
    let others = locks.iter().filter(|l| l.target.is_none()).count() as f64;
    checks.push(CheckItem {
        name: "other_locks_count",
        ok: others <= 0.0,
        value: Some(others),
        limit: 0.0,
    });
    let valid = checks.iter().all(|c| c.ok);

    let supports: Vec<(f64, Support)> = sample_angles(params)
        .into_iter()
        .map(|theta| (theta, map.query(params.shift - theta)))
        .collect();
    let samples: Vec<Sample> = supports
        .iter()
        .map(|&(theta, s)| Sample {
            theta_deg: deg(theta),
            retainer_mm: s.h * 1e3,
            arm_mm: s.arm * 1e3,
            contact: match s.contact {
                Contact::Vertex(_) => "vertex",
                Contact::Facet(_) => "facet",
            },
            locked: s.locked(params.min_facet_width),
            friction_locked: s.arm.abs() <= params.friction * s.h,
        })
        .collect();

    let report = CheckReport {
        profile: name.to_string(),
        shift_deg: deg_param(params.shift),
        swing_deg: [deg_param(lo), deg_param(hi)],
        middle_deg: deg_param(params.middle),
        dead_band_deg: deg(params.dead_band),
        min_margin_mm: params.min_margin * 1e3,
        friction: params.friction,
        angle_tol_deg: tol_deg,
        min_facet_width_mm: params.min_facet_width * 1e3,
        vertices: outline.vertices().len(),
        orientation: if outline.was_reversed() {
            "cw-normalised"
        } else {
            "ccw"
        },
        locks,
        unstable_deg: analysis.unstable.iter().map(|&u| deg(u)).collect(),
        checks,
        valid,
        samples: None,
    };
    Ok(CheckResult {
        params: params.clone(),
        map: std::sync::Arc::new(map),
        analysis,
        samples,
        supports,
        report,
    })
}
