//! The run summary: switches with their response, peak pressures, cavitation,
//! check valve closures, volume balance, solver statistics.
//!
//! `response_s` of a switch is the time from its command until the swing angle is within
//! ±`response_band` of the target and stays there up to the next command (or the end),
//! evaluated on the output grid; `null` with `reached = false` if it never settles.

use serde::Serialize;

use super::mechanism_summary::{MechanismReport, mechanism_report};
use super::run::{Divergence, Event, RunOutput, RunSetup, Sample, grid_time};
use crate::geometry::SupportMap;
use crate::hydraulics::{Chamber, Stats, VolumeBalance};
use crate::mechanism::MechanismSetup;

/// One commanded switch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwitchReport {
    /// Mode before the command.
    pub from: &'static str,
    /// Commanded mode.
    pub to: &'static str,
    /// Command time (s).
    pub t_command_s: f64,
    /// Response time (s): from the command to the first output row inside the response
    /// band after the last one outside it, so at least one output step; null when not
    /// reached, or when the swing was inside the band already at the command.
    pub response_s: Option<f64>,
    /// Whether the target was reached and held.
    pub reached: bool,
    /// Whether the swing was inside the target's response band already when commanded
    /// (nothing had to move: reached, with no response time).
    pub at_target_when_commanded: bool,
    /// Target angle (deg).
    pub target_deg: f64,
    /// Swing angle at the end of the switch's window (deg).
    pub final_deg: f64,
    /// Lift held at the end of the window (mm): the peak valve lift of the window's last
    /// valve event (null without one).
    pub lift_held_mm: Option<f64>,
    /// Towards higher lift (against the load)?
    pub towards_higher_lift: bool,
    /// Valve-open events between the command and the response.
    pub open_events: usize,
    /// Largest motion away from the target within one valve-open event before the
    /// response (deg): how well the rotor holds.
    pub max_setback_deg: f64,
    /// Valve-closed windows (stretches between valve events, where the sprag cam is
    /// free to turn) from the command to the response, or to the end of the switch's
    /// window when not reached: 1 when the switch was done before the next valve event.
    pub valve_closed_windows: usize,
    /// Whether the response ended with the valve closed (the swing settled in a
    /// valve-closed window, not carried into the band during a valve event); null when
    /// not reached or already at the target.
    pub finished_with_valve_closed: Option<bool>,
}

/// The run's verdict: does every commanded switch reach its lock, and with the valve
/// closed?
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Every switch reached (or at its target when commanded), and the run completed.
    pub pass: bool,
    /// Switches commanded within the run.
    pub switches: usize,
    /// Switches reached (including those at their target when commanded).
    pub reached: usize,
    /// The switches not reached.
    pub not_reached: Vec<SwitchId>,
    /// The switches that settled during a valve event rather than in a valve-closed
    /// window (reached, but not inside the window they had).
    pub finished_with_valve_open: Vec<SwitchId>,
    /// The one-line verdict the text summary prints.
    pub text: String,
}

/// Which switch: its modes and command time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwitchId {
    /// Mode before the command.
    pub from: &'static str,
    /// Commanded mode.
    pub to: &'static str,
    /// Command time (s).
    pub t_command_s: f64,
}

impl std::fmt::Display for SwitchId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}→{} at {} s", self.from, self.to, self.t_command_s)
    }
}

impl Verdict {
    /// The verdict of `switches` in a run that `completed` (or not).
    pub fn new(switches: &[SwitchReport], completed: bool) -> Self {
        let label = |w: &SwitchReport| SwitchId {
            from: w.from,
            to: w.to,
            t_command_s: w.t_command_s,
        };
        let join = |ids: &[SwitchId]| {
            ids.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let not_reached: Vec<SwitchId> =
            switches.iter().filter(|w| !w.reached).map(label).collect();
        let open: Vec<SwitchId> = switches
            .iter()
            .filter(|w| w.finished_with_valve_closed == Some(false))
            .map(label)
            .collect();
        let reached = switches.len() - not_reached.len();
        let pass = completed && not_reached.is_empty();
        let mut text = format!(
            "{} — {reached} of {} switches reached",
            if pass { "PASS" } else { "FAIL" },
            switches.len()
        );
        if !not_reached.is_empty() {
            text += &format!("; not reached: {}", join(&not_reached));
        }
        if open.is_empty() {
            if reached > 0 {
                text += ", each settling with the valve closed";
            }
        } else {
            text += &format!("; settled during a valve event: {}", join(&open));
        }
        if !completed {
            text += "; the run stopped early";
        }
        Self {
            pass,
            switches: switches.len(),
            reached,
            not_reached,
            finished_with_valve_open: open,
            text,
        }
    }
}

/// Solver statistics and settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IntegratorReport {
    /// Method name.
    pub method: &'static str,
    /// Relative tolerance.
    pub rtol: f64,
    /// The longest step the run allowed (s; the table load's bound, half its shortest
    /// valve event); null for the contact load, whose integrator calls are one
    /// mechanical step each.
    pub max_step_s: Option<f64>,
    /// Counters.
    #[serde(flatten)]
    pub stats: Stats,
}

/// How soon after a chamber was last in its cavitation band its peak counts as made by
/// the cavity's collapse (s): in the reference's high → middle switch a2's peak came
/// 2.3 ms after a2 left the band (the cam swinging back through 1.3° at −550 °/s); this
/// is twice that.
pub const CAVITY_COLLAPSE_WINDOW_S: f64 = 5e-3;

/// A chamber's peak made by the collapse of its cavity ([`Summary::cavity_collapse_peaks`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CavityCollapsePeak {
    /// The chamber (`a1`, `a2`, `b1`, `b2`).
    pub chamber: &'static str,
    /// Its peak (MPa gauge).
    pub pressure_mpa_g: f64,
    /// When (s, at the end of an integrator step).
    pub t_s: f64,
    /// How long after the chamber was last in its cavitation band (s).
    pub after_cavity_s: f64,
}

impl CavityCollapsePeak {
    /// What the text summary and the recording's events log say of it, with `caveat`
    /// ([`Summary::cavity_collapse_caveat`]).
    pub fn describe(&self, caveat: &str) -> String {
        format!(
            "{} peak {:.3} MPa gauge at {:.4} s, {:.1} ms after its cavity: a cavity's collapse, {caveat} (docs/model.md)",
            self.chamber,
            self.pressure_mpa_g,
            self.t_s,
            1e3 * self.after_cavity_s
        )
    }
}

/// The summary JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Load model.
    pub load_model: &'static str,
    /// `completed`, `diverged` (a diagnosed stop) or `interrupted` (stopped by the user;
    /// the rows up to `t_end_s` are complete).
    pub status: &'static str,
    /// The divergence, if any.
    pub diagnosis: Option<Divergence>,
    /// Simulated time reached (s).
    pub t_end_s: f64,
    /// Every commanded switch.
    pub switches: Vec<SwitchReport>,
    /// Whether every switch reached its lock ([`Verdict`]).
    pub verdict: Verdict,
    /// Highest chamber pressure (MPa gauge).
    pub peak_pressure_mpa_g: f64,
    /// Highest pressure of each chamber, keyed by chamber (MPa gauge).
    pub peak_chamber_pressures_mpa_g: ChamberPressures,
    /// The chambers whose peak came within [`CAVITY_COLLAPSE_WINDOW_S`] after the
    /// chamber was last in its cavitation band: the rotor's impact on the oil as a
    /// cavity closes, whose height is not converged in the coupling step
    /// (docs/model.md, *Known numerical error*).
    pub cavity_collapse_peaks: Vec<CavityCollapsePeak>,
    /// Lowest chamber pressure (MPa gauge).
    pub min_pressure_mpa_g: f64,
    /// Time with a chamber in the cavitation band (s, on the output grid).
    pub cavitation_s: f64,
    /// Times the check valve closed (opening falling through 0.5).
    pub check_valve_closures: usize,
    /// Oil volume balance.
    pub volume_balance: VolumeBalance,
    /// Relative residual of the balance.
    pub volume_residual_relative: f64,
    /// Final swing angle (deg).
    pub final_swing_deg: f64,
    /// Solver.
    pub integrator: IntegratorReport,
    /// The mechanism (contact load model only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mechanism: Option<MechanismReport>,
    /// The sprag profile's self-lock check with the scene's geometry (None where the
    /// summary is made without a scene).
    pub profile_check: Option<ProfileVerdict>,
    /// Where the summary comes from (None where it is made without a scene).
    pub provenance: Option<Provenance>,
    /// Events.
    pub events: Vec<Event>,
}

impl Summary {
    /// Which of a cavity-collapse peak's figures to trust (docs/model.md, *Known
    /// numerical error*): with the contact load its height is the coupling step's, with
    /// the table load it converges in the tolerance.
    pub fn cavity_collapse_caveat(&self) -> &'static str {
        if self.mechanism.is_some() {
            "its height not converged in mechanism.step_s"
        } else {
            "converged in sim.rtol; the model does not track the cavity's volume"
        }
    }
}

/// One value per actuator chamber (MPa gauge): a1, a2 on the A side of the two vanes,
/// b1, b2 on the B side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChamberPressures {
    /// Chamber a1.
    pub a1: f64,
    /// Chamber a2.
    pub a2: f64,
    /// Chamber b1 (behind the check valve).
    pub b1: f64,
    /// Chamber b2.
    pub b2: f64,
}

/// Where a summary comes from: enough to tell two runs apart and to reproduce one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Provenance {
    /// The vvl version (Cargo.toml).
    pub vvl_version: &'static str,
    /// The git commit vvl was built from (`-dirty` with uncommitted changes at build
    /// time, `unknown` outside a work tree).
    pub vvl_commit: &'static str,
    /// The scene file as given on the command line.
    pub scene_file: String,
    /// The `--set` overrides as given, in order.
    pub overrides: Vec<String>,
    /// Every file the run read, with the SHA-256 of its content.
    pub inputs: Vec<InputHash>,
    /// The scene after the overrides, its file paths made absolute: saved as a file it
    /// runs as is (`vvl run` of it gives the same rows).
    pub effective_scene: serde_json::Value,
}

/// One input file and the SHA-256 of its content (hex).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputHash {
    /// The path as the run read it.
    pub path: String,
    /// SHA-256 of the bytes (lower-case hex).
    pub sha256: String,
}

/// The sprag profile's self-lock check with the run's geometry, as the run used it: a
/// run of an invalid profile (`sim.allow_invalid_profile`) says so in every summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProfileVerdict {
    /// Whether every check passed.
    pub valid: bool,
    /// The checks that failed, by name (as `vvl check` names them).
    pub failed_checks: Vec<&'static str>,
}

fn mpa(p: f64) -> f64 {
    p * 1e-6
}

/// Builds the summary of a run.
pub fn summarise(setup: &RunSetup, out: &RunOutput) -> Summary {
    let s = &out.samples;
    let t_reached = s.last().map_or(0.0, |x| x.t);
    let mut switches = Vec::new();
    let mut from = setup.initial_mode;
    // The commands as they were given: with `control.advance_when_held` a switch's
    // window ends where the next command came, not where it was scheduled.
    for (i, c) in out.commands.iter().enumerate() {
        if c.t_s > t_reached {
            break;
        }
        let end = out
            .commands
            .get(i + 1)
            .map_or(setup.t_end, |n| n.t_s)
            .min(t_reached);
        switches.push(switch(setup, s, from.name(), c.mode, c.t_s, end));
        from = c.mode;
    }
    // The integrator's step ends catch what the rows only sample (a pulse shorter than
    // the output step); the rows count too, for a dense-output row between two ends.
    let x = &out.chamber_extrema;
    let mut peaks = x.max.0;
    let mut min_p = x.min.values().copied().fold(f64::INFINITY, f64::min);
    let mut cav = 0.0;
    for w in s.windows(2) {
        for (c, &p) in w[1].chambers.iter() {
            peaks[c.index()] = peaks[c.index()].max(p);
            min_p = min_p.min(p);
        }
        if w[1].out.cavitating {
            cav += w[1].t - w[0].t;
        }
    }
    // The peak as reported (a row may top the step ends by the interpolant's error), its
    // time and delay the step ends'.
    let cavity_collapse_peaks = Chamber::ALL
        .iter()
        .filter(|&&c| x.max_after_cavity[c] <= CAVITY_COLLAPSE_WINDOW_S)
        .map(|&c| CavityCollapsePeak {
            chamber: c.name(),
            pressure_mpa_g: mpa(peaks[c.index()]),
            t_s: x.t_max[c],
            after_cavity_s: x.max_after_cavity[c],
        })
        .collect();
    let closures = s
        .windows(2)
        .filter(|w| w[0].check_valve_open() && !w[1].check_valve_open())
        .count();
    let verdict = Verdict::new(&switches, out.divergence.is_none() && !out.interrupted);
    Summary {
        scene: setup.name.clone(),
        load_model: out.load_model.name(),
        status: if out.divergence.is_some() {
            "diverged"
        } else if out.interrupted {
            "interrupted"
        } else {
            "completed"
        },
        diagnosis: out.divergence.clone(),
        t_end_s: grid_time(t_reached, setup.output_step),
        switches,
        verdict,
        peak_pressure_mpa_g: mpa(peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
        peak_chamber_pressures_mpa_g: ChamberPressures {
            a1: mpa(peaks[Chamber::A1.index()]),
            a2: mpa(peaks[Chamber::A2.index()]),
            b1: mpa(peaks[Chamber::B1.index()]),
            b2: mpa(peaks[Chamber::B2.index()]),
        },
        cavity_collapse_peaks,
        min_pressure_mpa_g: mpa(min_p),
        cavitation_s: grid_time(cav, setup.output_step),
        check_valve_closures: closures,
        volume_balance: out.volume,
        volume_residual_relative: out.volume.relative_residual(),
        final_swing_deg: s.last().map_or(0.0, |x| x.theta.to_degrees()),
        integrator: IntegratorReport {
            method: setup.integrator.method.name(),
            rtol: setup.integrator.rtol,
            max_step_s: out.max_step_s,
            stats: out.stats,
        },
        mechanism: None,
        profile_check: None,
        provenance: None,
        events: out
            .events
            .iter()
            .map(|e| Event {
                t_s: grid_time(e.t_s, setup.output_step),
                kind: e.kind.clone(),
            })
            .collect(),
    }
}

/// [`summarise`] of a contact run plus the mechanism report. `map`: the sprag cam's
/// support map, `levels`: the analytic lift levels of the high, middle and low locks
/// (m).
pub fn summarise_mechanism(
    setup: &RunSetup,
    out: &RunOutput,
    mech: &MechanismSetup,
    map: &SupportMap,
    levels: [f64; 3],
) -> Summary {
    let mut s = summarise(setup, out);
    s.mechanism = mechanism_report(setup, mech, map, levels, out);
    s
}

/// The peak valve lift (m) of the last valve event (run of rows with the valve open)
/// among `rows` that closes within them (else the last one, cut off).
fn last_event_peak(rows: &[&Sample]) -> Option<f64> {
    let closed = (0..rows.len().saturating_sub(1))
        .rev()
        .find(|&i| rows[i].valve_open && !rows[i + 1].valve_open);
    let end = closed.or_else(|| rows.iter().rposition(|x| x.valve_open))?;
    let start = rows[..end]
        .iter()
        .rposition(|x| !x.valve_open)
        .map_or(0, |i| i + 1);
    Some(
        rows[start..=end]
            .iter()
            .map(|x| x.valve_lift)
            .fold(0.0, f64::max),
    )
}

fn switch(
    setup: &RunSetup,
    s: &[Sample],
    from: &'static str,
    to: crate::hydraulics::Mode,
    t0: f64,
    end: f64,
) -> SwitchReport {
    let target = setup.target(to);
    let band = setup.response_band;
    // The window starts at the last row at or before the command: the swing as it was
    // when commanded, whatever the output step.
    let first = s.iter().rposition(|x| x.t <= t0).unwrap_or(0);
    let window: Vec<&Sample> = s[first..].iter().filter(|x| x.t <= end).collect();
    let theta0 = window.first().map_or(target, |x| x.theta);
    let last_out = window.iter().rposition(|x| (x.theta - target).abs() > band);
    let at_target = !window.is_empty() && last_out.is_none();
    let (response, reached) = match last_out {
        None => (None, at_target),
        Some(i) if i + 1 < window.len() => (Some(window[i + 1].t - t0), true),
        Some(_) => (None, false),
    };
    let t_resp = response.map_or(end, |r| t0 + r);
    // Setback within valve-open events before the response.
    let dir = (target - theta0).signum();
    let (mut events, mut setback, mut start): (usize, f64, Option<f64>) = (0, 0.0, None);
    for x in window.iter().filter(|x| x.t <= t_resp) {
        match (x.valve_open, start) {
            (true, None) => {
                start = Some(x.theta);
                events += 1;
            }
            (true, Some(th)) => setback = f64::max(setback, -dir * (x.theta - th)),
            (false, _) => start = None,
        }
    }
    // Valve-closed windows from the command to the response (or the window's end).
    let mut windows = 0;
    let mut closed_before = false;
    for x in window.iter().filter(|x| x.t <= t_resp) {
        if !x.valve_open && !closed_before {
            windows += 1;
        }
        closed_before = !x.valve_open;
    }
    let finished_closed = match (response, last_out) {
        (Some(_), Some(i)) => window.get(i + 1).map(|x| !x.valve_open),
        _ => None,
    };
    let last = window.last().copied();
    SwitchReport {
        from,
        to: to.name(),
        // On the output grid (as an advanced command is), the decimal it stands for.
        t_command_s: if ((t0 / setup.output_step).round() * setup.output_step - t0).abs()
            <= super::commands::COMMAND_SNAP_RELATIVE * setup.output_step
        {
            grid_time(t0, setup.output_step)
        } else {
            t0
        },
        response_s: response.map(|r| grid_time(r, setup.output_step)),
        reached,
        at_target_when_commanded: at_target,
        target_deg: target.to_degrees(),
        final_deg: last.map_or(f64::NAN, |x| x.theta.to_degrees()),
        lift_held_mm: last_event_peak(&window).map(|l| l * 1e3),
        towards_higher_lift: target < theta0,
        open_events: events,
        max_setback_deg: setback.to_degrees(),
        valve_closed_windows: windows,
        finished_with_valve_closed: finished_closed,
    }
}
