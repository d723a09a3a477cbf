//! `vvl sweep SCENE` and `vvl merge`.
//!
//! The rows are streamed to `--out` as each run finishes: each row is one line, written
//! whole and flushed, so an interrupted sweep keeps every finished row (a line cut off
//! by a kill is dropped by `--resume`, which runs the missing jobs and appends them).
//! Rows come in the order the runs finish; `index` (the first column) orders them
//! (`vvl merge` sorts).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;

use vvl::record::write_atomic;
use vvl::scene::load_scene;
use vvl::study::default_threads;
use vvl::sweep::{
    Axis, Dist, Job, Shard, SweepSpec, figure_columns, header, json_line, run_job, switch_names,
};

use super::EXIT_OK;
use super::progress::StudyBar;

/// Arguments of `vvl sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Scene file (JSON; docs/files.md).
    scene: PathBuf,
    /// Override a scene value for every run: `dotted.key=value`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// A varied key: `KEY=LO..HI:N` (N values from LO to HI, ends included) or
    /// `KEY=v1,v2,…`; repeatable, the grid is their product (the last one fastest).
    #[arg(long = "vary", value_name = "KEY=VALUES")]
    vary: Vec<String>,
    /// Monte Carlo: runs per grid point, each with the `--dist` keys drawn afresh.
    #[arg(long, default_value_t = 0)]
    samples: usize,
    /// Monte Carlo seed: the same seed gives the same samples whatever the threads or
    /// shards.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A Monte Carlo key: `KEY=normal(MEAN,SD)` or `KEY=uniform(LO,HI)`; repeatable.
    #[arg(long = "dist", value_name = "KEY=DIST")]
    dists: Vec<String>,
    /// Where the rows go, one per run as it finishes: CSV, or JSON lines for `.jsonl`.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Run only shard K of N (`K/N`): the jobs whose index is K − 1 modulo N, for a
    /// batch array (Slurm, GNU parallel, Kubernetes indexed jobs); `vvl merge` joins
    /// the shards' outputs.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Keep the rows already in `--out` (from an interrupted sweep with the same
    /// arguments) and run only the missing jobs.
    #[arg(long)]
    resume: bool,
    /// Threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Arguments of `vvl merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Sweep outputs (all CSV with the same header, or all JSON lines).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// The merged rows, sorted by index (written atomically).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

fn is_jsonl(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "jsonl")
}

/// One row as its output line (with the newline).
fn line(jsonl: bool, head: &[String], cells: &[String]) -> String {
    if jsonl {
        json_line(head, cells) + "\n"
    } else {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        // Writing into memory cannot fail.
        w.write_record(cells).expect("CSV into memory");
        String::from_utf8(w.into_inner().expect("CSV into memory")).expect("UTF-8 cells")
    }
}

/// The index (first field) of an output line: a CSV row's first cell or a JSON line's
/// `index`; None for anything else.
fn line_index(jsonl: bool, line: &str) -> Option<usize> {
    if jsonl {
        serde_json::from_str::<serde_json::Value>(line)
            .ok()
            .and_then(|v| v["index"].as_u64())
            .map(|i| i as usize)
    } else {
        line.split(',').next().and_then(|c| c.parse().ok())
    }
}

/// The header line of an output.
fn header_line(jsonl: bool, head: &[String]) -> Option<String> {
    (!jsonl).then(|| line(false, head, head))
}

/// The indices of the whole rows already in `path`, and the length of its whole lines
/// (a line cut off by a kill is dropped); refuses a file of another sweep.
fn done_rows(path: &Path, jsonl: bool, head: &[String]) -> anyhow::Result<(Vec<usize>, u64)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--resume: reading {}", path.display()))?;
    let whole = text.rfind('\n').map_or(0, |i| i + 1);
    let mut lines = text[..whole].lines();
    if let Some(h) = header_line(jsonl, head)
        && let Some(first) = lines.next()
        && first != h.trim_end()
    {
        anyhow::bail!(vvl::Error::Param(format!(
            "--resume: {} is the output of another sweep (its header differs)",
            path.display()
        )));
    }
    let mut done = Vec::new();
    for l in lines {
        if let Some(i) = line_index(jsonl, l) {
            done.push(i);
        }
    }
    Ok((done, whole as u64))
}

pub fn sweep(a: SweepArgs) -> anyhow::Result<u8> {
    let spec = SweepSpec {
        axes: a
            .vary
            .iter()
            .map(|v| Axis::parse(v))
            .collect::<Result<_, _>>()?,
        samples: a.samples,
        seed: a.seed,
        dists: a
            .dists
            .iter()
            .map(|d| Dist::parse(d))
            .collect::<Result<_, _>>()?,
    };
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let base = load_scene(&a.scene, &a.sets)?;
    let jobs: Vec<Job> = spec
        .jobs()?
        .into_iter()
        .filter(|j| shard.is_none_or(|s| s.contains(j.index)))
        .collect();
    // Every job's values checked as keys of the scene before any run: a misspelt key
    // fails the sweep at once rather than every row.
    if let Some(j) = jobs.first() {
        let mut sets = a.sets.clone();
        sets.extend(j.sets());
        if let Err(e) = load_scene(&a.scene, &sets)
            && e.to_string().contains("unknown field")
        {
            return Err(e.into());
        }
    }
    let keys = spec.keys();
    let figures = figure_columns(&base);
    let switches = switch_names(&base).len();
    let head = header(&keys, &figures);
    let jsonl = is_jsonl(&a.out);
    super::checked_outputs(
        &super::run::outputs(&[("--out", &Some(a.out.clone()))]),
        &base.inputs,
        false,
    )?;
    // The output: resumed (its whole rows kept, a cut-off line dropped) or new.
    let (done, keep) = if a.resume && a.out.exists() {
        done_rows(&a.out, jsonl, &head)?
    } else {
        (Vec::new(), 0)
    };
    let done: std::collections::BTreeSet<usize> = done.into_iter().collect();
    let pending: Vec<&Job> = jobs.iter().filter(|j| !done.contains(&j.index)).collect();
    let start = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .truncate(keep == 0)
        .open(&a.out)
        .with_context(|| format!("--out {}", a.out.display()))?;
    if keep > 0 {
        start.set_len(keep)?;
    }
    drop(start);
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(&a.out)
        .with_context(|| format!("--out {}", a.out.display()))?;
    if keep == 0
        && let Some(h) = header_line(jsonl, &head)
    {
        file.write_all(h.as_bytes())?;
        file.flush()?;
    }
    let threads = a.threads.unwrap_or_else(default_threads).max(1);
    let bar = StudyBar::new("sweep", a.quiet);
    let total = jobs.len();
    bar.set(done.len(), total);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let cache = vvl::scene::TableCache::default();
    let (tx, rx) = std::sync::mpsc::channel::<vvl::Result<Vec<String>>>();
    let mut written = done.len();
    let mut failure: Option<vvl::Error> = None;
    std::thread::scope(|s| -> anyhow::Result<()> {
        for _ in 0..threads {
            let tx = tx.clone();
            let (pending, next, a, figures, cache) = (&pending, &next, &a, &figures, &cache);
            s.spawn(move || {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(job) = pending.get(k) else { break };
                    let row = run_job(&a.scene, &a.sets, job, switches, figures.len(), cache);
                    if tx.send(row).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // Each finished row is written whole and flushed at once.
        for row in rx {
            match row {
                Ok(cells) => {
                    file.write_all(line(jsonl, &head, &cells).as_bytes())?;
                    file.flush()?;
                    written += 1;
                    bar.set(written, total);
                }
                Err(e) => {
                    failure.get_or_insert(e);
                    next.store(usize::MAX / 2, std::sync::atomic::Ordering::Relaxed);
                }
            }
        }
        Ok(())
    })?;
    bar.finish();
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(EXIT_OK)
}

pub fn merge(a: MergeArgs) -> anyhow::Result<u8> {
    let jsonl = is_jsonl(&a.out);
    let mut head: Option<String> = None;
    let mut rows: std::collections::BTreeMap<usize, String> = std::collections::BTreeMap::new();
    for p in &a.inputs {
        if is_jsonl(p) != jsonl {
            anyhow::bail!(vvl::Error::Param(format!(
                "{}: every input must be of --out's kind ({})",
                p.display(),
                if jsonl { "JSON lines" } else { "CSV" }
            )));
        }
        let text =
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
        let mut lines = text.lines();
        if !jsonl {
            let h = lines.next().unwrap_or_default().to_string();
            match &head {
                None => head = Some(h),
                Some(first) if *first != h => anyhow::bail!(vvl::Error::Param(format!(
                    "{}: its header differs from the first input's (another sweep?)",
                    p.display()
                ))),
                Some(_) => {}
            }
        }
        for (n, l) in lines.enumerate() {
            let Some(index) = line_index(jsonl, l) else {
                anyhow::bail!(vvl::Error::Param(format!(
                    "{} line {}: not a sweep row (no index)",
                    p.display(),
                    n + if jsonl { 1 } else { 2 }
                )));
            };
            match rows.get(&index) {
                Some(prev) if prev != l => anyhow::bail!(vvl::Error::Param(format!(
                    "{}: row {index} differs from the same row of an earlier input",
                    p.display()
                ))),
                _ => {
                    rows.insert(index, l.to_string());
                }
            }
        }
    }
    let mut text = head.map(|h| h + "\n").unwrap_or_default();
    for l in rows.values() {
        text.push_str(l);
        text.push('\n');
    }
    let inputs: Vec<PathBuf> = a.inputs.clone();
    super::checked_outputs(
        &super::run::outputs(&[("--out", &Some(a.out.clone()))]),
        &inputs,
        false,
    )?;
    let _writing = super::write_phase();
    write_atomic(&a.out, text.as_bytes())?;
    Ok(EXIT_OK)
}
