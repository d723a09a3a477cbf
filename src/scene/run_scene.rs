//! Scene files (SPEC §8): raw serde structs (`deny_unknown_fields`, every unit in the
//! key name) → `--set` overrides on the JSON value → deserialisation with key paths →
//! validation into a [`RunSetup`].
//!
//! Every physical key is required (a scene is complete and says what it assumes);
//! only `description`, `assumptions` and `control.initial_swing_deg` (default: the
//! initial mode's lock angle) are optional. `assumptions` maps key paths of
//! the scene to the reason for the value, and each path must exist.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::Value;

use crate::coupling::{Command, ForceShape, RunSetup, TableLoad};
use crate::error::{Error, Result};
use crate::geometry::{CheckParams, CheckResult, check};
use crate::hydraulics::{
    CircuitParams, Conduit, DirectionalValve, Dirk, Fluid, Method, Mode, Orifice, PilotCheckValve,
    PortCGeometry, RotorDynamics, RotorGeometry,
};

use super::mechanism_section::{self, RawMechanism};
use super::profile::{Profile, load_profile};
use crate::coupling::LoadModel;
use crate::mechanism::MechanismSetup;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
    #[serde(default)]
    assumptions: BTreeMap<String, String>,
    sprag_profile: String,
    geometry: RawGeometry,
    engine: RawEngine,
    hydraulics: RawHydraulics,
    load: RawLoad,
    control: RawControl,
    sim: RawSim,
    #[serde(default)]
    mechanism: Option<RawMechanism>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGeometry {
    shift_deg: f64,
    swing_deg: [f64; 2],
    middle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEngine {
    crank_speed_rpm: f64,
    crank_start_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHydraulics {
    supply_pressure_mpa: f64,
    pump_resistance_mpa_per_lpm: f64,
    tank_pressure_mpa: f64,
    oil_temperature_c: f64,
    clearance_axial_um: f64,
    clearance_radial_um: f64,
    oil: RawOil,
    rotor: RawRotor,
    port_c: RawPortC,
    port_a_diameter_mm: f64,
    valve: RawValve,
    orifice: RawOrifice,
    check_valve: RawCheckValve,
    conduit: RawConduit,
    line_volumes_cm3: RawLines,
    cavitation_band_kpa: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOil {
    density_kg_m3: f64,
    viscosity_1_mm2_s: f64,
    temperature_1_c: f64,
    viscosity_2_mm2_s: f64,
    temperature_2_c: f64,
    bulk_modulus_mpa: f64,
    air_fraction: f64,
    vapour_pressure_kpa: f64,
    atmospheric_pressure_kpa: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRotor {
    outer_radius_mm: f64,
    inner_radius_mm: f64,
    shaft_radius_mm: f64,
    length_mm: f64,
    vane_width_mm: f64,
    shoe_width_mm: f64,
    dead_volume_cm3: f64,
    inertia_kg_mm2: f64,
    viscous_friction_nm_s_per_rad: f64,
    coulomb_friction_nm: f64,
    coulomb_smoothing_rad_s: f64,
    stop_stiffness_nm_per_rad: f64,
    stop_damping_nm_s_per_rad: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPortC {
    radius_mm: f64,
    diameter_mm: f64,
    vane_width_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawValve {
    supply_orifice_diameter_mm: f64,
    return_orifice_diameter_mm: f64,
    time_constant_ms: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOrifice {
    discharge_coefficient: f64,
    critical_reynolds: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCheckValve {
    diameter_mm: f64,
    cracking_pressure_mpa: f64,
    opening_range_mpa: f64,
    pilot_ratio: f64,
    closed_leak_fraction: f64,
    time_constant_ms: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConduit {
    diameter_mm: f64,
    length_mm: f64,
    inertance: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLines {
    p: f64,
    a: f64,
    b: f64,
    c: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLoad {
    model: LoadModel,
    table: RawTable,
    lift_levels_mm: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    force_max_n: f64,
    force_min_n: f64,
    open_start_crank_deg: f64,
    open_duration_crank_deg: f64,
    shape: RawShape,
    ramp_crank_deg: f64,
    arm_step_deg: f64,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawShape {
    HalfSine,
    Rectangle,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    initial_mode: Mode,
    #[serde(default)]
    initial_swing_deg: Option<f64>,
    schedule: Vec<RawCommand>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCommand {
    t_s: f64,
    mode: Mode,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSim {
    method: Method,
    t_end_s: f64,
    output_step_s: f64,
    rtol: f64,
    initial_step_s: f64,
    max_pressure_mpa: f64,
    response_band_deg: f64,
}

/// A loaded, validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scene file.
    pub path: PathBuf,
    /// The JSON after overrides (echoed into outputs).
    pub value: Value,
    /// The sprag profile.
    pub profile: Profile,
    /// The profile's geometric check (gives the table arm x(θ)).
    pub check: CheckResult,
    /// What the run needs.
    pub setup: RunSetup,
    /// Assumed values and their reasons.
    pub assumptions: BTreeMap<String, String>,
    /// The load model.
    pub load_model: LoadModel,
    /// The rapier mechanism (the scene's `mechanism` section; required by the contact
    /// load model, validated whenever present).
    pub mechanism: Option<MechanismSetup>,
    /// The mechanism's lift levels at the high, middle and low locks (m): the analytic
    /// peak lift of the lobe → lever → tappet chain with the pivot at each lock.
    pub lift_levels: Option<[f64; 3]>,
}

/// Most output rows a scene may ask for.
pub const MAX_OUTPUT_ROWS: f64 = 1e8;

/// Applies one `dotted.key=value` override to `root`. The value is JSON if it parses
/// as JSON, else a string. Path segments that are numbers index arrays.
pub fn apply_set(file: &Path, root: &mut Value, set: &str) -> Result<()> {
    let (key, raw) = set
        .split_once('=')
        .ok_or_else(|| Error::Param(format!("--set `{set}`: expected `dotted.key=value`")))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(Error::Param(format!("--set `{set}`: empty key")));
    }
    let value: Value =
        serde_json::from_str(raw.trim()).unwrap_or_else(|_| Value::String(raw.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let here = parts[..=i].join(".");
        let last = i + 1 == parts.len();
        node = match node {
            Value::Object(map) => {
                if !map.contains_key(*part) && !last {
                    return Err(Error::input(
                        file,
                        here,
                        format!("--set {key}: no such key in the scene"),
                    ));
                }
                if last {
                    map.insert((*part).to_string(), value);
                    return Ok(());
                }
                map.get_mut(*part).expect("checked above")
            }
            Value::Array(items) => {
                let n = items.len();
                let idx: usize = part.parse().map_err(|_| {
                    Error::input(
                        file,
                        &here,
                        format!("--set {key}: `{part}` is not an index of a list"),
                    )
                })?;
                let Some(item) = items.get_mut(idx) else {
                    return Err(Error::input(
                        file,
                        here,
                        format!("--set {key}: index {idx} is past the end of a list of {n}"),
                    ));
                };
                if last {
                    *item = value;
                    return Ok(());
                }
                item
            }
            _ => {
                return Err(Error::input(
                    file,
                    here,
                    format!(
                        "--set {key}: `{}` is not an object or a list",
                        parts[..i].join(".")
                    ),
                ));
            }
        };
    }
    Ok(())
}

fn has_path(root: &Value, key: &str) -> bool {
    let mut node = root;
    for part in key.split('.') {
        node = match node {
            Value::Object(m) => match m.get(part) {
                Some(v) => v,
                None => return false,
            },
            Value::Array(a) => match part.parse::<usize>().ok().and_then(|i| a.get(i)) {
                Some(v) => v,
                None => return false,
            },
            _ => return false,
        };
    }
    true
}

/// Loads the scene at `path` with `--set` overrides.
pub fn load_scene(path: &Path, sets: &[String]) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|cause| Error::Read {
        path: path.to_path_buf(),
        cause,
    })?;
    let mut value: Value = super::json::parse(path, &text)?;
    for s in sets {
        apply_set(path, &mut value, s)?;
    }
    let raw: RawScene = super::json::from_value(path, value.clone())?;
    for key in raw.assumptions.keys() {
        if !has_path(&value, key) {
            return Err(Error::input(
                path,
                format!("assumptions.{key}"),
                "names a key that is not in the scene",
            ));
        }
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let profile_path = base.join(&raw.sprag_profile);
    let profile = load_profile(&profile_path)?;
    let v = Validator { file: path };
    let (setup, check) = build(&v, &raw, &profile)?;
    let mechanism = match &raw.mechanism {
        Some(m) => Some(mechanism_section::build(
            m,
            &mechanism_section::Context {
                file: path,
                crank_speed: setup.load.crank_speed,
                crank_start: setup.load.crank_start,
                shift: check.params.shift,
                output_step: setup.output_step,
                min_width: check.params.min_facet_width,
            },
        )?),
        None => None,
    };
    let lift_levels = match &mechanism {
        Some(m) => {
            let map = crate::geometry::SupportMap::new(&profile.outline);
            let hs = setup.targets.map(|th| map.query(check.params.shift - th).h);
            Some(mechanism_section::check_reach(path, m, hs)?)
        }
        None => None,
    };
    if raw.load.model == LoadModel::Contact && mechanism.is_none() {
        return Err(v.err(
            "load.model",
            "\"contact\" needs the scene's `mechanism` section (the rapier valve train); add it or use \"table\"",
        ));
    }
    Ok(Scene {
        path: path.to_path_buf(),
        value,
        profile,
        check,
        setup,
        assumptions: raw.assumptions,
        load_model: raw.load.model,
        mechanism,
        lift_levels,
    })
}

struct Validator<'a> {
    file: &'a Path,
}

impl Validator<'_> {
    fn err(&self, key: &str, msg: impl Into<String>) -> Error {
        Error::input(self.file, key, msg)
    }
    /// `lo < x < hi` (open bounds where `open`), finite.
    fn range(&self, key: &str, x: f64, lo: f64, hi: f64) -> Result<f64> {
        if !x.is_finite() || x < lo || x > hi {
            return Err(self.err(
                key,
                format!("{x} is outside the allowed range [{lo}, {hi}]"),
            ));
        }
        Ok(x)
    }
    fn positive(&self, key: &str, x: f64, hi: f64) -> Result<f64> {
        if !x.is_finite() || x <= 0.0 || x > hi {
            return Err(self.err(key, format!("{x} must be > 0 and at most {hi}")));
        }
        Ok(x)
    }
}

fn circle_area(d_m: f64) -> f64 {
    0.25 * std::f64::consts::PI * d_m * d_m
}

fn build(v: &Validator, raw: &RawScene, profile: &Profile) -> Result<(RunSetup, CheckResult)> {
    if raw.name.trim().is_empty() {
        return Err(v.err("name", "must not be empty"));
    }
    let g = &raw.geometry;
    v.range("geometry.shift_deg", g.shift_deg, -360.0, 360.0)?;
    let lo = v.range("geometry.swing_deg[0]", g.swing_deg[0], -360.0, 360.0)?;
    let hi = v.range("geometry.swing_deg[1]", g.swing_deg[1], -360.0, 360.0)?;
    if hi <= lo {
        return Err(v.err(
            "geometry.swing_deg",
            format!("the end stops [{lo}, {hi}] must increase"),
        ));
    }
    let mid = g.middle_deg;
    if !(mid > lo && mid < hi) {
        return Err(v.err(
            "geometry.middle_deg",
            format!("{mid} must lie strictly between the end stops {lo} and {hi}"),
        ));
    }
    let e = &raw.engine;
    let rpm = v.positive("engine.crank_speed_rpm", e.crank_speed_rpm, 20_000.0)?;
    v.range("engine.crank_start_deg", e.crank_start_deg, -720.0, 720.0)?;

    let h = &raw.hydraulics;
    let ps = v.positive(
        "hydraulics.supply_pressure_mpa",
        h.supply_pressure_mpa,
        10.0,
    )? * 1e6;
    let r_pump = v.range(
        "hydraulics.pump_resistance_mpa_per_lpm",
        h.pump_resistance_mpa_per_lpm,
        0.0,
        100.0,
    )?;
    let pt = v.range(
        "hydraulics.tank_pressure_mpa",
        h.tank_pressure_mpa,
        -0.05,
        1.0,
    )? * 1e6;
    if pt >= ps {
        return Err(v.err(
            "hydraulics.tank_pressure_mpa",
            "must be below the supply pressure",
        ));
    }
    let temp = v.range(
        "hydraulics.oil_temperature_c",
        h.oil_temperature_c,
        -40.0,
        200.0,
    )?;
    let ha = v.positive(
        "hydraulics.clearance_axial_um",
        h.clearance_axial_um,
        1000.0,
    )? * 1e-6;
    let hr = v.positive(
        "hydraulics.clearance_radial_um",
        h.clearance_radial_um,
        1000.0,
    )? * 1e-6;

    let o = &h.oil;
    let fluid = Fluid {
        density_kg_m3: v.positive("hydraulics.oil.density_kg_m3", o.density_kg_m3, 5000.0)?,
        nu1_mm2_s: v.positive("hydraulics.oil.viscosity_1_mm2_s", o.viscosity_1_mm2_s, 1e5)?,
        t1_c: v.range(
            "hydraulics.oil.temperature_1_c",
            o.temperature_1_c,
            -40.0,
            200.0,
        )?,
        nu2_mm2_s: v.positive("hydraulics.oil.viscosity_2_mm2_s", o.viscosity_2_mm2_s, 1e5)?,
        t2_c: v.range(
            "hydraulics.oil.temperature_2_c",
            o.temperature_2_c,
            -40.0,
            200.0,
        )?,
        bulk_modulus_pa: v.positive("hydraulics.oil.bulk_modulus_mpa", o.bulk_modulus_mpa, 1e5)?
            * 1e6,
        air_fraction: v.range("hydraulics.oil.air_fraction", o.air_fraction, 0.0, 0.5)?,
        polytropic_index: 1.0,
        p_atm_pa: v.positive(
            "hydraulics.oil.atmospheric_pressure_kpa",
            o.atmospheric_pressure_kpa,
            1000.0,
        )? * 1e3,
        vapour_pressure_pa: v.positive(
            "hydraulics.oil.vapour_pressure_kpa",
            o.vapour_pressure_kpa,
            100.0,
        )? * 1e3,
    };
    if fluid.t2_c <= fluid.t1_c || fluid.nu2_mm2_s >= fluid.nu1_mm2_s {
        return Err(v.err(
            "hydraulics.oil",
            "the two viscosity points must have temperature_2_c > temperature_1_c and viscosity_2_mm2_s < viscosity_1_mm2_s",
        ));
    }
    if fluid.vapour_pressure_pa >= fluid.p_atm_pa + pt {
        return Err(v.err(
            "hydraulics.oil.vapour_pressure_kpa",
            "must be below the tank's absolute pressure",
        ));
    }

    let r = &h.rotor;
    let ro = v.positive("hydraulics.rotor.outer_radius_mm", r.outer_radius_mm, 500.0)? * 1e-3;
    let ri = v.positive("hydraulics.rotor.inner_radius_mm", r.inner_radius_mm, 500.0)? * 1e-3;
    let rs = v.positive("hydraulics.rotor.shaft_radius_mm", r.shaft_radius_mm, 500.0)? * 1e-3;
    if !(rs < ri && ri < ro) {
        return Err(v.err("hydraulics.rotor", format!(
            "radii must satisfy shaft_radius_mm < inner_radius_mm < outer_radius_mm (got {} < {} < {})",
            r.shaft_radius_mm, r.inner_radius_mm, r.outer_radius_mm)));
    }
    let swing = (lo.to_radians(), hi.to_radians());
    let rotor_geom = RotorGeometry {
        r_outer: ro,
        r_inner: ri,
        r_shaft: rs,
        length: v.positive("hydraulics.rotor.length_mm", r.length_mm, 1000.0)? * 1e-3,
        vane_width: v.positive("hydraulics.rotor.vane_width_mm", r.vane_width_mm, 100.0)? * 1e-3,
        shoe_width: v.positive("hydraulics.rotor.shoe_width_mm", r.shoe_width_mm, 100.0)? * 1e-3,
        clearance_axial: ha,
        clearance_radial: hr,
        dead_volume: v.positive(
            "hydraulics.rotor.dead_volume_cm3",
            r.dead_volume_cm3,
            1000.0,
        )? * 1e-6,
        swing,
    };
    let rotor = RotorDynamics {
        inertia_kg_m2: v.positive("hydraulics.rotor.inertia_kg_mm2", r.inertia_kg_mm2, 1e6)? * 1e-6,
        viscous_nm_s: v.range(
            "hydraulics.rotor.viscous_friction_nm_s_per_rad",
            r.viscous_friction_nm_s_per_rad,
            0.0,
            100.0,
        )?,
        coulomb_nm: v.range(
            "hydraulics.rotor.coulomb_friction_nm",
            r.coulomb_friction_nm,
            0.0,
            100.0,
        )?,
        coulomb_speed_rad_s: v.positive(
            "hydraulics.rotor.coulomb_smoothing_rad_s",
            r.coulomb_smoothing_rad_s,
            100.0,
        )?,
        stop_stiffness_nm_rad: v.positive(
            "hydraulics.rotor.stop_stiffness_nm_per_rad",
            r.stop_stiffness_nm_per_rad,
            1e9,
        )?,
        stop_damping_nm_s: v.range(
            "hydraulics.rotor.stop_damping_nm_s_per_rad",
            r.stop_damping_nm_s_per_rad,
            0.0,
            1e6,
        )?,
        swing,
    };
    let pc = &h.port_c;
    let port_c = PortCGeometry {
        center: mid.to_radians(),
        radius: v.positive("hydraulics.port_c.radius_mm", pc.radius_mm, 500.0)? * 1e-3,
        port_diameter: v.positive("hydraulics.port_c.diameter_mm", pc.diameter_mm, 100.0)? * 1e-3,
        vane_width: v.positive("hydraulics.port_c.vane_width_mm", pc.vane_width_mm, 100.0)? * 1e-3,
    };
    if port_c.radius <= ri || port_c.radius >= ro {
        return Err(v.err(
            "hydraulics.port_c.radius_mm",
            "port C must lie on the vane, between inner_radius_mm and outer_radius_mm",
        ));
    }
    let cv = &h.check_valve;
    let cd = &h.conduit;
    let lv = &h.line_volumes_cm3;
    let circuit = CircuitParams {
        fluid,
        oil_temperature_c: temp,
        supply_pressure_pa: ps,
        pump_resistance_pa_s_m3: r_pump * 1e6 / (1e-3 / 60.0),
        tank_pressure_pa: pt,
        rotor: rotor_geom,
        port_c,
        valve: DirectionalValve {
            supply_area_m2: circle_area(
                v.positive(
                    "hydraulics.valve.supply_orifice_diameter_mm",
                    h.valve.supply_orifice_diameter_mm,
                    100.0,
                )? * 1e-3,
            ),
            return_area_m2: circle_area(
                v.positive(
                    "hydraulics.valve.return_orifice_diameter_mm",
                    h.valve.return_orifice_diameter_mm,
                    100.0,
                )? * 1e-3,
            ),
            time_constant_s: v.positive(
                "hydraulics.valve.time_constant_ms",
                h.valve.time_constant_ms,
                1e4,
            )? * 1e-3,
        },
        check_valve: PilotCheckValve {
            area_m2: circle_area(
                v.positive("hydraulics.check_valve.diameter_mm", cv.diameter_mm, 100.0)? * 1e-3,
            ),
            cracking_pressure_pa: v.range(
                "hydraulics.check_valve.cracking_pressure_mpa",
                cv.cracking_pressure_mpa,
                0.0,
                10.0,
            )? * 1e6,
            opening_range_pa: v.positive(
                "hydraulics.check_valve.opening_range_mpa",
                cv.opening_range_mpa,
                10.0,
            )? * 1e6,
            pilot_ratio: v.range(
                "hydraulics.check_valve.pilot_ratio",
                cv.pilot_ratio,
                0.0,
                100.0,
            )?,
            closed_leak_fraction: v.range(
                "hydraulics.check_valve.closed_leak_fraction",
                cv.closed_leak_fraction,
                0.0,
                0.5,
            )?,
            time_constant_s: v.positive(
                "hydraulics.check_valve.time_constant_ms",
                cv.time_constant_ms,
                1e4,
            )? * 1e-3,
        },
        port_a_area_m2: circle_area(
            v.positive("hydraulics.port_a_diameter_mm", h.port_a_diameter_mm, 100.0)? * 1e-3,
        ),
        orifice: Orifice {
            cd: v.range(
                "hydraulics.orifice.discharge_coefficient",
                h.orifice.discharge_coefficient,
                0.05,
                1.0,
            )?,
            re_critical: v.positive(
                "hydraulics.orifice.critical_reynolds",
                h.orifice.critical_reynolds,
                1e4,
            )?,
        },
        conduit: Conduit {
            diameter_m: v.positive("hydraulics.conduit.diameter_mm", cd.diameter_mm, 100.0)? * 1e-3,
            length_m: v.positive("hydraulics.conduit.length_mm", cd.length_mm, 1e4)? * 1e-3,
        },
        conduit_inertance: cd.inertance,
        line_volume_m3: [
            v.positive("hydraulics.line_volumes_cm3.p", lv.p, 1e4)? * 1e-6,
            v.positive("hydraulics.line_volumes_cm3.a", lv.a, 1e4)? * 1e-6,
            v.positive("hydraulics.line_volumes_cm3.b", lv.b, 1e4)? * 1e-6,
            v.positive("hydraulics.line_volumes_cm3.c", lv.c, 1e4)? * 1e-6,
        ],
        cavitation_band_pa: v.positive(
            "hydraulics.cavitation_band_kpa",
            h.cavitation_band_kpa,
            1000.0,
        )? * 1e3,
    };

    // Load.
    let l = &raw.load;
    let t = &l.table;
    let fmax = v.range("load.table.force_max_n", t.force_max_n, 0.0, 1e6)?;
    let fmin = v.range("load.table.force_min_n", t.force_min_n, 0.0, 1e6)?;
    if fmin > fmax {
        return Err(v.err("load.table.force_min_n", "must not exceed force_max_n"));
    }
    let open_start = v.range(
        "load.table.open_start_crank_deg",
        t.open_start_crank_deg,
        0.0,
        720.0,
    )?;
    let open_dur = v.positive(
        "load.table.open_duration_crank_deg",
        t.open_duration_crank_deg,
        720.0,
    )?;
    let ramp = v.range("load.table.ramp_crank_deg", t.ramp_crank_deg, 0.0, 360.0)?;
    if matches!(t.shape, RawShape::Rectangle) && 2.0 * ramp > open_dur {
        return Err(v.err(
            "load.table.ramp_crank_deg",
            "two ramps must fit in open_duration_crank_deg",
        ));
    }
    let arm_step = v.range("load.table.arm_step_deg", t.arm_step_deg, 1e-4, 1.0)?;
    for (k, &x) in l.lift_levels_mm.iter().enumerate() {
        v.positive(&format!("load.lift_levels_mm[{k}]"), x, 100.0)?;
    }

    let params = CheckParams {
        shift: g.shift_deg.to_radians(),
        swing,
        middle: mid.to_radians(),
        dead_band: port_c.dead_band_half_width(),
        step: arm_step.to_radians(),
        ..CheckParams::default()
    };
    let chk = check(&profile.name, &profile.outline, &params)
        .map_err(|e| v.err("geometry", e.to_string()))?;
    let (table_start, table_step, arm_m, pivot_m) = TableLoad::arm_table(&chk);
    let targets = [swing.0, mid.to_radians(), swing.1];
    let mut load = TableLoad {
        force_max_n: fmax,
        force_min_n: fmin,
        open_start: open_start.to_radians(),
        open_duration: open_dur.to_radians(),
        shape: match t.shape {
            RawShape::HalfSine => ForceShape::HalfSine,
            RawShape::Rectangle => ForceShape::Rectangle {
                ramp: ramp.to_radians(),
            },
        },
        crank_speed: rpm / 60.0 * std::f64::consts::TAU,
        crank_start: e.crank_start_deg.to_radians(),
        table_start,
        table_step,
        arm_m,
        pivot_m,
        lift_levels: [(0.0, 0.0); 3],
    };
    for k in 0..3 {
        load.lift_levels[k] = (load.pivot(targets[k]), l.lift_levels_mm[k] * 1e-3);
    }

    // Control and simulation.
    let s = &raw.sim;
    let t_end = v.positive("sim.t_end_s", s.t_end_s, 1e6)?;
    let dt = v.positive("sim.output_step_s", s.output_step_s, t_end)?;
    if t_end / dt > MAX_OUTPUT_ROWS {
        return Err(v.err(
            "sim.output_step_s",
            format!(
                "{} rows would be written; at most {MAX_OUTPUT_ROWS:e}",
                t_end / dt
            ),
        ));
    }
    let rtol = v.range("sim.rtol", s.rtol, 1e-12, 1e-2)?;
    let h0 = v.positive("sim.initial_step_s", s.initial_step_s, dt)?;
    let pmax = v.positive("sim.max_pressure_mpa", s.max_pressure_mpa, 1e4)? * 1e6;
    if pmax <= ps {
        return Err(v.err("sim.max_pressure_mpa", "must exceed the supply pressure"));
    }
    let band = v.positive("sim.response_band_deg", s.response_band_deg, 90.0)?;
    let mut schedule = Vec::new();
    let mut last = 0.0;
    for (k, c) in raw.control.schedule.iter().enumerate() {
        let key = format!("control.schedule[{k}].t_s");
        v.range(&key, c.t_s, 0.0, 1e6)?; // commands after t_end are never reached
        if c.t_s < last {
            return Err(v.err(&key, format!("{} is before the previous command at {last} s (commands must be in time order)", c.t_s)));
        }
        last = c.t_s;
        schedule.push(Command {
            t_s: c.t_s,
            mode: c.mode,
        });
    }
    let initial_swing = match raw.control.initial_swing_deg {
        Some(d) => v
            .range("control.initial_swing_deg", d, lo, hi)?
            .to_radians(),
        None => targets[raw.control.initial_mode.index()],
    };
    let setup = RunSetup {
        initial_swing,
        name: raw.name.clone(),
        circuit,
        rotor,
        load,
        targets,
        initial_mode: raw.control.initial_mode,
        schedule,
        t_end,
        output_step: dt,
        integrator: Dirk {
            method: s.method,
            rtol,
            atol: rtol,
            ..Dirk::default()
        },
        initial_step: h0,
        max_pressure_pa: pmax,
        response_band: band.to_radians(),
    };
    Ok((setup, chk))
}
