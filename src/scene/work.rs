//! The work a run asks for, estimated before it starts, and the limits it must stay
//! within.
//!
//! Every resolution key has a bounded range, but their product does not: a 1e-7 s
//! mechanical step over 100 s, or a 1e-5 s output step over an hour, is valid key by
//! key and would run for hours or fill the memory. So the scene estimates, before any
//! dynamics:
//!
//! * mechanical steps: `t_end / mechanism.step_s` with the contact load; with the
//!   table load, the lock cycles that build the table (9 cycles of settling plus two
//!   crank revolutions each);
//! * output rows: `t_end / sim.output_step_s`;
//! * memory: `BASE + rows · per-row + polygon vertices · per-vertex` (bytes);
//! * output bytes: `rows · (CSV + recording) bytes per row`.
//!
//! The per-row figures are measured on the reference design (`/usr/bin/time -f %M vvl
//! run scenes/reference.json --csv … --rrd …` at t_end 1 s and 2 s, the difference over
//! the 4 000 extra rows) and rounded up: peak memory 3.4 kB per row with the contact
//! load, 1.6 kB with the table load; CSV 811 / 623 bytes and recording 912 / 576 bytes
//! per row. A run is refused (exit 2, the estimate in the message) when its steps
//! exceed `sim.max_steps` (default 1e7, about 500 s simulated at the reference's 5e-5 s
//! step) or its memory `sim.max_memory_mib` (default 1024); both keys raise the limit.
//!
//! The hydraulic integrator's steps are not estimated (they follow the error control):
//! `sim.rtol` is bounded below by 1e-9 instead, where a contact run of the reference
//! takes 60 times the default tolerance's wall time.

use serde::Serialize;

use super::load_section::CYCLES_BETWEEN_LOCKS;
use crate::coupling::LoadModel;
use crate::mechanism::LOCK_CYCLE_SETTLE_S;

/// Memory of a run before its rows (bytes): the process, the bodies, the check (measured
/// 9.5 MB for a short reference run; rounded up).
pub const BASE_MEMORY_BYTES: f64 = 32.0 * 1024.0 * 1024.0;
/// Peak memory per output row with the contact load (bytes; measured 3.4 kB).
pub const ROW_MEMORY_BYTES_CONTACT: f64 = 4096.0;
/// Peak memory per output row with the table load (bytes; measured 1.6 kB).
pub const ROW_MEMORY_BYTES_TABLE: f64 = 2048.0;
/// Memory per polygon vertex of the lobe and the output contour (bytes; 200 000 lobe
/// vertices measured 10 MB, with rapier's acceleration structures).
pub const VERTEX_MEMORY_BYTES: f64 = 128.0;
/// Output bytes per row with the contact load: CSV + recording (measured 811 + 912).
pub const ROW_OUTPUT_BYTES_CONTACT: f64 = 1800.0;
/// Output bytes per row with the table load: CSV + recording (measured 623 + 576).
pub const ROW_OUTPUT_BYTES_TABLE: f64 = 1250.0;
/// Default of `sim.max_steps`.
pub const DEFAULT_MAX_STEPS: f64 = 1e7;
/// Default of `sim.max_memory_mib`.
pub const DEFAULT_MAX_MEMORY_MIB: f64 = 1024.0;

/// The limits a run must stay within (from the scene's `sim` section).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkLimits {
    /// Most mechanical steps.
    pub max_steps: f64,
    /// Most memory (bytes).
    pub max_memory_bytes: f64,
}

impl Default for WorkLimits {
    fn default() -> Self {
        Self {
            max_steps: DEFAULT_MAX_STEPS,
            max_memory_bytes: DEFAULT_MAX_MEMORY_MIB * 1024.0 * 1024.0,
        }
    }
}

/// What a run will do, estimated before it starts (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorkEstimate {
    /// Mechanical (rapier) steps.
    pub mechanical_steps: f64,
    /// Output rows.
    pub output_rows: f64,
    /// Polygon vertices of the lobe and the output contour.
    pub polygon_vertices: f64,
    /// Peak memory (bytes).
    pub memory_bytes: f64,
    /// Bytes of the CSV and the recording, if both are written.
    pub output_bytes: f64,
}

/// What the estimate needs from the scene.
#[derive(Debug, Clone, Copy)]
pub struct WorkInputs {
    /// The load model.
    pub load: LoadModel,
    /// End time (s).
    pub t_end: f64,
    /// Output step (s).
    pub output_step: f64,
    /// Mechanical step (s).
    pub mechanical_step: f64,
    /// Crank speed (rad/s).
    pub crank_speed: f64,
    /// Polygon vertices of the lobe and the output contour.
    pub polygon_vertices: f64,
}

impl WorkEstimate {
    /// The estimate of the module docs.
    pub fn new(w: &WorkInputs) -> Self {
        let rows = (w.t_end / w.output_step).ceil() + 1.0;
        let (steps, row_mem, row_out) = match w.load {
            LoadModel::Contact => (
                (w.t_end / w.mechanical_step).ceil(),
                ROW_MEMORY_BYTES_CONTACT,
                ROW_OUTPUT_BYTES_CONTACT,
            ),
            LoadModel::Table => {
                let cycles = (3 + 2 * CYCLES_BETWEEN_LOCKS) as f64;
                let per_cycle = (LOCK_CYCLE_SETTLE_S + 4.0 * std::f64::consts::PI / w.crank_speed)
                    / w.mechanical_step;
                (
                    cycles * per_cycle.ceil(),
                    ROW_MEMORY_BYTES_TABLE,
                    ROW_OUTPUT_BYTES_TABLE,
                )
            }
        };
        Self {
            mechanical_steps: steps,
            output_rows: rows,
            polygon_vertices: w.polygon_vertices,
            memory_bytes: BASE_MEMORY_BYTES
                + rows * row_mem
                + w.polygon_vertices * VERTEX_MEMORY_BYTES,
            output_bytes: rows * row_out,
        }
    }

    /// The first limit the estimate exceeds, as (scene key, message).
    pub fn exceeds(&self, limits: &WorkLimits) -> Option<(&'static str, String)> {
        let what = format!(
            "the run would take {:.3e} mechanical steps and {:.3e} output rows, about {:.0} MiB \
             of memory and {:.0} MiB of CSV and recording",
            self.mechanical_steps,
            self.output_rows,
            self.memory_bytes / 1048576.0,
            self.output_bytes / 1048576.0
        );
        if self.mechanical_steps > limits.max_steps {
            return Some((
                "sim.max_steps",
                format!(
                    "{what}: more than sim.max_steps = {:e}; lengthen mechanism.step_s, \
                     shorten sim.t_end_s, or raise sim.max_steps",
                    limits.max_steps
                ),
            ));
        }
        if self.memory_bytes > limits.max_memory_bytes {
            return Some((
                "sim.max_memory_mib",
                format!(
                    "{what}: more than sim.max_memory_mib = {:.0}; lengthen sim.output_step_s, \
                     shorten sim.t_end_s, or raise sim.max_memory_mib",
                    limits.max_memory_bytes / 1048576.0
                ),
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_counts_steps_rows_and_bytes() {
        let w = WorkInputs {
            load: LoadModel::Contact,
            t_end: 6.1,
            output_step: 2.5e-4,
            mechanical_step: 5e-5,
            crank_speed: 2000.0 / 60.0 * std::f64::consts::TAU,
            polygon_vertices: 10_000.0,
        };
        let e = WorkEstimate::new(&w);
        assert_eq!(e.mechanical_steps, 122_000.0);
        assert_eq!(e.output_rows, 24_401.0);
        assert!(e.exceeds(&WorkLimits::default()).is_none());
        let long = WorkEstimate::new(&WorkInputs {
            mechanical_step: 1e-7,
            ..w
        });
        let (key, msg) = long.exceeds(&WorkLimits::default()).unwrap();
        assert_eq!(key, "sim.max_steps");
        assert!(msg.contains("6.100e7 mechanical steps"), "{msg}");
        let fine = WorkEstimate::new(&WorkInputs {
            output_step: 1e-6,
            mechanical_step: 1e-6,
            ..w
        });
        let (key, _) = fine
            .exceeds(&WorkLimits {
                max_steps: 1e12,
                ..WorkLimits::default()
            })
            .unwrap();
        assert_eq!(key, "sim.max_memory_mib");
        let t = WorkEstimate::new(&WorkInputs {
            load: LoadModel::Table,
            ..w
        });
        // 9 lock cycles of 2 ms settling plus two crank revolutions at 2000 rpm.
        assert_eq!(t.mechanical_steps, 9.0 * (0.062 / 5e-5f64).ceil());
    }
}
