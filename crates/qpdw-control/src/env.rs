//! The walking episode as a [`pg_rl::Environment`]: state s_n = (θ_n, ω_n), action τ,
//! reward of eq. (8) (model §8), terminated on a failure, truncated at the step cap.
//!
//! One environment transition, [`TransitionRules::transition`], decides reward,
//! termination, truncation and which simulator errors are numerical failures; both
//! [`WalkerEnv`] and the Python binding (`qpdw-py`) step through it.

use biped_dynamics::{Accuracy, FailureRecord, Model, SimError, SimOptions};
use pg_rl::{Environment, Status, Step};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::control_vector::ControlVector;
use crate::disturbance::DisturbanceSchedule;
use crate::episode::{ControlledStep, StepResult, WalkingEpisode};
use crate::error::ControlError;
use crate::randomization::{InitNoise, Randomization};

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

/// Eq. (8) less an energy cost: r_n − λ·c_n with c_n = W_act,n/(m g Δx_n), the step's
/// actuator cost of transport (W_act,n the controller's work during the step, Δx_n the
/// hip's advance along the slope), clamped to [0, [`STEP_COST_CAP`]] (a step that does
/// not advance costs the cap). λ = 0 is eq. (8).
pub fn energy_reward(
    regular: f64,
    step_work: f64,
    weight_force: f64,
    advance: f64,
    lambda: f64,
) -> f64 {
    if lambda == 0.0 {
        return regular;
    }
    let cost = if advance > 0.0 && weight_force > 0.0 {
        (step_work / (weight_force * advance)).clamp(0.0, STEP_COST_CAP)
    } else {
        STEP_COST_CAP
    };
    regular - lambda * cost
}

/// The largest step cost of transport [`energy_reward`] charges (a step that hardly
/// advances would otherwise cost without bound).
pub const STEP_COST_CAP: f64 = 1.0;

fn default_regularity() -> f64 {
    1.0
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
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
    /// Treat a numerical breakdown ([`SimError::is_numerical`], e.g. impact chattering)
    /// as a failed, terminal step with reward 0 instead of an error that stops training.
    /// Counted in [`WalkerEnv::numerical_failures`]. An invalid state or option stays an
    /// error either way.
    pub numerical_failure_is_terminal: bool,
    /// Regularity weight κ of the reward ([`regular_reward`]; **paper**: 1). Finite, ≥ 0.
    #[serde(default = "default_regularity")]
    pub regularity: f64,
    /// Energy weight λ of the reward ([`energy_reward`]: eq. (8) less λ times the step's
    /// actuator cost of transport). Finite, ≥ 0; 0 (the paper's reward) by default, and
    /// then not written out.
    #[serde(skip_serializing_if = "is_zero")]
    pub energy_cost: f64,
    /// Simulator accuracy of the learning episodes (default: the model's;
    /// [`Accuracy::Training`] is faster and not held to the model's event accuracy).
    /// Used by [`WalkerEnv::new`]; [`WalkerEnv::with_options`] takes explicit options.
    pub accuracy: Accuracy,
    /// Uniform noise on every episode's start (θˢ, ωˢ), drawn from the generator
    /// [`WalkerEnv`]'s reset receives ([`InitNoise::draw`]). Off by default (and then
    /// not written out).
    #[serde(skip_serializing_if = "InitNoise::is_off")]
    pub init_noise: InitNoise,
    /// Probability that a step of an episode receives the paper's hip push, each step
    /// independently, drawn at the reset after the start's noise
    /// ([`Randomization::draw_pushes`]). In \[0, 1\]; 0 by default (and then not
    /// written out).
    #[serde(skip_serializing_if = "is_zero")]
    pub push_probability: f64,
}

impl Default for WalkerEnvConfig {
    fn default() -> Self {
        WalkerEnvConfig {
            theta0: std::f64::consts::FRAC_PI_6,
            omega0: 58.0 * std::f64::consts::PI / 180.0,
            max_steps: 20,
            numerical_failure_is_terminal: true,
            regularity: 1.0,
            energy_cost: 0.0,
            accuracy: Accuracy::Default,
            init_noise: InitNoise::NONE,
            push_probability: 0.0,
        }
    }
}

impl WalkerEnvConfig {
    /// The rules of one transition: step cap, reward weight, numerical failures.
    pub fn rules(&self) -> TransitionRules {
        TransitionRules {
            max_steps: self.max_steps,
            regularity: self.regularity,
            energy_cost: self.energy_cost,
            numerical_failure_is_terminal: self.numerical_failure_is_terminal,
        }
    }

    /// What a reset draws: the start's noise and the random pushes.
    pub fn randomization(&self) -> Randomization {
        Randomization {
            init_noise: self.init_noise,
            push_probability: self.push_probability,
        }
    }
}

/// What decides one environment transition (the part of [`WalkerEnvConfig`] that
/// [`TransitionRules::transition`] reads).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransitionRules {
    /// Step cap: the transition reaching heel strike `max_steps` is truncated. ≥ 1.
    pub max_steps: usize,
    /// Regularity weight κ of the reward ([`regular_reward`]). Finite, ≥ 0.
    pub regularity: f64,
    /// Energy weight λ of the reward ([`energy_reward`]). Finite, ≥ 0.
    pub energy_cost: f64,
    /// A numerical breakdown ([`SimError::is_numerical`]) ends the episode as a
    /// failure ([`StepEnd::Breakdown`]) instead of being returned as an error.
    pub numerical_failure_is_terminal: bool,
}

impl Default for TransitionRules {
    /// The rules of [`WalkerEnvConfig::default`]: the paper's 20 steps and κ = 1,
    /// numerical breakdowns terminal.
    fn default() -> Self {
        WalkerEnvConfig::default().rules()
    }
}

/// How the walking step of one transition ended.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum StepEnd {
    /// A heel strike: the walker goes on (or is cut off at the step cap).
    Walked(ControlledStep),
    /// A walking failure (fall, scuff, …): terminal.
    Failed(FailureRecord),
    /// A numerical breakdown of the simulator treated as a failure: terminal.
    Breakdown(SimError),
}

/// One walking step of the environment: how it ended, its reward and the episode's
/// status (pg-rl's [`Transition`](pg_rl::Transition) is the learner's tuple built from it).
#[derive(Clone, Debug, PartialEq)]
pub struct WalkerStep {
    /// How the walking step ended.
    pub end: StepEnd,
    /// r_n of [`regular_reward`] (less the energy cost, [`energy_reward`]) on a heel
    /// strike; 0 on a failure or breakdown.
    pub reward: f64,
    /// [`Status::Continue`], [`Status::Truncated`] at the step cap, or
    /// [`Status::Terminated`] on a failure or breakdown.
    pub status: Status,
}

impl TransitionRules {
    /// Checks the rules, naming a bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.max_steps == 0 {
            return Err(ControlError::InvalidConfig {
                field: "max_steps",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        if !(self.regularity.is_finite() && self.regularity >= 0.0) {
            return Err(ControlError::InvalidConfig {
                field: "regularity",
                value: self.regularity,
                reason: "must be finite and ≥ 0",
            });
        }
        if !(self.energy_cost.is_finite() && self.energy_cost >= 0.0) {
            return Err(ControlError::InvalidConfig {
                field: "energy_cost",
                value: self.energy_cost,
                reason: "must be finite and ≥ 0",
            });
        }
        Ok(())
    }

    /// One walking step of `episode` under `tau`: a heel strike earns
    /// r = θ_{n+1}·exp(−κ(θ_{n+1} − θ_n)²) and is truncated at heel strike `max_steps`;
    /// a failure, or a numerical breakdown when that is terminal, ends the episode with
    /// reward 0. Any other error (an invalid input, a breakdown that is not terminal)
    /// is returned.
    pub fn transition(
        &self,
        episode: &mut WalkingEpisode,
        tau: ControlVector,
    ) -> Result<WalkerStep, ControlError> {
        let before = episode.current();
        let failed = |end| WalkerStep {
            end,
            reward: 0.0,
            status: Status::Terminated,
        };
        match episode.step(tau) {
            Ok(StepResult::Walked(s)) => Ok(WalkerStep {
                reward: energy_reward(
                    regular_reward(before.theta, s.record.theta, self.regularity),
                    s.record.work.actuator,
                    episode.model().total_mass() * episode.model().params().gravity,
                    s.record.x_hip - before.x_hip,
                    self.energy_cost,
                ),
                status: if s.record.index >= self.max_steps {
                    Status::Truncated
                } else {
                    Status::Continue
                },
                end: StepEnd::Walked(s),
            }),
            Ok(StepResult::Failed(f)) => Ok(failed(StepEnd::Failed(f))),
            Err(ControlError::Sim(e)) if self.numerical_failure_is_terminal && e.is_numerical() => {
                Ok(failed(StepEnd::Breakdown(e)))
            }
            Err(e) => Err(e),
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
        config.rules().validate()?;
        config.randomization().validate()?;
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

    /// The walker the next episode starts on.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Replaces the walker from the next reset on (a schedule's change of slope or
    /// masses); the configuration (start, step cap, reward, noise) stays, and an episode
    /// under way keeps its walker.
    ///
    /// # Errors
    /// [`ControlError`] if the start (θˢ, ωˢ) is not a valid state of `model`; the
    /// walker is then unchanged.
    pub fn set_model(&mut self, model: Model) -> Result<(), ControlError> {
        let c = &self.config;
        WalkingEpisode::with_options(model.clone(), self.options, c.theta0, c.omega0)?;
        self.model = model;
        Ok(())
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

    /// A new episode from (θˢ, ωˢ) plus the configured noise, pushed on the configured
    /// random steps, both drawn from `rng` ([`Randomization::draw`]); with neither (the
    /// default) nothing is drawn.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<[f64; 2], ControlError> {
        let c = &self.config;
        let start = c.randomization().draw(rng, c.theta0, c.omega0, c.max_steps);
        let mut ep = WalkingEpisode::with_options(
            self.model.clone(),
            self.options,
            start.theta,
            start.omega,
        )?;
        if !start.pushes.is_empty() {
            ep = ep.with_disturbances(DisturbanceSchedule {
                steps: start.pushes,
                ..DisturbanceSchedule::none()
            })?;
        }
        let p = ep.current();
        self.episode = Some(ep);
        Ok([p.theta, p.omega])
    }

    fn step(&mut self, action: &[f64; 4]) -> Result<Step<[f64; 2]>, ControlError> {
        let tau = ControlVector::from_array(*action)?;
        let rules = self.config.rules();
        let ep = self.episode.as_mut().ok_or(ControlError::NotReset)?;
        let t = rules.transition(ep, tau)?;
        let state = match &t.end {
            StepEnd::Walked(s) => [s.record.theta, s.record.omega],
            StepEnd::Failed(_) => [f64::NAN, f64::NAN],
            StepEnd::Breakdown(_) => {
                self.numerical_failures += 1;
                [f64::NAN, f64::NAN]
            }
        };
        Ok(Step {
            state,
            reward: t.reward,
            status: t.status,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_dynamics::{ModelParams, Variant};

    fn model() -> Model {
        ModelParams::default().check(Variant::KneeFree).unwrap()
    }

    /// A walking controller of the default walker (docs/results.md's learned τ̄).
    const TAU: [f64; 4] = [2.1681, 0.1262, 0.9002, 0.1583];

    /// λ = 0 is eq. (8) bit for bit; λ > 0 subtracts λ times the step's cost of
    /// transport W/(m g Δx); a step that does not advance costs the cap.
    #[test]
    fn the_energy_reward_charges_the_step_cost_of_transport() {
        let r = regular_reward(0.5, 0.55, 1.0);
        assert_eq!(
            energy_reward(r, 2.0, 100.0, 0.4, 0.0).to_bits(),
            r.to_bits()
        );
        approx::assert_relative_eq!(
            energy_reward(r, 2.0, 100.0, 0.4, 3.0),
            r - 3.0 * 2.0 / 40.0,
            epsilon = 1e-15
        );
        assert_eq!(
            energy_reward(r, 2.0, 100.0, 0.0, 3.0),
            r - 3.0 * STEP_COST_CAP
        );
        assert_eq!(energy_reward(r, 1e9, 1.0, 0.1, 1.0), r - STEP_COST_CAP);
    }

    /// The learning environment's reward charges the step's own actuator work: with
    /// λ > 0 a walking step earns less than with λ = 0, by λ·W_act,n/(m g Δx_n).
    #[test]
    fn the_environment_reward_sees_the_actuator_work() {
        let tau = ControlVector::from_array(TAU).unwrap();
        let plain = WalkerEnvConfig::default();
        let costly = WalkerEnvConfig {
            energy_cost: 2.0,
            ..plain
        };
        let mut a = WalkingEpisode::new(model(), plain.theta0, plain.omega0).unwrap();
        let mut b = a.clone();
        let before = a.current();
        let ra = plain.rules().transition(&mut a, tau).unwrap();
        let rb = costly.rules().transition(&mut b, tau).unwrap();
        let StepEnd::Walked(s) = &ra.end else {
            panic!("the learned τ̄ walks its first step: {:?}", ra.end);
        };
        let m = model();
        let mg = m.total_mass() * m.params().gravity;
        let cost = s.record.work.actuator / (mg * (s.record.x_hip - before.x_hip));
        assert!(cost > 0.0);
        approx::assert_relative_eq!(rb.reward, ra.reward - 2.0 * cost, epsilon = 1e-12);
        let bad = WalkerEnvConfig {
            energy_cost: -1.0,
            ..plain
        };
        assert!(matches!(
            bad.rules().validate(),
            Err(ControlError::InvalidConfig {
                field: "energy_cost",
                ..
            })
        ));
    }

    /// Options under which the second discrete event of a step is "chattering".
    fn chattering_episode() -> WalkingEpisode {
        let options = SimOptions {
            chatter_events: 2,
            chatter_window: 10.0,
            ..SimOptions::default()
        };
        let c = WalkerEnvConfig::default();
        WalkingEpisode::with_options(model(), options, c.theta0, c.omega0).unwrap()
    }

    #[test]
    fn only_breakdowns_of_a_valid_run_are_numerical() {
        let invalid_state = SimError::InvalidState {
            field: "theta",
            value: f64::NAN,
            reason: "must be finite",
        };
        let invalid_option = SimError::InvalidOption {
            field: "stall_time",
            value: -1.0,
            reason: "must be positive",
        };
        assert!(!invalid_state.is_numerical());
        assert!(!invalid_option.is_numerical());
        let chattering = SimError::Chattering {
            t: 1.0,
            count: 64,
            window: 1e-9,
        };
        assert!(chattering.is_numerical());
        assert!(SimError::SingularImpact { t: 1.0 }.is_numerical());
    }

    #[test]
    fn a_terminal_breakdown_ends_the_episode_with_reward_0() {
        let rules = TransitionRules::default();
        let mut ep = chattering_episode();
        let t = rules
            .transition(&mut ep, ControlVector::from_array(TAU).unwrap())
            .unwrap();
        assert!(
            matches!(&t.end, StepEnd::Breakdown(e) if e.reason_name() == "chattering"),
            "{:?}",
            t.end
        );
        assert_eq!((t.reward, t.status), (0.0, Status::Terminated));
    }

    #[test]
    fn a_breakdown_that_is_not_terminal_is_an_error() {
        let rules = TransitionRules {
            numerical_failure_is_terminal: false,
            ..TransitionRules::default()
        };
        let mut ep = chattering_episode();
        let e = rules
            .transition(&mut ep, ControlVector::from_array(TAU).unwrap())
            .unwrap_err();
        assert!(
            matches!(e, ControlError::Sim(ref s) if s.is_numerical()),
            "{e}"
        );
    }

    #[test]
    fn a_new_walker_takes_over_at_the_next_reset() {
        use rand::SeedableRng;
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(0);
        let mut env = WalkerEnv::new(model(), WalkerEnvConfig::default()).unwrap();
        let first_step = |env: &mut WalkerEnv, rng: &mut rand::rngs::Xoshiro256PlusPlus| {
            env.reset(rng).unwrap();
            env.step(&TAU).unwrap().state
        };
        let before = first_step(&mut env, &mut rng);
        let steeper = ModelParams {
            slope: 0.06,
            ..ModelParams::default()
        };
        env.reset(&mut rng).unwrap();
        env.set_model(steeper.check(Variant::KneeFree).unwrap())
            .unwrap();
        assert_eq!(env.model().params().slope, 0.06);
        let under_way = env.step(&TAU).unwrap().state;
        assert_eq!(under_way, before, "the episode under way keeps its walker");
        let after = first_step(&mut env, &mut rng);
        assert_ne!(after, before, "the next episode walks on the new slope");
    }

    #[test]
    fn heel_strikes_earn_the_weighted_reward_and_truncate_at_the_cap() {
        let rules = TransitionRules {
            max_steps: 3,
            regularity: 4.0,
            ..TransitionRules::default()
        };
        let c = WalkerEnvConfig::default();
        let mut ep = WalkingEpisode::new(model(), c.theta0, c.omega0).unwrap();
        let tau = ControlVector::from_array(TAU).unwrap();
        for n in 1..=3 {
            let before = ep.current().theta;
            let t = rules.transition(&mut ep, tau).unwrap();
            let StepEnd::Walked(s) = &t.end else {
                panic!("step {n}: {:?}", t.end);
            };
            assert_eq!(t.reward, regular_reward(before, s.record.theta, 4.0));
            let expected = if n == 3 {
                Status::Truncated
            } else {
                Status::Continue
            };
            assert_eq!(t.status, expected, "step {n}");
        }
    }

    #[test]
    fn rules_name_a_bad_field() {
        for (rules, field) in [
            (
                TransitionRules {
                    max_steps: 0,
                    ..TransitionRules::default()
                },
                "max_steps",
            ),
            (
                TransitionRules {
                    regularity: f64::NAN,
                    ..TransitionRules::default()
                },
                "regularity",
            ),
        ] {
            let e = rules.validate().unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
        }
    }
}
