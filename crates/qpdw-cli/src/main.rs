//! `qpdw`: every experiment of Shibata et al. (2007) on the model's walker, from the
//! command line. `qpdw report` runs them all and writes docs/results.md.
//!
//! The binary only parses and prints: `args` holds the argument types, `validate` the
//! checks before any work, `run` where the output goes (locks, staging, stdout),
//! `commands` one module per command group, `output` the printing helpers.

use std::process::ExitCode;

use clap::Parser;

mod args;
mod commands;
mod output;
mod run;
mod validate;

use crate::args::Cli;
use crate::output::{RunFailure, say, stdout_open, usage_line};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // Usage errors on one line too (help and version still print in full).
        Err(e) if e.use_stderr() => {
            say(&format!("{} (see --help)", usage_line(&e.to_string())));
            return ExitCode::from(2);
        }
        // Help and version: printed as clap prints them, but a failed stdout (a full
        // disk, a closed pipe) is an error, not exit 0.
        Err(e) => {
            use std::io::Write;
            let printed = stdout_open()
                .and_then(|()| e.print())
                .and_then(|()| std::io::stdout().flush());
            return match printed {
                Ok(()) => ExitCode::SUCCESS,
                Err(err) => {
                    say(&format!("error: cannot write the output to stdout: {err}"));
                    ExitCode::from(1)
                }
            };
        }
    };
    // A closed stdout is refused before any work: the standard library drops writes to
    // a closed descriptor without an error, and a file opened later would take its
    // number.
    if let Err(e) = stdout_open() {
        say(&format!("error: cannot write the output to stdout: {e}"));
        return ExitCode::from(1);
    }
    match run::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(RunFailure::Run(e)) => {
            say(&format!(
                "error: {}",
                qpdw_experiments::error_chain(e.as_ref())
            ));
            ExitCode::from(2)
        }
        Err(RunFailure::Stdout(e)) => {
            say(&format!("error: cannot write the output to stdout: {e}"));
            ExitCode::from(1)
        }
    }
}
