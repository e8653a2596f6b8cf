//! Reading files: whole text, JSON, and at most a byte limit of a user-named file.

use std::fs;
use std::path::Path;

use serde::de::DeserializeOwned;

use super::error::{IoError, io_err};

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
/// memory stays bounded whatever the file. A named pipe or socket is refused before it is
/// opened. Both checks are the workspace's one bounded reader, [`bounded_read`].
pub fn read_bytes_limited(path: impl AsRef<Path>, limit: u64) -> Result<Vec<u8>, IoError> {
    let path = path.as_ref();
    bounded_read::read_limited(path, limit).map_err(|e| match e {
        bounded_read::LimitedReadError::TooLarge { limit } => IoError::TooLarge {
            path: path.to_path_buf(),
            limit,
        },
        bounded_read::LimitedReadError::Io(e) => io_err(path, e),
    })
}

/// Reads a whole text file.
pub fn read_text(path: impl AsRef<Path>) -> Result<String, IoError> {
    let path = path.as_ref();
    fs::read_to_string(path).map_err(|e| io_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infra::io::test_dirs::scratch;
    use crate::infra::io::write_bytes_atomic;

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
}
