//! The scene's `load` section: the load model, and the step of the arm table x(θ) of
//! the table load model ([`TableLoad`], whose force comes from the mechanism's lock
//! cycles).
//!
//! ```json
//! "load": {"model": "contact", "arm_step_deg": 0.05}
//! ```

use std::sync::Arc;

use serde::Deserialize;

use super::validate::Validator;
use crate::coupling::{Crank, LoadModel, TableLoad};
use crate::error::{Error, Result};
use crate::geometry::{CheckResult, Outline, SupportMap};
use crate::hydraulics::RotorDynamics;
use crate::mechanism::{LockCycle, MechanismSetup, Pair, lock_cycle};

#[derive(Debug, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLoad {
    pub model: LoadModel,
    arm_step_deg: f64,
}

/// The step of the arm table (rad): the check samples x(θ) at it.
pub(super) fn arm_step(v: &Validator, l: &RawLoad) -> Result<f64> {
    Ok(v.range("load.arm_step_deg", l.arm_step_deg, 1e-4, 1.0)?
        .to_radians())
}

/// What the table load is built from.
pub(super) struct TableInputs<'a> {
    /// The scene file (for errors).
    pub file: &'a std::path::Path,
    /// The mechanism.
    pub mech: &'a MechanismSetup,
    /// The sprag cam's outline and support map.
    pub sprag: &'a Outline,
    /// Its support map.
    pub map: &'a Arc<SupportMap>,
    /// The rotor (inertia for the lock cycles' bodies, the friction smoothing).
    pub rotor: &'a RotorDynamics,
    /// The engine.
    pub crank: Crank,
    /// The lock angles of high, middle and low (rad).
    pub targets: [f64; 3],
}

/// Sprag angles between two neighbouring locks at which a cycle of the valve train is
/// taken besides the locks themselves: the load depends on the pivot position, and
/// between the locks' positions it is far from linear (the lift is).
pub const CYCLES_BETWEEN_LOCKS: usize = 3;

/// The sprag angles of the table load's cycles: the locks, and
/// [`CYCLES_BETWEEN_LOCKS`] evenly spaced ones between each pair of neighbours.
fn cycle_angles(targets: [f64; 3]) -> Vec<f64> {
    let mut angles = vec![targets[0]];
    for w in targets.windows(2) {
        let n = CYCLES_BETWEEN_LOCKS + 1;
        angles.extend((1..=n).map(|k| w[0] + (w[1] - w[0]) * k as f64 / n as f64));
    }
    angles
}

/// What a table load's lock cycles are a function of (everything [`lock_cycle`] reads).
#[derive(Debug, Clone, PartialEq)]
struct CycleInputs {
    mech: MechanismSetup,
    sprag: Outline,
    rotor: RotorDynamics,
    crank: Crank,
    targets: [f64; 3],
}

/// Lock cycles computed before, for the runs of one study: a table-load run spends most
/// of its start-up in them (9 cycles of the rapier mechanism, 0.14–0.24 s of a 0.5 s
/// run), and runs that vary only the hydraulics, the schedule or the simulation keys
/// have the same ones. An entry is reused only when every input of [`lock_cycle`] is
/// equal (the mechanism's setup, the sprag outline, the rotor, the engine and the lock
/// angles, compared exactly), so a scene loaded with the cache is bit for bit the scene
/// loaded without it, whatever the threads or their order. Holds the last
/// [`TABLE_CACHE_ENTRIES`]; no global state: a study makes one and passes it.
#[derive(Debug, Default)]
pub struct TableCache {
    entries: std::sync::Mutex<std::collections::VecDeque<(CycleInputs, Arc<Vec<LockCycle>>)>>,
}

/// Most sets of lock cycles a [`TableCache`] keeps (a sensitivity study's distinct
/// mechanisms come one after the other, so a few suffice).
pub const TABLE_CACHE_ENTRIES: usize = 8;

impl TableCache {
    /// How many sets of lock cycles it holds.
    pub fn len(&self) -> usize {
        self.entries.lock().map_or(0, |e| e.len())
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn get(&self, key: &CycleInputs) -> Option<Arc<Vec<LockCycle>>> {
        let entries = self.entries.lock().ok()?;
        entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
    }

    fn put(&self, key: CycleInputs, cycles: Arc<Vec<LockCycle>>) {
        if let Ok(mut entries) = self.entries.lock() {
            if entries.iter().any(|(k, _)| *k == key) {
                return;
            }
            if entries.len() >= TABLE_CACHE_ENTRIES {
                entries.pop_front();
            }
            entries.push_back((key, cycles));
        }
    }
}

/// The lock cycles at the [`cycle_angles`], sorted by retainer position.
fn lock_cycles(cx: &TableInputs) -> Result<Vec<LockCycle>> {
    let mut locks = Vec::new();
    for theta in cycle_angles(cx.targets) {
        let cycle = lock_cycle(
            cx.mech,
            cx.sprag,
            cx.map,
            cx.rotor,
            theta,
            cx.crank.speed,
            cx.crank.start,
        )
        .map_err(|e| Error::input(cx.file, e.scene_key(), e.to_string()))?;
        locks.push(cycle);
    }
    locks.sort_by(|a, b| a.retainer_h.total_cmp(&b.retainer_h));
    Ok(locks)
}

/// The table load: one cycle of the mechanism at each of the [`cycle_angles`] (sorted
/// by retainer position; from `cache` when it has them), the arm and pivot tables of
/// the check `chk`.
pub(super) fn table_load(
    cx: &TableInputs,
    chk: &CheckResult,
    cache: Option<&TableCache>,
) -> Result<TableLoad> {
    let locks = match cache {
        None => lock_cycles(cx)?,
        Some(cache) => {
            let key = CycleInputs {
                mech: cx.mech.clone(),
                sprag: cx.sprag.clone(),
                rotor: *cx.rotor,
                crank: cx.crank,
                targets: cx.targets,
            };
            match cache.get(&key) {
                Some(cycles) => cycles.as_ref().clone(),
                None => {
                    let cycles = lock_cycles(cx)?;
                    cache.put(key, Arc::new(cycles.clone()));
                    cycles
                }
            }
        }
    };
    let (table_start, table_step, arm_m, pivot_m) = TableLoad::arm_table(chk);
    Ok(TableLoad {
        crank: cx.crank,
        locks,
        friction: cx.mech.friction[Pair::RetainerSprag],
        friction_speed: cx.rotor.coulomb_speed_rad_s,
        table_start,
        table_step,
        arm_m,
        pivot_m,
    })
}
