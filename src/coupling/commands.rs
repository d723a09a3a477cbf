//! When the mode commands are given and when the run ends: at the schedule's times, or,
//! with `control.advance_when_held`, as soon as the switch before has come to rest in
//! its lock and held it through one complete valve event.
//!
//! **In the lock** at an output row: the swing within the response band of the
//! commanded mode's lock, `|θ − θ_target| ≤ band` (what the summary's response and a
//! valve event's `at_lock` ask); **at rest**: in the lock and slower than
//! [`REST_SWING_SPEED_RAD_S`], `|θ'| ≤ ω_rest` (the test the coupled run's quiet step
//! asks too), or on the end stop of an end lock. **Held**: a row at rest with the valve
//! closed, then rows in the lock with the valve open — at the middle lock with the
//! contact load also self-locked on each of them (the row's lock state: flush on a
//! facet, the foot of the perpendicular inside the patch, [`locked_rest`]; at an end
//! lock the actuator presses the cam onto its stop, see
//! [`crate::coupling::MechanismReport::self_locked`]) — then the first row in the lock
//! with the valve closed again: the cam has carried a whole valve event in its lock, so
//! the switch's response, its held lift and a valve event `locked_throughout` with its
//! lock margin are all in the run (the first event after a switch arrives often finds
//! the cam within the band but not yet flush). Through the event the swing speed is not
//! asked: the loaded cam trembles in its lock at up to a few °/s with the contact load.
//! A row out of the lock starts the wait over; so does, with the contact load, an open
//! row not self-locked, so a lock that never self-locks keeps the schedule's times.
//!
//! With the advance, when the switch before a command is held at `t_h`, the command
//! moves earlier by the most whole camshaft revolutions `T = 4π/ω_crank` (one valve
//! event each) that keep it at or after `t_h`: `t' = t_s − n·T`,
//! `n = ⌊(t_s − t_h)/T⌋` (onto the output grid where it falls within rounding of it,
//! [`snap_command`]). It then meets the cam at the phase the schedule gave it: a
//! switch's response depends on where in the cycle it is commanded (the cam turns only
//! while the valve is closed), so a shift by part of a revolution would change the
//! figures a study compares. The run ends at the row where the last switch is held, if
//! that is before `sim.t_end_s`. The schedule's times stay the latest times: a switch
//! that has not arrived by its next command's scheduled time fails as it does without
//! the advance. The first command keeps its time (the run starts from rest in the
//! initial lock, there is no switch before it). A study that runs a scene many times
//! uses it to spend no simulated time on a lock already held (`vvl tolerance
//! --schedule every-switch`).

use super::run::{Command, RunSetup, Sample};
use crate::hydraulics::Mode;

/// A command closer than this fraction of the output step to an output-grid point is
/// moved onto the point (see [`snap_command`]).
pub const COMMAND_SNAP_RELATIVE: f64 = 1e-9;

/// A command closer than this to an output-grid point is moved onto it whatever the
/// output step (s): a thousand times the integrator's smallest step (1e-14 s), so that
/// no step between a grid point and a command is one the integrator cannot take.
pub const COMMAND_SNAP_ABSOLUTE_S: f64 = 1e-11;

/// The time at which a command at `t_s` takes effect on the output grid `k·dt` (clipped
/// at `t_end`): the grid point itself when `t_s` is within `max(1e-9·dt, 1e-11 s, 8 ulp)`
/// of it — a command "at 1.2 s" written as 1.2000000000000002 acts at the 1.2 s row,
/// with no step over the rounding error — and `t_s` otherwise, which is then at least
/// that far from every grid point.
pub fn snap_command(t_s: f64, dt: f64, t_end: f64) -> f64 {
    let k = (t_s / dt).round();
    let grid = (k * dt).min(t_end);
    let tol = (COMMAND_SNAP_RELATIVE * dt)
        .max(COMMAND_SNAP_ABSOLUTE_S)
        .max(8.0 * f64::EPSILON * t_s.abs());
    if (t_s - grid).abs() <= tol {
        // The same expression as the loop's grid time, so the two are equal bit for bit.
        ((k as usize) as f64 * dt).min(t_end)
    } else {
        t_s
    }
}

/// Fastest swing speed at which the sprag cam counts as at rest in its lock (rad/s):
/// 0.05 rad/s, about 3°/s, against several hundred °/s while it switches.
pub const REST_SWING_SPEED_RAD_S: f64 = 0.05;

/// Where the wait for a held lock stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hold {
    /// Not at rest with the valve closed yet.
    Waiting,
    /// At rest, the valve closed: the next valve event may start.
    Resting,
    /// At rest through the valve event that is open.
    Open,
    /// Held (the next command or the end came), or nothing to wait for.
    Done,
}

/// The commands of a run and its end, as given.
#[derive(Debug, Clone)]
pub struct CommandClock {
    commands: Vec<Command>,
    next: usize,
    t_end: f64,
    /// One camshaft revolution (s).
    period: f64,
    /// The output step (s).
    output_step: f64,
    ended: bool,
    advance: bool,
    hold: Hold,
}

impl CommandClock {
    /// The clock of `setup`'s schedule (its commands as given in `schedule`, in time
    /// order), end, advance (`control.advance_when_held`), camshaft revolution (from the
    /// crank speed) and output step.
    pub fn new(setup: &RunSetup, schedule: &[Command]) -> Self {
        Self::with(
            schedule,
            setup.t_end,
            setup.advance_when_held,
            2.0 * std::f64::consts::TAU / setup.crank.speed.abs(),
            setup.output_step,
        )
    }

    /// The clock of `schedule` (in time order), end `t_end`, `advance`, camshaft
    /// revolution `period` and output step `output_step` (s).
    pub fn with(
        schedule: &[Command],
        t_end: f64,
        advance: bool,
        period: f64,
        output_step: f64,
    ) -> Self {
        Self {
            commands: schedule.to_vec(),
            next: 0,
            t_end,
            period,
            output_step,
            ended: false,
            advance,
            hold: Hold::Done,
        }
    }

    /// The next command not yet given, at its time as it stands.
    pub fn next(&self) -> Option<&Command> {
        self.commands.get(self.next)
    }

    /// Gives the next command if it is due at `t` (its time at most `t + tolerance`).
    pub fn take_due(&mut self, t: f64, tolerance: f64) -> Option<Command> {
        let c = *self.commands.get(self.next)?;
        if c.t_s > t + tolerance {
            return None;
        }
        self.next += 1;
        self.hold = Hold::Waiting;
        Some(c)
    }

    /// Whether the run has ended early: its last switch held with the advance.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// The end of the run (s): `sim.t_end_s`, or the row where the last switch was held.
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// The commands with the times they were (or will be) given.
    pub fn commands(&self) -> &[Command] {
        &self.commands
    }

    /// Observes the output row at `t` (after the commands due then were given): its
    /// [`Rest`] and whether its valve is open. With the advance, moves the next command
    /// by whole camshaft revolutions towards `t` (or the end to `t`) when the row
    /// completes the hold of the switch before. Returns whether it did.
    pub fn observe(&mut self, t: f64, rest: Rest, valve_open: bool) -> bool {
        if !self.advance {
            return false;
        }
        self.hold = match (self.hold, rest, valve_open) {
            (Hold::Done, _, _) => return false,
            (_, Rest::Out, _) => Hold::Waiting,
            (Hold::Waiting, Rest::InLock, _) | (Hold::Waiting, Rest::AtRest, true) => Hold::Waiting,
            (Hold::Waiting, Rest::AtRest, false) | (Hold::Resting, _, false) => Hold::Resting,
            (Hold::Resting | Hold::Open, _, true) => Hold::Open,
            (Hold::Open, _, false) => Hold::Done,
        };
        if self.hold != Hold::Done {
            return false;
        }
        match self.commands.get_mut(self.next) {
            Some(c) => {
                let n = ((c.t_s - t) / self.period).floor();
                if !(n >= 1.0) {
                    return false;
                }
                c.t_s = snap_command(c.t_s - n * self.period, self.output_step, self.t_end).max(t);
            }
            None if t < self.t_end => {
                self.t_end = t;
                self.ended = true;
            }
            None => return false,
        }
        true
    }
}

/// Where a row's swing stands against its commanded mode's lock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rest {
    /// Outside the response band of the lock.
    Out,
    /// Within the band.
    InLock,
    /// Within the band and slower than [`REST_SWING_SPEED_RAD_S`], or on the end stop
    /// of an end lock ([`RunSetup::on_end_stop`]: pressed onto the stop the cam trembles
    /// at up to ~2 rad/s for a row without leaving it by 0.01°).
    AtRest,
}

/// A contact run's [`Rest`] of the row `s`: `rest` as [`rest`] gives it, but
/// [`Rest::Out`] at the middle lock when the valve is open and the row's lock state is
/// not self-locked (`self_locked`). At an end lock the actuator presses the cam onto its
/// stop, so its lock state is not asked
/// ([`crate::coupling::MechanismReport::self_locked`]).
pub fn locked_rest(rest: Rest, s: &Sample, self_locked: bool) -> Rest {
    if s.valve_open && s.mode == Mode::Middle && !self_locked {
        Rest::Out
    } else {
        rest
    }
}

/// Where the row `s` stands against its commanded mode's lock.
pub fn rest(setup: &RunSetup, s: &Sample) -> Rest {
    if (s.theta - setup.target(s.mode)).abs() > setup.response_band {
        Rest::Out
    } else if s.omega.abs() <= REST_SWING_SPEED_RAD_S || setup.on_end_stop(s.mode, s.theta) {
        Rest::AtRest
    } else {
        Rest::InLock
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Commands at 0.1 and 1.0 s, the end at 2 s, a camshaft revolution of 0.1 s.
    fn clock(advance: bool) -> CommandClock {
        let schedule = [
            Command {
                t_s: 0.1,
                mode: Mode::Middle,
            },
            Command {
                t_s: 1.0,
                mode: Mode::High,
            },
        ];
        CommandClock::with(&schedule, 2.0, advance, 0.1, 0.01)
    }

    #[test]
    fn without_the_advance_the_schedule_stands() {
        let mut clock = clock(false);
        assert!(clock.take_due(0.05, 1e-9).is_none());
        assert_eq!(
            clock.take_due(0.1, 1e-9).map(|c| c.mode),
            Some(Mode::Middle)
        );
        for (k, open) in [false, true, false].into_iter().enumerate() {
            assert!(!clock.observe(0.2 + k as f64 * 0.01, Rest::AtRest, open));
        }
        assert_eq!(clock.next().map(|c| c.t_s), Some(1.0));
        assert!(!clock.ended());
        assert_eq!(clock.t_end(), 2.0);
    }

    #[test]
    fn a_command_comes_whole_revolutions_early_once_the_switch_before_has_held() {
        let mut clock = clock(true);
        // Before the first command nothing moves: the run starts at rest.
        for (k, open) in [false, true, false].into_iter().enumerate() {
            assert!(!clock.observe(0.01 * k as f64, Rest::AtRest, open));
        }
        assert!(clock.take_due(0.1, 1e-9).is_some());
        // Moving; at rest with the valve open (an event that began before the rest does
        // not count); in the lock but moving, closed (not at rest yet); at rest, closed;
        // open; out of the lock (starts over); at rest, closed; open, trembling in the
        // lock: not held yet.
        let rows = [
            (0.2, Rest::Out, false),
            (0.3, Rest::AtRest, true),
            (0.35, Rest::InLock, false),
            (0.4, Rest::AtRest, false),
            (0.5, Rest::AtRest, true),
            (0.55, Rest::Out, true),
            (0.6, Rest::AtRest, false),
            (0.65, Rest::InLock, true),
        ];
        for (t, rest, open) in rows {
            assert!(!clock.observe(t, rest, open), "{t}");
        }
        // Closed again in the lock at 0.68 s: held; the command moves three revolutions
        // earlier, to 0.7 s (the cam phase of 1.0 s), and comes then.
        assert!(clock.observe(0.68, Rest::InLock, false));
        let t2 = clock.next().map(|c| c.t_s).unwrap();
        assert!((t2 - 0.7).abs() < 1e-12, "{t2}");
        assert!(clock.take_due(0.69, 1e-9).is_none());
        assert!(clock.take_due(t2, 1e-9).is_some());
        // The last switch held ends the run there.
        for (t, open) in [(0.9, false), (0.95, true)] {
            assert!(!clock.observe(t, Rest::AtRest, open));
        }
        assert!(clock.observe(1.0, Rest::AtRest, false));
        assert!(clock.ended());
        assert_eq!(clock.t_end(), 1.0);
        assert_eq!(clock.commands()[0].t_s, 0.1);
        // Nothing moves any more.
        assert!(!clock.observe(1.1, Rest::AtRest, false));
    }

    #[test]
    fn a_command_less_than_a_revolution_ahead_keeps_its_time() {
        let mut clock = clock(true);
        assert!(clock.take_due(0.1, 1e-9).is_some());
        for (t, open) in [(0.85, false), (0.88, true)] {
            assert!(!clock.observe(t, Rest::AtRest, open));
        }
        assert!(!clock.observe(0.92, Rest::AtRest, false));
        assert_eq!(clock.next().map(|c| c.t_s), Some(1.0));
    }
}
