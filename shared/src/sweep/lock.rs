//! The coordinator's lock file: one coordinator per sweep directory. The file holds the
//! owner's PID; a lock whose PID no longer runs (a coordinator killed with SIGKILL) is
//! stale and taken over.

use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error(
        "a coordinator (PID {pid}) is already running on this sweep ({path}); wait for it or stop it"
    )]
    Held { path: PathBuf, pid: u32 },
    #[error("lock file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Whether a process with this PID exists (Linux: `/proc/<pid>`; a zombie counts as gone).
pub fn pid_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // Field 3 (after the parenthesised command name) is the state; Z = zombie.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

/// The PID recorded in the lock of `dir`, if the lock is held by a live process.
pub fn holder(lock_path: &Path) -> Option<u32> {
    let pid: u32 = std::fs::read_to_string(lock_path)
        .ok()?
        .trim()
        .parse()
        .ok()?;
    pid_alive(pid).then_some(pid)
}

/// A held lock; removed on drop.
#[derive(Debug)]
pub struct LockFile {
    path: PathBuf,
}

impl LockFile {
    /// Takes the lock at `path` for this process.
    pub fn acquire(path: &Path) -> Result<Self, LockError> {
        let io = |source| LockError::Io {
            path: path.to_path_buf(),
            source,
        };
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
            {
                Ok(mut f) => {
                    writeln!(f, "{}", std::process::id()).map_err(io)?;
                    f.sync_all().map_err(io)?;
                    return Ok(Self {
                        path: path.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    if let Some(pid) = holder(path) {
                        return Err(LockError::Held {
                            path: path.to_path_buf(),
                            pid,
                        });
                    }
                    // Stale: its owner is gone. Remove and retry once (another process
                    // racing for it then wins or loses through create_new).
                    tracing::warn!("removing stale lock {}", path.display());
                    match std::fs::remove_file(path) {
                        Ok(()) => {}
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => return Err(io(e)),
                    }
                }
                Err(e) => return Err(io(e)),
            }
        }
        Err(LockError::Held {
            path: path.to_path_buf(),
            pid: holder(path).unwrap_or(0),
        })
    }
}

impl Drop for LockFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lock path in a fresh directory, removed when the guard drops.
    fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
        let (dir, path) = crate::scratch::scratch_dir(&format!("lock-{name}"));
        (dir, path.join("coordinator.lock"))
    }

    #[test]
    fn second_acquire_by_a_live_owner_is_refused() {
        let (_dir, path) = scratch("held");
        let lock = LockFile::acquire(&path).unwrap();
        let err = LockFile::acquire(&path).unwrap_err();
        assert!(matches!(err, LockError::Held { pid, .. } if pid == std::process::id()));
        drop(lock);
        assert!(!path.exists());
        LockFile::acquire(&path).unwrap();
    }

    #[test]
    fn stale_lock_of_a_dead_process_is_taken_over() {
        let (_dir, path) = scratch("stale");
        // A child that has exited and been reaped: its PID is no longer alive.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        std::fs::write(&path, format!("{dead}\n")).unwrap();
        assert!(!pid_alive(dead));
        let _lock = LockFile::acquire(&path).unwrap();
        assert_eq!(holder(&path), Some(std::process::id()));
    }
}
