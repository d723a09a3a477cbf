//! The model's predictions (`vvl predict`): the response of each single step of a scene's
//! schedule against the operating conditions an engineer varies — supply pressure,
//! clearance, oil temperature, engine speed, air in the oil, friction — one condition
//! at a time, the others at the scene's values.
//!
//! Only the calibration targets (`vvl calibrate`: the torque at 0.1 MPa and the steps
//! towards higher lift at 0.1 and 0.2 MPa, 2000 rpm) are fitted; every other number
//! here is a prediction of the model.
//!
//! The axes ([`axes`]):
//!
//! | axis | values | at supply |
//! |---|---|---|
//! | supply pressure | 0.10 … 0.30 MPa | — |
//! | clearance (axial and radial together) | × 0.5 … × 2 of the scene's | 0.1, 0.2 MPa |
//! | oil temperature | 20 … 120 °C | 0.1, 0.2 MPa |
//! | engine speed | 1000 … 6000 rpm | 0.1, 0.2 MPa |
//! | air fraction | 0 … 5 % | 0.1, 0.2 MPa |
//! | friction coefficient (every contact pair and the slide guide) | 0 … 0.2 | 0.1, 0.2 MPa |
//!
//! A point equal to the scene's own value is the scene itself (run once, shared by the
//! axes).

use serde::Serialize;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::mechanism::Pair;
use crate::scene::load_scene;
use crate::study::{Outcome, run_jobs};

/// Supply pressures (MPa) the other axes are taken at.
pub const AXIS_PRESSURES_MPA: [f64; 2] = [0.1, 0.2];

/// One axis of the predictions: a condition and the values it takes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    /// Its name (`clearance`), used as the CSV's `axis` cell.
    pub name: &'static str,
    /// Unit of its values (`×` for a factor on the scene's value).
    pub unit: &'static str,
    /// The values.
    pub values: Vec<f64>,
    /// The value in the scene (1 for a factor).
    pub reference: f64,
    /// Supply pressures it is taken at (MPa); empty for the supply pressure axis itself.
    pub pressures: Vec<f64>,
}

/// The number at `path` in the scene's JSON value.
fn scene_number(scene: &Value, path: &[&str]) -> Result<f64> {
    let mut v = scene;
    for p in path {
        v = &v[*p];
    }
    v.as_f64().ok_or_else(|| {
        Error::Param(format!(
            "the predictions need the scene's {}: not a number",
            path.join(".")
        ))
    })
}

/// The overrides that set `axis` to `value` in `scene` (the scene's JSON value).
fn axis_sets(axis: &Axis, value: f64, scene: &Value) -> Result<Vec<String>> {
    Ok(match axis.name {
        "supply_pressure" => vec![format!("hydraulics.supply_pressure_mpa_g={value}")],
        "clearance" => ["clearance_axial_um", "clearance_radial_um"]
            .iter()
            .map(|k| {
                let c = scene_number(scene, &["hydraulics", k])?;
                Ok(format!("hydraulics.{k}={}", c * value))
            })
            .collect::<Result<_>>()?,
        "oil_temperature" => vec![format!("hydraulics.oil_temperature_c={value}")],
        "engine_speed" => vec![format!("engine.crank_speed_rpm={value}")],
        "air_fraction" => vec![format!("hydraulics.oil.air_fraction={}", value / 100.0)],
        "friction" => Pair::ALL
            .iter()
            .map(|p| p.name())
            .chain(["slide_guide"])
            .map(|k| format!("mechanism.friction.{k}={value}"))
            .collect(),
        other => return Err(Error::Param(format!("no prediction axis `{other}`"))),
    })
}

/// The axes for a scene (its JSON value): the values of the module docs, each axis with
/// the scene's own value among them.
pub fn axes(scene: &Value) -> Result<Vec<Axis>> {
    let with = |mut values: Vec<f64>, own: f64| {
        if !values
            .iter()
            .any(|&v| (v - own).abs() <= 1e-12 * own.abs().max(1.0))
        {
            values.push(own);
            values.sort_by(f64::total_cmp);
        }
        values
    };
    let p = AXIS_PRESSURES_MPA.to_vec();
    let supply = scene_number(scene, &["hydraulics", "supply_pressure_mpa_g"])?;
    let temperature = scene_number(scene, &["hydraulics", "oil_temperature_c"])?;
    let rpm = scene_number(scene, &["engine", "crank_speed_rpm"])?;
    let air = scene_number(scene, &["hydraulics", "oil", "air_fraction"])? * 100.0;
    let mu = scene_number(
        scene,
        &["mechanism", "friction", Pair::RetainerSprag.name()],
    )?;
    Ok(vec![
        Axis {
            name: "supply_pressure",
            unit: "MPa",
            values: with(vec![0.1, 0.125, 0.15, 0.2, 0.25, 0.3], supply),
            reference: supply,
            pressures: Vec::new(),
        },
        Axis {
            name: "clearance",
            unit: "×",
            values: vec![0.5, 0.75, 1.0, 1.25, 1.5, 2.0],
            reference: 1.0,
            pressures: p.clone(),
        },
        Axis {
            name: "oil_temperature",
            unit: "°C",
            values: with(vec![20.0, 40.0, 60.0, 90.0, 120.0], temperature),
            reference: temperature,
            pressures: p.clone(),
        },
        Axis {
            name: "engine_speed",
            unit: "rpm",
            values: with(vec![1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0], rpm),
            reference: rpm,
            pressures: p.clone(),
        },
        Axis {
            name: "air_fraction",
            unit: "%",
            values: with(vec![0.0, 1.0, 2.0, 5.0], air),
            reference: air,
            pressures: p.clone(),
        },
        Axis {
            name: "friction",
            unit: "μ",
            values: with(vec![0.0, 0.05, 0.1, 0.15, 0.2], mu),
            reference: mu,
            pressures: p,
        },
    ])
}

/// One point of the predictions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// The axis' name.
    pub axis: &'static str,
    /// The axis' unit.
    pub unit: &'static str,
    /// The axis' value.
    pub value: f64,
    /// Supply pressure (MPa).
    pub supply_mpa: f64,
    /// Whether this is the scene's own value on the axis.
    pub reference: bool,
    /// The run's single steps.
    pub outcome: Outcome,
}

/// Runs every point of [`axes`] for the scene at `path` with `sets`, on `threads`
/// threads; `done(finished, total)` after each run. Identical runs (the scene's own
/// value on several axes) are run once.
pub fn predict(
    path: &std::path::Path,
    sets: &[String],
    threads: usize,
    done: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Point>> {
    let scene = load_scene(path, sets)?;
    let axes = axes(&scene.value)?;
    let own_supply = scene.value["hydraulics"]["supply_pressure_mpa_g"]
        .as_f64()
        .unwrap_or(f64::NAN);
    // (axis, value, supply, is reference, job index)
    let mut points: Vec<(usize, f64, f64, bool, usize)> = Vec::new();
    let mut jobs: Vec<Vec<String>> = Vec::new();
    let mut job_of = |s: Vec<String>| match jobs.iter().position(|j| *j == s) {
        Some(k) => k,
        None => {
            jobs.push(s);
            jobs.len() - 1
        }
    };
    for (a, axis) in axes.iter().enumerate() {
        let is_ref = |v: f64| (v - axis.reference).abs() <= 1e-12 * axis.reference.abs().max(1.0);
        if axis.pressures.is_empty() {
            // The supply pressure axis itself.
            for &v in &axis.values {
                let s = if is_ref(v) {
                    Vec::new()
                } else {
                    axis_sets(axis, v, &scene.value)?
                };
                points.push((a, v, v, is_ref(v), job_of(s)));
            }
            continue;
        }
        for &p in &axis.pressures {
            for &v in &axis.values {
                let mut s = Vec::new();
                if (p - own_supply).abs() > 1e-12 {
                    s.push(format!("hydraulics.supply_pressure_mpa_g={p}"));
                }
                if !is_ref(v) {
                    s.extend(axis_sets(axis, v, &scene.value)?);
                }
                points.push((a, v, p, is_ref(v), job_of(s)));
            }
        }
    }
    let total = jobs.len();
    let outcomes = run_jobs(path, sets, &jobs, threads, &|k| done(k, total))?;
    Ok(points
        .into_iter()
        .map(|(a, value, supply_mpa, reference, k)| Point {
            axis: axes[a].name,
            unit: axes[a].unit,
            value,
            supply_mpa,
            reference,
            outcome: outcomes[k].clone(),
        })
        .collect())
}

/// The switches of the points, in the order of the first point that has them.
fn switches(points: &[Point]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for p in points {
        for w in p.outcome.steps().unwrap_or_default() {
            if !out.contains(&w.switch) {
                out.push(w.switch.clone());
            }
        }
    }
    out
}

/// The predictions as Markdown: a table per axis, a row per value (and supply pressure)
/// with each single step's response (s), `-` not reached, the scene's own value in bold.
pub fn markdown(points: &[Point]) -> String {
    use std::fmt::Write as _;
    let heads = switches(points);
    let mut s = String::from(
        "Predictions (`vvl predict`): each single step's response (s; `-` not reached within the 1.2 s to the next command; `n/a` the step before did not arrive, so this one did not start from a lock) against one condition at a time, the others at the scene's values; **bold**: the scene's own value.\n\n",
    );
    let mut names: Vec<&str> = points.iter().map(|p| p.axis).collect();
    names.dedup();
    for name in names {
        let here: Vec<&Point> = points.iter().filter(|p| p.axis == name).collect();
        let unit = here.first().map_or("", |p| p.unit);
        let _ = writeln!(s, "{} ({unit}):\n", name.replace('_', " "));
        let _ = writeln!(s, "| {unit} | supply (MPa) | {} |", heads.join(" | "));
        let _ = writeln!(s, "|---|---|{}", "---|".repeat(heads.len()));
        for p in here {
            let v = if p.reference {
                format!("**{}**", p.value)
            } else {
                format!("{}", p.value)
            };
            let cells: Vec<String> = match &p.outcome {
                Outcome::Invalid(e) => vec![format!("invalid: {}", e.replace('|', "/"))],
                Outcome::Steps { .. } => heads
                    .iter()
                    .map(|h| {
                        let step = p
                            .outcome
                            .steps()
                            .and_then(|st| st.iter().find(|w| w.switch == *h));
                        match step {
                            Some(w) if w.response_s.is_some() => {
                                format!("{:.3}", w.response_s.unwrap_or_default())
                            }
                            Some(w) if !w.started => "n/a".into(),
                            _ => "-".into(),
                        }
                    })
                    .collect(),
            };
            let mut line = format!("| {v} | {} | {} |", p.supply_mpa, cells.join(" | "));
            if let Outcome::Steps {
                diverged: Some(d), ..
            } = &p.outcome
            {
                line.push_str(&format!(" {}", d.replace('|', "/")));
            }
            let _ = writeln!(s, "{line}");
        }
        s.push('\n');
    }
    s
}

/// The predictions as CSV, one row per point and single step:
/// `axis,unit,value,supply_pressure_mpa_g,reference,switch,started,response_s,note` (an
/// empty `response_s` when not reached or not started from its lock, `started` 0 for
/// the latter; `note` says why a run is invalid or where it stopped).
pub fn csv(points: &[Point]) -> String {
    use crate::record::cell;
    let mut w = ::csv::WriterBuilder::new()
        .terminator(::csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing into memory cannot fail; a failure would be a bug worth a panic.
    w.write_record([
        "axis",
        "unit",
        "value",
        "supply_pressure_mpa_g",
        "reference",
        "switch",
        "started",
        "response_s",
        "note",
    ])
    .expect("CSV into memory");
    let heads = switches(points);
    for p in points {
        let note = match &p.outcome {
            Outcome::Invalid(e) => e.clone(),
            Outcome::Steps { diverged, .. } => diverged.clone().unwrap_or_default(),
        };
        for h in &heads {
            let r = p.outcome.response(h).map_or(String::new(), cell);
            let started = p
                .outcome
                .steps()
                .and_then(|st| st.iter().find(|w| w.switch == *h))
                .is_some_and(|w| w.started);
            w.write_record([
                p.axis.to_string(),
                p.unit.to_string(),
                cell(p.value),
                cell(p.supply_mpa),
                u8::from(p.reference).to_string(),
                h.to_string(),
                u8::from(started).to_string(),
                r,
                note.clone(),
            ])
            .expect("CSV into memory");
        }
    }
    String::from_utf8(w.into_inner().expect("CSV into memory")).expect("UTF-8 fields")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Value {
        serde_json::json!({
            "hydraulics": {
                "supply_pressure_mpa_g": 0.2,
                "oil_temperature_c": 90.0,
                "clearance_axial_um": 50.0,
                "clearance_radial_um": 40.0,
                "oil": {"air_fraction": 0.01}
            },
            "engine": {"crank_speed_rpm": 2000.0},
            "mechanism": {"friction": {"retainer_sprag": 0.1}}
        })
    }

    #[test]
    fn axes_hold_the_scenes_own_values_and_set_the_keys() {
        let sc = scene();
        let a = axes(&sc).unwrap();
        assert!(a.iter().all(|x| x.values.contains(&x.reference)));
        let clearance = a.iter().find(|x| x.name == "clearance").unwrap();
        assert_eq!(
            axis_sets(clearance, 2.0, &sc).unwrap(),
            [
                "hydraulics.clearance_axial_um=100",
                "hydraulics.clearance_radial_um=80"
            ]
        );
        let air = a.iter().find(|x| x.name == "air_fraction").unwrap();
        assert_eq!(
            axis_sets(air, 5.0, &sc).unwrap(),
            ["hydraulics.oil.air_fraction=0.05"]
        );
        let mu = a.iter().find(|x| x.name == "friction").unwrap();
        assert_eq!(axis_sets(mu, 0.0, &sc).unwrap().len(), Pair::COUNT + 1);
        // A temperature the list lacks is added in order.
        let mut warm = sc.clone();
        warm["hydraulics"]["oil_temperature_c"] = 80.0.into();
        let t = axes(&warm).unwrap();
        let temp = t.iter().find(|x| x.name == "oil_temperature").unwrap();
        assert_eq!(temp.values, [20.0, 40.0, 60.0, 80.0, 90.0, 120.0]);
    }
}
