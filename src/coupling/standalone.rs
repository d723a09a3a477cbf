//! The stand-alone actuator run: the hydraulic circuit, the rotor's equation of motion
//! and the table load, integrated together by the stiff integrator.
//!
//! One run is [`run`] of a validated [`RunSetup`] (from a scene): no global state,
//! deterministic (the same setup gives bit-identical samples), cheap to start.
//!
//! The loop advances from one mode command to the next (and to the end), stopping
//! exactly at each; the integrator keeps its step size between calls. The output rows
//! on the grid `t_k = k·Δt_out` in between are taken from the integrator's dense output
//! (`sim.dense_output`, default; [`crate::hydraulics::DenseStep`]: each accepted
//! step's cubic Hermite interpolant, third order, exact at the step's ends), so the
//! output step does not shorten the integrator's steps (measured on the reference
//! with the table load: 43 649 steps against 67 321 stopping at every 0.25 ms row, the
//! responses the same on the grid). The error at a tolerance is then the error
//! control's alone: the rows no longer cap the steps, and at rtol 1e-4 the swing's
//! largest error from a tight reference grew from 2.4e-4° to 1.2e-3°
//! (docs/performance-log.md). Without it, and always with `control.advance_when_held` (a row
//! may move the next command to its own time, which the integrator must not have
//! passed), it stops at every row. After each row it checks the limits (finite state, chamber pressures below `max_pressure`) and a
//! violation ends the run with a [`Divergence`](super::Divergence) naming the quantity, where, and when;
//! the samples up to that point are kept, so the outputs are complete.

use nalgebra::{DMatrix, DVector};

use super::commands::{CommandClock, rest, snap_command};
use super::run::{
    Command, Divergence, Event, EventDetector, EventKind, LoadModel, RunOutput, RunSetup, Sample,
    diagnose_integrator, limits,
};
use super::table_load::TableLoad;
use crate::hydraulics::{
    Circuit, CircuitOutput, DenseStep, Dirk, Mode, OdeSystem, RotorDynamics, Stats, Workspace,
    chamber_extrema, difference_jacobian, watch_chambers,
};

/// Index of the swing angle θ in the stand-alone state.
pub const THETA: usize = 0;
/// Index of the swing speed θ'.
pub const OMEGA: usize = 1;
/// Typical magnitude of θ' for the error norm (rad/s).
pub const OMEGA_SCALE_RAD_S: f64 = 10.0;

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
        let load = self.load.torque(t, theta, omega);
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

fn sample(sys: &Standalone, t: f64, y: &DVector<f64>, mode: Mode) -> Sample {
    let mut dy = vec![0.0; y.len()];
    let (out, load) = sys.eval(t, y.as_slice(), &mut dy);
    let l = &sys.circuit.layout;
    let theta = y[THETA];
    let pivot = sys.load.pivot(theta);
    Sample {
        t,
        crank: sys.load.crank.angle(t),
        theta,
        omega: y[OMEGA],
        valve_lift: sys.load.valve_lift(t, pivot),
        pivot,
        chambers: l.chambers.map(|i| y[i]),
        lines: l.lines.map(|i| y[i]),
        spool: y[l.spool],
        check: y[l.check],
        torque_drive: out.drive_torque,
        torque_load: load,
        force: sys.load.force(t, pivot),
        valve_open: sys.load.valve_open(t, pivot),
        out,
        mode,
    }
}

/// The output of a run so far, and why it stopped.
struct Rows {
    samples: Vec<Sample>,
    events: Vec<Event>,
    detector: EventDetector,
    divergence: Option<Divergence>,
    interrupted: bool,
}

impl Rows {
    /// Takes the output row at `t` with the state `y`: its limits, its events, its rest
    /// for the clock, the progress. Returns false when the run stops with it.
    #[allow(clippy::too_many_arguments)]
    fn take(
        &mut self,
        setup: &RunSetup,
        sys: &Standalone,
        t: f64,
        y: &DVector<f64>,
        mode: Mode,
        clock: &mut CommandClock,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> bool {
        let s = sample(sys, t, y, mode);
        if let Some(d) = limits(setup, &s) {
            self.samples.push(s);
            self.divergence = Some(d);
            return false;
        }
        if let Some(p) = self.samples.last() {
            self.detector.observe(setup, p, &s, &mut self.events);
        }
        clock.observe(t, rest(setup, &s), s.valve_open);
        self.samples.push(s);
        if !progress(t) {
            self.interrupted = true;
            return false;
        }
        true
    }
}

/// Runs the setup with the table load `load`. `progress` is called with the simulated
/// time after each output step.
pub fn run(setup: &RunSetup, load: &TableLoad, progress: &mut dyn FnMut(f64) -> bool) -> RunOutput {
    let circuit = Circuit::new(setup.circuit.clone(), 2);
    let mut mode = setup.initial_mode;
    let mut sys = Standalone {
        circuit: &circuit,
        rotor: &setup.rotor,
        load,
        spool_target: mode.spool(),
    };
    let mut y = DVector::zeros(sys.dim());
    circuit.initial_state(mode, y.as_mut_slice());
    y[THETA] = setup.initial_swing;
    let mut stats = Stats::default();
    // No step longer than half the shortest valve event (TableLoad::longest_step).
    let integrator = Dirk {
        h_max: setup.integrator.h_max.min(load.longest_step()),
        ..setup.integrator
    };
    let mut h = setup.initial_step;
    let mut ws = Workspace::new(sys.dim());
    watch_chambers(&mut ws, &circuit, 0.0, &y);
    let mut rows = Rows {
        samples: vec![sample(&sys, 0.0, &y, mode)],
        events: Vec::new(),
        detector: EventDetector::new(setup),
        divergence: None,
        interrupted: false,
    };
    let (mut t, mut k) = (0.0, 0usize);
    let dt = setup.output_step;
    let grid = |k: usize| ((k + 1) as f64 * dt).min(setup.t_end);
    let schedule: Vec<Command> = setup
        .schedule
        .iter()
        .map(|c| Command {
            t_s: snap_command(c.t_s, dt, setup.t_end),
            mode: c.mode,
        })
        .collect();
    let mut clock = CommandClock::new(setup, &schedule);
    // With the advance a row may move the next command to its own time, so the
    // integrator must not have stepped past it: it stops at every row then.
    let dense = setup.dense_output && !setup.advance_when_held;
    let mut y_row = DVector::zeros(sys.dim());
    while t < setup.t_end && !clock.ended() {
        let t_cmd = clock.next().map_or(f64::INFINITY, |c| c.t_s);
        let t_next = if dense {
            setup.t_end.min(t_cmd)
        } else {
            grid(k).min(t_cmd)
        };
        if t_next <= t {
            // A command at the time reached (snapped onto the grid point, or several
            // commands at one time): no step to take.
        } else {
            let advanced = if dense {
                // The rows strictly inside (t, t_next) from the integrator's dense
                // output; the row at t_next itself is taken below, after the commands
                // due then.
                let mut observe = |step: &DenseStep<'_>| -> bool {
                    while grid(k) < t_next && grid(k) <= step.t1 {
                        let tg = grid(k);
                        step.at(tg, &mut y_row);
                        k += 1;
                        if !rows.take(setup, &sys, tg, &y_row, mode, &mut clock, progress) {
                            return false;
                        }
                    }
                    true
                };
                integrator.advance_dense(
                    &sys,
                    t,
                    &mut y,
                    t_next,
                    &mut h,
                    &mut stats,
                    &mut ws,
                    &mut observe,
                )
            } else {
                integrator
                    .advance_with(&sys, t, &mut y, t_next, &mut h, &mut stats, &mut ws)
                    .map(|()| true)
            };
            match advanced {
                Err(e) => {
                    rows.divergence =
                        Some(diagnose_integrator(e, |index| state_name(&circuit, index)));
                    break;
                }
                Ok(false) => break,
                Ok(true) => t = t_next,
            }
        }
        while let Some(c) = clock.take_due(t, 0.0) {
            rows.events.push(Event {
                t_s: c.t_s,
                kind: EventKind::ModeCommand {
                    from: mode,
                    to: c.mode,
                },
            });
            mode = c.mode;
            sys.spool_target = mode.spool();
            ws.invalidate();
        }
        if t >= grid(k) {
            k += 1;
            if !rows.take(setup, &sys, t, &y, mode, &mut clock, progress) {
                break;
            }
        }
    }
    let Rows {
        samples,
        mut events,
        divergence,
        interrupted,
        ..
    } = rows;
    if let Some(d) = &divergence {
        events.push(Event {
            t_s: d.t_s,
            kind: EventKind::Diverged(d.clone()),
        });
    }
    RunOutput {
        samples,
        events,
        commands: clock.commands().to_vec(),
        stats,
        max_step_s: integrator.h_max.is_finite().then_some(integrator.h_max),
        volume: circuit.volume_balance(y.as_slice()),
        divergence,
        rows: Vec::new(),
        load_model: LoadModel::Table,
        phase_seconds: None,
        interrupted,
        chamber_extrema: chamber_extrema(ws.extrema()),
    }
}

/// The quantity and location of state component `index` of a stand-alone run.
fn state_name(circuit: &Circuit, index: usize) -> (String, String) {
    let quantity = match index {
        THETA => "swing angle",
        OMEGA => "swing speed",
        i => circuit.layout.name(i).unwrap_or("state"),
    };
    (quantity.into(), format!("state component {index}"))
}
