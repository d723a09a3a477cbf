//! `vvl validate`: one verdict for a sprag cam profile in a mechanism.
//!
//! The criteria, each with its number or its reason:
//!
//! 1. **geometry** — every criterion of the self-lock check (`vvl check`,
//!    docs/self-lock.md) with the scene's geometry and port C dead band, or, without a
//!    scene, the profile's own `geometry`;
//! 2. **switching** (with a scene) — the scene's schedule with its load model at the
//!    scene's supply pressure and at the paper's minimum supply, 0.1 MPa gauge (when the
//!    scene's is higher): every commanded switch reaches its lock and the run completes
//!    (the run's verdict), and with the contact load the middle lock self-locks through
//!    a valve event when the swing reaches it
//!    ([`crate::coupling::MechanismReport::self_locked`]; at the end locks the actuator
//!    presses the cam onto its stop, the geometry criteria answer for them);
//! 3. **tolerance** (with a scene, `samples` > 0) — the schedule at the scene's supply
//!    over Monte Carlo samples of what manufacturing and operation vary, the same
//!    parameters as `vvl tolerance` ([`crate::tolerance::study_draws`]: both leakage
//!    clearances, the supply pressure, the oil temperature, every friction
//!    coefficient, the facets of a facet-form profile and the form error of a JSON
//!    profile); every sample passes as the switching criterion asks. The draws are the sweep's
//!    ([`crate::sweep`]): a function of the seed and the sample.
//!
//! A profile that fails the geometry is not run (its runs would be refused): the
//! dynamic criteria say so. The report is JSON (for CI) and Markdown (for a person).

use serde::Serialize;

use crate::error::{Error, Result};
use crate::geometry::{CheckParams, CheckReport, check};
use crate::run::run_summary_cached;
use crate::scene::{Profile, load_scene_cached};
use crate::sweep::SweepSpec;
use crate::tolerance::{CLEARANCE_SD, FRICTION_SD, SUPPLY_SD, TEMPERATURE_HALF_RANGE_C};

/// The paper's minimum supply pressure (MPa gauge).
pub const MIN_SUPPLY_MPA_G: f64 = 0.1;

/// One criterion of the verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criterion {
    /// Name (`geometry.<check>`, `switching.<pressure>`, `tolerance`).
    pub name: String,
    /// Whether it holds; null when it was not evaluated.
    pub ok: Option<bool>,
    /// What was measured, or why it was not evaluated.
    pub detail: String,
}

/// The report of `vvl validate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidateReport {
    /// The profile's name.
    pub profile: String,
    /// The scene, if one was given.
    pub scene: Option<String>,
    /// Every evaluated criterion holds (and the dynamic ones were evaluated, with a scene).
    pub pass: bool,
    /// The criteria, geometry first.
    pub criteria: Vec<Criterion>,
    /// The self-lock check's report.
    pub check: CheckReport,
}

impl ValidateReport {
    /// The failing criteria's names.
    pub fn failed(&self) -> Vec<&str> {
        self.criteria
            .iter()
            .filter(|c| c.ok == Some(false))
            .map(|c| c.name.as_str())
            .collect()
    }

    /// The report as a Markdown page.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "# Validation of `{}`{}\n\n**{}**",
            self.profile,
            self.scene
                .as_ref()
                .map_or(String::new(), |p| format!(" in `{p}`")),
            if self.pass { "PASS" } else { "FAIL" }
        );
        let failed = self.failed();
        if !failed.is_empty() {
            s += &format!(" — failing: {}", failed.join(", "));
        }
        s += "\n\n| criterion | result | detail |\n|---|---|---|\n";
        for c in &self.criteria {
            let r = match c.ok {
                Some(true) => "ok",
                Some(false) => "**FAIL**",
                None => "not evaluated",
            };
            s += &format!(
                "| `{}` | {r} | {} |\n",
                c.name,
                c.detail.replace('|', "\\|")
            );
        }
        s
    }
}

/// Whether a run of the scene at `path` with `sets` completes with every switch
/// reached; its verdict line.
fn schedule(
    path: &std::path::Path,
    sets: &[String],
    cache: &crate::scene::TableCache,
) -> Result<(bool, String)> {
    let s = run_summary_cached(path, sets, cache)?;
    // With the contact load the middle lock must self-lock in a valve event (the end
    // locks' cam is pressed onto its stop: `MechanismReport::self_locked`).
    let middle = s.mechanism.as_ref().and_then(|m| m.self_locked("middle"));
    if middle == Some(false) {
        return Ok((
            false,
            format!(
                "{}; the middle lock never self-locked through a valve event (held by friction or the hydraulics alone)",
                s.verdict.text
            ),
        ));
    }
    Ok((s.verdict.pass, s.verdict.text))
}

/// Validates `profile` (read from `profile_path`) with `params` (the check's geometry),
/// and with a scene at `scene_path` runs the switching and tolerance criteria
/// (`samples` Monte Carlo samples under `seed`, on `threads` threads).
pub fn validate(
    profile: &Profile,
    profile_path: &std::path::Path,
    params: &CheckParams,
    scene_path: Option<&std::path::Path>,
    samples: usize,
    seed: u64,
    threads: usize,
) -> Result<ValidateReport> {
    let result = check(&profile.name, &profile.outline, params).map_err(Error::from)?;
    let report = result.report.clone();
    let mut criteria: Vec<Criterion> = report
        .checks
        .iter()
        .map(|c| Criterion {
            name: format!("geometry.{}", c.name),
            ok: Some(c.ok),
            detail: format!(
                "{} (limit {})",
                c.value.map_or("none".to_string(), |v| format!("{v:.4}")),
                crate::record::cell(c.limit)
            ),
        })
        .collect();
    let geometry_ok = report.valid;
    let Some(scene_path) = scene_path else {
        criteria.push(Criterion {
            name: "switching".into(),
            ok: None,
            detail: "no --scene: the switching and tolerance criteria need a mechanism".into(),
        });
        return Ok(ValidateReport {
            profile: profile.name.clone(),
            scene: None,
            pass: false,
            criteria,
            check: report,
        });
    };
    let abs = std::fs::canonicalize(profile_path).unwrap_or_else(|_| profile_path.to_path_buf());
    let base = vec![format!(
        "sprag_profile={}",
        serde_json::Value::String(abs.to_string_lossy().into_owned())
    )];
    if !geometry_ok {
        for name in ["switching", "tolerance"] {
            criteria.push(Criterion {
                name: name.into(),
                ok: None,
                detail: "not run: the profile fails the geometry (a run of it is refused)".into(),
            });
        }
        return Ok(ValidateReport {
            profile: profile.name.clone(),
            scene: Some(scene_path.display().to_string()),
            pass: false,
            criteria,
            check: report,
        });
    }
    let cache = crate::scene::TableCache::default();
    let scene = load_scene_cached(scene_path, &base, &cache)?;
    // The scene's supply as written (its key's value, not the Pa inside).
    let supply = scene.value["hydraulics"]["supply_pressure_mpa_g"]
        .as_f64()
        .unwrap_or(scene.setup.circuit.supply_pressure_pa * 1e-6);
    let mut pressures = vec![supply];
    if supply > MIN_SUPPLY_MPA_G + 1e-9 {
        pressures.push(MIN_SUPPLY_MPA_G);
    }
    // The switching runs at each pressure and the tolerance samples, all on the threads
    // at once (the pressures' runs first, so that a short study is not left waiting on
    // them); the criteria keep that order.
    let draws = (samples > 0)
        .then(|| crate::tolerance::study_draws(&scene))
        .transpose()?;
    let jobs = match &draws {
        Some(d) => SweepSpec {
            axes: Vec::new(),
            samples,
            seed,
            dists: d.dists.clone(),
        }
        .jobs()?,
        None => Vec::new(),
    };
    let mut runs: Vec<Vec<String>> = pressures
        .iter()
        .map(|p| {
            let mut sets = base.clone();
            sets.push(format!("hydraulics.supply_pressure_mpa_g={p}"));
            sets
        })
        .collect();
    if let Some(d) = &draws {
        runs.extend(jobs.iter().map(|job| {
            let mut sets = base.clone();
            sets.extend(d.sets.iter().cloned());
            sets.extend(crate::tolerance::sample_sets(job));
            sets
        }));
    }
    // One result per run, in the runs' order: the pressures', then the samples'.
    let mut results =
        crate::study::parallel_map(&runs, threads, |sets| schedule(scene_path, sets, &cache));
    let sample_results = results.split_off(pressures.len());
    for (p, r) in pressures.iter().zip(results) {
        let (ok, text) = r?;
        criteria.push(Criterion {
            name: format!("switching.{}_mpa_g", crate::record::cell(*p)),
            ok: Some(ok),
            detail: text,
        });
    }
    if let Some(draws) = &draws {
        let varied = draws.dists.len();
        let mut failed = Vec::new();
        for (job, r) in jobs.iter().zip(sample_results) {
            let r = match r {
                Err(e) if e.is_bad_input() => (false, e.to_string()),
                other => other?,
            };
            if !r.0 {
                failed.push(format!(
                    "sample {} ({}): {}",
                    job.index,
                    job.sets().join(", "),
                    r.1
                ));
            }
        }
        criteria.push(Criterion {
            name: "tolerance".into(),
            ok: Some(failed.is_empty()),
            detail: if failed.is_empty() {
                format!(
                    "{samples} of {samples} samples switch ({varied} parameters varied as in `vvl tolerance`: clearances ±{:.0} %, supply ±{:.0} %, friction ±{:.0} % at 1σ, oil ±{TEMPERATURE_HALF_RANGE_C} °C, the profile's facets and form error)",
                    CLEARANCE_SD * 100.0,
                    SUPPLY_SD * 100.0,
                    FRICTION_SD * 100.0
                )
            } else {
                format!("{} of {samples} samples fail: {}", failed.len(), failed.join("; "))
            },
        });
    }
    let pass = criteria.iter().all(|c| c.ok != Some(false));
    Ok(ValidateReport {
        profile: profile.name.clone(),
        scene: Some(scene_path.display().to_string()),
        pass,
        criteria,
        check: report,
    })
}
