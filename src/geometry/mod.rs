//! Planar geometry of the sprag cam: validated convex outlines, the support function
//! and the closed-form self-lock analysis.
//!
//! Everything here is SI (metres, radians) and in the body frame of the outline.

mod check;
mod facets;
mod outline;
mod selflock;
mod support;

/// A 2-D vector (m).
pub type Vec2 = nalgebra::Vector2<f64>;

pub use check::{
    CheckItem, CheckParams, CheckReport, CheckResult, DEFAULT_ANGLE_TOL_DEG,
    DEFAULT_MIN_FACET_WIDTH_M, DEFAULT_MIN_MARGIN_M, LockReport, MAX_SAMPLES, ParamError, Sample,
    check, sample_angles,
};
pub use facets::{DEFAULT_FLANK_SEGMENTS, Facet, FacetError, expand};
pub use outline::{DUPLICATE_TOL_M, FLUSH_TOL_M, Outline, OutlineError, convex_hull, cross};
pub use selflock::{Analysis, Bound, Lock, Piece, analyse, walk};
pub use support::{Contact, Support, SupportMap, tangent, unit};
