//! `qpdw simulate`: one walk with a fixed τ, the scripting interface.

use std::fmt::Write as _;

use anyhow::Result;
use biped_dynamics::ModelParams;
use qpdw_control::ControlVector;
use qpdw_experiments::simulate;

use crate::args::{Cli, Command, start_of, tau_of};
use crate::output::opt;

/// `qpdw simulate`'s arguments as the library's [`simulate::SimulateSpec`], run and
/// printed.
pub(crate) fn simulate_args(cli: &Cli, params: &ModelParams, o: &mut String) -> Result<()> {
    let Command::Simulate {
        variant,
        theta,
        omega,
        state,
        slope,
        tau,
        max_steps,
        disturb_steps,
        json,
        accuracy,
    } = &cli.command
    else {
        return Ok(());
    };
    let spec = simulate::SimulateSpec {
        variant: variant.variant(),
        accuracy: accuracy.accuracy(),
        start: start_of(*theta, *omega, state.as_deref())?,
        slope: *slope,
        tau: tau.as_deref().map_or(Ok(ControlVector::ZERO), tau_of)?,
        max_steps: *max_steps,
        disturb_steps: disturb_steps.clone(),
    };
    simulate_cmd(params, &spec, *json, o)
}

/// `qpdw simulate`: one walk with a fixed τ (the library's [`simulate::simulate`]),
/// printed as one line or as its JSON record.
pub(crate) fn simulate_cmd(
    params: &ModelParams,
    spec: &simulate::SimulateSpec,
    json_out: bool,
    o: &mut String,
) -> Result<()> {
    let r = simulate::simulate(params, spec)?;
    if json_out {
        writeln!(o, "{}", serde_json::to_string(&r)?)?;
    } else {
        writeln!(
            o,
            "{}: {} steps ({} stumbles), distance {:.4} m, W_act {:.4} J, c_mt {}",
            r.outcome,
            r.steps_walked,
            r.stumbles,
            r.distance,
            r.w_act,
            opt(r.c_mt)
        )?;
    }
    Ok(())
}
