//! The lumped hydraulic rotary vane actuator. One module per component, its
//! parameters beside its equations; the circuit assembles them and exposes its
//! right-hand side and state layout; the integrator is a separate, generic piece.
//!
//! * [`Fluid`] — density, ASTM D341 viscosity, effective bulk modulus, vapour pressure;
//! * [`Orifice`] — turbulent orifice with a laminar region (finite Jacobian at Δp = 0);
//! * [`gap_flow`] — Poiseuille + Couette leakage; [`RotorGeometry`] — K_T, volumes,
//!   vane and shoe leakage; [`PortCGeometry`] — port C open area and dead band;
//! * [`Conduit`] — laminar pipe with inertance; [`DirectionalValve`] — the
//!   3-position valve with its lag; [`PilotCheckValve`] — the check valve in line B;
//! * [`RotorDynamics`] — the rotor's equation of motion for stand-alone runs;
//! * [`Circuit`] — everything connected, with [`Layout`] of its states;
//! * [`Actuator`] — the circuit advanced one mechanical step at a time with the rotor's
//!   θ, θ' given (the coupled model's interface);
//! * [`Dirk`] — the stiff integrators: the L-stable DIRK methods ESDIRK3 and SDIRK2,
//!   and a variable-order BDF (`bdf`), with [`DenseLu`] for their small Newton matrices
//!   and what they share in `ode` ([`OdeSystem`], [`Stats`], [`DenseStep`]).

mod actuator;
mod bdf;
mod check_valve;
mod circuit;
mod conduit;
mod dense_lu;
mod fluid;
mod integrator;
mod leakage;
mod ode;
mod orifice;
mod port_c;
mod rotor;
mod rotor_dynamics;
mod valve;

pub use actuator::{
    Actuator, ChamberExtrema, STALL_CHUNK_S, STALL_MAX_S, STALL_TOLERANCE, Stalled,
    chamber_extrema, stalled, watch_chambers,
};
pub use check_valve::{PilotCheckValve, smoothstep};
pub use circuit::{
    Chamber, Circuit, CircuitOutput, CircuitParams, FLOW_SCALE_M3_S, Flows, LPM_PER_M3_S, Layout,
    Line, PRESSURE_SCALE_PA, PerChamber, PerLine, VolumeBalance,
};
pub use conduit::Conduit;
pub use dense_lu::DenseLu;
pub use fluid::Fluid;
pub use integrator::{Dirk, Method, Workspace};
pub use leakage::gap_flow;
pub use ode::{DenseStep, Extrema, IntegratorError, OdeSystem, Stats, difference_jacobian};
pub use orifice::{Orifice, OrificeLaw};
pub use port_c::{PortCGeometry, segment_area};
pub use rotor::{Leakage, RotorGeometry};
pub use rotor_dynamics::RotorDynamics;
pub use valve::{DirectionalValve, Mode, ValveAreas};
