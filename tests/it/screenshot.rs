//! Recordings rendered by the real Rerun viewer, headless (`tools/screenshot.sh`): the
//! reference mechanism at the peak of a valve event, with its contact force arrows
//! visible (found by their colour), and the self-lock view of `vvl check`.

use std::path::Path;
use std::process::Command;

use crate::common::{repo, rerun_python, tempdir, vvl};

/// The peak of the valve event at the middle lock after the first switch (low →
/// middle): the events open every 60 ms from 0.01 s at 2000 rpm, 18.5 ms long.
const PEAK_S: f64 = 0.4965;

/// Renders `rrd` to `png` at 1280×720 (a 2560×1440 PNG).
fn render(py: &Path, rrd: &Path, png: &Path, runtime: &Path) {
    let shot = Command::new("bash")
        .arg(repo().join("tools/screenshot.sh"))
        .arg(rrd)
        .arg(png)
        .arg("1280x720")
        .env("VVL_PYTHON", py)
        .env("XDG_RUNTIME_DIR", runtime)
        .output()
        .expect("tools/screenshot.sh");
    assert!(
        shot.status.success(),
        "screenshot failed (needs mesa-vulkan-drivers, libvulkan1; .ci/run installs them): {}",
        String::from_utf8_lossy(&shot.stderr)
    );
}

/// Width, height, grey-level variance, and the pixels of the force arrows' magenta in
/// the mechanism view (the upper left: 60 % of the width, 6–58 % of the height).
fn stats(py: &Path, png: &Path) -> [f64; 4] {
    let out = Command::new(py)
        .args([
            "-c",
            "import sys\n\
             from PIL import Image, ImageStat\n\
             im = Image.open(sys.argv[1]).convert('RGB'); w, h = im.size\n\
             v = ImageStat.Stat(im.convert('L')).var[0]\n\
             box = im.crop((0, int(h * 0.06), int(w * 0.6), int(h * 0.58)))\n\
             px = box.tobytes()\n\
             n = sum(1 for i in range(0, len(px), 3) if px[i] > 200 and px[i + 2] > 200 and px[i + 1] < 80)\n\
             print(w, h, v, n)",
        ])
        .arg(png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Vec<f64> = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    [v[0], v[1], v[2], v[3]]
}

/// Keeps a rendered PNG as a test artefact next to the build.
fn keep(png: &Path, name: &str) {
    let to = std::path::PathBuf::from(env!("CARGO_BIN_EXE_vvl")).with_file_name(name);
    let _ = std::fs::copy(png, to);
}

#[test]
fn mechanism_run_renders_in_the_viewer_with_force_arrows_at_a_valve_peak() {
    let Some(py) = rerun_python() else { return };
    let dir = tempdir();
    let rrd = dir.path().join("reference.rrd");
    let png = dir.path().join("reference.png");
    let summary = dir.path().join("reference.json");
    // The first switch (low → middle) with the contact load; the recording from the
    // peak of a valve event at the middle lock, where the viewer opens it.
    let r = vvl([
        "run",
        "scenes/reference.json",
        "--quiet",
        "--set",
        "sim.t_end_s=0.6",
        "--record-from",
        &PEAK_S.to_string(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--out",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let event = s["mechanism"]["valve_events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| {
            e["t_open_s"].as_f64().unwrap() <= PEAK_S && PEAK_S <= e["t_close_s"].as_f64().unwrap()
        })
        .expect("a valve event at PEAK_S");
    assert_eq!(event["mode"], "middle", "{event}");
    let (open, close) = (
        event["t_open_s"].as_f64().unwrap(),
        event["t_close_s"].as_f64().unwrap(),
    );
    assert!(
        (PEAK_S - 0.5 * (open + close)).abs() < 1e-3,
        "not the event's middle: {event}"
    );
    render(&py, &rrd, &png, dir.path());
    let [w, h, var, magenta] = stats(&py, &png);
    assert_eq!((w, h), (2560.0, 1440.0), "PNG size");
    assert!(
        var > 100.0,
        "the screenshot looks blank: grey-level variance {var}"
    );
    // The arrows of the lobe's, the tappet's and the sprag cam's forces: about 530
    // pixels at the peak; with the valve closed (at 0.52 s) 28 remain (the small
    // retainer preload's arrows).
    assert!(
        magenta > 200.0,
        "no force arrows in the mechanism view: {magenta} magenta pixels"
    );
    keep(&png, "mechanism-run.png");
}

#[test]
fn the_checks_self_lock_view_renders_in_the_viewer() {
    let Some(py) = rerun_python() else { return };
    let dir = tempdir();
    let rrd = dir.path().join("check.rrd");
    let png = dir.path().join("check.png");
    let r = vvl([
        "check",
        "profiles/mechanism_sprag.json",
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    render(&py, &rrd, &png, dir.path());
    let [w, h, var, _] = stats(&py, &png);
    assert_eq!((w, h), (2560.0, 1440.0), "PNG size");
    assert!(
        var > 100.0,
        "the screenshot looks blank: grey-level variance {var}"
    );
    keep(&png, "check-self-lock.png");
}
