//! The stand-alone actuator run: the hydraulic circuit, the rotor's equation of motion
//! and the table load, integrated together by the stiff integrator.
//!
//! One run is [`run`] of a validated [`RunSetup`] (from a scene): no global state,
//! deterministic (the same setup gives bit-identical samples), cheap to start.
//!
//! The loop advances over the output grid `t_k = k·Δt_out`, stopping exactly at every
//! mode command; the integrator keeps its step size between calls. After each interval
//! it checks the limits (finite state, chamber pressures below `max_pressure`) and a
//! violation ends the run with a [`Divergence`] naming the quantity, where, and when;
//! the samples up to that point are kept, so the outputs are complete.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::table_load::TableLoad;
use crate::hydraulics::{
    Circuit, CircuitOutput, CircuitParams, Dirk, IntegratorError, Mode, OdeSystem, RotorDynamics,
    Stats, VolumeBalance, Workspace, difference_jacobian,
};

/// Index of the swing angle θ in the stand-alone state.
pub const THETA: usize = 0;
/// Index of the swing speed θ'.
pub const OMEGA: usize = 1;
/// Typical magnitude of θ' for the error norm (rad/s).
pub const OMEGA_SCALE_RAD_S: f64 = 10.0;

/// A mode command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Command {
    /// Time (s).
    pub t_s: f64,
    /// Commanded mode.
    pub mode: Mode,
}

/// Everything a stand-alone run needs, validated (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct RunSetup {
    /// Scene name.
    pub name: String,
    /// Circuit parameters.
    pub circuit: CircuitParams,
    /// Rotor dynamics.
    pub rotor: RotorDynamics,
    /// Table load.
    pub load: TableLoad,
    /// Lock target angles (rad) of high, middle, low.
    pub targets: [f64; 3],
    /// Mode at t = 0.
    pub initial_mode: Mode,
    /// Swing angle at t = 0 (rad), at rest.
    pub initial_swing: f64,
    /// Mode commands, in time order.
    pub schedule: Vec<Command>,
    /// End time (s).
    pub t_end: f64,
    /// Output step (s).
    pub output_step: f64,
    /// Integrator tolerances.
    pub integrator: Dirk,
    /// First step tried (s).
    pub initial_step: f64,
    /// Chamber pressure beyond which the run is stopped as a runaway (Pa).
    pub max_pressure_pa: f64,
    /// Half-width of the band around the target that counts as reached (rad).
    pub response_band: f64,
}

/// One output row (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Crank angle (rad, unwrapped).
    pub crank: f64,
    /// Swing angle θ (rad).
    pub theta: f64,
    /// Swing speed θ' (rad/s).
    pub omega: f64,
    /// Valve lift (m; nominal with the table load).
    pub valve_lift: f64,
    /// Pivot (retainer) position (m).
    pub pivot: f64,
    /// Chamber pressures a1, a2, b1, b2 (Pa gauge).
    pub chambers: [f64; 4],
    /// Line pressures A, B, C (Pa gauge).
    pub lines: [f64; 3],
    /// Spool position.
    pub spool: f64,
    /// Check valve opening.
    pub check: f64,
    /// Drive torque (N·m).
    pub torque_drive: f64,
    /// Load torque (N·m).
    pub torque_load: f64,
    /// Load force (N).
    pub force: f64,
    /// Whether the valve is open (load event).
    pub valve_open: bool,
    /// Circuit output (flows, check valve target, cavitation).
    pub out: CircuitOutput,
    /// Commanded mode.
    pub mode: Mode,
}

/// Something that happened, for the summary and the recording's event log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Time (s).
    pub t_s: f64,
    /// Kind: `mode_command`, `check_valve_closed`, `check_valve_opened`,
    /// `lock_reached`, `lock_lost` (the swing leaves the response band of the lock it
    /// was at), `cavitation_start`, `cavitation_end`, `valve_separation_start`,
    /// `valve_separation_end` (contact load), `diverged`.
    pub kind: &'static str,
    /// Human-readable detail with the value.
    pub detail: String,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[error("the run diverged at t = {t_s} s: {quantity} ({location}): {detail}")]
pub struct Divergence {
    /// Time (s).
    pub t_s: f64,
    /// The quantity (e.g. "pressure of chamber b1").
    pub quantity: String,
    /// Body, chamber or state.
    pub location: String,
    /// What was wrong.
    pub detail: String,
}

/// The result of a run: the samples so far, events, statistics, and the divergence if
/// it stopped early.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Output rows.
    pub samples: Vec<Sample>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// Integrator statistics.
    pub stats: Stats,
    /// Oil volume balance at the end.
    pub volume: VolumeBalance,
    /// Set when the run stopped early.
    pub divergence: Option<Divergence>,
    /// The mechanism's state per output row (contact load model; empty with the table).
    pub frames: Vec<crate::mechanism::Frame>,
    /// The load model that produced it.
    pub load_model: super::LoadModel,
    /// Wall time per phase (contact runs; not part of any output file).
    pub phase_seconds: Option<super::contact::PhaseSeconds>,
}

/// The ODE system of a stand-alone run: `[θ, θ', circuit states…]`.
pub struct Standalone<'a> {
    /// The circuit (states from index 2).
    pub circuit: &'a Circuit,
    /// The rotor.
    pub rotor: &'a RotorDynamics,
    /// The load.
    pub load: &'a TableLoad,
    /// Spool position commanded by the current mode.
    pub spool_target: f64,
}

impl Standalone<'_> {
    /// Right-hand side plus the circuit's output and the load torque.
    pub fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) -> (CircuitOutput, f64) {
        let (theta, omega) = (y[THETA], y[OMEGA]);
        let out = self.circuit.eval(theta, omega, y, self.spool_target, dy);
        let load = self.load.torque(t, theta);
        dy[THETA] = omega;
        dy[OMEGA] = self
            .rotor
            .acceleration(theta, omega, out.drive_torque, load);
        (out, load)
    }
}

impl OdeSystem for Standalone<'_> {
    fn dim(&self) -> usize {
        self.circuit.layout.end
    }
    fn rhs(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self.eval(t, y.as_slice(), dy.as_mut_slice());
    }
    fn jacobian(&self, t: f64, y: &DVector<f64>, j: &mut DMatrix<f64>) {
        let mut f0 = DVector::zeros(self.dim());
        self.rhs(t, y, &mut f0);
        difference_jacobian(self, t, y, &f0, j);
    }
    fn tolerance_scale(&self, i: usize) -> f64 {
        match i {
            THETA => 1.0,
            OMEGA => OMEGA_SCALE_RAD_S,
            _ => self.circuit.layout.tolerance_scale(i),
        }
    }
}

impl RunSetup {
    /// Target angle (rad) of a mode.
    pub fn target(&self, mode: Mode) -> f64 {
        self.targets[mode.index()]
    }
}

fn sample(sys: &Standalone, t: f64, y: &DVector<f64>, mode: Mode) -> Sample {
    let mut dy = vec![0.0; y.len()];
    let (out, load) = sys.eval(t, y.as_slice(), &mut dy);
    let l = &sys.circuit.layout;
    let theta = y[THETA];
    Sample {
        t,
        crank: sys.load.crank(t),
        theta,
        omega: y[OMEGA],
        valve_lift: sys.load.valve_lift(t, theta),
        pivot: sys.load.pivot(theta),
        chambers: l.chambers.map(|i| y[i]),
        lines: l.lines.map(|i| y[i]),
        spool: y[l.spool],
        check: y[l.check],
        torque_drive: out.drive_torque,
        torque_load: load,
        force: sys.load.force(t),
        valve_open: sys.load.open_fraction(t).is_some(),
        out,
        mode,
    }
}

/// Runs the setup. `progress` is called with the simulated time after each output step.
pub fn run(setup: &RunSetup, progress: &mut dyn FnMut(f64)) -> RunOutput {
    let circuit = Circuit::new(setup.circuit.clone(), 2);
    let mut mode = setup.initial_mode;
    let mut sys = Standalone {
        circuit: &circuit,
        rotor: &setup.rotor,
        load: &setup.load,
        spool_target: mode.spool(),
    };
    let mut y = DVector::zeros(sys.dim());
    circuit.initial_state(mode, y.as_mut_slice());
    y[THETA] = setup.initial_swing;
    let mut stats = Stats::default();
    let mut h = setup.initial_step;
    let mut ws = Workspace::new(sys.dim());
    let mut samples = vec![sample(&sys, 0.0, &y, mode)];
    let mut events = Vec::new();
    let mut divergence = None;
    let (mut t, mut k, mut next_cmd) = (0.0, 0usize, 0usize);
    let dt = setup.output_step;
    while t < setup.t_end {
        let t_grid = ((k + 1) as f64 * dt).min(setup.t_end);
        let t_cmd = setup
            .schedule
            .get(next_cmd)
            .map_or(f64::INFINITY, |c| c.t_s);
        let t_next = t_grid.min(t_cmd);
        if t_next - t <= 1e-12 * dt {
            // A command a rounding error away from the grid: no step to take.
            t = t_next;
        } else {
            if let Err(e) = setup
                .integrator
                .advance_with(&sys, t, &mut y, t_next, &mut h, &mut stats, &mut ws)
            {
                divergence = Some(diagnose(&circuit, e));
                break;
            }
            t = t_next;
        }
        while setup.schedule.get(next_cmd).is_some_and(|c| c.t_s <= t) {
            let c = setup.schedule[next_cmd];
            events.push(Event {
                t_s: c.t_s,
                kind: "mode_command",
                detail: format!("{} → {}", mode.name(), c.mode.name()),
            });
            mode = c.mode;
            sys.spool_target = mode.spool();
            ws.invalidate();
            next_cmd += 1;
        }
        if t >= t_grid {
            k += 1;
            let s = sample(&sys, t, &y, mode);
            if let Some(d) = limits(setup, &s) {
                samples.push(s);
                divergence = Some(d);
                break;
            }
            log_events(setup, samples.last(), &s, &mut events);
            samples.push(s);
            progress(t);
        }
    }
    if let Some(d) = &divergence {
        events.push(Event {
            t_s: d.t_s,
            kind: "diverged",
            detail: d.to_string(),
        });
    }
    RunOutput {
        samples,
        events,
        stats,
        volume: circuit.volume_balance(y.as_slice()),
        divergence,
        frames: Vec::new(),
        load_model: super::LoadModel::Table,
        phase_seconds: None,
    }
}

/// The diagnosis of an integrator failure of the coupled model's actuator (its states
/// are the circuit's alone).
pub(crate) fn diagnose_actuator(circuit: &Circuit, e: IntegratorError) -> Divergence {
    diagnose_named(e, |index| {
        (
            circuit.layout.name(index).unwrap_or("state").into(),
            format!("hydraulic state component {index}"),
        )
    })
}

fn diagnose(circuit: &Circuit, e: IntegratorError) -> Divergence {
    diagnose_named(e, |index| match index {
        THETA => ("swing angle".into(), format!("state component {index}")),
        OMEGA => ("swing speed".into(), format!("state component {index}")),
        i => (
            circuit.layout.name(i).unwrap_or("state").into(),
            format!("state component {index}"),
        ),
    })
}

/// The diagnosis of an integrator failure, `name` giving the quantity and location of a
/// state component.
fn diagnose_named(e: IntegratorError, name: impl Fn(usize) -> (String, String)) -> Divergence {
    match e {
        IntegratorError::NonFinite { t, index } => {
            let (quantity, location) = name(index);
            Divergence {
                t_s: t,
                quantity,
                location,
                detail: "became NaN or infinite".into(),
            }
        }
        IntegratorError::StepTooSmall { t, h_min } => Divergence {
            t_s: t,
            quantity: "integrator step".into(),
            location: "hydraulics".into(),
            detail: format!("the step fell below {h_min:e} s"),
        },
    }
}

const CHAMBERS: [&str; 4] = ["a1", "a2", "b1", "b2"];

pub(crate) fn limits(setup: &RunSetup, s: &Sample) -> Option<Divergence> {
    for (k, &p) in s.chambers.iter().enumerate() {
        if !p.is_finite() || p > setup.max_pressure_pa {
            return Some(Divergence {
                t_s: s.t,
                quantity: "pressure".into(),
                location: format!("chamber {}", CHAMBERS[k]),
                detail: format!(
                    "{:.4} MPa exceeds the limit sim.max_pressure_mpa = {} MPa",
                    p * 1e-6,
                    setup.max_pressure_pa * 1e-6
                ),
            });
        }
    }
    if !s.theta.is_finite() || !s.omega.is_finite() {
        return Some(Divergence {
            t_s: s.t,
            quantity: "swing angle".into(),
            location: "rotor".into(),
            detail: "non-finite".into(),
        });
    }
    None
}

pub(crate) fn log_events(
    setup: &RunSetup,
    prev: Option<&Sample>,
    s: &Sample,
    events: &mut Vec<Event>,
) {
    let Some(p) = prev else { return };
    // The check valve counts as closed below half its opening.
    let (was_open, open) = (p.check >= 0.5, s.check >= 0.5);
    if was_open != open {
        events.push(Event {
            t_s: s.t,
            kind: if open {
                "check_valve_opened"
            } else {
                "check_valve_closed"
            },
            detail: format!(
                "b1 at {:.3} MPa, line B at {:.3} MPa",
                s.chambers[2] * 1e-6,
                s.lines[1] * 1e-6
            ),
        });
    }
    if !p.out.cavitating && s.out.cavitating {
        let (k, v) = min_chamber(s);
        events.push(Event {
            t_s: s.t,
            kind: "cavitation_start",
            detail: format!("chamber {} at {:.4} MPa", CHAMBERS[k], v * 1e-6),
        });
    } else if p.out.cavitating && !s.out.cavitating {
        events.push(Event {
            t_s: s.t,
            kind: "cavitation_end",
            detail: String::new(),
        });
    }
    let target = setup.target(s.mode);
    let band = setup.response_band;
    if (p.theta - target).abs() > band && (s.theta - target).abs() <= band {
        events.push(Event {
            t_s: s.t,
            kind: "lock_reached",
            detail: format!("{} at {:.3}°", s.mode.name(), s.theta.to_degrees()),
        });
    }
    // Leaving the band of the lock last reached (or of the initial one): after a
    // command, or pushed off. Passing through another lock's band is not losing it.
    let held = match events
        .iter()
        .rev()
        .find(|e| e.kind == "lock_reached" || e.kind == "lock_lost")
    {
        Some(e) if e.kind == "lock_reached" => [Mode::High, Mode::Middle, Mode::Low]
            .into_iter()
            .find(|m| e.detail.starts_with(m.name())),
        Some(_) => None,
        None => Some(setup.initial_mode),
    };
    if let Some(mode) = held {
        let target = setup.target(mode);
        if (p.theta - target).abs() <= band && (s.theta - target).abs() > band {
            events.push(Event {
                t_s: s.t,
                kind: "lock_lost",
                detail: format!("{} at {:.3}°", mode.name(), s.theta.to_degrees()),
            });
        }
    }
}

fn min_chamber(s: &Sample) -> (usize, f64) {
    s.chambers
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0))
}
