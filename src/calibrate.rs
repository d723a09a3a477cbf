//! The calibration of the reference design to the paper's simulation (`vvl calibrate`):
//! the few parameters no hardware fixes are fitted to what the paper reports, and
//! everything else the model says is a prediction.
//!
//! **Calibration parameters** (the scene keys they set):
//!
//! * clearance `c` — `hydraulics.clearance_axial_um` and `hydraulics.clearance_radial_um`
//!   (one value): the actuator's leakage;
//! * supply restriction `d_s` — `hydraulics.valve.supply_orifice_diameter_mm`: the
//!   smallest restriction between the gallery and the chambers, the valve's supply paths,
//!   which sets the flow the actuator can draw and how far the pressure behind them falls
//!   with it (the leakage's share of that flow is what it takes off the drive);
//! * middle-position drain `d_C` — `hydraulics.port_c.diameter_mm`: the port C drilling
//!   through which the middle position drains the chamber ahead of the vane (the paper
//!   gives neither; it sets how fast a switch into the middle lock runs, against the
//!   valve's supply, and the dead band around port C).
//!
//! **A design rule, not a calibration:** the retainer preload
//! (`mechanism.retainer_preload_n`, the valve-closed load on the sprag cam) is the
//! smallest that keeps the retainer on the sprag cam through the whole cycle at every
//! lock: in the lock cycles of the table load ([`crate::mechanism::lock_cycle`]) it moves
//! off the sprag cam by no more than [`MAX_LIFT_OFF_M`], the scale of the contact's own
//! compliance. Below it the valve train pulls the retainer off after the valve closes (by
//! tenths of a millimetre at the low lock) and the next event slams it back. The floor is
//! found by bisection to [`PRELOAD_RESOLUTION_N`] and rounded up to it.
//!
//! **Targets** (the paper's simulation, docs/reference-design.md): the torque delivered at 0.1 MPa,
//! 0.25 N·m — the stalled rotor's torque through its own feed, valve and leakage
//! ([`crate::hydraulics::stalled`]), the mean of the two directions (oil to A; oil to B,
//! which loses the check valve's cracking pressure besides); and the single steps
//! towards higher lift at 2000 rpm (low → middle and middle → high, 1.2 s apart, the
//! contact load model): about 0.3 s at 0.2 MPa and about 0.5 s at 0.1 MPa — every one
//! of the four, the fit minimising the largest relative error among them (the two steps
//! are not equally fast in the model, low → middle being the slower, so no parameters
//! make all four exact).
//!
//! **Procedure** (deterministic: the same scene gives the same table): the preload floor
//! first; then for a given `(d_s, d_C)` the clearance follows from the torque target by
//! bisection (the stalled torque falls as the clearance grows), and `(d_s, d_C)`
//! minimise the largest relative error of the four responses by Nelder–Mead from a
//! fixed start, within bounds. The fitted values are rounded (0.1 µm, 0.01 mm)
//! and the targets evaluated again at the rounded values: that evaluation is the table.

use serde::Serialize;

use crate::coupling::Summary;
use crate::error::{Error, Result};
use crate::hydraulics::{Mode, stalled};
use crate::run::{run_scene, summarise_scene};
use crate::scene::{Scene, load_scene};

/// The torque the paper reports at 0.1 MPa (N·m, Table 1).
pub const TARGET_TORQUE_NM: f64 = 0.25;
/// The supply pressure of the torque target (MPa).
pub const TORQUE_PRESSURE_MPA: f64 = 0.1;
/// The response targets: supply pressure (MPa) → response of each single step towards
/// higher lift (s), the paper's simulation at 2000 rpm.
pub const TARGET_RESPONSES: [(f64, f64); 2] = [(0.2, 0.3), (0.1, 0.5)];
/// Engine speed of the response targets (rpm).
pub const TARGET_RPM: f64 = 2000.0;
/// Time between the commands of the calibration schedule (s), as in the acceptance.
pub const COMMAND_INTERVAL_S: f64 = 1.2;

/// Bounds of the supply restriction's diameter (mm): a small solenoid valve's paths.
pub const SUPPLY_BOUNDS_MM: (f64, f64) = (0.6, 2.5);
/// Bounds of port C's diameter (mm): below the 3 mm vane, which must cover it.
pub const PORT_C_BOUNDS_MM: (f64, f64) = (1.0, 2.9);
/// Bounds of the retainer preload's floor search (N).
pub const PRELOAD_BOUNDS_N: (f64, f64) = (0.0, 80.0);
/// Bounds of the clearance (µm): a machined rotor in a die-cast housing.
pub const CLEARANCE_BOUNDS_UM: (f64, f64) = (2.0, 120.0);
/// How far the retainer may move off the sprag cam in a lock cycle (m): the scale of the
/// stiff contact's compliance (it sinks by tenths of a µm under load).
pub const MAX_LIFT_OFF_M: f64 = 1e-6;
/// Resolution of the preload floor's bisection (N).
pub const PRELOAD_RESOLUTION_N: f64 = 0.5;
/// Nelder–Mead evaluations at most.
pub const MAX_EVALUATIONS: usize = 30;

/// The calibration parameters and the preload of the design rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Parameters {
    /// Clearance, axial = radial (µm).
    pub clearance_um: f64,
    /// Supply restriction: the valve's supply-path diameter (mm).
    pub supply_orifice_mm: f64,
    /// Middle-position drain: port C's diameter (mm).
    pub port_c_mm: f64,
    /// The retainer preload (N): the design rule's floor.
    pub retainer_preload_n: f64,
}

impl Parameters {
    /// The `--set` overrides that put these values into a scene.
    pub fn sets(&self) -> Vec<String> {
        vec![
            format!("hydraulics.clearance_axial_um={}", self.clearance_um),
            format!("hydraulics.clearance_radial_um={}", self.clearance_um),
            format!(
                "hydraulics.valve.supply_orifice_diameter_mm={}",
                self.supply_orifice_mm
            ),
            format!("hydraulics.port_c.diameter_mm={}", self.port_c_mm),
            format!("mechanism.retainer_preload_n={}", self.retainer_preload_n),
        ]
    }

    /// The values a scene has.
    pub fn of_scene(scene: &Scene) -> Self {
        let c = &scene.setup.circuit;
        let diameter = |area: f64| (area / (0.25 * std::f64::consts::PI)).sqrt() * 1e3;
        Self {
            clearance_um: c.rotor.clearance_axial * 1e6,
            supply_orifice_mm: diameter(c.valve.supply_area_m2),
            port_c_mm: c.port_c.port_diameter * 1e3,
            retainer_preload_n: scene.mechanism.retainer_preload,
        }
    }

    fn rounded(&self) -> Self {
        Self {
            clearance_um: (self.clearance_um * 10.0).round() / 10.0,
            supply_orifice_mm: (self.supply_orifice_mm * 100.0).round() / 100.0,
            port_c_mm: (self.port_c_mm * 100.0).round() / 100.0,
            retainer_preload_n: self.retainer_preload_n,
        }
    }
}

/// The stalled rotor at [`TORQUE_PRESSURE_MPA`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StalledTorque {
    /// Oil to A (towards low lift) (N·m).
    pub to_a_nm: f64,
    /// Oil to B through the check valve (towards high lift), magnitude (N·m).
    pub to_b_nm: f64,
    /// The delivered torque (N·m): the mean of the two directions.
    pub mean_nm: f64,
    /// The ideal `2·K_T·p_s` (N·m).
    pub ideal_nm: f64,
    /// Leakage with oil to A (m³/s).
    pub leakage_m3_s: f64,
    /// The leakage as a share of the flow the valve's supply path passes at the supply
    /// pressure (%): what it takes of the switching flow.
    pub leakage_share_percent: f64,
}

/// One switch of the calibration schedule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    /// From → to.
    pub switch: String,
    /// Response (s), None when not reached.
    pub response_s: Option<f64>,
}

/// The targets evaluated for one set of parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The parameters.
    pub parameters: Parameters,
    /// The stalled torque.
    pub stalled: StalledTorque,
    /// Per target pressure (MPa) the steps of the schedule.
    pub responses: Vec<(f64, Vec<Step>)>,
    /// The largest relative error of the four responses (a step not reached counts as
    /// the whole interval).
    pub objective: f64,
}

/// The calibration's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The rounded evaluation (the table).
    pub result: Evaluation,
    /// Evaluations the search made.
    pub evaluations: usize,
}

fn load(path: &std::path::Path, base: &[String], extra: Vec<String>) -> Result<Scene> {
    let mut sets = base.to_vec();
    sets.extend(extra);
    load_scene(path, &sets)
}

/// The stalled torque of `scene` (at its supply pressure).
pub fn stalled_torque(scene: &Scene) -> Result<StalledTorque> {
    let c = &scene.setup.circuit;
    let theta = scene.setup.targets[1];
    let run = |mode| {
        stalled(c, mode, theta, scene.setup.integrator)
            .map_err(|e| Error::Param(format!("the stalled rotor's circuit did not settle: {e}")))
    };
    let (a, b) = (run(Mode::Low)?, run(Mode::High)?);
    let ideal = 2.0 * c.rotor.k_t() * c.supply_pressure_pa;
    let orifice = c
        .orifice
        .flow(
            c.valve.supply_area_m2,
            c.supply_pressure_pa,
            c.fluid.density_kg_m3,
            c.fluid.kinematic_viscosity(c.oil_temperature_c),
        )
        .0;
    Ok(StalledTorque {
        to_a_nm: a.torque_nm,
        to_b_nm: -b.torque_nm,
        mean_nm: 0.5 * (a.torque_nm - b.torque_nm),
        ideal_nm: ideal,
        leakage_m3_s: a.leakage_m3_s,
        leakage_share_percent: 100.0 * a.leakage_m3_s / orifice,
    })
}

/// The calibration schedule: low → middle → high, [`COMMAND_INTERVAL_S`] apart, at
/// [`TARGET_RPM`], with the contact load and the fine step throughout (no quiet step:
/// the calibration is of the physical parameters against the model at its most
/// accurate; the quiet step is checked against the fine step to 0.1 % by a test, but
/// the objective is flat enough in port C that 0.1 % moves its optimum by 0.01 mm).
pub fn schedule_sets() -> Vec<String> {
    let t1 = 0.1;
    let t2 = t1 + COMMAND_INTERVAL_S;
    vec![
        format!("engine.crank_speed_rpm={TARGET_RPM}"),
        "load.model=\"contact\"".into(),
        "mechanism.quiet_step_s=null".into(),
        "control.initial_mode=\"low\"".into(),
        format!(
            "control.schedule=[{{\"t_s\":{t1},\"mode\":\"middle\"}},{{\"t_s\":{t2},\"mode\":\"high\"}}]"
        ),
        format!("sim.t_end_s={}", t2 + COMMAND_INTERVAL_S),
    ]
}

fn steps(summary: &Summary) -> Vec<Step> {
    summary
        .switches
        .iter()
        .map(|w| Step {
            switch: format!("{} → {}", w.from, w.to),
            response_s: w.response_s.filter(|_| w.reached),
        })
        .collect()
}

/// The mean response of the steps (s), a step not reached counting as the whole
/// interval.
pub fn mean_response(steps: &[Step]) -> f64 {
    let sum: f64 = steps
        .iter()
        .map(|w| w.response_s.unwrap_or(COMMAND_INTERVAL_S))
        .sum();
    sum / steps.len().max(1) as f64
}

/// The largest distance the retainer moves off the sprag cam over the lock cycles of the
/// scene with the retainer preload `preload` (m).
pub fn lock_cycle_lift_off(path: &std::path::Path, base: &[String], preload: f64) -> Result<f64> {
    let scene = load(
        path,
        base,
        vec![
            "load.model=\"table\"".into(),
            format!("mechanism.retainer_preload_n={preload}"),
        ],
    )?;
    Ok(scene
        .table
        .iter()
        .flat_map(|t| &t.locks)
        .map(|c| c.lift_off_m)
        .fold(0.0, f64::max))
}

/// The design rule's preload: the smallest (to [`PRELOAD_RESOLUTION_N`], rounded up,
/// within [`PRELOAD_BOUNDS_N`]) with which the retainer stays within [`MAX_LIFT_OFF_M`]
/// of the sprag cam through every lock cycle.
pub fn preload_floor(path: &std::path::Path, base: &[String]) -> Result<f64> {
    let ok = |p: f64| -> Result<bool> { Ok(lock_cycle_lift_off(path, base, p)? <= MAX_LIFT_OFF_M) };
    let (mut lo, mut hi) = PRELOAD_BOUNDS_N;
    if ok(lo)? {
        return Ok(lo);
    }
    if !ok(hi)? {
        return Err(Error::Param(format!(
            "the retainer lifts off the sprag cam between valve events even with a preload of {hi} N"
        )));
    }
    while hi - lo > PRELOAD_RESOLUTION_N {
        let mid = 0.5 * (lo + hi);
        if ok(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((hi / PRELOAD_RESOLUTION_N).ceil() * PRELOAD_RESOLUTION_N)
}

/// The clearance that gives the torque target with the other parameters as in `sets`
/// (bisection over [`CLEARANCE_BOUNDS_UM`] to 0.01 µm).
fn clearance_for_torque(path: &std::path::Path, sets: &[String]) -> Result<f64> {
    let torque = |c: f64| -> Result<f64> {
        let scene = load(
            path,
            sets,
            vec![
                format!("hydraulics.supply_pressure_mpa_g={TORQUE_PRESSURE_MPA}"),
                format!("hydraulics.clearance_axial_um={c}"),
                format!("hydraulics.clearance_radial_um={c}"),
            ],
        )?;
        Ok(stalled_torque(&scene)?.mean_nm)
    };
    let (mut lo, mut hi) = CLEARANCE_BOUNDS_UM;
    if torque(lo)? < TARGET_TORQUE_NM {
        return Ok(lo);
    }
    if torque(hi)? > TARGET_TORQUE_NM {
        return Ok(hi);
    }
    while hi - lo > 0.01 {
        let mid = 0.5 * (lo + hi);
        if torque(mid)? > TARGET_TORQUE_NM {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Evaluates the targets at `p` (the responses at both pressures in parallel).
pub fn evaluate(path: &std::path::Path, base: &[String], p: Parameters) -> Result<Evaluation> {
    let mut sets = base.to_vec();
    sets.extend(p.sets());
    let torque_scene = load(
        path,
        &sets,
        vec![format!(
            "hydraulics.supply_pressure_mpa_g={TORQUE_PRESSURE_MPA}"
        )],
    )?;
    let stalled = stalled_torque(&torque_scene)?;
    let runs: Vec<Result<Vec<Step>>> = std::thread::scope(|s| {
        let handles: Vec<_> = TARGET_RESPONSES
            .iter()
            .map(|&(mpa, _)| {
                let mut extra = schedule_sets();
                extra.push(format!("hydraulics.supply_pressure_mpa_g={mpa}"));
                let sets = &sets;
                s.spawn(move || -> Result<Vec<Step>> {
                    let scene = load(path, sets, extra)?;
                    let out = run_scene(&scene, &mut |_| true)?;
                    Ok(steps(&summarise_scene(&scene, &out)))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(Error::Param("a calibration run panicked".into())))
            })
            .collect()
    });
    let mut responses = Vec::new();
    let mut objective = 0.0;
    for (r, &(mpa, target)) in runs.into_iter().zip(&TARGET_RESPONSES) {
        let steps = r?;
        for w in &steps {
            let t = w.response_s.unwrap_or(COMMAND_INTERVAL_S);
            objective = f64::max(objective, ((t - target) / target).abs());
        }
        responses.push((mpa, steps));
    }
    Ok(Evaluation {
        parameters: p,
        stalled,
        responses,
        objective,
    })
}

/// Runs the calibration of the scene at `path` (with `base` overrides; module docs).
pub fn calibrate(path: &std::path::Path, base: &[String]) -> Result<Calibration> {
    let preload = preload_floor(path, base)?;
    let clamp = |x: [f64; 2]| {
        [
            x[0].clamp(SUPPLY_BOUNDS_MM.0, SUPPLY_BOUNDS_MM.1),
            x[1].clamp(PORT_C_BOUNDS_MM.0, PORT_C_BOUNDS_MM.1),
        ]
    };
    let evaluations = std::cell::Cell::new(0usize);
    type Vertex = ([f64; 2], f64, Parameters);
    let objective = |x: [f64; 2]| -> Result<Vertex> {
        let x = clamp(x);
        let mut sets = base.to_vec();
        sets.push(format!(
            "hydraulics.valve.supply_orifice_diameter_mm={}",
            x[0]
        ));
        sets.push(format!("hydraulics.port_c.diameter_mm={}", x[1]));
        let c = clearance_for_torque(path, &sets)?;
        let p = Parameters {
            clearance_um: c,
            supply_orifice_mm: x[0],
            port_c_mm: x[1],
            retainer_preload_n: preload,
        };
        evaluations.set(evaluations.get() + 1);
        Ok((x, evaluate(path, base, p)?.objective, p))
    };
    // Nelder–Mead in (d_s, d_C) from a fixed start, the simplex spread by a typical step
    // of each.
    let scale = [0.2, 0.2];
    let start = [1.4, 2.5];
    let mut simplex: Vec<Vertex> = Vec::new();
    for k in 0..3 {
        let mut x = start;
        if k > 0 {
            x[k - 1] += scale[k - 1];
        }
        simplex.push(objective(x)?);
    }
    while evaluations.get() < MAX_EVALUATIONS {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let c = [
            0.5 * (simplex[0].0[0] + simplex[1].0[0]),
            0.5 * (simplex[0].0[1] + simplex[1].0[1]),
        ];
        let w = simplex[2];
        let at = |t: f64| [c[0] + t * (w.0[0] - c[0]), c[1] + t * (w.0[1] - c[1])];
        let r = objective(at(-1.0))?;
        if r.1 < simplex[0].1 {
            let e = objective(at(-2.0))?;
            simplex[2] = if e.1 < r.1 { e } else { r };
        } else if r.1 < simplex[1].1 {
            simplex[2] = r;
        } else {
            let k = objective(at(0.5))?;
            if k.1 < w.1 {
                simplex[2] = k;
            } else {
                // Shrink towards the best.
                let b = simplex[0].0;
                for v in simplex.iter_mut().skip(1) {
                    *v = objective([0.5 * (v.0[0] + b[0]), 0.5 * (v.0[1] + b[1])])?;
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let result = evaluate(path, base, simplex[0].2.rounded())?;
    Ok(Calibration {
        result,
        evaluations: evaluations.get(),
    })
}

/// The calibration table (Markdown), as `vvl calibrate` prints it.
pub fn table(cal: &Calibration) -> String {
    use std::fmt::Write as _;
    let r = &cal.result;
    let p = &r.parameters;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Calibration of the reference design to the paper's simulation (`vvl calibrate`, {} evaluations).\n",
        cal.evaluations
    );
    let _ = writeln!(s, "| parameter | scene key | value |");
    let _ = writeln!(s, "|---|---|---|");
    let _ = writeln!(
        s,
        "| clearance (calibrated) | `hydraulics.clearance_axial_um`, `hydraulics.clearance_radial_um` | {} µm |",
        p.clearance_um
    );
    let _ = writeln!(
        s,
        "| supply restriction (calibrated) | `hydraulics.valve.supply_orifice_diameter_mm` | {} mm |",
        p.supply_orifice_mm
    );
    let _ = writeln!(
        s,
        "| middle-position drain (calibrated) | `hydraulics.port_c.diameter_mm` | {} mm |",
        p.port_c_mm
    );
    let _ = writeln!(
        s,
        "| valve-closed load (design rule: the retainer stays within {} µm of the sprag cam through every lock cycle) | `mechanism.retainer_preload_n` | {} N |\n",
        MAX_LIFT_OFF_M * 1e6,
        p.retainer_preload_n
    );
    let _ = writeln!(s, "| target (the paper) | model |");
    let _ = writeln!(s, "|---|---|");
    let st = &r.stalled;
    let _ = writeln!(
        s,
        "| torque delivered at {TORQUE_PRESSURE_MPA} MPa: {TARGET_TORQUE_NM} N·m | {:.4} N·m, the mean of oil to A {:.4} and to B {:.4} (through the check valve; ideal 2·K_T·p_s {:.4}) |",
        st.mean_nm, st.to_a_nm, st.to_b_nm, st.ideal_nm
    );
    for ((mpa, steps), (_, target)) in r.responses.iter().zip(&TARGET_RESPONSES) {
        let each: Vec<String> = steps
            .iter()
            .map(|w| {
                format!(
                    "{} {}",
                    w.switch,
                    w.response_s
                        .map_or("not reached".to_string(), |t| format!("{t:.3} s"))
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "| single steps towards higher lift at {mpa} MPa, {TARGET_RPM} rpm: about {target} s | mean {:.3} s ({}) |",
            mean_response(steps),
            each.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\nLeakage with the rotor stalled at {TORQUE_PRESSURE_MPA} MPa: {:.3e} m³/s, {:.1} % of what the valve's supply path passes at the supply pressure. Objective (the largest relative error of the four steps): {:.4}.",
        st.leakage_m3_s, st.leakage_share_percent, r.objective
    );
    s
}
