//! The walking episode as a [`pg_rl::Environment`]: state s_n = (θ_n, ω_n), action τ,
//! reward of eq. (8) (model §8), terminated on a failure, truncated at the step cap.

use biped_dynamics::{Accuracy, Model, SimOptions};
use pg_rl::{Environment, Status, Step};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::control_vector::ControlVector;
use crate::episode::{StepResult, WalkingEpisode};
use crate::error::ControlError;

/// The paper's reward, eq. (8): r_n = θ_{n+1}·exp(−(θ_{n+1} − θ_n)²).
pub fn reward(theta_n: f64, theta_next: f64) -> f64 {
    regular_reward(theta_n, theta_next, 1.0)
}

/// Eq. (8) with a regularity weight κ: r_n = θ_{n+1}·exp(−κ(θ_{n+1} − θ_n)²). κ = 1 is
/// the paper's reward; a larger κ pays less for a stride that differs from the last, so
/// an alternating (flip) or slowly settling gait earns less than a regular one of the
/// same stride.
pub fn regular_reward(theta_n: f64, theta_next: f64, kappa: f64) -> f64 {
    let d = theta_next - theta_n;
    theta_next * (-kappa * d * d).exp()
}

fn default_regularity() -> f64 {
    1.0
}

/// Settings of the learning environment (model §8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkerEnvConfig {
    /// Initial inter-thigh angle θˢ \[rad\] (**paper**: π/6).
    pub theta0: f64,
    /// Initial angular velocity ωˢ \[rad/s\] (stage 1's result; **paper**: 58π/180).
    pub omega0: f64,
    /// Step cap of an episode (**paper**: 20).
    pub max_steps: usize,
    /// Treat a numerical breakdown (e.g. impact chattering) as a failed, terminal step
    /// with reward 0 instead of an error that stops training. Counted in
    /// [`WalkerEnv::numerical_failures`].
    pub numerical_failure_is_terminal: bool,
    /// Regularity weight κ of the reward ([`regular_reward`]; **paper**: 1). Finite, ≥ 0.
    #[serde(default = "default_regularity")]
    pub regularity: f64,
    /// Simulator accuracy of the learning episodes (default: the model's;
    /// [`Accuracy::Training`] is faster and not held to the model's event accuracy).
    /// Used by [`WalkerEnv::new`]; [`WalkerEnv::with_options`] takes explicit options.
    pub accuracy: Accuracy,
}

impl Default for WalkerEnvConfig {
    fn default() -> Self {
        WalkerEnvConfig {
            theta0: std::f64::consts::FRAC_PI_6,
            omega0: 58.0 * std::f64::consts::PI / 180.0,
            max_steps: 20,
            numerical_failure_is_terminal: true,
            regularity: 1.0,
            accuracy: Accuracy::Default,
        }
    }
}

/// The learner's environment: one [`WalkingEpisode`] per learning episode.
#[derive(Clone, Debug)]
pub struct WalkerEnv {
    model: Model,
    options: SimOptions,
    config: WalkerEnvConfig,
    episode: Option<WalkingEpisode>,
    numerical_failures: usize,
}

impl WalkerEnv {
    /// An environment for `model` (normally the knee-free variant).
    pub fn new(model: Model, config: WalkerEnvConfig) -> Result<Self, ControlError> {
        Self::with_options(model, SimOptions::with_accuracy(config.accuracy), config)
    }

    /// With explicit simulation options.
    pub fn with_options(
        model: Model,
        options: SimOptions,
        config: WalkerEnvConfig,
    ) -> Result<Self, ControlError> {
        if config.max_steps == 0 {
            return Err(ControlError::InvalidConfig {
                field: "max_steps",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        if !(config.regularity.is_finite() && config.regularity >= 0.0) {
            return Err(ControlError::InvalidConfig {
                field: "regularity",
                value: config.regularity,
                reason: "must be finite and ≥ 0",
            });
        }
        // Validates θ, ω and the options once, up front.
        WalkingEpisode::with_options(model.clone(), options, config.theta0, config.omega0)?;
        Ok(WalkerEnv {
            model,
            options,
            config,
            episode: None,
            numerical_failures: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &WalkerEnvConfig {
        &self.config
    }

    /// The current (or last) episode.
    pub fn episode(&self) -> Option<&WalkingEpisode> {
        self.episode.as_ref()
    }

    /// Steps that ended in a numerical breakdown treated as failures.
    pub fn numerical_failures(&self) -> usize {
        self.numerical_failures
    }
}

impl Environment<4> for WalkerEnv {
    type State = [f64; 2];
    type Error = ControlError;

    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<[f64; 2], ControlError> {
        let ep = WalkingEpisode::with_options(
            self.model.clone(),
            self.options,
            self.config.theta0,
            self.config.omega0,
        )?;
        let p = ep.current();
        self.episode = Some(ep);
        Ok([p.theta, p.omega])
    }

    fn step(&mut self, action: &[f64; 4]) -> Result<Step<[f64; 2]>, ControlError> {
        let tau = ControlVector::from_array(*action)?;
        let max_steps = self.config.max_steps;
        let terminal = self.config.numerical_failure_is_terminal;
        let ep = self.episode.as_mut().ok_or(ControlError::NotReset)?;
        let before = ep.current();
        let failed = Step {
            state: [f64::NAN, f64::NAN],
            reward: 0.0,
            status: Status::Terminated,
        };
        match ep.step(tau) {
            Ok(StepResult::Walked(s)) => {
                let state = [s.record.theta, s.record.omega];
                let status = if s.record.index >= max_steps {
                    Status::Truncated
                } else {
                    Status::Continue
                };
                Ok(Step {
                    state,
                    reward: regular_reward(before.theta, s.record.theta, self.config.regularity),
                    status,
                })
            }
            Ok(StepResult::Failed(_)) => Ok(failed),
            Err(ControlError::Sim(_)) if terminal => {
                self.numerical_failures += 1;
                Ok(failed)
            }
            Err(e) => Err(e),
        }
    }
}
