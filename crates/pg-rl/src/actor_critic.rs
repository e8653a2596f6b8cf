//! The actor-critic learner: eqs. (1)–(5) of the paper, one transition at a time, plus
//! JSON persistence of its whole state.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::config::{ActorCriticConfig, SigmaSchedule, ValidConfig};
use crate::critic::TabularCritic;
use crate::env::{StateVector, Status};
use crate::error::{ConfigError, LearnError, PersistError, PolicyError};
use crate::policy::GaussianPolicy;
use crate::serde_util::arr;

/// One transition (s, τ, r, s′, status) to learn from.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a, S: ?Sized, const N: usize> {
    /// The state s the action was taken in.
    pub state: &'a S,
    /// The action τ taken (normally from [`ActorCritic::act`] at the current τ̄).
    pub action: &'a [f64; N],
    /// The reward r.
    pub reward: f64,
    /// The next state s′ (not read when `status` is [`Status::Terminated`]).
    pub next_state: &'a S,
    /// How the step left the episode.
    pub status: Status,
}

/// What one [`ActorCritic::learn`] call computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update<const N: usize> {
    /// The TD error δ of eq. (1).
    pub td_error: f64,
    /// The critic cell of s.
    pub cell: usize,
    /// The critic cell of s′ (`None` after a termination, where V(s′) = 0).
    pub next_cell: Option<usize>,
    /// The eligibility e of eq. (3).
    pub eligibility: [f64; N],
}

/// The Kimura–Kobayashi stochastic policy-gradient actor-critic (Shibata et al. 2007, §3).
///
/// Per transition (s, τ, r, s′), in this order:
///
/// 1. δ = r + γV(s′) − V(s), with V(s′) = 0 if the step terminated (eq. 1);
/// 2. V(s) ← V(s) + αδ (eq. 2);
/// 3. e = ∂ ln π(τ | τ̄)/∂τ̄ at the current τ̄ (eq. 3; see [`Score`](crate::Score));
/// 4. D ← e + βD (eq. 4; D = 0 at the start of every episode);
/// 5. τ̄ᵢ ← clamp(τ̄ᵢ + (α_p δ)·Dᵢ·kᵢ) (eq. 5), kᵢ = `lr_scale[i]`, times σᵢ² with
///    `natural_gradient`; clamped into the mean bounds.
///
/// All randomness comes from one [`Xoshiro256PlusPlus`] seeded with
/// [`seed_from_u64`](SeedableRng::seed_from_u64); the whole state (config, τ̄, σ, V, D, RNG,
/// counters) round-trips through [`to_json`](Self::to_json) / [`from_json`](Self::from_json)
/// and a loaded learner continues bit for bit. The learner is itself a serde value
/// (`Serialize` + `Deserialize`, through the same versioned state, validated on the way
/// in), so a containing document holds it as a JSON object rather than a string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "LearnerState<N>", try_from = "LearnerState<N>")]
pub struct ActorCritic<const N: usize> {
    config: ValidConfig<N>,
    policy: GaussianPolicy<N>,
    critic: TabularCritic,
    trace: [f64; N],
    rng: Xoshiro256PlusPlus,
    episodes: u64,
    steps: u64,
    /// Total steps when the current episode began (for the episode length).
    episode_start_steps: u64,
    /// EMA of episode lengths, for [`SigmaSchedule::Adaptive`].
    length_average: f64,
    /// Set by [`settle`](Self::settle): exploration fixed (σ, α_p multiplier).
    settled: Option<Settled<N>>,
}

/// Exploration once a learner has settled ([`ActorCritic::settle`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Settled<const N: usize> {
    /// The fixed σ (the σ schedule no longer acts).
    #[serde(with = "arr")]
    pub sigma: [f64; N],
    /// Multiplier of α_p in eq. (5).
    pub rate: f64,
}

impl<const N: usize> ActorCritic<N> {
    /// A fresh learner: τ̄ = τ̄₀, V = initial value, D = 0, RNG seeded from `seed`.
    #[must_use]
    pub fn new(config: ValidConfig<N>, seed: u64) -> Self {
        let (policy, critic) = Self::parts(&config);
        Self {
            config,
            policy,
            critic,
            trace: [0.0; N],
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            episodes: 0,
            steps: 0,
            episode_start_steps: 0,
            length_average: 0.0,
            settled: None,
        }
    }

    /// Checks `config` and builds a fresh learner.
    ///
    /// # Errors
    /// As [`ActorCriticConfig::check`].
    pub fn from_config(config: ActorCriticConfig<N>, seed: u64) -> Result<Self, ConfigError> {
        Ok(Self::new(config.check()?, seed))
    }

    /// A warm start: a fresh learner of `config`, its generator seeded from `seed` (a new
    /// run draws its own numbers), no episodes or steps counted, that carries what `from`
    /// has learned: τ̄ (clamped into `config`'s mean bounds), the critic's V table and the
    /// episode-length average behind an adaptive σ, and σ clamped into what `config`'s σ
    /// schedule gives (\[floor, σ₀\]; σ₀ itself under a constant schedule). `from`'s
    /// settled state ([`settle`](Self::settle)) is its run's steering and is not carried:
    /// the new run's own steering decides when to settle, and until then σ follows the
    /// new schedule from the carried length average.
    ///
    /// # Errors
    /// As [`ActorCriticConfig::check`]; [`ConfigError::BadCount`] on
    /// `critic.discretizer` when `from`'s critic has other axes than `config`'s (its V
    /// table would mean other states).
    pub fn warm_start(
        config: ActorCriticConfig<N>,
        seed: u64,
        from: &ActorCritic<N>,
    ) -> Result<Self, ConfigError> {
        let mut learner = Self::from_config(config, seed)?;
        if learner.critic.discretizer != from.critic.discretizer {
            return Err(ConfigError::BadCount {
                field: "critic.discretizer".into(),
                value: from.critic.values.len() as u64,
                expected: "a critic of the new run's axes and cells (its V table is carried over)",
            });
        }
        learner.critic.values.clone_from(&from.critic.values);
        learner.length_average = from.length_average;
        learner.set_mean(from.policy.mean)?;
        let cfg = learner.config.get();
        let sigma0 = cfg.policy.sigma;
        let floor = match &cfg.sigma_schedule {
            SigmaSchedule::Constant => sigma0,
            SigmaSchedule::Geometric { floor, .. } | SigmaSchedule::Adaptive { floor, .. } => {
                *floor
            }
        };
        let mut sigma = sigma0;
        for i in 0..N {
            sigma[i] = from.policy.sigma[i].clamp(floor[i], sigma0[i]);
        }
        learner.policy.set_sigma(sigma)?;
        Ok(learner)
    }

    fn parts(config: &ValidConfig<N>) -> (GaussianPolicy<N>, TabularCritic) {
        // `check` already built both from this config, so they are assembled directly.
        let policy = GaussianPolicy {
            mean: config.policy.initial_mean,
            sigma: config.policy.sigma,
            action_bounds: config.policy.action_bounds,
            mean_bounds: config.policy.mean_bounds,
            score: config.policy.score,
            max_redraws: config.policy.max_redraws,
        };
        let critic = TabularCritic {
            discretizer: config.critic.discretizer.clone(),
            values: vec![config.critic.initial_value; config.critic.discretizer.cells()],
        };
        (policy, critic)
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ValidConfig<N> {
        &self.config
    }

    /// The policy (τ̄, current σ, bounds).
    #[must_use]
    pub fn policy(&self) -> &GaussianPolicy<N> {
        &self.policy
    }

    /// The critic (discretizer and V table).
    #[must_use]
    pub fn critic(&self) -> &TabularCritic {
        &self.critic
    }

    /// Mutable access to the critic, to set table values.
    pub fn critic_mut(&mut self) -> &mut TabularCritic {
        &mut self.critic
    }

    /// The deterministic action: the current mean τ̄.
    #[must_use]
    pub fn mean_action(&self) -> [f64; N] {
        self.policy.mean
    }

    /// Sets τ̄ (clamped into the mean bounds).
    ///
    /// # Errors
    /// If a component is not finite; τ̄ is then unchanged.
    pub fn set_mean(&mut self, mean: [f64; N]) -> Result<(), ConfigError> {
        self.policy.set_mean(mean)
    }

    /// The current σ (differs from the configured one under a [`SigmaSchedule`]).
    #[must_use]
    pub fn sigma(&self) -> [f64; N] {
        self.policy.sigma
    }

    /// The eligibility trace D.
    #[must_use]
    pub fn trace(&self) -> &[f64; N] {
        &self.trace
    }

    /// Number of episodes completed ([`end_episode`](Self::end_episode) calls).
    #[must_use]
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Number of transitions learned from.
    #[must_use]
    pub fn total_steps(&self) -> u64 {
        self.steps
    }

    /// The learner's random generator, e.g. for [`Environment::reset`](crate::Environment::reset)
    /// when driving the loop yourself (the episode runner does exactly that).
    pub fn rng_mut(&mut self) -> &mut Xoshiro256PlusPlus {
        &mut self.rng
    }

    /// Restarts exploration: τ̄, σ, the critic, D and the episode-length average go back
    /// to their configured initial values, as in a fresh learner; the generator and the
    /// episode and step counters continue (so a restarted run stays deterministic and
    /// explores differently from the first attempt).
    pub fn restart(&mut self) {
        let (policy, critic) = Self::parts(&self.config);
        self.policy = policy;
        self.critic = critic;
        self.trace = [0.0; N];
        self.length_average = 0.0;
        self.settled = None;
    }

    /// Settles exploration once the learner has found what it was looking for (e.g. a
    /// controller that walks): σ is fixed at `sigma` from now on (the σ schedule no
    /// longer acts) and α_p is multiplied by `rate`, so that τ̄ stops drifting and the
    /// stochastic policy stays near its mean. [`restart`](Self::restart) undoes it.
    ///
    /// # Errors
    /// [`ConfigError`] for an invalid σ (each component positive and finite) or a `rate`
    /// outside [0, 1]; nothing changes then.
    pub fn settle(&mut self, sigma: [f64; N], rate: f64) -> Result<(), ConfigError> {
        validate_settled(&Settled { sigma, rate })?;
        self.policy.set_sigma(sigma)?;
        self.settled = Some(Settled { sigma, rate });
        Ok(())
    }

    /// Undoes [`settle`](Self::settle) (τ̄, the critic and the generator kept): α_p is the
    /// configured one again and σ the schedule's from now on, starting from the σ it
    /// gives now: σ₀ under a constant schedule, the current σ clamped into \[floor, σ₀\]
    /// under a geometric one, the σ of the current episode-length average under the
    /// adaptive one. Nothing if not settled.
    pub fn unsettle(&mut self) {
        if self.settled.take().is_none() {
            return;
        }
        let sigma0 = self.config.policy.sigma;
        match &self.config.sigma_schedule {
            SigmaSchedule::Constant => self.policy.sigma = sigma0,
            SigmaSchedule::Geometric { floor, .. } => {
                for i in 0..N {
                    self.policy.sigma[i] = self.policy.sigma[i].clamp(floor[i], sigma0[i]);
                }
            }
            SigmaSchedule::Adaptive {
                horizon,
                onset,
                floor,
                ..
            } => {
                let excess = (self.length_average - onset).max(0.0);
                let shrink = (1.0 - excess / (horizon - onset)).clamp(0.0, 1.0);
                for i in 0..N {
                    self.policy.sigma[i] = (sigma0[i] * shrink).max(floor[i]);
                }
            }
        }
    }

    /// The settled exploration, if [`settle`](Self::settle) was called (and no restart
    /// since).
    #[must_use]
    pub fn settled(&self) -> Option<&Settled<N>> {
        self.settled.as_ref()
    }

    /// Starts an episode: D ← 0.
    pub fn begin_episode(&mut self) {
        self.trace = [0.0; N];
        self.episode_start_steps = self.steps;
    }

    /// Moving average of episode lengths that drives [`SigmaSchedule::Adaptive`] (0 for
    /// the other schedules' purposes; it is tracked regardless).
    #[must_use]
    pub fn length_average(&self) -> f64 {
        self.length_average
    }

    /// Ends an episode: the episode count advances and the [`SigmaSchedule`] takes its step.
    pub fn end_episode(&mut self) {
        self.episodes += 1;
        let length = (self.steps - self.episode_start_steps.min(self.steps)) as f64;
        if self.settled.is_some() {
            self.episode_start_steps = self.steps;
            return;
        }
        match &self.config.sigma_schedule {
            SigmaSchedule::Constant => {}
            SigmaSchedule::Geometric { factor, floor } => {
                for (s, &f) in self.policy.sigma.iter_mut().zip(floor) {
                    *s = (*s * factor).max(f);
                }
            }
            SigmaSchedule::Adaptive {
                horizon,
                onset,
                smoothing,
                floor,
            } => {
                self.length_average += smoothing * (length - self.length_average);
                let excess = (self.length_average - onset).max(0.0);
                let shrink = (1.0 - excess / (horizon - onset)).clamp(0.0, 1.0);
                let sigma0 = self.config.policy.sigma;
                for i in 0..N {
                    self.policy.sigma[i] = (sigma0[i] * shrink).max(floor[i]);
                }
            }
        }
        self.episode_start_steps = self.steps;
    }

    /// Draws an action τ ~ π(· | τ̄) with the learner's generator. The policy does not
    /// depend on the state (the paper's π(τ | τ̄)), so none is taken.
    ///
    /// # Errors
    /// [`PolicyError::RedrawLimit`] if no admissible action was drawn.
    pub fn act(&mut self) -> Result<[f64; N], PolicyError> {
        self.policy.sample(&mut self.rng)
    }

    /// Applies eqs. (1)–(5) to one transition (see the [type docs](Self)). On error nothing
    /// changes.
    ///
    /// # Errors
    /// [`LearnError`] for a non-finite action or reward, a state the discretizer cannot
    /// place, or an update that overflows.
    pub fn learn<S: StateVector + ?Sized>(
        &mut self,
        t: &Transition<'_, S, N>,
    ) -> Result<Update<N>, LearnError> {
        for (component, &value) in t.action.iter().enumerate() {
            if !value.is_finite() {
                return Err(LearnError::NonFiniteAction { component, value });
            }
        }
        if !t.reward.is_finite() {
            return Err(LearnError::NonFiniteReward(t.reward));
        }
        let disc = &self.critic.discretizer;
        let cell = disc.cell(t.state).map_err(|source| LearnError::State {
            which: "current",
            source,
        })?;
        let (v_next, next_cell) = if t.status == Status::Terminated {
            (0.0, None)
        } else {
            let c = disc
                .cell(t.next_state)
                .map_err(|source| LearnError::State {
                    which: "next",
                    source,
                })?;
            (self.critic.values[c], Some(c))
        };
        let cfg = self.config.get();
        let v = self.critic.values[cell];
        // (1)
        let delta = t.reward + cfg.gamma * v_next - v;
        finite("td_error", delta)?;
        // (2)
        let new_v = v + cfg.alpha * delta;
        finite("value", new_v)?;
        // (3)
        let e = self.policy.eligibility(t.action);
        // (4)
        let mut trace = [0.0; N];
        for i in 0..N {
            trace[i] = e[i] + cfg.beta * self.trace[i];
            finite("trace", trace[i])?;
        }
        // (5)
        let rate = self.settled.map_or(1.0, |s| s.rate);
        let g = cfg.alpha_p * rate * delta;
        let mut mean = self.policy.mean;
        for i in 0..N {
            let mut k = cfg.lr_scale[i];
            if cfg.natural_gradient {
                let s = self.policy.sigma[i];
                k *= s * s;
            }
            let m = mean[i] + g * trace[i] * k;
            finite("mean", m)?;
            mean[i] = self.policy.mean_bounds[i].clamp(m);
        }
        self.critic.values[cell] = new_v;
        self.trace = trace;
        self.policy.mean = mean;
        self.steps += 1;
        Ok(Update {
            td_error: delta,
            cell,
            next_cell,
            eligibility: e,
        })
    }

    /// The whole state as JSON (floats written so that they read back bit for bit).
    ///
    /// # Errors
    /// [`PersistError::Json`] if serialization fails (it does not for a valid learner).
    pub fn to_json(&self) -> Result<String, PersistError> {
        Ok(serde_json::to_string(self)?)
    }

    /// A learner from [`to_json`](Self::to_json) output; it continues exactly where the
    /// saved one stood.
    ///
    /// # Errors
    /// [`PersistError::Json`] for malformed JSON, an unknown format version, or an invalid
    /// state (a config failing [`ActorCriticConfig::check`], a V table of the wrong size, a
    /// non-finite value, τ̄ outside its bounds, …); the message names the field.
    pub fn from_json(json: &str) -> Result<Self, PersistError> {
        let state: LearnerState<N> = serde_json::from_str(json)?;
        // Validated apart from the parse, so the message names the field and no position.
        Self::try_from(state).map_err(|e| PersistError::Json(serde::de::Error::custom(e)))
    }
}

fn finite(quantity: &'static str, value: f64) -> Result<(), LearnError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(LearnError::NonFiniteUpdate { quantity, value })
    }
}

/// Version of the JSON format written by [`ActorCritic::to_json`].
pub const FORMAT_VERSION: u32 = 1;

/// The serialized form of a learner (what `ActorCritic`'s serde impls go through).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct LearnerState<const N: usize> {
    format_version: u32,
    config: ValidConfig<N>,
    #[serde(with = "arr")]
    mean: [f64; N],
    #[serde(with = "arr")]
    sigma: [f64; N],
    values: Vec<f64>,
    #[serde(with = "arr")]
    trace: [f64; N],
    rng: Xoshiro256PlusPlus,
    episodes: u64,
    steps: u64,
    #[serde(default)]
    episode_start_steps: u64,
    #[serde(default)]
    length_average: f64,
    #[serde(default)]
    settled: Option<Settled<N>>,
}

impl<const N: usize> From<ActorCritic<N>> for LearnerState<N> {
    fn from(l: ActorCritic<N>) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            config: l.config,
            mean: l.policy.mean,
            sigma: l.policy.sigma,
            values: l.critic.values,
            trace: l.trace,
            rng: l.rng,
            episodes: l.episodes,
            steps: l.steps,
            episode_start_steps: l.episode_start_steps,
            length_average: l.length_average,
            settled: l.settled,
        }
    }
}

impl<const N: usize> TryFrom<LearnerState<N>> for ActorCritic<N> {
    type Error = ConfigError;

    fn try_from(s: LearnerState<N>) -> Result<Self, ConfigError> {
        if s.format_version != FORMAT_VERSION {
            return Err(ConfigError::BadCount {
                field: "format_version".to_owned(),
                value: u64::from(s.format_version),
                expected: "1",
            });
        }
        let (mut policy, mut critic) = Self::parts(&s.config);
        for i in 0..N {
            let m = s.mean[i];
            if !(m.is_finite() && policy.mean_bounds[i].contains(m)) {
                return Err(ConfigError::OutOfRange {
                    field: format!("mean[{i}]"),
                    value: m,
                    expected: "finite and inside policy.mean_bounds",
                });
            }
            if !s.trace[i].is_finite() {
                return Err(ConfigError::OutOfRange {
                    field: format!("trace[{i}]"),
                    value: s.trace[i],
                    expected: "finite",
                });
            }
        }
        policy.mean = s.mean;
        policy.set_sigma(s.sigma)?;
        if let Some(settled) = &s.settled {
            validate_settled(settled)?;
        }
        if s.values.len() != critic.values.len() {
            return Err(ConfigError::BadCount {
                field: "values".to_owned(),
                value: s.values.len() as u64,
                expected: "one value per critic cell",
            });
        }
        for (cell, &v) in s.values.iter().enumerate() {
            critic.set_value(cell, v)?;
        }
        Ok(Self {
            config: s.config,
            policy,
            critic,
            trace: s.trace,
            rng: s.rng,
            episodes: s.episodes,
            steps: s.steps,
            episode_start_steps: s.episode_start_steps,
            length_average: if s.length_average.is_finite() {
                s.length_average
            } else {
                return Err(ConfigError::OutOfRange {
                    field: "length_average".to_owned(),
                    value: s.length_average,
                    expected: "finite",
                });
            },
            settled: s.settled,
        })
    }
}

fn validate_settled<const N: usize>(s: &Settled<N>) -> Result<(), ConfigError> {
    crate::policy::validate_sigma(&s.sigma, "settled.sigma")?;
    if !(0.0..=1.0).contains(&s.rate) {
        return Err(ConfigError::OutOfRange {
            field: "settled.rate".to_owned(),
            value: s.rate,
            expected: "in [0, 1]",
        });
    }
    Ok(())
}
