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
    let fraction = |name: &str| {
        marginal["failures"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["name"] == name)
            .unwrap_or_else(|| panic!("no criterion {name}"))["fraction"]
            .as_f64()
            .unwrap()
    };
    // The middle lock is a criterion and each lock's margin a figure; the table load has
    // no lock state, so the lock does not fail there and every failure is the verdict's.
    assert_eq!(fraction("lock_middle_held"), 0.0);
    for l in ["high", "middle", "low"] {
        let p = marginal["percentiles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == format!("lock_{l}_margin_mm"))
            .unwrap();
        assert_eq!(p["n"], 0, "{p}");
    }
    assert_eq!(fraction("failure"), frac);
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
    // Both stop the integrator at every row (with the advance the table run always
    // does), so that a command the advance leaves alone leaves the runs bit-identical.
    let run = |t2: f64, t_end: f64, advance: bool| {
        summary(&[
            "load.model=\"table\"".into(),
            "sim.dense_output=false".into(),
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

#[test]
fn an_end_lock_pressed_onto_its_stop_does_not_fail_the_study_and_moves_the_next_command() {
    // A sample of a 1 000-sample study of the reference (seed 1, every-switch schedule):
    // its facets and form error within their tolerances tilt the end locks' facets by
    // more than the 2 µm that counts as flush, so with the actuator pressing the cam onto
    // the low and high stops the retainer touches those facets at one edge and the run
    // never shows them locked; the middle lock self-locks. It is not a failure of the
    // study (the profile check answers for the end locks), and the advance moves the
    // commands after the end locks too.
    let sets: Vec<String> = [
        "sprag_profile.form_error=[{\"lobes\":2,\"cos_mm\":0.0,\"sin_mm\":0.0},{\"lobes\":3,\"cos_mm\":0.0,\"sin_mm\":0.0}]",
        "control.schedule=[{\"mode\":\"middle\",\"t_s\":0.1},{\"mode\":\"high\",\"t_s\":0.75},{\"mode\":\"middle\",\"t_s\":1.3},{\"mode\":\"low\",\"t_s\":1.65},{\"mode\":\"high\",\"t_s\":1.95},{\"mode\":\"low\",\"t_s\":2.9}]",
        "sim.t_end_s=3.5",
        "control.advance_when_held=true",
        "hydraulics.clearance_axial_um=49.53312625041787",
        "hydraulics.clearance_radial_um=50.73054158878452",
        "hydraulics.supply_pressure_mpa_g=0.21013293762482405",
        "hydraulics.oil_temperature_c=87.33924787867711",
        "mechanism.friction.cam_intermediate=0.10370552861345116",
        "mechanism.friction.intermediate_tappet=0.09827003227725772",
        "mechanism.friction.retainer_sprag=0.11981775689388584",
        "mechanism.friction.slide_guide=0.11318357594989706",
        "mechanism.friction.valve_seat=0.07731892864272533",
        "sprag_profile.facets.0.distance_mm=12.004535371210478",
        "sprag_profile.facets.0.normal_deg=179.99815943275235",
        "sprag_profile.facets.1.distance_mm=6.987442556428359",
        "sprag_profile.facets.1.normal_deg=255.0130388095149",
        "sprag_profile.facets.2.distance_mm=7.000490896131512",
        "sprag_profile.facets.2.normal_deg=344.9038578236357",
        "sprag_profile.facets.3.distance_mm=7.996552714740081",
        "sprag_profile.facets.3.normal_deg=74.94706339392467",
        "sprag_profile.facets.4.distance_mm=10.006522401318392",
        "sprag_profile.facets.4.normal_deg=127.41808165074578",
        "sprag_profile.form_error.0.cos_mm=0.002348769287164733",
        "sprag_profile.form_error.0.sin_mm=-0.001250338441583544",
        "sprag_profile.form_error.1.cos_mm=0.004172228631425494",
        "sprag_profile.form_error.1.sin_mm=0.00259674899414083",
    ]
    .map(String::from)
    .to_vec();
    let s = summary(&sets);
    assert!(s.verdict.pass, "{}", s.verdict.text);
    let m = s.mechanism.as_ref().unwrap();
    assert_eq!(m.self_locked("middle"), Some(true));
    assert_eq!(m.self_locked("low"), Some(false));
    assert_eq!(m.self_locked("high"), Some(false));
    assert!(m.min_held_lock_margin_mm_at("middle").unwrap() > 1.0);
    assert_eq!(m.min_held_lock_margin_mm_at("low"), None);
    // The lift is held at the end locks all the same: each event at the lock within
    // 0.2 % of its level.
    for e in m
        .valve_events
        .iter()
        .filter(|e| e.at_lock && e.mode != "middle")
    {
        assert!(e.lift_error_percent.abs() < 0.2, "{e:?}");
    }
    let t: Vec<f64> = s.switches.iter().map(|w| w.t_command_s).collect();
    assert!(t[1] < 0.75 && t[2] < 1.3 && t[4] < 1.95, "{t:?}");
}
