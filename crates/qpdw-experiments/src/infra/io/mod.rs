//! Crash-safe result files: JSON, CSV and plain text written atomically, staged result
//! directories, the output lock, and the readers of user files.
//!
//! One concept per file; everything is used through this module (`crate::infra::io::…`):
//!
//! - `error`: [`IoError`], which always names the file or directory concerned;
//! - `atomic`: atomic writes ([`write_text_atomic`], [`write_json_atomic`], …): the whole
//!   content goes to `<path>.tmp` beside the target, is `fsync`ed and renamed over it, so
//!   a reader (or a resumed run) never sees a half-written file;
//! - `read`: whole files ([`read_text`], [`read_json`]) and bounded reads of user-named
//!   files ([`read_bytes_limited`], over the `bounded-read` crate: no pipe, no endless
//!   file);
//! - `staged`: [`StagedDir`], a command's results written out of sight and moved in all
//!   or nothing;
//! - `lock`: [`OutLock`], an exclusive lock on the output location, so concurrent runs
//!   into one `--out` cannot mix their files. The lock is the standard library's
//!   `File::try_lock` (`flock(2)` on Unix), stable since Rust 1.89, the workspace's
//!   minimum: the `fs4` and `fd-lock` crates wrap the same system calls, so a dependency
//!   would add nothing, and the kernel releases the lock of a killed process by itself;
//! - `unique_keys`: the duplicate-key JSON reader: JSON read from users is checked for
//!   repeated keys first ([`validate_unique_keys`], [`read_json_text`]), which
//!   serde_json would otherwise resolve silently to the last value;
//! - `csv`: numeric tables and serde records ([`write_csv`], [`write_csv_records`], …).
//!
//! JSON is pretty-printed by `serde_json` with its `float_roundtrip` feature, so every
//! `f64` read back with [`read_json`] has exactly the bits that were written. CSV numbers
//! are written with Rust's shortest round-trip formatting (`{}` of `f64`), which also
//! parses back bit for bit; non-finite values appear as `NaN`, `inf` and `-inf`.

mod atomic;
mod csv;
mod error;
mod lock;
mod read;
mod staged;
mod unique_keys;

pub use self::atomic::{
    ensure_dir, tmp_path, write_bytes_atomic, write_json_atomic, write_text_atomic,
};
pub use self::csv::{read_csv_records, write_csv, write_csv_columns, write_csv_records};
pub use self::error::IoError;
pub use self::lock::{OutLock, RELEASE_GRACE, lock_path};
pub use self::read::{read_bytes_limited, read_json, read_text};
pub use self::staged::StagedDir;
pub use self::unique_keys::{read_json_text, validate_unique_keys};

/// Scratch directories for the tests of this folder.
#[cfg(test)]
pub(crate) mod test_dirs {
    use std::fs;
    use std::path::{Path, PathBuf};

    /// A fresh, empty scratch directory under the system temp dir.
    pub(crate) fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("qpdw-io-test-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        super::ensure_dir(&dir).unwrap();
        dir
    }

    /// Whether `dir` holds no leftover `.tmp` file.
    pub(crate) fn no_tmp_files(dir: &Path) -> bool {
        fs::read_dir(dir)
            .unwrap()
            .all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp"))
    }
}
