//! `qpdw report`: every experiment, into DIR/results.md with figures and data.

use std::fmt::Write as _;

use anyhow::{Context, Result};
use biped_dynamics::ModelParams;
use qpdw_experiments::learning::Preset;
use qpdw_experiments::report::{self, ReportConfig};

use crate::args::{Cli, Command};

/// `qpdw report`: every experiment, written to DIR/results.md with figures and data.
pub(crate) fn report_cmd(cli: &Cli, params: &ModelParams, o: &mut String) -> Result<()> {
    let Command::Report {
        dir,
        seeds,
        episodes,
        presets,
        no_adaptation,
        no_adaptation_held_out,
    } = &cli.command
    else {
        return Ok(());
    };
    let presets = match presets {
        None => Preset::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| Preset::from_name(n).with_context(|| format!("unknown preset `{n}`")))
            .collect::<Result<Vec<_>>>()?,
    };
    let config = ReportConfig {
        dir: dir.clone(),
        seeds: *seeds,
        base_seed: cli.seed,
        episodes: *episodes,
        presets,
        progress: !cli.quiet,
        adaptation: !no_adaptation,
        adaptation_held_out: !no_adaptation && !no_adaptation_held_out,
        ..ReportConfig::default()
    };
    let path = report::run(params, &config)?;
    writeln!(o, "wrote {}", path.display())?;
    Ok(())
}
