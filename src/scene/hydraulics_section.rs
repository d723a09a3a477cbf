//! The scene's `hydraulics` section: supply, oil, rotor, port C, valve, orifices, check
//! valve, conduits and line volumes → [`CircuitParams`] and [`RotorDynamics`] (SI).

use serde::Deserialize;

use super::geometry_section::Geometry;
use super::json::short_number;
use super::validate::{Validator, circle_area};
use crate::error::Result;
use crate::hydraulics::{
    CircuitParams, Conduit, DirectionalValve, Fluid, Orifice, PilotCheckValve, PortCGeometry,
    RotorDynamics, RotorGeometry,
};

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawHydraulics {
    supply_pressure_mpa_g: f64,
    feed_orifice_diameter_mm: f64,
    tank_pressure_mpa_g: f64,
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

#[derive(Debug, Deserialize, schemars::JsonSchema)]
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

#[derive(Debug, Deserialize, schemars::JsonSchema)]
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

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawPortC {
    radius_mm: f64,
    diameter_mm: f64,
    vane_width_mm: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawValve {
    supply_orifice_diameter_mm: f64,
    return_orifice_diameter_mm: f64,
    time_constant_ms: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawOrifice {
    discharge_coefficient: f64,
    critical_reynolds: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawCheckValve {
    diameter_mm: f64,
    cracking_pressure_mpa: f64,
    opening_range_mpa: f64,
    pilot_ratio: f64,
    closed_leak_fraction: f64,
    time_constant_ms: f64,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawConduit {
    diameter_mm: f64,
    length_mm: f64,
    inertance: bool,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawLines {
    p: f64,
    a: f64,
    b: f64,
    c: f64,
}

/// The validated section.
pub(super) struct Hydraulics {
    /// The circuit.
    pub circuit: CircuitParams,
    /// The rotor's equation of motion (end stops from the geometry).
    pub rotor: RotorDynamics,
}

pub(super) fn build(v: &Validator, h: &RawHydraulics, g: &Geometry) -> Result<Hydraulics> {
    let ps = v.positive(
        "hydraulics.supply_pressure_mpa_g",
        h.supply_pressure_mpa_g,
        10.0,
    )? * 1e6;
    let feed = v.positive(
        "hydraulics.feed_orifice_diameter_mm",
        h.feed_orifice_diameter_mm,
        100.0,
    )? * 1e-3;
    let pt = v.range(
        "hydraulics.tank_pressure_mpa_g",
        h.tank_pressure_mpa_g,
        -0.05,
        1.0,
    )? * 1e6;
    if pt >= ps {
        return Err(v.err(
            "hydraulics.tank_pressure_mpa_g",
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
    let swing = g.swing;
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
        center: g.middle,
        radius: v.positive("hydraulics.port_c.radius_mm", pc.radius_mm, 500.0)? * 1e-3,
        port_diameter: v.positive("hydraulics.port_c.diameter_mm", pc.diameter_mm, 100.0)? * 1e-3,
        vane_width: v.positive("hydraulics.port_c.vane_width_mm", pc.vane_width_mm, 100.0)? * 1e-3,
    };
    if port_c.radius - 0.5 * port_c.port_diameter < ri
        || port_c.radius + 0.5 * port_c.port_diameter > ro
    {
        return Err(v.err(
            "hydraulics.port_c.radius_mm",
            format!(
                "port C (diameter {} mm at r = {} mm) must lie on the vane face, between \
                 inner_radius_mm = {} and outer_radius_mm = {}",
                short_number(pc.diameter_mm),
                short_number(pc.radius_mm),
                short_number(r.inner_radius_mm),
                short_number(r.outer_radius_mm)
            ),
        ));
    }
    // Two vanes and two stator shoes share the turn: each chamber's arc at the hub is
    // 180° − vane − shoe, and the swing must fit in it. Dimensions are given to 0.1 mm,
    // 0.8° at a 7 mm hub, so the swing may exceed the arc by the angle of 0.1 mm.
    let vane_deg = (rotor_geom.vane_width / ri).to_degrees();
    let shoe_deg = (rotor_geom.shoe_width / ri).to_degrees();
    let chamber_deg = 180.0 - vane_deg - shoe_deg;
    let span_deg = (swing.1 - swing.0).to_degrees();
    if span_deg > chamber_deg + (1e-4 / ri).to_degrees() {
        return Err(v.err(
            "geometry.swing_deg",
            format!(
                "a {span_deg:.2}° swing does not fit the rotor: two {vane_deg:.2}° vanes \
                 (vane_width_mm at inner_radius_mm) and two {shoe_deg:.2}° stator shoes \
                 (shoe_width_mm) leave {chamber_deg:.2}° for each chamber's swing"
            ),
        ));
    }
    let cv = &h.check_valve;
    let cd = &h.conduit;
    let lv = &h.line_volumes_cm3;
    let circuit = CircuitParams {
        fluid,
        oil_temperature_c: temp,
        supply_pressure_pa: ps,
        feed_area_m2: circle_area(feed),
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

    Ok(Hydraulics { circuit, rotor })
}
