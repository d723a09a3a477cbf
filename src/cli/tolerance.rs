//! `vvl tolerance SCENE --samples N`.

use std::path::PathBuf;

use clap::Args;

use vvl::record::histogram::{Histogram, draw};
use vvl::record::write_atomic;
use vvl::scene::load_scene;
use vvl::study::default_threads;
use vvl::tolerance::{ToleranceReport, every_switch_schedule, tolerance};

use super::EXIT_OK;
use super::progress::StudyBar;

/// Arguments of `vvl tolerance`.
#[derive(Debug, Args)]
pub struct ToleranceArgs {
    /// Scene file (JSON; docs/files.md).
    scene: PathBuf,
    /// Override a scene value for every run: `dotted.key=value`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Monte Carlo samples.
    #[arg(long, default_value_t = 100)]
    samples: usize,
    /// Seed: the same seed gives the same samples whatever the threads.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The report as JSON (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// The report as a Markdown page (atomically; printed when not given).
    #[arg(long, value_name = "FILE")]
    markdown: Option<PathBuf>,
    /// Histograms of the responses and the lock margin, and the failure correlations,
    /// as a PNG (atomically).
    #[arg(long, value_name = "FILE")]
    png: Option<PathBuf>,
    /// Threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// The schedule each sample runs: `scene` (the scene's own) or `every-switch` (each
    /// kind of switch once, each given twice its nominal response: a shorter run for
    /// large studies; docs/commands.md).
    #[arg(long, value_enum, default_value_t = Schedule::Scene)]
    schedule: Schedule,
}

/// The schedule a tolerance study runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Schedule {
    /// The scene's own schedule.
    Scene,
    /// Each kind of switch once, each given twice its response in a nominal run.
    EverySwitch,
}

fn num(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.4}"))
}

/// The report as a Markdown page.
fn markdown(r: &ToleranceReport, scene: &str) -> String {
    let mut s = format!(
        "# Tolerance study of `{scene}`\n\n{} samples, seed {}.\n\n",
        r.samples, r.seed
    );
    if !r.sets.is_empty() {
        s += "Every sample's overrides:\n\n";
        for set in &r.sets {
            s += &format!("- `{set}`\n");
        }
        s += "\n";
    }
    s += "| parameter | distribution |\n|---|---|\n";
    for (k, d) in &r.parameters {
        s += &format!("| `{k}` | {d} |\n");
    }
    s += "\n| figure | samples | p1 | p50 | p99 |\n|---|---|---|---|---|\n";
    for p in &r.percentiles {
        s += &format!(
            "| `{}` | {} | {} | {} | {} |\n",
            p.name,
            p.n,
            num(p.p1),
            num(p.p50),
            num(p.p99)
        );
    }
    s += "\n| criterion | failing samples |\n|---|---|\n";
    for f in &r.failures {
        s += &format!("| `{}` | {:.1} % |\n", f.name, 100.0 * f.fraction);
    }
    s += "\nMost correlated parameters (Pearson's r; `failure` is 1 for a sample whose verdict fails or whose middle lock never self-locked through a valve event):\n\n| with | parameter | r |\n|---|---|---|\n";
    let mut shown: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    for c in &r.correlations {
        let n = shown.entry(c.with.as_str()).or_default();
        if *n < 3 {
            *n += 1;
            s += &format!(
                "| `{}` | `{}` | {} |\n",
                c.with,
                c.parameter,
                c.r.map_or("-".into(), |v| format!("{v:+.3}"))
            );
        }
    }
    s
}

pub fn run(a: ToleranceArgs) -> anyhow::Result<u8> {
    if a.samples == 0 {
        anyhow::bail!(vvl::Error::Param(
            "--samples 0: a study needs at least one sample".into()
        ));
    }
    let scene = load_scene(&a.scene, &a.sets)?;
    super::checked_outputs(
        &super::run::outputs(&[
            ("--out", &a.out),
            ("--markdown", &a.markdown),
            ("--png", &a.png),
        ]),
        &scene.inputs,
        false,
    )?;
    let threads = a.threads.unwrap_or_else(default_threads);
    let mut sets = a.sets.clone();
    if a.schedule == Schedule::EverySwitch {
        let extra = every_switch_schedule(&a.scene, &a.sets)?;
        if !a.quiet {
            eprintln!("tolerance: the every-switch schedule: {}", extra.join(" "));
        }
        sets.extend(extra);
    }
    let bar = StudyBar::new("tolerance", a.quiet);
    let report = tolerance(&a.scene, &sets, a.samples, a.seed, threads, &|k, n| {
        bar.set(k, n)
    })?;
    bar.finish();
    let md = markdown(&report, &scene.setup.name);
    let json = vvl::record::json_text(&report)?;
    let hists: Vec<Histogram> = report
        .percentiles
        .iter()
        .enumerate()
        .map(|(k, p)| Histogram {
            title: p.name.replace('_', " "),
            values: report.runs.iter().filter_map(|r| r.figure(k)).collect(),
        })
        .collect();
    // The correlations with failure when some samples fail, else with the slowest
    // switch's response.
    let any_fail = report.failures.last().is_some_and(|f| f.fraction > 0.0);
    let slowest = report
        .percentiles
        .iter()
        .filter(|p| p.name.ends_with("_response_s"))
        .max_by(|a, b| a.p50.unwrap_or(0.0).total_cmp(&b.p50.unwrap_or(0.0)))
        .map(|p| p.name.clone())
        .unwrap_or_default();
    let with = if any_fail {
        "failure".to_string()
    } else {
        slowest
    };
    let bars: Vec<(String, f64)> = report
        .correlations
        .iter()
        .filter(|c| c.with == with)
        .filter_map(|c| c.r.map(|r| (c.parameter.clone(), r)))
        .collect();
    let _writing = super::write_phase();
    if let Some(p) = &a.out {
        write_atomic(p, json.as_bytes())?;
    }
    if let Some(p) = &a.png {
        let picture = draw(
            &format!("{}: {} samples", scene.setup.name, report.samples),
            &hists,
            Some((&with.replace('_', " "), &bars)),
        );
        write_atomic(p, &picture.png()?)?;
    }
    match &a.markdown {
        Some(p) => write_atomic(p, md.as_bytes())?,
        None => outln!("{md}"),
    }
    Ok(EXIT_OK)
}
