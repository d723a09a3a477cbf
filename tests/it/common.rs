//! Shared helpers: running the binary, temporary files, the Python reader.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Output of one `vvl` run.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs the `vvl` binary with `args`.
pub fn vvl<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = Command::new(env!("CARGO_BIN_EXE_vvl"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("run vvl");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory (removed on drop).
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// The Python interpreter that has `rerun-sdk` (see .ci/run), or None. Under CI a
/// missing reader is a failure, not a skip.
pub fn rerun_python() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("VVL_PYTHON").map(PathBuf::from),
        std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/vvl-py/bin/python")),
    ];
    for c in candidates.into_iter().flatten() {
        let ok = Command::new(&c)
            .args([
                "-c",
                "import rerun, sys; sys.exit(0 if rerun.__version__ == '0.36.3' else 1)",
            ])
            .env("RERUN_ANALYTICS", "off")
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            return Some(c);
        }
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI: the rerun-sdk 0.36.3 reader is missing (.ci/run installs it into ~/.cache/vvl-py or VVL_PYTHON)"
    );
    eprintln!("SKIPPED: rerun-sdk 0.36.3 not installed; run `bash .ci/run` once or set VVL_PYTHON");
    None
}

/// `rerun rrd verify FILE` with the reader's CLI; panics with its stderr on failure.
pub fn rrd_verify(py: &Path, rrd: &Path) {
    let v = Command::new(py.with_file_name("rerun"))
        .args(["rrd", "verify"])
        .arg(rrd)
        .env("CI", "1")
        .output()
        .expect("rerun rrd verify");
    assert!(
        v.status.success(),
        "rrd verify: {}",
        String::from_utf8_lossy(&v.stderr)
    );
}

/// `tools/rrd_read.py FILE --values …` parsed (see the tool's docs for the layout).
pub fn rrd_read(py: &Path, rrd: &Path, values: &[&str]) -> serde_json::Value {
    let mut cmd = Command::new(py);
    cmd.arg(repo().join("tools/rrd_read.py")).arg(rrd);
    if !values.is_empty() {
        cmd.arg("--values").args(values);
    }
    let out = cmd
        .env("RERUN_ANALYTICS", "off")
        .output()
        .expect("rrd_read.py");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("rrd_read.py JSON")
}

/// The values of the scalar series `path` in an [`rrd_read`] dump, one per row.
pub fn scalar_series(dump: &serde_json::Value, path: &str) -> Vec<f64> {
    let cols = dump["values"][path]["columns"]
        .as_object()
        .unwrap_or_else(|| panic!("no values read for {path}"));
    let name = cols
        .keys()
        .find(|k| k.contains("scalars") || k.contains("Scalar"))
        .unwrap_or_else(|| panic!("{path} has no scalar column"));
    cols[name]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c[0].as_f64().unwrap())
        .collect()
}
