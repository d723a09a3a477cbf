//! Output files that never destroy data.
//!
//! Where an output goes depends on what its path names ([`resolve`]):
//!
//! * `-` — standard output;
//! * a regular file, or a new name in an existing directory — written to a temporary
//!   file beside it (`.vvl-*.partial`), synced, then renamed over it, so a reader never
//!   sees a half-written file and an old file survives a failed write; an existing
//!   file keeps its permissions;
//! * a symbolic link — resolved first: the file it points to is replaced as above and
//!   the link stays a link (a link to a device or FIFO is written through);
//! * anything else that exists (a character device such as `/dev/stdout` or
//!   `/dev/null`, a FIFO, a socket) — opened and written through, never replaced.
//!
//! [`check_outputs`] checks a command's outputs before it does any work: each
//! directory exists and is writable, no two outputs are the same file, no output is
//! one of the files the command reads (by file identity, so links and `..` do not hide
//! it), at most one output goes to standard output. Its errors are input errors (exit
//! 2) naming the flag and the path.
//!
//! Partial files are named `.vvl-<host>-<pid>-<random>.partial`. A normal exit, an
//! error or a panic removes them (their guards); on SIGINT, SIGTERM or SIGHUP the
//! binary removes its own ([`remove_own_partials`]) before it exits; a process killed
//! outright (SIGKILL, power loss) leaves at most the one it was writing, which the next
//! `check_outputs` into that directory removes ([`remove_stale_partials`]: files of
//! this host whose process no longer exists).
//!
//! [`lock_outputs`] serialises the final writes of concurrent runs: it holds an
//! exclusive lock on each output directory while a command moves its outputs into
//! place, so two runs onto the same outputs leave all of one run's files, never the
//! summary of one beside the CSV of the other.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A temporary-file builder whose files get the permissions of an ordinary new file
/// (0666 less the umask) instead of tempfile's private 0600.
fn builder() -> tempfile::Builder<'static, 'static> {
    let mut b = tempfile::Builder::new();
    b.prefix(own_prefix()).suffix(PARTIAL_SUFFIX);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b
}

/// The ending of every partial file's name.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// This machine's name as it appears in partial-file names (letters, digits, `.` and
/// `_`; anything else becomes `_`).
fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| std::fs::read_to_string("/etc/hostname"))
            .unwrap_or_else(|_| "host".into());
        let h: String = raw
            .trim()
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if h.is_empty() { "host".into() } else { h }
    })
}

/// The name prefix of this process's partial files.
fn own_prefix() -> &'static str {
    static PREFIX: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    PREFIX.get_or_init(|| format!(".vvl-{}-{}-", host(), std::process::id()))
}

/// The host and process id in a partial file's name, if it is one.
fn partial_owner(name: &str) -> Option<(&str, u32)> {
    let inner = name.strip_prefix(".vvl-")?.strip_suffix(PARTIAL_SUFFIX)?;
    let mut parts = inner.rsplitn(3, '-');
    let _random = parts.next()?;
    let pid = parts.next()?.parse().ok()?;
    let host = parts.next()?;
    Some((host, pid))
}

/// Whether process `pid` of this host exists (Linux: `/proc/<pid>`; elsewhere it is
/// taken to exist, so nothing is removed).
fn process_exists(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes this process's partial files in `dirs` (for the signal handler: no
/// destructor runs when the process exits from a signal). Returns how many.
pub fn remove_own_partials(dirs: &[PathBuf]) -> usize {
    remove_partials(dirs, |name| name.starts_with(own_prefix()))
}

/// Removes partial files in `dir` left by processes of this host that no longer exist
/// (a run killed outright). Returns how many.
pub fn remove_stale_partials(dir: &Path) -> usize {
    remove_partials(&[dir.to_path_buf()], |name| {
        partial_owner(name).is_some_and(|(h, pid)| {
            h == host() && pid != std::process::id() && !process_exists(pid)
        })
    })
}

fn remove_partials(dirs: &[PathBuf], pick: impl Fn(&str) -> bool) -> usize {
    let mut n = 0;
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(name) = name.to_str() else { continue };
            if pick(name) && std::fs::remove_file(e.path()).is_ok() {
                n += 1;
            }
        }
    }
    n
}

/// The directories where a command's partial files can be: each regular-file
/// output's directory, and the system's temporary directory (staged recordings for
/// outputs that are not regular files).
pub fn partial_dirs(dests: &[Destination]) -> Vec<PathBuf> {
    let mut dirs = file_dirs(dests);
    dirs.push(std::env::temp_dir());
    dirs.sort();
    dirs.dedup();
    dirs
}

/// The directories of the regular-file outputs, sorted, each once.
fn file_dirs(dests: &[Destination]) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = dests
        .iter()
        .filter_map(|d| match d {
            Destination::File { path, .. } => Some(dir_of(path).to_path_buf()),
            _ => None,
        })
        .collect();
    dirs.sort();
    dirs.dedup();
    dirs
}

/// Exclusive locks on output directories, released on drop.
#[derive(Debug)]
pub struct OutputLock {
    _dirs: Vec<std::fs::File>,
}

/// Waits for and takes an exclusive lock on every directory of a regular-file output
/// (in sorted order, so two commands cannot deadlock). Hold it while the outputs are
/// moved into place.
pub fn lock_outputs(dests: &[Destination]) -> Result<OutputLock> {
    let mut held = Vec::new();
    for dir in file_dirs(dests) {
        let f = std::fs::File::open(&dir).map_err(|e| write_err(&dir, &e))?;
        f.lock()
            .map_err(|e| write_err(&dir, &format!("cannot lock the directory: {e}")))?;
        held.push(f);
    }
    Ok(OutputLock { _dirs: held })
}

fn dir_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Where an output path leads.
#[derive(Debug, Clone, PartialEq)]
pub enum Destination {
    /// Standard output (`-`).
    Stdout,
    /// A regular file (existing or new) at this path, links resolved: replaced
    /// atomically; `existing` holds the permissions to keep.
    File {
        /// The file's real path.
        path: PathBuf,
        /// The existing file's permissions, if it exists.
        existing: Option<std::fs::Permissions>,
    },
    /// Something that is not a regular file (device, FIFO, socket): written through.
    Through(PathBuf),
}

fn write_err(path: &Path, e: &dyn std::fmt::Display) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Where `path` leads (see the module docs). Errors: a directory, a directory that
/// does not exist, a link to nowhere whose directory does not exist.
pub fn resolve(path: &Path) -> Result<Destination> {
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => {
            let real = std::fs::canonicalize(path).map_err(|e| write_err(path, &e))?;
            Ok(Destination::File {
                path: real,
                existing: Some(m.permissions()),
            })
        }
        Ok(m) if m.is_dir() => Err(write_err(path, &"is a directory")),
        Ok(_) => Ok(Destination::Through(path.to_path_buf())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A new file — or a link to a file not there yet: the link's target.
            let mut target = path.to_path_buf();
            for _ in 0..40 {
                match std::fs::read_link(&target) {
                    Ok(next) => target = dir_of(&target).join(next),
                    Err(_) => break,
                }
            }
            let dir = dir_of(&target);
            let dir = std::fs::canonicalize(dir).map_err(|_| {
                write_err(
                    path,
                    &format!("the directory {} does not exist", dir.display()),
                )
            })?;
            if !dir.is_dir() {
                return Err(write_err(
                    path,
                    &format!("{} is not a directory", dir.display()),
                ));
            }
            let name = target
                .file_name()
                .ok_or_else(|| write_err(path, &"names no file"))?;
            Ok(Destination::File {
                path: dir.join(name),
                existing: None,
            })
        }
        Err(e) => Err(write_err(path, &e)),
    }
}

/// Writes `bytes` to the output `path` (see the module docs): atomically for a
/// regular file, through for a device or FIFO, to standard output for `-`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    match resolve(path)? {
        Destination::Stdout => {
            let mut out = std::io::stdout().lock();
            match out.write_all(bytes).and_then(|()| out.flush()) {
                // A closed pipe (`… | head`) is the reader's choice, not a failure.
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(write_err(path, &e)),
                _ => Ok(()),
            }
        }
        Destination::Through(p) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .map_err(|e| write_err(path, &e))?;
            f.write_all(bytes)
                .and_then(|()| f.flush())
                .map_err(|e| write_err(path, &e))
        }
        Destination::File {
            path: real,
            existing,
        } => {
            let mut tmp = builder()
                .tempfile_in(dir_of(&real))
                .map_err(|e| write_err(path, &e))?;
            tmp.write_all(bytes).map_err(|e| write_err(path, &e))?;
            if let Some(perm) = existing {
                tmp.as_file()
                    .set_permissions(perm)
                    .map_err(|e| write_err(path, &e))?;
            }
            tmp.as_file().sync_all().map_err(|e| write_err(path, &e))?;
            tmp.persist(&real).map_err(|e| write_err(path, &e.error))?;
            Ok(())
        }
    }
}

/// A file being written that appears at its final path only on [`Staged::commit`]
/// (for writers that need a path of their own, such as the Rerun SDK's).
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    temp: tempfile::TempPath,
}

impl Staged {
    /// Reserves a temporary path: beside `target` when it is a regular file, else in the
    /// system's temporary directory (its content is copied through on commit).
    pub fn new(target: &Path) -> Result<Self> {
        let dir = match resolve(target)? {
            Destination::File { path, .. } => dir_of(&path).to_path_buf(),
            Destination::Stdout | Destination::Through(_) => {
                remove_stale_partials(&std::env::temp_dir());
                std::env::temp_dir()
            }
        };
        let temp = builder()
            .tempfile_in(dir)
            .map_err(|e| write_err(target, &e))?
            .into_temp_path();
        Ok(Self {
            target: target.to_path_buf(),
            temp,
        })
    }

    /// Where to write meanwhile.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the temporary file onto the target (renamed onto a regular file, keeping
    /// its permissions; copied through to anything else).
    pub fn commit(self) -> Result<()> {
        let target = self.target;
        match resolve(&target)? {
            Destination::File { path, existing } => {
                if let Some(perm) = existing {
                    std::fs::set_permissions(&self.temp, perm)
                        .map_err(|e| write_err(&target, &e))?;
                }
                self.temp
                    .persist(&path)
                    .map_err(|e| write_err(&target, &e.error))
            }
            Destination::Stdout | Destination::Through(_) => {
                let bytes = std::fs::read(&self.temp).map_err(|e| write_err(&target, &e))?;
                write_atomic(&target, &bytes)
            }
        }
    }
}

/// The identity of a file: device and inode where the platform has them, else its
/// canonical path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity_of_existing(path: &Path) -> Option<Identity> {
    let m = std::fs::metadata(path).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        let _ = &m;
        Some(Identity::Inode(m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = m;
        std::fs::canonicalize(path).ok().map(Identity::Path)
    }
}

/// Whether `dest` is the process's standard output (`-`, or a path such as
/// `/dev/stdout` that leads to the same file).
pub fn is_stdout(dest: &Destination) -> bool {
    match dest {
        Destination::Stdout => true,
        Destination::Through(p) => {
            let id = identity_of_existing(p);
            id.is_some() && id == identity_of_existing(Path::new("/dev/stdout"))
        }
        Destination::File { path, existing } => {
            existing.is_some()
                && identity_of_existing(path)
                    .is_some_and(|id| Some(id) == identity_of_existing(Path::new("/dev/stdout")))
        }
    }
}

/// Checks a command's outputs before it starts (module docs): `outputs` are (flag,
/// path) pairs, `inputs` the files it reads, `stdout_busy` whether the command itself
/// prints its result on standard output (e.g. `--json`). Returns where each output
/// goes.
pub fn check_outputs(
    outputs: &[(&str, &Path)],
    inputs: &[PathBuf],
    stdout_busy: bool,
) -> Result<Vec<Destination>> {
    let bad = |flag: &str, path: &Path, message: String| Error::Output {
        flag: flag.to_string(),
        path: path.to_path_buf(),
        message,
    };
    let mut seen: Vec<(&str, &Path, Identity)> = Vec::new();
    let mut dests = Vec::new();
    let mut to_stdout: Option<&str> = stdout_busy.then_some("the command's own report");
    for &(flag, path) in outputs {
        let dest = resolve(path).map_err(|e| match e {
            Error::Write { message, .. } => bad(flag, path, message),
            other => other,
        })?;
        let id = match &dest {
            Destination::Stdout => None,
            Destination::Through(p) => identity_of_existing(p),
            Destination::File {
                path: real,
                existing,
            } => {
                let dir = dir_of(real);
                // What a run killed outright left here.
                remove_stale_partials(dir);
                // Writable: make (and drop) a temporary file where the output will be.
                builder().tempfile_in(dir).map_err(|e| {
                    bad(
                        flag,
                        path,
                        format!("cannot write in {}: {e}", dir.display()),
                    )
                })?;
                if existing.is_some() {
                    identity_of_existing(real)
                } else {
                    Some(Identity::Path(real.clone()))
                }
            }
        };
        if is_stdout(&dest) {
            if let Some(other) = to_stdout {
                return Err(bad(
                    flag,
                    path,
                    format!("goes to standard output, as {other} does already"),
                ));
            }
            to_stdout = Some(flag);
        }
        if let Some(id) = id {
            if let Some((other, other_path, _)) = seen.iter().find(|s| s.2 == id) {
                return Err(bad(
                    flag,
                    path,
                    format!(
                        "is the same file as {other} {}: each output needs its own file",
                        other_path.display()
                    ),
                ));
            }
            for input in inputs {
                if identity_of_existing(input).as_ref() == Some(&id) {
                    return Err(bad(
                        flag,
                        path,
                        format!(
                            "is the input file {}: writing it would destroy it",
                            input.display()
                        ),
                    ));
                }
            }
            seen.push((flag, path, id));
        }
        dests.push(dest);
    }
    Ok(dests)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_existing_file_keeps_its_permissions_and_a_link_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.json");
        std::fs::write(&file, "old").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600)).unwrap();
            let link = dir.path().join("link.json");
            std::os::unix::fs::symlink(&file, &link).unwrap();
            write_atomic(&link, b"new").unwrap();
            assert!(
                std::fs::symlink_metadata(&link)
                    .unwrap()
                    .file_type()
                    .is_symlink()
            );
            assert_eq!(std::fs::read_to_string(&file).unwrap(), "new");
            let mode = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o600);
        }
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".partial")), "{names:?}");
    }

    #[test]
    fn outputs_are_checked_for_collisions_inputs_and_directories() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        let input = dir.path().join("scene.json");
        std::fs::write(&input, "{}").unwrap();
        let err = |r: Result<Vec<Destination>>| r.unwrap_err().to_string();
        let e = err(check_outputs(&[("--out", &a), ("--csv", &a)], &[], false));
        assert!(
            e.contains("--csv") && e.contains("same file as --out"),
            "{e}"
        );
        let e = err(check_outputs(
            &[("--out", &input)],
            std::slice::from_ref(&input),
            false,
        ));
        assert!(e.contains("input file"), "{e}");
        let via = dir.path().join("sub/../scene.json");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        let e = err(check_outputs(
            &[("--out", &via)],
            std::slice::from_ref(&input),
            false,
        ));
        assert!(e.contains("input file"), "{e}");
        let missing = dir.path().join("nodir/x.csv");
        let e = err(check_outputs(&[("--csv", &missing)], &[], false));
        assert!(e.contains("--csv") && e.contains("does not exist"), "{e}");
        let e = err(check_outputs(&[("--out", dir.path())], &[], false));
        assert!(e.contains("directory"), "{e}");
        let e = err(check_outputs(&[("--out", Path::new("-"))], &[], true));
        assert!(e.contains("standard output"), "{e}");
        assert!(
            check_outputs(
                &[("--out", &a), ("--csv", &dir.path().join("b.csv"))],
                &[input],
                false
            )
            .is_ok()
        );
    }
}
