//! What a run is, beneath both load models: its validated setup ([`RunSetup`]), its
//! output rows ([`Sample`]), what happened ([`Event`] of an [`EventKind`]), why it
//! stopped early ([`Divergence`]), and its result ([`RunOutput`]); the physical limits
//! checked on every row ([`limits`]) and the detection of events between rows
//! ([`EventDetector`]).
//!
//! A run is a function of its setup: no global state, deterministic (the same setup
//! gives bit-identical rows), cheap to start.

use serde::Serialize;

use crate::hydraulics::{
    Chamber, ChamberExtrema, CircuitOutput, CircuitParams, Dirk, IntegratorError, Line, Mode,
    PerChamber, PerLine, RotorDynamics, Stats, VolumeBalance,
};
use crate::mechanism::MechanismRow;

/// The engine's crank angle against time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crank {
    /// Crank speed (rad/s).
    pub speed: f64,
    /// Crank angle at t = 0 (rad).
    pub start: f64,
}

impl Crank {
    /// Crank angle (rad, unwrapped) at time `t`.
    pub fn angle(&self, t: f64) -> f64 {
        self.start + self.speed * t
    }
}

/// The load model of a run (`load.model`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum LoadModel {
    /// `T = F(t)·x(θ)` from the table (the paper's model).
    Table,
    /// The rapier mechanism's contact torque.
    Contact,
}

impl LoadModel {
    /// The scene name.
    pub fn name(self) -> &'static str {
        match self {
            LoadModel::Table => "table",
            LoadModel::Contact => "contact",
        }
    }
}

/// A mode command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Command {
    /// Time (s).
    pub t_s: f64,
    /// Commanded mode.
    pub mode: Mode,
}

/// Everything a run needs, validated (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct RunSetup {
    /// Scene name.
    pub name: String,
    /// Circuit parameters.
    pub circuit: CircuitParams,
    /// Rotor dynamics.
    pub rotor: RotorDynamics,
    /// The engine's crank angle.
    pub crank: Crank,
    /// Lock target angles (rad) of high, middle, low.
    pub targets: [f64; 3],
    /// Mode at t = 0.
    pub initial_mode: Mode,
    /// Swing angle at t = 0 (rad), at rest.
    pub initial_swing: f64,
    /// Mode commands, in time order.
    pub schedule: Vec<Command>,
    /// `control.advance_when_held`: each command after the first, and the end, as soon
    /// as the switch before has held its lock through a valve event
    /// ([`super::CommandClock`]).
    pub advance_when_held: bool,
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
    /// `sim.dense_output`: the table-load run takes its rows from the integrator's dense
    /// output ([`crate::hydraulics::DenseStep`]) instead of stopping at each
    /// ([`super::run`], the stand-alone run).
    pub dense_output: bool,
}

impl RunSetup {
    /// Target angle (rad) of a mode.
    pub fn target(&self, mode: Mode) -> f64 {
        self.targets[mode.index()]
    }

    /// Whether the swing `theta` rests on the end stop of an end lock `mode` (high at
    /// θ_min, low at θ_max, the locks' angles): within [`END_STOP_REST_RAD`] of it. The
    /// actuator presses the cam onto that stop in that mode, where it trembles between
    /// rows without leaving it, so the command clock counts it at rest there
    /// ([`super::rest`]).
    pub fn on_end_stop(&self, mode: Mode, theta: f64) -> bool {
        mode != Mode::Middle && (theta - self.target(mode)).abs() <= END_STOP_REST_RAD
    }
}

/// How close to its end stop the swing counts as resting on it (rad): 0.01°, ten times
/// the stop's compliance under the valve train's load (measured: 1e-4–4e-6° at 0.2 N·m).
pub const END_STOP_REST_RAD: f64 = 0.01 * std::f64::consts::PI / 180.0;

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
    /// Chamber pressures (Pa gauge).
    pub chambers: PerChamber<f64>,
    /// Line pressures (Pa gauge).
    pub lines: PerLine<f64>,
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

impl Sample {
    /// Whether the check valve counts as open ([`CHECK_VALVE_OPEN_FRACTION`]).
    pub fn check_valve_open(&self) -> bool {
        self.check >= CHECK_VALVE_OPEN_FRACTION
    }
}

/// Valve lift above which the valve counts as open (m): a valve event is a run of rows
/// with the valve further off its seat than this.
pub const VALVE_OPEN_M: f64 = 10e-6;

/// Opening of the check valve's poppet at and above which it counts as open (for the
/// events and the summary's closures): half way.
pub const CHECK_VALVE_OPEN_FRACTION: f64 = 0.5;

/// What happened.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// The valve was commanded from one mode to another.
    ModeCommand {
        /// Mode before.
        from: Mode,
        /// Commanded mode.
        to: Mode,
    },
    /// The check valve closed (its opening fell below [`CHECK_VALVE_OPEN_FRACTION`]).
    CheckValveClosed {
        /// Chamber b1 pressure (Pa gauge).
        b1_pa: f64,
        /// Line B pressure (Pa gauge).
        line_b_pa: f64,
    },
    /// The check valve opened.
    CheckValveOpened {
        /// Chamber b1 pressure (Pa gauge).
        b1_pa: f64,
        /// Line B pressure (Pa gauge).
        line_b_pa: f64,
    },
    /// The swing entered the response band of the commanded lock.
    LockReached {
        /// The lock.
        mode: Mode,
        /// Swing angle (rad).
        swing: f64,
    },
    /// The swing left the response band of the lock it was at (after a command, or
    /// pushed off).
    LockLost {
        /// The lock it was at.
        mode: Mode,
        /// Swing angle (rad).
        swing: f64,
    },
    /// A chamber came within the cavitation band of the vapour pressure.
    CavitationStart {
        /// The lowest chamber.
        chamber: Chamber,
        /// Its pressure (Pa gauge).
        pressure_pa: f64,
    },
    /// No chamber is within the cavitation band any more.
    CavitationEnd,
    /// The valve left the intermediate cam and the seat (contact load).
    ValveSeparationStart {
        /// Valve lift (m).
        lift: f64,
    },
    /// The valve touches the intermediate cam or the seat again.
    ValveSeparationEnd {
        /// Valve lift (m).
        lift: f64,
    },
    /// The sprag cam came to be held by static friction at the retainer face where it
    /// does not self-lock: its foot lies within μ·h of the contact (contact load, on the
    /// output grid).
    FrictionHoldStart {
        /// Swing angle (rad).
        swing: f64,
        /// The foot's distance outside the contact patch (m).
        outside: f64,
    },
    /// The sprag cam is no longer held by friction alone (it locked, or slid off).
    FrictionHoldEnd {
        /// Swing angle (rad).
        swing: f64,
    },
    /// The run stopped early.
    Diverged(Divergence),
}

impl EventKind {
    /// The kind's name in outputs.
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::ModeCommand { .. } => "mode_command",
            EventKind::CheckValveClosed { .. } => "check_valve_closed",
            EventKind::CheckValveOpened { .. } => "check_valve_opened",
            EventKind::LockReached { .. } => "lock_reached",
            EventKind::LockLost { .. } => "lock_lost",
            EventKind::CavitationStart { .. } => "cavitation_start",
            EventKind::CavitationEnd => "cavitation_end",
            EventKind::ValveSeparationStart { .. } => "valve_separation_start",
            EventKind::ValveSeparationEnd { .. } => "valve_separation_end",
            EventKind::FrictionHoldStart { .. } => "friction_hold_start",
            EventKind::FrictionHoldEnd { .. } => "friction_hold_end",
            EventKind::Diverged(_) => "diverged",
        }
    }

    /// The kind's values in output units, keyed by name with the unit as suffix
    /// (pressures gauge, `_mpa_g`).
    pub fn fields(&self) -> Vec<(&'static str, EventField)> {
        use EventField::{Name, Number};
        let mode = |m: &Mode| Name(m.name().to_string());
        match self {
            EventKind::ModeCommand { from, to } => vec![("from", mode(from)), ("to", mode(to))],
            EventKind::CheckValveClosed { b1_pa, line_b_pa }
            | EventKind::CheckValveOpened { b1_pa, line_b_pa } => vec![
                ("p_b1_mpa_g", Number(b1_pa * 1e-6)),
                ("p_line_b_mpa_g", Number(line_b_pa * 1e-6)),
            ],
            EventKind::LockReached { mode: m, swing } | EventKind::LockLost { mode: m, swing } => {
                vec![("mode", mode(m)), ("swing_deg", Number(swing.to_degrees()))]
            }
            EventKind::CavitationStart {
                chamber,
                pressure_pa,
            } => vec![
                ("chamber", Name(chamber.to_string())),
                ("pressure_mpa_g", Number(pressure_pa * 1e-6)),
            ],
            EventKind::CavitationEnd => vec![],
            EventKind::ValveSeparationStart { lift } | EventKind::ValveSeparationEnd { lift } => {
                vec![("valve_lift_mm", Number(lift * 1e3))]
            }
            EventKind::FrictionHoldStart { swing, outside } => vec![
                ("swing_deg", Number(swing.to_degrees())),
                ("foot_outside_mm", Number(outside * 1e3)),
            ],
            EventKind::FrictionHoldEnd { swing } => {
                vec![("swing_deg", Number(swing.to_degrees()))]
            }
            EventKind::Diverged(d) => vec![
                ("quantity", Name(d.quantity.clone())),
                ("location", Name(d.location.clone())),
            ],
        }
    }

    /// A human-readable detail with the values.
    pub fn detail(&self) -> String {
        match self {
            EventKind::ModeCommand { from, to } => format!("{} → {}", from.name(), to.name()),
            EventKind::CheckValveClosed { b1_pa, line_b_pa }
            | EventKind::CheckValveOpened { b1_pa, line_b_pa } => format!(
                "b1 at {:.3} MPa, line B at {:.3} MPa",
                b1_pa * 1e-6,
                line_b_pa * 1e-6
            ),
            EventKind::LockReached { mode, swing } | EventKind::LockLost { mode, swing } => {
                format!("{} at {:.3}°", mode.name(), swing.to_degrees())
            }
            EventKind::CavitationStart {
                chamber,
                pressure_pa,
            } => format!("chamber {chamber} at {:.4} MPa", pressure_pa * 1e-6),
            EventKind::CavitationEnd => String::new(),
            EventKind::ValveSeparationStart { lift } | EventKind::ValveSeparationEnd { lift } => {
                format!("valve lift {:.3} mm", lift * 1e3)
            }
            EventKind::FrictionHoldStart { swing, outside } => format!(
                "at {:.3}°, the foot {:.3} mm outside the contact",
                swing.to_degrees(),
                outside * 1e3
            ),
            EventKind::FrictionHoldEnd { swing } => format!("at {:.3}°", swing.to_degrees()),
            EventKind::Diverged(d) => d.to_string(),
        }
    }
}

/// Something that happened, for the summary and the recording's event log. Serialised
/// as `{t_s, kind, <the kind's fields in output units>, detail}`: the fields are typed
/// numbers and names ([`EventKind::fields`]), `detail` the same as one line of text.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time (s).
    pub t_s: f64,
    /// What.
    pub kind: EventKind,
}

impl Serialize for Event {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap as _;
        let fields = self.kind.fields();
        let mut st = s.serialize_map(Some(3 + fields.len()))?;
        st.serialize_entry("t_s", &self.t_s)?;
        st.serialize_entry("kind", self.kind.name())?;
        for (k, v) in &fields {
            st.serialize_entry(k, v)?;
        }
        st.serialize_entry("detail", &self.kind.detail())?;
        st.end()
    }
}

/// A typed field of an event in the outputs: a number in the unit its key names, or a
/// name.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum EventField {
    /// A number (its unit is the key's suffix).
    Number(f64),
    /// A name (a mode, a chamber).
    Name(String),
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

/// Wall time spent in each named phase of a run's step (s). Varies from run to run: it
/// is reported by `vvl run`'s text summary and the benchmark, never in the JSON outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PhaseSeconds {
    /// 1. Controls: mode commands due go to the valve.
    pub controls: f64,
    /// 2. Hydraulics: the actuator's advance over the step and its linearisation.
    pub hydraulics: f64,
    /// 3. Torques: the drive torque, its implicit part and the springs applied.
    pub torques: f64,
    /// 4. The rapier step.
    pub rapier: f64,
    /// 5. Read-out: poses, contact points and forces, the step's load.
    pub read_out: f64,
    /// 6. Audit: the row's load audit, valve separation, the mechanism's limits, and on
    ///    the output grid the self-lock state from the poses.
    pub audit: f64,
    /// 7. Row: the output row, its limits and events.
    pub row: f64,
}

impl PhaseSeconds {
    /// The phases with their names, in order.
    pub fn named(&self) -> [(&'static str, f64); 7] {
        [
            ("controls", self.controls),
            ("hydraulics", self.hydraulics),
            ("torques", self.torques),
            ("rapier", self.rapier),
            ("read-out", self.read_out),
            ("audit + self-lock", self.audit),
            ("row", self.row),
        ]
    }

    /// The sum over the phases.
    pub fn total(&self) -> f64 {
        self.named().iter().map(|(_, s)| s).sum()
    }
}

/// The result of a run: the rows so far, events, statistics, and the divergence if it
/// stopped early.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Output rows.
    pub samples: Vec<Sample>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// The mode commands at the times they were given (with
    /// `control.advance_when_held` some earlier than scheduled), then those not reached.
    pub commands: Vec<Command>,
    /// Integrator statistics.
    pub stats: Stats,
    /// The longest integrator step the run allowed (s): the stand-alone run's bound,
    /// half its table load's shortest valve event (`TableLoad::longest_step`); `None`
    /// for the contact run, whose calls are one mechanical step each.
    pub max_step_s: Option<f64>,
    /// Oil volume balance at the end.
    pub volume: VolumeBalance,
    /// Set when the run stopped early.
    pub divergence: Option<Divergence>,
    /// The mechanism's part of each output row (contact load model; empty with the
    /// table).
    pub rows: Vec<MechanismRow>,
    /// The load model that produced it.
    pub load_model: LoadModel,
    /// Wall time per phase (contact runs; not part of any output file).
    pub phase_seconds: Option<PhaseSeconds>,
    /// Set when the caller stopped the run early (its progress callback returned false,
    /// e.g. on Ctrl-C): the rows up to then are complete.
    pub interrupted: bool,
    /// The highest and the lowest pressure of each chamber (Pa gauge) at the end of
    /// every accepted integrator step: a pulse shorter than the output step is sampled
    /// by the rows, and caught here ([`crate::hydraulics::Extrema`]); each peak's time
    /// and how long after the chamber's last moment in its cavitation band it came.
    pub chamber_extrema: ChamberExtrema,
}

/// The first physical limit or law a row breaks: a chamber's absolute pressure more than
/// one cavitation band below the vapour pressure, the swing more than
/// [`SWING_STOP_ALLOWANCE_RAD`] past an end stop, a non-finite or runaway chamber
/// pressure (above `sim.max_pressure_mpa`), a non-finite swing.
pub fn limits(setup: &RunSetup, s: &Sample) -> Option<Divergence> {
    // The physical laws a result must obey: the cavitation model holds a draining chamber
    // at the vapour pressure (smoothed over one cavitation band), so an absolute pressure
    // further below it means the solution is wrong, not that the oil is under tension.
    let fluid = &setup.circuit.fluid;
    let p_vapour = fluid.vapour_pressure_pa - fluid.p_atm_pa;
    let floor = p_vapour - setup.circuit.cavitation_band_pa;
    for (c, &p) in s.chambers.iter() {
        if p < floor {
            return Some(Divergence {
                t_s: s.t,
                quantity: "pressure".into(),
                location: format!("chamber {c}"),
                detail: format!(
                    "{:.1} kPa absolute, below the vapour pressure {:.1} kPa by more than the cavitation band {:.1} kPa: the law that a chamber cannot fall below its vapour pressure is broken",
                    (p + fluid.p_atm_pa) * 1e-3,
                    fluid.vapour_pressure_pa * 1e-3,
                    setup.circuit.cavitation_band_pa * 1e-3
                ),
            });
        }
    }
    let (lo, hi) = setup.rotor.swing;
    if s.theta < lo - SWING_STOP_ALLOWANCE_RAD || s.theta > hi + SWING_STOP_ALLOWANCE_RAD {
        return Some(Divergence {
            t_s: s.t,
            quantity: "swing angle".into(),
            location: "rotor".into(),
            detail: format!(
                "{:.3}° is more than {}° outside the end stops {:.1}°…{:.1}°: the stops cannot give that much",
                s.theta.to_degrees(),
                SWING_STOP_ALLOWANCE_RAD.to_degrees(),
                lo.to_degrees(),
                hi.to_degrees()
            ),
        });
    }
    for (c, &p) in s.chambers.iter() {
        if !p.is_finite() || p > setup.max_pressure_pa {
            return Some(Divergence {
                t_s: s.t,
                quantity: "pressure".into(),
                location: format!("chamber {c}"),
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

/// How far the swing may pass an end stop (rad): the stops' compliance under any torque
/// the actuator and the load can produce here is a few hundredths of a degree (1.5 N·m
/// presses 0.04° into the reference's stops), so a degree past a stop means the stop —
/// or the solution — has failed.
pub const SWING_STOP_ALLOWANCE_RAD: f64 = std::f64::consts::PI / 180.0;

/// The diagnosis of an integrator failure, `name` giving the quantity and location of a
/// state component.
pub fn diagnose_integrator(
    e: IntegratorError,
    name: impl Fn(usize) -> (String, String),
) -> Divergence {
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

/// Detects the events between consecutive output rows: the check valve closing and
/// opening, cavitation starting and ending, the commanded lock reached, the lock the
/// swing was at lost.
#[derive(Debug, Clone)]
pub struct EventDetector {
    /// The lock the swing was last at (reached, or the initial one); None after it left.
    held: Option<Mode>,
}

impl EventDetector {
    /// A detector for a run starting at its initial mode's lock.
    pub fn new(setup: &RunSetup) -> Self {
        Self {
            held: Some(setup.initial_mode),
        }
    }

    /// Appends the events from row `p` to row `s` to `events`.
    pub fn observe(&mut self, setup: &RunSetup, p: &Sample, s: &Sample, events: &mut Vec<Event>) {
        let mut push = |kind| events.push(Event { t_s: s.t, kind });
        if p.check_valve_open() != s.check_valve_open() {
            let (b1_pa, line_b_pa) = (s.chambers[Chamber::B1], s.lines[Line::B]);
            push(if s.check_valve_open() {
                EventKind::CheckValveOpened { b1_pa, line_b_pa }
            } else {
                EventKind::CheckValveClosed { b1_pa, line_b_pa }
            });
        }
        if !p.out.cavitating && s.out.cavitating {
            let (chamber, pressure_pa) = lowest_chamber(s);
            push(EventKind::CavitationStart {
                chamber,
                pressure_pa,
            });
        } else if p.out.cavitating && !s.out.cavitating {
            push(EventKind::CavitationEnd);
        }
        let band = setup.response_band;
        let target = setup.target(s.mode);
        if (p.theta - target).abs() > band && (s.theta - target).abs() <= band {
            push(EventKind::LockReached {
                mode: s.mode,
                swing: s.theta,
            });
            self.held = Some(s.mode);
        }
        // Leaving the band of the lock last reached (or of the initial one): after a
        // command, or pushed off. Passing through another lock's band is not losing it.
        if let Some(mode) = self.held {
            let target = setup.target(mode);
            if (p.theta - target).abs() <= band && (s.theta - target).abs() > band {
                push(EventKind::LockLost {
                    mode,
                    swing: s.theta,
                });
                self.held = None;
            }
        }
    }
}

/// The chamber with the lowest pressure and that pressure (Pa gauge).
fn lowest_chamber(s: &Sample) -> (Chamber, f64) {
    s.chambers
        .iter()
        .map(|(c, &p)| (c, p))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((Chamber::A1, 0.0))
}

/// A time measured on the output grid as the decimal it stands for: `t` printed with
/// as many decimals as the output `step` has (at most 12) and read back, so that 1276
/// steps of 0.25 ms read 0.319 s, not 0.31900000000000006 s. Such a time is known to
/// one output step; the rounding moves it by less than 1e-12 s. (Only the summary's
/// times are rounded; the CSV keeps every value exactly.)
pub fn grid_time(t: f64, step: f64) -> f64 {
    let mut decimals = 0usize;
    while decimals < 12 {
        let scaled = step * 10f64.powi(decimals as i32);
        if (scaled.round() - scaled).abs() <= 1e-6 * scaled.max(1.0) {
            break;
        }
        decimals += 1;
    }
    format!("{t:.decimals$}").parse().unwrap_or(t)
}
