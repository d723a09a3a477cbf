//! The valve-train mechanism (SPEC §2, §6): cam lobes from lift tables, the analytic
//! lobe → lever → tappet chain, the rapier mechanism ([`Mechanism`]) and the rigs that
//! checked its contact settings piece by piece.

pub mod cam_tappet;
mod chain;
pub mod fast_polygon;
mod lobe;
pub mod pose_lock;
pub mod rig;
mod spline;
pub mod sprag_retainer;
mod world;

pub use chain::Chain;
pub use lobe::{LiftTable, LobeError, flat_follower_outline, min_curvature_radius};
pub use rig::RigSettings;
pub use spline::PeriodicSpline;
pub use world::{
    BODIES, BodyPose, Frame, LoadAudit, Mechanism, MechanismError, MechanismSetup, PAIRS,
    POWER_MIN_TURN_RAD,
};
