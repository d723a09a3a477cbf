//! Every numeric key of the reference scene at the bounds its error message states:
//! the run finishes, stops with a diagnosis, or is refused with a message (the work
//! estimate refuses what would exceed its limits) — never a crash, never more than
//! 1 GiB of memory, never more than a minute.

use std::path::Path;

use crate::common::repo;

/// One numeric leaf of the scene: its `--set` key path.
fn numeric_keys(v: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Number(_) => out.push(path.to_string()),
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                numeric_keys(x, &p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numeric_keys(x, &format!("{path}.{i}"), out);
            }
        }
        _ => {}
    }
}

struct Outcome {
    code: i32,
    stderr: String,
    peak_kib: i64,
    seconds: f64,
}

/// Runs `vvl run SCENE --set …` and measures the child's peak resident memory.
fn run(scene: &Path, sets: &[String]) -> Outcome {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_vvl"));
    cmd.current_dir(repo()).arg("run").arg(scene).arg("--quiet");
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let dir = crate::common::tempdir();
    cmd.arg("--out").arg(dir.path().join("s.json"));
    let stderr_path = dir.path().join("stderr");
    cmd.stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).unwrap());
    let t0 = std::time::Instant::now();
    let child = cmd.spawn().expect("start vvl");
    let pid = child.id() as libc::pid_t;
    // A watchdog: a run past a minute is killed (and fails the test).
    let watchdog = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_secs(60));
        // SAFETY: kill(2) on a child id; harmless if it has exited.
        unsafe { libc::kill(pid, libc::SIGKILL) };
    });
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value of the plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child, writing into the two locals.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4");
    std::mem::forget(child);
    drop(watchdog);
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -libc::WTERMSIG(status)
    };
    Outcome {
        code,
        stderr: std::fs::read_to_string(&stderr_path).unwrap_or_default(),
        peak_kib: usage.ru_maxrss,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// The bounds an error message states: `outside the allowed range [lo, hi]`, `must be
/// > 0 and at most hi`, `must be lo to hi`.
fn stated_bounds(msg: &str) -> Option<(f64, f64, bool)> {
    let num = |s: &str| s.trim().trim_end_matches(['.', ';']).parse::<f64>().ok();
    if let Some(i) = msg.find("outside the allowed range [") {
        let rest = &msg[i + "outside the allowed range [".len()..];
        let (lo, rest) = rest.split_once(',')?;
        let hi = rest.split(']').next()?;
        return Some((num(lo)?, num(hi)?, false));
    }
    if let Some(i) = msg.find("must be > 0 and at most ") {
        let hi = msg[i + "must be > 0 and at most ".len()..]
            .split_whitespace()
            .next()?;
        return Some((0.0, num(hi)?, true));
    }
    if let Some(i) = msg.find("; must be ") {
        let rest = &msg[i + "; must be ".len()..];
        let (lo, hi) = rest.split_once(" to ")?;
        return Some((num(lo)?, num(hi.split_whitespace().next()?)?, false));
    }
    None
}

#[test]
fn every_numeric_key_at_its_stated_bounds_finishes_stops_or_is_refused() {
    let scene = repo().join("scenes/reference.json");
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    let mut keys = Vec::new();
    numeric_keys(&value, "", &mut keys);
    assert!(keys.len() > 60, "{} numeric keys", keys.len());
    // One crank cycle (60 ms at 2000 rpm, a whole valve event), so that a run at a
    // bound costs little unless the bound makes it cost.
    let short = "sim.t_end_s=0.07".to_string();
    let mut unbounded = Vec::new();
    let mut report = Vec::new();
    for key in &keys {
        let base = if key == "sim.t_end_s" {
            vec![]
        } else {
            vec![short.clone()]
        };
        let probe = |x: f64| {
            let mut s = base.clone();
            s.push(format!("{key}={x:e}"));
            run(&scene, &s)
        };
        let big = probe(1e300);
        let Some((lo, hi, lo_open)) =
            stated_bounds(&big.stderr).or_else(|| stated_bounds(&probe(-1e300).stderr))
        else {
            if big.code == 0 {
                unbounded.push(key.clone());
            }
            continue;
        };
        let lo_value = if lo_open { f64::MIN_POSITIVE } else { lo };
        for x in [lo_value, hi] {
            let o = probe(x);
            report.push(format!(
                "{key}={x:e}: exit {} {:.2} s {} MiB",
                o.code,
                o.seconds,
                o.peak_kib / 1024
            ));
            assert!(
                [0, 1, 2, 3].contains(&o.code),
                "{key}={x:e}: exit {} (a crash) {}",
                o.code,
                o.stderr
            );
            assert!(!o.stderr.contains("panicked"), "{key}={x:e}: {}", o.stderr);
            if o.code != 0 {
                assert!(
                    o.stderr.contains("error:") || o.stderr.contains("stopped"),
                    "{key}={x:e}: exit {} without a message: {}",
                    o.code,
                    o.stderr
                );
            }
            assert!(
                o.peak_kib < 1024 * 1024,
                "{key}={x:e}: {} MiB",
                o.peak_kib / 1024
            );
            assert!(o.seconds < 60.0, "{key}={x:e}: {:.0} s", o.seconds);
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(
        unbounded.is_empty(),
        "numeric keys with no stated bound: {unbounded:?}"
    );
}
