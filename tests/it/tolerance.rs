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

#[test]
fn a_tolerance_study_is_reproducible_and_reports_percentiles_failures_and_correlations() {
    let dir = tempdir();
    let one = study(dir.path(), "one", "1", "0.2");
    let two = study(dir.path(), "two", "2", "0.2");
    assert_eq!(one, two, "threads changed the study");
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
