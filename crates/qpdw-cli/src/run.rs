//! Where a command's output goes: the thread count, then the output location locked
//! and staged, the subcommand dispatched to its command group, its text printed and its
//! files moved in.

use anyhow::{Context, Result};
use biped_dynamics::ModelParams;
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::{commands, io, limits};

use crate::args::{Cli, Command};
use crate::commands::{adapt, analysis, animate, energy, paper, report, simulate, train, walks};
use crate::output::{RunFailure, say, write_stdout};
use crate::validate::{load_params, validate_limits};

/// Checks, runs and prints the command. Whatever writes into `--out` holds its lock
/// ([`io::OutLock`]) and stages its files ([`io::StagedDir`]). The staged files are
/// checked against the target before anything is printed (a blocked target prints
/// nothing), and the output is written to stdout before the files are moved in, so a
/// failed stdout leaves `--out` untouched.
pub(crate) fn run(cli: Cli) -> Result<(), RunFailure> {
    validate_limits(&cli)?;
    if let Some(n) = cli.threads {
        let threads = limits::threads(n, limits::available_cores())?;
        if let Some(w) = &threads.warning {
            say(&format!("warning: {w}"));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.count)
            .build_global()
            .context("cannot set the thread count")?;
    }
    let params = load_params(&cli)?;
    let mut text = String::new();
    match &cli.command {
        // Writes nothing but stdout.
        Command::Simulate { .. } => {
            dispatch(&cli, &params, &Outputs::under(&cli.out), None, &mut text)?;
            return write_stdout(&text);
        }
        // `report::run` stages its `--dir` itself.
        Command::Report { dir, .. } => {
            let _lock = io::OutLock::acquire(dir)?;
            report::report_cmd(&cli, &params, &mut text)?;
            return write_stdout(&text);
        }
        _ => {}
    }
    // Declared before the staging directory, so the lock is released after it is gone;
    // taken after the staging directory is made (which refuses an unusable `--out`,
    // such as a file, before a lock file is put beside it).
    let _lock: io::OutLock;
    if let Command::Animate(args) = &cli.command {
        let layout = commands::AnimateLayout::of(&cli.out)?;
        let staged = io::StagedDir::new(&layout.dir)?;
        _lock = io::OutLock::acquire(&cli.out)?;
        animate::animate(
            &params, args, cli.seed, &cli.out, &layout, &staged, &mut text,
        )?;
        staged.staged_files()?;
        write_stdout(&text)?;
        staged.commit()?;
        return Ok(());
    }
    // Results go to a staging directory, moved into --out only when the command
    // succeeded: a failed run leaves no result files (checkpoints are not staged).
    let staged = io::StagedDir::new(&cli.out)?;
    _lock = io::OutLock::acquire(&cli.out)?;
    let out = Outputs::under(staged.path());
    io::ensure_dir(&out.data)?;
    io::ensure_dir(&out.figures)?;
    dispatch(&cli, &params, &out, Some(&staged), &mut text)?;
    staged.staged_files()?;
    write_stdout(&text)?;
    staged.commit()?;
    Ok(())
}

/// Runs the subcommand into the staged output directory `out` (`staged`: `None` for
/// `simulate`, which writes no file), its output appended to `o`.
pub(crate) fn dispatch(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    staged: Option<&io::StagedDir>,
    o: &mut String,
) -> Result<()> {
    match &cli.command {
        Command::Stage1 | Command::Passive | Command::Reward => {
            paper::paper(cli, params, out, staged, o)?
        }
        Command::Train(a) => train::train(cli, params, out, a, o)?,
        Command::EnergyFront(a) => energy::energy_front(cli, params, out, a, o)?,
        Command::Adapt(a) => adapt::adapt(cli, params, out, a, o)?,
        Command::Gait(_)
        | Command::Energy(_)
        | Command::Slopes(_)
        | Command::Disturbance { .. } => walks::walk_experiment(cli, params, out, o)?,
        Command::LimitCycle { .. } | Command::Continuation { .. } | Command::Basin { .. } => {
            analysis::analysis(cli, params, out, staged, o)?
        }
        Command::Simulate { .. } => simulate::simulate_args(cli, params, o)?,
        // Run by `run` (their own output locations).
        Command::Animate(_) | Command::Report { .. } => {}
    }
    Ok(())
}
