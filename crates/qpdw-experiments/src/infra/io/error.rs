//! The one error type of the `io` folder: every failure names the file or directory
//! concerned.

use std::path::{Path, PathBuf};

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
    /// Another run holds the lock of an output location ([`OutLock`](super::OutLock)).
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

/// An [`IoError::Io`] naming `path`.
pub(super) fn io_err(path: &Path, source: std::io::Error) -> IoError {
    IoError::Io {
        path: path.to_path_buf(),
        source,
    }
}
