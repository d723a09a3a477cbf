//! The scene's `control` section: the initial mode and swing, the schedule of mode
//! commands, and whether the commands come as soon as the switch before has held its
//! lock (`advance_when_held`, [`crate::coupling::CommandClock`]).

use serde::Deserialize;

use super::geometry_section::Geometry;
use super::validate::Validator;
use crate::coupling::Command;
use crate::error::Result;
use crate::hydraulics::Mode;

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawControl {
    pub initial_mode: Mode,
    #[serde(default)]
    initial_swing_deg: Option<f64>,
    schedule: Vec<RawCommand>,
    #[serde(default)]
    advance_when_held: bool,
}

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawCommand {
    t_s: f64,
    mode: Mode,
}

/// The validated section.
pub(super) struct Control {
    /// Mode at t = 0.
    pub initial_mode: Mode,
    /// Swing angle at t = 0 (rad).
    pub initial_swing: f64,
    /// Mode commands, in time order.
    pub schedule: Vec<Command>,
    /// `control.advance_when_held` (default false).
    pub advance_when_held: bool,
}

pub(super) fn build(v: &Validator, c: &RawControl, g: &Geometry) -> Result<Control> {
    let mut schedule = Vec::new();
    let mut last = 0.0;
    for (k, cmd) in c.schedule.iter().enumerate() {
        let key = format!("control.schedule[{k}].t_s");
        v.range(&key, cmd.t_s, 0.0, 1e6)?; // commands after t_end are never reached
        if cmd.t_s < last {
            return Err(v.err(&key, format!("{} is before the previous command at {last} s (commands must be in time order)", cmd.t_s)));
        }
        last = cmd.t_s;
        schedule.push(Command {
            t_s: cmd.t_s,
            mode: cmd.mode,
        });
    }
    let (lo, hi) = g.swing_deg;
    let initial_swing = match c.initial_swing_deg {
        Some(d) => v
            .range("control.initial_swing_deg", d, lo, hi)?
            .to_radians(),
        None => g.targets()[c.initial_mode.index()],
    };
    Ok(Control {
        initial_mode: c.initial_mode,
        initial_swing,
        schedule,
        advance_when_held: c.advance_when_held,
    })
}
