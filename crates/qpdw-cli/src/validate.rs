//! The checks before any work: every size and number of the command line against its
//! documented bound, and the parameter file.

use anyhow::{Context, Result};
use biped_dynamics::{ModelParams, Variant};
use qpdw_experiments::learning::Preset;
use qpdw_experiments::{io, limits};

use crate::args::{Cli, Command, tau_of};

/// The parameter file (bounded read, no repeated key, errors naming the file), or the
/// card's parameters.
pub(crate) fn load_params(cli: &Cli) -> Result<ModelParams> {
    let p = match &cli.params {
        Some(path) => {
            let text = io::read_json_text(path, biped_dynamics::MAX_PARAMS_FILE_BYTES)?;
            ModelParams::from_json_str(&text)
                .with_context(|| format!("parameter file {}", path.display()))?
        }
        None => ModelParams::default(),
    };
    p.validate(Variant::KneeFree)
        .or_else(|_| p.validate(Variant::KneeLocked))
        .with_context(|| match &cli.params {
            Some(path) => format!("invalid parameters in {}", path.display()),
            None => "invalid parameters".to_string(),
        })?;
    Ok(p)
}

/// Every size and number of the command line against its documented bound
/// ([`limits`]), before anything is read, computed or written.
pub(crate) fn validate_limits(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Train(a) => {
            limits::seed_range(cli.seed, a.seeds)?;
            limits::train(a.seeds, a.episodes, a.checkpoint_every, 1)?;
        }
        Command::Report {
            seeds,
            episodes,
            presets,
            ..
        } => {
            limits::seed_range(cli.seed, *seeds)?;
            let n = presets.as_ref().map_or(Preset::ALL.len(), Vec::len);
            limits::train(*seeds, *episodes, 0, n)?;
        }
        Command::Simulate {
            theta,
            omega,
            state,
            slope,
            max_steps,
            disturb_steps,
            ..
        } => {
            limits::simulate(theta.zip(*omega), *max_steps, disturb_steps)?;
            state.as_deref().map(limits::full_state).transpose()?;
            slope.map(limits::slope).transpose()?;
        }
        Command::Basin { n, max_steps, .. } => limits::basin(*n, *max_steps)?,
        Command::Continuation { to, .. } => {
            let settings = qpdw_experiments::analysis::ContinuationRunSettings::default();
            limits::continuation_to(*to, settings.continuation.start)?;
        }
        Command::Disturbance { steps, .. } => limits::pushes_within(steps, 50)?,
        Command::Animate(a) => limits::animate(
            a.theta,
            a.omega,
            a.max_steps,
            &a.disturb_steps,
            a.fps,
            a.speed,
            a.title.as_deref(),
        )?,
        _ => {}
    }
    let tau = match &cli.command {
        Command::Gait(g) | Command::Energy(g) | Command::Slopes(g) => g.tau.as_ref(),
        Command::Disturbance { gait, .. } => gait.tau.as_ref(),
        Command::LimitCycle { tau, .. }
        | Command::Continuation { tau, .. }
        | Command::Basin { tau, .. }
        | Command::Simulate { tau, .. } => tau.as_ref(),
        Command::Animate(a) => a.tau.as_ref(),
        _ => None,
    };
    tau.map(|t| tau_of(t)).transpose()?;
    Ok(())
}
