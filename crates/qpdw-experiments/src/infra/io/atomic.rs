//! Atomic writes: JSON, CSV and plain text replace a file whole or not at all.
//!
//! Every writer follows the same protocol, so a reader (or a resumed run) never sees a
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
//! JSON is pretty-printed by `serde_json` with its `float_roundtrip` feature, so every
//! `f64` read back with [`read_json`](super::read_json) has exactly the bits that were
//! written.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::error::{IoError, io_err};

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
pub(super) fn write_atomic_with<F>(path: &Path, fill: F) -> Result<(), IoError>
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
pub(super) fn sync_parent_dir(path: &Path) {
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
/// With serde_json's `float_roundtrip` feature, [`read_json`](super::read_json) recovers every `f64` bit for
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infra::io::read_json;
    use crate::infra::io::test_dirs::{no_tmp_files, scratch};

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
}
