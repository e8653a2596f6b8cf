//! Output helpers: what a run prints and how it fails. One-line messages on stderr
//! made safe for a terminal, the exit status of a failure, the check that stdout can
//! take the output (even when descriptor 1 was closed at start), the command's output
//! written to stdout whole, and the small formatters the commands share.

use std::path::{Path, PathBuf};

use qpdw_experiments::commands::{self, ChosenTau};
use qpdw_experiments::{io, message};

/// Why a run failed: its own error (exit status 2) or the standard output (status 1).
pub(crate) enum RunFailure {
    /// A refusal or an error of the command.
    Run(anyhow::Error),
    /// Writing the command's output to stdout failed (a closed pipe, a full disk).
    Stdout(std::io::Error),
}

impl<E: Into<anyhow::Error>> From<E> for RunFailure {
    fn from(e: E) -> RunFailure {
        RunFailure::Run(e.into())
    }
}

/// One line on stderr, made safe for a terminal ([`message::for_terminal`]: bounded,
/// control characters escaped). A failing stderr is ignored: there is nowhere left to
/// report it.
pub(crate) fn say(text: &str) {
    use std::io::Write;
    let line = message::for_terminal(text);
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// clap's usage error as one line: the message and what it lists (a missing required
/// argument is named), without the usage block and tips.
pub(crate) fn usage_line(text: &str) -> String {
    let mut parts = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !line.is_empty() && !line.starts_with("tip:") {
            parts.push(line);
        }
    }
    if parts.is_empty() {
        "error: invalid arguments".to_string()
    } else {
        parts.join(" ")
    }
}

/// Whether file descriptor 1 was closed when the process started (set by
/// [`STDOUT_AT_START`] before `main`).
pub(crate) static STDOUT_CLOSED: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Records whether stdout is open, before the standard library's start-up code runs:
/// that code opens `/dev/null` on a closed standard descriptor, after which every
/// write to stdout "succeeds" and `qpdw simulate --json >&-` would exit 0 with its
/// output lost. A constructor in `.init_array` runs before `main` (ELF: Linux).
#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".init_array")]
pub(crate) static STDOUT_AT_START: extern "C" fn() = {
    extern "C" fn check() {
        // SAFETY: descriptor 1 is only borrowed for the duplicate, which fails with
        // EBADF when it is closed; nothing else runs yet.
        let fd = unsafe { std::os::fd::BorrowedFd::borrow_raw(1) };
        if fd.try_clone_to_owned().is_err() {
            STDOUT_CLOSED.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
    check
};

/// Whether stdout can take the output: refused when descriptor 1 was closed at start
/// (`EBADF`; see [`STDOUT_AT_START`]) or is closed now.
pub(crate) fn stdout_open() -> std::io::Result<()> {
    if STDOUT_CLOSED.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(std::io::Error::from_raw_os_error(9));
    }
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        std::io::stdout().as_fd().try_clone_to_owned().map(drop)
    }
    #[cfg(not(unix))]
    Ok(())
}

/// Writes the command's whole output to stdout and flushes it.
pub(crate) fn write_stdout(text: &str) -> Result<(), RunFailure> {
    use std::io::Write;
    stdout_open().map_err(RunFailure::Stdout)?;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(RunFailure::Stdout)
}

/// Says on stderr which controller was learned (the walk's τ was not given).
pub(crate) fn note_learned(tau: &ChosenTau) {
    if let Some(seed) = tau.learned_seed {
        let m = tau.tau.to_array();
        say(&format!(
            "learned τ (stable, seed {seed}, {} episodes, returned controller) = {m:?}",
            commands::LEARNED_TAU_EPISODES
        ));
    }
}

/// An optional number for text output (`n/a` when undefined).
pub(crate) fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_string(), |v| format!("{v:.4}"))
}

/// Where a staged file will be after the commit (for messages).
pub(crate) fn final_path(staged: Option<&io::StagedDir>, path: &Path) -> PathBuf {
    staged.map_or_else(|| path.to_path_buf(), |s| s.final_path(path))
}
