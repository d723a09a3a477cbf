//! Tolerance studies (`vvl tolerance`): Monte Carlo over what manufacturing and
//! operation vary, with percentiles of every response and lock margin, the fraction of
//! samples that fail each criterion, and the parameters most correlated with failure.
//!
//! **Varied** (each a scene key, drawn by [`crate::sweep`]'s seeded draws): both
//! leakage clearances (independent, normal, σ = [`CLEARANCE_SD`] of the scene's value),
//! the supply pressure (normal, σ = [`SUPPLY_SD`]), the oil temperature (uniform ±
//! [`TEMPERATURE_HALF_RANGE_C`] °C) and every friction coefficient of the mechanism
//! (normal, σ = [`FRICTION_SD`] of its value, at least 0), and for a sprag profile in
//! the facet form each facet's distance (normal, σ = [`FACET_DISTANCE_SD_MM`]) and
//! normal angle (σ = [`FACET_ANGLE_SD_DEG`]) through the scene's
//! `sprag_profile.facets.<j>.…` keys; for any JSON profile (vertices or facets) its
//! form error (the profile's `form_error` harmonics, `crate::scene::profile`): the
//! cosine and sine coefficient of each harmonic the profile states (normal about its
//! value), or, when it states none, of an ovality (2 lobes) and a tri-lobing (3 lobes)
//! about zero, each with σ = [`FORM_ERROR_SD_MM`]. Every mean is the value the scene
//! runs: a profile key is read from the profile file with the scene's and `--set`'s
//! `sprag_profile.…` overrides applied ([`crate::scene::scene_profile_value`]). The
//! same draws make `vvl validate`'s tolerance criterion ([`study_draws`]). **Not
//! varied** (a simplification, stated): the form of a CSV outline (a CSV has no keys to
//! vary).
//!
//! **Figures**: percentiles p1, p50, p99 (linear between order statistics) of each
//! switch's response (over the samples where it arrived), of the smallest lock margin
//! held in a valve event and of each lock's (over the samples where it held one); the
//! fraction of samples failing each switch (not reached), the middle lock
//! (`lock_middle_held`: the swing reached it, but in none of its valve events there was
//! the cam self-locked on every row — held by friction or the hydraulics alone,
//! [`crate::coupling::MechanismReport::self_locked`]), the verdict, and any of these
//! (`failure`); Pearson's correlation of each varied parameter with the failure (0/1,
//! when some fail) and with each response. **Only the middle lock is a run criterion**:
//! at the high and low locks the actuator, pressurised towards that end, presses the
//! cam onto its end stop, so a facet whose flush angle a tolerance puts inside the swing
//! touches the retainer at one edge there — in a 1 000-sample study of the reference
//! (every-switch, seed 1) the high lock never locked in the run in 59 % of the samples
//! and the low lock in 75 %, the cam at its stop, the lift held — while it would lock a
//! few hundredths of a degree away; whether each sample's profile locks there is the profile check's
//! question, which every sample passes before it runs. Their margins, where they
//! locked, are figures.

use serde::Serialize;

use crate::error::Result;
use crate::run::run_summary;
use crate::scene::load_scene;
use crate::sweep::{Dist, SweepSpec};

/// Standard deviation of each form-error coefficient (mm): ground cam profiles are held
/// to a form tolerance of about ±5 µm, and with 2 µm per coefficient a harmonic's
/// amplitude `√(a² + b²)` (Rayleigh) exceeds 6 µm in 1 % of the samples.
pub const FORM_ERROR_SD_MM: f64 = 0.002;
/// The harmonics (lobes) varied when the profile states no form error of its own.
pub const FORM_ERROR_LOBES: [u32; 2] = [2, 3];

/// Spacing of the commands in the nominal run that sizes the every-switch schedule
/// (s): the reference schedule's.
pub const NOMINAL_SPACING_S: f64 = 1.2;
/// Time of the first command of the every-switch schedule (s), as in the reference.
pub const FIRST_COMMAND_S: f64 = 0.1;
/// Each switch of the every-switch schedule gets this many times its nominal response.
pub const WINDOW_FACTOR: f64 = 2.0;
/// Shortest window of a switch in the every-switch schedule (s).
pub const MIN_WINDOW_S: f64 = 0.3;
/// The windows are rounded up to a multiple of this (s).
pub const WINDOW_ROUNDING_S: f64 = 0.05;

/// The order of modes that makes every kind of switch once from `initial`: from low,
/// low → middle → high → middle → low → high → low (all six ordered pairs of the three
/// locks).
pub fn every_switch_modes(initial: &str) -> Option<[&'static str; 6]> {
    match initial {
        "low" => Some(["middle", "high", "middle", "low", "high", "low"]),
        "middle" => Some(["high", "middle", "low", "high", "low", "middle"]),
        "high" => Some(["middle", "low", "high", "low", "middle", "high"]),
        _ => None,
    }
}

/// A schedule that holds every kind of switch once and is as short as the mechanism
/// allows, for studies that run a scene many times: the six switches of
/// [`every_switch_modes`] from the scene's initial mode, first run once
/// [`NOMINAL_SPACING_S`] apart at the scene's (and `sets`') values, then each given
/// [`WINDOW_FACTOR`] × its nominal response (at least [`MIN_WINDOW_S`], rounded up to
/// [`WINDOW_ROUNDING_S`]) before the next command, and each command (and the end)
/// advanced to where the switch before has held its lock through a valve event
/// (`control.advance_when_held`, [`crate::coupling::CommandClock`]). Returns the
/// overrides (`control.schedule`, `control.advance_when_held`, `sim.t_end_s`) that set
/// it. A sample slower than twice the nominal response does not reach that lock before
/// the next command: it counts as a failing switch, as a switch beyond the scene's own
/// spacing would; a sample that arrives spends no simulated time in a lock it already
/// holds.
pub fn every_switch_schedule(path: &std::path::Path, sets: &[String]) -> Result<Vec<String>> {
    let base = load_scene(path, sets)?;
    let initial = base.value["control"]["initial_mode"]
        .as_str()
        .unwrap_or("low")
        .to_string();
    let modes = every_switch_modes(&initial).ok_or_else(|| {
        crate::Error::Param(format!(
            "the every-switch schedule needs an initial mode low, middle or high, not {initial:?}"
        ))
    })?;
    let schedule = |times: &[f64]| -> Vec<String> {
        let list: Vec<serde_json::Value> = modes
            .iter()
            .zip(times)
            .map(|(m, t)| serde_json::json!({"t_s": t, "mode": m}))
            .collect();
        vec![
            format!("control.schedule={}", serde_json::Value::Array(list)),
            format!("sim.t_end_s={}", times[6]),
        ]
    };
    // The nominal run sizes the windows on the fixed spacing, whatever the scene says.
    let fixed = "control.advance_when_held=false".to_string();
    let round = |t: f64| (t * 1e6).round() / 1e6;
    let nominal: Vec<f64> = (0..=6)
        .map(|k| round(FIRST_COMMAND_S + NOMINAL_SPACING_S * k as f64))
        .collect();
    let mut all = sets.to_vec();
    all.extend(schedule(&nominal));
    all.push(fixed);
    let summary = run_summary(path, &all)?;
    let mut times = vec![FIRST_COMMAND_S];
    for (k, w) in summary.switches.iter().enumerate().take(6) {
        let r = w.response_s.filter(|_| w.reached).ok_or_else(|| {
            crate::Error::Param(format!(
                "the every-switch schedule: the nominal run does not reach {} → {} within {NOMINAL_SPACING_S} s; run the study on the scene's own schedule",
                w.from, w.to
            ))
        })?;
        let window = ((WINDOW_FACTOR * r).max(MIN_WINDOW_S) / WINDOW_ROUNDING_S - 1e-9).ceil()
            * WINDOW_ROUNDING_S;
        times.push(round(times[k] + window));
    }
    if times.len() != 7 {
        return Err(crate::Error::Param(format!(
            "the every-switch schedule: the nominal run made {} switches of 6",
            times.len() - 1
        )));
    }
    let mut overrides = schedule(&times);
    overrides.push("control.advance_when_held=true".to_string());
    Ok(overrides)
}

/// Relative standard deviation of the clearances.
pub const CLEARANCE_SD: f64 = 0.05;
/// Relative standard deviation of the supply pressure.
pub const SUPPLY_SD: f64 = 0.05;
/// Half range of the oil temperature (°C).
pub const TEMPERATURE_HALF_RANGE_C: f64 = 10.0;
/// Relative standard deviation of the friction coefficients.
pub const FRICTION_SD: f64 = 0.2;
/// Standard deviation of a sprag facet's distance from the axis (mm): a ground facet
/// held to ±0.03 mm (3σ).
pub const FACET_DISTANCE_SD_MM: f64 = 0.01;
/// Standard deviation of a sprag facet's normal angle (deg): ±0.15° (3σ).
pub const FACET_ANGLE_SD_DEG: f64 = 0.05;

/// One sample's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Its index.
    pub index: usize,
    /// The varied values, in the order of [`ToleranceReport::parameters`].
    pub values: Vec<f64>,
    /// Whether the run's verdict passed.
    pub pass: bool,
    /// Each switch's response (s), None when not reached.
    pub responses: Vec<Option<f64>>,
    /// The smallest lock margin held through a valve event (mm), contact load.
    pub min_lock_margin_mm: Option<f64>,
    /// Per lock ([`LOCKS`]): the smallest margin (mm) over its valve events locked
    /// throughout; None without one.
    pub lock_margins_mm: [Option<f64>; 3],
    /// Whether the middle lock self-locked through a valve event
    /// ([`crate::coupling::MechanismReport::self_locked`]); None when no event was at it
    /// (table load, the lock not visited, or its switch not arrived).
    pub middle_lock_held: Option<bool>,
    /// The error of a refused or diverged sample.
    pub error: Option<String>,
}

/// The locks, in the order of [`Sample::lock_margins_mm`] and the report's lock figures.
pub const LOCKS: [&str; 3] = ["high", "middle", "low"];

impl Sample {
    /// Figure `k` of the report's percentiles: each switch's response, then the
    /// smallest held lock margin, then each lock's ([`LOCKS`]); None where it has none.
    pub fn figure(&self, k: usize) -> Option<f64> {
        let n = self.responses.len();
        match k {
            k if k < n => self.responses[k],
            k if k == n => self.min_lock_margin_mm,
            k => self.lock_margins_mm.get(k - n - 1).copied().flatten(),
        }
    }

    /// Whether the sample fails a criterion of the study: its verdict, or a middle lock
    /// that never self-locked through a valve event.
    pub fn fails(&self) -> bool {
        !self.pass || self.middle_lock_held == Some(false)
    }
}

/// Percentiles of a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Percentiles {
    /// The figure (`sw1_low_middle_response_s`, `min_lock_margin_mm`).
    pub name: String,
    /// Samples with a value.
    pub n: usize,
    /// 1st percentile.
    pub p1: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
}

/// A criterion's failures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failures {
    /// The criterion (`sw1_low_middle_reached`, `verdict`).
    pub name: String,
    /// Fraction of the samples that fail it.
    pub fraction: f64,
}

/// A parameter's correlation with a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Correlation {
    /// The parameter (scene key).
    pub parameter: String,
    /// The figure (`failure` or a response).
    pub with: String,
    /// Pearson's r (None when either side does not vary).
    pub r: Option<f64>,
}

/// The report of a tolerance study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToleranceReport {
    /// Samples run.
    pub samples: usize,
    /// The seed.
    pub seed: u64,
    /// The overrides every sample ran with (a study schedule's among them).
    pub sets: Vec<String>,
    /// The varied parameters (scene keys) with their distributions (text).
    pub parameters: Vec<(String, String)>,
    /// Percentiles of each figure.
    pub percentiles: Vec<Percentiles>,
    /// Failure fractions.
    pub failures: Vec<Failures>,
    /// Correlations, the largest |r| first within each figure.
    pub correlations: Vec<Correlation>,
    /// Every sample.
    pub runs: Vec<Sample>,
}

/// The `q`-quantile of sorted `v` (linear between order statistics).
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    Some(sorted[i] + (sorted[j] - sorted[i]) * f)
}

/// Pearson's correlation of paired values; None when either side is constant.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let (mx, my) = (
        x.iter().sum::<f64>() / n as f64,
        y.iter().sum::<f64>() / n as f64,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (dx, dy) = (x[k] - mx, y[k] - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The draws of what operation and the housing's manufacture vary, about `base`'s
/// values: both clearances (independent, normal, σ = [`CLEARANCE_SD`]), the supply
/// pressure (normal, σ = [`SUPPLY_SD`]) and the oil temperature (uniform ±
/// [`TEMPERATURE_HALF_RANGE_C`] °C). Part of [`study_draws`].
pub fn operating_dists(base: &crate::scene::Scene) -> Vec<(String, Dist)> {
    let h = &base.value["hydraulics"];
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let (ca, cr, p, t) = (
        num(&h["clearance_axial_um"]),
        num(&h["clearance_radial_um"]),
        num(&h["supply_pressure_mpa_g"]),
        num(&h["oil_temperature_c"]),
    );
    vec![
        (
            "hydraulics.clearance_axial_um".to_string(),
            Dist::Normal {
                mean: ca,
                sd: CLEARANCE_SD * ca,
            },
        ),
        (
            "hydraulics.clearance_radial_um".to_string(),
            Dist::Normal {
                mean: cr,
                sd: CLEARANCE_SD * cr,
            },
        ),
        (
            "hydraulics.supply_pressure_mpa_g".to_string(),
            Dist::Normal {
                mean: p,
                sd: SUPPLY_SD * p,
            },
        ),
        (
            "hydraulics.oil_temperature_c".to_string(),
            Dist::Uniform {
                lo: t - TEMPERATURE_HALF_RANGE_C,
                hi: t + TEMPERATURE_HALF_RANGE_C,
            },
        ),
    ]
}

/// What a tolerance study of `base` draws ([`study_draws`]).
#[derive(Debug, Clone)]
pub struct StudyDraws {
    /// The varied scene keys and their distributions, in the report's order.
    pub dists: Vec<(String, Dist)>,
    /// Overrides every sample adds before its draws (the default form-error
    /// harmonics, when the profile states none).
    pub sets: Vec<String>,
}

/// Everything a tolerance study of `base` varies (the module docs): the operating
/// conditions and clearances ([`operating_dists`]), every friction coefficient, the
/// facets of a facet-form profile and the form error of any JSON profile, about the
/// values `base` runs (its profile with its `sprag_profile.…` overrides). `vvl
/// tolerance` and `vvl validate`'s tolerance criterion draw these.
pub fn study_draws(base: &crate::scene::Scene) -> Result<StudyDraws> {
    let mut dists = operating_dists(base);
    if let Some(f) = base.value["mechanism"]["friction"].as_object() {
        for (k, v) in f {
            if let Some(mu) = v.as_f64().filter(|m| *m > 0.0) {
                dists.push((
                    format!("mechanism.friction.{k}"),
                    Dist::Normal {
                        mean: mu,
                        sd: FRICTION_SD * mu,
                    },
                ));
            }
        }
    }
    // The profile as the scene runs it (the file with the scene's and `--set`'s
    // `sprag_profile.…` overrides), in the file's own keys and units.
    let profile = crate::scene::scene_profile_value(base)?;
    // The sprag profile's facets (generator form): each distance and angle.
    if let Some(facets) = profile.as_ref().and_then(|v| v["facets"].as_array()) {
        for (j, f) in facets.iter().enumerate() {
            if let Some(d) = f["distance_mm"].as_f64() {
                dists.push((
                    format!("sprag_profile.facets.{j}.distance_mm"),
                    Dist::Normal {
                        mean: d,
                        sd: FACET_DISTANCE_SD_MM,
                    },
                ));
            }
            if let Some(a) = f["normal_deg"].as_f64() {
                dists.push((
                    format!("sprag_profile.facets.{j}.normal_deg"),
                    Dist::Normal {
                        mean: a,
                        sd: FACET_ANGLE_SD_DEG,
                    },
                ));
            }
        }
    }
    // The profile's form error (any JSON profile): its own harmonics, or an ovality and
    // a tri-lobing about zero, added to every run's overrides.
    let mut sets = Vec::new();
    if let Some(profile) = &profile {
        let num = |v: &serde_json::Value| v.as_f64().unwrap_or(0.0);
        // The mean (cos, sin) of each harmonic varied (mm), as the file gives them.
        let means: Vec<(f64, f64)> = match profile["form_error"].as_array() {
            Some(list) if !list.is_empty() => list
                .iter()
                .map(|h| (num(&h["cos_mm"]), num(&h["sin_mm"])))
                .collect(),
            _ => {
                let list: Vec<serde_json::Value> = FORM_ERROR_LOBES
                    .iter()
                    .map(|n| serde_json::json!({"lobes": n, "cos_mm": 0.0, "sin_mm": 0.0}))
                    .collect();
                sets.push(format!(
                    "sprag_profile.form_error={}",
                    serde_json::Value::Array(list)
                ));
                vec![(0.0, 0.0); FORM_ERROR_LOBES.len()]
            }
        };
        for (k, (a, b)) in means.iter().enumerate() {
            for (key, mean) in [("cos_mm", a), ("sin_mm", b)] {
                dists.push((
                    format!("sprag_profile.form_error.{k}.{key}"),
                    Dist::Normal {
                        mean: *mean,
                        sd: FORM_ERROR_SD_MM,
                    },
                ));
            }
        }
    }
    Ok(StudyDraws { dists, sets })
}

/// A drawn value as a run takes it: a friction coefficient drawn below zero is zero.
fn as_run(key: &str, x: f64) -> f64 {
    if key.starts_with("mechanism.friction.") {
        x.max(0.0)
    } else {
        x
    }
}

/// A sample's drawn values as its runs take them ([`as_run`]), in the draws' order.
fn sample_values(job: &crate::sweep::Job) -> Vec<f64> {
    job.values
        .iter()
        .map(|(k, v)| as_run(k, v.parse().unwrap_or(f64::NAN)))
        .collect()
}

/// A sample's overrides (`KEY=VALUE`): its drawn values, a friction coefficient drawn
/// below zero set to zero (as a run takes it); the others as drawn, in the draw's own
/// text.
pub fn sample_sets(job: &crate::sweep::Job) -> Vec<String> {
    job.values
        .iter()
        .map(|(k, v)| {
            let x: f64 = v.parse().unwrap_or(f64::NAN);
            if as_run(k, x) > x {
                format!("{k}=0")
            } else {
                format!("{k}={v}")
            }
        })
        .collect()
}

/// Runs the tolerance study of the scene at `path` (`sets` for every run).
pub fn tolerance(
    path: &std::path::Path,
    sets: &[String],
    samples: usize,
    seed: u64,
    threads: usize,
    done: &(dyn Fn(usize, usize) + Sync),
) -> Result<ToleranceReport> {
    let base = load_scene(path, sets)?;
    let switches: Vec<String> = crate::sweep::switch_names(&base);
    let draws = study_draws(&base)?;
    let dists = draws.dists;
    let mut sets = sets.to_vec();
    sets.extend(draws.sets);
    let sets = &sets[..];
    let parameters: Vec<(String, String)> = dists
        .iter()
        .map(|(k, d)| {
            let text = match d {
                Dist::Normal { mean, sd } => format!("normal({mean}, {sd:.4})"),
                Dist::Uniform { lo, hi } => format!("uniform({lo}, {hi})"),
            };
            (k.clone(), text)
        })
        .collect();
    let spec = SweepSpec {
        axes: Vec::new(),
        samples,
        seed,
        dists,
    };
    let jobs = spec.jobs()?;
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let cache = crate::scene::TableCache::default();
    let runs = crate::study::parallel_map(&jobs, threads, |job| -> Result<Sample> {
        // The drawn values as the run takes them (friction at least zero).
        let sets_job = sample_sets(job);
        let values = sample_values(job);
        let mut all = sets.to_vec();
        all.extend(sets_job);
        let mut s = Sample {
            index: job.index,
            values,
            pass: false,
            responses: vec![None; switches.len()],
            min_lock_margin_mm: None,
            lock_margins_mm: [None; 3],
            middle_lock_held: None,
            error: None,
        };
        match crate::run::run_summary_cached(path, &all, &cache) {
            Ok(sum) => {
                s.pass = sum.verdict.pass;
                s.error = sum.diagnosis.as_ref().map(ToString::to_string);
                for (k, w) in sum.switches.iter().enumerate().take(switches.len()) {
                    s.responses[k] = w.response_s.filter(|_| w.reached);
                }
                if let Some(m) = &sum.mechanism {
                    s.min_lock_margin_mm = m.min_held_lock_margin_mm();
                    s.lock_margins_mm = LOCKS.map(|l| m.min_held_lock_margin_mm_at(l));
                    s.middle_lock_held = m.self_locked("middle");
                }
            }
            Err(e) if e.is_bad_input() => s.error = Some(e.to_string()),
            Err(e) => return Err(e),
        }
        done(
            finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
            jobs.len(),
        );
        Ok(s)
    })
    .into_iter()
    .collect::<Result<Vec<_>>>()?;
    // Percentiles of each figure (`Sample::figure`'s order).
    let mut names: Vec<String> = switches.iter().map(|n| format!("{n}_response_s")).collect();
    names.push("min_lock_margin_mm".into());
    names.extend(LOCKS.iter().map(|l| format!("lock_{l}_margin_mm")));
    let percentiles = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mut s: Vec<f64> = runs.iter().filter_map(|r| r.figure(k)).collect();
            s.sort_by(f64::total_cmp);
            Percentiles {
                name: name.clone(),
                n: s.len(),
                p1: quantile(&s, 0.01),
                p50: quantile(&s, 0.5),
                p99: quantile(&s, 0.99),
            }
        })
        .collect();
    let n = runs.len().max(1) as f64;
    let mut failures: Vec<Failures> = switches
        .iter()
        .enumerate()
        .map(|(k, name)| Failures {
            name: format!("{name}_reached"),
            fraction: runs.iter().filter(|r| r.responses[k].is_none()).count() as f64 / n,
        })
        .collect();
    failures.push(Failures {
        name: "lock_middle_held".into(),
        fraction: runs
            .iter()
            .filter(|r| r.middle_lock_held == Some(false))
            .count() as f64
            / n,
    });
    failures.push(Failures {
        name: "verdict".into(),
        fraction: runs.iter().filter(|r| !r.pass).count() as f64 / n,
    });
    failures.push(Failures {
        name: "failure".into(),
        fraction: runs.iter().filter(|r| r.fails()).count() as f64 / n,
    });
    // Correlations: with failure, and with each response.
    let mut correlations = Vec::new();
    let fail: Vec<f64> = runs
        .iter()
        .map(|r| f64::from(u8::from(r.fails())))
        .collect();
    let mut block = |with: &str, y: &[f64], rows: &[usize]| {
        let mut c: Vec<Correlation> = parameters
            .iter()
            .enumerate()
            .map(|(j, (key, _))| {
                let x: Vec<f64> = rows.iter().map(|&i| runs[i].values[j]).collect();
                Correlation {
                    parameter: key.clone(),
                    with: with.into(),
                    r: pearson(&x, y),
                }
            })
            .collect();
        c.sort_by(|a, b| {
            b.r.map_or(0.0, f64::abs)
                .total_cmp(&a.r.map_or(0.0, f64::abs))
        });
        correlations.extend(c);
    };
    let all: Vec<usize> = (0..runs.len()).collect();
    block("failure", &fail, &all);
    for (k, name) in switches.iter().enumerate() {
        let rows: Vec<usize> = (0..runs.len())
            .filter(|&i| runs[i].responses[k].is_some())
            .collect();
        let y: Vec<f64> = rows.iter().filter_map(|&i| runs[i].responses[k]).collect();
        block(&format!("{name}_response_s"), &y, &rows);
    }
    Ok(ToleranceReport {
        samples,
        sets: sets.to_vec(),
        seed,
        parameters,
        percentiles,
        failures,
        correlations,
        runs,
    })
}
