//! The gait of a fixed τ and the experimenter's test of a stable walker, shared by the
//! training run's evaluations, the cost study, the stability study and the baselines.
//!
//! A gait is judged from a walk: τ walks [`EVALUATION_CAP`] steps from the
//! environment's (θˢ, ωˢ), the walk's heel strikes are classified
//! ([`crate::compute::walks::attractor_of`]: periodic of period p ≤ 16, aperiodic or unsettled),
//! and only a periodic walk has a gait: its orbit solved exactly by Newton on P^p from
//! the walk's last heel strike, with its spectral radius ρ. A *stable walker* walks the
//! cap on a periodic gait of ρ ≤ [`STABLE_RADIUS`]; a chaotic walk that never falls is
//! not one.

use biped_dynamics::{Model, WalkerState};
use gait_analysis::{Attractor, FixedPoint, NewtonSettings, StepCounter, StrideMap};
use qpdw_control::{ControlVector, WalkSummary, WalkerEnvConfig, WalkingEpisode};
use serde::{Deserialize, Serialize};

use super::EVALUATION_CAP;
use crate::ExperimentError;
use crate::compute::walks;

/// A walk of τ with what it settled on ([`walked_gait`]).
#[derive(Clone, Debug, PartialEq)]
pub struct WalkedGait {
    /// The walk (from the environment's start, cap [`EVALUATION_CAP`]).
    pub summary: WalkSummary,
    /// Its attractor.
    pub attractor: Attractor,
    /// The periodic orbit with its multipliers (periodic walks whose orbit Newton
    /// solves; `None` otherwise).
    pub gait: Option<FixedPoint>,
}

impl WalkedGait {
    /// Spectral radius of the gait (`None`: no periodic gait).
    pub fn spectral_radius(&self) -> Option<f64> {
        self.gait.as_ref().map(|g| g.spectral_radius)
    }

    /// Walks the cap on a periodic gait of ρ ≤ [`STABLE_RADIUS`].
    pub fn is_stable(&self) -> bool {
        self.summary.steps_walked >= EVALUATION_CAP
            && self.spectral_radius().is_some_and(|r| r <= STABLE_RADIUS)
    }
}

/// Walks `tau` [`EVALUATION_CAP`] steps from `env`'s start and judges the walk
/// ([`gait_of_walk`]); the steps of the orbit's Newton solve are counted into `counter`.
pub fn walked_gait(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    counter: Option<&StepCounter>,
) -> Result<WalkedGait, ExperimentError> {
    let mut episode = WalkingEpisode::new(model.clone(), env.theta0, env.omega0)?;
    let summary = episode.walk(tau, EVALUATION_CAP)?;
    gait_of_walk(model, tau, summary, &episode.run().state, counter)
}

/// The attractor of a walk already taken (`summary`, ending in `last`, the state after
/// its last heel strike) and, when it is periodic, its orbit solved by Newton on P^p
/// from `last` ([`gait_analysis::periodic_orbit`]).
pub fn gait_of_walk(
    model: &Model,
    tau: ControlVector,
    summary: WalkSummary,
    last: &WalkerState,
    counter: Option<&StepCounter>,
) -> Result<WalkedGait, ExperimentError> {
    let attractor = walks::attractor_of(&summary.steps)?;
    let gait = if attractor.is_periodic() {
        periodic_gait(model, tau, &attractor, last, counter)?
    } else {
        None
    };
    Ok(WalkedGait {
        summary,
        attractor,
        gait,
    })
}

/// The exact orbit of a periodic `attractor` of `tau`'s closed loop, from `last`.
pub fn periodic_gait(
    model: &Model,
    tau: ControlVector,
    attractor: &Attractor,
    last: &WalkerState,
    counter: Option<&StepCounter>,
) -> Result<Option<FixedPoint>, ExperimentError> {
    let mut map = StrideMap::new(model.clone(), gait_analysis::Control::Intermittent(tau));
    if let Some(c) = counter {
        map = map.counting(c.clone());
    }
    let guess = gait_analysis::encode(model, last)?;
    Ok(gait_analysis::periodic_orbit(
        &map,
        attractor,
        &guess,
        &NewtonSettings::default(),
    )?)
}

/// Largest spectral radius that counts as a stable walker.
pub const STABLE_RADIUS: f64 = 0.5;

/// Whether `tau` walks the 50-step cap from the environment's start on a periodic gait
/// of ρ ≤ [`STABLE_RADIUS`] ([`WalkedGait::is_stable`]).
pub fn is_stable_walker(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: ControlVector,
) -> Result<bool, ExperimentError> {
    Ok(walked_gait(model, env, tau, None)?.is_stable())
}

/// When a learner first held a stable walker.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FirstStable {
    /// Walker steps simulated by the learner up to then (learning and its evaluations).
    pub simulated_steps: u64,
    /// Episodes (or objective evaluations, for the model-based search) up to then.
    pub episodes: usize,
}
