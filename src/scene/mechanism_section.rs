//! The scene's `mechanism` section: the rapier mechanism of the contact load model
//!, every parameter a scene key with its unit in the name.
//!
//! ```json
//! "mechanism": {
//!   "lobe_table": "../profiles/reference_lobe.csv", "lobe_base_radius_mm": 18.0,
//!   "intermediate_cam": "../profiles/reference_intermediate.json",
//!   "camshaft_axis_mm": [x, y], "camshaft_angle_at_crank_zero_deg": 120.0,
//!   "pivot_from_retainer_face_mm": [-8.0, 0.0], "valve_lash_mm": 0.05,
//!   "tappet_axis_x_mm": -10.0, "valve_length_mm": 40.0,
//!   "retainer_mass_g": 50.0, "retainer_preload_n": 30.0,
//!   "intermediate_cam_mass_g": 60.0, "intermediate_cam_inertia_kg_mm2": 15.0,
//!   "return_spring": {"preload_nm": 0.3, "rate_nm_per_rad": 0.3},
//!   "tappet_valve_mass_g": 60.0, "valve_spring": {"preload_n": 200.0, "rate_n_per_mm": 30.0},
//!   "polygons": {"lobe_vertices": 7200, "output_fine_step_deg": 0.02,
//!                "output_coarse_step_deg": 1.0, "output_range_deg": [-20.0, 30.0]},
//!   "contact": {"natural_frequency_hz": 20000.0, "damping_ratio": 1.0,
//!               "recycling": false, "solver_iterations": 1,
//!               "pgs_iterations": 8},
//!   "step_s": 5e-5, "quiet_step_s": 2.5e-4 (optional: the step where the valve train
//!   is quiet, `coupling::valve_stays_closed`; default step_s), "max_penetration_mm": 0.1,
//!   "lock_patch_tolerance_um": 2.0
//! }
//! ```
//!
//! Paths are relative to the scene file. The world frame is the sprag cam's (actuator
//! axis at the origin); the valve opens along −y.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::intermediate::load_intermediate;
use super::lift_table::load_lift_table;
use super::validate::Validator;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::mechanism::{
    CURVATURE_SAMPLES, Chain, MechanismSetup, Pair, PerPair, ReturnSpring, RigSettings,
    min_curvature_radius,
};

/// The key of the slide guide's friction coefficient in `mechanism.friction` (beside one
/// key per contact pair).
pub const GUIDE_FRICTION_KEY: &str = "slide_guide";

/// Largest friction coefficient accepted (dry steel on steel is about 0.6–0.8).
const MAX_FRICTION: f64 = 1.0;

/// The `friction` map: one coefficient per contact pair and the slide guide's, each
/// required, no other key.
fn friction(
    v: &Validator,
    map: &std::collections::BTreeMap<String, f64>,
) -> Result<(PerPair<f64>, f64)> {
    let names: Vec<&str> = Pair::ALL
        .iter()
        .map(|p| p.name())
        .chain([GUIDE_FRICTION_KEY])
        .collect();
    if let Some(k) = map.keys().find(|k| !names.contains(&k.as_str())) {
        return Err(v.err(
            &format!("friction.{k}"),
            format!("unknown key; expected one of {}", names.join(", ")),
        ));
    }
    let get = |name: &str| -> Result<f64> {
        let key = format!("friction.{name}");
        match map.get(name) {
            Some(&mu) => v.range(&key, mu, 0.0, MAX_FRICTION),
            None => Err(v.err(
                &key,
                "missing (every contact pair and the slide guide have a friction coefficient)",
            )),
        }
    };
    let mut pairs = PerPair([0.0; Pair::COUNT]);
    for &p in Pair::ALL {
        pairs[p] = get(p.name())?;
    }
    Ok((pairs, get(GUIDE_FRICTION_KEY)?))
}

/// Most vertices of one polygon (the lobe, the output contour): the cost of a
/// mechanical step grows with them, and the reference needs 7 201 and ~9 000.
pub const MAX_POLYGON_VERTICES: usize = 200_000;

/// Vertices of the output contour polygon: `fine_deg` steps over `[lo, hi]` degrees of
/// lever angle, `coarse_deg` steps over the rest of the turn.
pub fn output_contour_vertices(lo: f64, hi: f64, fine_deg: f64, coarse_deg: f64) -> f64 {
    (hi - lo) / fine_deg + (360.0 - (hi - lo)).max(0.0) / coarse_deg + 2.0
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMechanism {
    lobe_table: String,
    lobe_base_radius_mm: f64,
    intermediate_cam: String,
    camshaft_axis_mm: [f64; 2],
    camshaft_angle_at_crank_zero_deg: f64,
    pivot_from_retainer_face_mm: [f64; 2],
    valve_lash_mm: f64,
    tappet_axis_x_mm: f64,
    valve_length_mm: f64,
    retainer_mass_g: f64,
    retainer_preload_n: f64,
    intermediate_cam_mass_g: f64,
    intermediate_cam_inertia_kg_mm2: f64,
    return_spring: RawReturnSpring,
    tappet_valve_mass_g: f64,
    valve_spring: RawValveSpring,
    friction: std::collections::BTreeMap<String, f64>,
    polygons: RawPolygons,
    contact: RawContact,
    step_s: f64,
    /// The step while the valve train is quiet (optional; default `step_s`).
    #[serde(default)]
    quiet_step_s: Option<f64>,
    max_penetration_mm: f64,
    lock_patch_tolerance_um: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawReturnSpring {
    seat_mm: [f64; 2],
    point_mm: [f64; 2],
    preload_n: f64,
    rate_n_per_mm: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawValveSpring {
    preload_n: f64,
    rate_n_per_mm: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawPolygons {
    lobe_vertices: usize,
    output_fine_step_deg: f64,
    output_coarse_step_deg: f64,
    output_range_deg: [f64; 2],
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawContact {
    natural_frequency_hz: f64,
    damping_ratio: f64,
    recycling: bool,
    solver_iterations: usize,
    pgs_iterations: usize,
}

/// What the section needs from the rest of the scene.
pub(super) struct Context {
    /// Crank speed (rad/s).
    pub crank_speed: f64,
    /// Crank angle at t = 0 (rad).
    pub crank_start: f64,
    /// Shift direction (rad).
    pub shift: f64,
    /// Output step (s): the mechanical step must divide into it.
    pub output_step: f64,
    /// Narrowest flush patch that counts as a lock (m), from the profile check.
    pub min_width: f64,
    /// The retainer position at the high-lift lock (m): the return spring's preload is
    /// given with the lever at rest there.
    pub high_lock_h: f64,
    /// Whether the run is the contact model's (steps the mechanism on the output grid).
    pub contact: bool,
}

/// Validates the section into a [`MechanismSetup`] (SI); the files it reads are added
/// to `inputs`. `v` validates the `mechanism.` section.
pub(super) fn build(
    v: &Validator,
    raw: &RawMechanism,
    cx: &Context,
    inputs: &mut Vec<PathBuf>,
) -> Result<MechanismSetup> {
    let base = v.file.parent().unwrap_or(Path::new("."));
    let lobe_file = base.join(&raw.lobe_table);
    let lobe = load_lift_table(&lobe_file, "cam_deg")?;
    let inter_file = base.join(&raw.intermediate_cam);
    let inter = load_intermediate(&inter_file)?;
    inputs.extend([lobe_file, inter_file, inter.output_file.clone()]);
    let mm = |key: &str, x: f64| v.range(key, x, -1e4, 1e4).map(|x| x * 1e-3);
    let chain = Chain {
        lobe,
        lobe_base: v.positive("lobe_base_radius_mm", raw.lobe_base_radius_mm, 1000.0)? * 1e-3,
        cam_axis: Vec2::new(
            mm("camshaft_axis_mm[0]", raw.camshaft_axis_mm[0])?,
            mm("camshaft_axis_mm[1]", raw.camshaft_axis_mm[1])?,
        ),
        face_normal: inter.face_normal,
        face_offset: inter.face_offset,
        output: inter.output,
        output_base: inter.base_radius,
        lash: v.range("valve_lash_mm", raw.valve_lash_mm, 0.0, 5.0)? * 1e-3,
    };
    // The followers must be able to follow their cams (ρ = base + lift + lift'' > 0).
    let (rho, at) = min_curvature_radius(&chain.lobe, chain.lobe_base, CURVATURE_SAMPLES);
    if !(rho > 0.0) {
        return Err(v.err("lobe_base_radius_mm",
            format!(
                "the flat follower face cannot follow the lobe {}: radius of curvature {:.3} mm at cam angle {:.2}° (base radius + lift + lift'' must stay > 0; use a larger base radius or a gentler lift)",
                raw.lobe_table,
                rho * 1e3,
                at.to_degrees()
            ),
        ));
    }
    let (rho, at) = min_curvature_radius(&chain.output, chain.output_base, CURVATURE_SAMPLES);
    if !(rho > 0.0) {
        return Err(Error::input(
            base.join(&raw.intermediate_cam),
            "output_contour",
            format!(
                "the tappet's flat face cannot follow the output contour: radius of curvature {:.3} mm at lever angle {:.2}°",
                rho * 1e3,
                at.to_degrees()
            ),
        ));
    }
    let p = &raw.polygons;
    v.count(
        "polygons.lobe_vertices",
        p.lobe_vertices,
        64,
        MAX_POLYGON_VERTICES,
    )?;
    let fine = v.positive("polygons.output_fine_step_deg", p.output_fine_step_deg, 5.0)?;
    let coarse = v.positive(
        "polygons.output_coarse_step_deg",
        p.output_coarse_step_deg,
        10.0,
    )?;
    let lo = v.range(
        "polygons.output_range_deg[0]",
        p.output_range_deg[0],
        -180.0,
        180.0,
    )?;
    let hi = v.range(
        "polygons.output_range_deg[1]",
        p.output_range_deg[1],
        -180.0,
        180.0,
    )?;
    if hi <= lo {
        return Err(v.err(
            "polygons.output_range_deg",
            format!("[{lo}, {hi}] must increase"),
        ));
    }
    let output_vertices = output_contour_vertices(lo, hi, fine, coarse);
    if output_vertices > MAX_POLYGON_VERTICES as f64 {
        return Err(v.err(
            "polygons.output_fine_step_deg",
            format!(
                "{} vertices of the output contour ({}° over its range, {}° elsewhere); at \
                 most {MAX_POLYGON_VERTICES}",
                super::json::short_number(output_vertices.round()),
                super::json::short_number(fine),
                super::json::short_number(coarse)
            ),
        ));
    }
    let c = &raw.contact;
    let freq = v.positive("contact.natural_frequency_hz", c.natural_frequency_hz, 1e7)?;
    let zeta = v.positive("contact.damping_ratio", c.damping_ratio, 100.0)?;
    v.count("contact.solver_iterations", c.solver_iterations, 1, 64)?;
    v.count("contact.pgs_iterations", c.pgs_iterations, 1, 256)?;
    let dt = v.positive("step_s", raw.step_s, 1e-3)?;
    let ratio = cx.output_step / dt;
    // The contact run writes a row every so many mechanical steps (the table run only
    // takes the lock cycles with the mechanical step).
    if cx.contact && ((ratio - ratio.round()).abs() > 1e-6 * ratio || ratio.round() < 1.0) {
        return Err(v.err(
            "step_s",
            format!(
                "{dt} s must divide sim.output_step_s = {} s a whole number of times",
                cx.output_step
            ),
        ));
    }
    // The quiet step: whole fine steps; the longest that divides the output step and
    // is at most the one asked for (so that changing the output step never makes the
    // scene invalid).
    let quiet_multiple = match raw.quiet_step_s {
        None => 1,
        Some(q) => {
            let q = v.positive("quiet_step_s", q, 1e-2)?;
            let n = (q / dt).round();
            if (q / dt - n).abs() > 1e-6 * n.max(1.0) || n < 1.0 {
                return Err(v.err(
                    "quiet_step_s",
                    format!("{q} s must be a whole number of step_s = {dt} s"),
                ));
            }
            let per_row = (ratio.round() as u64).max(1);
            (1..=(n as u64).min(per_row))
                .rev()
                .find(|m| per_row.is_multiple_of(*m))
                .unwrap_or(1)
        }
    };
    let axis = Vec2::new(
        mm(
            "pivot_from_retainer_face_mm[0]",
            raw.pivot_from_retainer_face_mm[0],
        )?,
        mm(
            "pivot_from_retainer_face_mm[1]",
            raw.pivot_from_retainer_face_mm[1],
        )?,
    );
    let (friction, guide_friction) = friction(v, &raw.friction)?;
    let rs = &raw.return_spring;
    let preload = v.range("return_spring.preload_n", rs.preload_n, 0.0, 1e5)?;
    let mut setup = MechanismSetup {
        friction,
        guide_friction,
        lobe_vertices: p.lobe_vertices,
        output_fine_step: fine.to_radians(),
        output_coarse_step: coarse.to_radians(),
        output_range: (lo.to_radians(), hi.to_radians()),
        cam_speed: 0.5 * cx.crank_speed,
        cam_angle0: v
            .range(
                "camshaft_angle_at_crank_zero_deg",
                raw.camshaft_angle_at_crank_zero_deg,
                -720.0,
                720.0,
            )?
            .to_radians()
            + 0.5 * cx.crank_start,
        shift: cx.shift,
        pivot_offset: axis,
        retainer_mass: v.positive("retainer_mass_g", raw.retainer_mass_g, 1e5)? * 1e-3,
        retainer_preload: v.range("retainer_preload_n", raw.retainer_preload_n, 0.0, 1e5)?,
        lever_mass: v.positive("intermediate_cam_mass_g", raw.intermediate_cam_mass_g, 1e5)? * 1e-3,
        lever_inertia: v.positive(
            "intermediate_cam_inertia_kg_mm2",
            raw.intermediate_cam_inertia_kg_mm2,
            1e6,
        )? * 1e-6,
        // The free length follows from the preload below, once the lever's rest is known.
        return_spring: ReturnSpring {
            point: Vec2::new(
                mm("return_spring.point_mm[0]", rs.point_mm[0])?,
                mm("return_spring.point_mm[1]", rs.point_mm[1])?,
            ),
            seat: Vec2::new(
                mm("return_spring.seat_mm[0]", rs.seat_mm[0])?,
                mm("return_spring.seat_mm[1]", rs.seat_mm[1])?,
            ),
            free_length: 0.0,
            rate: v.positive("return_spring.rate_n_per_mm", rs.rate_n_per_mm, 1e5)? * 1e3,
        },
        tappet_x: mm("tappet_axis_x_mm", raw.tappet_axis_x_mm)?,
        tappet_mass: v.positive("tappet_valve_mass_g", raw.tappet_valve_mass_g, 1e5)? * 1e-3,
        valve_length: v.positive("valve_length_mm", raw.valve_length_mm, 1e3)? * 1e-3,
        valve_preload: v.range(
            "valve_spring.preload_n",
            raw.valve_spring.preload_n,
            0.0,
            1e5,
        )?,
        valve_rate: v.range(
            "valve_spring.rate_n_per_mm",
            raw.valve_spring.rate_n_per_mm,
            0.0,
            1e5,
        )? * 1e3,
        rig: RigSettings {
            dt,
            contact_frequency_hz: freq,
            contact_damping_ratio: zeta,
            contact_recycling: c.recycling,
            solver_iterations: c.solver_iterations,
            pgs_iterations: c.pgs_iterations,
        },
        max_penetration: v.positive("max_penetration_mm", raw.max_penetration_mm, 100.0)? * 1e-3,
        patch_tol: v.positive(
            "lock_patch_tolerance_um",
            raw.lock_patch_tolerance_um,
            1000.0,
        )? * 1e-6,
        min_width: cx.min_width,
        quiet_multiple,
        chain,
    };
    // The preload is the force with the lever at rest on the base circle and the pivot
    // at the high-lift lock.
    let psi = setup
        .base_circle_lever_angle(cx.high_lock_h)
        .ok_or_else(|| {
            v.err(
                "camshaft_axis_mm",
                format!(
                    "the intermediate cam's follower face cannot stay on the lobe's base circle with the pivot at the high-lift lock (retainer at {:.3} mm), where the return spring's preload is set: move the camshaft axis or change the face",
                    cx.high_lock_h * 1e3
                ),
            )
        })?;
    let (sn, c) = psi.sin_cos();
    let p = setup.return_spring.point;
    let q = setup.pivot_at(cx.high_lock_h) + Vec2::new(c * p.x - sn * p.y, sn * p.x + c * p.y);
    let installed = (q - setup.return_spring.seat).norm();
    if installed <= 0.0 {
        return Err(v.err(
            "return_spring.seat_mm",
            "the seat coincides with the spring's point on the lever",
        ));
    }
    setup.return_spring.free_length = installed + preload / setup.return_spring.rate;
    Ok(setup)
}

/// Checks that the follower face reaches the lobe over a whole revolution with the pivot
/// at each of the retainer positions `h` (m) of the locks, and at the start position
/// `h0`, and returns the lift levels (m, analytic peak lifts); the error names the
/// camshaft axis key. `v` validates the `mechanism.` section.
pub(super) fn check_reach(
    v: &Validator,
    m: &MechanismSetup,
    hs: [f64; 3],
    h0: f64,
) -> Result<[f64; 3]> {
    let mut levels = [0.0; 3];
    for (k, &h) in hs.iter().enumerate() {
        let lift = m.level_lift(h);
        levels[k] = lift;
        if !lift.is_finite() {
            let p = m.pivot_at(h);
            return Err(v.err(
                "camshaft_axis_mm",
                format!(
                    "the intermediate cam's follower face cannot stay on the lobe with the pivot at ({:.3}, {:.3}) mm (retainer at {:.3} mm): move the camshaft axis or change the face",
                    p.x * 1e3,
                    p.y * 1e3,
                    h * 1e3
                ),
            ));
        }
    }
    let psi0 = m
        .rest_lever_angle(h0)
        .map_err(|e| v.err("camshaft_axis_mm", e.to_string()))?;
    // The run starts with the valve on its seat: the output contour must not reach the
    // tappet there, or the first step starts with the bodies overlapping.
    let open_at_rest = m.chain.valve_lift(psi0);
    if open_at_rest > 0.0 {
        return Err(v.err(
            "camshaft_axis_mm",
            format!(
                "at the start (crank angle of engine.crank_start_deg, lever at {:.3}°) the \
                 output contour reaches {:.3} mm past the valve lash: the valve would start \
                 pushed into its seat; move the camshaft axis, the tappet or the lash \
                 (mechanism.valve_lash_mm)",
                psi0.to_degrees(),
                open_at_rest * 1e3
            ),
        ));
    }
    Ok(levels)
}
