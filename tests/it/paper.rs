//! The reference design against what the paper reports: the delivered
//! torque, the single steps at 0.2 and 0.1 MPa with the contact load, the hold through
//! valve events once locked, the table model against the contact model, the signs of
//! the predicted trends, the spring margin and the valve train's contact up to 6000 rpm,
//! the calibration and the ±20 % sensitivity table reproduced from a clean checkout.

use std::sync::OnceLock;

use vvl::calibrate::{TARGET_TORQUE_NM, TORQUE_PRESSURE_MPA, stalled_torque};
use vvl::coupling::{RunOutput, Summary};
use vvl::predict::{AXIS_PRESSURES_MPA, Point};
use vvl::run::{run_scene, summarise_scene};
use vvl::scene::{Scene, load_scene};

use crate::common::{repo, vvl};

fn reference(sets: &[String]) -> Scene {
    load_scene(&repo().join("scenes/reference.json"), sets).unwrap()
}

fn run(sets: &[String]) -> (Scene, RunOutput, Summary) {
    let sc = reference(sets);
    let out = run_scene(&sc, &mut |_| true).unwrap();
    let s = summarise_scene(&sc, &out);
    (sc, out, s)
}

/// The reference schedule (low → middle → high → middle → low → high, 1.2 s apart) with
/// both load models at 0.2 and 0.1 MPa, run once, in parallel.
fn reference_runs() -> &'static Vec<(f64, &'static str, Summary)> {
    static RUNS: OnceLock<Vec<(f64, &'static str, Summary)>> = OnceLock::new();
    RUNS.get_or_init(|| {
        let cases: Vec<(f64, &'static str)> = [0.2, 0.1]
            .into_iter()
            .flat_map(|p| [(p, "contact"), (p, "table")])
            .collect();
        std::thread::scope(|s| {
            let handles: Vec<_> = cases
                .iter()
                .map(|&(p, model)| {
                    s.spawn(move || {
                        let (_, out, summary) = run(&[
                            format!("hydraulics.supply_pressure_mpa_g={p}"),
                            format!("load.model=\"{model}\""),
                        ]);
                        assert!(
                            out.divergence.is_none(),
                            "{p} MPa {model}: {:?}",
                            out.divergence
                        );
                        (p, model, summary)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    })
}

fn single_step(from: &str, to: &str) -> bool {
    let rank = |m: &str| match m {
        "high" => 0i32,
        "middle" => 1,
        _ => 2,
    };
    (rank(from) - rank(to)).abs() == 1
}

#[test]
fn the_stalled_rotor_delivers_the_papers_torque_at_0_1_mpa() {
    let sc = reference(&[format!(
        "hydraulics.supply_pressure_mpa_g={TORQUE_PRESSURE_MPA}"
    )]);
    let st = stalled_torque(&sc).unwrap();
    eprintln!("{st:?}");
    assert!(
        (st.mean_nm - TARGET_TORQUE_NM).abs() <= 0.04 * TARGET_TORQUE_NM,
        "{} N·m delivered, the paper's {TARGET_TORQUE_NM} N·m",
        st.mean_nm
    );
    // Below the ideal K_T·Δp: the leakage through the restrictions takes it, and the
    // check valve's cracking pressure more with oil to B.
    assert!(st.to_a_nm < 0.99 * st.ideal_nm && st.to_b_nm < st.to_a_nm);
    // Leakage is a significant share of the flow at 0.1 MPa (the paper's point).
    assert!(st.leakage_share_percent > 5.0, "{st:?}");
}

#[test]
fn every_single_step_reaches_its_lock_in_the_papers_windows() {
    // Towards higher lift (against the load) 0.25–0.40 s at 0.2 MPa and 0.4–0.7 s at
    // 0.1 MPa; towards lower lift (the load helps) no slower.
    for (p, model, s) in reference_runs().iter().filter(|r| r.1 == "contact") {
        let window = if *p == 0.2 { 0.25..=0.40 } else { 0.4..=0.7 };
        for w in s.switches.iter().filter(|w| single_step(w.from, w.to)) {
            let r = w.response_s.unwrap_or(f64::NAN);
            eprintln!("{p} MPa {model}: {} → {} {r:.3} s", w.from, w.to);
            assert!(w.reached, "{p} MPa: {} → {} not reached", w.from, w.to);
            if w.towards_higher_lift {
                assert!(window.contains(&r), "{p} MPa: {} → {}: {r} s", w.from, w.to);
            } else {
                assert!(r <= *window.end(), "{p} MPa: {} → {}: {r} s", w.from, w.to);
            }
        }
    }
}

#[test]
fn the_lift_holds_through_every_valve_event_once_locked_at_0_2_and_0_1_mpa() {
    // Every valve event with the swing at its lock holds the lock's lift level; the cam
    // lies flush with the foot inside from the first event after the response on (the
    // vane may stop at the edge of port C's dead band and be pulled flush by the lock in
    // that event).
    for (p, _, s) in reference_runs().iter().filter(|r| r.1 == "contact") {
        let m = s.mechanism.as_ref().unwrap();
        assert_eq!(m.valve_separations, 0, "{p} MPa");
        // The three levels are clearly different and near the design's 6 / 3.5 / 1.5 mm.
        for (level, want) in [m.levels_mm.high, m.levels_mm.middle, m.levels_mm.low]
            .iter()
            .zip([6.0, 3.5, 1.5])
        {
            assert!(
                (level - want).abs() < 0.1,
                "level {level} mm, design {want} mm"
            );
        }
        let mut at_lock = 0;
        for (i, w) in s.switches.iter().enumerate() {
            let reached = w.t_command_s + w.response_s.unwrap();
            let end = s
                .switches
                .get(i + 1)
                .map_or(f64::INFINITY, |n| n.t_command_s);
            let window: Vec<_> = m
                .valve_events
                .iter()
                .filter(|e| e.at_lock && e.t_open_s > reached && e.t_open_s < end)
                .collect();
            for (k, e) in window.iter().enumerate() {
                at_lock += 1;
                assert!(
                    e.lift_error_percent.abs() <= 2.0 && (k == 0 || e.locked_throughout),
                    "{p} MPa, {} at {:.3} s: peak {:.3} mm vs level {:.3} mm, locked {}",
                    e.mode,
                    e.t_open_s,
                    e.peak_lift_mm,
                    e.level_mm,
                    e.locked_throughout
                );
                if k > 0 {
                    let margin = e.min_lock_margin_mm.unwrap();
                    assert!(
                        margin > 0.9,
                        "{p} MPa, {} at {:.3} s: margin {margin} mm",
                        e.mode,
                        e.t_open_s
                    );
                }
            }
            // The measured lift held at the end of the window is the level of the lock.
            let level = match w.to {
                "high" => m.levels_mm.high,
                "middle" => m.levels_mm.middle,
                _ => m.levels_mm.low,
            };
            let held = w.lift_held_mm.unwrap();
            assert!(
                (held - level).abs() < 0.02 * level,
                "{p} MPa, {}: {held} mm",
                w.to
            );
        }
        assert!(at_lock >= 40, "{p} MPa: {at_lock} events at a lock");
    }
}

#[test]
fn the_table_model_is_within_10_percent_of_the_contact_model() {
    let runs = reference_runs();
    for p in [0.2, 0.1] {
        let get = |m: &str| &runs.iter().find(|r| r.0 == p && r.1 == m).unwrap().2;
        let (c, t) = (get("contact"), get("table"));
        for (wc, wt) in c.switches.iter().zip(&t.switches) {
            let (rc, rt) = (wc.response_s.unwrap(), wt.response_s.unwrap());
            eprintln!(
                "{p} MPa {} → {}: contact {rc:.3} s, table {rt:.3} s",
                wc.from, wc.to
            );
            assert!(
                (rt - rc).abs() <= 0.10 * rc,
                "{p} MPa {} → {}: table {rt} s vs contact {rc} s",
                wc.from,
                wc.to
            );
        }
    }
}

/// The responses of `switch` along `axis` at `supply` (MPa; NaN for the pressure axis),
/// in value order; a step not reached counts as infinitely slow.
fn along(points: &[Point], axis: &str, supply: f64, switch: &str) -> Vec<(f64, f64)> {
    points
        .iter()
        .filter(|p| p.axis == axis && (supply.is_nan() || p.supply_mpa == supply))
        .map(|p| (p.value, p.outcome.response(switch).unwrap_or(f64::INFINITY)))
        .collect()
}

/// Whether the responses do not fall (`rising`) or do not rise along the values, to
/// `tol` seconds.
fn monotonic(r: &[(f64, f64)], rising: bool, tol: f64) -> bool {
    r.windows(2).all(|w| {
        let (a, b) = (w[0].1, w[1].1);
        if a.is_infinite() && b.is_infinite() {
            return true;
        }
        if rising { b >= a - tol } else { b <= a + tol }
    })
}

const HIGHER: [&str; 2] = ["low → middle", "middle → high"];
const LOWER: [&str; 2] = ["high → middle", "middle → low"];

#[test]
fn the_predictions_rerun_to_the_committed_table_and_their_trends_have_the_sign_physics_gives() {
    let path = repo().join("scenes/reference.json");
    let points = vvl::predict::predict(&path, &[], 2, &|_, _| {}).unwrap();
    let got = vvl::predict::markdown(&points);
    let want = std::fs::read_to_string(repo().join("scenes/predictions.md")).unwrap();
    assert_eq!(
        got, want,
        "the predictions changed: review, rerun `vvl predict scenes/reference.json --out scenes/predictions.md --csv predictions.csv` and `tools/plot_predictions.py predictions.csv scenes/predictions.png`"
    );
    // Slower with lower supply pressure: every single step.
    for sw in HIGHER.iter().chain(&LOWER) {
        let r = along(&points, "supply_pressure", f64::NAN, sw);
        assert!(monotonic(&r, false, 0.0), "{sw} against pressure: {r:?}");
    }
    for p in AXIS_PRESSURES_MPA {
        for sw in HIGHER {
            // Slower with wider clearance: leakage takes flow from the drive and lets the
            // trapped side creep back in each valve event (the steps the load opposes).
            let r = along(&points, "clearance", p, sw);
            assert!(
                monotonic(&r, true, 0.0),
                "{sw} at {p} MPa against clearance: {r:?}"
            );
            // Slower with faster engine: more valve events per second, each with its
            // setback.
            let r = along(&points, "engine_speed", p, sw);
            assert!(
                monotonic(&r, true, 0.0),
                "{sw} at {p} MPa against speed: {r:?}"
            );
            // Not monotonic in temperature, and explained: slower with colder oil up to
            // 60 °C (viscous losses in the lines and orifices), slower again with hotter
            // oil (thinner oil leaks more through the clearances).
            let r = along(&points, "oil_temperature", p, sw);
            let cold: Vec<_> = r.iter().copied().filter(|x| x.0 <= 60.0).collect();
            assert!(
                monotonic(&cold, false, 0.0),
                "{sw} at {p} MPa, 20-60 °C: {r:?}"
            );
            let at = |t: f64| r.iter().find(|x| x.0 == t).map_or(f64::NAN, |x| x.1);
            assert!(
                at(120.0) > at(60.0),
                "{sw} at {p} MPa: hot oil leaks more: {r:?}"
            );
            // Friction holds the rotor against the load's setback in the valve events:
            // the step that ends at high lift gets faster with μ.
        }
        let r = along(&points, "friction", p, "middle → high");
        assert!(
            monotonic(&r, false, 0.002),
            "middle → high at {p} MPa against μ: {r:?}"
        );
        // ... and the load-assisted step from high lift, which friction only brakes, gets
        // slower.
        let r = along(&points, "friction", p, "high → middle");
        assert!(
            monotonic(&r, true, 0.0),
            "high → middle at {p} MPa against μ: {r:?}"
        );
    }
}

#[test]
fn the_valve_train_keeps_contact_and_every_lock_holds_from_1000_to_6000_rpm() {
    // The springs are sized by the spring-margin rule at 6000 rpm…
    let sc = reference(&[]);
    let w = 6000.0 / 60.0 * std::f64::consts::TAU;
    for th in sc.setup.targets {
        let h = sc.check.map.query(sc.check.params.shift - th).h;
        let m = vvl::mechanism::spring_margin(&sc.mechanism, h, w).unwrap();
        assert!(
            m.min() >= vvl::mechanism::DESIGN_SPRING_MARGIN,
            "lock at {:.1}°: {m:?}",
            th.to_degrees()
        );
    }
    // …and the contact model keeps contact at every speed up to it, every lock level
    // held (all three locks visited: low → middle → high).
    let speeds = [1000.0, 2000.0, 4000.0, 6000.0];
    std::thread::scope(|s| {
        let h: Vec<_> = speeds
            .iter()
            .map(|&rpm| {
                s.spawn(move || {
                    let mut sets = vvl::calibrate::schedule_sets();
                    sets.push(format!("engine.crank_speed_rpm={rpm}"));
                    let (_, out, s) = run(&sets);
                    (rpm, out.divergence.is_none(), s)
                })
            })
            .collect();
        for h in h {
            let (rpm, ok, s) = h.join().unwrap();
            assert!(ok, "{rpm} rpm diverged");
            let m = s.mechanism.as_ref().unwrap();
            assert_eq!(m.valve_separations, 0, "{rpm} rpm");
            for w in &s.switches {
                assert!(w.reached, "{rpm} rpm: {} → {}", w.from, w.to);
            }
            for e in m.valve_events.iter().filter(|e| e.at_lock) {
                assert!(
                    e.lift_error_percent.abs() <= 2.0,
                    "{rpm} rpm, {} at {:.3} s: {:.3} mm vs {:.3} mm",
                    e.mode,
                    e.t_open_s,
                    e.peak_lift_mm,
                    e.level_mm
                );
            }
        }
    });
}

#[test]
fn beyond_its_speed_the_valve_floats_and_the_run_says_so() {
    // At 9000 rpm the springs no longer hold the valve train: separations are reported.
    let (_, out, s) = run(&[
        "engine.crank_speed_rpm=9000".into(),
        "sim.t_end_s=0.3".into(),
        "control.schedule=[]".into(),
        "control.initial_mode=\"high\"".into(),
    ]);
    let m = s.mechanism.as_ref().unwrap();
    assert!(m.valve_separations > 0, "{:?}", out.divergence);
    assert!(
        out.events
            .iter()
            .any(|e| e.kind.name() == "valve_separation_start")
    );
    // Where the float leads to a stop (here the trapped oil's pressure at 11 000 rpm,
    // over a 1 MPa limit), the diagnosis names the float as the cause.
    let (_, out, _) = run(&[
        "engine.crank_speed_rpm=11000".into(),
        "sim.t_end_s=0.2".into(),
        "sim.max_pressure_mpa=1.0".into(),
    ]);
    let d = out.divergence.expect("the float stops the run");
    assert!(d.quantity.contains("pressure"), "{d:?}");
    assert!(d.detail.contains("valve float"), "{d:?}");
}

#[test]
fn the_calibration_reruns_to_the_committed_table() {
    let dir = crate::common::tempdir();
    let table = dir.path().join("calibration.md");
    let r = vvl([
        "calibrate",
        "scenes/reference.json",
        "--check",
        "--out",
        table.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}{}", r.stdout, r.stderr);
    let got = std::fs::read_to_string(&table).unwrap();
    let want = std::fs::read_to_string(repo().join("scenes/calibration.md")).unwrap();
    assert_eq!(
        got, want,
        "the calibration changed: review and rerun `vvl calibrate scenes/reference.json --out scenes/calibration.md`"
    );
}

#[test]
fn no_assumed_parameter_within_20_percent_stops_a_single_step() {
    // The one-at-a-time table of every assumed parameter × (1 ± 0.2) at 0.1 and 0.2 MPa
    // (table load): every single step reaches its lock at every neighbour, and the table
    // is the committed one.
    let dir = crate::common::tempdir();
    let table = dir.path().join("sensitivity.md");
    let r = vvl([
        "sensitivity",
        "scenes/reference.json",
        "--set",
        "load.model=\"table\"",
        "--out",
        table.to_str().unwrap(),
    ]);
    assert_eq!(
        r.code, 0,
        "a neighbour loses a single step: {}{}",
        r.stdout, r.stderr
    );
    let got = std::fs::read_to_string(&table).unwrap();
    // Four neighbours are designs that cannot be built, refused as such: port C's
    // 2.89 mm bore at 8.4 mm would break into the hub (r 7 mm) and at 12.6 mm out of the
    // housing (r 14 mm); 20 % wider shoes or vanes leave less than the 105° swing.
    let invalid: Vec<&str> = got.lines().filter(|l| l.contains("invalid")).collect();
    assert_eq!(invalid.len(), 8, "{invalid:#?}");
    for l in &invalid {
        let geometry = (l.starts_with("| hydraulics.port_c.radius_mm |")
            && l.contains("must lie on the vane face"))
            || ((l.starts_with("| hydraulics.rotor.shoe_width_mm | 1.2 |")
                || l.starts_with("| hydraulics.rotor.vane_width_mm | 1.2 |"))
                && l.contains("does not fit the rotor"));
        assert!(geometry, "a neighbour refused for another reason: {l}");
    }
    let want = std::fs::read_to_string(repo().join("scenes/sensitivity.md")).unwrap();
    assert_eq!(
        got, want,
        "the sensitivity table changed: review and rerun `vvl sensitivity scenes/reference.json --set 'load.model=\"table\"' --out scenes/sensitivity.md`"
    );
}
