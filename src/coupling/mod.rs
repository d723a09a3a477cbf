//! Running the model: what a run is (the types beneath both load models: [`RunSetup`],
//! [`Sample`], [`Event`], [`RunOutput`]), the stand-alone actuator with the table load
//! ([`run()`]), the actuator coupled to
//! the rapier mechanism with the contact load ([`run_contact`]), and the summaries.
//!
//! When the commands come and the run ends: [`CommandClock`].
//!
//! Nothing here knows about scene files or outputs: a run is a function of a validated
//! [`RunSetup`] (and [`crate::mechanism::MechanismSetup`]).

mod commands;
mod contact;
mod mechanism_summary;
mod quiet;
mod run;
mod standalone;
mod summary;
mod table_load;

pub use commands::{
    COMMAND_SNAP_ABSOLUTE_S, COMMAND_SNAP_RELATIVE, CommandClock, REST_SWING_SPEED_RAD_S, Rest,
    locked_rest, rest, snap_command,
};
pub use contact::{COMMAND_TIME_TOLERANCE_S, Coupled, StepOutcome, run_contact};
pub use mechanism_summary::{
    LiftLevels, LoadAuditReport, MechanismReport, NEAR_FACET_PATCH_TOLERANCES, ValveEvent,
    mechanism_report,
};
pub use quiet::{
    QUIET_INERTIA_FRACTION, QUIET_LASH_FRACTION, QUIET_MARGIN_RAD, QUIET_SAMPLES,
    valve_stays_closed,
};
pub use run::{
    CHECK_VALVE_OPEN_FRACTION, Command, Crank, Divergence, END_STOP_REST_RAD, Event, EventDetector,
    EventField, EventKind, LoadModel, PhaseSeconds, RunOutput, RunSetup, SWING_STOP_ALLOWANCE_RAD,
    Sample, VALVE_OPEN_M, diagnose_integrator, grid_time, limits,
};
pub use standalone::{OMEGA, OMEGA_SCALE_RAD_S, Standalone, THETA, run};
pub use summary::{
    CAVITY_COLLAPSE_WINDOW_S, CavityCollapsePeak, ChamberPressures, InputHash, IntegratorReport,
    ProfileVerdict, Provenance, Summary, SwitchId, SwitchReport, Verdict, summarise,
    summarise_mechanism,
};
pub use table_load::{CYCLE_RAD, TableLoad};
