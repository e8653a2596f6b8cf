//! Reading a file a user named without hanging or exhausting memory.
//!
//! Two checks stand between a path and its bytes: [`refuse_pipe`] refuses a named pipe
//! or socket before it is opened (opening a FIFO blocks until a writer appears, which
//! could be never), and [`read_limited`] reads at most `limit` bytes, refusing a longer
//! file after `limit + 1` bytes, so memory stays bounded whatever the file (`/dev/zero`
//! included).
//!
//! Why a crate of its own: both the physics crate (`biped-dynamics`, reading a parameter
//! file) and the experiments crate (`qpdw-experiments`, reading checkpoints and JSON
//! documents) read user-named files, and the experiments crate sits above the physics
//! crate. The one definition therefore belongs below both; a generic file helper in the
//! physics crate would be in the wrong place, and one in the experiments crate would be
//! out of the physics crate's reach. Like ripgrep's `grep-cli`, this crate holds a
//! generic helper and depends on nothing of the workspace.
//!
//! ```
//! use bounded_read::{LimitedReadError, read_limited};
//!
//! let err = read_limited("/nonexistent/params.json", 1 << 20).unwrap_err();
//! assert!(matches!(err, LimitedReadError::Io(_)));
//! ```

use std::io::Read;
use std::path::Path;

/// Why [`read_limited`] read nothing. The error does not name the path: callers wrap it
/// into their own error, which does.
#[derive(Debug, thiserror::Error)]
pub enum LimitedReadError {
    /// The path is a pipe or socket, or opening or reading it failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The file is larger than the limit (it was not read to the end).
    #[error("larger than the limit of {limit} bytes")]
    TooLarge {
        /// The limit \[bytes\].
        limit: u64,
    },
}

/// Refuses a named pipe or socket before it is opened: opening a FIFO blocks until a
/// writer appears, which could be never (a regular file, `/dev/zero` or `/dev/stdin`
/// redirected from a file are read, up to the size limit).
pub fn refuse_pipe(path: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let kind = std::fs::metadata(path)?.file_type();
        if kind.is_fifo() || kind.is_socket() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "is a named pipe or socket, not a file (reading it could block forever)",
            ));
        }
    }
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}

/// Reads at most `limit` bytes of the file at `path` ([`refuse_pipe`] first); a longer
/// file (or an endless one, such as `/dev/zero`) is refused with
/// [`LimitedReadError::TooLarge`] after reading `limit + 1` bytes.
pub fn read_limited(path: impl AsRef<Path>, limit: u64) -> Result<Vec<u8>, LimitedReadError> {
    let path = path.as_ref();
    refuse_pipe(path)?;
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(LimitedReadError::TooLarge { limit });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_up_to_the_limit_and_refuses_beyond() {
        let dir = std::env::temp_dir().join(format!("bounded-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f");
        std::fs::write(&path, [b'x'; 10]).unwrap();
        assert_eq!(read_limited(&path, 10).unwrap().len(), 10);
        assert!(matches!(
            read_limited(&path, 9),
            Err(LimitedReadError::TooLarge { limit: 9 })
        ));
        assert!(matches!(
            read_limited(dir.join("missing"), 9),
            Err(LimitedReadError::Io(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn an_endless_file_stops_at_the_limit() {
        assert!(matches!(
            read_limited("/dev/zero", 1 << 10),
            Err(LimitedReadError::TooLarge { limit: 1024 })
        ));
    }

    #[cfg(unix)]
    #[test]
    fn a_named_pipe_is_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("bounded-read-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("p");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success(), "mkfifo must work on a unix test machine");
        let err = read_limited(&fifo, 10).unwrap_err();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(err.to_string().contains("named pipe"), "{err}");
    }
}
