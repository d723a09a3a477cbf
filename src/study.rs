//! Studies: many runs of one scene, each with its own overrides, spread over threads,
//! their single steps collected in a fixed order whatever the number of threads.
//!
//! A run is [`run_scene`] of the scene loaded with the study's base overrides plus the
//! job's own; a job whose overrides make the scene invalid (or whose run refuses its
//! input) is an [`Outcome::Invalid`] row with the error, not a failed study. Only a
//! system error (a file that cannot be read half way) stops the study.
//!
//! A single step is a switch between neighbouring lock positions (low ↔ middle ↔ high);
//! its response is the time from the command to the sprag cam's arrival at the lock
//! ([`crate::coupling::SwitchReport`]), `None` when it did not arrive before the next command
//! or the end of the run.

use serde::Serialize;

use crate::coupling::Summary;
use crate::error::Result;
use crate::run::{run_scene, summarise_scene};
use crate::scene::{TableCache, load_scene_cached};

/// One single step of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepResult {
    /// From → to (`low → middle`).
    pub switch: String,
    /// Response (s), None when not reached (or not started).
    pub response_s: Option<f64>,
    /// Whether the step started from its lock: false when the switch before it did not
    /// arrive, so the sprag cam set off from wherever it had got to (its response is
    /// then not a response of this step, and is left out).
    pub started: bool,
}

/// What one run gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Outcome {
    /// The scene was not valid with the change (the error).
    Invalid(String),
    /// The run's single steps, and its diagnosis if it stopped early (steps after the
    /// stop are not reached).
    Steps {
        /// The single steps in command order.
        steps: Vec<StepResult>,
        /// The divergence diagnosis, if the run stopped.
        diverged: Option<String>,
    },
}

impl Outcome {
    /// Whether every single step reached its lock (false for an invalid scene).
    pub fn all_reached(&self) -> bool {
        self.steps()
            .is_some_and(|s| s.iter().all(|w| w.response_s.is_some()))
    }

    /// The single steps (None for an invalid scene).
    pub fn steps(&self) -> Option<&[StepResult]> {
        match self {
            Outcome::Invalid(_) => None,
            Outcome::Steps { steps, .. } => Some(steps),
        }
    }

    /// The response of the step `switch` (`"low → middle"`): None if the scene was
    /// invalid, the step is not in the run or was not reached.
    pub fn response(&self, switch: &str) -> Option<f64> {
        self.steps()?
            .iter()
            .find(|w| w.switch == switch)
            .and_then(|w| w.response_s)
    }
}

/// The single steps of a run's summary, in command order.
pub fn single_steps(summary: &Summary) -> Vec<StepResult> {
    let rank = |m: &str| match m {
        "high" => 0i32,
        "middle" => 1,
        _ => 2,
    };
    let mut out = Vec::new();
    let mut previous_arrived = true;
    for w in &summary.switches {
        if (rank(w.from) - rank(w.to)).abs() == 1 {
            out.push(StepResult {
                switch: format!("{} → {}", w.from, w.to),
                response_s: w.response_s.filter(|_| w.reached && previous_arrived),
                started: previous_arrived,
            });
        }
        previous_arrived = w.reached;
    }
    out
}

/// Runs the scene at `path` with `sets` plus `extra` and returns its single steps; the
/// table load's lock cycles from `cache` when an earlier run of the study had them.
pub fn outcome(
    path: &std::path::Path,
    sets: &[String],
    extra: &[String],
    cache: &TableCache,
) -> Result<Outcome> {
    let mut all = sets.to_vec();
    all.extend_from_slice(extra);
    let scene = match load_scene_cached(path, &all, cache) {
        Ok(s) => s,
        Err(e) if e.is_bad_input() => return Ok(Outcome::Invalid(e.to_string())),
        Err(e) => return Err(e),
    };
    let out = match run_scene(&scene, &mut |_| true) {
        Ok(o) => o,
        Err(e) if e.is_bad_input() => return Ok(Outcome::Invalid(e.to_string())),
        Err(e) => return Err(e),
    };
    let diverged = out.divergence.as_ref().map(|d| {
        format!(
            "diverged at {:.4} s: {} of {}: {}",
            d.t_s, d.quantity, d.location, d.detail
        )
    });
    Ok(Outcome::Steps {
        steps: single_steps(&summarise_scene(&scene, &out)),
        diverged,
    })
}

/// Runs every job (its overrides after `sets`) on `threads` threads; the outcomes in
/// job order. `done` is called after each job with the number finished so far.
pub fn run_jobs(
    path: &std::path::Path,
    sets: &[String],
    jobs: &[Vec<String>],
    threads: usize,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Outcome>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let finished = AtomicUsize::new(0);
    let cache = TableCache::default();
    parallel_map(jobs, threads, |job| {
        let r = outcome(path, sets, job, &cache);
        done(finished.fetch_add(1, Ordering::Relaxed) + 1);
        r
    })
    .into_iter()
    .collect()
}

/// `f` of every item on `threads` threads, the results in the items' order (each item
/// taken by the next free thread, so the order of the work varies but not the result).
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(k) else { break };
                    let r = f(item);
                    if let Ok(mut slot) = slots[k].lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|s| {
            s.into_inner()
                .ok()
                .flatten()
                .expect("every item was taken by a thread")
        })
        .collect()
}

/// The machine's cores (1 if unknown): the default number of threads of a study.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}
