//! The hydraulic actuator model against closed forms, conservation, and the paper's
//! figures, through the library API on the reference scene.

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use vvl::coupling::{RunOutput, Summary, run, summarise};
use vvl::hydraulics::{Chamber, Line};
use vvl::hydraulics::{Dirk, Fluid, OdeSystem, Orifice, Stats};
use vvl::scene::{Scene, TableCache, load_scene, load_scene_cached};

use crate::common::{repo, rerun_python};

pub fn reference() -> PathBuf {
    repo().join("scenes/reference.json")
}

/// The reference design with the table load (the stand-alone actuator model).
pub fn scene(sets: &[&str]) -> Scene {
    let mut all = vec!["load.model=\"table\"".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    load_scene(&reference(), &all).expect("reference scene")
}

/// The reference design's schedule with the table load (its force from the mechanism).
pub fn simulate(sets: &[&str]) -> (Scene, RunOutput, Summary) {
    let sc = scene(sets);
    let table = sc.table.clone().expect("table load");
    let out = run(&sc.setup, &table, &mut |_| true);
    let summary = summarise(&sc.setup, &out);
    (sc, out, summary)
}

/// As [`simulate`] with the retainer's force on the sprag cam replaced by a constant
/// `force_n` (N) and the valve never open: the actuator against a known load.
pub fn simulate_with_force(sets: &[&str], force_n: f64) -> (Scene, RunOutput, Summary) {
    let sc = scene(sets);
    let mut table = sc.table.clone().expect("table load");
    for c in &mut table.locks {
        c.force_n.iter_mut().for_each(|f| *f = force_n);
        c.lift_m.iter_mut().for_each(|l| *l = 0.0);
    }
    let out = run(&sc.setup, &table, &mut |_| true);
    let summary = summarise(&sc.setup, &out);
    (sc, out, summary)
}

#[test]
fn static_drive_torque_is_kt_times_pressure_difference() {
    let sc = scene(&[]);
    let r = &sc.setup.circuit.rotor;
    // K_T = L (r_o² − r_i²)/2 for Table 1: 19 mm, 14 mm, 7 mm.
    let kt = 0.5 * 19e-3 * (14e-3f64.powi(2) - 7e-3f64.powi(2));
    assert!((r.k_t() - kt).abs() < 1e-15);
    let t = r.drive_torque(0.1e6, 0.1e6, 0.0, 0.0);
    assert!((0.25..=0.28).contains(&t), "{t} N·m at 0.1 MPa");
    assert!((t - 2.0 * kt * 0.1e6).abs() < 1e-12);
}

/// A fixed volume filled through an orifice from a constant pressure, air-free oil
/// (constant K): with `u = √(p_s − p)`, `du/dt = −K·C/(2V)`, so
/// `p(t) = p_s − (√p_s − K·C·t/(2V))²` with `C = C_d·A·√(2/ρ)` (turbulent law).
struct BuildUp {
    fluid: Fluid,
    orifice: Orifice,
    area: f64,
    volume: f64,
    supply: f64,
    nu: f64,
}

impl OdeSystem for BuildUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        let k = self
            .fluid
            .effective_bulk_modulus(y[0] + self.fluid.p_atm_pa);
        let (q, _) = self.orifice.flow(
            self.area,
            self.supply - y[0],
            self.fluid.density_kg_m3,
            self.nu,
        );
        dy[0] = k / self.volume * q;
    }
    fn jacobian(&self, t: f64, y: &DVector<f64>, j: &mut DMatrix<f64>) {
        let mut f0 = DVector::zeros(1);
        self.rhs(t, y, &mut f0);
        vvl::hydraulics::difference_jacobian(self, t, y, &f0, j);
    }
    fn tolerance_scale(&self, _i: usize) -> f64 {
        1e5
    }
}

#[test]
fn chamber_pressure_builds_up_against_a_fixed_volume() {
    let fluid = Fluid {
        air_fraction: 0.0,
        ..Fluid::default()
    };
    let sys = BuildUp {
        fluid,
        orifice: Orifice::default(),
        area: std::f64::consts::PI * 0.25 * 0.2e-3f64.powi(2), // 0.2 mm
        volume: 1e-6,
        supply: 0.2e6,
        nu: fluid.kinematic_viscosity(90.0),
    };
    let c = sys.orifice.cd * sys.area * (2.0 / fluid.density_kg_m3).sqrt();
    let k = fluid.bulk_modulus_pa;
    let t_full = 2.0 * sys.volume * sys.supply.sqrt() / (k * c);
    let integ = Dirk {
        rtol: 1e-9,
        atol: 1e-9,
        ..Dirk::default()
    };
    let mut y = DVector::from_vec(vec![0.0]);
    let (mut t, mut h, mut st) = (0.0, 1e-9, Stats::default());
    for frac in [0.2, 0.4, 0.6, 0.8] {
        let t1 = frac * t_full;
        integ.advance(&sys, t, &mut y, t1, &mut h, &mut st).unwrap();
        t = t1;
        let exact = sys.supply - (sys.supply.sqrt() - k * c * t / (2.0 * sys.volume)).powi(2);
        assert!(
            (y[0] - exact).abs() < 1e-4 * sys.supply,
            "t = {t:e}: {} vs {exact} Pa",
            y[0]
        );
    }
}

#[test]
fn oil_volume_is_conserved_over_the_full_switching_run() {
    let (_, out, s) = simulate(&[]);
    let v = out.volume;
    assert!(v.supply_m3 > 1e-6, "oil was supplied: {v:?}");
    assert!(
        s.volume_residual_relative < 1e-9,
        "supply − tank − compressed − cavity = {:e} m³ ({:e} relative)",
        v.residual_m3,
        s.volume_residual_relative
    );
}

#[test]
fn compressed_volume_matches_the_pressure_history() {
    // Independent of the bookkeeping: Σ ∫ V_i/K(p_i) dp_i along the sampled pressures
    // (trapezoid, fine output grid) equals the integrated compression term.
    let (sc, out, _) = simulate(&[
        "sim.t_end_s=0.25",
        "sim.output_step_s=2e-6",
        "sim.rtol=1e-6",
    ]);
    let c = &sc.setup.circuit;
    let f = &c.fluid;
    let vol = |x: &vvl::coupling::Sample| {
        let (va, vb) = c.rotor.volumes(x.theta);
        [
            va,
            va,
            vb,
            vb,
            c.line_volume_m3[1],
            c.line_volume_m3[2],
            c.line_volume_m3[3],
        ]
    };
    let pres = |x: &vvl::coupling::Sample| {
        [
            x.chambers[Chamber::A1],
            x.chambers[Chamber::A2],
            x.chambers[Chamber::B1],
            x.chambers[Chamber::B2],
            x.lines[Line::A],
            x.lines[Line::B],
            x.lines[Line::C],
        ]
    };
    let (mut sum, mut scale) = (0.0, 0.0);
    for w in out.samples.windows(2) {
        let (v0, v1, p0, p1) = (vol(&w[0]), vol(&w[1]), pres(&w[0]), pres(&w[1]));
        for i in 0..7 {
            let g0 = v0[i] / f.effective_bulk_modulus(p0[i] + f.p_atm_pa);
            let g1 = v1[i] / f.effective_bulk_modulus(p1[i] + f.p_atm_pa);
            let d = 0.5 * (g0 + g1) * (p1[i] - p0[i]);
            sum += d;
            scale += d.abs();
        }
    }
    let q = out.volume.compressed_m3;
    assert!(
        (sum - q).abs() < 2e-3 * scale,
        "trapezoid {sum:e} vs integrated {q:e} (scale {scale:e})"
    );
}

fn dead_band_deg(sc: &Scene) -> f64 {
    sc.setup.circuit.port_c.dead_band_half_width().to_degrees()
}

#[test]
fn middle_position_self_centres_from_either_side_and_stops_in_the_dead_band() {
    // Hydraulics alone (no load): the vane closes port C behind it and stops at the edge
    // of the dead band, from either side. Without Coulomb friction it gets there (to
    // 0.01°); with the reference friction it stops where the drive torque through the
    // nearly closed port has fallen to the friction torque, short of the edge.
    for (friction, tol_deg) in [("0", 0.01), ("0.02", 1.0)] {
        for from in ["low", "high"] {
            let (sc, out, _) = simulate_with_force(
                &[
                    &format!("hydraulics.rotor.coulomb_friction_nm={friction}"),
                    &format!("control.initial_mode=\"{from}\""),
                    "control.schedule=[{\"t_s\": 0.01, \"mode\": \"middle\"}]",
                    "sim.t_end_s=1.5",
                ],
                0.0,
            );
            let last = out.samples.last().unwrap();
            let off = (last.theta.to_degrees() - 52.5).abs();
            let db = dead_band_deg(&sc);
            assert!(
                off <= db + tol_deg,
                "from {from}, friction {friction} N·m: stopped {off:.4}° from port C, dead band ±{db:.4}°"
            );
            // It came from its own side and stopped there (no overshoot through port C).
            let side = if from == "low" { 1.0 } else { -1.0 };
            assert!(side * (last.theta.to_degrees() - 52.5) > 0.0);
            // Without friction it still creeps towards the edge (the port area → 0).
            assert!(
                last.omega.abs() < 1e-2,
                "still moving at {} rad/s",
                last.omega
            );
        }
    }
    // With the table load the middle lock's restoring arm pulls it on to the flush angle
    // against the face's friction (the lock facet's ends lie beyond μ·h from the foot).
    let (_, _, s) = simulate(&[]);
    for w in s.switches.iter().filter(|w| w.to == "middle") {
        assert!((w.final_deg - 52.5).abs() < 0.1, "{w:?}");
    }
}

#[test]
fn check_valve_holds_the_rotor_against_a_reverse_load_above_supply() {
    // High position (B supplied, A drained) at 30°, a constant load pushing towards low
    // lift larger than the drive torque (0.56 N·m at 0.2 MPa), for one valve event
    // (20 ms at 2000 rpm): b1 rises above supply, the check valve closes, and only the
    // vane and shoe leakage lets the rotor creep.
    let common = [
        "control.initial_mode=\"high\"",
        "control.initial_swing_deg=30",
        "control.schedule=[]",
        "sim.t_end_s=0.02",
    ];
    let (sc, out, s) = simulate_with_force(&common, 1000.0);
    let c = &sc.setup.circuit;
    let ps = c.supply_pressure_pa;
    let last = out.samples.last().unwrap();
    assert!(
        last.torque_load > 2.0 * c.rotor.k_t() * ps,
        "load {} N·m must exceed the drive",
        last.torque_load
    );
    assert!(
        s.peak_chamber_pressures_mpa_g.b1 * 1e6 > ps * 1.5,
        "b1 peak {} MPa",
        s.peak_chamber_pressures_mpa_g.b1
    );
    assert!(last.check < 0.01, "check valve opening {}", last.check);
    let moved = last.theta.to_degrees() - 30.0;
    // With the reference's 52 µm clearances the trapped oil leaks at the ~1 MPa this
    // load raises in b1: the rotor creeps by some degrees over the event, and the creep
    // is the leakage (checked below).
    assert!(
        moved.abs() < 15.0,
        "held: moved {moved:.3}° in one valve event"
    );
    // The creep is the leakage: the b side loses oil only across the vanes and shoes,
    // so θ' = −Q_leak(a→b)/(2 K_T) once the pressures have settled.
    let predicted = -last.out.flows.leakage / (2.0 * c.rotor.k_t());
    assert!(
        (last.omega - predicted).abs() < 0.15 * predicted.abs(),
        "creep {} rad/s vs leakage {} rad/s",
        last.omega,
        predicted
    );
    // Contrast: a check valve that stays half open lets the load drive the rotor away.
    let mut leaky: Vec<&str> = common.to_vec();
    leaky.push("hydraulics.check_valve.closed_leak_fraction=0.5");
    let (_, out2, _) = simulate_with_force(&leaky, 1000.0);
    let moved2 = out2.samples.last().unwrap().theta.to_degrees() - 30.0;
    assert!(
        moved2 > 2.0 * moved.abs().max(0.1),
        "leaky valve moved only {moved2:.3}° (held: {moved:.3}°)"
    );
}

#[test]
fn check_valve_opens_when_piloted() {
    // Low position: line A pilots the valve open, so the b oil can leave through line B.
    let (_, out, s) = simulate_with_force(
        &[
            "control.initial_mode=\"high\"",
            "control.schedule=[{\"t_s\": 0.01, \"mode\": \"low\"}]",
            "sim.t_end_s=0.6",
        ],
        0.0,
    );
    let max_open_flow_out = out
        .samples
        .iter()
        .filter(|x| x.t > 0.05 && x.check > 0.5)
        .map(|x| -x.out.flows.port_b)
        .fold(0.0, f64::max);
    assert!(
        max_open_flow_out > 1e-6,
        "reverse flow through the piloted valve: {max_open_flow_out:e} m³/s"
    );
    assert!(s.switches[0].reached, "{:?}", s.switches[0]);
}

fn swing(out: &RunOutput) -> Vec<(f64, f64)> {
    out.samples
        .iter()
        .map(|x| (x.t, x.theta.to_degrees()))
        .collect()
}

fn max_diff_on_common_times(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let mut j = 0;
    let mut d: f64 = 0.0;
    for &(t, th) in a {
        while j < b.len() && b[j].0 < t - 1e-9 {
            j += 1;
        }
        if j < b.len() && (b[j].0 - t).abs() < 1e-9 {
            d = d.max((b[j].1 - th).abs());
        }
    }
    d
}

#[test]
fn reference_scene_converges_in_tolerance_and_output_step() {
    let (_, a, _) = simulate(&[]);
    let (_, b, _) = simulate(&["sim.rtol=1e-5"]);
    let (_, c, _) = simulate(&["sim.output_step_s=1e-4"]);
    let swing_range = 105.0;
    let dab = max_diff_on_common_times(&swing(&a), &swing(&b));
    let dac = max_diff_on_common_times(&swing(&a), &swing(&c));
    assert!(dab < 0.005 * swing_range, "rtol 1e-4 vs 1e-5: {dab}°");
    assert!(
        dac < 0.005 * swing_range,
        "output step 2.5e-4 vs 1e-4 s: {dac}°"
    );
}

#[test]
fn the_dense_output_gives_the_rows_of_stopping_at_each_row() {
    // The table run's rows from the integrator's dense output (the default) against the
    // same run stopping the integrator at every 0.25 ms row (`sim.dense_output=false`):
    // the swing on every row within 0.5 % of its range (as the tolerance test above),
    // each switch's response within 1 % or one output step, the peak pressure within
    // 2 %, the oil volume still conserved — in fewer integrator steps.
    let (sc, a, sa) = simulate(&[]);
    let (_, b, sb) = simulate(&["sim.dense_output=false"]);
    assert_eq!(a.samples.len(), b.samples.len());
    let d = max_diff_on_common_times(&swing(&a), &swing(&b));
    assert!(d < 0.005 * 105.0, "swing differs by {d}°");
    let dt = sc.setup.output_step;
    assert_eq!(sa.switches.len(), sb.switches.len());
    for (x, y) in sa.switches.iter().zip(&sb.switches) {
        assert_eq!(x.reached, y.reached, "{} → {}", x.from, x.to);
        let (rx, ry) = (x.response_s.unwrap(), y.response_s.unwrap());
        assert!(
            (rx - ry).abs() <= (0.01 * ry).max(dt + 1e-12),
            "{} → {}: {rx} s dense, {ry} s stopping at each row",
            x.from,
            x.to
        );
    }
    let (pa, pb) = (sa.peak_pressure_mpa_g, sb.peak_pressure_mpa_g);
    assert!((pa - pb).abs() < 0.02 * pb, "peak {pa} vs {pb} MPa");
    assert!(sa.volume_residual_relative < 1e-9);
    assert!(
        a.stats.steps < b.stats.steps,
        "{} steps dense, {} stopping at each row",
        a.stats.steps,
        b.stats.steps
    );
}

#[test]
fn bdf_gives_the_dirk_methods_answer_and_is_cheaper_at_a_tight_tolerance() {
    // sim.method = "bdf" (variable order 1–5) on the reference schedule's first two
    // switches (2.4 s) with the table load against the scene's SDIRK2 at a tolerance
    // tight enough to be near converged (rtol 1e-7): at rtol 1e-6 its swing within 0.01°
    // on every row, each response within one output step, the peak pressure within
    // 0.5 %, the oil volume conserved — in fewer than half the right-hand sides (a
    // difference Jacobian counted as 16) of SDIRK2 at rtol 1e-6, whose swing error is
    // larger (measured: 1.4e-4° against 9e-5° on the first second).
    let end = "sim.t_end_s=2.4";
    let (sc, reference, sr) = simulate(&[end, "sim.rtol=1e-7"]);
    let (_, bdf, sb) = simulate(&[end, "sim.method=\"bdf\"", "sim.rtol=1e-6"]);
    let (_, sdirk, _) = simulate(&[end, "sim.rtol=1e-6"]);
    assert_eq!(sr.switches.len(), 2);
    let d = max_diff_on_common_times(&swing(&reference), &swing(&bdf));
    assert!(d < 0.01, "BDF's swing {d}° off");
    let dt = sc.setup.output_step;
    assert_eq!(sr.switches.len(), sb.switches.len());
    for (x, y) in sr.switches.iter().zip(&sb.switches) {
        let (rx, ry) = (x.response_s.unwrap(), y.response_s.unwrap());
        assert!(
            (rx - ry).abs() <= dt + 1e-12,
            "{} → {}: {ry} s with BDF, {rx} s converged",
            x.from,
            x.to
        );
    }
    let (pr, pb) = (sr.peak_pressure_mpa_g, sb.peak_pressure_mpa_g);
    assert!((pr - pb).abs() < 0.005 * pr, "peak {pb} vs {pr} MPa");
    assert!(sb.volume_residual_relative < 1e-9);
    let work = |s: &Stats| s.rhs_evals + s.jacobian_evals * 16;
    assert!(
        work(&bdf.stats) < work(&sdirk.stats) / 2,
        "BDF {:?}, SDIRK2 {:?}",
        bdf.stats,
        sdirk.stats
    );
}

#[test]
fn bdfs_swing_converges_with_its_tolerance_through_the_holds_valve_events() {
    // BDF stepping freely (the dense output) over the first second of the table
    // scene — the low → middle switch and the middle lock's hold, where the valve
    // events' forcing comes every few milliseconds — against itself at rtol 1e-9
    // (within 5e-7° of scipy Radau at 1e-9, measured). With a step growth of 10 per
    // step the method went to order 1 and 3–12 ms steps across the valve events in the
    // hold, and the swing there came out 3.7e-4° off at rtol 1e-6 and 7.4e-5° at 1e-7;
    // with the growth capped at 2 (bdf::MAX_FACTOR) 4.0e-5° and 8.5e-6°.
    let end = "sim.t_end_s=1.0";
    let method = "sim.method=\"bdf\"";
    let (_, reference, _) = simulate(&[end, method, "sim.rtol=1e-9"]);
    let reference = swing(&reference);
    let mut last = f64::INFINITY;
    for (rtol, bound) in [(1e-6, 1e-4), (1e-7, 2e-5)] {
        let (_, out, summary) = simulate(&[end, method, &format!("sim.rtol={rtol}")]);
        assert_eq!(summary.switches.len(), 1);
        let d = max_diff_on_common_times(&reference, &swing(&out));
        assert!(
            d < bound,
            "rtol {rtol}: the swing {d}° off (bound {bound}°)"
        );
        assert!(d < last, "rtol {rtol}: {d}° is no closer than {last}°");
        last = d;
    }
}

#[test]
fn esdirk3s_swing_follows_its_tolerance_and_keeps_the_check_valves_closing() {
    // ESDIRK3 (not the scene's method) over the first second of the table scene against
    // BDF at rtol 1e-9 (within 5e-7° of scipy Radau at 1e-9). Its error estimate is the
    // larger of the raw and the M⁻¹-filtered one (integrator::ErrorEstimate). Measured
    // against Radau: the filtered estimate alone gave 1.5e-3° at rtol 1e-6 and 3.1e-4°
    // at 1e-7; the raw one alone let a step at rtol 1e-3 run over the check valve's
    // closing (one closure instead of two, the swing 20° off, the switch 0.1 s early);
    // the larger: 6.4e-2°, 1.2e-4°, 1.3e-5°.
    let end = "sim.t_end_s=1.0";
    let (_, reference, closures) = simulate(&[end, "sim.method=\"bdf\"", "sim.rtol=1e-9"]);
    let reference = swing(&reference);
    let method = "sim.method=\"esdirk3\"";
    for (rtol, bound) in [(1e-3, 0.3), (1e-6, 4e-4), (1e-7, 5e-5)] {
        let (_, out, summary) = simulate(&[end, method, &format!("sim.rtol={rtol}")]);
        assert_eq!(summary.switches.len(), 1);
        assert_eq!(
            summary.check_valve_closures, closures.check_valve_closures,
            "rtol {rtol}"
        );
        let d = max_diff_on_common_times(&reference, &swing(&out));
        assert!(
            d < bound,
            "rtol {rtol}: the swing {d}° off (bound {bound}°)"
        );
    }
}

#[test]
fn the_table_cache_gives_the_lock_cycles_of_a_fresh_load_and_tells_mechanisms_apart() {
    // A study's runs share a TableCache: a run that varies only the hydraulics takes
    // the lock cycles computed before (no new entry), one that varies the mechanism
    // computes its own; each is equal to what a load without the cache gives.
    let sets = |extra: &[&str]| -> Vec<String> {
        let mut all = vec!["load.model=\"table\"".to_string()];
        all.extend(extra.iter().map(|s| s.to_string()));
        all
    };
    let cycles = |sc: &Scene| sc.table.as_ref().expect("table load").locks.clone();
    let cache = TableCache::default();
    let a = load_scene_cached(&reference(), &sets(&[]), &cache).unwrap();
    assert_eq!(cache.len(), 1);
    let supply = ["hydraulics.supply_pressure_mpa_g=0.1"];
    let b = load_scene_cached(&reference(), &sets(&supply), &cache).unwrap();
    assert_eq!(
        cache.len(),
        1,
        "the hydraulics do not change the lock cycles"
    );
    let preload = ["mechanism.retainer_preload_n=10"];
    let c = load_scene_cached(&reference(), &sets(&preload), &cache).unwrap();
    assert_eq!(cache.len(), 2, "the mechanism does");
    assert_eq!(cycles(&b), cycles(&scene(&supply)));
    assert_eq!(cycles(&c), cycles(&scene(&preload)));
    assert_eq!(cycles(&a), cycles(&b));
    assert_ne!(cycles(&a), cycles(&c));
}

/// The newest modification time of the library's sources under `dir` (the binary's
/// `src/cli` and `src/main.rs` are not in the library and do not relink it).
fn newest_source(dir: &Path) -> std::time::SystemTime {
    let mut newest = std::time::SystemTime::UNIX_EPOCH;
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.ends_with("src/cli") || p.ends_with("src/main.rs") {
            continue;
        }
        let t = if p.is_dir() {
            newest_source(&p)
        } else {
            e.metadata().and_then(|m| m.modified()).unwrap()
        };
        newest = newest.max(t);
    }
    newest
}

/// The library as a C shared object: `cargo test` builds the crate's `cdylib` beside the
/// test executable (in `deps/`, where `cargo build` would copy it one level up).
fn libvvl() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    exe.parent().unwrap_or(Path::new(".")).join("libvvl.so")
}

#[test]
fn scipy_radau_reference_agrees_with_the_simulator() {
    let Some(py) = rerun_python() else { return };
    let lib = libvvl();
    assert!(
        lib.exists(),
        "{} missing: `cargo test` builds it with the tests",
        lib.display()
    );
    // A test executable run by hand after an edit could find a stale library: refuse one
    // older than any source file.
    let built = std::fs::metadata(&lib).and_then(|m| m.modified()).unwrap();
    assert!(
        built >= newest_source(&repo().join("src")),
        "{} is older than the sources: run `cargo test --release`",
        lib.display()
    );
    let dir = crate::common::tempdir();
    let csv = dir.path().join("radau.csv");
    let sets = ["sim.t_end_s=1.3"];
    let mut cmd = std::process::Command::new(py);
    cmd.arg(repo().join("tools/radau_reference.py"))
        .arg(&lib)
        .arg(reference())
        .arg(&csv)
        .args(["--rtol", "1e-6"]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().expect("run python");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let reference: Vec<(f64, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let (a, b) = l.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    let (_, ours, _) = simulate(&sets);
    let ours = swing(&ours);
    assert_eq!(ours.len(), reference.len());
    let d = max_diff_on_common_times(&ours, &reference);
    assert!(
        d < 0.005 * 105.0,
        "max swing difference {d}° (0.5 % of the swing is 0.525°)"
    );
    eprintln!(
        "radau: {} ; max difference {d:.2e}°",
        String::from_utf8_lossy(&o.stdout).trim()
    );
}

fn single_step(from: &str, to: &str) -> bool {
    let rank = |m: &str| -> i32 {
        match m {
            "high" => 0,
            "middle" => 1,
            _ => 2,
        }
    };
    (rank(from) - rank(to)).abs() == 1
}

#[test]
fn table_load_single_steps_at_2000_rpm_and_0_2_mpa_lie_in_the_papers_window() {
    // The steps towards higher lift 0.25–0.40 s (the paper's simulation: about 0.3 s),
    // those towards lower lift, which the load helps, no slower.
    let (sc, _, s) = simulate(&[]);
    assert_eq!(sc.setup.circuit.supply_pressure_pa, 0.2e6);
    assert!((sc.setup.crank.speed - 2000.0 / 60.0 * std::f64::consts::TAU).abs() < 1e-9);
    let mut n = 0;
    for w in s.switches.iter().filter(|w| single_step(w.from, w.to)) {
        n += 1;
        let r = w.response_s.unwrap_or(f64::NAN);
        let window = if w.towards_higher_lift {
            0.25..=0.40
        } else {
            0.0..=0.40
        };
        assert!(
            w.reached && window.contains(&r),
            "{} → {}: {w:?}",
            w.from,
            w.to
        );
    }
    assert_eq!(n, 4, "the schedule has low→middle→high→middle→low");
    assert!(
        s.switches
            .iter()
            .any(|w| w.from == "low" && w.to == "high" && w.reached)
    );
}

#[test]
fn rotor_holds_during_valve_events_while_switching_towards_higher_lift() {
    // The load pushes the rotor back in the valve events of a switch towards higher lift;
    // the check valve closes and the trapped oil holds it, but for the creep the
    // reference's 52 µm clearances let through (a few degrees per event, against a
    // check valve kept half open, which lets it go further).
    let (sc, out, s) = simulate(&[]);
    let (_, _, leaky) = simulate(&["hydraulics.check_valve.closed_leak_fraction=0.5"]);
    let drive_max = 2.0 * sc.setup.circuit.rotor.k_t() * sc.setup.circuit.supply_pressure_pa;
    for (w, l) in s
        .switches
        .iter()
        .zip(&leaky.switches)
        .filter(|(w, _)| w.towards_higher_lift)
    {
        assert!(w.open_events >= 3, "{w:?}");
        assert!(
            w.max_setback_deg < 7.0,
            "{} → {}: set back {}° in one valve event",
            w.from,
            w.to,
            w.max_setback_deg
        );
        if w.from == "middle" {
            // In the high position nothing pilots the valve open: it holds, or the
            // rotor goes twice as far back.
            assert!(
                l.max_setback_deg > 1.5 * w.max_setback_deg,
                "{} → {}: {}° with the check valve, {}° with it half open",
                w.from,
                w.to,
                w.max_setback_deg,
                l.max_setback_deg
            );
        }
        // The check valve closes in every valve-open event before the response in which
        // the load pushes back harder than the supply can drive (2·K_T·p_s), off the
        // starting end stop.
        let t0 = w.t_command_s;
        let t1 = t0 + w.response_s.unwrap();
        let start_deg = out
            .samples
            .iter()
            .find(|x| x.t >= t0)
            .unwrap()
            .theta
            .to_degrees();
        let (mut pushing, mut closed) = (0, 0);
        let mut event: Vec<&vvl::coupling::Sample> = Vec::new();
        let mut finish = |ev: &mut Vec<&vvl::coupling::Sample>| {
            let against = ev.iter().any(|x| {
                x.torque_load > drive_max && (x.theta.to_degrees() - start_deg).abs() > 1.0
            });
            if against {
                pushing += 1;
                // Closed: below half open (the summary's and the events' definition).
                closed += usize::from(ev.iter().any(|x| !x.check_valve_open()));
            }
            ev.clear();
        };
        for x in out.samples.iter().filter(|x| x.t >= t0 && x.t <= t1) {
            if x.valve_open {
                event.push(x);
            } else if !event.is_empty() {
                finish(&mut event);
            }
        }
        finish(&mut event);
        assert!(
            pushing >= 3,
            "{} → {}: {pushing} events pushing back",
            w.from,
            w.to
        );
        // In the high position (B supplied, A drained) the trapped oil closes it in every
        // such event; in the middle position the pilot (A at supply) keeps it open in the
        // lighter ones.
        if w.from == "middle" {
            assert_eq!(
                closed, pushing,
                "{} → {}: the check valve closed in {closed} of {pushing} events",
                w.from, w.to
            );
        } else {
            assert!(closed >= 1, "{} → {}: never closed", w.from, w.to);
        }
    }
    assert!(s.check_valve_closures >= 10, "{}", s.check_valve_closures);
}

#[test]
fn actuator_is_stable_at_any_mechanical_step() {
    // The coupled model's interface: θ, θ' given per mechanical step, drive torque back.
    // Prescribed motion: the rotor leaves the low end stop at 2 rad/s in the high
    // position for 20 ms. Every step length from 1e-6 to 1e-3 s must be stable, and the
    // torque converges as the step shrinks (θ is frozen over a step: first order).
    use vvl::hydraulics::{Actuator, Mode};
    let sc = scene(&[]);
    let setup = &sc.setup;
    let torque_at_end = |dt: f64| {
        let mut a = Actuator::new(setup.circuit.clone(), Mode::Low, setup.integrator, 1e-6);
        a.command(Mode::High);
        let (omega, t_end) = (-2.0, 0.02);
        let n = (t_end / dt).round() as usize;
        let mut out = None;
        for k in 0..n {
            let t = k as f64 * dt;
            let theta = setup.circuit.rotor.swing.1 + omega * t;
            let o = a
                .advance(t, dt, theta, omega)
                .unwrap_or_else(|e| panic!("dt = {dt}: {e}"));
            assert!(a.state().iter().all(|v| v.is_finite()), "dt = {dt}");
            out = Some(o);
        }
        out.unwrap().drive_torque
    };
    let fine = torque_at_end(1e-6);
    for dt in [1e-5, 1e-4, 1e-3] {
        let t = torque_at_end(dt);
        let tol = if dt <= 1e-4 { 1e-3 } else { 1e-2 };
        eprintln!("dt = {dt:e}: {t} N·m (dt = 1e-6: {fine} N·m)");
        assert!(
            (t - fine).abs() <= tol * fine.abs(),
            "dt = {dt}: drive torque {t} N·m vs {fine} N·m at dt = 1e-6"
        );
    }
}

#[test]
fn optional_states_keep_the_balance_and_act_as_expected() {
    // A narrower gallery feed (the supply port behind it is a state) keeps the volume
    // balance and switches more slowly; without conduit inertance the conduit flows are
    // algebraic, with the balance kept too.
    let (_, _, base) = simulate(&["sim.t_end_s=0.7"]);
    let (sc, out, s) = simulate(&["sim.t_end_s=0.7", "hydraulics.feed_orifice_diameter_mm=2.0"]);
    let layout = vvl::hydraulics::Layout::new(&sc.setup.circuit, 2);
    assert_eq!(layout.supply_line, 11);
    assert!(
        s.volume_residual_relative < 1e-9,
        "{}",
        s.volume_residual_relative
    );
    let (r0, r1) = (
        base.switches[0].response_s.unwrap(),
        s.switches[0].response_s.unwrap(),
    );
    assert!(r1 > r0, "narrow feed: {r1} s vs {r0} s");
    assert!(
        out.samples
            .iter()
            .all(|x| x.chambers.values().all(|p| p.is_finite()))
    );

    let (sc2, _, s2) = simulate(&["sim.t_end_s=0.7", "hydraulics.conduit.inertance=false"]);
    let layout2 = vvl::hydraulics::Layout::new(&sc2.setup.circuit, 2);
    assert!(layout2.conduits.is_none());
    assert_eq!(layout2.end + 2, layout_end_with_conduits(&sc2));
    assert!(s2.volume_residual_relative < 1e-9);
    // The conduits' ~10 ms inertance delays the middle position's drain through a1 → a2
    // a little: the first switch's response moves by under 10 %.
    let (r0, r2) = (
        base.switches[0].response_s.unwrap(),
        s2.switches[0].response_s.unwrap(),
    );
    assert!(
        (r2 - r0).abs() < 0.1 * r0,
        "inertance on/off: {r0} s vs {r2} s"
    );
}

fn layout_end_with_conduits(sc: &Scene) -> usize {
    let mut p = sc.setup.circuit.clone();
    p.conduit_inertance = true;
    vvl::hydraulics::Layout::new(&p, 2).end
}

#[test]
fn drive_torque_sensitivity_matches_probe_advances() {
    // The coupled model's implicit hydraulic stiffness k = −∂T/∂θ and damping
    // c = −∂T/∂θ' (Actuator::sensitivity, one implicit Euler step) against difference
    // quotients of two advances over the step (θ + δθ, θ' + δω), on a switch towards
    // high lift with the rotor moving and then held against the closed check valve
    // (oil trapped in b: stiff).
    use vvl::hydraulics::{Actuator, Mode};
    let sc = scene(&[]);
    let setup = &sc.setup;
    let dt = 5e-5;
    let mut a = Actuator::new(setup.circuit.clone(), Mode::Low, setup.integrator, 1e-6);
    a.command(Mode::High);
    let (mut ek, mut rk, mut ec, mut rc) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..400 {
        let t = k as f64 * dt;
        // Moving at −2 rad/s for 10 ms, then pushed back at +0.05 rad/s (a load).
        let omega = if t < 0.01 { -2.0 } else { 0.05 };
        let theta = setup.circuit.rotor.swing.1 - 0.02 + omega * (t - 0.01).max(0.0);
        let probe = |dth: f64, dom: f64| {
            let mut p = a.clone();
            p.advance(t, dt, theta + dth, omega + dom)
                .unwrap()
                .drive_torque
        };
        let t0 = probe(0.0, 0.0);
        let k_probe = (t0 - probe(1e-5, 0.0)) / 1e-5;
        let c_probe = (t0 - probe(0.0, 1e-2)) / 1e-2;
        a.advance(t, dt, theta, omega).unwrap();
        let (dth, dom) = a.sensitivity(t + dt, dt, theta, omega);
        let (k_lin, c_lin) = (-dth, -dom);
        if k % 50 == 0 {
            eprintln!(
                "t {t:.4}: k {k_lin:.2} vs {k_probe:.2} N·m/rad, c {c_lin:.5} vs {c_probe:.5} N·m·s/rad"
            );
        }
        ek += (k_lin - k_probe).powi(2);
        rk += k_probe.powi(2);
        ec += (c_lin - c_probe).powi(2);
        rc += c_probe.powi(2);
    }
    let (ek, ec) = ((ek / rk).sqrt(), (ec / rc).sqrt());
    // Measured 34 % and 14 % RMS: implicit Euler against the integrator's SDIRK steps,
    // mostly at the instant the motion changes (k 2.3 against 1.7 N·m/rad). These only
    // carry the motion within a step; the coupled responses with either linearisation
    // differ by 0.25 ms, and the coupled model converges in the step
    // (mechanism::coupled_response_converges_in_the_mechanical_step).
    eprintln!("RMS relative difference: k {ek:.3}, c {ec:.3}");
    assert!(ek < 0.5 && ec < 0.25, "k {ek}, c {ec}");
}

#[test]
fn a_row_that_breaks_a_physical_law_stops_the_run_naming_the_law() {
    // The laws every output row is checked against: no chamber more than one
    // cavitation band below the vapour pressure, no swing a degree past an end stop.
    let (sc, out, _) = simulate(&["sim.t_end_s=0.05"]);
    let row = *out.samples.last().unwrap();
    assert!(
        vvl::coupling::limits(&sc.setup, &row).is_none(),
        "the reference row is lawful"
    );
    let fluid = &sc.setup.circuit.fluid;
    let vapour_g = fluid.vapour_pressure_pa - fluid.p_atm_pa;
    let band = sc.setup.circuit.cavitation_band_pa;
    let mut under = row;
    under.chambers[Chamber::B2] = vapour_g - 0.9 * band;
    assert!(
        vvl::coupling::limits(&sc.setup, &under).is_none(),
        "inside the band"
    );
    under.chambers[Chamber::B2] = vapour_g - 1.1 * band;
    let d = vvl::coupling::limits(&sc.setup, &under).expect("below the vapour pressure");
    assert_eq!(d.location, "chamber b2", "{d:?}");
    assert!(d.detail.contains("vapour pressure"), "{d:?}");
    let mut past = row;
    past.theta = sc.setup.rotor.swing.1 + 1.01 * vvl::coupling::SWING_STOP_ALLOWANCE_RAD;
    let d = vvl::coupling::limits(&sc.setup, &past).expect("past the stop");
    assert!(
        d.quantity == "swing angle" && d.detail.contains("end stops"),
        "{d:?}"
    );
    // In a run: end stops far too soft to hold the rotor (1 N·m/rad) — a stop, not a
    // "completed" run with the swing beyond 105°.
    let (_, out, s) = simulate(&[
        "hydraulics.rotor.stop_stiffness_nm_per_rad=1",
        "sim.t_end_s=0.5",
    ]);
    assert_eq!(s.status, "diverged");
    let d = out.divergence.unwrap();
    assert!(d.detail.contains("end stops"), "{d:?}");
}

#[test]
fn a_command_to_where_the_swing_already_is_has_no_response_time() {
    // The initial mode commanded again: reached, nothing had to move, no response time
    // (never a response of 0 s or less than one output step).
    let (sc, _, s) = simulate(&[
        "control.initial_mode=\"middle\"",
        "control.schedule=[{\"t_s\":0.01,\"mode\":\"middle\"},{\"t_s\":0.02,\"mode\":\"low\"}]",
        "sim.t_end_s=0.6",
    ]);
    let w = &s.switches[0];
    assert!(
        w.reached && w.at_target_when_commanded && w.response_s.is_none(),
        "{w:?}"
    );
    let w = &s.switches[1];
    assert!(!w.at_target_when_commanded);
    let r = w.response_s.expect("middle → low arrives");
    assert!(r >= sc.setup.output_step, "{r}");
}

mod schedule_times {
    use proptest::prelude::*;
    use std::sync::OnceLock;
    use vvl::coupling::{Command, run, snap_command};
    use vvl::hydraulics::Mode;
    use vvl::scene::Scene;

    fn base() -> &'static Scene {
        static SCENE: OnceLock<Scene> = OnceLock::new();
        SCENE.get_or_init(|| super::scene(&["sim.t_end_s=0.4", "sim.output_step_s=0.001"]))
    }

    /// A time `ulps` units in the last place from the output-grid point nearest `k` ms
    /// (or anywhere).
    fn time(k: u32, ulps: i32, free: f64, near: bool, dt: f64) -> f64 {
        if near {
            let mut t = (k as f64 * 1e-3 / dt).round() * dt;
            for _ in 0..ulps.unsigned_abs() {
                t = if ulps > 0 { t.next_up() } else { t.next_down() };
            }
            t.max(0.0)
        } else {
            free
        }
    }

    #[test]
    fn snapping_moves_only_rounding_errors_onto_the_grid() {
        let dt = 1e-3;
        assert_eq!(snap_command(1.2f64.next_up(), dt, 10.0), 1200.0 * dt);
        assert_eq!(snap_command(1.2f64.next_down(), dt, 10.0), 1200.0 * dt);
        assert_eq!(snap_command(0.1 + 0.2, dt, 10.0), 300.0 * dt);
        assert_eq!(snap_command(1.2005, dt, 10.0), 1.2005);
        assert_eq!(snap_command(1.2 + 1e-8, dt, 10.0), 1.2 + 1e-8);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Random schedules — times anywhere, and a few ulps either side of output-grid
        /// points — never make the integrator fail, and every command acts.
        #[test]
        fn random_schedules_never_fail_the_integrator(
            cmds in prop::collection::vec(
                (0u32..400, -4i32..=4, 0.0..0.4f64, any::<bool>(), 0usize..3),
                1..6,
            ),
            step in 0usize..3,
        ) {
            let sc = base();
            let mut setup = sc.setup.clone();
            // Output steps down to 2e-5 s, where one ulp of a time is a larger part of
            // the step.
            let dt = [1e-3, 1e-4, 2e-5][step];
            setup.output_step = dt;
            let mut schedule: Vec<Command> = cmds
                .iter()
                .map(|&(k, u, f, near, m)| Command {
                    t_s: time(k, u, f, near, dt),
                    mode: [Mode::Low, Mode::Middle, Mode::High][m],
                })
                .collect();
            schedule.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
            setup.schedule = schedule;
            let out = run(&setup, sc.table.as_ref().unwrap(), &mut |_| true);
            prop_assert!(out.divergence.is_none(), "{:?} with {:?}", out.divergence, setup.schedule);
            let commands = out.events.iter().filter(|e| e.kind.name() == "mode_command").count();
            prop_assert_eq!(commands, setup.schedule.len());
            prop_assert!((out.samples.last().unwrap().t - setup.t_end).abs() < 1e-12);
        }
    }
}
