//! Everything written out: JSON reports (atomic), golden comparison, Rerun recordings.
//!
//! The simulation core never depends on this module.

mod atomic;
mod check_rrd;
mod csv;
pub mod golden;
mod mechanism_rrd;
mod run_rrd;

pub use atomic::{Staged, write_atomic};
pub use check_rrd::{FACE_HALF_LENGTH_MM, SWING_TIMELINE, record_check, swing_tick};
pub use csv::{MECHANISM_COLUMNS, RUN_COLUMNS, run_csv};
pub use run_rrd::{
    FORCE_N_PER_MM, RUN_APP_ID, RecordTarget, SIM_TIME, STEP, connect_stream, flush_stream,
    record_run, record_run_file, record_run_to, run_blueprint,
};

use std::path::Path;

use crate::error::{Error, Result};

/// Opens a Rerun recording that writes to a staged file beside `target`; call
/// [`finish_recording`] to flush it and move it into place.
pub fn open_recording(
    app_id: &'static str,
    recording_id: &str,
    target: &Path,
) -> Result<(rerun::RecordingStream, Staged)> {
    let staged = Staged::new(target)?;
    let rec = rerun::RecordingStreamBuilder::new(app_id)
        .recording_id(recording_id.to_string())
        .save(staged.path())
        .map_err(|e| Error::Record {
            path: target.to_path_buf(),
            message: e.to_string(),
        })?;
    Ok((rec, staged))
}

/// Flushes and closes `rec`, then renames the staged file onto its target.
pub fn finish_recording(rec: rerun::RecordingStream, staged: Staged) -> Result<()> {
    rec.flush_blocking().map_err(|e| Error::Record {
        path: staged.target().to_path_buf(),
        message: e.to_string(),
    })?;
    drop(rec);
    staged.commit()
}
