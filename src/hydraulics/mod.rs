//! The lumped hydraulic rotary vane actuator (SPEC §4). One module per component, its
//! parameters beside its equations; the integrator is a separate, generic piece.
//!
//! Done so far (issue 3 in progress): the oil ([`Fluid`]), orifices ([`Orifice`]), gap
//! leakage ([`gap_flow`]), the rotor geometry with its drive torque, chamber volumes and
//! leakage paths ([`RotorGeometry`]), port C ([`PortCGeometry`]) and the stiff
//! integrator ([`Sdirk2`]). Not yet: the circuit (chambers, conduits, valves) and the
//! stand-alone run.

mod fluid;
mod integrator;
mod leakage;
mod orifice;
mod port_c;
mod rotor;

pub use fluid::Fluid;
pub use integrator::{IntegratorError, OdeSystem, Sdirk2, Stats};
pub use leakage::gap_flow;
pub use orifice::Orifice;
pub use port_c::{PortCGeometry, segment_area};
pub use rotor::{Leakage, RotorGeometry};
