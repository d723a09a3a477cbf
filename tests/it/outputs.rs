//! Outputs never destroy data: a device or FIFO is written through, a link is followed
//! and stays a link, outputs that collide with each other or with an input, or that
//! point into a missing directory, are refused before any work (exit 2).

use crate::common::{repo, tempdir, vvl};

const SCENE: &str = "scenes/reference.json";
const PROFILE: &str = "profiles/reference_sprag.json";

/// A refused output: exit 2, the message names the flag and the reason, and nothing
/// ran (no summary on stdout).
fn refused(args: &[&str], expect: &[&str]) {
    let r = vvl(args);
    assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
    for e in expect {
        assert!(r.stderr.contains(e), "{args:?}: `{e}` not in {}", r.stderr);
    }
    assert!(r.stdout.is_empty(), "{args:?} ran: {}", r.stdout);
}

#[cfg(unix)]
#[test]
fn out_dev_stdout_writes_to_stdout_and_leaves_the_link() {
    let link = std::path::Path::new("/dev/stdout");
    let was_link = std::fs::symlink_metadata(link).is_ok_and(|m| m.file_type().is_symlink());
    let r = vvl([
        "run",
        SCENE,
        "--quiet",
        "--set",
        "sim.t_end_s=0.01",
        "--out",
        "/dev/stdout",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // stdout is the summary JSON alone; the text summary went to stderr.
    let s: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON on stdout");
    assert_eq!(s["status"], "completed");
    assert!(r.stderr.contains("completed to t"), "{}", r.stderr);
    let still = std::fs::symlink_metadata(link).is_ok_and(|m| m.file_type().is_symlink());
    assert_eq!(was_link, still, "/dev/stdout was replaced");
    // `-` is standard output too; with --json both would write there.
    let r = vvl(["check", PROFILE, "--out", "-"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON on stdout");
    assert_eq!(v["valid"], true);
    refused(
        &["check", PROFILE, "--json", "--out", "-"],
        &["--out", "standard output"],
    );
}

#[cfg(unix)]
#[test]
fn a_fifo_receives_the_output_and_stays_a_fifo() {
    let dir = tempdir();
    let fifo = dir.path().join("report.fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let r = vvl(["check", PROFILE, "--out", fifo.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let got = reader.join().unwrap();
    let v: serde_json::Value = serde_json::from_str(&got).expect("the report");
    assert_eq!(v["profile"], "reference_sprag");
    use std::os::unix::fs::FileTypeExt as _;
    let t = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(t.is_fifo(), "the FIFO was replaced");
}

#[test]
fn colliding_outputs_and_outputs_onto_inputs_are_refused_before_the_run() {
    let dir = tempdir();
    let a = dir.path().join("a.out");
    let a = a.to_str().unwrap();
    // The contact-load reference would run for seconds: an empty stdout shows it did not.
    refused(
        &["run", SCENE, "--quiet", "--out", a, "--csv", a],
        &["--csv", "same file as --out"],
    );
    assert!(!std::path::Path::new(a).exists());
    // The scene itself, through another spelling of its path.
    let scene_copy = dir.path().join("scene.json");
    let text = std::fs::read_to_string(repo().join(SCENE))
        .unwrap()
        .replace(
            "../profiles/",
            &format!("{}/", repo().join("profiles").display()),
        );
    std::fs::write(&scene_copy, &text).unwrap();
    let other_spelling = dir.path().join(".").join("scene.json");
    refused(
        &[
            "run",
            scene_copy.to_str().unwrap(),
            "--quiet",
            "--out",
            other_spelling.to_str().unwrap(),
        ],
        &["--out", "input file"],
    );
    assert_eq!(std::fs::read_to_string(&scene_copy).unwrap(), text);
    // The profile of a check, and a table the scene reads.
    let profile_before = std::fs::read(repo().join(PROFILE)).unwrap();
    refused(
        &["check", PROFILE, "--out", PROFILE],
        &["--out", "input file"],
    );
    assert_eq!(std::fs::read(repo().join(PROFILE)).unwrap(), profile_before);
    let lobe = "profiles/reference_lobe.csv";
    let lobe_before = std::fs::read(repo().join(lobe)).unwrap();
    refused(
        &["run", SCENE, "--quiet", "--csv", lobe],
        &["--csv", "input file"],
    );
    assert_eq!(std::fs::read(repo().join(lobe)).unwrap(), lobe_before);
    // A golden compared against is an input; a golden being blessed is not.
    let golden = "tests/golden/reference_sprag.json";
    refused(
        &["check", PROFILE, "--expect", golden, "--out", golden],
        &["--out", "input file"],
    );
}

#[test]
fn an_output_in_a_missing_directory_is_refused_before_the_run_and_nothing_is_written() {
    let dir = tempdir();
    let ok = dir.path().join("summary.json");
    let bad = dir.path().join("nodir/run.csv");
    refused(
        &[
            "run",
            SCENE,
            "--quiet",
            "--out",
            ok.to_str().unwrap(),
            "--csv",
            bad.to_str().unwrap(),
        ],
        &["--csv", "does not exist"],
    );
    assert!(
        !ok.exists(),
        "the valid output was written for a refused run"
    );
    refused(
        &["check", PROFILE, "--out", dir.path().to_str().unwrap()],
        &["--out", "is a directory"],
    );
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.is_empty(), "{names:?}");
}

#[cfg(unix)]
#[test]
fn a_link_is_followed_and_the_file_keeps_its_permissions() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = tempdir();
    let file = dir.path().join("report.json");
    std::fs::write(&file, "old").unwrap();
    std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600)).unwrap();
    let link = dir.path().join("latest.json");
    std::os::unix::fs::symlink(&file, &link).unwrap();
    let r = vvl(["check", PROFILE, "--out", link.to_str().unwrap()]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(v["profile"], "reference_sprag");
    let mode = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
}

/// This host's name as vvl writes it into partial-file names.
fn host() -> String {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .unwrap_or_else(|_| "host".into());
    raw.trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The partial files in `dir`.
fn partials(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".partial"))
        .collect()
}

/// Every requested output is absent or complete: the summary parses, every CSV row
/// has the header's number of fields and the file ends with a newline, the recording
/// is not empty.
fn absent_or_complete(dir: &std::path::Path) {
    let out = dir.join("s.json");
    if out.exists() {
        let text = std::fs::read_to_string(&out).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).expect("a complete summary");
    }
    let csv = dir.join("r.csv");
    if csv.exists() {
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text.ends_with('\n'), "CSV cut short");
        let mut lines = text.lines();
        let n = lines.next().expect("header").split(',').count();
        assert!(lines.all(|l| l.split(',').count() == n), "a short CSV row");
    }
    let rrd = dir.join("r.rrd");
    if rrd.exists() {
        assert!(
            std::fs::metadata(&rrd).unwrap().len() > 0,
            "empty recording"
        );
    }
}

/// A `vvl run` of the reference schedule (table load) writing three outputs into
/// `dir`, started in the background.
fn start_run(dir: &std::path::Path) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_vvl"))
        .current_dir(repo())
        .args([
            "run",
            SCENE,
            "--quiet",
            "--set",
            "load.model=\"table\"",
            "--out",
        ])
        .arg(dir.join("s.json"))
        .arg("--csv")
        .arg(dir.join("r.csv"))
        .arg("--rrd")
        .arg(dir.join("r.rrd"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start vvl")
}

/// Sends `sig` to the child (which may have finished already: then nothing happens).
fn signal(child: &std::process::Child, sig: &str) {
    let _ = std::process::Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status();
}

/// A short `vvl run` writing its summary into `dir` (it also cleans up after others).
fn short_run_into(dir: &std::path::Path) {
    let r = vvl([
        "run",
        SCENE,
        "--quiet",
        "--set",
        "sim.t_end_s=0.01",
        "--out",
        dir.join("s.json").to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// Starts a run into a fresh directory and sends it `sig` after `seconds`.
fn signalled_run(sig: &str, seconds: f64) -> (tempfile::TempDir, std::process::ExitStatus) {
    let dir = tempdir();
    let mut child = start_run(dir.path());
    std::thread::sleep(std::time::Duration::from_secs_f64(seconds));
    signal(&child, sig);
    let status = child.wait().unwrap();
    (dir, status)
}

#[cfg(target_os = "linux")]
#[test]
fn signals_at_any_moment_leave_no_partial_and_no_half_file() {
    // How long a whole run takes here, so that the signals fall across start-up, the
    // run and the writes at its end.
    let dir = tempdir();
    let t0 = std::time::Instant::now();
    let status = start_run(dir.path()).wait().unwrap();
    let whole = t0.elapsed().as_secs_f64();
    assert!(status.success());
    absent_or_complete(dir.path());
    for (sig, fractions) in [
        ("-INT", &[0.05, 0.5, 0.8, 0.9, 0.97][..]),
        ("-TERM", &[0.3, 0.85, 0.95, 1.0][..]),
    ] {
        for &f in fractions {
            let (dir, status) = signalled_run(sig, f * whole);
            let code = status.code();
            assert!(
                code == Some(130) || code == Some(0),
                "{sig} at {f}·T: exit {status:?}"
            );
            assert!(
                partials(dir.path()).is_empty(),
                "{sig} at {f}·T left {:?}",
                partials(dir.path())
            );
            absent_or_complete(dir.path());
        }
    }
    // SIGKILL runs no handler: at most the one partial being written is left, and the
    // next run into the directory removes it.
    for f in [0.3, 0.8, 0.9, 0.95, 1.0] {
        let (dir, _) = signalled_run("-KILL", f * whole);
        let left = partials(dir.path());
        assert!(left.len() <= 1, "SIGKILL at {f}·T left {left:?}");
        absent_or_complete(dir.path());
        short_run_into(dir.path());
        assert!(
            partials(dir.path()).is_empty(),
            "not cleaned: {:?}",
            partials(dir.path())
        );
    }
}

#[cfg(target_os = "linux")]
#[test]
fn the_next_run_removes_partials_of_dead_processes_only() {
    let dir = tempdir();
    // A process id that no longer exists, and one that does (this test's).
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let dead = gone.id();
    gone.wait().unwrap();
    let stale = format!(".vvl-{}-{dead}-AbC123.partial", host());
    let live = format!(".vvl-{}-{}-XyZ789.partial", host(), std::process::id());
    let other_host = format!(".vvl-elsewhere-{dead}-Qrs456.partial");
    for n in [&stale, &live, &other_host] {
        std::fs::write(dir.path().join(n), "half").unwrap();
    }
    short_run_into(dir.path());
    let mut left = partials(dir.path());
    left.sort();
    let mut expect = vec![live.clone(), other_host.clone()];
    expect.sort();
    assert_eq!(
        left, expect,
        "only the dead process's partial of this host goes"
    );
}

#[cfg(target_os = "linux")]
#[test]
fn concurrent_runs_wait_for_each_others_writes() {
    // Another run holding the directory's lock: this run finishes its simulation,
    // then waits; its outputs appear only after the lock is released.
    let dir = tempdir();
    let held = std::fs::File::open(dir.path()).unwrap();
    held.lock().unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_vvl"))
        .current_dir(repo())
        .args([
            "run",
            SCENE,
            "--quiet",
            "--set",
            "sim.t_end_s=0.01",
            "--out",
        ])
        .arg(dir.path().join("s.json"))
        .arg("--csv")
        .arg(dir.path().join("r.csv"))
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    assert!(
        child.try_wait().unwrap().is_none(),
        "did not wait for the lock"
    );
    assert!(!dir.path().join("s.json").exists() && !dir.path().join("r.csv").exists());
    held.unlock().unwrap();
    let status = child.wait().unwrap();
    assert!(status.success());
    assert!(dir.path().join("s.json").exists() && dir.path().join("r.csv").exists());
    absent_or_complete(dir.path());
}

#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_during_a_long_run_writes_complete_outputs_marked_interrupted() {
    // The reference with the contact load, run on to 30 s (about 10 s of wall time
    // here; the 6.1 s schedule alone took 1.5–2.5 s by 2026-12-20, which let the
    // interrupt arrive after the simulation, during the writing).
    let dir = tempdir();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_vvl"))
        .current_dir(repo())
        .args(["run", SCENE, "--set", "sim.t_end_s=30", "--out"])
        .arg(dir.path().join("s.json"))
        .arg("--csv")
        .arg(dir.path().join("r.csv"))
        .arg("--rrd")
        .arg(dir.path().join("r.rrd"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    signal(&child, "-INT");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted at t ="), "{stderr}");
    assert!(partials(dir.path()).is_empty());
    absent_or_complete(dir.path());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "interrupted");
    assert_eq!(s["verdict"]["pass"], false);
    let t_end = s["t_end_s"].as_f64().unwrap();
    assert!(t_end > 0.0 && t_end < 30.0, "{t_end}");
    // The CSV holds every row up to the summary's end, and not one more.
    let csv = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // (The summary writes the time as the decimal of its output row.)
    assert!((last_t - t_end).abs() < 1e-9, "{last_t} vs {t_end}");
    if let Some(py) = crate::common::rerun_python() {
        crate::common::rrd_verify(&py, &dir.path().join("r.rrd"));
    }
}
