//! The mechanism's part of the run summary (contact load model): per valve
//! event the peak lift, the lock margin held, the peak sprag load; valve separations;
//! the solver audit of the load torque.
//!
//! A valve event is a run of output rows with the valve more than
//! [`VALVE_OPEN_M`] off its seat. Its *level* is the analytic peak lift of the
//! lobe → lever → tappet chain with the pivot where the commanded lock puts it
//! ([`crate::mechanism::MechanismSetup::level_lift`]); `lift_error_percent` compares the
//! event's measured peak with it.
//!
//! The audit compares the three load-torque estimates over the valve-open rows on which
//! the sprag cam is not locked and not about to be (within three patch tolerances of a
//! lock facet lying flush), i.e. touches the retainer at one point of a flank: there the
//! torque is determined by the contact geometry. On a flush lock facet the contact is
//! statically indeterminate (two solver points at the facet ends share the force in
//! whatever way the solver converged to; the end stop or the hydraulics take the rest),
//! so neither the contact torque nor `F·x(θ)` is a measurement there. Relative RMS:
//! `rms(T_contact − T_geometric) / rms(T_geometric)` over those rows, and the same for
//! the power balance against the contact torque over the rows where the sprag cam turned
//! enough for it to be defined (both as work over the turn of the row,
//! [`crate::mechanism::LoadAudit::contact_over_turn`]).

use serde::Serialize;

use super::run::{EventKind, RunOutput, RunSetup, Sample, VALVE_OPEN_M};
use crate::geometry::SupportMap;
use crate::mechanism::{MechanismRow, MechanismSetup, Pair};

/// One valve-open event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValveEvent {
    /// Valve leaves its seat (s).
    pub t_open_s: f64,
    /// Valve back on its seat (s; the end of the run if it is still open).
    pub t_close_s: f64,
    /// Commanded mode at the opening.
    pub mode: &'static str,
    /// Swing angle at the opening (deg).
    pub swing_at_open_deg: f64,
    /// Swing angle at the closing (deg).
    pub swing_at_close_deg: f64,
    /// Peak valve lift (mm).
    pub peak_lift_mm: f64,
    /// Analytic lift level of the commanded lock (mm).
    pub level_mm: f64,
    /// (peak − level)/level (%).
    pub lift_error_percent: f64,
    /// Whether the swing angle stayed within the response band of the commanded lock
    /// through the event (the lift then must hold its level).
    pub at_lock: bool,
    /// Whether the sprag cam was locked (flush, foot inside) on every row of the event.
    pub locked_throughout: bool,
    /// Smallest self-lock margin over the event (mm; negative: foot outside the patch).
    pub min_lock_margin_mm: Option<f64>,
    /// Peak normal force between retainer and sprag cam (N).
    pub peak_sprag_load_n: f64,
    /// Peak contact load torque on the sprag cam (N·m, by magnitude, signed).
    pub peak_sprag_torque_nm: f64,
    /// Work done by the contact on the sprag cam over the event's rows on a flank,
    /// `Σ T Δθ` (mJ; on a lock facet the torque is indeterminate, see the module docs).
    pub work_on_cam_mj: f64,
    /// Work done by the contact on the retainer over the event, `−Σ F_n Δh` (mJ): the
    /// power balance says it equals the work on the cam.
    pub work_on_retainer_mj: f64,
}

/// The solver audit of the load torque.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadAuditReport {
    /// Valve-open rows with the sprag cam on a flank (compared).
    pub rows: usize,
    /// rms(contact − geometric)/rms(geometric) over those rows (%), the normal part of
    /// the contact torque (friction taken out: the geometry sees only the normal force).
    pub contact_vs_geometric_rms_percent: Option<f64>,
    /// Rows of those where the power balance is defined.
    pub power_rows: usize,
    /// rms(power − contact)/rms(contact) over those rows (%), row by row: within a row
    /// of 0.25 ms the compliant contact's compression changes with the force, which the
    /// retainer's motion counts as work.
    pub power_vs_contact_rms_percent: Option<f64>,
    /// Over the valve events: rms(W_retainer − W_cam)/rms(W_cam) of the events' works
    /// (%); over a whole event the contact's compression comes and goes.
    pub power_balance_events_rms_percent: Option<f64>,
}

/// One value per lock, named by the lift it holds (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiftLevels {
    /// The high lock (the swing's start).
    pub high: f64,
    /// The middle lock.
    pub middle: f64,
    /// The low lock (the swing's end).
    pub low: f64,
}

/// The mechanism report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechanismReport {
    /// Every valve event.
    pub valve_events: Vec<ValveEvent>,
    /// Valve separations (steps with the valve off its seat touching nothing).
    pub valve_separations: usize,
    /// Load torque audit.
    pub load_audit: LoadAuditReport,
    /// Deepest penetration per contact pair over the run (µm).
    pub peak_penetration_um: std::collections::BTreeMap<&'static str, f64>,
    /// Lift levels of the high, middle and low locks (mm, analytic).
    pub levels_mm: LiftLevels,
}

impl MechanismReport {
    /// The smallest lock margin held through a valve event (mm): over the events the
    /// sprag cam stayed locked throughout; None without one.
    pub fn min_held_lock_margin_mm(&self) -> Option<f64> {
        self.valve_events
            .iter()
            .filter(|e| e.locked_throughout)
            .filter_map(|e| e.min_lock_margin_mm)
            .reduce(f64::min)
    }

    /// Whether the lock of `mode` (`high`, `middle`, `low`) self-locked through a valve
    /// event: one of its events at the lock (within the response band throughout) was
    /// locked on every row. None when no event of the mode was at the lock (the lock not
    /// visited, or its switch not arrived: the switches' figures count that). At the
    /// middle lock this is the lock's test; at an end lock the actuator, pressurised
    /// towards that end in that mode, presses the cam onto its stop, so a facet whose
    /// flush angle lies a tolerance inside the swing touches the retainer at one edge
    /// there and is not locked in the run although it would lock a few hundredths of a
    /// degree away — whether it does is the profile check's question.
    pub fn self_locked(&self, mode: &str) -> Option<bool> {
        let mut at = self
            .valve_events
            .iter()
            .filter(|e| e.mode == mode && e.at_lock)
            .peekable();
        at.peek()?;
        Some(at.any(|e| e.locked_throughout))
    }

    /// The smallest lock margin (mm) over the valve events of `mode` locked throughout;
    /// None without one.
    pub fn min_held_lock_margin_mm_at(&self, mode: &str) -> Option<f64> {
        self.valve_events
            .iter()
            .filter(|e| e.mode == mode && e.locked_throughout)
            .filter_map(|e| e.min_lock_margin_mm)
            .reduce(f64::min)
    }

    /// The largest retainer load on the sprag cam over the valve events (N).
    pub fn peak_sprag_load_n(&self) -> Option<f64> {
        self.valve_events
            .iter()
            .map(|e| e.peak_sprag_load_n)
            .reduce(f64::max)
    }
}

/// Touching the retainer at one point of a flank: not locked, and not within three
/// patch tolerances of lying flush on a lock facet (there the compliant contact already
/// bears on both ends of the facet while the geometry still sees its corner: the
/// sprag cam landing on a lock within a row).
fn on_flank(f: &MechanismRow, map: &SupportMap, mech: &MechanismSetup) -> bool {
    let near_facet = map
        .flush_edge(
            mech.shift - f.reading.theta,
            NEAR_FACET_PATCH_TOLERANCES * mech.patch_tol,
        )
        .is_some_and(|(_, lo, hi)| hi - lo >= mech.min_width);
    !near_facet && f.lock.as_ref().is_some_and(|l| !l.locked)
}

/// How many self-lock patch tolerances from lying flush on a lock facet a row still
/// counts as landing on it (left out of the audit).
pub const NEAR_FACET_PATCH_TOLERANCES: f64 = 3.0;

fn rms_rel(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.is_empty() {
        return None;
    }
    let num: f64 = pairs.iter().map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = pairs.iter().map(|(_, b)| b * b).sum();
    (den > 0.0).then(|| 100.0 * (num / den).sqrt())
}

/// Builds the report from a contact run (None for a table run); `map`: the sprag cam's
/// support map (the profile check's), `levels`: the lift levels of the high, middle and
/// low locks (m, the analytic levels of [`MechanismSetup::level_lift`]).
pub fn mechanism_report(
    setup: &RunSetup,
    mech: &MechanismSetup,
    map: &SupportMap,
    levels: [f64; 3],
    out: &RunOutput,
) -> Option<MechanismReport> {
    if out.rows.is_empty() {
        return None;
    }
    let rows: Vec<(&Sample, &MechanismRow)> = out.samples.iter().zip(&out.rows).collect();
    let mut events = Vec::new();
    let mut i = 0;
    while i < rows.len() {
        if rows[i].1.reading.valve_lift <= VALVE_OPEN_M {
            i += 1;
            continue;
        }
        let start = i;
        while i < rows.len() && rows[i].1.reading.valve_lift > VALVE_OPEN_M {
            i += 1;
        }
        let ev = &rows[start..i];
        let (s0, f0) = ev[0];
        let (s1, f1) = ev[ev.len() - 1];
        let peak = ev
            .iter()
            .map(|r| r.1.reading.valve_lift)
            .fold(0.0, f64::max);
        let level = levels[s0.mode.index()];
        let margins: Vec<f64> = ev
            .iter()
            .map(|r| r.1.lock.as_ref().map_or(f64::NEG_INFINITY, |l| l.margin))
            .collect();
        let min_margin = margins.iter().copied().fold(f64::INFINITY, f64::min);
        let torque = ev
            .iter()
            .map(|r| r.1.audit.contact)
            .fold(0.0, |a: f64, b| if b.abs() > a.abs() { b } else { a });
        events.push(ValveEvent {
            t_open_s: super::run::grid_time(f0.reading.t, setup.output_step),
            t_close_s: super::run::grid_time(f1.reading.t, setup.output_step),
            mode: s0.mode.name(),
            swing_at_open_deg: s0.theta.to_degrees(),
            swing_at_close_deg: s1.theta.to_degrees(),
            peak_lift_mm: peak * 1e3,
            level_mm: level * 1e3,
            lift_error_percent: 100.0 * (peak - level) / level,
            at_lock: ev.iter().all(|r| {
                (r.0.theta - setup.target(r.0.mode)).abs() <= setup.response_band
                    && r.0.mode == s0.mode
            }),
            locked_throughout: ev
                .iter()
                .all(|r| r.1.lock.as_ref().is_some_and(|l| l.locked)),
            min_lock_margin_mm: min_margin.is_finite().then_some(min_margin * 1e3),
            peak_sprag_load_n: ev
                .iter()
                .map(|r| r.1.audit.normal_force)
                .fold(0.0, f64::max),
            peak_sprag_torque_nm: torque,
            work_on_cam_mj: 1e3
                * ev.iter()
                    .filter(|r| on_flank(r.1, map, mech))
                    .map(|r| r.1.audit.work_on_cam)
                    .sum::<f64>(),
            work_on_retainer_mj: 1e3
                * ev.iter()
                    .filter(|r| on_flank(r.1, map, mech))
                    .map(|r| r.1.audit.work_on_retainer)
                    .sum::<f64>(),
        });
    }
    let flank: Vec<&MechanismRow> = rows
        .iter()
        .map(|r| r.1)
        .filter(|f| f.reading.valve_lift > VALVE_OPEN_M && on_flank(f, map, mech))
        .collect();
    let cg: Vec<(f64, f64)> = flank
        .iter()
        .map(|f| (f.audit.contact - f.audit.friction, f.audit.geometric))
        .collect();
    let pc: Vec<(f64, f64)> = flank
        .iter()
        .filter(|f| f.audit.power.is_finite())
        .map(|f| (f.audit.power, f.audit.contact_over_turn))
        .collect();
    let works: Vec<(f64, f64)> = events
        .iter()
        .map(|e| (e.work_on_retainer_mj, e.work_on_cam_mj))
        .collect();
    let mut pen = std::collections::BTreeMap::new();
    for &pair in Pair::ALL {
        let d = out
            .rows
            .iter()
            .map(|f| f.reading.penetration[pair])
            .fold(0.0, f64::max);
        pen.insert(pair.name(), d * 1e6);
    }
    Some(MechanismReport {
        valve_separations: out
            .events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::ValveSeparationStart { .. }))
            .count(),
        valve_events: events,
        load_audit: LoadAuditReport {
            rows: cg.len(),
            contact_vs_geometric_rms_percent: rms_rel(&cg),
            power_rows: pc.len(),
            power_vs_contact_rms_percent: rms_rel(&pc),
            power_balance_events_rms_percent: rms_rel(&works),
        },
        peak_penetration_um: pen,
        levels_mm: LiftLevels {
            high: levels[0] * 1e3,
            middle: levels[1] * 1e3,
            low: levels[2] * 1e3,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(mode: &'static str, at_lock: bool, locked: bool) -> ValveEvent {
        ValveEvent {
            t_open_s: 0.0,
            t_close_s: 0.01,
            mode,
            swing_at_open_deg: 0.0,
            swing_at_close_deg: 0.0,
            peak_lift_mm: 6.0,
            level_mm: 6.0,
            lift_error_percent: 0.0,
            at_lock,
            locked_throughout: locked,
            min_lock_margin_mm: Some(if locked { 1.0 } else { -1.0 }),
            peak_sprag_load_n: 100.0,
            peak_sprag_torque_nm: 0.1,
            work_on_cam_mj: 0.0,
            work_on_retainer_mj: 0.0,
        }
    }

    fn report(events: Vec<ValveEvent>) -> MechanismReport {
        MechanismReport {
            valve_events: events,
            valve_separations: 0,
            load_audit: LoadAuditReport {
                rows: 0,
                contact_vs_geometric_rms_percent: None,
                power_rows: 0,
                power_vs_contact_rms_percent: None,
                power_balance_events_rms_percent: None,
            },
            peak_penetration_um: Default::default(),
            levels_mm: LiftLevels {
                high: 6.0,
                middle: 3.5,
                low: 1.5,
            },
        }
    }

    #[test]
    fn a_lock_self_locks_when_one_event_at_it_is_locked_throughout() {
        let r = report(vec![
            // The middle lock: at the lock twice, never locked.
            event("middle", false, false),
            event("middle", true, false),
            event("middle", true, false),
            // The high lock: one event not yet flush, then one locked.
            event("high", true, false),
            event("high", true, true),
            // Not at the lock: no verdict.
            event("low", false, false),
        ]);
        assert_eq!(r.self_locked("middle"), Some(false));
        assert_eq!(r.self_locked("high"), Some(true));
        assert_eq!(r.self_locked("low"), None);
        assert_eq!(r.min_held_lock_margin_mm_at("high"), Some(1.0));
        assert_eq!(r.min_held_lock_margin_mm_at("middle"), None);
    }
}
