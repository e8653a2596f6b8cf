//! `qpdw stage1`, `passive` and `reward`: the paper's experiments that need no
//! learned controller.

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::{commands, io};

use crate::args::{Cli, Command};
use crate::output::final_path;

/// `qpdw stage1` (the knee-locked scan), `passive` (the passive knee walker) and
/// `reward` (Fig. 3), each printed on one line.
pub(crate) fn paper(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    staged: Option<&io::StagedDir>,
    o: &mut String,
) -> Result<()> {
    match &cli.command {
        Command::Stage1 => {
            let r = commands::stage1(params, out)?;
            writeln!(
                o,
                "ωˢ = {:.4} rad/s ({:.0}°/s): {} steps, {:.3} m",
                r.best.omega,
                r.best.omega.to_degrees(),
                r.best.steps,
                r.best.distance
            )?;
        }
        Command::Passive => {
            let w = commands::passive(params, out)?;
            writeln!(
                o,
                "passive knee walker: {} after {} steps, {:.3} m",
                w.summary.outcome.name(),
                w.summary.steps_walked,
                w.summary.distance
            )?;
        }
        Command::Reward => {
            let files = commands::reward(out)?;
            writeln!(o, "wrote {}", final_path(staged, &files.svg).display())?;
        }
        _ => {}
    }
    Ok(())
}
