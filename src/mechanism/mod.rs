//! The valve-train mechanism (SPEC §2, issue 4 — in progress): cam lobes from lift
//! tables and a rapier cam–tappet rig that checks the contact settings; the full
//! mechanism (intermediate cam, retainer, sprag cam) is not built yet.

pub mod cam_tappet;
mod lobe;
pub mod pose_lock;
pub mod rig;
mod spline;
pub mod sprag_actuated;
pub mod sprag_retainer;

pub use lobe::{LiftTable, LobeError, flat_follower_outline, min_curvature_radius};
pub use spline::PeriodicSpline;
