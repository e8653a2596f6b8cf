//! `qpdw gait`, `energy`, `slopes` and `disturbance`: walks of the learned controller.

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::{commands, walks};

use crate::args::{Cli, Command, tau_choice};
use crate::output::{note_learned, opt};

/// `qpdw gait`, `energy`, `slopes` and `disturbance`: walks of the learned controller.
pub(crate) fn walk_experiment(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    o: &mut String,
) -> Result<()> {
    match &cli.command {
        Command::Gait(args) | Command::Energy(args) => {
            let r = commands::gait(params, tau_choice(args.tau.as_deref(), cli.seed)?, out)?;
            note_learned(&r.tau);
            let (w, e) = (&r.walk, &r.energy);
            writeln!(
                o,
                "τ = {:?}: {} steps ({}), ⟨θ_n⟩ = {}, c_mt = {} (actuator {}, gravity {})",
                r.tau.tau.to_array(),
                w.summary.steps_walked,
                w.summary.outcome.name(),
                opt(walks::steady_theta(&w.summary.steps)),
                opt(e.c_mt),
                opt(e.c_act),
                opt(e.c_grav)
            )?;
        }
        Command::Slopes(args) => {
            let (tau, study) =
                commands::slopes(params, tau_choice(args.tau.as_deref(), cli.seed)?, out)?;
            note_learned(&tau);
            for r in study.main {
                writeln!(
                    o,
                    "ε = {:.2}: {} steps ({})",
                    r.slope,
                    r.summary.steps_walked,
                    r.summary.outcome.name()
                )?;
            }
        }
        Command::Disturbance { gait, steps, json } => {
            let choice = tau_choice(gait.tau.as_deref(), cli.seed)?;
            let (tau, r) = commands::disturbance(params, choice, steps, out)?;
            note_learned(&tau);
            if *json {
                writeln!(o, "{}", serde_json::to_string(&r)?)?;
                return Ok(());
            }
            let attractor = gait_analysis::AttractorSummary::from(&r.attractor);
            match &r.recovery {
                Some(per_push) => writeln!(
                    o,
                    "{}: θ* = {:?}; recovery steps per push {:?}; mean {}",
                    attractor.label(),
                    r.theta_star,
                    per_push,
                    r.mean_recovery.map_or("n/a".into(), |m| format!("{m:.2}"))
                )?,
                None => writeln!(
                    o,
                    "{}: no periodic gait, so no recovery is counted (⟨θ_n⟩ = {:?})",
                    attractor.label(),
                    r.theta_star
                )?,
            }
        }
        _ => {}
    }
    Ok(())
}
