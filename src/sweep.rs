//! Sweeps: one scene run over a grid of values or Monte Carlo samples of scene keys, one
//! result row per run (`vvl sweep`).
//!
//! **Jobs.** Each `--vary` axis is `KEY=LO..HI:N` (N values evenly from LO to HI, ends
//! included: `LO + (HI − LO)·i/(N − 1)`) or `KEY=v1,v2,…` (each value as `--set` takes
//! it: JSON, else a string). The grid is the product of the axes, the last axis
//! fastest. With `--samples S --seed SEED` each grid point is run S times with each
//! `--dist KEY=normal(MEAN,SD)` or `KEY=uniform(LO,HI)` drawn afresh. Job `j`'s draws
//! depend only on (SEED, j, the key's position): splitmix64 seeded with them gives
//! uniform numbers `u ∈ (0, 1)`, a normal draw is Box–Muller's `√(−2 ln u₁)·cos 2πu₂`.
//! So a sample is the same whatever the number of threads, the shard or the order of
//! the runs.
//!
//! **Rows.** `index` (the job's number, 0-based), the varied values, `status` (`ok`,
//! `diverged`: stopped with a diagnosis, `invalid`: the scene refused the values),
//! `error`, then the run's figures: for each commanded switch of the base scene
//! `sw<k>_<from>_<to>_response_s` and `…_reached`, then `verdict_pass`,
//! `min_lock_margin_mm` (over the valve events locked throughout; contact load),
//! `peak_pressure_mpa_g`, `peak_pressure_cavity_collapse` (1 when that peak is a
//! cavity's collapse, [`Summary::cavity_collapse_peaks`]: not converged in the coupling
//! step), `peak_sprag_load_n` (contact load), `max_setback_deg`.
//! Numbers are written as in a run's CSV (shortest round-trip text), so the override
//! `KEY=<cell>` of a row reproduces its run exactly.
//!
//! **Shards.** `K/N` takes the jobs whose index `j` has `j mod N = K − 1`: shards are
//! disjoint, cover every job, and their rows equal the unsharded sweep's.

use serde_json::Value;

use crate::coupling::{MechanismReport, Summary};
use crate::error::{Error, Result};
use crate::record::cell;
use crate::run::run_summary_cached;
use crate::scene::Scene;
use crate::scene::TableCache;

/// One varied key.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// `n` values evenly from `lo` to `hi`.
    Grid {
        /// Scene key (dotted path).
        key: String,
        /// First value.
        lo: f64,
        /// Last value.
        hi: f64,
        /// Number of values (≥ 1; 1 gives `lo`).
        n: usize,
    },
    /// The values as given (each the text of a `--set` value).
    Values {
        /// Scene key (dotted path).
        key: String,
        /// The values' texts.
        values: Vec<String>,
    },
}

/// A distribution of a Monte Carlo key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dist {
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        sd: f64,
    },
    /// Uniform on [lo, hi).
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
}

fn bad(flag: &str, text: &str, why: impl std::fmt::Display) -> Error {
    Error::Param(format!("{flag} {text}: {why}"))
}

fn number(flag: &str, text: &str, s: &str) -> Result<f64> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| bad(flag, text, format!("`{}` is not a finite number", s.trim())))
}

fn split_key<'a>(flag: &str, text: &'a str) -> Result<(&'a str, &'a str)> {
    text.split_once('=')
        .filter(|(k, v)| !k.trim().is_empty() && !v.trim().is_empty())
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| bad(flag, text, "expected KEY=VALUES"))
}

impl Axis {
    /// Parses `KEY=LO..HI:N` or `KEY=v1,v2,…` (the `--vary` flag).
    pub fn parse(text: &str) -> Result<Self> {
        let flag = "--vary";
        let (key, rhs) = split_key(flag, text)?;
        if let Some((range, n)) = rhs.split_once(':')
            && let Some((lo, hi)) = range.split_once("..")
        {
            let n: usize = n
                .trim()
                .parse()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| bad(flag, text, "N must be a whole number ≥ 1"))?;
            return Ok(Axis::Grid {
                key: key.into(),
                lo: number(flag, text, lo)?,
                hi: number(flag, text, hi)?,
                n,
            });
        }
        let values: Vec<String> = rhs.split(',').map(|v| v.trim().to_string()).collect();
        if values.iter().any(String::is_empty) {
            return Err(bad(flag, text, "an empty value"));
        }
        Ok(Axis::Values {
            key: key.into(),
            values,
        })
    }

    /// The key.
    pub fn key(&self) -> &str {
        match self {
            Axis::Grid { key, .. } | Axis::Values { key, .. } => key,
        }
    }

    /// The values' texts, in order.
    pub fn texts(&self) -> Vec<String> {
        match self {
            Axis::Grid { lo, hi, n, .. } => (0..*n)
                .map(|i| {
                    if *n == 1 {
                        cell(*lo)
                    } else {
                        cell(lo + (hi - lo) * i as f64 / (*n - 1) as f64)
                    }
                })
                .collect(),
            Axis::Values { values, .. } => values.clone(),
        }
    }
}

impl Dist {
    /// Parses `KEY=normal(MEAN,SD)` or `KEY=uniform(LO,HI)` (the `--dist` flag).
    pub fn parse(text: &str) -> Result<(String, Dist)> {
        let flag = "--dist";
        let (key, rhs) = split_key(flag, text)?;
        let args = |name: &str| -> Option<(&str, &str)> {
            rhs.strip_prefix(name)?
                .trim()
                .strip_prefix('(')?
                .strip_suffix(')')?
                .split_once(',')
        };
        let d = if let Some((m, s)) = args("normal") {
            let (mean, sd) = (number(flag, text, m)?, number(flag, text, s)?);
            if sd < 0.0 {
                return Err(bad(flag, text, "the standard deviation must be ≥ 0"));
            }
            Dist::Normal { mean, sd }
        } else if let Some((a, b)) = args("uniform") {
            let (lo, hi) = (number(flag, text, a)?, number(flag, text, b)?);
            if hi < lo {
                return Err(bad(flag, text, "uniform(LO,HI) needs LO ≤ HI"));
            }
            Dist::Uniform { lo, hi }
        } else {
            return Err(bad(
                flag,
                text,
                "expected normal(MEAN,SD) or uniform(LO,HI)",
            ));
        };
        Ok((key.into(), d))
    }
}

/// splitmix64: a well-mixed 64-bit sequence from any seed (Steele, Lea, Flood 2014).
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The `draw`-th uniform number in (0, 1) of job `job`, key `key` under `seed`.
fn uniform(seed: u64, job: usize, key: usize, draw: u64) -> f64 {
    let mut z = splitmix64(seed);
    z = splitmix64(z ^ job as u64);
    z = splitmix64(z ^ ((key as u64) << 32 | draw));
    // 53 random bits, shifted off 0.
    ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// A sweep: the axes of its grid and its Monte Carlo part.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SweepSpec {
    /// The grid's axes (none: one point).
    pub axes: Vec<Axis>,
    /// Samples per grid point (0: no Monte Carlo).
    pub samples: usize,
    /// The Monte Carlo seed.
    pub seed: u64,
    /// The Monte Carlo keys and their distributions.
    pub dists: Vec<(String, Dist)>,
}

/// One run of a sweep: its index and its overrides (`KEY`, value text).
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The job's number (0-based) in the whole sweep.
    pub index: usize,
    /// The varied keys' values, in the order of [`SweepSpec::keys`].
    pub values: Vec<(String, String)>,
}

impl Job {
    /// The job's overrides (`KEY=VALUE`).
    pub fn sets(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect()
    }
}

impl SweepSpec {
    /// The varied keys: the axes', then the distributions'.
    pub fn keys(&self) -> Vec<String> {
        self.axes
            .iter()
            .map(|a| a.key().to_string())
            .chain(self.dists.iter().map(|(k, _)| k.clone()))
            .collect()
    }

    /// Every job, in index order.
    pub fn jobs(&self) -> Result<Vec<Job>> {
        let keys = self.keys();
        let mut seen = std::collections::BTreeSet::new();
        for k in &keys {
            if !seen.insert(k) {
                return Err(Error::Param(format!(
                    "--vary/--dist: the key {k} is varied twice"
                )));
            }
        }
        if self.samples == 0 && !self.dists.is_empty() {
            return Err(Error::Param(
                "--dist needs --samples N (how many draws)".into(),
            ));
        }
        let texts: Vec<Vec<String>> = self.axes.iter().map(Axis::texts).collect();
        let points: usize = texts.iter().map(Vec::len).product();
        let per_point = self.samples.max(1);
        let mut jobs = Vec::with_capacity(points * per_point);
        for p in 0..points {
            // Mixed radix, the last axis fastest.
            let mut rest = p;
            let mut grid = vec![String::new(); texts.len()];
            for (a, t) in texts.iter().enumerate().rev() {
                grid[a] = t[rest % t.len()].clone();
                rest /= t.len();
            }
            for _ in 0..per_point {
                let index = jobs.len();
                let mut values: Vec<(String, String)> = keys
                    .iter()
                    .take(texts.len())
                    .cloned()
                    .zip(grid.iter().cloned())
                    .collect();
                for (k, (key, d)) in self.dists.iter().enumerate() {
                    let x = match *d {
                        Dist::Uniform { lo, hi } => {
                            lo + (hi - lo) * uniform(self.seed, index, k, 0)
                        }
                        Dist::Normal { mean, sd } => {
                            let (u1, u2) = (
                                uniform(self.seed, index, k, 0),
                                uniform(self.seed, index, k, 1),
                            );
                            mean + sd * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
                        }
                    };
                    values.push((key.clone(), cell(x)));
                }
                jobs.push(Job { index, values });
            }
        }
        Ok(jobs)
    }
}

/// A slice of a sweep for one job of a batch array: shard `k` (1-based) of `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard (1 … n).
    pub k: usize,
    /// Shards in all.
    pub n: usize,
}

impl Shard {
    /// Parses `K/N` (the `--shard` flag).
    pub fn parse(text: &str) -> Result<Self> {
        let err = || Error::Param(format!("--shard {text}: expected K/N with 1 ≤ K ≤ N"));
        let (k, n) = text.split_once('/').ok_or_else(err)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| err())?,
            n.trim().parse().map_err(|_| err())?,
        );
        if k == 0 || k > n {
            return Err(err());
        }
        Ok(Shard { k, n })
    }

    /// Whether job `index` is in this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// The commanded switches of `base` within its run, as `sw<k>_<from>_<to>` (1-based,
/// in command order): the stems of the switch columns of sweeps, maps and tolerance
/// studies.
pub fn switch_names(base: &Scene) -> Vec<String> {
    let setup = &base.setup;
    let mut names = Vec::new();
    let mut from = setup.initial_mode;
    for (k, c) in setup
        .schedule
        .iter()
        .filter(|c| c.t_s <= setup.t_end)
        .enumerate()
    {
        names.push(format!("sw{}_{}_{}", k + 1, from.name(), c.mode.name()));
        from = c.mode;
    }
    names
}

/// The figure columns of a sweep of `base` (after the varied keys and `status`,
/// `error`): each commanded switch's response and whether it arrived, then the run's
/// verdict and extremes.
pub fn figure_columns(base: &Scene) -> Vec<String> {
    let mut cols = Vec::new();
    for stem in switch_names(base) {
        cols.push(format!("{stem}_response_s"));
        cols.push(format!("{stem}_reached"));
    }
    cols.extend(
        [
            "verdict_pass",
            "min_lock_margin_mm",
            "peak_pressure_mpa_g",
            "peak_pressure_cavity_collapse",
            "peak_sprag_load_n",
            "max_setback_deg",
        ]
        .map(String::from),
    );
    cols
}

/// The whole header of a sweep's rows.
pub fn header(keys: &[String], figures: &[String]) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend(keys.iter().cloned());
    h.push("status".into());
    h.push("error".into());
    h.extend(figures.iter().cloned());
    h
}

/// What one run of a sweep gave, as the cells of its row (after `index` and the varied
/// values): `status`, `error`, then [`figure_columns`]'s (`switches` of them for the
/// switches).
fn figures(summary: &Summary, switches: usize) -> Vec<String> {
    let mut cells = vec![
        if summary.diagnosis.is_some() {
            "diverged".to_string()
        } else {
            "ok".to_string()
        },
        summary
            .diagnosis
            .as_ref()
            .map_or(String::new(), ToString::to_string),
    ];
    for k in 0..switches {
        match summary.switches.get(k) {
            Some(w) => {
                cells.push(w.response_s.map_or(String::new(), cell));
                cells.push(u8::from(w.reached).to_string());
            }
            None => {
                cells.push(String::new());
                cells.push("0".into());
            }
        }
    }
    cells.push(u8::from(summary.verdict.pass).to_string());
    let mech = summary.mechanism.as_ref();
    let margin = mech.and_then(MechanismReport::min_held_lock_margin_mm);
    let load = mech.and_then(MechanismReport::peak_sprag_load_n);
    cells.push(margin.map_or(String::new(), cell));
    cells.push(cell(summary.peak_pressure_mpa_g));
    let collapse = summary
        .cavity_collapse_peaks
        .iter()
        .any(|c| c.pressure_mpa_g == summary.peak_pressure_mpa_g);
    cells.push(u8::from(collapse).to_string());
    cells.push(load.map_or(String::new(), cell));
    cells.push(cell(
        summary
            .switches
            .iter()
            .map(|w| w.max_setback_deg)
            .fold(0.0, f64::max),
    ));
    cells
}

/// Runs job `job` of a sweep of the scene at `path` with the base overrides `sets`;
/// the row's cells (the header's order). A scene the job's values make invalid, or a
/// run that refuses its input, is a row with `status` `invalid` and the error; only a
/// system error (a file that cannot be read half way) is an `Err`. The sweep's runs
/// share `cache` (the table load's lock cycles; the rows are the same without it).
pub fn run_job(
    path: &std::path::Path,
    sets: &[String],
    job: &Job,
    switches: usize,
    figure_count: usize,
    cache: &TableCache,
) -> Result<Vec<String>> {
    let mut all = sets.to_vec();
    all.extend(job.sets());
    let mut row = vec![job.index.to_string()];
    row.extend(job.values.iter().map(|(_, v)| v.clone()));
    let invalid = |row: &mut Vec<String>, e: &Error| {
        row.push("invalid".into());
        row.push(e.to_string());
        row.extend(std::iter::repeat_n(String::new(), figure_count));
    };
    match run_summary_cached(path, &all, cache) {
        Ok(summary) => {
            row.extend(figures(&summary, switches));
            Ok(row)
        }
        Err(e) if e.is_bad_input() => {
            invalid(&mut row, &e);
            Ok(row)
        }
        Err(e) => Err(e),
    }
}

/// The index (first cell) of a CSV row of a sweep, or None if it is not a whole row.
pub fn row_index(cells: &[String]) -> Option<usize> {
    cells.first()?.parse().ok()
}

/// A row as one line of JSON (`{"index": …, "<column>": …}` in the header's order):
/// numbers as numbers, empty cells as null, other cells as strings.
pub fn json_line(header: &[String], cells: &[String]) -> String {
    let fields: Vec<String> = header
        .iter()
        .zip(cells)
        .map(|(h, c)| {
            let v = if c.is_empty() {
                Value::Null
            } else if let Ok(i) = c.parse::<i64>() {
                serde_json::json!(i)
            } else if let Ok(x) = c.parse::<f64>()
                && x.is_finite()
            {
                serde_json::json!(x)
            } else {
                Value::String(c.clone())
            };
            format!("{}: {}", Value::String(h.clone()), v)
        })
        .collect();
    format!("{{{}}}", fields.join(", "))
}
