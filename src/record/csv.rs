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
    // Written straight into one buffer, each number formatted once ([`push_cell`]): the
    // fields are numbers, 0/1, mode names and column names, none of which needs
    // quoting, so this is what the `csv` crate writes for them (the run's CSV was 10–15 %
    // of a run's process time through a String per cell; docs/development.md).
    let mut out: Vec<u8> = Vec::with_capacity(64 + samples.len() * 24 * header.len());
    out.extend_from_slice(header.join(",").as_bytes());
    out.push(b'\n');
    for (k, x) in samples.iter().enumerate() {
        let f = &x.out.flows;
        // The crank angle within the engine cycle (720° of crank), and which cycle.
        let (crank, cycle) = crank_in_cycle(x.crank);
        let mut row = Row::new(&mut out);
        row.num(x.t);
        row.num(crank.to_degrees());
        row.text(&cycle.to_string());
        for v in [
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
        ] {
            row.num(v);
        }
        row.text(bit(x.valve_open));
        row.text(bit(x.out.cavitating));
        row.text(x.mode.name());
        if let Some(r) = rows.get(k).filter(|_| mech) {
            let (locked, margin) = r
                .lock
                .as_ref()
                .map_or((false, f64::NAN), |l| (l.locked, l.margin * 1e3));
            let reading = &r.reading;
            row.num(r.audit.geometric);
            row.num(r.audit.power);
            row.num(reading.lever_angle.to_degrees());
            row.text(bit(locked));
            row.num(margin);
            for &v in reading
                .pair_force
                .values()
                .chain(reading.pair_friction.values())
            {
                row.num(v);
            }
            row.num(reading.valve_speed);
        }
        out.push(b'\n');
    }
    // Every field is ASCII (numbers, mode names, column names).
    String::from_utf8(out).expect("ASCII CSV")
}

/// `0` or `1`.
fn bit(b: bool) -> &'static str {
    if b { "1" } else { "0" }
}

/// One CSV line being written: the fields, separated by commas.
struct Row<'a> {
    out: &'a mut Vec<u8>,
    first: bool,
}

impl<'a> Row<'a> {
    fn new(out: &'a mut Vec<u8>) -> Self {
        Self { out, first: true }
    }
    fn sep(&mut self) {
        if !std::mem::take(&mut self.first) {
            self.out.push(b',');
        }
    }
    fn num(&mut self, v: f64) {
        self.sep();
        push_cell(self.out, v);
    }
    fn text(&mut self, t: &str) {
        self.sep();
        self.out.extend_from_slice(t.as_bytes());
    }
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
    let mut out = Vec::with_capacity(24);
    push_cell(&mut out, v);
    // ASCII digits, signs, '.', 'e'.
    String::from_utf8(out).expect("ASCII number")
}

/// Appends [`cell`]`(v)` to `out`, formatting the number once: the shortest round-trip
/// digits and exponent from Rust's `{:e}` (the digits `{}` prints too: both are the
/// standard library's shortest representation), laid out in plain notation when that is
/// not longer — the same text as the shorter of `format!("{v}")` and `format!("{v:e}")`
/// (tested against both on random bit patterns).
pub fn push_cell(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 {
        out.push(b'0');
        return;
    }
    if !v.is_finite() {
        return;
    }
    let mut buf = Scratch::default();
    // Writing into a 32-byte buffer cannot fail: `{:e}` of an f64 is at most 24 bytes.
    std::fmt::Write::write_fmt(&mut buf, format_args!("{v:e}")).expect("f64 in 32 bytes");
    let s = &buf.bytes[..buf.len];
    let (sign, body) = match s.split_first() {
        Some((b'-', rest)) => (1, rest),
        _ => (0, s),
    };
    let e = body.iter().position(|&c| c == b'e').unwrap_or(body.len());
    let mantissa = &body[..e];
    let exp: i64 = std::str::from_utf8(&body[(e + 1).min(body.len())..])
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    // The digits, without the mantissa's point ("1" or "1.2345").
    let (first, rest) = (&mantissa[..1], mantissa.get(2..).unwrap_or(&[]));
    let nd = 1 + rest.len() as i64;
    let plain_len = sign
        + if exp >= 0 {
            if nd <= exp + 1 { exp + 1 } else { nd + 1 }
        } else {
            1 + 1 + (-exp - 1) + nd
        };
    if (s.len() as i64) < plain_len {
        out.extend_from_slice(s);
        return;
    }
    if sign == 1 {
        out.push(b'-');
    }
    let digit = |k: i64| -> u8 {
        if k == 0 {
            first[0]
        } else {
            rest.get(k as usize - 1).copied().unwrap_or(b'0')
        }
    };
    if exp >= 0 {
        for k in 0..=exp {
            out.push(digit(k));
        }
        if nd > exp + 1 {
            out.push(b'.');
            for k in exp + 1..nd {
                out.push(digit(k));
            }
        }
    } else {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-exp - 1) as usize));
        out.extend_from_slice(first);
        out.extend_from_slice(rest);
    }
}

/// A fixed buffer for one formatted number.
#[derive(Default)]
struct Scratch {
    bytes: [u8; 32],
    len: usize,
}

impl std::fmt::Write for Scratch {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        let slot = self.bytes.get_mut(self.len..end).ok_or(std::fmt::Error)?;
        slot.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition [`cell`] implements: the shorter of the two notations.
    fn reference(v: f64) -> String {
        if v == 0.0 {
            "0".into()
        } else if v.is_finite() {
            let plain = format!("{v}");
            let exp = format!("{v:e}");
            if exp.len() < plain.len() { exp } else { plain }
        } else {
            String::new()
        }
    }

    #[test]
    fn a_cell_is_the_shorter_of_the_two_notations_of_the_standard_library() {
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = || {
            // SplitMix64: random bit patterns over every exponent.
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let mut values = vec![
            1.0,
            -1.0,
            0.1,
            0.25,
            1e-3,
            1.25e-4,
            10.0,
            100.0,
            1e15,
            1e16,
            1e21,
            1e22,
            123456789.0,
            1234.5678,
            -0.000125,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            0.3,
            2.0 / 3.0,
            1e-5,
            12e-5,
            0.0012,
            9.999e-5,
            1e100,
            1.5e300,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for _ in 0..200_000 {
            values.push(f64::from_bits(next()));
        }
        // Values of a run's size: decimals over a few decades, integers, round numbers.
        for k in 0..200_000u64 {
            let r = (next() >> 11) as f64 / (1u64 << 53) as f64;
            let scale = 10f64.powi((k % 24) as i32 - 12);
            values.push(r * scale);
            values.push(-((k as f64) * scale).round());
            values.push((r * 1e6).round() / 1e3);
        }
        for v in values {
            assert_eq!(cell(v), reference(v), "{v:?} ({:#x})", v.to_bits());
        }
    }
}
