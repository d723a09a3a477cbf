//! `vvl validate`: the reference profile passes in the reference design; each flawed
//! profile of profiles/ fails for the reason it was made to show.

use crate::common::{tempdir, vvl};

#[test]
fn the_reference_profile_passes_in_the_reference_design() {
    let dir = tempdir();
    let (json, md) = (dir.path().join("v.json"), dir.path().join("v.md"));
    let r = vvl([
        "validate",
        "profiles/mechanism_sprag.json",
        "--scene",
        "scenes/reference.json",
        "--samples",
        "2",
        "--out",
        json.to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}\n{}", r.stdout, r.stderr);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["pass"], true);
    let names: Vec<&str> = v["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    for n in [
        "geometry.margin_at_middle_mm",
        "switching.0.2_mpa_g",
        "switching.0.1_mpa_g",
        "tolerance",
    ] {
        assert!(names.contains(&n), "{n} missing: {names:?}");
    }
    assert!(
        v["criteria"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["ok"] == true)
    );
    // The tolerance criterion varies what `vvl tolerance` varies: 4 operating
    // conditions and clearances, 5 friction coefficients, 5 facets × (distance, angle),
    // an ovality and a tri-lobing × (cos, sin).
    let tol = v["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "tolerance")
        .unwrap();
    assert!(
        tol["detail"]
            .as_str()
            .unwrap()
            .contains("23 parameters varied as in `vvl tolerance`"),
        "{tol}"
    );
    let page = std::fs::read_to_string(&md).unwrap();
    assert!(page.contains("**PASS**"), "{page}");
}

/// The names of a report's criteria whose `ok` is `ok` (false: failed; null: not
/// evaluated).
fn criteria_with(v: &serde_json::Value, ok: serde_json::Value) -> Vec<&str> {
    v["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["ok"] == ok)
        .map(|c| c["name"].as_str().unwrap())
        .collect()
}

#[test]
fn each_flawed_profile_fails_for_its_reason() {
    for (profile, reason) in [
        ("flawed_extra_lock", "geometry.other_locks_count"),
        ("flawed_middle_foot_outside", "geometry.margin_at_middle_mm"),
        (
            "flawed_narrow_middle_basin",
            "geometry.middle_basin_clearance_deg",
        ),
    ] {
        let r = vvl(["validate", &format!("profiles/{profile}.json"), "--json"]);
        assert_eq!(r.code, 1, "{profile}: {}", r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(v["pass"], false);
        let failed = criteria_with(&v, false.into());
        assert!(
            failed.contains(&reason),
            "{profile}: fails {failed:?}, not {reason}"
        );
    }
    // The reference design's profile with a flaw, validated in the reference design:
    // exactly the criteria of its flaw fail (the rest of the geometry holds), and it is
    // not run.
    for (profile, reasons) in [
        (
            "flawed_mechanism_middle_foot_outside",
            &[
                "geometry.lock_at_middle_offset_deg",
                "geometry.margin_at_middle_mm",
                "geometry.retainer_drop_min_mm",
                "geometry.middle_basin_clearance_deg",
            ][..],
        ),
        (
            "flawed_mechanism_narrow_middle_basin",
            &[
                "geometry.margin_at_middle_mm",
                "geometry.middle_basin_clearance_deg",
            ][..],
        ),
    ] {
        let r = vvl([
            "validate",
            &format!("profiles/{profile}.json"),
            "--scene",
            "scenes/reference.json",
            "--json",
        ]);
        assert_eq!(r.code, 1, "{profile}: {}", r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(criteria_with(&v, false.into()), reasons, "{profile}");
        assert_eq!(
            criteria_with(&v, serde_json::Value::Null),
            ["switching", "tolerance"],
            "{profile}"
        );
    }
    // In the reference design the flawed geometry is not run, and says why.
    let r = vvl([
        "validate",
        "profiles/flawed_extra_lock.json",
        "--scene",
        "scenes/reference.json",
        "--json",
    ]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let switching = v["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "switching")
        .unwrap();
    assert!(switching["ok"].is_null());
    assert!(switching["detail"].as_str().unwrap().contains("not run"));
    // Bad input: exit 2.
    assert_eq!(vvl(["validate", "profiles/nope.json"]).code, 2);
}
