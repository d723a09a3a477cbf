//! Everything written out: JSON reports (atomic), CSV, golden comparison, Rerun
//! recordings. The simulation core never depends on this module.
//!
//! The recordings: what they all share ([`recording`]: targets, timelines, the blueprint,
//! column-wise series), `vvl check`'s, the table run's and the mechanism run's, and the
//! run's dispatcher ([`record_run_to`]).

mod atomic;
mod check_rrd;
mod csv;
pub mod golden;
pub mod heatmap;
pub mod histogram;
mod mechanism_rrd;
pub mod raster;
pub mod recording;
mod run_rrd;
mod table_rrd;

pub use atomic::{
    Destination, OutputLock, PARTIAL_SUFFIX, Staged, check_outputs, is_stdout, lock_outputs,
    partial_dirs, remove_own_partials, remove_stale_partials, resolve, write_atomic,
};
pub use check_rrd::{SWING_TIMELINE, record_check, swing_tick};
pub use csv::{MECHANISM_COLUMNS, RUN_COLUMNS, cell, mechanism_columns, run_csv};
pub use recording::{
    FACE_HALF_LENGTH_MM, FORCE_N_PER_MM, RUN_APP_ID, RecordRows, RecordTarget, SIM_TIME, STEP,
    connect_stream, finish_recording, flush_stream, open_recording, run_blueprint,
};
pub use run_rrd::{record_run, record_run_file, record_run_to};

/// A report as pretty JSON text with a final newline (keys in the order of the
/// types' fields), every zero written without a sign: `-0.0` is an artefact of a
/// product, not a reading. Numbers are otherwise as serde_json writes them, the
/// shortest text that reads back as the same f64.
pub fn json_text<T: serde::Serialize>(value: &T) -> serde_json::Result<String> {
    let text = serde_json::to_string_pretty(value)?;
    Ok(unsign_zeros(&text) + "\n")
}

/// `text` (JSON) with each number token `-0.0` written `0.0`; strings are left alone.
fn unsign_zeros(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut escaped, mut last) = (false, false, 0);
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if in_string {
            if escaped {
                escaped = false;
            } else if c == b'\\' {
                escaped = true;
            } else if c == b'"' {
                in_string = false;
            }
        } else if c == b'"' {
            in_string = true;
        } else if b[i..].starts_with(b"-0.0")
            && !b
                .get(i + 4)
                .is_some_and(|d| d.is_ascii_digit() || *d == b'e' || *d == b'E')
            && (i == 0 || !b[i - 1].is_ascii_digit())
        {
            out.push_str(&text[last..i]);
            last = i + 1; // drop the sign
        }
        i += 1;
    }
    out.push_str(&text[last..]);
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_text_writes_zeros_without_a_sign_and_leaves_strings() {
        let v = serde_json::json!({"a": -0.0, "b": [-0.0, -0.05, -0.01e-300, 1.0], "s": "-0.0 \" -0.0"});
        let t = super::json_text(&v).unwrap();
        let back: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert!(back["a"].as_f64().unwrap().is_sign_positive());
        assert!(back["b"][0].as_f64().unwrap().is_sign_positive());
        assert_eq!(back["b"][1], -0.05);
        assert_eq!(back["b"][2], -1e-302);
        assert_eq!(back["s"], "-0.0 \" -0.0");
        assert!(!t.contains(": -0.0,"), "{t}");
    }
}
