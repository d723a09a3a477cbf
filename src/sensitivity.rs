//! One-at-a-time sensitivity of a scene's switching to its assumed parameters
//! (`vvl sensitivity`): every assumed scalar parameter set to its value × (1 ± δ), one at
//! a time, at each of a few supply pressures; for each, whether every single step still
//! reaches its lock, and how its response changes.
//!
//! The parameters are the numeric scalars under the scene's `assumptions` keys tagged
//! `[hardware]`, `[design]` or `[calibrated]` (values from the paper, the geometry the
//! sprag profile is drawn for, and numerical settings are not assumptions; position
//! vectors — coordinates of the design's parts — are left out, the scalars that size the
//! parts are in; [`NOT_VARIED`] lists the few other scalars left out, with why). A scene
//! the change makes invalid (e.g. port C wider than the vane that must cover it) is
//! reported as such.
//!
//! The runs use the scene's own load model unless told otherwise; the table load model
//! (within 10 % of the contact model on the reference) makes the whole table a minute's
//! work.

use serde::Serialize;
use serde_json::Value;

use crate::error::Result;
use crate::scene::load_scene;
use crate::study::run_jobs;
pub use crate::study::{Outcome, StepResult};

/// The tags of the assumptions whose parameters are varied.
pub const VARIED_TAGS: [&str; 3] = ["[hardware]", "[design]", "[calibrated]"];

/// Scalars under a varied assumption that are not assumptions themselves, with why.
pub const NOT_VARIED: [(&str, &str); 4] = [
    (
        "hydraulics.oil.temperature_1_c",
        "the standard temperature the oil's viscosity is given at (ASTM D445: 40 °C)",
    ),
    (
        "hydraulics.oil.temperature_2_c",
        "the standard temperature the oil's viscosity is given at (ASTM D445: 100 °C)",
    ),
    (
        "hydraulics.oil.atmospheric_pressure_kpa",
        "a physical constant",
    ),
    (
        "mechanism.lobe_base_radius_mm",
        "a dimension the camshaft axis is placed for (a coordinate of the design, like the positions)",
    ),
];

/// A numeric scalar parameter of a scene, by its dotted key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Parameter {
    /// Dotted key (`hydraulics.valve.time_constant_ms`).
    pub key: String,
    /// Its value in the scene.
    pub value: f64,
}

/// The scalar parameters under the scene's assumptions with a [`VARIED_TAGS`] tag, in
/// key order (the JSON `value` of the scene after overrides).
pub fn assumed_parameters(scene: &Value) -> Vec<Parameter> {
    let mut out = Vec::new();
    let Some(assumptions) = scene.get("assumptions").and_then(Value::as_object) else {
        return out;
    };
    for (key, reason) in assumptions {
        let tagged = reason
            .as_str()
            .is_some_and(|r| VARIED_TAGS.iter().any(|t| r.starts_with(t)));
        if !tagged {
            continue;
        }
        let mut node = scene;
        for part in key.split('.') {
            match node.get(part) {
                Some(v) => node = v,
                None => break,
            }
        }
        collect(key, node, &mut out);
    }
    out.retain(|p| NOT_VARIED.iter().all(|(k, _)| *k != p.key));
    out.sort_by(|a, b| a.key.cmp(&b.key));
    out.dedup_by(|a, b| a.key == b.key);
    out
}

fn collect(key: &str, v: &Value, out: &mut Vec<Parameter>) {
    match v {
        Value::Number(n) => {
            if let Some(x) = n.as_f64().filter(|x| *x != 0.0) {
                out.push(Parameter {
                    key: key.to_string(),
                    value: x,
                });
            }
        }
        Value::Object(m) => {
            for (k, child) in m {
                collect(&format!("{key}.{k}"), child, out);
            }
        }
        _ => {}
    }
}

/// One row of the table: a parameter at a factor and a pressure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The parameter's key (`reference` for the unchanged scene).
    pub key: String,
    /// The factor on its value.
    pub factor: f64,
    /// Supply pressure (MPa).
    pub supply_mpa: f64,
    /// The run's single steps.
    pub outcome: Outcome,
}

/// The one-at-a-time table: the reference and every assumed parameter × (1 ± `delta`)
/// at each supply pressure (MPa), run on `threads` threads (rows in a fixed order
/// whatever the number of threads); `done(finished, total)` after each run.
pub fn one_at_a_time(
    path: &std::path::Path,
    sets: &[String],
    delta: f64,
    pressures: &[f64],
    threads: usize,
    done: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>> {
    let scene = load_scene(path, sets)?;
    let params = assumed_parameters(&scene.value);
    let mut jobs: Vec<(String, f64, f64, Vec<String>)> = Vec::new();
    for &p in pressures {
        let supply = format!("hydraulics.supply_pressure_mpa_g={p}");
        jobs.push(("reference".into(), 1.0, p, vec![supply.clone()]));
        for par in &params {
            for factor in [1.0 - delta, 1.0 + delta] {
                let value = par.value * factor;
                jobs.push((
                    par.key.clone(),
                    factor,
                    p,
                    vec![supply.clone(), format!("{}={value}", par.key)],
                ));
            }
        }
    }
    let sets_only: Vec<Vec<String>> = jobs.iter().map(|j| j.3.clone()).collect();
    let total = sets_only.len();
    let outcomes = run_jobs(path, sets, &sets_only, threads, &|k| done(k, total))?;
    let rows = jobs
        .into_iter()
        .zip(outcomes)
        .map(|(job, outcome)| Row {
            key: job.0,
            factor: job.1,
            supply_mpa: job.2,
            outcome,
        })
        .collect();
    Ok(rows)
}

/// The table as Markdown: per pressure, a row per parameter and factor with the single
/// steps' responses, `-` for a step not reached, and the change against the reference
/// of the slowest step.
pub fn markdown(rows: &[Row], delta: f64) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let mut pressures: Vec<f64> = rows.iter().map(|r| r.supply_mpa).collect();
    pressures.dedup();
    let _ = writeln!(
        s,
        "One-at-a-time sensitivity (`vvl sensitivity`): every assumed parameter × (1 ± {delta}), single steps' response (s; `-` not reached; `n/a` the step before did not arrive, so this one did not start from a lock).\n"
    );
    for p in pressures {
        let here: Vec<&Row> = rows.iter().filter(|r| r.supply_mpa == p).collect();
        let Some(reference) = here.iter().find(|r| r.key == "reference") else {
            continue;
        };
        let heads: Vec<String> = reference
            .outcome
            .steps()
            .map(|st| st.iter().map(|w| w.switch.clone()).collect())
            .unwrap_or_default();
        let slowest = |o: &Outcome| match o.steps() {
            Some(st) => st
                .iter()
                .map(|w| w.response_s.unwrap_or(f64::INFINITY))
                .fold(0.0, f64::max),
            None => f64::NAN,
        };
        let ref_slowest = slowest(&reference.outcome);
        let _ = writeln!(s, "At {p} MPa:\n");
        let _ = writeln!(
            s,
            "| parameter | × | {} | slowest vs reference |",
            heads.join(" | ")
        );
        let _ = writeln!(s, "|---|---|{}---|", "---|".repeat(heads.len()));
        for r in here {
            let cells = match &r.outcome {
                Outcome::Invalid(e) => {
                    let e = e.replace('|', "/");
                    format!(
                        "invalid: {e} |{}",
                        " |".repeat(heads.len().saturating_sub(1))
                    )
                }
                Outcome::Steps { steps, diverged } => {
                    let mut c = steps
                        .iter()
                        .map(|w| match w.response_s {
                            Some(t) => format!("{t:.3}"),
                            None if w.started => "-".into(),
                            None => "n/a".into(),
                        })
                        .collect::<Vec<_>>()
                        .join(" | ");
                    if let Some(d) = diverged {
                        c.push_str(&format!(" ({})", d.replace('|', "/")));
                    }
                    c
                }
            };
            let change = slowest(&r.outcome) / ref_slowest - 1.0;
            let change = if change.is_finite() {
                format!("{:+.1} %", 100.0 * change)
            } else {
                "-".into()
            };
            let _ = writeln!(s, "| {} | {} | {cells} | {change} |", r.key, r.factor);
        }
        s.push('\n');
    }
    s
}
