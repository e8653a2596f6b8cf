//! `qpdw train`: learning over seeds, checkpointed.

use std::fmt::Write as _;

use anyhow::{Context, Result};
use biped_dynamics::ModelParams;
use qpdw_experiments::commands;
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::io;
use qpdw_experiments::learning;

use crate::args::{Cli, TrainArgs};

/// The schedule file (bounded read, no repeated key, errors naming the file and the
/// field).
fn load_schedule(path: &std::path::Path) -> Result<learning::Schedule> {
    let text = io::read_json_text(path, learning::schedule::MAX_SCHEDULE_FILE_BYTES)?;
    learning::Schedule::from_json_str(&text)
        .with_context(|| format!("schedule file {}", path.display()))
}

/// `qpdw train`: trains the seeds (checkpointed), writes the learning data and Fig. 8,
/// and prints what each seed's learner returns (text, or one JSON object).
pub(crate) fn train(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    a: &TrainArgs,
    o: &mut String,
) -> Result<()> {
    let preset = super::preset(&a.preset)?;
    let request = commands::TrainRequest {
        preset,
        seed: cli.seed,
        seeds: a.seeds,
        episodes: a.episodes,
        checkpoint_every: a.checkpoint_every,
        resume: a.resume,
        force: a.force,
        accuracy: a.accuracy.accuracy(),
        progress: !cli.quiet && !a.json,
        schedule: a.schedule.as_deref().map(load_schedule).transpose()?,
        init_from: a.init_from.clone(),
    };
    let report = commands::train(params, &request, out, &cli.out.join("checkpoints"))?;
    if a.json {
        writeln!(o, "{}", serde_json::to_string(&report)?)?;
    } else {
        for s in &report.seeds {
            writeln!(
                o,
                "seed {}: first 20-step episode {}, returned τ = {:?}: {} steps, spectral radius {}",
                s.seed,
                s.first_success.map_or("n/a".into(), |e| e.to_string()),
                s.tau,
                s.steps,
                s.spectral_radius
                    .map_or("– (no gait)".into(), |r| format!("{r:.3}"))
            )?;
        }
        writeln!(
            o,
            "returned controller walks 50 steps: {} of {} seeds",
            report.seeds.iter().filter(|s| s.steps >= 50).count(),
            report.seeds.len()
        )?;
    }
    Ok(())
}
