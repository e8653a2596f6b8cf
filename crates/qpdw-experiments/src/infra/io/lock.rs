//! The output lock: one run at a time per output location.

use std::fs::{self, File};
use std::path::{Path, PathBuf};

use super::atomic::ensure_dir;
use super::error::{IoError, io_err};

/// How long [`OutLock::acquire`] waits for a lock held by a run that is ending before it
/// refuses: a run started right after another ended (or was killed) is not refused for
/// the moment the kernel takes to release the lock; a run that really overlaps is
/// refused within this time, before any work.
pub const RELEASE_GRACE: std::time::Duration = std::time::Duration::from_secs(1);

/// How often [`OutLock::acquire`] tries again within [`RELEASE_GRACE`].
const RELEASE_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// An exclusive advisory lock on an output location (a results directory or one
/// file), held by a run for as long as it may write there, so that two runs into one
/// `--out` cannot interleave their checkpoints or mix their result files: the second is
/// refused with [`IoError::Locked`] (before any work, within [`RELEASE_GRACE`]) instead of
/// waiting for the first to finish.
///
/// The lock is `flock(2)` on a lock file beside the target (`out` → `.out.qpdw-lock`,
/// like the staging directory, so a refused run creates nothing inside `--out`), taken
/// with [`File::try_lock`] of the standard library (stable since Rust 1.89, this
/// workspace's minimum): no dependency is needed (`fs4` and `fd-lock` wrap the same
/// system calls), and the kernel releases the lock when the process ends, even by
/// `kill -9`, so a killed run never leaves a stale lock behind. The lock file is
/// removed on release; because a waiting run may have opened the file just before, a
/// run that got the lock checks that the path still names the file it locked (same
/// device and inode) and otherwise tries again. Advisory: it binds qpdw runs, not other
/// programs.
#[derive(Debug)]
pub struct OutLock {
    file: Option<File>,
    path: PathBuf,
}

impl OutLock {
    /// Locks `target`, or fails with [`IoError::Locked`] if another run holds it.
    pub fn acquire(target: impl AsRef<Path>) -> Result<OutLock, IoError> {
        let target = target.as_ref();
        let path = lock_path(target);
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            ensure_dir(parent)?;
        }
        // Two waits, both short. A lock held by a run that is ending (or was just killed:
        // measured here, a run started at once after `kill -9` saw the lock still held in
        // about one try in six) is retried for up to `RELEASE_GRACE`; and a try that
        // locked a file another run had already removed (it released the lock between
        // our open and our lock) opens the path again, which cannot repeat for long.
        let start = std::time::Instant::now();
        let mut reopened = 0;
        loop {
            let file = fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| io_err(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) if start.elapsed() < RELEASE_GRACE => {
                    std::thread::sleep(RELEASE_POLL);
                    continue;
                }
                Err(fs::TryLockError::WouldBlock) => {
                    return Err(IoError::Locked {
                        target: target.to_path_buf(),
                        lock: path,
                    });
                }
                Err(fs::TryLockError::Error(e)) => return Err(io_err(&path, e)),
            }
            if still_names(&path, &file) {
                return Ok(OutLock {
                    file: Some(file),
                    path,
                });
            }
            reopened += 1;
            if reopened >= 16 {
                return Err(IoError::Locked {
                    target: target.to_path_buf(),
                    lock: path,
                });
            }
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        // Remove the file while still holding the lock, then unlock by closing it.
        let _ = fs::remove_file(&self.path);
        drop(self.file.take());
    }
}

/// The lock file of `target`: `.NAME.qpdw-lock` beside it (inside it for `.`, `..` or
/// a root, which have no name of their own).
pub fn lock_path(target: impl AsRef<Path>) -> PathBuf {
    let target = target.as_ref();
    match target.file_name() {
        Some(name) => target.with_file_name(format!(".{}.qpdw-lock", name.to_string_lossy())),
        None => target.join(".qpdw-lock"),
    }
}

/// Whether `path` still names the open `file` (not a newer file of the same name).
fn still_names(path: &Path, file: &File) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (fs::metadata(path), file.metadata()) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (path, file);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infra::io::test_dirs::scratch;

    #[test]
    fn a_locked_target_refuses_a_second_run_and_is_released_whole() {
        let dir = scratch("lock");
        let target = dir.join("out");
        let lock = OutLock::acquire(&target).unwrap();
        assert_eq!(lock.path(), dir.join(".out.qpdw-lock"));
        assert!(
            !target.exists(),
            "locking creates nothing inside the target"
        );
        let err = OutLock::acquire(&target).unwrap_err();
        assert!(matches!(err, IoError::Locked { .. }), "{err}");
        assert!(err.to_string().contains("another qpdw run"), "{err}");
        assert!(
            OutLock::acquire(dir.join("other")).is_ok(),
            "another target is free"
        );
        drop(lock);
        assert!(
            !dir.join(".out.qpdw-lock").exists(),
            "the lock file is removed"
        );
        let again = OutLock::acquire(&target).unwrap();
        drop(again);
        assert_eq!(lock_path("."), PathBuf::from("./.qpdw-lock"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_lock_released_within_the_grace_is_taken_and_a_held_one_refused_after_it() {
        let dir = scratch("lock-grace");
        let target = dir.join("out");
        let held = OutLock::acquire(&target).unwrap();
        let start = std::time::Instant::now();
        assert!(OutLock::acquire(&target).is_err(), "a held lock is refused");
        assert!(start.elapsed() >= RELEASE_GRACE, "only after the grace");
        // Released a moment after the second run asks (a run ending, or just killed).
        let releaser = std::thread::spawn(move || {
            std::thread::sleep(RELEASE_GRACE / 5);
            drop(held);
        });
        let taken = OutLock::acquire(&target);
        releaser.join().unwrap();
        assert!(taken.is_ok(), "{:?}", taken.err());
        drop(taken);
        fs::remove_dir_all(&dir).unwrap();
    }
}
