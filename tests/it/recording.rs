//! Recordings read back with the independent reader (rerun-sdk 0.36.3 from PyPI).

use crate::common::{rerun_python, rrd_read, rrd_verify, tempdir, vvl};

#[test]
fn check_recording_reads_back_with_the_documented_entities() {
    let Some(py) = rerun_python() else { return };
    let dir = tempdir();
    let rrd = dir.path().join("check.rrd");
    let r = vvl([
        "check".as_ref(),
        "profiles/reference_sprag.json".as_ref(),
        "--rrd".as_ref(),
        rrd.as_os_str(),
        "--step-deg".as_ref(),
        "0.5".as_ref(),
        "--json".as_ref(),
        "--samples".as_ref(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let report: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let samples = report["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 211);

    // `rerun rrd verify` passes.
    rrd_verify(&py, &rrd);

    let dump = rrd_read(
        &py,
        &rrd,
        &[
            "plots/retainer_mm",
            "plots/arm_mm",
            "self_lock/locked",
            "self_lock/foot",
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
        "plots/retainer_mm",
        "plots/arm_mm",
        "events",
    ] {
        assert!(
            ents.contains_key(p),
            "missing entity {p}: {:?}",
            ents.keys().collect::<Vec<_>>()
        );
    }
    assert_eq!(ents["mechanism/sprag_cam/outline"]["static_rows"], 1);
    assert_eq!(
        ents["plots/retainer_mm"]["rows"].as_u64().unwrap() as usize,
        samples.len()
    );
    assert!(
        ents["plots/retainer_mm"]["timelines"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t == "swing")
    );

    let vals = &dump["values"];
    let col = |ent: &str| -> Vec<serde_json::Value> {
        let c = vals[ent]["columns"].as_object().unwrap();
        let (_, v) = c.iter().find(|(k, _)| !k.contains("Indicator")).unwrap();
        v.as_array().unwrap().clone()
    };
    let h = col("plots/retainer_mm");
    let x = col("plots/arm_mm");
    let locked = col("self_lock/locked");
    let swing = vals["plots/retainer_mm"]["time"]["swing"]
        .as_array()
        .unwrap();
    for (i, s) in samples.iter().enumerate() {
        let hv = h[i][0].as_f64().unwrap();
        assert!(
            (hv - s["retainer_mm"].as_f64().unwrap()).abs() < 1e-12,
            "sample {i}"
        );
        assert!((x[i][0].as_f64().unwrap() - s["arm_mm"].as_f64().unwrap()).abs() < 1e-12);
        assert_eq!(
            locked[i][0].as_f64().unwrap() == 1.0,
            s["locked"].as_bool().unwrap()
        );
        let tick = (s["theta_deg"].as_f64().unwrap() * 1000.0).round() as i64;
        assert_eq!(swing[i].as_i64().unwrap(), tick);
    }
    // The foot is h·s with s = (0, 1).
    let foot = col("self_lock/foot");
    let f0 = foot[0][0].as_array().unwrap();
    assert!(f0[0].as_f64().unwrap().abs() < 1e-4);
    assert!((f0[1].as_f64().unwrap() - samples[0]["retainer_mm"].as_f64().unwrap()).abs() < 1e-4);
}
