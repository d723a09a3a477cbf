//! `vvl run`: the summary keys other people's scripts read, the CSV, overrides, bad
//! input, determinism, divergence with complete outputs, the recording.

use std::process::Command;

use crate::common::{
    Run, repo, rerun_python, rrd_read, rrd_verify, scalar_series, tempdir, vvl, write,
};

const SCENE: &str = "scenes/reference.json";

/// `vvl run` on the reference scene with the table load (the contact load's CLI paths
/// have their own tests below and in `mechanism.rs`), which keeps these tests fast.
fn run_args(extra: &[&str]) -> Run {
    let mut a = vec!["run", SCENE, "--quiet", "--set", "load.model=\"table\""];
    a.extend_from_slice(extra);
    vvl(a)
}

#[test]
fn summary_json_has_the_documented_keys() {
    let r = run_args(&["--json", "--set", "sim.t_end_s=1.4"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    for k in [
        "switches",
        "peak_pressure_mpa_g",
        "peak_chamber_pressures_mpa_g",
        "min_pressure_mpa_g",
        "cavitation_s",
        "check_valve_closures",
        "integrator",
    ] {
        assert!(s.get(k).is_some(), "missing top-level key {k}");
    }
    let sw = s["switches"].as_array().unwrap();
    assert_eq!(sw.len(), 2, "commands at 0.1 and 1.3 s");
    for w in sw {
        for k in ["from", "to", "t_command_s", "response_s", "reached"] {
            assert!(w.get(k).is_some(), "switch without {k}: {w}");
        }
    }
    assert_eq!(sw[0]["from"], "low");
    assert_eq!(sw[0]["to"], "middle");
    assert_eq!(sw[0]["reached"], true);
    // The second switch (at 1.3 s) has no time left: not reached, response null.
    assert_eq!(sw[1]["reached"], false);
    assert!(sw[1]["response_s"].is_null());
    assert!(s["integrator"]["steps"].as_u64().unwrap() > 100);
    // The table load's step bound: half the shortest valve event, the low lift's 160° of
    // crank at 2000 rpm (13.35 ms).
    let max_step = s["integrator"]["max_step_s"].as_f64().unwrap();
    assert!((max_step - 6.675e-3).abs() < 1e-6, "{max_step}");
    assert_eq!(s["status"], "completed");
}

#[test]
fn a_switch_not_reached_fails_the_verdict_and_exits_1_under_require_reached() {
    // The second command 0.1 s after the first: low → middle (0.32 s) cannot finish.
    let sets = [
        "--set",
        "sim.t_end_s=1.0",
        "--set",
        "control.schedule.1.t_s=0.2",
        "--set",
        "control.schedule.2.t_s=1.1",
    ];
    let mut args = vec!["--json"];
    args.extend_from_slice(&sets);
    let r = run_args(&args);
    assert_eq!(r.code, 0, "without --require-reached: {}", r.stderr);
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let v = &s["verdict"];
    assert_eq!(v["pass"], false, "{v}");
    assert_eq!(v["switches"], 2);
    assert_eq!(v["reached"], 1);
    assert_eq!(
        v["not_reached"],
        serde_json::json!([{"from": "low", "to": "middle", "t_command_s": 0.1}])
    );
    assert!(v["text"].as_str().unwrap().starts_with("FAIL"), "{v}");
    assert_eq!(s["switches"][0]["reached"], false);
    assert_eq!(s["switches"][1]["reached"], true);
    let w = &s["switches"][1];
    assert!(w["valve_closed_windows"].as_u64().unwrap() >= 1, "{w}");
    assert!(w["finished_with_valve_closed"].is_boolean(), "{w}");
    let mut args = vec!["--require-reached"];
    args.extend_from_slice(&sets);
    let r = run_args(&args);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stdout.contains("verdict: FAIL") && r.stdout.contains("low→middle at 0.1 s"),
        "{}",
        r.stdout
    );
    // The reference schedule passes, and the text and JSON say the same.
    let r = run_args(&["--require-reached", "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(s["verdict"]["pass"], true);
    assert_eq!(s["verdict"]["reached"], 5);
    let text = run_args(&["--require-reached"]);
    assert!(
        text.stdout.contains(&format!(
            "verdict: {}",
            s["verdict"]["text"].as_str().unwrap()
        )),
        "{}",
        text.stdout
    );
}

#[test]
fn csv_has_the_columns_and_one_row_per_output_step() {
    let dir = tempdir();
    let csv = dir.path().join("run.csv");
    let r = run_args(&["--csv", csv.to_str().unwrap(), "--set", "sim.t_end_s=0.15"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "t_s",
        "swing_deg",
        "valve_lift_mm",
        "crank_deg",
        "cycle",
        "retainer_mm",
        "p_a1_mpa_g",
        "p_a2_mpa_g",
        "p_b1_mpa_g",
        "p_b2_mpa_g",
        "torque_drive_nm",
        "torque_load_nm",
        "mode",
    ] {
        assert!(header.contains(&c), "missing column {c}: {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 601, "0 … 0.15 s every 0.25 ms");
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let t_last: f64 = rows.last().unwrap()[0].parse().unwrap();
    assert!((t_last - 0.15).abs() < 1e-12);
    let mode = header.iter().position(|&c| c == "mode").unwrap();
    assert_eq!(rows[0][mode], "low");
    assert_eq!(rows.last().unwrap()[mode], "middle");
    // The crank angle stays within its 720° cycle; the cycle counter counts on.
    let (crank, cycle) = (
        header.iter().position(|&c| c == "crank_deg").unwrap(),
        header.iter().position(|&c| c == "cycle").unwrap(),
    );
    let mut cycles = std::collections::BTreeSet::new();
    for r in &rows {
        let phi: f64 = r[crank].parse().unwrap();
        assert!((0.0..720.0).contains(&phi), "crank {phi}°");
        let t: f64 = r[0].parse().unwrap();
        let k: i64 = r[cycle].parse().unwrap();
        // 2000 rpm: 12 000 °/s of crank.
        assert!(
            (k as f64 * 720.0 + phi - 12_000.0 * t).abs() < 1e-6,
            "{t} s: cycle {k}, {phi}°"
        );
        cycles.insert(k);
    }
    assert_eq!(cycles.len(), 3, "0.15 s at 2000 rpm: 2.5 cycles");
}

#[test]
fn the_same_scene_gives_identical_bytes() {
    let dir = tempdir();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let (ja, jb) = (dir.path().join("a.json"), dir.path().join("b.json"));
    for (c, j) in [(&a, &ja), (&b, &jb)] {
        let r = run_args(&[
            "--csv",
            c.to_str().unwrap(),
            "--out",
            j.to_str().unwrap(),
            "--set",
            "sim.t_end_s=0.4",
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(std::fs::read(&ja).unwrap(), std::fs::read(&jb).unwrap());
}

#[test]
fn set_overrides_change_the_run() {
    let get = |extra: &[&str]| {
        let mut a = vec!["--json", "--set", "sim.t_end_s=0.6"];
        a.extend_from_slice(extra);
        let r = run_args(&a);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        s["switches"][0]["response_s"].as_f64().unwrap()
    };
    let base = get(&[]);
    let strong = get(&["--set", "hydraulics.supply_pressure_mpa_g=0.3"]);
    assert!(
        strong < base,
        "0.3 MPa ({strong} s) must switch faster than 0.2 MPa ({base} s)"
    );
    // Several overrides, an array index.
    let late = get(&[
        "--set",
        "control.schedule.0.t_s=0.15",
        "--set",
        "control.schedule.0.mode=\"middle\"",
    ]);
    assert!((late - base).abs() < 0.08, "{late} vs {base}");
}

fn bad(extra: &[&str], expect: &[&str]) {
    let r = run_args(extra);
    assert_eq!(r.code, 2, "expected exit 2 for {extra:?}: {}", r.stderr);
    for e in expect {
        assert!(
            r.stderr.contains(e),
            "{extra:?}: `{e}` not in: {}",
            r.stderr
        );
    }
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
}

#[test]
fn bad_overrides_name_the_key() {
    bad(
        &["--set", "hydraulics.supply_pressure_psi=1"],
        &["hydraulics", "supply_pressure_psi"],
    );
    bad(
        &["--set", "hydraulics.nope.deeper=1"],
        &["hydraulics.nope", "no such key"],
    );
    bad(
        &["--set", "engine.crank_speed_rpm=\"fast\""],
        &["engine.crank_speed_rpm"],
    );
    bad(&["--set", "sim.t_end_s=NaN"], &["sim.t_end_s"]);
    bad(
        &["--set", "hydraulics.clearance_axial_um=-5"],
        &["hydraulics.clearance_axial_um", "must be > 0"],
    );
    bad(
        &["--set", "hydraulics.rotor.inner_radius_mm=20"],
        &["hydraulics.rotor", "inner_radius_mm"],
    );
    bad(
        &["--set", "control.schedule.7.t_s=1"],
        &["control.schedule.7", "past the end"],
    );
    bad(
        &["--set", "control.schedule.1.mode=\"sideways\""],
        &["control.schedule[1].mode"],
    );
    bad(
        &["--set", "control.schedule.1.t_s=0.05"],
        &["control.schedule[1].t_s", "time order"],
    );
    bad(&["--set", "noequals"], &["dotted.key=value"]);
    bad(
        &["--set", "load.model=\"springs\""],
        &["load.model", "springs"],
    );
}

#[test]
fn bad_scene_files_name_the_file_and_place() {
    let dir = tempdir();
    let text = std::fs::read_to_string(repo().join(SCENE)).unwrap();
    // The copy lives elsewhere: its profile paths become absolute.
    let profiles = format!("{}/", repo().join("profiles").to_str().unwrap());
    let text = text.replace("../profiles/", &profiles);
    let profile = repo().join("profiles/mechanism_sprag.json");
    let cases = [
        (
            "truncated.json",
            text[..text.len() / 2].to_string(),
            vec!["truncated.json", "line"],
        ),
        (
            "unknown.json",
            text.replace("\"tank_pressure_mpa_g\"", "\"tank_pressure_bar\""),
            vec!["unknown.json", "hydraulics", "tank_pressure_bar"],
        ),
        (
            "missing.json",
            text.replace("\"oil_temperature_c\": 90.0,", ""),
            vec!["missing.json", "oil_temperature_c"],
        ),
        (
            "assume.json",
            text.replace(
                "\"hydraulics.oil_temperature_c\":",
                "\"hydraulics.oil_temp\":",
            ),
            vec![
                "assume.json",
                "assumptions.hydraulics.oil_temp",
                "not in the scene",
            ],
        ),
        (
            "profile.json",
            text.replace(profile.to_str().unwrap(), "/nonexistent/sprag.json"),
            vec!["/nonexistent/sprag.json", "cannot read"],
        ),
    ];
    for (name, body, expect) in cases {
        let p = write(dir.path(), name, &body);
        let r = vvl(["run", p.to_str().unwrap(), "--quiet"]);
        assert_eq!(r.code, 2, "{name}: {}", r.stderr);
        for e in expect {
            assert!(r.stderr.contains(e), "{name}: `{e}` not in: {}", r.stderr);
        }
    }
    let r = vvl(["run", "/nonexistent/scene.json"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("/nonexistent/scene.json"));
}

#[test]
fn a_runaway_stops_with_a_diagnosis_and_complete_outputs() {
    let dir = tempdir();
    let (csv, json) = (dir.path().join("d.csv"), dir.path().join("d.json"));
    let r = run_args(&[
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
        "--set",
        "sim.max_pressure_mpa=0.3",
    ]);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("pressure") && r.stderr.contains("chamber b"),
        "{}",
        r.stderr
    );
    let t = diverged_outputs(&json, &csv);
    assert!(t > 0.1 && t < 3.6, "{t}");
}

/// A diverged run's outputs: the summary says so and gives the time, and the CSV's last
/// row is at that time and complete. Returns the time (s).
fn diverged_outputs(json: &std::path::Path, csv: &std::path::Path) -> f64 {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert_eq!(s["status"], "diverged");
    let t = s["diagnosis"]["t_s"].as_f64().unwrap();
    let text = std::fs::read_to_string(csv).unwrap();
    let last = text.lines().last().unwrap();
    let t_last: f64 = last.split(',').next().unwrap().parse().unwrap();
    assert!(
        (t_last - t).abs() < 1e-9,
        "the CSV runs up to the divergence: {t_last} vs {t}"
    );
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let cells: Vec<&str> = last.split(',').collect();
    assert_eq!(cells.len(), header.len(), "the last row is complete");
    let mode = cells[header.iter().position(|&h| h == "mode").unwrap()];
    assert!(["middle", "high", "low"].contains(&mode), "{mode}");
    t
}

#[test]
fn run_help_lists_the_options() {
    let r = vvl(["run", "--help"]);
    assert_eq!(r.code, 0);
    for f in ["--set", "--json", "--csv", "--rrd", "--quiet", "--out"] {
        assert!(r.stdout.contains(f), "{f} missing from --help");
    }
}

#[test]
fn run_recording_reads_back_and_matches_the_csv() {
    let Some(py) = rerun_python() else { return };
    let dir = tempdir();
    let (rrd, csv) = (dir.path().join("run.rrd"), dir.path().join("run.csv"));
    let r = run_args(&[
        "--rrd",
        rrd.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--set",
        "sim.t_end_s=0.2",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    rrd_verify(&py, &rrd);
    let dump = rrd_read(
        &py,
        &rrd,
        &[
            "plots/valve_lift_mm",
            "plots/swing_deg",
            "contacts/retainer_sprag/force",
        ],
    );
    let ents = dump["entities"].as_object().unwrap();
    for p in [
        "mechanism/sprag_cam/outline",
        "mechanism/sprag_cam",
        "mechanism/retainer/face",
        "contacts/retainer_sprag/points",
        "self_lock/patch",
        "self_lock/foot",
        "self_lock/locked",
        "self_lock/margin_mm",
        "plots/valve_lift_mm",
        "plots/retainer_mm",
        "plots/swing_deg",
        "plots/pressure_mpa_g/a1",
        "plots/pressure_mpa_g/a2",
        "plots/pressure_mpa_g/b1",
        "plots/pressure_mpa_g/b2",
        "plots/torque_nm/drive",
        "plots/torque_nm/load_geometric",
        "plots/flow_lpm/A",
        "plots/flow_lpm/B",
        "plots/flow_lpm/C",
        "plots/flow_lpm/leak",
        "plots/valve_spool",
        "events",
    ] {
        assert!(ents.contains_key(p), "missing {p}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|&c| c == "valve_lift_mm").unwrap();
    let lift: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert_eq!(
        ents["plots/valve_lift_mm"]["rows"].as_u64().unwrap() as usize,
        lift.len(),
        "one row per output step"
    );
    let got = scalar_series(&dump, "plots/valve_lift_mm");
    assert_eq!(got.len(), lift.len());
    for (g, l) in got.iter().zip(&lift) {
        assert!((g - l).abs() < 1e-9 * l.abs().max(1.0), "{g} vs {l}");
    }
    // The force arrows are the logged load force at 100 N per mm.
    let fcol = header.iter().position(|&c| c == "load_force_n").unwrap();
    let force: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(fcol).unwrap().parse().unwrap())
        .collect();
    let arrows = dump["values"]["contacts/retainer_sprag/force"]["columns"]
        .as_object()
        .unwrap();
    let vcol = arrows
        .keys()
        .find(|k| k.contains("vectors"))
        .cloned()
        .unwrap();
    let vecs = arrows[&vcol].as_array().unwrap();
    assert_eq!(vecs.len(), force.len());
    for (v, f) in vecs.iter().zip(&force) {
        let xy = &v[0];
        let len = (xy[0].as_f64().unwrap().powi(2) + xy[1].as_f64().unwrap().powi(2)).sqrt();
        assert!(
            (len * vvl::record::FORCE_N_PER_MM - f).abs() < 1e-3 * f.max(1.0),
            "{len} mm vs {f} N"
        );
    }
    let times = &dump["values"]["plots/valve_lift_mm"]["time"]["sim_time"];
    assert!((times.as_array().unwrap().last().unwrap().as_f64().unwrap() - 0.2).abs() < 1e-9);
}

#[test]
fn record_every_thins_the_recording_and_the_blueprint_ships_with_it() {
    let Some(py) = rerun_python() else { return };
    let dir = tempdir();
    let rrd = dir.path().join("thin.rrd");
    let r = run_args(&[
        "--rrd",
        rrd.to_str().unwrap(),
        "--record-every",
        "4",
        "--set",
        "sim.t_end_s=0.2",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let dump = rrd_read(&py, &rrd, &[]);
    // 801 output rows (0 … 0.2 s every 0.25 ms): rows 0, 4, …, 800.
    assert_eq!(dump["entities"]["plots/swing_deg"]["rows"], 201);
    // The blueprint store is in the same file: the layout and the time panel.
    let print = Command::new(py.with_file_name("rerun"))
        .args(["rrd", "stats"])
        .arg(&rrd)
        .env("CI", "1")
        .output()
        .unwrap();
    let stats = String::from_utf8_lossy(&print.stdout);
    assert!(
        stats.contains("/time_panel") && stats.contains("/view/"),
        "{stats}"
    );
    // --rrd and --connect exclude each other; --record-every 0 is refused.
    assert_eq!(run_args(&["--rrd", "x.rrd", "--connect"]).code, 2);
    assert_eq!(run_args(&["--record-every", "0"]).code, 2);
}

#[test]
fn connect_to_a_missing_viewer_fails_cleanly() {
    let r = run_args(&["--connect=127.0.0.1:1", "--set", "sim.t_end_s=0.01"]);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(r.stderr.contains("127.0.0.1:1"), "{}", r.stderr);
    assert!(!r.stderr.contains("panicked"));
}

#[test]
fn mechanism_recording_has_every_body_and_contact_pair() {
    // The contact-load run of the reference mechanism: every body's outline (static)
    // and transform, the slide guide and valve seat, the four contact pairs' points and
    // force arrows, and the audit's three load torques; arrows equal the CSV's forces.
    let Some(py) = rerun_python() else { return };
    let dir = tempdir();
    let (rrd, csv) = (dir.path().join("mech.rrd"), dir.path().join("mech.csv"));
    let r = vvl([
        "run",
        "scenes/reference.json",
        "--quiet",
        "--rrd",
        rrd.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--set",
        "sim.t_end_s=0.05",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    rrd_verify(&py, &rrd);
    let pairs = vvl::mechanism::Pair::ALL;
    let force_paths: Vec<String> = pairs
        .iter()
        .map(|p| format!("contacts/{p}/force"))
        .collect();
    let mut wanted: Vec<&str> = force_paths.iter().map(String::as_str).collect();
    wanted.push("plots/valve_lift_mm");
    let dump = rrd_read(&py, &rrd, &wanted);
    let ents = dump["entities"].as_object().unwrap();
    let mut paths: Vec<String> = Vec::new();
    for b in vvl::mechanism::Body::ALL {
        paths.push(format!("mechanism/{b}"));
        paths.push(format!("mechanism/{b}/outline"));
    }
    for p in pairs {
        paths.push(format!("contacts/{p}/points"));
        paths.push(format!("contacts/{p}/force"));
    }
    for p in [
        "mechanism/slide_guide",
        "mechanism/valve_seat",
        "mechanism/retainer/face",
        "self_lock/patch",
        "self_lock/foot",
        "self_lock/locked",
        "self_lock/margin_mm",
        "plots/valve_lift_mm",
        "plots/retainer_mm",
        "plots/swing_deg",
        "plots/pressure_mpa_g/a1",
        "plots/pressure_mpa_g/b2",
        "plots/torque_nm/drive",
        "plots/torque_nm/load_contact",
        "plots/torque_nm/load_geometric",
        "plots/torque_nm/load_power",
        "plots/flow_lpm/leak",
        "plots/valve_spool",
        "events",
    ] {
        paths.push(p.to_string());
    }
    for p in &paths {
        assert!(ents.contains_key(p.as_str()), "missing {p}");
    }
    for b in vvl::mechanism::Body::ALL {
        assert_eq!(
            ents[&format!("mechanism/{b}/outline")]["static_rows"],
            1,
            "{b}"
        );
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = |name: &str| -> Vec<f64> {
        let c = header.iter().position(|&h| h == name).unwrap();
        text.lines()
            .skip(1)
            .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
            .collect()
    };
    let lift = column("valve_lift_mm");
    assert_eq!(
        ents["plots/valve_lift_mm"]["rows"].as_u64().unwrap() as usize,
        lift.len()
    );
    let got = scalar_series(&dump, "plots/valve_lift_mm");
    assert_eq!(got.len(), lift.len());
    for (g, l) in got.iter().zip(&lift) {
        assert!(
            (g - l).abs() < 1e-9 * l.abs().max(1.0),
            "lift {g} vs CSV {l}"
        );
    }
    assert!(lift.iter().any(|&l| l > 1.0), "the valve opens in 50 ms");
    // Each arrow is its point's normal plus friction force: inside the friction cone,
    // so the arrows of a pair add up to between the normal force and √(1+μ²) times it,
    // and the CSV's friction force is at most μ times the normal force.
    let scene: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("scenes/reference.json")).unwrap(),
    )
    .unwrap();
    let mut pushed = 0;
    let mut rubbed = 0;
    for p in pairs {
        let mu = scene["mechanism"]["friction"][p.name()].as_f64().unwrap();
        let logged = column(&format!("force_{p}_n"));
        let friction = column(&format!("friction_{p}_n"));
        let arrows = dump["values"][format!("contacts/{p}/force")]["columns"]
            .as_object()
            .unwrap();
        let vcol = arrows
            .keys()
            .find(|k| k.contains("vectors"))
            .cloned()
            .unwrap();
        let rows = arrows[&vcol].as_array().unwrap();
        assert_eq!(rows.len(), logged.len(), "{p}: one row per output step");
        for ((row, f), fr) in rows.iter().zip(&logged).zip(&friction) {
            let total: f64 = row
                .as_array()
                .map(|v| {
                    v.iter()
                        .map(|xy| {
                            (xy[0].as_f64().unwrap().powi(2) + xy[1].as_f64().unwrap().powi(2))
                                .sqrt()
                        })
                        .sum()
                })
                .unwrap_or(0.0);
            let arrows_n = total * vvl::record::FORCE_N_PER_MM;
            let tol = 1e-3 * f.max(1.0);
            assert!(
                arrows_n > f - tol && arrows_n < f * (1.0 + mu * mu).sqrt() + tol,
                "{p}: {total} mm of arrows vs {f} N normal, μ = {mu}"
            );
            assert!(
                fr.abs() <= mu * f + tol,
                "{p}: friction {fr} N, normal {f} N"
            );
            if *f > 100.0 {
                pushed += 1;
            }
            if fr.abs() > 0.01 * f && *f > 10.0 {
                rubbed += 1;
            }
        }
    }
    assert!(pushed > 10, "the valve event carries force");
    assert!(rubbed > 10, "the sliding contacts carry friction");
}

#[test]
fn check_and_run_stream_to_a_live_viewer() {
    // `--connect` against a real gRPC server (`rerun --serve-grpc` from the pinned SDK),
    // and against none: exit 3 naming the address, no hang (the recording's queue would
    // otherwise fill and block).
    let Some(py) = rerun_python() else { return };
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    // The SDK's own viewer binary, not its `bin/rerun` Python wrapper: the wrapper runs
    // the binary as a child, and killing the wrapper left that server running after the
    // test (one orphaned server per test run).
    let located = std::process::Command::new(&py)
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))",
        ])
        .output()
        .expect("locate the rerun binary");
    let viewer = String::from_utf8(located.stdout)
        .unwrap()
        .trim()
        .to_string();
    assert!(
        std::path::Path::new(&viewer).is_file(),
        "no rerun binary at {viewer:?}"
    );
    let mut server = std::process::Command::new(&viewer)
        .args([
            "--serve-grpc",
            "--bind",
            "127.0.0.1",
            "--port",
            &port.to_string(),
        ])
        .env("RERUN_ANALYTICS", "off")
        .env("CI", "1")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("rerun --serve-grpc");
    let addr = format!("--connect=127.0.0.1:{port}");
    let mut ok = false;
    for _ in 0..50 {
        if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
            ok = true;
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert!(ok, "the viewer did not start listening");
    let check = vvl(["check", "profiles/reference_sprag.json", &addr]);
    let run = vvl([
        "run",
        "scenes/reference.json",
        "--quiet",
        "--set",
        "sim.t_end_s=0.01",
        &addr,
    ]);
    let _ = server.kill();
    let _ = server.wait();
    assert_eq!(check.code, 0, "{}", check.stderr);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let missing = vvl([
        "check",
        "profiles/reference_sprag.json",
        "--connect=127.0.0.1:1",
    ]);
    assert_eq!(missing.code, 3, "{}", missing.stderr);
    assert!(missing.stderr.contains("127.0.0.1:1"), "{}", missing.stderr);
}

#[test]
fn bad_mechanism_input_names_the_key() {
    let bad_mech = |sets: &[&str], expect: &[&str]| {
        let mut args = vec!["run", "scenes/reference.json", "--quiet"];
        for s in sets {
            args.push("--set");
            args.push(s);
        }
        let r = vvl(&args);
        assert_eq!(r.code, 2, "{sets:?}: {}", r.stderr);
        for e in expect {
            assert!(r.stderr.contains(e), "{sets:?}: `{e}` not in: {}", r.stderr);
        }
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    };
    bad_mech(
        &["mechanism.lobe_base_radius_mm=4"],
        &[
            "mechanism.lobe_base_radius_mm",
            "cannot follow the lobe",
            "cam angle",
        ],
    );
    bad_mech(
        &["mechanism.camshaft_axis_mm=[-30,10]"],
        &["mechanism.camshaft_axis_mm", "cannot stay on the lobe"],
    );
    bad_mech(
        &["mechanism.contact.bogus=1"],
        &["mechanism.contact.bogus", "unknown field"],
    );
    bad_mech(
        &["mechanism.lobe_table=nope.csv"],
        &["nope.csv", "cannot read"],
    );
    bad_mech(&["mechanism.step_s=3e-5"], &["mechanism.step_s", "divide"]);
    bad_mech(
        &["mechanism.valve_spring.preload_n=-1"],
        &["mechanism.valve_spring.preload_n"],
    );
    bad_mech(
        &["mechanism.polygons.lobe_vertices=10"],
        &["mechanism.polygons.lobe_vertices"],
    );
    bad_mech(
        &["load.model=table", "mechanism.intermediate_cam_mass_g=0"],
        &["mechanism.intermediate_cam_mass_g"],
    );
    // A lift table with a unit mix-up and a lobe file that is not monotonic.
    let dir = tempdir();
    let lobe = write(dir.path(), "lobe.csv", "cam_deg,lift_in\n0,0\n10,0.1\n");
    let r = vvl([
        "run",
        "scenes/reference.json",
        "--quiet",
        "--set",
        &format!("mechanism.lobe_table={}", lobe.display()),
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("line 1") && r.stderr.contains("cam_deg,lift_mm"),
        "{}",
        r.stderr
    );
}

#[test]
fn a_mechanism_runaway_stops_with_a_diagnosis_and_complete_outputs() {
    // A penetration limit below what the valve event's contacts sink: the run stops in
    // the first valve event naming the contact pair; the CSV and the recording run up to
    // that row.
    let dir = tempdir();
    let (csv, json, rrd) = (
        dir.path().join("d.csv"),
        dir.path().join("d.json"),
        dir.path().join("d.rrd"),
    );
    let r = vvl([
        "run",
        "scenes/reference.json",
        "--quiet",
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--set",
        "mechanism.max_penetration_mm=0.001",
    ]);
    assert_eq!(r.code, 3, "{}", r.stderr);
    assert!(
        r.stderr.contains("penetration") && r.stderr.contains("contact pair"),
        "{}",
        r.stderr
    );
    let t = diverged_outputs(&json, &csv);
    assert!(t > 0.0 && t < 0.06, "{t}");
    if let Some(py) = rerun_python() {
        rrd_verify(&py, &rrd);
    }
}

#[test]
fn a_profile_that_cannot_lock_with_the_scenes_geometry_is_refused_unless_allowed() {
    // Shift direction 90° instead of the 180° the reference sprag cam is drawn for: no
    // lock where the schedule sends the cam. Refused before any dynamics, naming the key
    // and the failed checks.
    let r = vvl(["run", SCENE, "--quiet", "--set", "geometry.shift_deg=90"]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    for e in [
        "sprag_profile",
        "fails the self-lock check",
        "lock_at_high_offset_deg",
        "allow_invalid_profile",
    ] {
        assert!(r.stderr.contains(e), "`{e}` not in {}", r.stderr);
    }
    assert!(r.stdout.is_empty());
    // Asked for, it runs, and the summary, the text and the recording say the profile
    // is invalid.
    let dir = tempdir();
    let rrd = dir.path().join("invalid.rrd");
    let csv = dir.path().join("invalid.csv");
    let r = vvl([
        "run",
        SCENE,
        "--quiet",
        "--json",
        "--allow-invalid-profile",
        "--set",
        "geometry.shift_deg=90",
        "--set",
        "sim.t_end_s=0.01",
        "--rrd",
        rrd.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let first = std::fs::read_to_string(&csv).unwrap();
    assert!(first.starts_with("# INVALID PROFILE"), "{}", &first[..80]);
    // The text summary says so too.
    let text = vvl([
        "run",
        SCENE,
        "--quiet",
        "--allow-invalid-profile",
        "--set",
        "geometry.shift_deg=90",
        "--set",
        "sim.t_end_s=0.01",
    ]);
    assert!(
        text.stdout.to_lowercase().contains("invalid"),
        "{}",
        text.stdout
    );
    if let Some(py) = rerun_python() {
        let dump = rrd_read(&py, &rrd, &[]);
        let entity = &dump["entities"]["profile_check"];
        assert_eq!(entity["static_rows"], 1, "{entity}");
        // Every recording carries the run's provenance as a recording property.
        let prop = &dump["entities"]["__properties/provenance"];
        assert_eq!(prop["static_rows"], 1, "{prop}");
    }
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(s["profile_check"]["valid"], false);
    let failed = s["profile_check"]["failed_checks"].as_array().unwrap();
    assert!(
        failed.iter().any(|c| c == "lock_at_high_offset_deg"),
        "{failed:?}"
    );
    // The reference itself passes.
    let r = run_args(&["--json", "--set", "sim.t_end_s=0.01"]);
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(s["profile_check"]["valid"], true);
    assert_eq!(s["profile_check"]["failed_checks"], serde_json::json!([]));
}

#[test]
fn a_recording_from_a_time_outside_the_run_is_refused() {
    for t in ["7", "-1", "NaN"] {
        let flag = format!("--record-from={t}");
        let r = run_args(&[&flag, "--rrd", "/tmp/never-written.rrd"]);
        assert_eq!(r.code, 2, "--record-from {t}: {}", r.stderr);
        assert!(r.stderr.contains("--record-from"), "{}", r.stderr);
    }
}

#[test]
fn every_csv_cell_round_trips_and_is_at_most_25_characters() {
    // A contact run (every column) and numbers of every size.
    let dir = tempdir();
    let csv = dir.path().join("run.csv");
    let r = vvl([
        "run",
        SCENE,
        "--quiet",
        "--set",
        "sim.t_end_s=0.05",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut rows = 0;
    for line in text.lines().skip(1) {
        rows += 1;
        for c in line.split(',') {
            assert!(c.len() <= 25, "a {}-character cell: {c}", c.len());
            assert_ne!(c, "-0", "a signed zero");
            if let Ok(x) = c.parse::<f64>() {
                // The canonical shortest form: the text is what the f64 prints as.
                assert_eq!(vvl::record::cell(x), c, "not the shortest round-trip form");
                assert_eq!(
                    vvl::record::cell(x).parse::<f64>().unwrap().to_bits(),
                    x.to_bits()
                );
            }
        }
    }
    assert!(rows > 100);
    // Tiny and huge values take an exponent instead of hundreds of digits.
    assert_eq!(vvl::record::cell(1e-200), "1e-200");
    assert_eq!(
        vvl::record::cell(-1.2345678901234567e-308),
        "-1.2345678901234567e-308"
    );
    assert_eq!(vvl::record::cell(0.000125), "1.25e-4");
    assert_eq!(vvl::record::cell(0.25), "0.25");
    assert_eq!(vvl::record::cell(1500.0), "1500");
    assert_eq!(vvl::record::cell(f64::NAN), "");
    assert_eq!(vvl::record::cell(-0.0), "0");
}

/// A table-load run of the reference with `sets`, its CSV and summary written into
/// `dir` as `a.csv` and `a.json`: the CSV's path and the summary.
fn run_to_files(dir: &std::path::Path, sets: &[&str]) -> (std::path::PathBuf, serde_json::Value) {
    let (csv, out) = (dir.join("a.csv"), dir.join("a.json"));
    let mut args: Vec<&str> = sets.to_vec();
    args.extend([
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let r = run_args(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let summary = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    (csv, summary)
}

/// The effective scene `scene` saved in a directory of its own and run as is: its CSV
/// bytes and summary.
fn rerun_effective(scene: &serde_json::Value) -> (Vec<u8>, serde_json::Value) {
    let elsewhere = tempdir();
    let path = elsewhere.path().join("effective.json");
    std::fs::write(&path, serde_json::to_string_pretty(scene).unwrap()).unwrap();
    let (csv, out) = (
        elsewhere.path().join("b.csv"),
        elsewhere.path().join("b.json"),
    );
    let r = vvl([
        "run",
        path.to_str().unwrap(),
        "--quiet",
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    (
        std::fs::read(&csv).unwrap(),
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap(),
    )
}

#[test]
fn the_summarys_effective_scene_reproduces_the_run() {
    let dir = tempdir();
    let (csv_a, a) = run_to_files(
        dir.path(),
        &[
            "--set",
            "sim.t_end_s=1.5",
            "--set",
            "hydraulics.supply_pressure_mpa_g=0.15",
        ],
    );
    let p = a["provenance"].clone();
    let p = &p;
    assert_eq!(p["vvl_version"], env!("CARGO_PKG_VERSION"));
    assert!(
        p["vvl_commit"].as_str().is_some_and(|c| !c.is_empty()),
        "{p}"
    );
    assert_eq!(
        p["overrides"],
        serde_json::json!([
            "load.model=\"table\"",
            "sim.t_end_s=1.5",
            "hydraulics.supply_pressure_mpa_g=0.15"
        ])
    );
    let inputs = p["inputs"].as_array().unwrap();
    assert!(inputs.len() >= 4, "{inputs:?}");
    for i in inputs {
        let h = i["sha256"].as_str().unwrap();
        assert_eq!(h.len(), 64, "{i}");
        assert!(h.chars().all(|c| c.is_ascii_hexdigit()));
    }
    // The CSV's provenance beside it, tied to it by its hash.
    let side: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("a.csv.provenance.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        side["csv_sha256"],
        vvl::scene::sha256_hex(&std::fs::read(&csv_a).unwrap())
    );
    assert_eq!(side["provenance"], a["provenance"]);
    // Saved anywhere, the effective scene runs as is, and gives the same rows and the
    // same summary but for the provenance.
    let (csv_b, mut b) = rerun_effective(&p["effective_scene"]);
    assert_eq!(std::fs::read(&csv_a).unwrap(), csv_b, "CSV differs");
    let b_inputs = b["provenance"]["inputs"].clone();
    assert_eq!(b["provenance"]["overrides"], serde_json::json!([]));
    let mut a = a;
    a.as_object_mut().unwrap().remove("provenance");
    b.as_object_mut().unwrap().remove("provenance");
    assert_eq!(a, b, "summaries differ");
    // The content hashes are the files' (the same profile read through another path).
    let profile_a = inputs
        .iter()
        .find(|i| {
            i["path"]
                .as_str()
                .unwrap()
                .ends_with("mechanism_sprag.json")
        })
        .unwrap();
    let profile_b = b_inputs
        .as_array()
        .unwrap()
        .iter()
        .find(|i| {
            i["path"]
                .as_str()
                .unwrap()
                .ends_with("mechanism_sprag.json")
        })
        .unwrap()
        .clone();
    assert_eq!(profile_a["sha256"], profile_b["sha256"]);
}

#[test]
fn the_provenance_hashes_the_inputs_as_they_were_loaded() {
    // A copy of the reference scene and its files, so that one can be edited.
    let dir = tempdir();
    for sub in ["scenes", "profiles"] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
    }
    std::fs::copy(repo().join(SCENE), dir.path().join(SCENE)).unwrap();
    for f in std::fs::read_dir(repo().join("profiles")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, dir.path().join("profiles").join(f.file_name().unwrap())).unwrap();
    }
    let scene_path = dir.path().join(SCENE);
    let scene = vvl::scene::load_scene(&scene_path, &[]).unwrap();
    // The sprag profile edited after the scene was loaded, as during a long run.
    let profile = dir.path().join("profiles/mechanism_sprag.json");
    let loaded = std::fs::read(&profile).unwrap();
    let mut edited = loaded.clone();
    edited.extend_from_slice(b"\n\n");
    std::fs::write(&profile, &edited).unwrap();
    let p = scene.provenance();
    assert_eq!(p.inputs.len(), scene.inputs.len());
    let hash = |name: &str| {
        p.inputs
            .iter()
            .find(|i| i.path.ends_with(name))
            .unwrap_or_else(|| panic!("{name} in {:?}", p.inputs))
            .sha256
            .clone()
    };
    assert_eq!(
        hash("mechanism_sprag.json"),
        vvl::scene::sha256_hex(&loaded)
    );
    assert_ne!(
        hash("mechanism_sprag.json"),
        vvl::scene::sha256_hex(&edited)
    );
    assert_eq!(
        hash("reference.json"),
        vvl::scene::sha256_hex(&std::fs::read(&scene_path).unwrap())
    );
    assert_eq!(
        hash("reference_lobe.csv"),
        vvl::scene::sha256_hex(&std::fs::read(repo().join("profiles/reference_lobe.csv")).unwrap())
    );
}

#[test]
fn vvl_diff_of_a_run_against_itself_is_empty_and_names_the_switches_that_moved() {
    let dir = tempdir();
    let run_at = |p: &str| {
        let (json, csv) = (
            dir.path().join(format!("{p}.json")),
            dir.path().join(format!("{p}.csv")),
        );
        let r = run_args(&[
            "--set",
            "sim.t_end_s=1.4",
            "--set",
            &format!("hydraulics.supply_pressure_mpa_g={p}"),
            "--out",
            json.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        (json, csv)
    };
    let (a, a_csv) = run_at("0.2");
    let (b, b_csv) = run_at("0.15");
    let same = vvl(["diff", a.to_str().unwrap(), a.to_str().unwrap()]);
    assert_eq!(same.code, 0, "{}", same.stdout);
    assert!(same.stdout.contains("no differences"));
    let same = vvl(["diff", a_csv.to_str().unwrap(), a_csv.to_str().unwrap()]);
    assert_eq!(same.code, 0, "{}", same.stdout);
    let moved = vvl(["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(moved.code, 1, "{}", moved.stderr);
    assert!(
        moved
            .stdout
            .contains("switches[low→middle at 0.1 s].response_s:")
            && moved.stdout.contains(" s)"),
        "{}",
        moved.stdout
    );
    // The provenance (overrides differ) and the event list are not compared.
    assert!(
        !moved.stdout.contains("provenance")
            && !moved
                .stdout
                .lines()
                .any(|l| l.trim_start().starts_with("events")),
        "{}",
        moved.stdout
    );
    let moved = vvl(["diff", a_csv.to_str().unwrap(), b_csv.to_str().unwrap()]);
    assert_eq!(moved.code, 1);
    assert!(
        moved.stdout.contains("column swing_deg:"),
        "{}",
        moved.stdout
    );
    // Within a huge tolerance no number differs; what is left are flags and text.
    let loose = vvl([
        "diff",
        "--atol",
        "1e9",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    assert!(!loose.stdout.contains("(Δ"), "{}", loose.stdout);
}

#[test]
fn profile_keys_are_scene_keys_and_the_effective_scene_keeps_them() {
    let dir = tempdir();
    let (csv_a, a) = run_to_files(
        dir.path(),
        &[
            "--set",
            "sim.t_end_s=0.6",
            "--set",
            "sprag_profile.facets.4.distance_mm=10.05",
        ],
    );
    let eff = &a["provenance"]["effective_scene"];
    assert_eq!(
        eff["sprag_profile_overrides"],
        serde_json::json!(["facets.4.distance_mm=10.05"])
    );
    // The middle facet 0.05 mm further out: the middle lock holds more lift.
    let plain = run_args(&["--set", "sim.t_end_s=0.6", "--json"]);
    let p: serde_json::Value = serde_json::from_str(&plain.stdout).unwrap();
    assert!(
        a["switches"][0]["lift_held_mm"].as_f64().unwrap()
            != p["switches"][0]["lift_held_mm"].as_f64().unwrap()
    );
    // Saved and run again, the effective scene gives the same rows.
    assert_eq!(std::fs::read(&csv_a).unwrap(), rerun_effective(eff).0);
    // A key the profile does not have is an error naming the profile file.
    let r = run_args(&["--set", "sprag_profile.facets.9.distance_mm=10"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("mechanism_sprag.json"), "{}", r.stderr);
}

#[test]
fn a_peak_from_a_cavitys_collapse_is_flagged_in_the_json_the_text_and_the_recording() {
    // The table load through the high → middle switch: a2's cavity closes at 2.61 s.
    let dir = tempdir();
    let rrd = dir.path().join("cavity.rrd");
    let r = run_args(&["--json", "--set", "sim.t_end_s=2.7"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let peaks = s["cavity_collapse_peaks"].as_array().unwrap();
    assert_eq!(peaks.len(), 1, "{peaks:?}");
    let p = &peaks[0];
    assert_eq!(p["chamber"], "a2");
    assert_eq!(p["pressure_mpa_g"], s["peak_chamber_pressures_mpa_g"]["a2"]);
    let t = p["t_s"].as_f64().unwrap();
    assert!((2.605..2.615).contains(&t), "{p}");
    let text = run_args(&["--rrd", rrd.to_str().unwrap(), "--set", "sim.t_end_s=2.7"]);
    assert_eq!(text.code, 0, "{}", text.stderr);
    let line = text
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("a2 peak"))
        .unwrap_or_else(|| panic!("no cavity line: {}", text.stdout));
    assert!(line.contains("cavity's collapse"), "{line}");
    let Some(py) = rerun_python() else { return };
    let dump = rrd_read(&py, &rrd, &["events"]);
    let v = &dump["values"]["events"];
    let texts = v["columns"]["TextLog:text"].as_array().unwrap();
    let k = texts
        .iter()
        .position(|x| x[0].as_str().unwrap().contains("cavity_collapse_peak: a2"))
        .unwrap_or_else(|| panic!("no cavity event: {texts:?}"));
    // The only entry with a level (the others are plain), a warning.
    assert_eq!(v["columns"]["TextLog:level"], serde_json::json!([["WARN"]]));
    let at = v["time"]["sim_time"][k].as_f64().unwrap();
    assert!((at - t).abs() < 1e-6, "logged at {at} s, the peak at {t} s");
    // Its step is the row after it (rows every 0.25 ms).
    let step = v["time"]["step"][k].as_i64().unwrap();
    assert_eq!(step, (t / 2.5e-4).ceil() as i64, "{t} s");
}
