//! The learner's configuration: an unchecked, serde-loadable [`ActorCriticConfig`] and the
//! [`ValidConfig`] that [`ActorCriticConfig::check`] returns, the only one a learner accepts.

use serde::{Deserialize, Serialize};

use crate::critic::{Axis, Discretizer, TabularCritic};
use crate::error::ConfigError;
use crate::policy::{GaussianPolicy, PolicyConfig, validate_sigma};
use crate::serde_util::arr;

/// The paper's σ for τ = (τ_Hip,Amp, τ_Hip,Dur, τ_Kne,Flx, τ_Kne,Ext) (section 3.2).
pub const PAPER_SIGMA: [f64; 4] = [0.3, 0.05, 0.3, 0.3];

/// θˢ = π/6, the initial inter-thigh angle the paper fixes in section 2.1; centre of the
/// default critic grid.
pub const PAPER_THETA_S: f64 = std::f64::consts::FRAC_PI_6;

/// How σ changes from episode to episode.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SigmaSchedule<const N: usize> {
    /// σ stays at its initial value (the paper).
    #[default]
    Constant,
    /// After every episode σᵢ ← max(σᵢ·factor, floorᵢ) (`factor` ∈ (0, 1], `0 < floorᵢ ≤ σᵢ`).
    Geometric {
        /// Per-episode multiplier.
        factor: f64,
        /// Lowest σ per component.
        #[serde(with = "arr")]
        floor: [f64; N],
    },
    /// Performance-adaptive exploration: an exponential moving average L̄ of the episode
    /// length (L̄ ← L̄ + smoothing·(L − L̄), L̄₀ = 0) sets
    /// σᵢ = max(floorᵢ, σ₀ᵢ·(1 − (L̄ − onset)⁺/(horizon − onset))) after every episode,
    /// with σ₀ the configured σ. Noise keeps its full σ₀ while episodes are shorter than
    /// `onset` (early exploration, and escaping short local optima), shrinks as the
    /// learner walks further, and grows back if it falls again: a policy whose walking
    /// region is narrower than the initial noise can then reach the step cap in most
    /// episodes.
    Adaptive {
        /// Episode length at which σ would reach 0 (normally a little above the step cap).
        horizon: f64,
        /// Episode length below which σ stays σ₀ (0 ≤ onset < horizon).
        #[serde(default)]
        onset: f64,
        /// EMA weight of the latest episode, in (0, 1].
        smoothing: f64,
        /// Lowest σ per component.
        #[serde(with = "arr")]
        floor: [f64; N],
    },
}

/// The critic's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CriticConfig {
    /// State discretization. Default for `ActorCriticConfig<4>`: the card's 10-cell θ grid
    /// around θˢ = π/6.
    pub discretizer: Discretizer,
    /// Initial value of every cell. **Card**: 0.
    pub initial_value: f64,
}

/// Everything that defines a learner, unchecked (as loaded from JSON/TOML). Call
/// [`check`](Self::check) to get the [`ValidConfig`] a learner needs.
///
/// `Default` (for N = 4) holds the paper's values: α = 0.5, α_p = 0.01, β = γ = 0.95,
/// σ = (0.3, 0.05, 0.3, 0.3), τ̄₀ = 0, bounds `[0, ∞)`, the card's θ grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActorCriticConfig<const N: usize> {
    /// Critic learning rate α of eq. (2), in (0, 1]. **Paper**: 0.5.
    pub alpha: f64,
    /// Policy learning rate α_p of eq. (5), positive and finite. **Paper**: 0.01.
    pub alpha_p: f64,
    /// Trace decay β of eq. (4), in [0, 1]. **Paper**: 0.95.
    pub beta: f64,
    /// Discount γ of eq. (1), in [0, 1]. **Paper**: 0.95.
    pub gamma: f64,
    /// The policy.
    pub policy: PolicyConfig<N>,
    /// Per-component multipliers of α_p (each ≥ 0, finite; 0 freezes a component).
    /// Default all 1 (the paper).
    #[serde(with = "arr")]
    pub lr_scale: [f64; N],
    /// Multiply the update by Σ = diag(σ²) (the natural gradient for the Gaussian mean:
    /// units-independent). Combines with either score. Default `false` (the paper).
    pub natural_gradient: bool,
    /// σ schedule. Default [`SigmaSchedule::Constant`] (the paper).
    pub sigma_schedule: SigmaSchedule<N>,
    /// The critic.
    pub critic: CriticConfig,
}

impl<const N: usize> ActorCriticConfig<N> {
    /// The paper's learning rates, trace decay and discount (α = 0.5, α_p = 0.01,
    /// β = γ = 0.95) with the given σ and critic grid; τ̄₀ = 0, bounds `[0, ∞)`, untruncated
    /// score, all other options off.
    #[must_use]
    pub fn new(sigma: [f64; N], discretizer: Discretizer) -> Self {
        Self {
            alpha: 0.5,
            alpha_p: 0.01,
            beta: 0.95,
            gamma: 0.95,
            policy: PolicyConfig::new(sigma),
            lr_scale: [1.0; N],
            natural_gradient: false,
            sigma_schedule: SigmaSchedule::Constant,
            critic: CriticConfig {
                discretizer,
                initial_value: 0.0,
            },
        }
    }

    /// Validates every field.
    ///
    /// # Errors
    /// The first invalid field, as a [`ConfigError`] naming it (`"alpha"`,
    /// `"policy.sigma[1]"`, `"sigma_schedule.floor[0]"`, …) and its value.
    pub fn check(self) -> Result<ValidConfig<N>, ConfigError> {
        let range = |field: &str, v: f64, ok: bool, expected: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field: field.to_owned(),
                    value: v,
                    expected,
                })
            }
        };
        let a = self.alpha;
        range("alpha", a, a > 0.0 && a <= 1.0, "in (0, 1]")?;
        let ap = self.alpha_p;
        range(
            "alpha_p",
            ap,
            ap > 0.0 && ap.is_finite(),
            "positive and finite",
        )?;
        let b = self.beta;
        range("beta", b, (0.0..=1.0).contains(&b), "in [0, 1]")?;
        let g = self.gamma;
        range("gamma", g, (0.0..=1.0).contains(&g), "in [0, 1]")?;
        GaussianPolicy::new(self.policy.clone()).map_err(|e| e.within("policy"))?;
        for (i, &s) in self.lr_scale.iter().enumerate() {
            range(
                &format!("lr_scale[{i}]"),
                s,
                s >= 0.0 && s.is_finite(),
                "non-negative and finite",
            )?;
        }
        if let SigmaSchedule::Geometric { factor, floor } = &self.sigma_schedule {
            range(
                "sigma_schedule.factor",
                *factor,
                *factor > 0.0 && *factor <= 1.0,
                "in (0, 1]",
            )?;
            self.validate_floor(floor)?;
        }
        if let SigmaSchedule::Adaptive {
            horizon,
            onset,
            smoothing,
            floor,
        } = &self.sigma_schedule
        {
            range(
                "sigma_schedule.onset",
                *onset,
                *onset >= 0.0 && onset < horizon,
                "in [0, horizon)",
            )?;
            range(
                "sigma_schedule.horizon",
                *horizon,
                *horizon > 0.0 && horizon.is_finite(),
                "positive and finite",
            )?;
            range(
                "sigma_schedule.smoothing",
                *smoothing,
                *smoothing > 0.0 && *smoothing <= 1.0,
                "in (0, 1]",
            )?;
            self.validate_floor(floor)?;
        }
        TabularCritic::new(self.critic.discretizer.clone(), self.critic.initial_value)
            .map_err(|e| e.within("critic"))?;
        Ok(ValidConfig(self))
    }
}

impl<const N: usize> ActorCriticConfig<N> {
    /// A σ schedule's floor: valid σ values, each at most the configured σ.
    fn validate_floor(&self, floor: &[f64; N]) -> Result<(), ConfigError> {
        validate_sigma(floor, "sigma_schedule.floor")?;
        for (i, (&f, &s)) in floor.iter().zip(&self.policy.sigma).enumerate() {
            if f > s {
                return Err(ConfigError::OutOfRange {
                    field: format!("sigma_schedule.floor[{i}]"),
                    value: f,
                    expected: "at most policy.sigma[i]",
                });
            }
        }
        Ok(())
    }
}

impl Default for ActorCriticConfig<4> {
    fn default() -> Self {
        Self::new(
            PAPER_SIGMA,
            Discretizer::from(Axis::shibata_theta_unchecked(PAPER_THETA_S)),
        )
    }
}

/// A [`ActorCriticConfig`] that passed [`ActorCriticConfig::check`]. Serializes as the plain config
/// and is checked again when deserialized.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ActorCriticConfig<N>", into = "ActorCriticConfig<N>")]
pub struct ValidConfig<const N: usize>(ActorCriticConfig<N>);

impl<const N: usize> TryFrom<ActorCriticConfig<N>> for ValidConfig<N> {
    type Error = ConfigError;
    fn try_from(c: ActorCriticConfig<N>) -> Result<Self, ConfigError> {
        c.check()
    }
}

impl<const N: usize> From<ValidConfig<N>> for ActorCriticConfig<N> {
    fn from(v: ValidConfig<N>) -> Self {
        v.0
    }
}

impl<const N: usize> std::ops::Deref for ValidConfig<N> {
    type Target = ActorCriticConfig<N>;
    fn deref(&self) -> &ActorCriticConfig<N> {
        &self.0
    }
}

impl<const N: usize> ValidConfig<N> {
    /// The checked configuration.
    #[must_use]
    pub fn get(&self) -> &ActorCriticConfig<N> {
        &self.0
    }

    /// Back to the unchecked configuration (to edit it and check it again).
    #[must_use]
    pub fn into_inner(self) -> ActorCriticConfig<N> {
        self.0
    }
}
