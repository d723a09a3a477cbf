//! The scene's `sim` section: end time, output step, the integrator's method and
//! tolerance, the runaway limit and the response band.

use serde::Deserialize;

use super::validate::Validator;
use super::work::WorkLimits;
use crate::error::Result;
use crate::hydraulics::{Dirk, Method};

/// Most output rows a scene may ask for.
pub const MAX_OUTPUT_ROWS: f64 = 1e8;

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSim {
    method: Method,
    t_end_s: f64,
    output_step_s: f64,
    rtol: f64,
    initial_step_s: f64,
    max_pressure_mpa: f64,
    response_band_deg: f64,
    /// Run a sprag profile that fails the self-lock check with the scene's geometry
    /// (optional, default false; the summary then says so).
    #[serde(default)]
    allow_invalid_profile: bool,
    /// The table-load run takes its output rows from the integrator's dense output
    /// (optional, default true); false stops the integrator at every row
    /// (`coupling::standalone`). With `control.advance_when_held` it always stops there.
    #[serde(default = "dense_output_default")]
    dense_output: bool,
    /// Most mechanical steps the run may take (optional, default 1e7; `work` module).
    #[serde(default)]
    max_steps: Option<f64>,
    /// Most memory the run may use (MiB; optional, default 1024; `work` module).
    #[serde(default)]
    max_memory_mib: Option<f64>,
}

/// `sim.dense_output` when the scene does not say.
fn dense_output_default() -> bool {
    true
}

/// The section's work limits (`work` module).
pub(super) fn limits(v: &Validator, s: &RawSim) -> Result<WorkLimits> {
    let d = WorkLimits::default();
    Ok(WorkLimits {
        max_steps: match s.max_steps {
            Some(n) => v.range("sim.max_steps", n, 1.0, 1e12)?,
            None => d.max_steps,
        },
        max_memory_bytes: match s.max_memory_mib {
            Some(m) => v.range("sim.max_memory_mib", m, 16.0, 1e7)? * 1048576.0,
            None => d.max_memory_bytes,
        },
    })
}

/// The validated section (SI).
pub(super) struct Sim {
    /// End time (s).
    pub t_end: f64,
    /// Output step (s).
    pub output_step: f64,
    /// The integrator.
    pub integrator: Dirk,
    /// First step tried (s).
    pub initial_step: f64,
    /// Runaway pressure (Pa).
    pub max_pressure_pa: f64,
    /// Response band (rad).
    pub response_band: f64,
    /// Run an invalid profile anyway.
    pub allow_invalid_profile: bool,
    /// `sim.dense_output`.
    pub dense_output: bool,
}

/// Validates the section; `supply_pa`: the supply pressure, below the runaway limit.
pub(super) fn build(v: &Validator, s: &RawSim, supply_pa: f64) -> Result<Sim> {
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
    // Below 1e-9 the error control asks for more than f64 pressures and the
    // finite-difference Jacobian give (a contact run takes 60× the wall time at 1e-9).
    let rtol = v.range("sim.rtol", s.rtol, 1e-9, 1e-2)?;
    let h0 = v.positive("sim.initial_step_s", s.initial_step_s, dt)?;
    let pmax = v.positive("sim.max_pressure_mpa", s.max_pressure_mpa, 1e4)? * 1e6;
    if pmax <= supply_pa {
        return Err(v.err("sim.max_pressure_mpa", "must exceed the supply pressure"));
    }
    let band = v.positive("sim.response_band_deg", s.response_band_deg, 90.0)?;
    Ok(Sim {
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
        allow_invalid_profile: s.allow_invalid_profile,
        dense_output: s.dense_output,
    })
}
