//! The coupled run with the contact load model: the hydraulic actuator drives
//! the sprag cam of the rapier mechanism, whose contacts produce the load.
//!
//! [`Coupled::step`] is one mechanical step of length `dt` (`mechanism.step_s`; where
//! the valve train is quiet, `mechanism.quiet_step_s`, see [`valve_stays_closed`]), in these
//! phases, each timed in [`PhaseSeconds`]:
//!
//! 1. **controls** — mode commands due by now go to the valve (and become events);
//! 2. **hydraulics** — the actuator advances over `dt` with the sprag body's θ, θ' held
//!    ([`Actuator::advance`]) and returns the drive torque `T₀`; one implicit-Euler
//!    sensitivity step of the circuit ([`Actuator::sensitivity`]) gives the hydraulic
//!    stiffness `k = −∂T/∂θ` and damping `c = −∂T/∂θ'` over the step;
//! 3. **torques** — `T₀` is applied to the sprag body explicitly and the linear part
//!    `k(θ₀ − θ) + c(θ'₀ − θ')` implicitly, as a force-based position motor that rapier
//!    integrates with the contacts (an explicit coupling is unstable: the damping time
//!    `I/c` ≈ 3e-5 s is below the step, and oil trapped behind a closed check valve is a
//!    spring with `ω_n·dt ≈ 2`); springs at mid-step ([`Mechanism::apply`]);
//! 4. **rapier** — one step of the whole mechanism;
//! 5. **read-out** — poses, contact points and forces, the step's load on the sprag cam
//!    ([`StepReading`]);
//! 6. **audit** — the step joins the row's load audit ([`RowAudit`]); valve separation
//!    (the valve off its seat touching neither the intermediate cam nor the seat); the
//!    mechanism's limits (finite poses, penetration below `mechanism.max_penetration_mm`);
//!    on the output grid the self-lock state from the poses;
//! 7. **row** — on the output grid (or when the run stops) the output [`Sample`] and
//!    the [`MechanismRow`], their limits (chamber pressures, swing) and the events since
//!    the previous row ([`EventDetector`]); the row tells the [`CommandClock`] whether
//!    the switch before holds its lock (`control.advance_when_held`).
//!
//! The run stops with a [`Divergence`] when the actuator's integrator fails (no row
//! then), or a limit is broken (the row that broke it is kept); everything up to that
//! row is kept. Valve-open events (for the summary and the audit) are the rows with the
//! valve more than [`VALVE_OPEN_M`] off its seat.

use std::sync::Arc;
use std::time::Instant;

use super::commands::{CommandClock, REST_SWING_SPEED_RAD_S, locked_rest, rest};
use super::quiet::valve_stays_closed;
use super::run::{
    Command, Divergence, Event, EventDetector, EventKind, LoadModel, PhaseSeconds, RunOutput,
    RunSetup, Sample, VALVE_OPEN_M, diagnose_integrator, limits,
};
use crate::geometry::{Outline, SupportMap};
use crate::hydraulics::{Actuator, CircuitOutput, Mode};
use crate::mechanism::{
    LoadAudit, Mechanism, MechanismError, MechanismRow, MechanismSetup, Pair, RowAudit, StepReading,
};

/// A command whose time is within this of the step's start time is due at that step
/// (s): the step times are whole multiples of `dt`, the command times decimal numbers.
pub const COMMAND_TIME_TOLERANCE_S: f64 = 1e-12;

/// How many camshaft revolutions after a valve separation began a stop is still blamed
/// on it: a valve that floats lands hard at every event or every other one, and the
/// load it throws at the sprag cam builds up over a few events before it trips a limit
/// (at 11 000 rpm the trapped oil's pressure passed 1 MPa two revolutions after the
/// last separation). At the design speeds no valve separates at all.
pub const SEPARATION_BLAME_REVOLUTIONS: f64 = 3.0;

/// What a step produced.
#[derive(Debug, Clone)]
pub struct StepOutcome {
    /// The output row, when the step ends on the output grid or the run stops after it.
    pub row: Option<(Sample, MechanismRow)>,
    /// Why the run stops after this step.
    pub stop: Option<Divergence>,
}

/// Fastest swing speed at which a step may be quiet (rad/s): the sprag cam at rest in
/// its commanded lock (the swing within the response band of the commanded mode's lock
/// is asked too, so that the start of a switch, before the rotor moves, is not quiet). While the actuator drives the cam the hydraulics and the rotor are coupled
/// too stiffly for a longer step (trapped oil behind the closed check valve, the
/// hydraulic damping): measured on the reference, a quiet step during the switches
/// moved the middle → high response by 11 % and made the check valve chatter.
pub const QUIET_SWING_SPEED_RAD_S: f64 = REST_SWING_SPEED_RAD_S;

/// The coupled model's state.
pub struct Coupled<'a> {
    setup: &'a RunSetup,
    /// The rapier mechanism.
    pub mech: Mechanism,
    /// The hydraulic actuator.
    pub actuator: Actuator,
    mode: Mode,
    /// The commands and the end, as given.
    clock: CommandClock,
    /// Fine steps (`mechanism.step_s`) taken.
    steps: usize,
    per_row: usize,
    /// Fine steps of the whole run.
    n_steps: usize,
    /// The quiet step in fine steps (`MechanismSetup::quiet_multiple`; 1: off).
    quiet_multiple: u64,
    last_out: Option<CircuitOutput>,
    last_drive: f64,
    separated: bool,
    /// Whether the last output row's lock state was held by friction alone.
    friction_held: bool,
    /// When the current or last valve separation started (s).
    separation_started: Option<f64>,
    audit: RowAudit,
    detector: EventDetector,
    previous: Sample,
    /// Events so far.
    pub events: Vec<Event>,
    /// Wall time per phase so far.
    pub times: PhaseSeconds,
}

impl<'a> Coupled<'a> {
    /// Builds the model at rest in the setup's initial mode; returns it with its first
    /// output row (the state before the first step). `sprag`: the sprag cam's outline,
    /// `map`: its support map.
    pub fn new(
        setup: &'a RunSetup,
        mech: &MechanismSetup,
        sprag: &Outline,
        map: &Arc<SupportMap>,
    ) -> Result<(Self, Sample, MechanismRow), MechanismError> {
        let mech = Mechanism::new(mech, sprag, map, &setup.rotor, setup.initial_swing)?;
        let actuator = Actuator::new(
            setup.circuit.clone(),
            setup.initial_mode,
            setup.integrator,
            setup.initial_step,
        );
        let reading = mech.reading();
        let row = MechanismRow {
            audit: LoadAudit::instant(&reading.load),
            lock: mech.lock_state(),
            reading,
        };
        let per_row = (setup.output_step / mech.setup().rig.dt).round().max(1.0) as usize;
        let n_steps = (setup.t_end / mech.setup().rig.dt).round() as usize;
        let quiet_multiple = mech.setup().quiet_multiple;
        let first = sample(setup, &actuator, setup.initial_mode, None, 0.0, &row);
        let model = Self {
            setup,
            audit: RowAudit::starting_at(&row.reading),
            mech,
            actuator,
            mode: setup.initial_mode,
            clock: CommandClock::new(setup, &setup.schedule),
            steps: 0,
            per_row,
            n_steps,
            quiet_multiple,
            last_out: None,
            last_drive: 0.0,
            separated: false,
            friction_held: row.lock.as_ref().is_some_and(|l| l.friction_held),
            separation_started: None,
            detector: EventDetector::new(setup),
            previous: first,
            events: Vec::new(),
            times: PhaseSeconds::default(),
        };
        Ok((model, first, row))
    }

    /// Simulated time (s).
    pub fn t(&self) -> f64 {
        self.mech.t
    }

    /// Whether every fine step of the run is done, or the run ended early (its last
    /// switch held, `control.advance_when_held`).
    pub fn finished(&self) -> bool {
        self.steps >= self.n_steps || self.clock.ended()
    }

    /// The mode commands at the times they were given, then those not reached.
    pub fn commands(&self) -> &[Command] {
        self.clock.commands()
    }

    /// Whether the sprag cam rests in the commanded mode's lock: the swing within its
    /// response band and slower than [`QUIET_SWING_SPEED_RAD_S`].
    fn at_rest_in_lock(&self) -> bool {
        let (theta, omega) = self.mech.sprag_state();
        omega.abs() <= QUIET_SWING_SPEED_RAD_S
            && (theta - self.setup.target(self.mode)).abs() <= self.setup.response_band
    }

    /// Whether the valve stays closed over the next `q` fine steps: not separated, seated
    /// at the last row, and closed over them by the contour ([`valve_stays_closed`]).
    fn closed_over(&self, q: usize) -> bool {
        if self.separated || self.previous.valve_lift > 0.1 * VALVE_OPEN_M {
            return false;
        }
        let ms = self.mech.setup();
        let dt = ms.rig.dt;
        let t0 = self.steps as f64 * dt;
        let t1 = (self.steps + q) as f64 * dt;
        let psi = self.mech.lever_angle();
        let pivot = ms.pivot_at(self.mech.retainer_h());
        valve_stays_closed(ms, pivot, psi, t0, t1)
    }

    /// The next step's length in fine steps: the quiet step where it starts on its own
    /// grid, fits the run, holds no command, starts with the valve seated and the sprag
    /// cam at rest in its lock, and the valve stays closed over it
    /// ([`valve_stays_closed`]); else 1.
    fn step_multiple(&self) -> u64 {
        let q = self.quiet_multiple as usize;
        if q <= 1 {
            return 1;
        }
        let dt = self.mech.setup().rig.dt;
        let t1 = (self.steps + q) as f64 * dt;
        let command_inside = self
            .clock
            .next()
            .is_some_and(|c| c.t_s < t1 + COMMAND_TIME_TOLERANCE_S);
        if !self.steps.is_multiple_of(q)
            || self.steps + q > self.n_steps
            || command_inside
            || !self.at_rest_in_lock()
        {
            return 1;
        }
        if self.closed_over(q) { q as u64 } else { 1 }
    }

    /// One mechanical step: the phases of the module docs, top to bottom.
    pub fn step(&mut self) -> StepOutcome {
        let mut clock = Instant::now();
        let mut lap = |bucket: &mut f64| {
            let now = Instant::now();
            *bucket += (now - clock).as_secs_f64();
            clock = now;
        };
        let t = self.mech.t;
        let multiple = self.step_multiple();
        if self.quiet_multiple > 1 {
            self.mech.set_step_multiple(multiple);
        }
        let dt = self.mech.world.integration_parameters.dt;

        // 1. controls
        while let Some(c) = self.clock.take_due(t, COMMAND_TIME_TOLERANCE_S) {
            self.events.push(Event {
                t_s: c.t_s,
                kind: EventKind::ModeCommand {
                    from: self.mode,
                    to: c.mode,
                },
            });
            self.actuator.command(c.mode);
            self.mode = c.mode;
        }
        lap(&mut self.times.controls);

        // 2. hydraulics with the body's θ, θ', and the linearisation over the step
        let (theta, omega) = self.mech.sprag_state();
        let out = match self.actuator.advance(t, dt, theta, omega) {
            Ok(out) => out,
            Err(e) => {
                let circuit = self.actuator.circuit();
                let stop = diagnose_integrator(e, |index| {
                    (
                        circuit.layout.name(index).unwrap_or("state").into(),
                        format!("hydraulic state component {index}"),
                    )
                });
                return StepOutcome {
                    row: None,
                    stop: Some(stop),
                };
            }
        };
        let (dtheta, domega) = self.actuator.sensitivity(t + dt, dt, theta, omega);
        let (k, c) = ((-dtheta).max(0.0), (-domega).max(0.0));
        lap(&mut self.times.hydraulics);

        // 3. torques
        self.mech.apply(out.drive_torque, k, c);
        self.last_out = Some(out);
        self.last_drive = out.drive_torque;
        lap(&mut self.times.torques);

        // 4. rapier
        let theta_before = self.mech.step_rapier();
        self.steps += multiple as usize;
        lap(&mut self.times.rapier);

        // 5. read-out
        let reading = self.mech.read(theta_before);
        lap(&mut self.times.read_out);

        // 6. audit: the row's load audit, valve separation, the mechanism's limits
        self.audit.add(&reading);
        self.detect_separation(&reading);
        let mech_fail = mechanism_limits(self.mech.setup(), &reading);
        let on_row = self.steps.is_multiple_of(self.per_row) || mech_fail.is_some();
        let lock = on_row.then(|| self.mech.lock_state());
        lap(&mut self.times.audit);
        if !on_row {
            return StepOutcome {
                row: None,
                stop: None,
            };
        }

        // 7. row
        let row = MechanismRow {
            audit: self.audit.take(),
            lock: lock.flatten(),
            reading,
        };
        self.detect_friction_hold(&row);
        let s = sample(
            self.setup,
            &self.actuator,
            self.mode,
            self.last_out,
            self.last_drive,
            &row,
        );
        let stop = mech_fail
            .or_else(|| limits(self.setup, &s))
            .map(|d| self.with_separation(d));
        if stop.is_none() {
            self.detector
                .observe(self.setup, &self.previous, &s, &mut self.events);
            let locked = row.lock.as_ref().is_some_and(|l| l.locked);
            let at = locked_rest(rest(self.setup, &s), &s, locked);
            self.clock.observe(s.t, at, s.valve_open);
        }
        self.previous = s;
        lap(&mut self.times.row);
        StepOutcome {
            row: Some((s, row)),
            stop,
        }
    }

    /// A stop during a valve separation or within [`SEPARATION_BLAME_REVOLUTIONS`]
    /// camshaft revolutions after one began names it as the likely cause (valve float:
    /// the springs cannot hold the valve train at this speed).
    fn with_separation(&self, mut d: Divergence) -> Divergence {
        let revolution = std::f64::consts::TAU / self.mech.setup().cam_speed.abs();
        if let Some(t0) = self.separation_started
            && (self.separated || d.t_s - t0 < SEPARATION_BLAME_REVOLUTIONS * revolution)
        {
            let t0 = super::run::grid_time(t0, self.mech.setup().rig.dt);
            d.detail.push_str(&format!(
                "; the valve had lost contact with the intermediate cam and the seat at t = {t0} s (valve float: the springs cannot hold the valve train at this speed), the likely cause"
            ));
        }
        d
    }

    /// Friction hold: the row's lock state held by friction alone (not self-locked); its
    /// start and end become events.
    fn detect_friction_hold(&mut self, row: &MechanismRow) {
        let lock = row.lock.as_ref();
        let held = lock.is_some_and(|l| l.friction_held);
        if held != self.friction_held {
            let swing = row.reading.theta;
            self.events.push(Event {
                t_s: row.reading.t,
                kind: if held {
                    EventKind::FrictionHoldStart {
                        swing,
                        outside: lock.map_or(0.0, |l| -l.margin),
                    }
                } else {
                    EventKind::FrictionHoldEnd { swing }
                },
            });
            self.friction_held = held;
        }
    }

    /// Valve separation: the valve off its seat touching neither the intermediate cam nor
    /// the seat; its start and end become events.
    fn detect_separation(&mut self, r: &StepReading) {
        let off_seat = r.valve_lift > VALVE_OPEN_M;
        let separated = off_seat
            && r.pair_force[Pair::IntermediateTappet] == 0.0
            && r.pair_force[Pair::ValveSeat] == 0.0;
        if separated != self.separated {
            let lift = r.valve_lift;
            self.events.push(Event {
                t_s: r.t,
                kind: if separated {
                    EventKind::ValveSeparationStart { lift }
                } else {
                    EventKind::ValveSeparationEnd { lift }
                },
            });
            if separated {
                self.separation_started = Some(r.t);
            }
            self.separated = separated;
        }
    }
}

/// The output row for the mechanism row `row` of the current state: the actuator's
/// state, its last output `out` (evaluated now if there is none yet) and drive torque
/// `drive`, in mode `mode`.
fn sample(
    setup: &RunSetup,
    actuator: &Actuator,
    mode: Mode,
    out: Option<CircuitOutput>,
    drive: f64,
    row: &MechanismRow,
) -> Sample {
    let circuit = actuator.circuit();
    let l = &circuit.layout;
    let y = actuator.state();
    let r = &row.reading;
    let out = out.unwrap_or_else(|| {
        let mut dy = vec![0.0; y.len()];
        circuit.eval(r.theta, r.omega, y, mode.spool(), &mut dy)
    });
    Sample {
        t: r.t,
        crank: setup.crank.angle(r.t),
        theta: r.theta,
        omega: r.omega,
        valve_lift: r.valve_lift,
        pivot: r.retainer_h,
        chambers: l.chambers.map(|i| y[i]),
        lines: l.lines.map(|i| y[i]),
        spool: y[l.spool],
        check: y[l.check],
        torque_drive: drive,
        torque_load: row.audit.contact,
        force: row.audit.normal_force,
        valve_open: r.valve_lift > VALVE_OPEN_M,
        out,
        mode,
    }
}

/// The first limit of the mechanism a step breaks: a non-finite pose, a contact deeper
/// than `mechanism.max_penetration_mm`.
fn mechanism_limits(setup: &MechanismSetup, r: &StepReading) -> Option<Divergence> {
    for (body, p) in r.poses.iter() {
        if !(p.p.x.is_finite() && p.p.y.is_finite() && p.angle.is_finite()) {
            return Some(Divergence {
                t_s: r.t,
                quantity: "pose".into(),
                location: format!("body {body}"),
                detail: "non-finite position or angle".into(),
            });
        }
    }
    for (pair, &d) in r.penetration.iter() {
        if !(d <= setup.max_penetration) {
            return Some(Divergence {
                t_s: r.t,
                quantity: "penetration".into(),
                location: format!("contact pair {pair}"),
                detail: format!(
                    "{:.4} mm exceeds the limit mechanism.max_penetration_mm = {} mm",
                    d * 1e3,
                    setup.max_penetration * 1e3
                ),
            });
        }
    }
    None
}

/// Runs the setup with the contact load model. `progress` is called with the simulated
/// time after each output row; when it returns false the run stops there (interrupted,
/// every row up to then complete).
pub fn run_contact(
    setup: &RunSetup,
    mech: &MechanismSetup,
    sprag: &Outline,
    map: &Arc<SupportMap>,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<RunOutput, MechanismError> {
    let (mut model, first, first_row) = Coupled::new(setup, mech, sprag, map)?;
    let mut samples = vec![first];
    let mut rows = vec![first_row];
    let mut divergence = None;
    let mut interrupted = false;
    while !model.finished() {
        let step = model.step();
        if let Some((s, row)) = step.row {
            samples.push(s);
            rows.push(row);
            if step.stop.is_none() && !progress(model.t()) {
                interrupted = true;
                break;
            }
        }
        if step.stop.is_some() {
            divergence = step.stop;
            break;
        }
    }
    let mut events = std::mem::take(&mut model.events);
    if let Some(d) = &divergence {
        events.push(Event {
            t_s: d.t_s,
            kind: EventKind::Diverged(d.clone()),
        });
    }
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(RunOutput {
        samples,
        events,
        commands: model.commands().to_vec(),
        stats: model.actuator.stats,
        max_step_s: None,
        volume: model
            .actuator
            .circuit()
            .volume_balance(model.actuator.state()),
        divergence,
        rows,
        load_model: LoadModel::Contact,
        phase_seconds: Some(model.times),
        interrupted,
        chamber_extrema: model.actuator.chamber_extrema(),
    })
}
