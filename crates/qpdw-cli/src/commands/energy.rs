//! `qpdw energy-front`: energy-efficient walking (the paper's future work).

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_experiments::energy_front::FrontConfig;
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::figures::energy::run_label;
use qpdw_experiments::{commands, limits};

use crate::args::{Cli, EnergyFrontArgs};

/// Runs the front and prints a line per (slope, weight) and per optimum, or one JSON
/// object.
pub(crate) fn energy_front(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    a: &EnergyFrontArgs,
    o: &mut String,
) -> Result<()> {
    let defaults = FrontConfig::default();
    let config = FrontConfig {
        slopes: a.slopes.clone().unwrap_or(defaults.slopes),
        weights: a.weights.clone().unwrap_or(defaults.weights),
        seeds: limits::seed_range(cli.seed, a.seeds)?,
        episodes: a.episodes,
        optimum_iterations: a.optimum_iterations,
        ..defaults
    };
    let front = commands::energy_front(params, &config, out)?;
    if a.json {
        writeln!(o, "{}", serde_json::to_string(&front)?)?;
        return Ok(());
    }
    let opt = |x: Option<f64>, d: usize| x.map_or("–".into(), |v| format!("{v:.d$}"));
    for r in &front.runs {
        let Some(p) = &r.study.final_policy else {
            continue;
        };
        writeln!(
            o,
            "{}: final τ̄ stable gaits {}/{}, policy walks {}/{}, median c_mt {} at {} m/s",
            run_label(r),
            p.stable_gaits,
            p.rows.len(),
            p.policy_walks,
            p.rows.len(),
            opt(p.median_c_mt, 3),
            opt(p.median_speed, 2),
        )?;
    }
    for m in front.optima.iter().flatten() {
        writeln!(
            o,
            "ε = {}: constrained optimum τ = {:.3?}: c_mt {} at {} m/s, recovery {}",
            m.slope,
            m.tau,
            opt(m.judged.c_mt, 3),
            opt(m.judged.speed, 2),
            opt(m.judged.recovery_all, 2),
        )?;
    }
    Ok(())
}
