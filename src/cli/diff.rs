//! `vvl diff A B`: two run summaries (JSON) or two run CSVs compared by name, with
//! deltas, within a tolerance; exit 1 on a difference beyond it — the regression test
//! of a run.

use std::path::{Path, PathBuf};

use clap::Args;

use vvl::record::golden;
use vvl::scene::json::{parse_value, read_input};

use super::{EXIT_FAILED, EXIT_OK};

/// Keys of a summary not compared: where it comes from, and the event list (its
/// content is in the switches and counts; its times move with any change).
const SUMMARY_SKIP: [&str; 2] = ["provenance", "events"];

/// Arguments of `vvl diff`.
#[derive(Debug, Args)]
pub struct DiffArgs {
    /// The reference: a summary (`vvl run --out`, JSON) or a run CSV (`--csv`).
    a: PathBuf,
    /// The one compared with it, of the same kind.
    b: PathBuf,
    /// Relative tolerance: numbers are equal when |a − b| ≤ atol + rtol · max(|a|, |b|).
    #[arg(long, default_value_t = 1e-9)]
    rtol: f64,
    /// Absolute tolerance (in the numbers' own units).
    #[arg(long, default_value_t = 0.0)]
    atol: f64,
}

fn is_csv(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

pub fn run(a: DiffArgs) -> anyhow::Result<u8> {
    if !(a.rtol.is_finite() && a.rtol >= 0.0 && a.atol.is_finite() && a.atol >= 0.0) {
        return Err(vvl::Error::Param("--rtol and --atol must be finite and ≥ 0".into()).into());
    }
    if is_csv(&a.a) != is_csv(&a.b) {
        return Err(vvl::Error::Param(format!(
            "{} and {} are not of the same kind (a CSV and a summary)",
            a.a.display(),
            a.b.display()
        ))
        .into());
    }
    let lines = if is_csv(&a.a) {
        csv_diff(&a.a, &a.b, a.rtol, a.atol)?
    } else {
        let x = parse_value(&a.a, &read_input(&a.a)?)?;
        let y = parse_value(&a.b, &read_input(&a.b)?)?;
        golden::compare_within(&x, &y, a.rtol, a.atol, &SUMMARY_SKIP)
            .iter()
            .map(ToString::to_string)
            .collect()
    };
    if lines.is_empty() {
        outln!("no differences");
        return Ok(EXIT_OK);
    }
    outln!("{} difference(s)", lines.len());
    for l in &lines {
        outln!("  {l}");
    }
    Ok(EXIT_FAILED)
}

/// A CSV: its header and rows of cells.
fn read_csv(path: &Path) -> vvl::Result<(Vec<String>, Vec<Vec<String>>)> {
    let text = read_input(path)?;
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let bad = |line: String, e: csv::Error| vvl::Error::input(path, line, e.to_string());
    let header: Vec<String> = r
        .headers()
        .map_err(|e| bad("line 1".into(), e))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| bad(format!("row {}", i + 1), e))?;
        rows.push(rec.iter().map(str::to_string).collect());
    }
    Ok((header, rows))
}

/// Column by column: the rows that differ, the largest |Δ| and where.
fn csv_diff(a: &Path, b: &Path, rtol: f64, atol: f64) -> vvl::Result<Vec<String>> {
    let (ha, ra) = read_csv(a)?;
    let (hb, rb) = read_csv(b)?;
    let mut out = Vec::new();
    for c in ha.iter().filter(|c| !hb.contains(c)) {
        out.push(format!("column {c}: only in {}", a.display()));
    }
    for c in hb.iter().filter(|c| !ha.contains(c)) {
        out.push(format!("column {c}: only in {}", b.display()));
    }
    if ra.len() != rb.len() {
        out.push(format!("rows: {} → {}", ra.len(), rb.len()));
    }
    let t_col = ha.iter().position(|c| c == "t_s");
    for (i, c) in ha.iter().enumerate() {
        let Some(j) = hb.iter().position(|d| d == c) else {
            continue;
        };
        let (mut n, mut worst, mut at) = (0usize, 0.0f64, None);
        for (k, (x, y)) in ra.iter().zip(&rb).enumerate() {
            let (sx, sy) = (
                x.get(i).map_or("", String::as_str),
                y.get(j).map_or("", String::as_str),
            );
            if sx == sy {
                continue;
            }
            match (sx.parse::<f64>(), sy.parse::<f64>()) {
                (Ok(u), Ok(v)) => {
                    let d = (u - v).abs();
                    if d > atol + rtol * u.abs().max(v.abs()) {
                        n += 1;
                        if d > worst || at.is_none() {
                            worst = d;
                            at = Some(k);
                        }
                    }
                }
                _ => {
                    n += 1;
                    at.get_or_insert(k);
                }
            }
        }
        if let Some(k) = at {
            let when = t_col
                .and_then(|t| ra[k].get(t))
                .map_or(format!("row {}", k + 1), |t| format!("t_s = {t}"));
            out.push(format!(
                "column {c}: {n} row(s) differ, largest |Δ| {} at {when}",
                vvl::record::cell(worst)
            ));
        }
    }
    Ok(out)
}
