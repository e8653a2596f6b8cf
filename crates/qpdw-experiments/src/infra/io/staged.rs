//! Staged result directories: a command's files are written out of sight and moved into
//! the output location all or nothing.

use std::fs;
use std::path::{Path, PathBuf};

use super::atomic::{ensure_dir, sync_parent_dir};
use super::error::{IoError, io_err};

/// A results directory filled out of sight: writers use [`StagedDir::path`], a sibling
/// of the target (`out` → `.out.partial-PID`, same file system), and only
/// [`StagedDir::commit`] moves the files into the target. Dropped without a commit (any
/// error), the staging directory is removed, so a failed run leaves no result files.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Stages results for `target`, creating the staging directory at once so that an
    /// unusable output location (a file where the directory should be, no permission)
    /// is reported before any work starts.
    pub fn new(target: impl AsRef<Path>) -> Result<StagedDir, IoError> {
        let target = target.as_ref().to_path_buf();
        if target.exists() && !target.is_dir() {
            return Err(io_err(
                &target,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "exists and is not a directory",
                ),
            ));
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let staging = target.with_file_name(format!(".{name}.partial-{}", std::process::id()));
        let staged = StagedDir {
            target,
            staging,
            committed: false,
        };
        // Report the output location the user named, not the staging directory.
        fs::create_dir_all(&staged.staging).map_err(|e| io_err(&staged.target, e))?;
        Ok(staged)
    }

    /// Where writers write.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the results end up.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where a staged file `staged` will be after the commit (for messages).
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        staged
            .strip_prefix(&self.staging)
            .map_or_else(|_| staged.to_path_buf(), |rel| self.target.join(rel))
    }

    /// Checks, without changing anything, that every staged file has a place in the
    /// target: no file of the target stands where a directory goes (`out/data` a
    /// file) and no directory where a file goes. Returns the staged files (relative
    /// paths). A command calls it before printing its results, so that a blocked target
    /// is refused before anything is printed; [`StagedDir::commit`] calls it too.
    pub fn staged_files(&self) -> Result<Vec<PathBuf>, IoError> {
        let mut files = Vec::new();
        staged_files(&self.staging, Path::new(""), &mut files)?;
        let blocked = |path: &Path, what: &str| {
            io_err(
                path,
                std::io::Error::new(std::io::ErrorKind::AlreadyExists, what.to_string()),
            )
        };
        for rel in &files {
            let dst = self.target.join(rel);
            if fs::metadata(&dst).is_ok_and(|m| m.is_dir()) {
                return Err(blocked(&dst, "is a directory where a result file goes"));
            }
            let mut dir = dst.parent();
            while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty()) {
                match fs::metadata(d) {
                    Ok(m) if m.is_dir() => break,
                    Ok(_) => return Err(blocked(d, "exists and is not a directory")),
                    Err(_) => dir = d.parent(),
                }
            }
        }
        Ok(files)
    }

    /// Moves every staged file into the target (each by an atomic rename, replacing a
    /// file of the same name; other files of the target stay) and removes the staging
    /// directory. With nothing staged it does nothing.
    ///
    /// All or nothing: a file of the target about to be replaced is first hard-linked
    /// (or copied) into the staging directory, so that when any move fails (a blocked
    /// `data` directory, no permission) the files already moved are moved back, the
    /// replaced ones restored and the directories this commit created removed: the
    /// target is as it was, and the error names the path that failed.
    pub fn commit(mut self) -> Result<(), IoError> {
        let files = self.staged_files()?;
        if !files.is_empty() {
            let backup = self.staging.join(BACKUP_DIR);
            let mut moves = Moves::default();
            for rel in &files {
                if let Err(e) = moves.apply(&self.staging, &self.target, &backup, rel) {
                    moves.undo(&self.staging, &self.target, &backup);
                    return Err(e);
                }
            }
            sync_parent_dir(&self.target.join("x"));
        }
        fs::remove_dir_all(&self.staging).map_err(|e| io_err(&self.staging, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: the run already failed; its partial results must not remain.
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Where [`StagedDir::commit`] keeps the target's replaced files until it is done.
const BACKUP_DIR: &str = ".replaced";

/// Every file under `dir` as a path relative to the staging root (`rel` is `dir`'s),
/// in a stable order; the backup directory is not a result.
fn staged_files(dir: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<(), IoError> {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .map_err(|e| io_err(dir, e))?
        .collect::<Result<_, _>>()
        .map_err(|e| io_err(dir, e))?;
    entries.sort_by_key(|e| e.file_name());
    for entry in entries {
        let name = entry.file_name();
        if rel.as_os_str().is_empty() && name == BACKUP_DIR {
            continue;
        }
        let path = entry.path();
        let kind = entry.file_type().map_err(|e| io_err(&path, e))?;
        if kind.is_dir() {
            staged_files(&path, &rel.join(&name), out)?;
        } else {
            out.push(rel.join(name));
        }
    }
    Ok(())
}

/// The moves of one commit so far, to undo them if a later one fails.
#[derive(Default)]
struct Moves {
    /// Files moved, with whether a replaced file was backed up.
    moved: Vec<(PathBuf, bool)>,
    /// Directories of the target created, in creation order.
    created: Vec<PathBuf>,
}

impl Moves {
    /// Moves `staging/rel` to `target/rel`, backing up a file it replaces.
    fn apply(
        &mut self,
        staging: &Path,
        target: &Path,
        backup: &Path,
        rel: &Path,
    ) -> Result<(), IoError> {
        let dst = target.join(rel);
        if let Some(parent) = dst.parent() {
            self.create_dirs(parent)?;
        }
        let replaced = match fs::symlink_metadata(&dst) {
            Ok(m) if m.is_dir() => {
                return Err(io_err(
                    &dst,
                    std::io::Error::new(
                        std::io::ErrorKind::AlreadyExists,
                        "is a directory where a result file goes",
                    ),
                ));
            }
            Ok(_) => {
                let keep = backup.join(rel);
                if let Some(parent) = keep.parent() {
                    ensure_dir(parent)?;
                }
                if fs::hard_link(&dst, &keep).is_err() {
                    fs::copy(&dst, &keep).map_err(|e| io_err(&dst, e))?;
                }
                true
            }
            Err(_) => false,
        };
        if let Err(e) = fs::rename(staging.join(rel), &dst) {
            if replaced {
                let _ = fs::remove_file(backup.join(rel));
            }
            return Err(io_err(&dst, e));
        }
        self.moved.push((rel.to_path_buf(), replaced));
        Ok(())
    }

    /// Creates `dir` and its missing parents, remembering which were created.
    fn create_dirs(&mut self, dir: &Path) -> Result<(), IoError> {
        let mut missing = Vec::new();
        let mut d = Some(dir);
        while let Some(p) = d.filter(|p| !p.as_os_str().is_empty()) {
            if fs::symlink_metadata(p).is_ok() {
                break;
            }
            missing.push(p.to_path_buf());
            d = p.parent();
        }
        for p in missing.into_iter().rev() {
            match fs::create_dir(&p) {
                Ok(()) => self.created.push(p),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(io_err(&p, e)),
            }
        }
        if !dir.as_os_str().is_empty() && !dir.is_dir() {
            return Err(io_err(
                dir,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "exists and is not a directory",
                ),
            ));
        }
        Ok(())
    }

    /// Best effort, in reverse: moves the files back, restores the replaced ones and
    /// removes the directories created.
    fn undo(&self, staging: &Path, target: &Path, backup: &Path) {
        for (rel, replaced) in self.moved.iter().rev() {
            let dst = target.join(rel);
            let _ = fs::rename(&dst, staging.join(rel));
            if *replaced {
                let _ = fs::rename(backup.join(rel), &dst);
            }
        }
        for dir in self.created.iter().rev() {
            let _ = fs::remove_dir(dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infra::io::test_dirs::scratch;
    use crate::infra::io::{read_text, write_text_atomic};

    #[test]
    fn staged_results_appear_only_on_commit() {
        let dir = scratch("staged");
        let target = dir.join("out");
        let staged = StagedDir::new(&target).unwrap();
        write_text_atomic(staged.path().join("data/a.json"), "1").unwrap();
        assert!(!target.exists(), "nothing in the target before the commit");
        assert_eq!(
            staged.final_path(&staged.path().join("data/a.json")),
            target.join("data/a.json")
        );
        staged.commit().unwrap();
        assert_eq!(read_text(target.join("data/a.json")).unwrap(), "1");

        // A failed run (dropped without commit) leaves the target as it was.
        let staged = StagedDir::new(&target).unwrap();
        write_text_atomic(staged.path().join("data/a.json"), "2").unwrap();
        write_text_atomic(staged.path().join("b.csv"), "x").unwrap();
        drop(staged);
        assert_eq!(read_text(target.join("data/a.json")).unwrap(), "1");
        assert!(!target.join("b.csv").exists());
        let left: Vec<_> = fs::read_dir(&dir).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "only the target remains: {left:?}");

        // A command that wrote nothing creates nothing; a file as target is refused.
        StagedDir::new(dir.join("empty")).unwrap().commit().unwrap();
        assert!(!dir.join("empty").exists());
        write_text_atomic(dir.join("file"), "x").unwrap();
        assert!(StagedDir::new(dir.join("file")).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_move_puts_everything_back() {
        let dir = scratch("rollback");
        let (staging, target) = (dir.join("staging"), dir.join("out"));
        write_text_atomic(target.join("data/a.json"), "old").unwrap();
        write_text_atomic(target.join("figures"), "a file where a directory goes").unwrap();
        for (rel, text) in [
            ("b_new/f", "1"),
            ("data/a.json", "new"),
            ("figures/x.svg", "2"),
        ] {
            write_text_atomic(staging.join(rel), text).unwrap();
        }
        let mut files = Vec::new();
        staged_files(&staging, Path::new(""), &mut files).unwrap();
        assert_eq!(files.len(), 3);
        let backup = staging.join(BACKUP_DIR);
        let mut moves = Moves::default();
        moves.apply(&staging, &target, &backup, &files[0]).unwrap();
        moves.apply(&staging, &target, &backup, &files[1]).unwrap();
        assert_eq!(read_text(target.join("data/a.json")).unwrap(), "new");
        let err = moves
            .apply(&staging, &target, &backup, &files[2])
            .unwrap_err();
        assert!(err.to_string().contains("figures"), "{err}");
        moves.undo(&staging, &target, &backup);
        assert_eq!(read_text(target.join("data/a.json")).unwrap(), "old");
        assert!(
            !target.join("b_new").exists(),
            "a directory it created is removed"
        );
        assert_eq!(read_text(staging.join("data/a.json")).unwrap(), "new");
        assert_eq!(read_text(staging.join("b_new/f")).unwrap(), "1");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_blocked_target_is_refused_before_any_move() {
        let dir = scratch("blocked");
        let target = dir.join("out");
        write_text_atomic(target.join("data"), "blocked").unwrap();
        let staged = StagedDir::new(&target).unwrap();
        write_text_atomic(staged.path().join("figures/f.svg"), "f").unwrap();
        write_text_atomic(staged.path().join("data/d.json"), "d").unwrap();
        let err = staged.staged_files().unwrap_err();
        assert!(err.to_string().contains("data"), "{err}");
        assert!(staged.commit().is_err());
        assert!(!target.join("figures").exists(), "nothing moved in");
        fs::remove_dir_all(&dir).unwrap();
    }
}
