//! `vvl run SCENE`.

use std::io::{IsTerminal as _, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use vvl::coupling::Summary;
use vvl::record::{RecordTarget, is_stdout, record_run_to, run_csv, write_atomic};
use vvl::run::{run_scene, summarise_scene};
use vvl::scene::load_scene;

use super::{EXIT_FAILED, EXIT_OK, EXIT_RUNTIME};

/// Arguments of `vvl run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scene file (JSON; docs/files.md, *Scene (JSON)*).
    scene: PathBuf,
    /// Override a scene value: `dotted.key=value` (JSON value, or a string); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Print the summary JSON on stdout (instead of the text summary).
    #[arg(long)]
    json: bool,
    /// Write the summary JSON to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write the time series CSV to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Write a Rerun recording (.rrd) to FILE.
    #[arg(long, value_name = "FILE", conflicts_with = "connect")]
    rrd: Option<PathBuf>,
    /// Stream the recording to a running viewer (`rerun`): `--connect` or `--connect=HOST[:PORT]`.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = "127.0.0.1")]
    connect: Option<String>,
    /// Record every N-th output row (and the last) to keep recordings of long runs small.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
    /// Record from this simulated time on (s): the viewer opens the recording at its
    /// first moment (e.g. the peak of a valve event, to see the contact forces at once).
    #[arg(long, value_name = "T_S")]
    record_from: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Run a sprag profile that fails the self-lock check with the scene's geometry
    /// (the same as `--set sim.allow_invalid_profile=true`; the summary says so).
    #[arg(long)]
    allow_invalid_profile: bool,
    /// Exit 1 when a commanded switch does not reach its lock (the summary's `verdict`
    /// names it), as `vvl check` does for a failed check; without it the verdict is
    /// reported and the exit is 0
    #[arg(long)]
    require_reached: bool,
}

/// The (flag, path) pairs of the outputs asked for.
pub(super) fn outputs<'p>(
    pairs: &[(&'static str, &'p Option<PathBuf>)],
) -> Vec<(&'static str, &'p Path)> {
    pairs
        .iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p)))
        .collect()
}

/// Where the provenance of the CSV `csv` goes: `csv` with `.provenance.json` appended
/// (`run.csv` → `run.csv.provenance.json`).
pub fn provenance_sidecar(csv: &Path) -> PathBuf {
    let mut name = csv.as_os_str().to_owned();
    name.push(".provenance.json");
    PathBuf::from(name)
}

/// The sidecar of a CSV: which CSV (its name and content hash) and where it comes from.
#[derive(serde::Serialize)]
struct CsvProvenance<'a> {
    /// The CSV as written.
    csv_file: String,
    /// SHA-256 of the CSV's bytes (lower-case hex): ties the sidecar to its CSV.
    csv_sha256: String,
    /// The run's provenance (as in the summary).
    provenance: Option<&'a vvl::coupling::Provenance>,
}

/// Seconds between progress lines on stderr when it is not a terminal.
pub const PROGRESS_LINE_S: u64 = 5;

pub fn run_cmd(a: RunArgs) -> anyhow::Result<u8> {
    let mut sets = a.sets.clone();
    if a.allow_invalid_profile {
        sets.push("sim.allow_invalid_profile=true".into());
    }
    let scene = load_scene(&a.scene, &sets)?;
    if let Some(t) = a.record_from
        && !(t.is_finite() && (0.0..=scene.setup.t_end).contains(&t))
    {
        return Err(vvl::Error::Param(format!(
            "--record-from {t}: must be a time within the run, 0 … {} s (sim.t_end_s)",
            scene.setup.t_end
        ))
        .into());
    }
    // The CSV's provenance goes beside it (not into it, so that a CSV is the same
    // bytes whatever paths and overrides produced the same scene).
    let sidecar = a
        .csv
        .as_deref()
        .filter(|p| !p.as_os_str().eq("-"))
        .map(provenance_sidecar);
    // Every output checked before the run: directories, collisions, inputs, stdout.
    let dests = super::checked_outputs(
        &outputs(&[
            ("--out", &a.out),
            ("--csv", &a.csv),
            ("--csv (its provenance)", &sidecar),
            ("--rrd", &a.rrd),
        ]),
        &scene.inputs,
        a.json,
    )?;
    // With an output on standard output the text summary goes to stderr.
    let summary_to_stderr = dests.iter().any(is_stdout);
    let setup = &scene.setup;
    let bar = ProgressBar::with_draw_target(
        Some((setup.t_end * 1e3).round() as u64),
        ProgressDrawTarget::hidden(),
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} {msg} [{bar:40}] {pos}/{len} ms simulated ({elapsed}, ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(setup.name.clone());
    let terminal = std::io::stderr().is_terminal();
    let started = Instant::now();
    let mut shown = false;
    let mut last_line = started;
    // Ctrl-C (SIGINT, SIGTERM, SIGHUP) from here to the end of the run stops it at the
    // next output row; the outputs of the rows so far are then written, marked
    // `interrupted`.
    super::run_phase(true);
    let output = run_scene(&scene, &mut |t| {
        let now = Instant::now();
        if !a.quiet && now.duration_since(started) > Duration::from_secs(1) {
            if terminal {
                if !shown {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                    shown = true;
                }
            } else if now.duration_since(last_line) >= Duration::from_secs(PROGRESS_LINE_S) {
                // Not a terminal (a log, CI): a line every few seconds.
                last_line = now;
                let wall = now.duration_since(started).as_secs_f64();
                let eta = wall * (setup.t_end - t).max(0.0) / t.max(1e-12);
                eprintln!(
                    "{}: {t:.3} of {} s simulated ({:.0} %), {wall:.0} s wall, ETA {eta:.0} s",
                    setup.name,
                    setup.t_end,
                    100.0 * t / setup.t_end
                );
            }
        }
        bar.set_position((t * 1e3) as u64);
        !super::interrupted()
    });
    // The simulation's own wall time, for the summary: without the start-up before it
    // and the outputs' writing after it (the process time is both and this).
    let simulated_in = started.elapsed();
    // From the end of the simulation to the last write, a signal waits for the writes.
    let writing = super::write_phase();
    let output = output?;
    bar.finish_and_clear();
    if output.interrupted {
        eprintln!(
            "interrupted at t = {} s: writing the outputs of the rows so far (status \"interrupted\")",
            output.samples.last().map_or(0.0, |x| x.t)
        );
    }
    let summary = summarise_scene(&scene, &output);
    let json = vvl::record::json_text(&summary).context("serialising the summary")?;
    // Outputs first, so that a diverged run still leaves complete files; all of them
    // from this run, even with another run writing the same ones.
    let lock = vvl::record::lock_outputs(&dests)?;
    if let Some(path) = &a.csv {
        let mut csv = run_csv(&output);
        // A run of an invalid profile (asked for) is marked in its first line.
        if let Some(p) = summary.profile_check.as_ref().filter(|p| !p.valid) {
            csv.insert_str(
                0,
                &format!(
                    "# INVALID PROFILE: fails the self-lock check ({}); run with allow_invalid_profile\n",
                    p.failed_checks.join(", ")
                ),
            );
        }
        write_atomic(path, csv.as_bytes())?;
        if let Some(side) = &sidecar {
            let text = vvl::record::json_text(&CsvProvenance {
                csv_file: path.display().to_string(),
                csv_sha256: vvl::scene::sha256_hex(csv.as_bytes()),
                provenance: summary.provenance.as_ref(),
            })
            .context("serialising the CSV's provenance")?;
            write_atomic(side, text.as_bytes())?;
        }
    }
    let target = match (&a.rrd, &a.connect) {
        (Some(p), _) => Some(RecordTarget::File(p.clone())),
        (None, Some(addr)) => Some(RecordTarget::Connect(addr.clone())),
        (None, None) => None,
    };
    if let Some(t) = &target {
        let rows = vvl::record::RecordRows {
            every: a.record_every as usize,
            from_s: a.record_from.unwrap_or(f64::NEG_INFINITY),
        };
        record_run_to(t, &scene, &output, &summary, rows)?;
    }
    if let Some(path) = &a.out {
        write_atomic(path, json.as_bytes())?;
    }
    drop(lock);
    // A closed stdout (`vvl run … | head`) is not an error of the run.
    let mut stdout: Box<dyn Write> = if summary_to_stderr {
        Box::new(std::io::stderr().lock())
    } else {
        Box::new(std::io::stdout().lock())
    };
    let _ = if a.json {
        write!(stdout, "{json}")
    } else {
        print_summary(&mut stdout, &summary, simulated_in).and_then(|()| {
            match output.phase_seconds {
                Some(p) => {
                    let phases: Vec<String> = p
                        .named()
                        .iter()
                        .map(|(name, s)| format!("{name} {s:.3} s"))
                        .collect();
                    writeln!(stdout, "  wall by phase: {}", phases.join(", "))
                }
                None => Ok(()),
            }
        })
    };
    if let Some(d) = &output.divergence {
        eprintln!("error: {d}");
        return Ok(EXIT_RUNTIME);
    }
    drop(writing);
    if output.interrupted {
        return Ok(super::EXIT_INTERRUPTED);
    }
    if a.require_reached && !summary.verdict.pass {
        return Ok(EXIT_FAILED);
    }
    Ok(EXIT_OK)
}

fn print_summary(o: &mut impl Write, s: &Summary, wall: Duration) -> std::io::Result<()> {
    writeln!(
        o,
        "{}: {} to t = {} s ({} load model)",
        s.scene, s.status, s.t_end_s, s.load_model
    )?;
    if let Some(p) = s.profile_check.as_ref().filter(|p| !p.valid) {
        writeln!(
            o,
            "  WARNING: the sprag profile fails the self-lock check ({}); run with sim.allow_invalid_profile",
            p.failed_checks.join(", ")
        )?;
    }
    for w in &s.switches {
        let resp = w
            .response_s
            .map_or("not reached".to_string(), |r| format!("{r:.3} s"));
        let lift = w
            .lift_held_mm
            .map_or("-".to_string(), |l| format!("{l:.2} mm"));
        writeln!(
            o,
            "  {:>6.3} s  {:>6} → {:<6}  response {:<12} final {:7.2}° (target {:.1}°), lift {}, setback {:.2}° over {} open events, {} valve-closed window(s){}",
            w.t_command_s,
            w.from,
            w.to,
            resp,
            super::nz(w.final_deg, 2),
            super::nz(w.target_deg, 1),
            lift,
            super::nz(w.max_setback_deg, 2),
            w.open_events,
            w.valve_closed_windows,
            match w.finished_with_valve_closed {
                Some(false) => ", settled during a valve event",
                _ => "",
            }
        )?;
    }
    writeln!(o, "  verdict: {}", s.verdict.text)?;
    if let Some(m) = &s.mechanism {
        let worst = m
            .valve_events
            .iter()
            .filter(|e| e.at_lock)
            .map(|e| e.lift_error_percent.abs())
            .fold(0.0, f64::max);
        let margin = m.min_held_lock_margin_mm().unwrap_or(f64::INFINITY);
        let pct = |x: Option<f64>| x.map_or("n/a".to_string(), |v| format!("{v:.2} %"));
        writeln!(
            o,
            "  mechanism: {} valve events (levels {:.2} / {:.2} / {:.2} mm, worst peak at a lock {:.2} % off its level), {} valve separations, min lock margin held {:.3} mm",
            m.valve_events.len(),
            m.levels_mm.high,
            m.levels_mm.middle,
            m.levels_mm.low,
            worst,
            m.valve_separations,
            margin
        )?;
        writeln!(
            o,
            "  load audit over {} flank rows: contact vs F·x(θ) {}, power balance vs contact {} per valve event ({} row by row over {} rows)",
            m.load_audit.rows,
            pct(m.load_audit.contact_vs_geometric_rms_percent),
            pct(m.load_audit.power_balance_events_rms_percent),
            pct(m.load_audit.power_vs_contact_rms_percent),
            m.load_audit.power_rows
        )?;
    }
    writeln!(
        o,
        "  peak pressure {:.3} MPa gauge, min {:.4} MPa gauge, cavitation {:.4} s, check valve closures {}",
        super::nz(s.peak_pressure_mpa_g, 3),
        super::nz(s.min_pressure_mpa_g, 4),
        super::nz(s.cavitation_s, 4),
        s.check_valve_closures
    )?;
    let caveat = s.cavity_collapse_caveat();
    for c in &s.cavity_collapse_peaks {
        writeln!(o, "  {}", c.describe(caveat))?;
    }
    writeln!(
        o,
        "  volume balance residual {:.2e} (relative), integrator {} steps ({} rejected), wall {:.3} s",
        s.volume_residual_relative,
        s.integrator.stats.steps,
        s.integrator.stats.rejected,
        wall.as_secs_f64()
    )
}
