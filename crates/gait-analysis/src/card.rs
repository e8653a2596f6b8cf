//! The model walker's gaits: the passive knee-locked limit cycle of stage 1 and the
//! closed-loop knee-free fixed point of a deterministic control vector τ (the quantitative
//! version of the paper's return-map argument, Fig. 15 and Table 3).
//!
//! Both start Newton from a *settled* state: the walker is run from model-§5 starts
//! (θ, ω) for [`GuessSettings::warmup`] steps, and the last post-impact state is the
//! guess. The first start that walks the warm-up and converges wins; the starts are tried
//! in the given order, so the result is deterministic.

use biped_dynamics::{Model, StepOutcome, Variant, WalkProgress};
use qpdw_control::ControlVector;
use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::fixed_point::{FixedPoint, NewtonSettings, find_fixed_point};
use crate::map::{Control, StrideMap};
use crate::section;

/// θˢ = π/6 of stage 1 (**paper**).
pub const CARD_THETA: f64 = std::f64::consts::FRAC_PI_6;

/// How the initial guess is obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuessSettings {
    /// Card-§5 starts (θ, ω) [rad, rad/s], tried in order.
    pub starts: Vec<(f64, f64)>,
    /// Steps walked before the state is used as the guess.
    pub warmup: usize,
}

impl Default for GuessSettings {
    /// θˢ = π/6 with ω = 63, 58, 61, 66, 54, 70, 50, 75 degrees per second (stage 1's
    /// walking range first, then wider).
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        GuessSettings {
            starts: [63.0, 58.0, 61.0, 66.0, 54.0, 70.0, 50.0, 75.0]
                .iter()
                .map(|w| (CARD_THETA, w * deg))
                .collect(),
            warmup: 30,
        }
    }
}

/// Walks `map` from the model-§5 start (θ, ω) for `warmup` steps and returns the last
/// post-impact section state.
pub fn settled_guess(
    map: &StrideMap,
    theta: f64,
    omega: f64,
    warmup: usize,
) -> Result<section::SectionState, AnalysisError> {
    let model = map.model();
    let mut run = WalkProgress::from_initial(model, theta, omega)?;
    let mut walker = map.walker();
    let mut act = map.actuation();
    let mut last = run.state;
    for n in 0..warmup {
        match map.step_run(&mut walker, &mut run, act.as_mut())? {
            StepOutcome::HeelStrike(r) => last = r.state,
            StepOutcome::Failed(f) => {
                return Err(AnalysisError::NoGait {
                    reason: format!(
                        "from (θ, ω) = ({theta}, {omega}) the walker ends in {:?} at step {n}",
                        f.failure
                    ),
                });
            }
        }
    }
    section::encode(model, &last)
}

/// The period-1 fixed point of `map`, from the first of `guess.starts` that walks the
/// warm-up and converges (see the module docs).
pub fn fixed_point_from_starts(
    map: &StrideMap,
    guess: &GuessSettings,
    newton: &NewtonSettings,
) -> Result<FixedPoint, AnalysisError> {
    let mut reasons = Vec::new();
    for &(theta, omega) in &guess.starts {
        let x = match settled_guess(map, theta, omega, guess.warmup) {
            Ok(x) => x,
            Err(AnalysisError::NoGait { reason }) => {
                reasons.push(reason);
                continue;
            }
            Err(e) => {
                reasons.push(e.to_string());
                continue;
            }
        };
        match find_fixed_point(map, &x, 1, newton) {
            Ok(fp) => return Ok(fp),
            Err(e) => reasons.push(format!("from (θ, ω) = ({theta}, {omega}): {e}")),
        }
    }
    Err(AnalysisError::NoGait {
        reason: if reasons.is_empty() {
            "no starts given".into()
        } else {
            reasons.join("; ")
        },
    })
}

/// The passive knee-locked limit cycle of the model walker (stage 1) at `model`'s
/// parameters (the model is re-validated knee-locked), with the default guess starts.
pub fn passive_limit_cycle(model: &Model) -> Result<FixedPoint, AnalysisError> {
    let model = model.with_variant(Variant::KneeLocked)?;
    let map = StrideMap::new(model, Control::Passive);
    fixed_point_from_starts(&map, &GuessSettings::default(), &NewtonSettings::default())
}

/// The closed-loop fixed point of the model's intermittent controller with the same
/// deterministic τ on every step (e.g. the learned τ̄ before and after learning), for
/// `model` in its own variant, with the default guess starts and Newton settings.
///
/// Fails with [`AnalysisError::NoGait`] if no start walks the warm-up (the passive
/// knee-free walker, τ = 0, falls: it has no gait to analyse).
pub fn closed_loop_fixed_point(
    model: &Model,
    tau: ControlVector,
) -> Result<FixedPoint, AnalysisError> {
    let map = StrideMap::new(model.clone(), Control::Intermittent(tau.check()?));
    fixed_point_from_starts(&map, &GuessSettings::default(), &NewtonSettings::default())
}
