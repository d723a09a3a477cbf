//! The `vvl` command line: parse (clap) → validate into library types → run → exit code.
//!
//! Exit codes: 0 ok, 1 a check failed (invalid profile, golden mismatch), 2 bad input,
//! 3 the run itself failed (e.g. an output could not be written).

/// `println!` to stdout that ignores a closed pipe (`vvl check … | head` is not an
/// error of the check).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `print!` to stdout that ignores a closed pipe.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

mod calibrate;
mod check;
mod diff;
mod expand;
mod map;
mod predict;
mod progress;
mod run;
mod schema;
mod sensitivity;
mod sweep;
mod tolerance;
mod validate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: a check failed.
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: the run itself failed (an output could not be written).
pub const EXIT_RUNTIME: u8 = 3;

/// vvl — simulator for a 3-step variable valve lift mechanism (sprag cam + vane actuator).
#[derive(Debug, Parser)]
#[command(name = "vvl", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check a sprag cam profile for self-lock at the three actuator angles (geometry only).
    Check(check::CheckArgs),
    /// Expand a profile (e.g. the facet form) into its validated outline, as JSON or CSV.
    Expand(expand::ExpandArgs),
    /// Simulate a scene with its load model (the rapier mechanism with the contact load, or the table load): summary, CSV, recording.
    Run(run::RunArgs),
    /// Calibrate the scene's clearance, supply restriction and valve-closed load to the paper's simulation; print the table.
    Calibrate(calibrate::CalibrateArgs),
    /// One-at-a-time sensitivity: every assumed parameter ±δ at a few supply pressures; whether every single step still reaches its lock.
    Sensitivity(sensitivity::SensitivityArgs),
    /// The model's predictions: each single step's response against supply pressure, clearance, oil temperature, engine speed, air and friction, one at a time.
    Predict(predict::PredictArgs),
    /// Compare two run summaries (JSON) or two run CSVs by name, with deltas, within a tolerance; exit 1 on a difference.
    Diff(diff::DiffArgs),
    /// Print the JSON Schema of scene or profile files (for editors that complete and check JSON).
    Schema(schema::SchemaArgs),
    /// Run a scene over a grid of values or Monte Carlo samples of scene keys, in parallel, one row per run streamed to a file; shardable and resumable.
    Sweep(sweep::SweepArgs),
    /// Operating map: each switch's response over supply pressure × engine speed (× oil temperature), as CSV and heat-map PNG.
    Map(map::MapArgs),
    /// Tolerance study: Monte Carlo over clearances, supply, oil temperature and friction; percentiles of every response and lock margin, failure fractions, the parameters most correlated with failure.
    Tolerance(tolerance::ToleranceArgs),
    /// Join the outputs of sweep shards into one, sorted by index.
    Merge(sweep::MergeArgs),
    /// One verdict for a sprag cam profile in a mechanism: geometry, switching at the scene's and the minimum supply pressure, a small tolerance study; exit 1 listing the failing criteria.
    Validate(validate::ValidateArgs),
}

/// The directories that can hold this process's partial files, for the signal handler
/// (the binary's only global state: a signal handler has no other way to reach them).
static PARTIAL_DIRS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Exit code after SIGINT, SIGTERM or SIGHUP (128 + SIGINT, the shells' convention).
pub const EXIT_INTERRUPTED: u8 = 130;

/// [`vvl::record::check_outputs`], and the outputs' directories registered for the
/// signal handler's clean-up.
pub(crate) fn checked_outputs(
    outputs: &[(&str, &std::path::Path)],
    inputs: &[PathBuf],
    stdout_busy: bool,
) -> vvl::Result<Vec<vvl::record::Destination>> {
    let dests = vvl::record::check_outputs(outputs, inputs, stdout_busy)?;
    if let Ok(mut dirs) = PARTIAL_DIRS.lock() {
        dirs.extend(vvl::record::partial_dirs(&dests));
        dirs.sort();
        dirs.dedup();
    }
    Ok(dests)
}

/// Set while `vvl run` simulates or any command moves its outputs into place: a
/// signal is then deferred (the run stops at its next row; writes finish) instead of
/// ending the process at once.
static DEFER: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// Set by a deferred signal.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Enters or leaves a run's simulation (signals deferred, see [`DEFER`]).
pub(crate) fn run_phase(on: bool) {
    DEFER.store(on, std::sync::atomic::Ordering::SeqCst);
}

/// Whether a signal asked the command to stop.
pub(crate) fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Signals deferred while the outputs are moved into place: a signal meanwhile lets
/// the writes finish, then the process exits 130 when the guard is dropped.
pub(crate) struct WritePhase;

/// Starts a [`WritePhase`].
pub(crate) fn write_phase() -> WritePhase {
    DEFER.store(true, std::sync::atomic::Ordering::SeqCst);
    WritePhase
}

impl Drop for WritePhase {
    fn drop(&mut self) {
        DEFER.store(false, std::sync::atomic::Ordering::SeqCst);
        if interrupted() {
            eprintln!("interrupted: the outputs are complete; exiting");
            std::process::exit(EXIT_INTERRUPTED.into());
        }
    }
}

/// On SIGINT, SIGTERM or SIGHUP. While a run simulates or outputs are being written:
/// the first signal is deferred (the run stops at the next row and its outputs so far
/// are written, marked interrupted; writes finish), exit 130. A second signal, or one
/// at any other time: remove this process's partial files (no destructor runs on a
/// signal exit), say so, exit 130. Outputs already moved into place are complete; an
/// output not yet written is not there at all.
fn install_signal_cleanup() {
    use std::sync::atomic::Ordering;
    let _ = ctrlc::set_handler(|| {
        if DEFER.load(Ordering::SeqCst) && !INTERRUPTED.swap(true, Ordering::SeqCst) {
            eprintln!("interrupt: finishing the current step and writing (again to quit at once)");
            return;
        }
        let dirs = PARTIAL_DIRS.lock().map(|d| d.clone()).unwrap_or_default();
        let removed = vvl::record::remove_own_partials(&dirs);
        eprintln!(
            "interrupted: stopped; {removed} partial file(s) removed, no output half-written"
        );
        std::process::exit(EXIT_INTERRUPTED.into());
    });
}

/// Parses the command line, runs it and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    install_signal_cleanup();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check(args) => check::run(args),
        Command::Expand(args) => expand::run(args),
        Command::Run(args) => run::run_cmd(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Sensitivity(args) => sensitivity::run(args),
        Command::Predict(args) => predict::run(args),
        Command::Diff(args) => diff::run(args),
        Command::Schema(args) => schema::run(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Merge(args) => sweep::merge(args),
        Command::Map(args) => map::run(args),
        Command::Tolerance(args) => tolerance::run(args),
        Command::Validate(args) => validate::run(args),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            let bad_input = e
                .downcast_ref::<vvl::Error>()
                .is_some_and(vvl::Error::is_bad_input);
            ExitCode::from(if bad_input {
                EXIT_BAD_INPUT
            } else {
                EXIT_RUNTIME
            })
        }
    }
}

/// `x` for printing with `decimals` decimals, with a value that rounds to zero made +0
/// (so that text outputs never show `-0.00`).
pub(crate) fn nz(x: f64, decimals: i32) -> f64 {
    let m = 10f64.powi(decimals);
    if (x * m).round() == 0.0 { 0.0 } else { x }
}

/// A pair of numbers `A,B` on the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair(pub f64, pub f64);

impl std::str::FromStr for Pair {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (a, b) = s
            .split_once(',')
            .ok_or_else(|| format!("`{s}`: expected two numbers `LO,HI`"))?;
        let p = |x: &str| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{x}` is not a number"))
        };
        Ok(Pair(p(a)?, p(b)?))
    }
}
