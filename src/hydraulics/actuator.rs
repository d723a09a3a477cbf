//! The actuator as the coupled model sees it: "here is the rotor's angle and
//! speed, advance over the mechanical step, give me the drive torque".
//!
//! [`Actuator`] owns the circuit's state (the layout from index 0, without θ and θ'),
//! the integrator's workspace and statistics. Over one mechanical step `dt` the rotor's
//! θ and θ' are held at their values at the step start (an explicit, first-order
//! coupling in `dt`; the stiff pressure dynamics inside the step are integrated with
//! adaptive sub-steps, so any `dt` from 1e-6 to 1e-3 s is stable).
//!
//! [`Actuator::sensitivity`] linearises the drive torque at the end of a step in the
//! rotor's motion, for a coupling that treats the hydraulic stiffness and damping
//! implicitly: with `J = ∂f/∂y` of the circuit, one implicit Euler step gives the state's
//! response `δy = (I − dt·J)⁻¹ dt·(∂f/∂p) δp` to a change `δp` of θ or θ', and
//! `∂T/∂p = ∂T/∂y·δy/δp` — exact in the limit of pressure dynamics fast against `dt`
//! (the stiff case the implicit coupling is for) and in the slow limit. The drive torque
//! is linear in the chamber pressures (`K_T·Δp`), so with the adjoint
//! `w = (I − dt·J)⁻ᵀ·∂T/∂y`, solved once per factorisation,
//! `∂T/∂p = dt·w·(f(y, p + δp) − f(y, p))/δp`: two circuit evaluations and two dot
//! products per step.

use nalgebra::{DMatrix, DVector};

use super::circuit::{Circuit, CircuitOutput, CircuitParams, PerChamber};
use super::dense_lu::DenseLu;
use super::integrator::{Dirk, Workspace};
use super::ode::{Extrema, IntegratorError, OdeSystem, Stats, difference_jacobian};
use super::valve::Mode;

/// The circuit with the rotor's motion frozen over a step.
struct FrozenRotor<'a> {
    circuit: &'a Circuit,
    theta: f64,
    omega: f64,
    spool_target: f64,
}

impl OdeSystem for FrozenRotor<'_> {
    fn dim(&self) -> usize {
        self.circuit.layout.end
    }
    fn rhs(&self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self.circuit.eval(
            self.theta,
            self.omega,
            y.as_slice(),
            self.spool_target,
            dy.as_mut_slice(),
        );
    }
    fn jacobian(&self, t: f64, y: &DVector<f64>, j: &mut DMatrix<f64>) {
        let mut f0 = DVector::zeros(self.dim());
        self.rhs(t, y, &mut f0);
        difference_jacobian(self, t, y, &f0, j);
    }
    fn tolerance_scale(&self, i: usize) -> f64 {
        self.circuit.layout.tolerance_scale(i)
    }
}

/// The rotor held still with the valve in one position, once the circuit has settled:
/// what the actuator delivers stalled, through its own feed, valve and leakage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stalled {
    /// Drive torque (N·m, signed: positive towards θ_max).
    pub torque_nm: f64,
    /// Leakage across the vanes and shoes, a → b (m³/s).
    pub leakage_m3_s: f64,
    /// Flow drawn from the gallery (m³/s).
    pub supply_m3_s: f64,
    /// Pressure at the valve's supply port P (Pa gauge).
    pub supply_port_pa: f64,
    /// Simulated time it took to settle (s).
    pub settle_s: f64,
}

/// The stalled rotor's torque (module docs of [`Stalled`]): the circuit with the rotor
/// held at `theta` and `mode` commanded, integrated from rest in `mode`'s position until
/// the drive torque changes by less than [`STALL_TOLERANCE`] relative over
/// [`STALL_CHUNK_S`], at most [`STALL_MAX_S`].
pub fn stalled(
    params: &CircuitParams,
    mode: Mode,
    theta: f64,
    integrator: Dirk,
) -> Result<Stalled, IntegratorError> {
    let mut act = Actuator::new(params.clone(), mode, integrator, STALL_CHUNK_S * 1e-3);
    let mut t = 0.0;
    let mut last = f64::NAN;
    loop {
        let out = act.advance(t, STALL_CHUNK_S, theta, 0.0)?;
        t += STALL_CHUNK_S;
        let torque = out.drive_torque;
        let settled = (torque - last).abs() <= STALL_TOLERANCE * torque.abs();
        if settled || t >= STALL_MAX_S {
            return Ok(Stalled {
                torque_nm: torque,
                leakage_m3_s: out.flows.leakage,
                supply_m3_s: out.flows.supply,
                supply_port_pa: act.state()[act.circuit.layout.supply_line],
                settle_s: t,
            });
        }
        last = torque;
    }
}

/// Interval over which the stalled torque must settle (s).
pub const STALL_CHUNK_S: f64 = 0.01;
/// Relative change of the stalled torque over [`STALL_CHUNK_S`] that counts as settled.
pub const STALL_TOLERANCE: f64 = 1e-7;
/// Longest settling time tried (s).
pub const STALL_MAX_S: f64 = 2.0;

/// The hydraulic actuator with its state, advanced one mechanical step at a time.
#[derive(Clone)]
pub struct Actuator {
    circuit: Circuit,
    y: DVector<f64>,
    integrator: Dirk,
    ws: Workspace,
    h: f64,
    spool_target: f64,
    /// The adjoint `w = (I − dt·J)⁻ᵀ·∂T/∂y` for [`Actuator::sensitivity`] (None when
    /// that matrix is singular), with the Jacobian generation and `dt` it was made for.
    sens_adjoint: Option<(u64, f64, Option<DVector<f64>>)>,
    /// `f(y)` at the end of the last [`Actuator::advance`], with the rotor's `(θ, θ')` it
    /// was evaluated at: [`Actuator::sensitivity`] at the same point reuses it instead of
    /// evaluating the circuit once more.
    end_eval: Option<(f64, f64, DVector<f64>)>,
    /// Scratch vector of [`Actuator::sensitivity`].
    scratch: DVector<f64>,
    /// Integrator statistics so far.
    pub stats: Stats,
}

impl Actuator {
    /// An actuator resting in `mode`'s position.
    pub fn new(params: CircuitParams, mode: Mode, integrator: Dirk, initial_step: f64) -> Self {
        let circuit = Circuit::new(params, 0);
        let n = circuit.layout.end;
        let mut y = DVector::zeros(n);
        circuit.initial_state(mode, y.as_mut_slice());
        let mut ws = Workspace::new(circuit.layout.end);
        watch_chambers(&mut ws, &circuit, 0.0, &y);
        Actuator {
            circuit,
            y,
            integrator,
            ws,
            h: initial_step,
            spool_target: mode.spool(),
            sens_adjoint: None,
            end_eval: None,
            scratch: DVector::zeros(n),
            stats: Stats::default(),
        }
    }

    /// Commands a mode (the spool follows with its lag).
    pub fn command(&mut self, mode: Mode) {
        self.spool_target = mode.spool();
        self.ws.invalidate();
        self.end_eval = None;
    }

    /// The circuit's state (layout in [`Circuit::layout`]).
    pub fn state(&self) -> &[f64] {
        self.y.as_slice()
    }

    /// The circuit.
    pub fn circuit(&self) -> &Circuit {
        &self.circuit
    }

    /// The highest and the lowest pressure of each chamber so far (Pa gauge): at the
    /// start and at the end of every accepted integrator step ([`Workspace::watch`]).
    pub fn chamber_extrema(&self) -> ChamberExtrema {
        chamber_extrema(self.ws.extrema())
    }

    /// The drive torque's sensitivities `(∂T/∂θ, ∂T/∂θ')` at the end of a step of length
    /// `dt` (module docs), at the current state with the rotor at `theta`, `omega`. Uses
    /// the integrator's last Jacobian when it is valid (and keeps the adjoint of
    /// `I − dt·J` while that Jacobian is kept), else a difference one.
    pub fn sensitivity(&mut self, t: f64, dt: f64, theta: f64, omega: f64) -> (f64, f64) {
        let n = self.circuit.layout.end;
        // f(y) at (θ, θ'): the end of the last advance when it was made there.
        let f0 = match self.end_eval.take() {
            Some((th, om, f0)) if th == theta && om == omega => f0,
            _ => {
                let mut f0 = DVector::zeros(n);
                self.circuit.eval(
                    theta,
                    omega,
                    self.y.as_slice(),
                    self.spool_target,
                    f0.as_mut_slice(),
                );
                f0
            }
        };
        // The adjoint of I − dt·J is reused while the integrator keeps its Jacobian.
        let cached = match (self.ws.jacobian(), &self.sens_adjoint) {
            (Some((_, g)), Some((cg, cdt, _))) => *cg == g && *cdt == dt,
            _ => false,
        };
        if !cached {
            let (lu, generation) = match self.ws.jacobian() {
                Some((j, g)) => (DenseLu::shifted(1.0, -dt, j), g),
                None => {
                    let base = FrozenRotor {
                        circuit: &self.circuit,
                        theta,
                        omega,
                        spool_target: self.spool_target,
                    };
                    let mut m = DMatrix::zeros(n, n);
                    difference_jacobian(&base, t, &self.y, &f0, &mut m);
                    // No generation for a private Jacobian: recomputed next time.
                    (DenseLu::shifted(1.0, -dt, &m), u64::MAX)
                }
            };
            // ∂T/∂y: the drive torque is linear in the chamber pressures, so its
            // gradient is its value at each chamber's unit pressure (the rotor's formula,
            // not a copy of it).
            let rotor = &self.circuit.params.rotor;
            let mut w = DVector::zeros(n);
            for (k, &i) in self.circuit.layout.chambers.0.iter().enumerate() {
                let mut unit = [0.0; 4];
                unit[k] = 1.0;
                w[i] = rotor.drive_torque(unit[0], unit[1], unit[2], unit[3]);
            }
            let w = lu.solve_transpose_mut(&mut w).then_some(w);
            self.sens_adjoint = Some((generation, dt, w));
        }
        let result = if let Some((_, _, Some(w))) = &self.sens_adjoint {
            let fp = &mut self.scratch;
            let circuit = &self.circuit;
            let (y, spool) = (&self.y, self.spool_target);
            let mut d = |theta_p: f64, omega_p: f64, delta: f64| -> f64 {
                circuit.eval(theta_p, omega_p, y.as_slice(), spool, fp.as_mut_slice());
                // δT = ∂T/∂y·(I − dt·J)⁻¹·dt·(f(y, p + δp) − f(y, p)) = dt·w·Δf.
                let s: f64 = (0..n).map(|k| w[k] * (fp[k] - f0[k])).sum();
                dt * s / delta
            };
            const D_THETA: f64 = 1e-6;
            const D_OMEGA: f64 = 1e-4;
            let dtheta = d(theta + D_THETA, omega, D_THETA);
            let domega = d(theta, omega + D_OMEGA, D_OMEGA);
            (dtheta, domega)
        } else {
            (0.0, 0.0)
        };
        self.end_eval = Some((theta, omega, f0));
        result
    }

    /// Advances from `t` over `dt` with the rotor at `theta` (rad) turning at `omega`
    /// (rad/s), and returns the circuit's output (drive torque, flows) at the step end.
    pub fn advance(
        &mut self,
        t: f64,
        dt: f64,
        theta: f64,
        omega: f64,
    ) -> Result<CircuitOutput, IntegratorError> {
        let sys = FrozenRotor {
            circuit: &self.circuit,
            theta,
            omega,
            spool_target: self.spool_target,
        };
        self.integrator.advance_with(
            &sys,
            t,
            &mut self.y,
            t + dt,
            &mut self.h,
            &mut self.stats,
            &mut self.ws,
        )?;
        let mut dy = match self.end_eval.take() {
            Some((_, _, v)) => v,
            None => DVector::zeros(self.y.len()),
        };
        let out = self.circuit.eval(
            theta,
            omega,
            self.y.as_slice(),
            self.spool_target,
            dy.as_mut_slice(),
        );
        self.end_eval = Some((theta, omega, dy));
        Ok(out)
    }
}

/// Makes `ws` watch the circuit's chambers (in [`super::Chamber`] order) from `y` at
/// `t` on, each peak timed from the chamber's last pressure in the cavitation band
/// ([`Circuit::p_vapour`] + `cavitation_band_pa`): [`chamber_extrema`] reads them.
pub fn watch_chambers(ws: &mut Workspace, circuit: &Circuit, t: f64, y: &DVector<f64>) {
    let floor = circuit.p_vapour + circuit.params.cavitation_band_pa;
    ws.watch(
        circuit.layout.chambers.values().copied().collect(),
        floor,
        t,
        y,
    );
}

/// The extremes of each chamber's pressure at the end of every accepted step
/// ([`watch_chambers`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberExtrema {
    /// Highest pressure (Pa gauge; −∞ without a watch).
    pub max: PerChamber<f64>,
    /// When it was reached (s; NaN without a watch).
    pub t_max: PerChamber<f64>,
    /// How long before its peak the chamber was last in its cavitation band (s; +∞ when
    /// it had not been).
    pub max_after_cavity: PerChamber<f64>,
    /// Lowest pressure (Pa gauge; +∞ without a watch).
    pub min: PerChamber<f64>,
}

/// The chambers' extremes of a workspace watching them ([`watch_chambers`]).
pub fn chamber_extrema(x: Option<&Extrema>) -> ChamberExtrema {
    let of = |v: Option<&Vec<f64>>, none: f64| {
        PerChamber::from_fn(|c| v.and_then(|v| v.get(c.index())).copied().unwrap_or(none))
    };
    ChamberExtrema {
        max: of(x.map(|x| &x.max), f64::NEG_INFINITY),
        t_max: of(x.map(|x| &x.t_max), f64::NAN),
        max_after_cavity: of(x.map(|x| &x.max_after_floor), f64::INFINITY),
        min: of(x.map(|x| &x.min), f64::INFINITY),
    }
}
