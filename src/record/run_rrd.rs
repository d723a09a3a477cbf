//! The Rerun recording of a `vvl run`: where it goes, the blueprint, and which recording
//! the run gets — the table-load run's ([`super::table_rrd`]) or the whole mechanism's
//! ([`super::mechanism_rrd`]).

use std::path::Path;

use rerun::RecordingStream;

use super::recording::{
    RUN_APP_ID, RecordRows, RecordTarget, connect_stream, finish_recording, flush_stream,
    open_recording, run_blueprint,
};
use crate::coupling::{RunOutput, Summary};
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Records a run to `target`: the output rows `rows` keeps.
pub fn record_run_to(
    target: &RecordTarget,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
    rows: RecordRows,
) -> Result<()> {
    let rec_id = format!("run-{}", scene.setup.name);
    match target {
        RecordTarget::File(path) => {
            let (rec, staged) = open_recording(RUN_APP_ID, &rec_id, path)?;
            record_run(&rec, scene, out, summary, rows).map_err(|e| Error::Record {
                path: path.clone(),
                message: e.to_string(),
            })?;
            finish_recording(rec, staged)
        }
        RecordTarget::Connect(addr) => {
            let rec = connect_stream(RUN_APP_ID, rec_id, addr)?;
            record_run(&rec, scene, out, summary, rows).map_err(|e| Error::Record {
                path: addr.into(),
                message: e.to_string(),
            })?;
            flush_stream(rec, addr)
        }
    }
}

/// Writes the recording of a run to `path` (every output row).
pub fn record_run_file(
    path: &Path,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
) -> Result<()> {
    record_run_to(
        &RecordTarget::File(path.to_path_buf()),
        scene,
        out,
        summary,
        RecordRows::default(),
    )
}

/// Logs a run to `rec`: the blueprint, then the mechanism's recording for a contact run
/// or the table run's.
pub fn record_run(
    rec: &RecordingStream,
    scene: &Scene,
    out: &RunOutput,
    summary: &Summary,
    rows: RecordRows,
) -> std::result::Result<(), rerun::RecordingStreamError> {
    run_blueprint(summary).send(
        rec,
        rerun::blueprint::BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    // Where the recording comes from, as a recording property (the summary's
    // provenance: version, commit, overrides, input hashes, effective scene).
    if let Some(p) = &summary.provenance {
        let text = serde_json::to_string_pretty(p).unwrap_or_default();
        rec.send_property(
            "provenance",
            &rerun::TextDocument::from_markdown(format!("```json\n{text}\n```")),
        )?;
    }
    // A run of a profile that fails the self-lock check says so at its first moment, on
    // the events log and as a static entry, before anything else in the recording.
    if let Some(p) = summary.profile_check.as_ref().filter(|p| !p.valid) {
        let text = format!(
            "INVALID PROFILE: the sprag profile fails the self-lock check with this scene's \
             geometry ({}); run with allow_invalid_profile",
            p.failed_checks.join(", ")
        );
        rec.set_duration_secs(super::recording::SIM_TIME, 0.0);
        rec.set_time_sequence(super::recording::STEP, 0);
        rec.log(
            "events",
            &rerun::TextLog::new(text.clone()).with_level(rerun::TextLogLevel::WARN),
        )?;
        rec.log_static("profile_check", &rerun::TextDocument::new(text))?;
    }
    // A chamber's peak made by its cavity's collapse is marked on the events log at its
    // moment (between two rows: its step is the row after it), with what the text
    // summary says of it; not before the recording starts, as the other events.
    for c in summary
        .cavity_collapse_peaks
        .iter()
        .filter(|c| c.t_s >= rows.from_s)
    {
        let k = out.samples.partition_point(|x| x.t < c.t_s);
        rec.set_duration_secs(super::recording::SIM_TIME, c.t_s);
        rec.set_time_sequence(super::recording::STEP, k as i64);
        rec.log(
            "events",
            &rerun::TextLog::new(format!(
                "{:.4} s cavity_collapse_peak: {}",
                c.t_s,
                c.describe(summary.cavity_collapse_caveat())
            ))
            .with_level(rerun::TextLogLevel::WARN),
        )?;
    }
    rec.reset_time();
    if out.rows.is_empty() {
        super::table_rrd::record_table_run(rec, scene, out, rows)
    } else {
        super::mechanism_rrd::record_contact_run(rec, scene, &scene.mechanism, out, rows)
    }
}
