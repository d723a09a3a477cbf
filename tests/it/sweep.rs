//! `vvl sweep` and `vvl merge`: a grid equals the single runs, shards merge to the whole,
//! an interrupted sweep resumes to the whole, a bad sample is a row, Monte Carlo is
//! reproducible whatever the threads.

use std::path::Path;

use crate::common::{tempdir, vvl};

const SCENE: &str = "scenes/reference.json";

/// The arguments of `vvl sweep` of the reference with the table load over 1.4 s (two
/// switches), `extra` added, its output at `out`.
fn sweep_args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "sweep",
        SCENE,
        "--quiet",
        "--set",
        "load.model=\"table\"",
        "--set",
        "sim.t_end_s=1.4",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(out.to_string_lossy().into_owned());
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// Runs [`sweep_args`].
fn sweep(out: &Path, extra: &[&str]) -> crate::common::Run {
    vvl(sweep_args(out, extra))
}

/// The lines of a sweep's CSV after its header, sorted by index.
fn sorted_rows(path: &Path) -> (String, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().to_string();
    let mut rows: Vec<String> = lines.map(String::from).collect();
    rows.sort_by_key(|l| l.split(',').next().unwrap().parse::<usize>().unwrap());
    (head, rows)
}

const GRID: [&str; 4] = [
    "--vary",
    "hydraulics.supply_pressure_mpa_g=0.15..0.25:2",
    "--vary",
    "hydraulics.oil_temperature_c=60,90",
];

#[test]
fn a_2x2_grid_gives_the_rows_of_four_single_runs() {
    let dir = tempdir();
    let out = dir.path().join("grid.csv");
    let r = sweep(&out, &GRID);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (head, rows) = sorted_rows(&out);
    let cols: Vec<&str> = head.split(',').collect();
    assert_eq!(rows.len(), 4);
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let expected = [
        ("0.15", "60"),
        ("0.15", "90"),
        ("0.25", "60"),
        ("0.25", "90"),
    ];
    for (row, (p, t)) in rows.iter().zip(expected) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[col("hydraulics.supply_pressure_mpa_g")], p);
        assert_eq!(cells[col("hydraulics.oil_temperature_c")], t);
        assert_eq!(cells[col("status")], "ok");
        // The same run by hand.
        let one = vvl([
            "run",
            SCENE,
            "--quiet",
            "--json",
            "--set",
            "load.model=\"table\"",
            "--set",
            "sim.t_end_s=1.4",
            "--set",
            &format!("hydraulics.supply_pressure_mpa_g={p}"),
            "--set",
            &format!("hydraulics.oil_temperature_c={t}"),
        ]);
        assert_eq!(one.code, 0, "{}", one.stderr);
        let s: serde_json::Value = serde_json::from_str(&one.stdout).unwrap();
        let w = &s["switches"][0];
        assert_eq!(
            cells[col("sw1_low_middle_response_s")],
            vvl::record::cell(w["response_s"].as_f64().unwrap())
        );
        assert_eq!(cells[col("sw1_low_middle_reached")], "1");
        assert_eq!(cells[col("sw2_middle_high_reached")], "0", "no time left");
        assert_eq!(
            cells[col("peak_pressure_mpa_g")],
            vvl::record::cell(s["peak_pressure_mpa_g"].as_f64().unwrap())
        );
        assert_eq!(
            cells[col("verdict_pass")],
            if s["verdict"]["pass"] == true {
                "1"
            } else {
                "0"
            }
        );
    }
}

#[test]
fn three_shards_merged_equal_the_whole_sweep_and_an_interrupted_sweep_resumes_to_it() {
    let dir = tempdir();
    let vary = [
        "--vary",
        "hydraulics.supply_pressure_mpa_g=0.12..0.24:4",
        "--vary",
        "hydraulics.clearance_axial_um=45,55",
    ];
    let whole = dir.path().join("whole.csv");
    let r = sweep(&whole, &vary);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut parts = Vec::new();
    for k in 1..=3 {
        let p = dir.path().join(format!("shard{k}.csv"));
        let shard = format!("{k}/3");
        let mut a = vary.to_vec();
        a.extend(["--shard", &shard]);
        let r = sweep(&p, &a);
        assert_eq!(r.code, 0, "{}", r.stderr);
        parts.push(p);
    }
    let merged = dir.path().join("merged.csv");
    let mut a = vec!["merge".to_string()];
    a.extend(parts.iter().map(|p| p.to_string_lossy().into_owned()));
    a.extend(["--out".into(), merged.to_string_lossy().into_owned()]);
    let r = vvl(a);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (h, mut w) = sorted_rows(&whole);
    assert_eq!(w.len(), 8);
    let mut expected = h.clone() + "\n";
    for l in &w {
        expected += l;
        expected += "\n";
    }
    assert_eq!(
        std::fs::read_to_string(&merged).unwrap(),
        expected,
        "merged shards"
    );

    // Interrupted: the header, three rows and a line cut off by a kill.
    let resumed = dir.path().join("resumed.csv");
    let text = std::fs::read_to_string(&whole).unwrap();
    let keep: Vec<&str> = text.lines().take(4).collect();
    let cut = &text.lines().nth(4).unwrap()[..10];
    std::fs::write(&resumed, keep.join("\n") + "\n" + cut).unwrap();
    let mut a = vary.to_vec();
    a.push("--resume");
    let r = sweep(&resumed, &a);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (h2, r2) = sorted_rows(&resumed);
    assert_eq!(h2, h);
    assert_eq!(r2, w, "resumed sweep");
    // A resume of another sweep's output is refused, and leaves it alone.
    let before = std::fs::read(&resumed).unwrap();
    let r = sweep(
        &resumed,
        &["--vary", "hydraulics.oil_temperature_c=60,90", "--resume"],
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("another sweep"), "{}", r.stderr);
    assert_eq!(std::fs::read(&resumed).unwrap(), before);
    w.clear();
}

#[test]
fn a_sweep_interrupted_by_a_signal_keeps_whole_rows_and_resumes() {
    let dir = tempdir();
    let out = dir.path().join("sig.csv");
    let vary = [
        "--vary",
        "hydraulics.supply_pressure_mpa_g=0.1..0.3:12",
        "--threads",
        "1",
    ];
    let args = sweep_args(&out, &vary);
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_vvl"))
        .current_dir(crate::common::repo())
        .args(&args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait for a few rows, then SIGINT.
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&out).map_or(0, |t| t.lines().count()) < 4
        && t0.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let mut child = child;
    let status = child.wait().unwrap();
    let (_, rows) = sorted_rows(&out);
    assert!(!rows.is_empty());
    if status.code() == Some(130) {
        assert!(rows.len() < 12, "interrupted, yet every row");
    }
    // Every row kept is whole: the right number of cells.
    let head_cells = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split(',')
        .count();
    for r in &rows {
        assert_eq!(r.split(',').count(), head_cells, "{r}");
    }
    let mut a = vary.to_vec();
    a.push("--resume");
    let r = sweep(&out, &a);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (_, all) = sorted_rows(&out);
    assert_eq!(all.len(), 12);
    let indices: Vec<usize> = all
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(indices, (0..12).collect::<Vec<_>>());
}

#[test]
fn a_bad_sample_is_a_row_with_its_error_and_the_sweep_goes_on() {
    let dir = tempdir();
    let out = dir.path().join("bad.csv");
    // A 20 % wider shoe leaves no room for the 105° swing: that scene is refused.
    let r = sweep(
        &out,
        &["--vary", "hydraulics.rotor.shoe_width_mm=6.2,7.44,5"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (head, rows) = sorted_rows(&out);
    let cols: Vec<&str> = head.split(',').collect();
    let status = cols.iter().position(|c| *c == "status").unwrap();
    let mut rdr = csv::Reader::from_path(&out).unwrap();
    let recs: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    let by_value = |v: &str| recs.iter().find(|r| &r[1] == v).unwrap().clone();
    assert_eq!(&by_value("6.2")[status], "ok");
    assert_eq!(&by_value("5")[status], "ok");
    let bad = by_value("7.44");
    assert_eq!(&bad[status], "invalid");
    assert!(
        bad[status + 1].contains("does not fit the rotor"),
        "{:?}",
        bad
    );
    // A misspelt key fails the sweep before any run.
    let r = sweep(
        &dir.path().join("typo.csv"),
        &["--vary", "hydraulics.supply_presure=0.1,0.2"],
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
}

#[test]
fn monte_carlo_with_a_seed_is_the_same_whatever_the_threads_and_differs_with_the_seed() {
    let dir = tempdir();
    let mc = |name: &str, seed: &str, threads: &str| {
        let out = dir.path().join(name);
        let r = sweep(
            &out,
            &[
                "--samples",
                "6",
                "--seed",
                seed,
                "--dist",
                "hydraulics.supply_pressure_mpa_g=normal(0.2,0.02)",
                "--dist",
                "hydraulics.oil_temperature_c=uniform(60,100)",
                "--threads",
                threads,
            ],
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
        sorted_rows(&out)
    };
    let one = mc("t1.csv", "7", "1");
    let two = mc("t2.csv", "7", "2");
    assert_eq!(one, two, "threads changed the samples");
    let other = mc("s8.csv", "8", "2");
    assert_ne!(one.1, other.1, "another seed, the same samples");
    // The draws lie where their distributions put them.
    for r in &one.1 {
        let c: Vec<&str> = r.split(',').collect();
        let p: f64 = c[1].parse().unwrap();
        let t: f64 = c[2].parse().unwrap();
        assert!((0.1..0.3).contains(&p), "{p}");
        assert!((60.0..100.0).contains(&t), "{t}");
    }
}
