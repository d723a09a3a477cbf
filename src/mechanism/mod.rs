//! The valve-train mechanism (SPEC §2, issue 4 — in progress): cam lobes from lift
//! tables so far; the rapier bodies, joints and contacts are not built yet.

mod lobe;
mod spline;

pub use lobe::{LiftTable, LobeError, flat_follower_outline, min_curvature_radius};
pub use spline::PeriodicSpline;
