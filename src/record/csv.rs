//! CSV time series of a run (written with the `csv` crate): a header with units in
//! every column name, one row per output step, numbers as the shortest text that reads
//! back as the same f64 — plain or with an exponent, whichever is shorter (`1e-200`,
//! not 200 zeros; at most 24 characters) — so equal runs give equal bytes and a reader
//! gets the exact values back; an empty cell where a value is undefined.

use crate::coupling::{RunOutput, Sample};
use crate::hydraulics::{Chamber, LPM_PER_M3_S, Line};
use crate::mechanism::{MechanismRow, Pair};

/// Column names, in order.
pub const RUN_COLUMNS: [&str; 26] = [
    "t_s",
    "crank_deg",
    "cycle",
    "swing_deg",
    "swing_speed_deg_s",
    "valve_lift_mm",
    "retainer_mm",
    "p_a1_mpa_g",
    "p_a2_mpa_g",
    "p_b1_mpa_g",
    "p_b2_mpa_g",
    "p_line_a_mpa_g",
    "p_line_b_mpa_g",
    "p_line_c_mpa_g",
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

/// Columns appended for a contact-load run (the mechanism), in order: these, then
/// `force_<pair>_n` (normal force) for each contact pair ([`Pair::ALL`]), then
/// `friction_<pair>_n` (friction force, signed along the tangent perp(n) of the first
/// body's normal), then `valve_speed_m_s`.
pub const MECHANISM_COLUMNS: [&str; 5] = [
    "torque_load_geometric_nm",
    "torque_load_power_nm",
    "lever_angle_deg",
    "locked",
    "lock_margin_mm",
];

/// Every column of a contact-load run after [`RUN_COLUMNS`].
pub fn mechanism_columns() -> Vec<String> {
    let mut cols: Vec<String> = MECHANISM_COLUMNS.iter().map(|c| c.to_string()).collect();
    cols.extend(Pair::ALL.iter().map(|p| format!("force_{p}_n")));
    cols.extend(Pair::ALL.iter().map(|p| format!("friction_{p}_n")));
    cols.push("valve_speed_m_s".into());
    cols
}

/// The CSV text of a run: [`RUN_COLUMNS`], and with the contact load model also
/// [`mechanism_columns`] (an empty cell where a value is undefined, e.g. the power
/// balance while the sprag cam stands still, or the lock margin without contact).
pub fn run_csv(out: &RunOutput) -> String {
    samples_csv(&out.samples, &out.rows)
}

fn samples_csv(samples: &[Sample], rows: &[MechanismRow]) -> String {
    let mech = !rows.is_empty();
    let mut header: Vec<String> = RUN_COLUMNS.iter().map(|c| c.to_string()).collect();
    if mech {
        header.extend(mechanism_columns());
    }
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing into memory cannot fail; a failure would be a bug worth a panic.
    w.write_record(&header).expect("CSV into memory");
    let mut record: Vec<String> = Vec::with_capacity(header.len());
    for (k, x) in samples.iter().enumerate() {
        record.clear();
        let f = &x.out.flows;
        // The crank angle within the engine cycle (720° of crank), and which cycle.
        let (crank, cycle) = crank_in_cycle(x.crank);
        record.push(cell(x.t));
        record.push(cell(crank.to_degrees()));
        record.push(cycle.to_string());
        let nums = [
            x.theta.to_degrees(),
            x.omega.to_degrees(),
            x.valve_lift * 1e3,
            x.pivot * 1e3,
            x.chambers[Chamber::A1] * 1e-6,
            x.chambers[Chamber::A2] * 1e-6,
            x.chambers[Chamber::B1] * 1e-6,
            x.chambers[Chamber::B2] * 1e-6,
            x.lines[Line::A] * 1e-6,
            x.lines[Line::B] * 1e-6,
            x.lines[Line::C] * 1e-6,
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
        record.extend(nums.into_iter().map(cell));
        record.push(u8::from(x.valve_open).to_string());
        record.push(u8::from(x.out.cavitating).to_string());
        record.push(x.mode.name().to_string());
        if let Some(row) = rows.get(k).filter(|_| mech) {
            let (locked, margin) = row
                .lock
                .as_ref()
                .map_or((0, f64::NAN), |l| (u8::from(l.locked), l.margin * 1e3));
            let r = &row.reading;
            record.push(cell(row.audit.geometric));
            record.push(cell(row.audit.power));
            record.push(cell(r.lever_angle.to_degrees()));
            record.push(locked.to_string());
            record.push(cell(margin));
            record.extend(
                r.pair_force
                    .values()
                    .chain(r.pair_friction.values())
                    .map(|&f| cell(f)),
            );
            record.push(cell(r.valve_speed));
        }
        w.write_record(&record).expect("CSV into memory");
    }
    let bytes = w.into_inner().expect("CSV into memory");
    // Every field is ASCII (numbers, mode names, column names).
    String::from_utf8(bytes).expect("ASCII CSV")
}

/// The crank angle `φ` (rad, unwrapped) as the angle within its engine cycle of 720°
/// of crank, `φ mod 4π` in [0, 4π), and the cycle's number `⌊φ / 4π⌋` (0 from crank 0°).
pub fn crank_in_cycle(crank: f64) -> (f64, i64) {
    let cycle = 4.0 * std::f64::consts::PI;
    (crank.rem_euclid(cycle), (crank / cycle).floor() as i64)
}

/// One number as a CSV cell: the shortest text that reads back as the same f64, in
/// plain or exponent notation, whichever is shorter (at most 24 characters:
/// `-1.2345678901234567e-308`); an empty cell where the value is undefined (NaN, ±∞).
/// Zero is `0` whatever its sign (a `-0` is an artefact of a product, not a reading).
pub fn cell(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_finite() {
        crate::scene::json::short_number(v)
    } else {
        String::new()
    }
}
