//! The mechanism's parameters (validated by the scene) and what follows from them
//! without rapier: the pivot position for a retainer position and the analytic lift
//! level of a pivot position; why a mechanism cannot be built.

use super::chain::Chain;
use super::lobe::LobeError;
use super::rig::RigSettings;
use crate::geometry::{Vec2, unit};

/// Half-width of the valve head (m): the head is a 16 mm × 2 mm plate under the valve
/// stem whose lower face sits on the seat (the seat contact and the recording's drawing
/// of the valve both use it).
pub const VALVE_HEAD_HALF_WIDTH_M: f64 = 8e-3;
/// Thickness of the valve head (m).
pub const VALVE_HEAD_THICKNESS_M: f64 = 2e-3;

/// Camshaft angles at which the analytic chain is evaluated over one revolution for a
/// lift level (every 0.1°).
pub const LEVEL_LIFT_SAMPLES: usize = 3600;

/// The mechanism's parameters (SI, validated by the scene).
#[derive(Debug, Clone, PartialEq)]
pub struct MechanismSetup {
    /// The analytic chain (lobe, lever contours, camshaft axis, lash).
    pub chain: Chain,
    /// Vertices of the lobe polygon.
    pub lobe_vertices: usize,
    /// Output contour vertex spacing over the working range (rad of lever angle).
    pub output_fine_step: f64,
    /// Output contour vertex spacing elsewhere (rad).
    pub output_coarse_step: f64,
    /// Working range of the clockwise lever angle ψ' (rad).
    pub output_range: (f64, f64),
    /// Camshaft speed (rad/s, counter-clockwise).
    pub cam_speed: f64,
    /// Camshaft angle at t = 0 (rad).
    pub cam_angle0: f64,
    /// World angle of the shift direction `s` (rad): from the sprag axis to the retainer.
    pub shift: f64,
    /// Pivot position relative to the retainer face's point on the shift axis (m).
    pub pivot_offset: Vec2,
    /// Retainer mass (kg).
    pub retainer_mass: f64,
    /// Retainer preload spring force onto the sprag cam (N).
    pub retainer_preload: f64,
    /// Lever mass (kg).
    pub lever_mass: f64,
    /// Lever moment of inertia about the pivot (kg·m²).
    pub lever_inertia: f64,
    /// The lever's return spring, keeping it on the lobe.
    pub return_spring: ReturnSpring,
    /// Tappet (valve axis) x position (m).
    pub tappet_x: f64,
    /// Moving mass of tappet + valve (+ a third of the spring) (kg).
    pub tappet_mass: f64,
    /// Distance from the tappet face down to the valve head's seat face (m).
    pub valve_length: f64,
    /// Valve spring preload at zero lift (N).
    pub valve_preload: f64,
    /// Valve spring rate (N/m).
    pub valve_rate: f64,
    /// Coulomb friction coefficient of each contact pair.
    pub friction: crate::mechanism::PerPair<f64>,
    /// Friction coefficient of the retainer's slide guide: the guide's friction force is
    /// this times its lateral reaction.
    pub guide_friction: f64,
    /// Contact and step settings.
    pub rig: RigSettings,
    /// Penetration beyond which the run is stopped as a runaway (m).
    pub max_penetration: f64,
    /// Self-lock patch tolerance (m): a sprag edge whose ends lie within this of each
    /// other in depth counts as flush.
    pub patch_tol: f64,
    /// Narrowest flush patch that counts as a lock (m).
    pub min_width: f64,
    /// The step while the valve train is quiet, in fine steps `rig.dt`
    /// (`mechanism.quiet_step_s`; 1: always the fine step). See
    /// [`crate::coupling::valve_stays_closed`].
    pub quiet_multiple: u64,
}

/// The lever's return spring: a compression spring between a seat on the cylinder head
/// and a point of the lever, pushing the lever's follower face onto the lobe. Its line of
/// action runs through the lobe's contact on the base circle, so that between valve
/// events the lobe takes its force and the pivot (and so the sprag cam) does not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReturnSpring {
    /// The point it pushes, in the lever frame (m).
    pub point: Vec2,
    /// Its seat on the cylinder head (world, m).
    pub seat: Vec2,
    /// Free length (m).
    pub free_length: f64,
    /// Rate (N/m).
    pub rate: f64,
}

impl ReturnSpring {
    /// The force on the lever (N, world) with the spring's end at world point `q`:
    /// `k·(ℓ₀ − ℓ)` along the seat → `q` direction, never pulling.
    pub fn force(&self, q: Vec2) -> Vec2 {
        let d = q - self.seat;
        let len = d.norm();
        if len <= 0.0 {
            return Vec2::zeros();
        }
        d * ((self.rate * (self.free_length - len)).max(0.0) / len)
    }

    /// The closing torque (N·m, counter-clockwise: towards the lobe) about `pivot` with
    /// the lever turned by `psi` (counter-clockwise, rad).
    pub fn torque(&self, pivot: Vec2, psi: f64) -> f64 {
        let (s, c) = psi.sin_cos();
        let r = Vec2::new(
            c * self.point.x - s * self.point.y,
            s * self.point.x + c * self.point.y,
        );
        let f = self.force(pivot + r);
        r.x * f.y - r.y * f.x
    }
}

impl MechanismSetup {
    /// The lever angle ψ (counter-clockwise, rad) on the lobe's base circle with the
    /// retainer at `h` (the largest ψ over a revolution: the lever at its rest), or None
    /// when the face cannot follow the lobe there.
    pub fn base_circle_lever_angle(&self, h: f64) -> Option<f64> {
        let pivot = self.pivot_at(h);
        let mut psi = self.chain.lever_angle(0.0, pivot, 0.0)?;
        let mut rest = psi;
        for k in 0..LEVEL_LIFT_SAMPLES {
            let phi = k as f64 * std::f64::consts::TAU / LEVEL_LIFT_SAMPLES as f64;
            psi = self.chain.lever_angle(phi, pivot, psi)?;
            rest = rest.max(psi);
        }
        Some(rest)
    }

    /// The pivot (world, m) with the retainer at `h` along the shift direction.
    pub fn pivot_at(&self, h: f64) -> Vec2 {
        let s = unit(self.shift);
        Vec2::new(s.x * h + self.pivot_offset.x, s.y * h + self.pivot_offset.y)
    }

    /// The lever angle at rest on the lobe at the camshaft's start angle with the
    /// retainer at `h` (rad), or the error that the follower face cannot touch it.
    pub fn rest_lever_angle(&self, h: f64) -> Result<f64, MechanismError> {
        let pivot = self.pivot_at(h);
        self.chain
            .lever_angle(self.cam_angle0, pivot, 0.0)
            .ok_or(MechanismError::NoRest {
                x_mm: pivot.x * 1e3,
                y_mm: pivot.y * 1e3,
            })
    }

    /// The analytic peak valve lift over a camshaft revolution (m) with the retainer at
    /// `h`, sampled at [`LEVEL_LIFT_SAMPLES`] cam angles (NaN if the face cannot follow
    /// the lobe).
    pub fn level_lift(&self, h: f64) -> f64 {
        let pivot = self.pivot_at(h);
        let Some(mut psi) = self.chain.lever_angle(0.0, pivot, 0.0) else {
            return f64::NAN;
        };
        let mut peak: f64 = 0.0;
        for k in 0..LEVEL_LIFT_SAMPLES {
            let phi = k as f64 * std::f64::consts::TAU / LEVEL_LIFT_SAMPLES as f64;
            match self.chain.lever_angle(phi, pivot, psi) {
                Some(p) => psi = p,
                None => return f64::NAN,
            }
            peak = peak.max(self.chain.valve_lift(psi));
        }
        peak
    }
}

/// Why the mechanism cannot be built: each is a fault of the scene, and names the scene
/// key to change ([`MechanismError::scene_key`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MechanismError {
    /// The flat follower face cannot follow the lobe.
    #[error("camshaft lobe: {0}")]
    Lobe(LobeError),
    /// The tappet cannot follow the intermediate cam's output contour.
    #[error("intermediate cam output contour: {0}")]
    OutputContour(LobeError),
    /// rapier refused a polygon.
    #[error("{}: rapier refused the polygon", .0.description())]
    Polygon(Polygon),
    /// The follower face does not reach the lobe at the start.
    #[error(
        "the intermediate cam's follower face cannot touch the lobe at the start (pivot at ({x_mm:.3}, {y_mm:.3}) mm): check mechanism.camshaft_axis_mm and the face"
    )]
    NoRest {
        /// Pivot x (mm).
        x_mm: f64,
        /// Pivot y (mm).
        y_mm: f64,
    },
}

/// The mechanism's polygons, for [`MechanismError::Polygon`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Polygon {
    /// The camshaft lobe.
    Lobe,
    /// The sprag cam.
    Sprag,
    /// The intermediate cam's output contour.
    Output,
}

impl Polygon {
    /// What it is.
    pub fn description(self) -> &'static str {
        match self {
            Polygon::Lobe => "camshaft lobe",
            Polygon::Sprag => "sprag cam",
            Polygon::Output => "output contour",
        }
    }
}

impl MechanismError {
    /// The scene key whose value made the mechanism impossible.
    pub fn scene_key(&self) -> &'static str {
        match self {
            MechanismError::Lobe(_) | MechanismError::Polygon(Polygon::Lobe) => {
                "mechanism.lobe_table"
            }
            MechanismError::OutputContour(_) | MechanismError::Polygon(Polygon::Output) => {
                "mechanism.intermediate_cam"
            }
            MechanismError::Polygon(Polygon::Sprag) => "sprag_profile",
            MechanismError::NoRest { .. } => "mechanism.camshaft_axis_mm",
        }
    }
}
