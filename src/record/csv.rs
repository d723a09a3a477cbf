//! CSV time series of a run (written directly: no field needs quoting): a header with
//! units in every column name, one row per output step, numbers as the shortest text
//! that reads back as the same f64 — plain or with an exponent, whichever is shorter
//! (`1e-200`, not 200 zeros; at most 24 characters) — so equal runs give equal bytes
//! and a reader gets the exact values back; an empty cell where a value is undefined.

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
    // of a run's process time through a String per cell; docs/performance-log.md).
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

/// One number as a CSV cell: the shortest text that reads back as the same f64 (the
/// digits nearest the value; at an exact tie between two, the even one), in plain or
/// exponent notation, whichever is shorter (at most 24 characters:
/// `-1.2345678901234567e-308`); an empty cell where the value is undefined (NaN, ±∞).
/// Zero is `0` whatever its sign (a `-0` is an artefact of a product, not a reading).
pub fn cell(v: f64) -> String {
    let mut out = Vec::with_capacity(24);
    push_cell(&mut out, v);
    // ASCII digits, signs, '.', 'e'.
    String::from_utf8(out).expect("ASCII number")
}

/// Appends [`cell`]`(v)` to `out`: the shortest round-trip digits from zmij (Schubfach:
/// the shortest digits nearest the value), laid out in exponent notation when that is
/// shorter, else in plain notation. That is the text of the shorter of `format!("{v}")`
/// and `format!("{v:e}")` at half their cost, except at an exact tie between two
/// shortest digit strings (57 of the test's 800 000 values), where the standard library
/// takes the upper one and zmij the even one: both read back as `v` (tested).
pub fn push_cell(out: &mut Vec<u8>, v: f64) {
    if v == 0.0 {
        out.push(b'0');
        return;
    }
    if !v.is_finite() {
        return;
    }
    let mut text = zmij::Buffer::new();
    let mut digits = [0u8; 32];
    let (negative, nd, exp) = decimal(text.format_finite(v).as_bytes(), &mut digits);
    let digits = &digits[..nd];
    // At most 24 bytes come out (`-1.2345678901234567e-308`); plain notation is taken
    // only when it is not longer than that.
    let mut line = [b'0'; 48];
    let mut n = 0;
    let mut put = |bytes: &[u8], n: &mut usize| {
        line[*n..*n + bytes.len()].copy_from_slice(bytes);
        *n += bytes.len();
    };
    if negative {
        put(b"-", &mut n);
    }
    // `{:e}`: d[.ddd]e<exp>; plain: the digits around the point, zeros as needed.
    let nd = nd as i64;
    let mut exp_text = [0u8; 4];
    let mut exp_len = 0;
    let mut e = exp.unsigned_abs();
    loop {
        exp_text[exp_len] = b'0' + (e % 10) as u8;
        exp_len += 1;
        e /= 10;
        if e == 0 {
            break;
        }
    }
    exp_text[..exp_len].reverse();
    let scientific = nd + i64::from(nd > 1) + 1 + i64::from(exp < 0) + exp_len as i64;
    let plain = if exp >= 0 {
        if nd <= exp + 1 { exp + 1 } else { nd + 1 }
    } else {
        2 + (-exp - 1) + nd
    };
    if scientific < plain {
        put(&digits[..1], &mut n);
        if nd > 1 {
            put(b".", &mut n);
            put(&digits[1..], &mut n);
        }
        put(if exp < 0 { b"e-" } else { b"e" }, &mut n);
        put(&exp_text[..exp_len], &mut n);
    } else if exp >= 0 {
        let int = (exp + 1) as usize;
        if digits.len() <= int {
            put(digits, &mut n);
            // The zeros up to the point: `line` is filled with them.
            n += int - digits.len();
        } else {
            put(&digits[..int], &mut n);
            put(b".", &mut n);
            put(&digits[int..], &mut n);
        }
    } else {
        put(b"0.", &mut n);
        n += (-exp - 1) as usize;
        put(digits, &mut n);
    }
    out.extend_from_slice(&line[..n]);
}

/// A finite nonzero number's text (`-12.5`, `1.25e-7`, `1e+30`, `0.00125`,
/// `12340000.0`) as its sign, its significant digits (no leading or trailing zeros;
/// written into `digits`, their count returned) and the decimal exponent of the first
/// digit (`1.25e-7`: `125`, −7).
fn decimal(text: &[u8], digits: &mut [u8; 32]) -> (bool, usize, i64) {
    let (negative, body) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let mut n = 0; // digits kept (from the first nonzero one)
    let mut significant = 0; // up to the last nonzero one
    let mut before_point = 0i64; // digits before the point, leading zeros included
    let mut leading_zeros = 0i64;
    let mut seen_point = false;
    let mut k = 0;
    while k < body.len() {
        match body[k] {
            b'.' => seen_point = true,
            b'e' | b'E' => break,
            c => {
                if !seen_point {
                    before_point += 1;
                }
                if n == 0 && c == b'0' {
                    leading_zeros += 1;
                } else if n < digits.len() {
                    digits[n] = c;
                    n += 1;
                    if c != b'0' {
                        significant = n;
                    }
                }
            }
        }
        k += 1;
    }
    // The exponent after `e`, with its sign.
    let mut shift = 0i64;
    let mut minus = false;
    for &c in body.get(k + 1..).unwrap_or(&[]) {
        match c {
            b'-' => minus = true,
            b'0'..=b'9' => shift = shift * 10 + i64::from(c - b'0'),
            _ => {}
        }
    }
    let shift = if minus { -shift } else { shift };
    (
        negative,
        significant.max(1),
        before_point - 1 - leading_zeros + shift,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition [`cell`] implements: the shorter of the standard library's two
    /// notations ([`crate::scene::json::short_number`]), `0` for zero, empty if undefined.
    fn reference(v: f64) -> String {
        if v == 0.0 {
            "0".into()
        } else if v.is_finite() {
            crate::scene::json::short_number(v)
        } else {
            String::new()
        }
    }

    #[test]
    fn a_cell_is_the_shorter_of_the_two_notations_of_the_standard_library_but_at_ties() {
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
        let mut ties = 0;
        for v in values {
            let (got, want) = (cell(v), reference(v));
            if got == want {
                continue;
            }
            // The one difference allowed: an exact tie between two shortest digit
            // strings, which the standard library rounds up and zmij to the even digit.
            // Both read back as v, in the same notation and length, one unit apart in
            // the last digit, ours even.
            let what = format!("{v:?} ({:#x}): {got} against {want}", v.to_bits());
            assert_eq!(got.len(), want.len(), "{what}");
            assert_eq!(
                got.parse::<f64>().map(f64::to_bits),
                Ok(v.to_bits()),
                "{what}"
            );
            let last = |t: &str| {
                let m = t.split('e').next().unwrap_or(t);
                let d = m.bytes().rfind(u8::is_ascii_digit).unwrap_or(b'0');
                (m.len(), i32::from(d - b'0'))
            };
            let ((lg, dg), (lw, dw)) = (last(&got), last(&want));
            assert!(lg == lw && dg % 2 == 0 && (dg - dw).abs() == 1, "{what}");
            assert_eq!(got[..lg - 1], want[..lw - 1], "{what}");
            ties += 1;
        }
        // Ties are rare (an exact binary value halfway between two 17-digit decimals).
        assert!(ties < 100, "{ties} ties");
    }
}
