//! Crash-safe result files: JSON, CSV and plain text written atomically.
//!
//! Every writer here follows the same protocol, so a reader (or a resumed run) never sees a
//! half-written file:
//!
//! 1. create the parent directory if it is missing;
//! 2. write the whole content to `<path>.tmp` in the **same directory** (so the final
//!    rename never crosses a file system);
//! 3. flush and `fsync` the temporary file;
//! 4. `rename` it over `path` (atomic on POSIX file systems);
//! 5. `fsync` the directory, so the rename itself survives a crash (best effort: skipped
//!    where the platform cannot open a directory).
//!
//! If any step fails the temporary file is removed and the error names the path.
//!
//! JSON is pretty-printed by `serde_json` with its `float_roundtrip` feature, so every `f64`
//! read back with [`read_json`] has exactly the bits that were written. CSV numbers are
//! written with Rust's shortest round-trip formatting (`{}` of `f64`), which also parses back
//! bit for bit; non-finite values appear as `NaN`, `inf` and `-inf`.
//!
//! A command's results are staged ([`StagedDir`]: written out of sight, moved in all or
//! nothing) under an exclusive lock on the output location ([`OutLock`]), so concurrent
//! runs into one `--out` cannot mix their files. The lock is the standard library's
//! `File::try_lock` (`flock(2)` on Unix), stable since Rust 1.89, the workspace's
//! minimum: the `fs4` and `fd-lock` crates wrap the same system calls, so a dependency
//! would add nothing, and the kernel releases the lock of a killed process by itself.
//! JSON read from users is checked for repeated keys first ([`validate_unique_keys`]),
//! which serde_json would otherwise resolve silently to the last value.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// An I/O failure, always naming the file or directory concerned.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// Opening, writing, syncing, renaming or reading a file failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A value could not be serialised to, or parsed from, JSON.
    #[error("JSON error in {path}: {source}")]
    Json {
        /// The JSON file concerned.
        path: PathBuf,
        /// serde_json's error (with line and column when parsing).
        #[source]
        source: serde_json::Error,
    },
    /// A file is larger than the reader's limit (it was not read to the end).
    #[error("{path} is larger than the limit of {limit} bytes")]
    TooLarge {
        /// The file concerned.
        path: PathBuf,
        /// The limit \[bytes\].
        limit: u64,
    },
    /// Another run holds the lock of an output location ([`OutLock`]).
    #[error(
        "another qpdw run is writing to {target} (it holds {lock}): wait for it to finish or choose another output location"
    )]
    Locked {
        /// The output location.
        target: PathBuf,
        /// The lock file.
        lock: PathBuf,
    },
    /// A record could not be serialised to, or parsed from, CSV.
    #[error("CSV error in {path}: {source}")]
    Csv {
        /// The CSV file concerned.
        path: PathBuf,
        /// The csv crate's error.
        #[source]
        source: csv::Error,
    },
    /// The data handed to a CSV writer has the wrong shape.
    #[error("{path}: {what}")]
    Shape {
        /// The CSV file that was to be written.
        path: PathBuf,
        /// What is wrong (e.g. "row 3 has 2 fields, the header has 4").
        what: String,
    },
}

fn io_err(path: &Path, source: std::io::Error) -> IoError {
    IoError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Creates `dir` and all its missing parents; succeeds if it already exists.
pub fn ensure_dir(dir: impl AsRef<Path>) -> Result<(), IoError> {
    let dir = dir.as_ref();
    fs::create_dir_all(dir).map_err(|e| io_err(dir, e))
}

/// The temporary file used while writing `path`: `path` with `.tmp` appended to its file
/// name, in the same directory (`out/run.json` → `out/run.json.tmp`).
pub fn tmp_path(path: impl AsRef<Path>) -> PathBuf {
    let path = path.as_ref();
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Atomically replaces `path` with whatever `fill` writes (see the module docs for the
/// protocol). `fill` gets a buffered writer on the temporary file.
fn write_atomic_with<F>(path: &Path, fill: F) -> Result<(), IoError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), IoError>,
{
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        ensure_dir(parent)?;
    }
    let tmp = tmp_path(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
        let mut writer = BufWriter::new(file);
        fill(&mut writer)?;
        let file = writer
            .into_inner()
            .map_err(|e| io_err(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| io_err(&tmp, e))?;
        drop(file);
        fs::rename(&tmp, path).map_err(|e| io_err(path, e))
    })();
    if result.is_err() {
        // Best effort: the write already failed, a leftover temp file is the lesser problem.
        let _ = fs::remove_file(&tmp);
        return result;
    }
    sync_parent_dir(path);
    Ok(())
}

/// Best-effort `fsync` of the directory holding `path`, so a completed rename is durable.
fn sync_parent_dir(path: &Path) {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if let Ok(dir) = File::open(parent) {
        let _ = dir.sync_all();
    }
}

/// Atomically writes raw bytes to `path`, creating its parent directory if needed.
pub fn write_bytes_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
    let path = path.as_ref();
    write_atomic_with(path, |w| {
        w.write_all(bytes).map_err(|e| io_err(&tmp_path(path), e))
    })
}

/// Atomically writes `text` to `path` (UTF-8), creating its parent directory if needed.
pub fn write_text_atomic(path: impl AsRef<Path>, text: &str) -> Result<(), IoError> {
    write_bytes_atomic(path, text.as_bytes())
}

/// Atomically writes `value` as pretty-printed JSON (with a trailing newline) to `path`.
///
/// With serde_json's `float_roundtrip` feature, [`read_json`] recovers every `f64` bit for
/// bit. Note that JSON has no NaN or infinity: serde_json writes them as `null`, which does
/// not read back into an `f64`; keep non-finite numbers out of serialised results (use
/// `Option<f64>`).
pub fn write_json_atomic<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    value: &T,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let mut text = serde_json::to_string_pretty(value).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    text.push('\n');
    write_text_atomic(path, &text)
}

/// Reads and parses a JSON file.
pub fn read_json<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<T, IoError> {
    let path = path.as_ref();
    let text = fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    serde_json::from_str(&text).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads at most `limit` bytes of a file; a longer file (or an endless one, such as
/// `/dev/zero`) is refused with [`IoError::TooLarge`] after reading `limit + 1` bytes, so
/// memory stays bounded whatever the file.
pub fn read_bytes_limited(path: impl AsRef<Path>, limit: u64) -> Result<Vec<u8>, IoError> {
    use std::io::Read;
    let path = path.as_ref();
    biped_dynamics::params::refuse_pipe(path).map_err(|e| io_err(path, e))?;
    let file = File::open(path).map_err(|e| io_err(path, e))?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| io_err(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            limit,
        });
    }
    Ok(bytes)
}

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

/// An exclusive advisory lock on an output location (a results directory or one
/// file), held by a run for as long as it may write there, so that two runs into one
/// `--out` cannot interleave their checkpoints or mix their result files: the second is
/// refused at once with [`IoError::Locked`] (before any work) instead of waiting.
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
        // A few tries: each failed one means another run released the lock file between
        // our open and our lock (it removed the path), which cannot repeat for long.
        for _ in 0..16 {
            let file = fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| io_err(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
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
        }
        Err(IoError::Locked {
            target: target.to_path_buf(),
            lock: path,
        })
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

/// Checks that no JSON object of `text` has the same key twice: serde_json keeps the
/// last value of a repeated key without a word (in structs and in its `Value` alike),
/// so `{"hip_mass": 1e300, "hip_mass": 4}` would be read as 4. A visitor walks the
/// document and refuses the first repeated key, naming it (cut to 80 characters) with
/// its line and column; any other JSON error is serde_json's own. Nesting is bounded by
/// serde_json's recursion limit (128).
pub fn validate_unique_keys(text: &str) -> Result<(), serde_json::Error> {
    use serde::Deserialize;
    let mut de = serde_json::Deserializer::from_str(text);
    UniqueKeys::deserialize(&mut de)?;
    de.end()
}

/// Reads a JSON document of at most `limit` bytes ([`read_bytes_limited`]: no pipe,
/// no endless file) as UTF-8 text with no repeated key ([`validate_unique_keys`]); every
/// error names `path`.
pub fn read_json_text(path: impl AsRef<Path>, limit: u64) -> Result<String, IoError> {
    let path = path.as_ref();
    let bytes = read_bytes_limited(path, limit)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        io_err(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("not UTF-8 text ({e})"),
            ),
        )
    })?;
    validate_unique_keys(&text).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(text)
}

/// Any JSON value, checked for repeated keys on the way (see [`validate_unique_keys`]).
struct UniqueKeys;

impl<'de> serde::Deserialize<'de> for UniqueKeys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueKeys)
    }
}

impl<'de> serde::de::Visitor<'de> for UniqueKeys {
    type Value = UniqueKeys;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self, A::Error> {
        let mut seen = std::collections::HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if seen.contains(&key) {
                let shown: String = key.chars().take(80).collect();
                let cut = if shown.len() < key.len() { "…" } else { "" };
                return Err(serde::de::Error::custom(format!(
                    "duplicate key `{}{cut}`",
                    shown.escape_debug()
                )));
            }
            map.next_value::<UniqueKeys>()?;
            seen.insert(key);
        }
        Ok(UniqueKeys)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self, A::Error> {
        while seq.next_element::<UniqueKeys>()?.is_some() {}
        Ok(UniqueKeys)
    }

    fn visit_bool<E>(self, _: bool) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_i64<E>(self, _: i64) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_u64<E>(self, _: u64) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_f64<E>(self, _: f64) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_str<E>(self, _: &str) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_unit<E>(self) -> Result<Self, E> {
        Ok(UniqueKeys)
    }
}

/// Reads a whole text file.
pub fn read_text(path: impl AsRef<Path>) -> Result<String, IoError> {
    let path = path.as_ref();
    fs::read_to_string(path).map_err(|e| io_err(path, e))
}

/// Formats one CSV number: shortest representation that parses back to the same bits.
fn fmt_f64(x: f64) -> String {
    format!("{x}")
}

/// Atomically writes a numeric table: one header line, then one line per row.
///
/// Every row must have `headers.len()` fields. Numbers use the shortest round-trip
/// formatting (see the module docs).
pub fn write_csv<S: AsRef<str>, R: AsRef<[f64]>>(
    path: impl AsRef<Path>,
    headers: &[S],
    rows: &[R],
) -> Result<(), IoError> {
    let path = path.as_ref();
    for (i, row) in rows.iter().enumerate() {
        let n = row.as_ref().len();
        if n != headers.len() {
            return Err(IoError::Shape {
                path: path.to_path_buf(),
                what: format!("row {i} has {n} fields, the header has {}", headers.len()),
            });
        }
    }
    write_atomic_with(path, |w| {
        let csv_err = |source| IoError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut writer = csv::Writer::from_writer(w);
        writer
            .write_record(headers.iter().map(|h| h.as_ref()))
            .map_err(csv_err)?;
        for row in rows {
            writer
                .write_record(row.as_ref().iter().map(|&x| fmt_f64(x)))
                .map_err(csv_err)?;
        }
        writer.flush().map_err(|e| io_err(&tmp_path(path), e))
    })
}

/// Atomically writes equal-length numeric columns as a table (`columns[j][i]` is row `i`,
/// column `j`), e.g. `["episode", "mean", "q25", "q75"]` beside four series.
pub fn write_csv_columns<S: AsRef<str>, C: AsRef<[f64]>>(
    path: impl AsRef<Path>,
    headers: &[S],
    columns: &[C],
) -> Result<(), IoError> {
    let path = path.as_ref();
    if columns.len() != headers.len() {
        return Err(IoError::Shape {
            path: path.to_path_buf(),
            what: format!("{} columns for {} headers", columns.len(), headers.len()),
        });
    }
    let n = columns.first().map_or(0, |c| c.as_ref().len());
    if let Some((j, c)) = columns
        .iter()
        .enumerate()
        .find(|(_, c)| c.as_ref().len() != n)
    {
        return Err(IoError::Shape {
            path: path.to_path_buf(),
            what: format!(
                "column {j} ({}) has {} values, column 0 has {n}",
                headers[j].as_ref(),
                c.as_ref().len()
            ),
        });
    }
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| columns.iter().map(|c| c.as_ref()[i]).collect())
        .collect();
    write_csv(path, headers, &rows)
}

/// Atomically writes serde records as CSV; the header comes from the first record's field
/// names (structs with named, non-nested fields). An empty slice writes an empty file.
pub fn write_csv_records<T: Serialize>(
    path: impl AsRef<Path>,
    records: &[T],
) -> Result<(), IoError> {
    let path = path.as_ref();
    write_atomic_with(path, |w| {
        let csv_err = |source| IoError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut writer = csv::Writer::from_writer(w);
        for record in records {
            writer.serialize(record).map_err(csv_err)?;
        }
        writer.flush().map_err(|e| io_err(&tmp_path(path), e))
    })
}

/// Reads a CSV file with a header line into serde records.
pub fn read_csv_records<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<Vec<T>, IoError> {
    let path = path.as_ref();
    let csv_err = |source| IoError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut reader = csv::Reader::from_path(path).map_err(csv_err)?;
    reader
        .deserialize()
        .collect::<Result<Vec<T>, _>>()
        .map_err(csv_err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// A fresh, empty scratch directory under the system temp dir.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("qpdw-io-test-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        ensure_dir(&dir).unwrap();
        dir
    }

    fn no_tmp_files(dir: &Path) -> bool {
        fs::read_dir(dir)
            .unwrap()
            .all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp"))
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Rec {
        n: usize,
        theta: f64,
        stumble: bool,
    }

    #[test]
    fn json_round_trips_f64_bit_exactly_and_leaves_no_tmp() {
        let dir = scratch("json");
        let path = dir.join("sub/values.json");
        // Values whose shortest decimal form is long, subnormal, or near the range ends.
        let values: Vec<f64> = vec![
            0.1 + 0.2,
            std::f64::consts::PI / 6.0,
            58.0 * std::f64::consts::PI / 180.0,
            1.0 / 3.0,
            f64::MIN_POSITIVE / 3.0,
            f64::MAX,
            -0.0,
            5e-324,
            0.9300000000000002,
        ];
        write_json_atomic(&path, &values).unwrap();
        let back: Vec<f64> = read_json(&path).unwrap();
        assert_eq!(values.len(), back.len());
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
        assert!(no_tmp_files(&dir.join("sub")));
        assert!(!tmp_path(&path).exists());
        // Overwrite works and is complete.
        write_json_atomic(&path, &vec![1.5_f64]).unwrap();
        assert_eq!(read_json::<Vec<f64>>(&path).unwrap(), vec![1.5]);
        fs::remove_dir_all(&dir).unwrap();
    }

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
    fn repeated_keys_are_refused_at_any_depth() {
        assert!(validate_unique_keys(r#"{"a": 1, "b": {"a": [1, {"a": 2}]}}"#).is_ok());
        let e = validate_unique_keys(r#"{"hip_mass": 1e300, "hip_mass": 4}"#).unwrap_err();
        assert!(e.to_string().contains("duplicate key `hip_mass`"), "{e}");
        assert_eq!((e.line(), e.column() > 0), (1, true));
        let e = validate_unique_keys(r#"[{"t": {"x": 1, "x": 2}}]"#).unwrap_err();
        assert!(e.to_string().contains("`x`"), "{e}");
        let long = format!(r#"{{"{k}": 1, "{k}": 2}}"#, k = "k".repeat(1000));
        let e = validate_unique_keys(&long).unwrap_err().to_string();
        assert!(e.len() < 200 && e.contains('…'), "{e}");
        assert!(validate_unique_keys("{} x").is_err(), "trailing text");
        assert!(
            validate_unique_keys(&"[".repeat(200)).is_err(),
            "nesting is bounded"
        );
    }

    #[test]
    fn bounded_reads_stop_at_the_limit() {
        let dir = scratch("limited");
        let path = dir.join("f");
        write_bytes_atomic(&path, &[b'x'; 10]).unwrap();
        assert_eq!(read_bytes_limited(&path, 10).unwrap().len(), 10);
        assert!(matches!(
            read_bytes_limited(&path, 9),
            Err(IoError::TooLarge { limit: 9, .. })
        ));
        #[cfg(unix)]
        assert!(read_bytes_limited("/dev/zero", 1 << 20).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_os_message_is_said_once() {
        let err = read_json::<Vec<f64>>("/nonexistent/x.json").unwrap_err();
        let text = crate::error_chain(&err);
        assert_eq!(text.matches("os error").count(), 1, "{text}");
        assert!(text.contains("/nonexistent/x.json"), "{text}");
    }

    #[test]
    fn tmp_path_is_beside_target() {
        assert_eq!(tmp_path("out/run.json"), PathBuf::from("out/run.json.tmp"));
        assert_eq!(tmp_path("a.csv"), PathBuf::from("a.csv.tmp"));
    }

    #[test]
    fn errors_name_the_path() {
        let dir = scratch("err");
        let missing = dir.join("missing.json");
        let err = read_json::<Vec<f64>>(&missing).unwrap_err();
        assert!(matches!(err, IoError::Io { .. }));
        assert!(err.to_string().contains("missing.json"), "{err}");

        let bad = dir.join("bad.json");
        write_text_atomic(&bad, "{not json").unwrap();
        let err = read_json::<Vec<f64>>(&bad).unwrap_err();
        assert!(matches!(err, IoError::Json { .. }));
        assert!(err.to_string().contains("bad.json"), "{err}");

        // A directory where the file should go: the rename fails, no temp file is left.
        let blocked = dir.join("blocked");
        ensure_dir(blocked.join("inner")).unwrap();
        let err = write_text_atomic(&blocked, "x").unwrap_err();
        assert!(err.to_string().contains("blocked"), "{err}");
        assert!(no_tmp_files(&dir));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_rows_round_trip_bits() {
        let dir = scratch("csv");
        let path = dir.join("series.csv");
        let rows = vec![
            vec![0.0, 0.1 + 0.2, -1e-300],
            vec![1.0, 1.0 / 3.0, f64::NAN],
            vec![2.0, f64::INFINITY, f64::NEG_INFINITY],
        ];
        write_csv(&path, &["episode", "mean", "spread"], &rows).unwrap();
        let text = read_text(&path).unwrap();
        assert!(text.starts_with("episode,mean,spread\n"), "{text}");
        let parsed: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|f| f.parse::<f64>().unwrap()).collect())
            .collect();
        for (r, p) in rows.iter().zip(&parsed) {
            for (a, b) in r.iter().zip(p) {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
        assert!(no_tmp_files(&dir));

        let err = write_csv(&path, &["a", "b"], &[vec![1.0]]).unwrap_err();
        assert!(matches!(err, IoError::Shape { .. }));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_columns_and_records() {
        let dir = scratch("csvcols");
        let path = dir.join("cols.csv");
        write_csv_columns(&path, &["x", "y"], &[vec![1.0, 2.0], vec![3.0, 4.5]]).unwrap();
        assert_eq!(read_text(&path).unwrap(), "x,y\n1,3\n2,4.5\n");
        let err = write_csv_columns(&path, &["x", "y"], &[vec![1.0, 2.0], vec![3.0]]).unwrap_err();
        assert!(err.to_string().contains("column 1"), "{err}");

        let recs = vec![
            Rec {
                n: 0,
                theta: std::f64::consts::FRAC_PI_6,
                stumble: false,
            },
            Rec {
                n: 1,
                theta: 0.1 + 0.2,
                stumble: true,
            },
        ];
        let rpath = dir.join("recs.csv");
        write_csv_records(&rpath, &recs).unwrap();
        assert!(read_text(&rpath).unwrap().starts_with("n,theta,stumble\n"));
        let back: Vec<Rec> = read_csv_records(&rpath).unwrap();
        assert_eq!(back, recs);
        assert_eq!(back[1].theta.to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(no_tmp_files(&dir));
        fs::remove_dir_all(&dir).unwrap();
    }
}
