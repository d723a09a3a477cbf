//! CSV time series of a run: a header with units in every column name, one row per
//! output step, numbers in Rust's shortest round-trip form (so equal runs give equal
//! bytes and a reader gets the exact values back).

use crate::coupling::{RunOutput, Sample};
use crate::mechanism::Frame;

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

/// Columns appended for a contact-load run (the mechanism), in order.
pub const MECHANISM_COLUMNS: [&str; 10] = [
    "torque_load_geometric_nm",
    "torque_load_power_nm",
    "lever_angle_deg",
    "locked",
    "lock_margin_mm",
    "force_cam_intermediate_n",
    "force_intermediate_tappet_n",
    "force_retainer_sprag_n",
    "force_valve_seat_n",
    "valve_speed_m_s",
];

/// Litres per minute in one m³/s.
pub const LPM_PER_M3_S: f64 = 60_000.0;

/// The CSV text of a run: [`RUN_COLUMNS`], and with the contact load model also
/// [`MECHANISM_COLUMNS`] (an empty cell where a value is undefined, e.g. the power
/// balance while the sprag cam stands still, or the lock margin without contact).
pub fn run_csv(out: &RunOutput) -> String {
    samples_csv(&out.samples, &out.frames)
}

fn samples_csv(samples: &[Sample], frames: &[Frame]) -> String {
    use std::fmt::Write as _;
    let mech = !frames.is_empty();
    let mut s = RUN_COLUMNS.join(",");
    if mech {
        s.push(',');
        s.push_str(&MECHANISM_COLUMNS.join(","));
    }
    s.push('\n');
    for (k, x) in samples.iter().enumerate() {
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
        let _ = write!(
            s,
            "{},{},{}",
            u8::from(x.valve_open),
            u8::from(x.out.cavitating),
            x.mode.name()
        );
        if let Some(f) = frames.get(k).filter(|_| mech) {
            let cell = |v: f64| {
                if v.is_finite() {
                    format!("{v}")
                } else {
                    String::new()
                }
            };
            let (locked, margin) = f
                .lock
                .as_ref()
                .map_or((0, f64::NAN), |l| (u8::from(l.locked), l.margin * 1e3));
            let _ = write!(
                s,
                ",{},{},{},{},{},{},{},{},{},{}",
                cell(f.load.geometric),
                cell(f.load.power),
                f.lever_angle.to_degrees(),
                locked,
                cell(margin),
                f.pair_force[0],
                f.pair_force[1],
                f.pair_force[2],
                f.pair_force[3],
                f.valve_speed
            );
        }
        s.push('\n');
    }
    s
}
