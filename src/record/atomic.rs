//! Atomic output files: written to a temporary file in the same directory, synced, then
//! renamed over the target, so a reader never sees a half-written file and an old file
//! survives a failed write.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A temporary-file builder whose files get the permissions of an ordinary new file
/// (0666 less the umask) instead of tempfile's private 0600.
fn builder() -> tempfile::Builder<'static, 'static> {
    let mut b = tempfile::Builder::new();
    b.prefix(".vvl-").suffix(".partial");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b
}

fn dir_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let err = |e: &dyn std::fmt::Display| Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut tmp = builder().tempfile_in(dir_of(path)).map_err(|e| err(&e))?;
    tmp.write_all(bytes).map_err(|e| err(&e))?;
    tmp.as_file().sync_all().map_err(|e| err(&e))?;
    tmp.persist(path).map_err(|e| err(&e.error))?;
    Ok(())
}

/// A file being written that appears at its final path only on [`Staged::commit`].
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    temp: tempfile::TempPath,
}

impl Staged {
    /// Reserves a temporary path beside `target`.
    pub fn new(target: &Path) -> Result<Self> {
        let temp = builder()
            .tempfile_in(dir_of(target))
            .map_err(|e| Error::Write {
                path: target.to_path_buf(),
                message: e.to_string(),
            })?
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

    /// Renames the temporary file onto the target.
    pub fn commit(self) -> Result<()> {
        let target = self.target;
        self.temp.persist(&target).map_err(|e| Error::Write {
            path: target.clone(),
            message: e.error.to_string(),
        })
    }
}
