//! `qpdw limit-cycle`, `continuation` and `basin`: the gait-analysis experiments.

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_experiments::analysis::{BasinRunSettings, ContinuationRunSettings, GaitSpec};
use qpdw_experiments::figures::Outputs;
use qpdw_experiments::{commands, io};

use crate::args::{Cli, Command, tau_choice, tau_of};
use crate::output::{final_path, note_learned};

/// `qpdw limit-cycle`'s summary: the attractor, then the periodic orbit or the unstable
/// orbit nearby.
pub(crate) fn write_limit_cycle(g: &gait_analysis::AttractorGait, o: &mut String) -> Result<()> {
    let a = &g.attractor;
    let orbit_line = |fp: &gait_analysis::FixedPoint| {
        format!(
            "period {}: θ* = {:?}, multipliers {:?}, spectral radius {:.4} ({:?})",
            fp.period,
            fp.theta,
            fp.multipliers
                .iter()
                .map(|m| (m.re, m.im))
                .collect::<Vec<_>>(),
            fp.spectral_radius,
            fp.stability
        )
    };
    match (&g.gait, &g.unstable_orbit) {
        (Some(fp), _) => writeln!(o, "periodic attractor, {}", orbit_line(fp))?,
        (None, unstable) => {
            let character = match (a.aperiodicity, a.lyapunov) {
                (Some(c), Some(l)) => {
                    format!(" ({c:?}, largest Lyapunov exponent {l:.3} per step)")
                }
                _ => String::new(),
            };
            writeln!(
                o,
                "{} attractor{character}: no periodic gait (no period up to {} repeats to {:e})",
                a.kind.name(),
                gait_analysis::MAX_PERIOD,
                gait_analysis::REPEAT_TOLERANCE
            )?;
            if let Some(fp) = unstable {
                writeln!(o, "unstable orbit nearby, {}", orbit_line(fp))?;
            }
        }
    }
    Ok(())
}

/// The continued or scanned gait of `--tau`: the closed loop, labelled with τ.
pub(crate) fn closed_loop_spec(tau: &[f64]) -> Result<GaitSpec> {
    let t = tau_of(tau)?.to_array();
    Ok(GaitSpec::card_closed_loop(
        format!("closed loop, τ = {t:?}"),
        t,
    ))
}

/// `qpdw limit-cycle`, `continuation` and `basin`: the gait-analysis experiments.
pub(crate) fn analysis(
    cli: &Cli,
    params: &ModelParams,
    out: &Outputs,
    staged: Option<&io::StagedDir>,
    o: &mut String,
) -> Result<()> {
    match &cli.command {
        Command::LimitCycle { variant, tau, json } => {
            let choice = tau_choice(tau.as_deref(), cli.seed)?;
            let r = commands::limit_cycle(params, variant.variant(), choice, out)?;
            if let Some(t) = &r.tau {
                note_learned(t);
            }
            if *json {
                writeln!(o, "{}", serde_json::to_string(&r.gait)?)?;
            } else {
                write_limit_cycle(&r.gait, o)?;
            }
        }
        Command::Continuation { tau, to } => {
            let mut settings = ContinuationRunSettings::default();
            if let Some(t) = tau {
                settings.gait = closed_loop_spec(t)?;
            }
            settings.continuation.end = *to;
            let r = commands::continuation(params, &settings, out)?;
            for pd in &r.up.period_doublings {
                writeln!(
                    o,
                    "period doubling to period {} at slope {:.5} rad",
                    2 * pd.period,
                    pd.parameter
                )?;
            }
            let svg = final_path(staged, &out.figures.join("bifurcation.svg"));
            writeln!(o, "wrote {}", svg.display())?;
        }
        Command::Basin { tau, n, max_steps } => {
            let mut settings = BasinRunSettings::default();
            if let Some(t) = tau {
                settings.gait = closed_loop_spec(t)?;
            }
            settings.grid.theta.count = *n;
            settings.grid.omega.count = *n;
            settings.grid.max_steps = *max_steps;
            let r = commands::basin(params, &settings, out)?;
            writeln!(o, "{:?}", r.basin.counts)?;
            let svg = final_path(staged, &out.figures.join("basin.svg"));
            writeln!(o, "wrote {}", svg.display())?;
        }
        _ => {}
    }
    Ok(())
}
