//! Geometry regression: every sprag profile in profiles/ against its golden report in
//! tests/golden/ (re-bless with `tools/bless-goldens.sh`).

use crate::common::{repo, tempdir, vvl, write};

/// Sprag cam profiles in profiles/ (JSON with `outline_mm`/`facets`, or outline CSV).
fn sprag_profiles() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(repo().join("profiles"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap_or_default();
            match p.extension().and_then(|e| e.to_str()) {
                Some("json") => text.contains("\"outline_mm\"") || text.contains("\"facets\""),
                Some("csv") => text.starts_with("x_mm,y_mm"),
                _ => false,
            }
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_profile_matches_its_golden() {
    let profiles = sprag_profiles();
    assert!(profiles.len() >= 5, "{profiles:?}");
    for p in profiles {
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        let golden = repo().join("tests/golden").join(format!("{stem}.json"));
        assert!(golden.exists(), "no golden for {}", p.display());
        // No flags: a profile that needs a geometry states it in its file.
        let args: Vec<&std::ffi::OsStr> = vec![
            "check".as_ref(),
            p.as_os_str(),
            "--expect".as_ref(),
            golden.as_os_str(),
        ];
        let r = vvl(args);
        assert!(r.stderr.contains("no differences"), "{stem}: {}", r.stderr);
        let expected = if stem.starts_with("flawed") { 1 } else { 0 };
        assert_eq!(r.code, expected, "{stem}: {}", r.stdout);
    }
}

#[test]
fn flawed_profiles_fail_for_their_reason() {
    let fails = |name: &str| -> Vec<String> {
        let r = vvl(["check", &format!("profiles/{name}.json"), "--json"]);
        assert_eq!(r.code, 1, "{name}");
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        v["checks"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| !c["ok"].as_bool().unwrap())
            .map(|c| c["name"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(fails("flawed_middle_foot_outside").contains(&"lock_at_middle_offset_deg".to_string()));
    assert!(
        fails("flawed_narrow_middle_basin").contains(&"middle_basin_clearance_deg".to_string())
    );
    assert_eq!(fails("flawed_extra_lock"), ["other_locks_count"]);
    // The reference design's profile with the same flaws, at its geometry (in its file).
    assert_eq!(
        fails("flawed_mechanism_middle_foot_outside"),
        [
            "lock_at_middle_offset_deg",
            "margin_at_middle_mm",
            "retainer_drop_min_mm",
            "middle_basin_clearance_deg"
        ]
    );
    assert_eq!(
        fails("flawed_mechanism_narrow_middle_basin"),
        ["margin_at_middle_mm", "middle_basin_clearance_deg"]
    );
}

#[test]
fn a_changed_profile_is_caught_with_every_difference_listed() {
    let dir = tempdir();
    let text = std::fs::read_to_string(repo().join("profiles/reference_sprag.json")).unwrap();
    let changed = text.replacen("\"distance_mm\": 9.0", "\"distance_mm\": 9.01", 1);
    assert_ne!(text, changed);
    let p = write(dir.path(), "reference_sprag.json", &changed);
    let golden = repo().join("tests/golden/reference_sprag.json");
    let r = vvl([
        "check".as_ref(),
        p.as_os_str(),
        "--expect".as_ref(),
        golden.as_os_str(),
    ]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("difference(s)"), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("locks[middle].retainer_mm: 9 → 9.01 (Δ +0.01 mm)"),
        "{}",
        r.stderr
    );
}

#[test]
fn a_moved_facet_is_named_by_its_lock_and_check_with_delta_and_unit_first() {
    // The middle facet 0.3 mm nearer its edge, and the profile renamed: the first lines
    // name the middle lock and its margin check, with the delta and the unit.
    let dir = tempdir();
    let text = std::fs::read_to_string(repo().join("profiles/reference_sprag.json")).unwrap();
    let renamed = text.replacen("\"name\": \"reference_sprag\"", "\"name\": \"renamed\"", 1);
    // The middle facet's end towards lower lift, −1.0 mm → −0.7 mm: its margin 1 → 0.7.
    let at = renamed.find("\"label\": \"middle\"").expect("middle facet");
    let (before, after) = renamed.split_at(at);
    let changed = format!(
        "{before}{}",
        after.replacen("\"x_lo_mm\": -1.0", "\"x_lo_mm\": -0.7", 1)
    );
    assert_ne!(changed, renamed);
    let p = write(dir.path(), "moved.json", &changed);
    let golden = repo().join("tests/golden/reference_sprag.json");
    let r = vvl([
        "check".as_ref(),
        p.as_os_str(),
        "--expect".as_ref(),
        golden.as_os_str(),
    ]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert!(
        !r.stderr.contains("profile:"),
        "the name is not compared: {}",
        r.stderr
    );
    let first = lines[1..lines.len().min(4)].join("\n");
    assert!(
        first.contains("checks[margin_at_middle_mm].value: 1 → 0.7 (Δ -0.3 mm)"),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr
            .contains("locks[middle].margin_mm: 1 → 0.7 (Δ -0.3 mm)"),
        "{}",
        r.stderr
    );
    // A geometry parameter that differs comes first, as the likely cause.
    let r = vvl([
        "check".as_ref(),
        "profiles/reference_sprag.json".as_ref(),
        "--expect".as_ref(),
        golden.as_os_str(),
        "--shift-deg".as_ref(),
        "91".as_ref(),
    ]);
    assert_eq!(r.code, 1);
    let second = r.stderr.lines().nth(1).unwrap_or("");
    assert!(
        second
            .trim_start()
            .starts_with("shift_deg: 90 → 91 (Δ +1 deg)"),
        "{}",
        r.stderr
    );
}

#[test]
fn bless_then_expect_round_trips() {
    let dir = tempdir();
    let g = dir.path().join("g.json");
    let r = vvl([
        "check".as_ref(),
        "profiles/reference_sprag.json".as_ref(),
        "--expect".as_ref(),
        g.as_os_str(),
        "--bless".as_ref(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = vvl([
        "check".as_ref(),
        "profiles/reference_sprag.json".as_ref(),
        "--expect".as_ref(),
        g.as_os_str(),
    ]);
    assert_eq!(r.code, 0);
    assert!(r.stderr.contains("no differences"));
}

#[test]
fn outline_and_facet_forms_of_the_reference_agree() {
    let a: serde_json::Value =
        serde_json::from_str(&vvl(["check", "profiles/reference_sprag.json", "--json"]).stdout)
            .unwrap();
    let b: serde_json::Value = serde_json::from_str(
        &vvl(["check", "profiles/reference_sprag_outline.csv", "--json"]).stdout,
    )
    .unwrap();
    let d: Vec<String> = vvl::record::golden::compare(&a, &b)
        .iter()
        .map(|d| d.path.clone())
        .collect();
    // The names differ, and names are not compared.
    assert!(d.is_empty(), "{d:?}");
}

#[test]
fn a_profile_carries_its_geometry_and_a_scene_or_a_flag_overrides_it() {
    let report = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["check", "profiles/mechanism_sprag.json", "--json"];
        args.extend_from_slice(extra);
        let r = vvl(args);
        assert!(r.code == 0 || r.code == 1, "{}", r.stderr);
        serde_json::from_str(&r.stdout).unwrap()
    };
    // No flags: the profile's own geometry (shift 180°), and it passes.
    let own = report(&[]);
    assert_eq!(own["shift_deg"], 180.0);
    assert_eq!(own["valid"], true, "{own}");
    // --scene: the scene's geometry and its port C dead band (±0.30°, not the default
    // actuator's ±2.73°).
    let scene = report(&["--scene", "scenes/reference.json"]);
    let band = scene["dead_band_deg"].as_f64().unwrap();
    assert!((band - 0.3001).abs() < 1e-3, "{band}");
    assert_eq!(scene["valid"], true);
    // A flag overrides both.
    let flag = report(&["--scene", "scenes/reference.json", "--shift-deg", "90"]);
    assert_eq!(flag["shift_deg"], 90.0);
    assert_eq!(flag["valid"], false);
    // A bad geometry is an input error at its key.
    let dir = crate::common::tempdir();
    let text = std::fs::read_to_string(repo().join("profiles/mechanism_sprag.json"))
        .unwrap()
        .replace("\"middle_deg\": 52.5", "\"middle_deg\": 150.0");
    let bad = crate::common::write(dir.path(), "bad_geometry.json", &text);
    let r = vvl(["check".as_ref(), bad.as_os_str()]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("geometry.middle_deg"), "{}", r.stderr);
}
