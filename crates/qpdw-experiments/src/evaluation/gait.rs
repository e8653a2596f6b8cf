//! The gait of a fixed τ and the experimenter's test of a stable walker (walks the
//! 50-step cap, gait of spectral radius ρ ≤ [`STABLE_RADIUS`]), shared by the training
//! run's evaluations, the cost study, the stability study and the baselines.

use biped_dynamics::Model;
use gait_analysis::{FixedPoint, StepCounter, StrideMap};
use qpdw_control::{ControlVector, WalkerEnvConfig};
use serde::{Deserialize, Serialize};

use super::{EVALUATION_CAP, evaluate};
use crate::ExperimentError;

/// The gait of a fixed τ ([`gait_analysis::closed_loop_gait`]: period 1, or 2 past a
/// flip). `None` if there is no gait (the walker falls from every guess start, or Newton
/// does not converge).
pub fn gait_of(model: &Model, tau: ControlVector) -> Result<Option<FixedPoint>, ExperimentError> {
    gait_counted(model, tau, None)
}

/// [`gait_of`], counting the steps it simulates into `counter` (a learner's evaluation
/// budget).
pub fn gait_counted(
    model: &Model,
    tau: ControlVector,
    counter: Option<&StepCounter>,
) -> Result<Option<FixedPoint>, ExperimentError> {
    let mut map = StrideMap::new(model.clone(), gait_analysis::Control::Intermittent(tau));
    if let Some(c) = counter {
        map = map.counting(c.clone());
    }
    Ok(gait_analysis::closed_loop_gait(&map)?)
}

/// Largest spectral radius that counts as a stable walker.
pub const STABLE_RADIUS: f64 = 0.5;

/// Whether `tau` walks the 50-step cap from the environment's start and its gait
/// (period 1 or 2) has ρ ≤ [`STABLE_RADIUS`].
pub fn is_stable_walker(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: ControlVector,
) -> Result<bool, ExperimentError> {
    if evaluate(model, env, tau, EVALUATION_CAP)?.steps_walked < EVALUATION_CAP {
        return Ok(false);
    }
    has_stable_gait(model, tau)
}

/// Whether the gait of `tau` (period 1 or 2) has ρ ≤ [`STABLE_RADIUS`]: the second half
/// of [`is_stable_walker`], for a caller that already knows τ walks the cap.
pub fn has_stable_gait(model: &Model, tau: ControlVector) -> Result<bool, ExperimentError> {
    Ok(gait_of(model, tau)?.is_some_and(|g| g.spectral_radius <= STABLE_RADIUS))
}

/// When a learner first held a stable walker.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FirstStable {
    /// Walker steps simulated by the learner up to then (learning and its evaluations).
    pub simulated_steps: u64,
    /// Episodes (or objective evaluations, for the model-based search) up to then.
    pub episodes: usize,
}
