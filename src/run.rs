//! A scene's run from end to end: the validated [`Scene`] → the run of its load model
//! ([`run_scene`]) → its summary ([`summarise_scene`]). The orchestration above the
//! coupling: the coupling never sees a scene, the scene never runs a switching schedule.

use crate::coupling::{
    LoadModel, ProfileVerdict, RunOutput, Summary, run, run_contact, summarise_mechanism,
};
use crate::error::{Error, Result};
use crate::scene::{Scene, TableCache, load_scene, load_scene_cached};

/// Runs a validated scene with its load model: the actuator coupled to the rapier
/// mechanism (contact), or the stand-alone actuator with the table load from the
/// mechanism's lock cycles. `progress` gets the simulated time after each output row and
/// stops the run by returning false (the output is then `interrupted`). A
/// mechanism the scene describes but rapier cannot build is an input error naming the
/// scene key.
pub fn run_scene(scene: &Scene, progress: &mut dyn FnMut(f64) -> bool) -> Result<RunOutput> {
    match (scene.load_model, &scene.table) {
        (LoadModel::Table, Some(table)) => Ok(run(&scene.setup, table, progress)),
        _ => run_contact(
            &scene.setup,
            &scene.mechanism,
            &scene.profile.outline,
            &scene.check.map,
            progress,
        )
        .map_err(|e| Error::input(&scene.path, e.scene_key(), e.to_string())),
    }
}

/// The summary of a scene's run, with the mechanism report for a contact run.
pub fn summarise_scene(scene: &Scene, out: &RunOutput) -> Summary {
    let mut s = summarise_mechanism(
        &scene.setup,
        out,
        &scene.mechanism,
        &scene.check.map,
        scene.lift_levels,
    );
    let report = &scene.check.report;
    s.profile_check = Some(ProfileVerdict {
        valid: report.valid,
        failed_checks: report
            .checks
            .iter()
            .filter(|c| !c.ok)
            .map(|c| c.name)
            .collect(),
    });
    s.provenance = Some(scene.provenance());
    s
}

/// Loads the scene at `path` with the overrides `sets`, runs it to its end and returns
/// its summary: one run of a study. An invalid scene, or a run that refuses its input,
/// is an input error (`Error::is_bad_input`) the study records as a failed sample.
pub fn run_summary(path: &std::path::Path, sets: &[String]) -> Result<Summary> {
    run_to_summary(&load_scene(path, sets)?)
}

/// [`run_summary`] for the runs of one study, which share `cache`: a table-load run
/// whose lock cycles an earlier run had computed takes them from it (the same summary,
/// bit for bit; [`TableCache`]).
pub fn run_summary_cached(
    path: &std::path::Path,
    sets: &[String],
    cache: &TableCache,
) -> Result<Summary> {
    run_to_summary(&load_scene_cached(path, sets, cache)?)
}

/// Runs a loaded scene to its end and summarises it.
fn run_to_summary(scene: &Scene) -> Result<Summary> {
    let out = run_scene(scene, &mut |_| true)?;
    Ok(summarise_scene(scene, &out))
}
