//! `vvl tolerance`: reproducible with its seed whatever the threads, percentiles in
//! order, failures counted and correlated, the histogram PNG an image with content.

use crate::common::{tempdir, vvl};

fn study(dir: &std::path::Path, name: &str, threads: &str, supply: &str) -> serde_json::Value {
    let out = dir.join(format!("{name}.json"));
    let png = dir.join(format!("{name}.png"));
    let r = vvl([
        "tolerance",
        "scenes/reference.json",
        "--quiet",
        "--set",
        "load.model=\"table\"",
        "--set",
        "sim.t_end_s=2.4",
        "--set",
        &format!("hydraulics.supply_pressure_mpa_g={supply}"),
        "--samples",
        "12",
        "--seed",
        "3",
        "--threads",
        threads,
        "--out",
        out.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--markdown",
        dir.join(format!("{name}.md")).to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// `vvl tolerance scenes/reference.json --quiet` with the table load, `args`, and its
/// report (`--out`) parsed.
fn report(args: &[&str]) -> serde_json::Value {
    let dir = tempdir();
    let out = dir.path().join("report.json");
    let mut all = vec![
        "tolerance",
        "scenes/reference.json",
        "--quiet",
        "--set",
        "load.model=\"table\"",
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let r = vvl(all);
    assert_eq!(r.code, 0, "{}", r.stderr);
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn a_tolerance_study_is_reproducible_and_reports_percentiles_failures_and_correlations() {
    let dir = tempdir();
    let one = study(dir.path(), "one", "1", "0.2");
    let two = study(dir.path(), "two", "2", "0.2");
    assert_eq!(one, two, "threads changed the study");
    // The profile's form error is varied: an ovality and a tri-lobing about zero (the
    // reference profile states none), through the scene's profile keys.
    let keys: Vec<&str> = one["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_str().unwrap())
        .collect();
    for k in [
        "sprag_profile.form_error.0.cos_mm",
        "sprag_profile.form_error.0.sin_mm",
        "sprag_profile.form_error.1.cos_mm",
        "sprag_profile.form_error.1.sin_mm",
    ] {
        assert!(keys.contains(&k), "{k} not varied: {keys:?}");
    }
    assert!(
        one["sets"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|s| s.as_str())
            .any(|s| s.starts_with("sprag_profile.form_error=[")
                && s.contains("\"lobes\":2")
                && s.contains("\"lobes\":3")),
        "{}",
        one["sets"]
    );
    for p in one["percentiles"].as_array().unwrap() {
        if p["n"].as_u64().unwrap() > 0 {
            let (a, b, c) = (
                p["p1"].as_f64().unwrap(),
                p["p50"].as_f64().unwrap(),
                p["p99"].as_f64().unwrap(),
            );
            assert!(a <= b && b <= c, "{p}");
        }
    }
    // More supply, faster: the supply pressure is the parameter most correlated with
    // the first switch's response, negatively.
    let first = one["correlations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["with"] == "sw1_low_middle_response_s")
        .unwrap();
    assert_eq!(
        first["parameter"], "hydraulics.supply_pressure_mpa_g",
        "{first}"
    );
    assert!(first["r"].as_f64().unwrap() < -0.3, "{first}");
    // At a marginal supply some samples fail: counted, and correlated with failure.
    let marginal = study(dir.path(), "marginal", "2", "0.085");
    let verdict = marginal["failures"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "verdict")
        .unwrap();
    let frac = verdict["fraction"].as_f64().unwrap();
    assert!(frac > 0.0 && frac < 1.0, "{verdict}");
    let fail_corr: Vec<&serde_json::Value> = marginal["correlations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["with"] == "failure")
        .collect();
    assert!(fail_corr[0]["r"].as_f64().is_some(), "{:?}", fail_corr[0]);
    // The histogram picture has content.
    let png = std::fs::read(dir.path().join("one.png")).unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(info.width > 800 && info.height > 300);
    let bars = buf
        .chunks(3)
        .filter(|c| c[0] == 59 && c[1] == 82 && c[2] == 139)
        .count();
    assert!(bars > 1000, "no histogram bars: {bars} pixels");
}

#[test]
fn the_every_switch_schedule_holds_each_kind_of_switch_once_in_a_shorter_run() {
    let rep = report(&["--schedule", "every-switch", "--samples", "2"]);
    let sets: Vec<&str> = rep["sets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    let schedule = sets
        .iter()
        .find_map(|s| s.strip_prefix("control.schedule="))
        .expect("the schedule is among the overrides");
    let schedule: Vec<serde_json::Value> = serde_json::from_str(schedule).unwrap();
    let modes: Vec<&str> = schedule
        .iter()
        .map(|c| c["mode"].as_str().unwrap())
        .collect();
    // From low: every ordered pair of the three locks once.
    assert_eq!(modes, ["middle", "high", "middle", "low", "high", "low"]);
    let t_end: f64 = sets
        .iter()
        .find_map(|s| s.strip_prefix("sim.t_end_s="))
        .unwrap()
        .parse()
        .unwrap();
    let mut times: Vec<f64> = schedule
        .iter()
        .map(|c| c["t_s"].as_f64().unwrap())
        .collect();
    times.push(t_end);
    for w in times.windows(2) {
        assert!(w[1] - w[0] >= 0.3 - 1e-9, "{times:?}");
    }
    // Shorter than the same six switches at the reference's 1.2 s spacing.
    assert!(t_end < 0.1 + 6.0 * 1.2 - 1.0, "{t_end}");
    // Each switch is a figure of the study, and at the nominal supply all arrive.
    let names: Vec<&str> = rep["percentiles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"sw6_high_low_response_s"), "{names:?}");
    let verdict = rep["failures"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "verdict")
        .unwrap();
    assert_eq!(verdict["fraction"].as_f64(), Some(0.0), "{verdict}");
}

#[test]
fn a_tolerance_study_varies_the_profile_as_the_scene_overrides_it() {
    // The means of the facets and of the form error are the profile the scene runs: the
    // file with `--set sprag_profile.…` overrides, not the file alone.
    let rep = report(&[
        "--set",
        "sim.t_end_s=0.05",
        "--set",
        "sprag_profile.facets.0.distance_mm=12.01",
        "--set",
        "sprag_profile.form_error=[{\"lobes\":4,\"cos_mm\":0.003,\"sin_mm\":-0.002}]",
        "--samples",
        "2",
    ]);
    let mean = |key: &str| -> String {
        let p = rep["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p[0] == key)
            .unwrap_or_else(|| panic!("{key} not varied: {}", rep["parameters"]));
        p[1].as_str().unwrap().to_string()
    };
    assert!(
        mean("sprag_profile.facets.0.distance_mm").starts_with("normal(12.01,"),
        "{}",
        mean("sprag_profile.facets.0.distance_mm")
    );
    assert!(mean("sprag_profile.form_error.0.cos_mm").starts_with("normal(0.003,"));
    assert!(mean("sprag_profile.form_error.0.sin_mm").starts_with("normal(-0.002,"));
    // The profile's own harmonic replaces the default ovality and tri-lobing.
    assert!(
        !rep["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p[0] == "sprag_profile.form_error.1.cos_mm"),
        "{}",
        rep["parameters"]
    );
}

/// The summary of the reference scene with `sets` (and the test's own overrides).
fn summary(sets: &[String]) -> vvl::coupling::Summary {
    vvl::run::run_summary(&crate::common::repo().join("scenes/reference.json"), sets).unwrap()
}

fn with(sets: &[String], more: &[&str]) -> Vec<String> {
    let mut all = sets.to_vec();
    all.extend(more.iter().map(|s| s.to_string()));
    all
}

#[test]
fn the_advanced_every_switch_schedule_gives_the_fixed_windows_figures_in_a_shorter_run() {
    // Contact load, friction: the study's schedule, with the advance and without.
    let path = crate::common::repo().join("scenes/reference.json");
    let sets = vvl::tolerance::every_switch_schedule(&path, &[]).unwrap();
    assert!(
        sets.iter().any(|s| s == "control.advance_when_held=true"),
        "{sets:?}"
    );
    let advanced = summary(&sets);
    let fixed = summary(&with(&sets, &["control.advance_when_held=false"]));
    assert_eq!(advanced.status, "completed");
    assert_eq!(advanced.switches.len(), 6);
    assert_eq!(fixed.switches.len(), 6);
    for (a, f) in advanced.switches.iter().zip(&fixed.switches) {
        let name = format!("{} → {}", a.from, a.to);
        assert!(a.reached && f.reached, "{name}");
        let (ra, rf) = (a.response_s.unwrap(), f.response_s.unwrap());
        assert!(
            (ra - rf).abs() <= 0.01 * rf,
            "{name}: response {ra} vs {rf} s"
        );
        let (la, lf) = (a.lift_held_mm.unwrap(), f.lift_held_mm.unwrap());
        assert!(
            (la - lf).abs() <= 0.01 * lf,
            "{name}: lift held {la} vs {lf} mm"
        );
        assert!(a.t_command_s <= f.t_command_s + 1e-12, "{name}");
    }
    let margin = |s: &vvl::coupling::Summary| {
        s.mechanism
            .as_ref()
            .and_then(vvl::coupling::MechanismReport::min_held_lock_margin_mm)
            .unwrap()
    };
    let (ma, mf) = (margin(&advanced), margin(&fixed));
    assert!((ma - mf).abs() <= 0.01 * mf, "lock margin {ma} vs {mf} mm");
    // Each lock is held through a whole valve event before the next command.
    let events = &advanced.mechanism.as_ref().unwrap().valve_events;
    for (k, w) in advanced.switches.iter().enumerate() {
        let next = advanced
            .switches
            .get(k + 1)
            .map_or(advanced.t_end_s, |n| n.t_command_s);
        let arrived = w.t_command_s + w.response_s.unwrap();
        assert!(
            events
                .iter()
                .any(|e| e.t_open_s >= arrived && e.t_close_s <= next && e.at_lock),
            "{} → {}: no valve event held between {arrived} and {next} s",
            w.from,
            w.to
        );
    }
    assert!(
        advanced.t_end_s < 0.8 * fixed.t_end_s,
        "{} s advanced, {} s fixed",
        advanced.t_end_s,
        fixed.t_end_s
    );
}

#[test]
fn the_advance_moves_only_a_command_whose_switch_has_arrived() {
    // Table load: the low → middle switch (0.3 s at 0.2 MPa) within a 1.2 s window
    // arrives and moves the next command and the end forward; within a 0.2 s window it
    // does not arrive, fails as without the advance, and the next command keeps its time.
    let run = |t2: f64, t_end: f64, advance: bool| {
        summary(&[
            "load.model=\"table\"".into(),
            format!(
                "control.schedule=[{{\"t_s\":0.1,\"mode\":\"middle\"}},{{\"t_s\":{t2},\"mode\":\"high\"}}]"
            ),
            format!("sim.t_end_s={t_end}"),
            format!("control.advance_when_held={advance}"),
        ])
    };
    let (a, f) = (run(1.3, 2.5, true), run(1.3, 2.5, false));
    assert!(a.switches.iter().all(|w| w.reached), "{:?}", a.switches);
    let t2 = a.switches[1].t_command_s;
    assert!(t2 < 0.6, "the second command at {t2} s");
    assert!(a.t_end_s < t2 + 0.6 && a.t_end_s < 2.5, "{}", a.t_end_s);
    for (x, y) in a.switches.iter().zip(&f.switches) {
        let (rx, ry) = (x.response_s.unwrap(), y.response_s.unwrap());
        assert!((rx - ry).abs() <= 0.01 * ry, "{rx} vs {ry} s");
    }
    // The commands' events carry the times they came.
    let commands: Vec<f64> = a
        .events
        .iter()
        .filter(|e| e.kind.name() == "mode_command")
        .map(|e| e.t_s)
        .collect();
    assert_eq!(commands, [0.1, t2]);
    let (a, f) = (run(0.3, 0.5, true), run(0.3, 0.5, false));
    assert!(!a.switches[0].reached && !f.switches[0].reached);
    assert_eq!(a.switches[1].t_command_s, 0.3);
    assert_eq!(a.switches, f.switches);
}
