//! The coupled run with the contact load model (SPEC §5, issue 4): the hydraulic
//! actuator drives the sprag cam of the rapier mechanism, whose contacts produce the load.
//!
//! [`step`] is one mechanical step of length `dt` (`mechanism.step_s`), in these phases:
//!
//! 1. **controls** — mode commands due by now go to the valve;
//! 2. **hydraulics** — the actuator advances over `dt` with the sprag body's θ, θ' held
//!    ([`Actuator::advance`]) and returns the drive torque `T₀`; two probe advances
//!    from clones (θ + δθ and θ' + δω) give the hydraulic stiffness `k = −∂T/∂θ` and
//!    damping `c = −∂T/∂θ'` over the step;
//! 3. **torques** — `T₀` is applied to the sprag body explicitly and the linear part
//!    `k(θ₀ − θ) + c(θ'₀ − θ')` implicitly, as a force-based position motor that rapier
//!    integrates with the contacts (an explicit coupling is unstable: the damping time
//!    `I/c` ≈ 3e-5 s is below the step, and oil trapped behind a closed check valve is a
//!    spring with `ω_n·dt ≈ 2`); springs at mid-step ([`Mechanism::apply`]);
//! 4. **rapier** — one step of the whole mechanism;
//! 5. **read** — contacts, the load torque three ways (self-lock from the poses is
//!    evaluated on the output grid, where it is logged);
//! 6. **record** — on the output grid a [`Sample`] (as the table model writes) and a
//!    [`Frame`]; the load audit of a frame is the mean over the steps since the previous
//!    row, its power balance `−Σ F_n Δ(h + δ) / Σ Δθ` over the same steps, `δ` the
//!    contact's penetration (the compliant contact sinks by up to a few tenths of a µm
//!    as the force rises, which is not work done on the cam); NaN when the sprag cam
//!    turned less than [`crate::mechanism::POWER_MIN_TURN_RAD`] over the row.
//!
//! The run stops with a [`Divergence`] when a state is not finite, a contact penetrates
//! deeper than `mechanism.max_penetration_mm` or a chamber pressure passes
//! `sim.max_pressure_mpa`; everything up to that row is kept.
//!
//! Valve-open events (for the summary and the audit) are the rows with the valve more
//! than [`VALVE_OPEN_M`] off its seat; a valve separation is a step with the valve off
//! its seat and touching neither the intermediate cam nor the seat.

use super::standalone::{
    Divergence, Event, RunOutput, RunSetup, Sample, diagnose_actuator, limits, log_events,
};
use crate::geometry::Outline;
use crate::hydraulics::{Actuator, CircuitOutput, IntegratorError, Mode};
use crate::mechanism::{BODIES, Frame, Mechanism, MechanismError, MechanismSetup, PAIRS};

/// Wall time spent in each phase of a contact run (s). Varies from run to run: it is
/// reported by `vvl run`'s text summary and the benchmark, never in the JSON outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PhaseSeconds {
    /// Controls + hydraulic advance + linearisation.
    pub hydraulics: f64,
    /// Torques and springs applied, rapier step.
    pub rapier: f64,
    /// Contact read-out and the load audit.
    pub read: f64,
    /// Self-lock from the poses, output rows and limits (on the output grid).
    pub self_lock_and_rows: f64,
}

/// Valve lift above which the valve counts as open (m).
pub const VALVE_OPEN_M: f64 = 10e-6;

/// The coupled model's state.
pub struct Coupled {
    /// The rapier mechanism.
    pub mech: Mechanism,
    /// The hydraulic actuator.
    pub actuator: Actuator,
    mode: Mode,
    next_command: usize,
    last_out: Option<CircuitOutput>,
    last_drive: f64,
    separated: bool,
}

/// Per-step accumulators of the load audit between output rows.
#[derive(Default)]
struct Audit {
    n: usize,
    contact: f64,
    geometric: f64,
    normal: f64,
    work: f64,
    turn: f64,
    contact_work: f64,
}

impl Coupled {
    /// Builds the model at rest in the setup's initial mode.
    pub fn new(
        setup: &RunSetup,
        mech: &MechanismSetup,
        sprag: &Outline,
    ) -> Result<Self, MechanismError> {
        let mech = Mechanism::new(mech, sprag, &setup.rotor, setup.initial_swing)?;
        let actuator = Actuator::new(
            setup.circuit.clone(),
            setup.initial_mode,
            setup.integrator,
            setup.initial_step,
        );
        Ok(Self {
            mech,
            actuator,
            mode: setup.initial_mode,
            next_command: 0,
            last_out: None,
            last_drive: 0.0,
            separated: false,
        })
    }

    /// Simulated time (s).
    pub fn t(&self) -> f64 {
        self.mech.t
    }

    /// One mechanical step (the phases of the module docs); mode commands become events.
    pub fn step(
        &mut self,
        setup: &RunSetup,
        events: &mut Vec<Event>,
    ) -> Result<Frame, IntegratorError> {
        self.step_timed(setup, events, &mut PhaseSeconds::default())
    }

    /// [`Self::step`], adding the wall time of its phases to `times`.
    pub fn step_timed(
        &mut self,
        setup: &RunSetup,
        events: &mut Vec<Event>,
        times: &mut PhaseSeconds,
    ) -> Result<Frame, IntegratorError> {
        let clock = std::time::Instant::now();
        let t = self.mech.t;
        let dt = self.mech.world.integration_parameters.dt;
        // 1. controls
        while let Some(c) = setup.schedule.get(self.next_command)
            && c.t_s <= t + 1e-12
        {
            events.push(Event {
                t_s: c.t_s,
                kind: "mode_command",
                detail: format!("{} → {}", self.mode.name(), c.mode.name()),
            });
            self.actuator.command(c.mode);
            self.mode = c.mode;
            self.next_command += 1;
        }
        // 2. hydraulics with the body's θ, θ', and the linearisation over the step
        let (theta, omega) = self.mech.sprag_state();
        let out = self.actuator.advance(t, dt, theta, omega)?;
        let t0 = out.drive_torque;
        let (dtheta, domega) = self.actuator.sensitivity(t + dt, dt, theta, omega);
        let (k, c) = ((-dtheta).max(0.0), (-domega).max(0.0));
        let t_hyd = clock.elapsed().as_secs_f64();
        // 3. torques
        self.mech.apply(t0, k, c);
        self.last_out = Some(out);
        self.last_drive = t0;
        // 4. rapier, 5. read
        let (frame, t_rapier) = self.mech.step_timed();
        times.hydraulics += t_hyd;
        times.rapier += t_rapier;
        times.read += clock.elapsed().as_secs_f64() - t_hyd - t_rapier;
        // valve separation
        let off_seat = frame.valve_lift > VALVE_OPEN_M;
        let separated = off_seat && frame.pair_force[1] == 0.0 && frame.pair_force[3] == 0.0;
        if separated != self.separated {
            events.push(Event {
                t_s: frame.t,
                kind: if separated {
                    "valve_separation_start"
                } else {
                    "valve_separation_end"
                },
                detail: format!("valve lift {:.3} mm", frame.valve_lift * 1e3),
            });
            self.separated = separated;
        }
        Ok(frame)
    }

    /// The output row for the current state (after a step).
    pub fn sample(&self, setup: &RunSetup, frame: &Frame) -> Sample {
        let circuit = self.actuator.circuit();
        let l = &circuit.layout;
        let y = self.actuator.state();
        let out = self.last_out.unwrap_or_else(|| {
            let mut dy = vec![0.0; y.len()];
            circuit.eval(frame.theta, frame.omega, y, self.mode.spool(), &mut dy)
        });
        Sample {
            t: frame.t,
            crank: setup.load.crank(frame.t),
            theta: frame.theta,
            omega: frame.omega,
            valve_lift: frame.valve_lift,
            pivot: frame.retainer_h,
            chambers: l.chambers.map(|i| y[i]),
            lines: l.lines.map(|i| y[i]),
            spool: y[l.spool],
            check: y[l.check],
            torque_drive: self.last_drive,
            torque_load: frame.load.contact,
            force: frame.load.normal_force,
            valve_open: frame.valve_lift > VALVE_OPEN_M,
            out,
            mode: self.mode,
        }
    }
}

fn mechanism_limits(setup: &MechanismSetup, f: &Frame) -> Option<Divergence> {
    for (k, p) in f.poses.iter().enumerate() {
        if !(p.p.x.is_finite() && p.p.y.is_finite() && p.angle.is_finite()) {
            return Some(Divergence {
                t_s: f.t,
                quantity: "pose".into(),
                location: format!("body {}", BODIES[k]),
                detail: "non-finite position or angle".into(),
            });
        }
    }
    for (k, &d) in f.penetration.iter().enumerate() {
        if !(d <= setup.max_penetration) {
            return Some(Divergence {
                t_s: f.t,
                quantity: "penetration".into(),
                location: format!("contact pair {}", PAIRS[k]),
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
/// time after each output row.
pub fn run_contact(
    setup: &RunSetup,
    mech: &MechanismSetup,
    sprag: &Outline,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, MechanismError> {
    let mut model = Coupled::new(setup, mech, sprag)?;
    let dt = mech.rig.dt;
    let per_row = (setup.output_step / dt).round().max(1.0) as usize;
    let n_steps = (setup.t_end / dt).round() as usize;
    let mut events = Vec::new();
    let mut first = model.mech.frame();
    first.lock = model.mech.lock_state();
    let mut samples = vec![model.sample(setup, &first)];
    let mut frames = vec![first];
    let mut divergence = None;
    let mut audit = Audit::default();
    // The retainer's height plus the contact's penetration: the support height of the
    // cam, with the compliance of the contact taken out of the power balance.
    let mut h_geom = frames[0].retainer_h + frames[0].penetration[2];
    let mut times = PhaseSeconds::default();
    for n in 1..=n_steps {
        let (theta_before, _) = model.mech.sprag_state();
        let mut frame = match model.step_timed(setup, &mut events, &mut times) {
            Ok(f) => f,
            Err(e) => {
                divergence = Some(diagnose_actuator(model.actuator.circuit(), e));
                break;
            }
        };
        audit.n += 1;
        audit.contact += frame.load.contact;
        audit.geometric += frame.load.geometric;
        audit.normal += frame.load.normal_force;
        let h_now = frame.retainer_h + frame.penetration[2];
        audit.work -= frame.load.normal_force * (h_now - h_geom);
        h_geom = h_now;
        audit.turn += frame.theta - theta_before;
        audit.contact_work += frame.load.contact * (frame.theta - theta_before);
        let mech_fail = mechanism_limits(mech, &frame);
        if n % per_row == 0 || mech_fail.is_some() {
            let clock = std::time::Instant::now();
            let a = std::mem::take(&mut audit);
            let m = a.n.max(1) as f64;
            frame.load.contact = a.contact / m;
            frame.load.geometric = a.geometric / m;
            frame.load.normal_force = a.normal / m;
            let turned = a.turn.abs() >= crate::mechanism::POWER_MIN_TURN_RAD;
            frame.load.power = if turned { a.work / a.turn } else { f64::NAN };
            frame.load.contact_over_turn = if turned {
                a.contact_work / a.turn
            } else {
                f64::NAN
            };
            frame.load.turn = a.turn;
            frame.load.work_on_cam = a.contact_work;
            frame.load.work_on_retainer = a.work;
            frame.lock = model.mech.lock_state();
            let s = model.sample(setup, &frame);
            let fail = mech_fail.or_else(|| limits(setup, &s));
            if fail.is_none() {
                log_events(setup, samples.last(), &s, &mut events);
            }
            samples.push(s);
            frames.push(frame);
            times.self_lock_and_rows += clock.elapsed().as_secs_f64();
            if let Some(d) = fail {
                divergence = Some(d);
                break;
            }
            progress(model.t());
        }
    }
    if let Some(d) = &divergence {
        events.push(Event {
            t_s: d.t_s,
            kind: "diverged",
            detail: d.to_string(),
        });
    }
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(RunOutput {
        samples,
        events,
        stats: model.actuator.stats,
        volume: model
            .actuator
            .circuit()
            .volume_balance(model.actuator.state()),
        divergence,
        frames,
        load_model: super::LoadModel::Contact,
        phase_seconds: Some(times),
    })
}
