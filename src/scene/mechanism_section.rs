//! The scene's `mechanism` section: the rapier mechanism of the contact load model
//! (issue 4), every parameter a scene key with its unit in the name.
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
//!   "step_s": 5e-5, "max_penetration_mm": 0.1, "lock_patch_tolerance_um": 2.0
//! }
//! ```
//!
//! Paths are relative to the scene file. The world frame is the sprag cam's (actuator
//! axis at the origin); the valve opens along −y.

use std::path::Path;

use serde::Deserialize;

use super::intermediate::load_intermediate;
use super::lift_table::load_lift_table;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::mechanism::{Chain, MechanismSetup, RigSettings, min_curvature_radius};

#[derive(Debug, Deserialize)]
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
    polygons: RawPolygons,
    contact: RawContact,
    step_s: f64,
    max_penetration_mm: f64,
    lock_patch_tolerance_um: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReturnSpring {
    preload_nm: f64,
    rate_nm_per_rad: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawValveSpring {
    preload_n: f64,
    rate_n_per_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolygons {
    lobe_vertices: usize,
    output_fine_step_deg: f64,
    output_coarse_step_deg: f64,
    output_range_deg: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    natural_frequency_hz: f64,
    damping_ratio: f64,
    recycling: bool,
    solver_iterations: usize,
    pgs_iterations: usize,
}

/// What the section needs from the rest of the scene.
pub(super) struct Context<'a> {
    pub file: &'a Path,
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
}

fn err(file: &Path, key: &str, msg: impl Into<String>) -> Error {
    Error::input(file, format!("mechanism.{key}"), msg)
}

fn range(file: &Path, key: &str, x: f64, lo: f64, hi: f64) -> Result<f64> {
    if !x.is_finite() || x < lo || x > hi {
        return Err(err(
            file,
            key,
            format!("{x} is outside the allowed range [{lo}, {hi}]"),
        ));
    }
    Ok(x)
}

fn positive(file: &Path, key: &str, x: f64, hi: f64) -> Result<f64> {
    if !x.is_finite() || x <= 0.0 || x > hi {
        return Err(err(file, key, format!("{x} must be > 0 and at most {hi}")));
    }
    Ok(x)
}

/// Validates the section into a [`MechanismSetup`] (SI).
pub(super) fn build(raw: &RawMechanism, cx: &Context) -> Result<MechanismSetup> {
    let f = cx.file;
    let base = f.parent().unwrap_or(Path::new("."));
    let lobe = load_lift_table(&base.join(&raw.lobe_table), "cam_deg")?;
    let inter = load_intermediate(&base.join(&raw.intermediate_cam))?;
    let mm = |key: &str, x: f64| range(f, key, x, -1e4, 1e4).map(|v| v * 1e-3);
    let chain = Chain {
        lobe,
        lobe_base: positive(f, "lobe_base_radius_mm", raw.lobe_base_radius_mm, 1000.0)? * 1e-3,
        cam_axis: Vec2::new(
            mm("camshaft_axis_mm[0]", raw.camshaft_axis_mm[0])?,
            mm("camshaft_axis_mm[1]", raw.camshaft_axis_mm[1])?,
        ),
        face_normal: inter.face_normal,
        face_offset: inter.face_offset,
        output: inter.output,
        output_base: inter.base_radius,
        lash: range(f, "valve_lash_mm", raw.valve_lash_mm, 0.0, 5.0)? * 1e-3,
    };
    // The followers must be able to follow their cams (ρ = base + lift + lift'' > 0).
    let (rho, at) = min_curvature_radius(&chain.lobe, chain.lobe_base, 7200);
    if !(rho > 0.0) {
        return Err(err(
            f,
            "lobe_base_radius_mm",
            format!(
                "the flat follower face cannot follow the lobe {}: radius of curvature {:.3} mm at cam angle {:.2}° (base radius + lift + lift'' must stay > 0; use a larger base radius or a gentler lift)",
                raw.lobe_table,
                rho * 1e3,
                at.to_degrees()
            ),
        ));
    }
    let (rho, at) = min_curvature_radius(&chain.output, chain.output_base, 7200);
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
    if !(64..=200_000).contains(&p.lobe_vertices) {
        return Err(err(
            f,
            "polygons.lobe_vertices",
            format!("{}; must be 64 to 200000", p.lobe_vertices),
        ));
    }
    let fine = positive(
        f,
        "polygons.output_fine_step_deg",
        p.output_fine_step_deg,
        5.0,
    )?;
    let coarse = positive(
        f,
        "polygons.output_coarse_step_deg",
        p.output_coarse_step_deg,
        10.0,
    )?;
    let lo = range(
        f,
        "polygons.output_range_deg[0]",
        p.output_range_deg[0],
        -180.0,
        180.0,
    )?;
    let hi = range(
        f,
        "polygons.output_range_deg[1]",
        p.output_range_deg[1],
        -180.0,
        180.0,
    )?;
    if hi <= lo {
        return Err(err(
            f,
            "polygons.output_range_deg",
            format!("[{lo}, {hi}] must increase"),
        ));
    }
    let c = &raw.contact;
    let freq = positive(
        f,
        "contact.natural_frequency_hz",
        c.natural_frequency_hz,
        1e7,
    )?;
    let zeta = positive(f, "contact.damping_ratio", c.damping_ratio, 100.0)?;
    if !(1..=64).contains(&c.solver_iterations) {
        return Err(err(
            f,
            "contact.solver_iterations",
            format!("{}; must be 1 to 64", c.solver_iterations),
        ));
    }
    if !(1..=256).contains(&c.pgs_iterations) {
        return Err(err(
            f,
            "contact.pgs_iterations",
            format!("{}; must be 1 to 256", c.pgs_iterations),
        ));
    }
    let dt = positive(f, "step_s", raw.step_s, 1e-3)?;
    let ratio = cx.output_step / dt;
    if (ratio - ratio.round()).abs() > 1e-6 * ratio || ratio.round() < 1.0 {
        return Err(err(
            f,
            "step_s",
            format!(
                "{dt} s must divide sim.output_step_s = {} s a whole number of times",
                cx.output_step
            ),
        ));
    }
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
    let setup = MechanismSetup {
        lobe_vertices: p.lobe_vertices,
        output_fine_step: fine.to_radians(),
        output_coarse_step: coarse.to_radians(),
        output_range: (lo.to_radians(), hi.to_radians()),
        cam_speed: 0.5 * cx.crank_speed,
        cam_angle0: range(
            f,
            "camshaft_angle_at_crank_zero_deg",
            raw.camshaft_angle_at_crank_zero_deg,
            -720.0,
            720.0,
        )?
        .to_radians()
            + 0.5 * cx.crank_start,
        shift: cx.shift,
        pivot_offset: axis,
        retainer_mass: positive(f, "retainer_mass_g", raw.retainer_mass_g, 1e5)? * 1e-3,
        retainer_preload: range(f, "retainer_preload_n", raw.retainer_preload_n, 0.0, 1e5)?,
        lever_mass: positive(
            f,
            "intermediate_cam_mass_g",
            raw.intermediate_cam_mass_g,
            1e5,
        )? * 1e-3,
        lever_inertia: positive(
            f,
            "intermediate_cam_inertia_kg_mm2",
            raw.intermediate_cam_inertia_kg_mm2,
            1e6,
        )? * 1e-6,
        return_preload: range(
            f,
            "return_spring.preload_nm",
            raw.return_spring.preload_nm,
            0.0,
            1e3,
        )?,
        return_rate: range(
            f,
            "return_spring.rate_nm_per_rad",
            raw.return_spring.rate_nm_per_rad,
            0.0,
            1e4,
        )?,
        tappet_x: mm("tappet_axis_x_mm", raw.tappet_axis_x_mm)?,
        tappet_mass: positive(f, "tappet_valve_mass_g", raw.tappet_valve_mass_g, 1e5)? * 1e-3,
        valve_length: positive(f, "valve_length_mm", raw.valve_length_mm, 1e3)? * 1e-3,
        valve_preload: range(
            f,
            "valve_spring.preload_n",
            raw.valve_spring.preload_n,
            0.0,
            1e5,
        )?,
        valve_rate: range(
            f,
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
        max_penetration: positive(f, "max_penetration_mm", raw.max_penetration_mm, 100.0)? * 1e-3,
        patch_tol: positive(
            f,
            "lock_patch_tolerance_um",
            raw.lock_patch_tolerance_um,
            1000.0,
        )? * 1e-6,
        min_width: cx.min_width,
        chain,
    };
    Ok(setup)
}

/// Checks that the follower face reaches the lobe over a whole revolution with the pivot
/// at each of the retainer positions `h` (m) of the locks, and returns the lift levels
/// (m, analytic peak lifts); the error names the camshaft axis key.
pub(super) fn check_reach(file: &Path, m: &MechanismSetup, hs: [f64; 3]) -> Result<[f64; 3]> {
    let mut levels = [0.0; 3];
    for (k, &h) in hs.iter().enumerate() {
        let lift = m.level_lift(h);
        levels[k] = lift;
        if !lift.is_finite() {
            let p = m.pivot_at(h);
            return Err(err(
                file,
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
    Ok(levels)
}
