//! Operating maps (`vvl map`): each commanded switch's response over supply pressure ×
//! engine speed (and optionally oil temperature), one run per grid point, drawn as heat
//! maps with the points where a switch does not reach its lock crossed out.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::record::heatmap::{HeatMap, Panel};
use crate::run::run_summary_cached;
use crate::scene::load_scene;
use crate::sweep::{Axis, switch_names};

/// One grid point's run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapPoint {
    /// Supply pressure (MPa gauge).
    pub supply_pressure_mpa_g: f64,
    /// Engine speed (rpm).
    pub crank_speed_rpm: f64,
    /// Oil temperature (°C), None when the map keeps the scene's.
    pub oil_temperature_c: Option<f64>,
    /// `ok`, `diverged` or `invalid`.
    pub status: String,
    /// The error of an invalid or diverged run.
    pub error: String,
    /// Each switch's response (s), None when not reached.
    pub responses: Vec<Option<f64>>,
}

/// A map: its axes, switch names and points (temperature slowest, then pressure, speed
/// fastest).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OperatingMap {
    /// Supply pressures (MPa gauge).
    pub pressures: Vec<f64>,
    /// Engine speeds (rpm).
    pub speeds: Vec<f64>,
    /// Oil temperatures (°C), empty for the scene's.
    pub temperatures: Vec<f64>,
    /// The switches, `sw<k>_<from>_<to>`.
    pub switches: Vec<String>,
    /// The points.
    pub points: Vec<MapPoint>,
}

fn values(axis: &Axis) -> Result<Vec<f64>> {
    axis.texts()
        .iter()
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| Error::Param(format!("{}: {t} is not a number", axis.key())))
        })
        .collect()
}

/// Runs the map of the scene at `path` (`sets` for every run) over `pressure` × `speed`
/// (× `temperature`), on `threads` threads; `done(k, n)` after each run.
pub fn operating_map(
    path: &std::path::Path,
    sets: &[String],
    pressure: &Axis,
    speed: &Axis,
    temperature: Option<&Axis>,
    threads: usize,
    done: &(dyn Fn(usize, usize) + Sync),
) -> Result<OperatingMap> {
    let base = load_scene(path, sets)?;
    let switches: Vec<String> = switch_names(&base);
    let (ps, ns) = (values(pressure)?, values(speed)?);
    let ts = temperature.map(values).transpose()?.unwrap_or_default();
    let mut grid = Vec::new();
    for t in ts
        .iter()
        .map(|t| Some(*t))
        .chain(ts.is_empty().then_some(None))
    {
        for &p in &ps {
            for &n in &ns {
                grid.push((p, n, t));
            }
        }
    }
    let total = grid.len();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let cache = crate::scene::TableCache::default();
    let points = crate::study::parallel_map(&grid, threads, |&(p, n, t)| -> Result<MapPoint> {
        let mut all = sets.to_vec();
        all.push(format!("hydraulics.supply_pressure_mpa_g={p}"));
        all.push(format!("engine.crank_speed_rpm={n}"));
        if let Some(t) = t {
            all.push(format!("hydraulics.oil_temperature_c={t}"));
        }
        let mut point = MapPoint {
            supply_pressure_mpa_g: p,
            crank_speed_rpm: n,
            oil_temperature_c: t,
            status: "ok".into(),
            error: String::new(),
            responses: vec![None; switches.len()],
        };
        match run_summary_cached(path, &all, &cache) {
            Ok(s) => {
                if let Some(d) = &s.diagnosis {
                    point.status = "diverged".into();
                    point.error = d.to_string();
                }
                for (k, w) in s.switches.iter().enumerate().take(switches.len()) {
                    point.responses[k] = w.response_s.filter(|_| w.reached);
                }
            }
            Err(e) if e.is_bad_input() => {
                point.status = "invalid".into();
                point.error = e.to_string();
            }
            Err(e) => return Err(e),
        }
        done(
            finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
            total,
        );
        Ok(point)
    })
    .into_iter()
    .collect::<Result<Vec<_>>>()?;
    Ok(OperatingMap {
        pressures: ps,
        speeds: ns,
        temperatures: ts,
        switches,
        points,
    })
}

impl OperatingMap {
    /// The map as CSV: the grid's values, status, error, then each switch's response
    /// (empty when not reached).
    pub fn csv(&self) -> String {
        let mut w = ::csv::WriterBuilder::new()
            .terminator(::csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        let mut head = vec![
            "supply_pressure_mpa_g".to_string(),
            "crank_speed_rpm".into(),
            "oil_temperature_c".into(),
            "status".into(),
            "error".into(),
        ];
        head.extend(self.switches.iter().map(|s| format!("{s}_response_s")));
        w.write_record(&head).expect("CSV into memory");
        for p in &self.points {
            let mut r = vec![
                crate::record::cell(p.supply_pressure_mpa_g),
                crate::record::cell(p.crank_speed_rpm),
                p.oil_temperature_c
                    .map_or(String::new(), crate::record::cell),
                p.status.clone(),
                p.error.clone(),
            ];
            r.extend(
                p.responses
                    .iter()
                    .map(|x| x.map_or(String::new(), crate::record::cell)),
            );
            w.write_record(&r).expect("CSV into memory");
        }
        String::from_utf8(w.into_inner().expect("CSV into memory")).expect("UTF-8 cells")
    }

    /// The heat maps: a panel per switch (and per temperature), speed across, pressure up.
    pub fn heat_map(&self, scene_name: &str) -> HeatMap {
        let temps: Vec<Option<f64>> = if self.temperatures.is_empty() {
            vec![None]
        } else {
            self.temperatures.iter().map(|t| Some(*t)).collect()
        };
        let mut panels = Vec::new();
        for t in &temps {
            for (k, name) in self.switches.iter().enumerate() {
                let values = self
                    .pressures
                    .iter()
                    .map(|&p| {
                        self.speeds
                            .iter()
                            .map(|&n| {
                                self.points
                                    .iter()
                                    .find(|q| {
                                        q.supply_pressure_mpa_g == p
                                            && q.crank_speed_rpm == n
                                            && q.oil_temperature_c == *t
                                    })
                                    .and_then(|q| q.responses[k])
                            })
                            .collect()
                    })
                    .collect();
                // `sw1_low_middle` → `sw1: low -> middle`.
                let mut parts = name.splitn(3, '_');
                let (k, from, to) = (
                    parts.next().unwrap_or_default(),
                    parts.next().unwrap_or_default(),
                    parts.next().unwrap_or_default(),
                );
                let title = match t {
                    Some(t) => format!("{k}: {from} -> {to}, oil {t} C"),
                    None => format!("{k}: {from} -> {to}"),
                };
                panels.push(Panel { title, values });
            }
        }
        HeatMap {
            title: format!("{scene_name}: response of each switch"),
            x_label: "engine speed (rpm)".into(),
            x: self.speeds.clone(),
            y_label: "supply (MPa gauge)".into(),
            y: self.pressures.clone(),
            value_label: "response (s)".into(),
            panels,
        }
    }
}
