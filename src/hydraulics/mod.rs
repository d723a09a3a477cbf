//! The lumped hydraulic rotary vane actuator (SPEC §4).
//!
//! One module per component. So far: port C, whose geometry also fixes the dead band
//! that `vvl check` requires inside the middle lock's basin.

mod port_c;

pub use port_c::{PortCGeometry, segment_area};
