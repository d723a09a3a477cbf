//! CSV time series of a run: a header with units in every column name, one row per
//! output step, numbers in Rust's shortest round-trip form (so equal runs give equal
//! bytes and a reader gets the exact values back).

use crate::coupling::Sample;

/// Column names, in order.
pub const RUN_COLUMNS: [&str; 25] = [
    "t_s",
    "crank_deg",
    "swing_deg",
    "swing_speed_deg_s",
    "valve_lift_mm",
    "pivot_mm",
    "p_a1_mpa",
    "p_a2_mpa",
    "p_b1_mpa",
    "p_b2_mpa",
    "p_line_a_mpa",
    "p_line_b_mpa",
    "p_line_c_mpa",
    "spool",
    "check_valve_opening",
    "torque_drive_nm",
    "torque_load_nm",
    "load_force_n",
    "q_a_lpm",
    "q_b_lpm",
    "q_c_lpm",
    "q_leak_lpm",
    "valve_open",
    "cavitating",
    "mode",
];

/// Litres per minute in one m³/s.
pub const LPM_PER_M3_S: f64 = 60_000.0;

/// The CSV text of `samples`.
pub fn run_csv(samples: &[Sample]) -> String {
    use std::fmt::Write as _;
    let mut s = RUN_COLUMNS.join(",");
    s.push('\n');
    for x in samples {
        let f = &x.out.flows;
        let nums = [
            x.t,
            x.crank.to_degrees(),
            x.theta.to_degrees(),
            x.omega.to_degrees(),
            x.valve_lift * 1e3,
            x.pivot * 1e3,
            x.chambers[0] * 1e-6,
            x.chambers[1] * 1e-6,
            x.chambers[2] * 1e-6,
            x.chambers[3] * 1e-6,
            x.lines[0] * 1e-6,
            x.lines[1] * 1e-6,
            x.lines[2] * 1e-6,
            x.spool,
            x.check,
            x.torque_drive,
            x.torque_load,
            x.force,
            f.port_a * LPM_PER_M3_S,
            f.port_b * LPM_PER_M3_S,
            f.port_c * LPM_PER_M3_S,
            f.leakage * LPM_PER_M3_S,
        ];
        for v in nums {
            let _ = write!(s, "{v},");
        }
        let _ = writeln!(
            s,
            "{},{},{}",
            u8::from(x.valve_open),
            u8::from(x.out.cavitating),
            x.mode.name()
        );
    }
    s
}
