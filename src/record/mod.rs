//! Everything written out: JSON reports (atomic), CSV, golden comparison, Rerun
//! recordings. The simulation core never depends on this module.
//!
//! The recordings: what they all share ([`recording`]: targets, timelines, the blueprint,
//! column-wise series), `vvl check`'s, the table run's and the mechanism run's, and the
//! run's dispatcher ([`record_run_to`]).

mod atomic;
mod check_rrd;
mod csv;
pub mod golden;
mod mechanism_rrd;
pub mod recording;
mod run_rrd;
mod table_rrd;

pub use atomic::{
    Destination, OutputLock, PARTIAL_SUFFIX, Staged, check_outputs, is_stdout, lock_outputs,
    partial_dirs, remove_own_partials, remove_stale_partials, resolve, write_atomic,
};
pub use check_rrd::{SWING_TIMELINE, record_check, swing_tick};
pub use csv::{MECHANISM_COLUMNS, RUN_COLUMNS, cell, mechanism_columns, run_csv};
pub use recording::{
    FACE_HALF_LENGTH_MM, FORCE_N_PER_MM, RUN_APP_ID, RecordTarget, SIM_TIME, STEP, connect_stream,
    finish_recording, flush_stream, open_recording, run_blueprint,
};
pub use run_rrd::{record_run, record_run_file, record_run_to};
