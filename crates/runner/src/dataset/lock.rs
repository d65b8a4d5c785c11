//! One run per results folder: a lock file holding the owner's pid.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A held lock; the file is removed when this is dropped.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

/// Why the lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live process holds it.
    #[error("{path} is held by running process {pid}: another airgem run is using this folder")]
    Held {
        /// Lock file.
        path: String,
        /// Holder's pid.
        pid: u32,
    },
    /// The lock file could not be created or read.
    #[error("cannot take lock {path}: {source}")]
    Io {
        /// Lock file.
        path: String,
        /// The I/O error.
        source: io::Error,
    },
}

fn alive(pid: u32) -> bool {
    // Linux: a live process has /proc/<pid>. A stale lock left by a killed
    // run names a pid that no longer exists.
    Path::new(&format!("/proc/{pid}")).exists()
}

impl Lock {
    /// Take `dir/.lock`, replacing a stale one (whose holder is gone).
    pub fn acquire(dir: &Path) -> Result<Lock, LockError> {
        let path = dir.join(".lock");
        let io_err = |source| LockError::Io {
            path: path.display().to_string(),
            source,
        };
        for _ in 0..2 {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    writeln!(f, "{}", std::process::id()).map_err(io_err)?;
                    f.sync_all().map_err(io_err)?;
                    return Ok(Lock { path });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    let text = fs::read_to_string(&path).unwrap_or_default();
                    match text.trim().parse::<u32>() {
                        Ok(pid) if pid != std::process::id() && alive(pid) => {
                            return Err(LockError::Held {
                                path: path.display().to_string(),
                                pid,
                            })
                        }
                        // Stale (holder gone) or unreadable: take it over.
                        _ => fs::remove_file(&path).map_err(io_err)?,
                    }
                }
                Err(e) => return Err(io_err(e)),
            }
        }
        Err(io_err(io::Error::other("lock file keeps reappearing")))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}
