//! The Gaussian policy and its score (the derivation is documented on [`Score`]).

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::bounds::Bounds;
use crate::error::{ConfigError, PolicyError};
use crate::normal;
use crate::serde_util::arr;

// The bounds' check lives beside the policy that names their fields in its errors; the
// type itself is in `bounds`, below `error` (an error variant carries one).
impl Bounds {
    /// Checks that neither end is NaN and `lower < upper` (`strict`) or `lower ≤ upper`.
    fn validate(&self, field: &str, strict: bool) -> Result<(), ConfigError> {
        for (end, v) in [("lower", self.lower), ("upper", self.upper)] {
            if v.is_nan() {
                return Err(ConfigError::OutOfRange {
                    field: format!("{field}.{end}"),
                    value: v,
                    expected: "a number (±inf allowed)",
                });
            }
        }
        let ok = if strict {
            self.lower < self.upper
        } else {
            self.lower <= self.upper
        };
        if ok && self.lower < f64::INFINITY && self.upper > f64::NEG_INFINITY {
            Ok(())
        } else {
            Err(ConfigError::Unordered {
                field: field.to_owned(),
                lower: self.lower,
                upper: self.upper,
                expected: if strict { "below" } else { "at most" },
            })
        }
    }
}

/// Which score ∂ ln π/∂τ̄ serves as the eligibility e (eq. 3).
///
/// The Gaussian policy π(τ | τ̄) with a fixed diagonal covariance Σ = diag(σ²), whole-vector
/// redraw outside the action bounds, and its score (the eligibility e of eq. 3).
///
/// # Sampling
/// τ = τ̄ + σ ⊙ z with z ~ N(0, I). If any component of τ is outside its action bounds
/// `[lowerᵢ, upperᵢ]` the whole vector is discarded and drawn again (the paper redraws
/// vectors with a negative component: bounds `[0, ∞)`). Drawing stops at the first
/// out-of-bounds component of a try, which saves normal draws but changes nothing in
/// distribution: the components are independent, so a try is rejected whatever the later
/// ones are. After [`PolicyConfig::max_redraws`] rejected tries, [`sample`](GaussianPolicy::sample)
/// returns [`PolicyError::RedrawLimit`] instead of looping on.
///
/// # The density of the redrawn vector
/// Whole-vector redraw means the accepted τ has the Gaussian density conditioned on the box
/// B = Π [aᵢ, bᵢ]. Because Σ is diagonal and B is a product of intervals, that density
/// factorises:
///
/// p(τ | τ̄) = Π_i φ(uᵢ) / (σᵢ Zᵢ) on B (0 outside), uᵢ = (τᵢ − τ̄ᵢ)/σᵢ,
/// Zᵢ = Φ(βᵢ) − Φ(αᵢ), αᵢ = (aᵢ − τ̄ᵢ)/σᵢ, βᵢ = (bᵢ − τ̄ᵢ)/σᵢ.
///
/// (The acceptance probability of one try is Π Zᵢ.)
///
/// # Scores
/// * [`Score::Untruncated`] (the paper's, after Kimura & Kobayashi): the score of the
///   untruncated Gaussian, e = Σ⁻¹(τ − τ̄), i.e. eᵢ = (τᵢ − τ̄ᵢ)/σᵢ².
/// * [`Score::Truncated`]: the exact score ∂/∂τ̄ ln p(τ | τ̄) of the density above. With
///   ∂Zᵢ/∂τ̄ᵢ = (φ(αᵢ) − φ(βᵢ))/σᵢ,
///
///   eᵢ = (τᵢ − τ̄ᵢ)/σᵢ² − mᵢ/σᵢ,  mᵢ = (φ(αᵢ) − φ(βᵢ)) / (Φ(βᵢ) − Φ(αᵢ)),
///
///   where mᵢ is the mean of a standard normal truncated to [αᵢ, βᵢ]
///   ([`crate::normal::truncated_mean`]), so eᵢ = (τᵢ − E\[τᵢ\])/σᵢ²:
///   the untruncated formula with τ̄ replaced by the mean of the redrawn distribution, and
///   E\[e\] = 0 under the sampling distribution. For the paper's bounds (aᵢ = 0, bᵢ = ∞),
///   αᵢ = −τ̄ᵢ/σᵢ, βᵢ = ∞, φ(βᵢ) = 0, Φ(βᵢ) − Φ(αᵢ) = Φ(τ̄ᵢ/σᵢ), giving the model card's
///   eᵢ = (τᵢ − τ̄ᵢ)/σᵢ² − φ(τ̄ᵢ/σᵢ)/(σᵢ Φ(τ̄ᵢ/σᵢ)).
///
/// The untruncated score is biased under redraw (its expectation is mᵢ/σᵢ, not 0), upward
/// for a mean near a lower bound; it is the paper's choice and the default. With a critic
/// that tracks the expected reward (δ of mean ≈ 0) the bias mostly cancels, and both scores
/// climb the expected reward *of the redrawn distribution*, whose maximiser can lie below
/// the reward's peak for a component within about 2σ of a bound (moving τ̄ towards the bound
/// shrinks the redrawn distribution's spread).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Score {
    /// e = Σ⁻¹(τ − τ̄), the untruncated Gaussian's score (the paper's; default).
    #[default]
    Untruncated,
    /// The exact score of the redrawn (box-truncated) Gaussian; see the [`Score`] docs.
    Truncated,
}

/// Parameters of a [`GaussianPolicy`] (unchecked; [`GaussianPolicy::new`] checks them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig<const N: usize> {
    /// Standard deviations σ (all > 0, finite). **Paper**: (0.3, 0.05, 0.3, 0.3).
    #[serde(with = "arr")]
    pub sigma: [f64; N],
    /// Initial mean τ̄₀ (finite, inside `mean_bounds`). **Card**: 0.
    #[serde(with = "arr")]
    pub initial_mean: [f64; N],
    /// Bounds a sampled action must satisfy (lower < upper); outside, the vector is redrawn.
    /// **Paper**: `[0, ∞)`.
    #[serde(with = "arr")]
    pub action_bounds: [Bounds; N],
    /// Bounds τ̄ is clamped into after every update (lower ≤ upper; equal ends freeze a
    /// component). **Card**: `[0, ∞)`.
    #[serde(with = "arr")]
    pub mean_bounds: [Bounds; N],
    /// Which score is the eligibility. Default [`Score::Untruncated`] (**paper**).
    pub score: Score,
    /// Maximum number of whole-vector draws per sample (≥ 1). Default 10 000.
    pub max_redraws: u32,
}

impl<const N: usize> PolicyConfig<N> {
    /// The paper's defaults around the given σ: τ̄₀ = 0, action and mean bounds `[0, ∞)`,
    /// untruncated score, 10 000 redraws.
    #[must_use]
    pub fn new(sigma: [f64; N]) -> Self {
        Self {
            sigma,
            initial_mean: [0.0; N],
            action_bounds: [Bounds::NON_NEGATIVE; N],
            mean_bounds: [Bounds::NON_NEGATIVE; N],
            score: Score::Untruncated,
            max_redraws: 10_000,
        }
    }
}

/// Checks σ: every component positive and finite.
pub(crate) fn validate_sigma<const N: usize>(
    sigma: &[f64; N],
    field: &str,
) -> Result<(), ConfigError> {
    for (i, &s) in sigma.iter().enumerate() {
        if !(s.is_finite() && s > 0.0) {
            return Err(ConfigError::OutOfRange {
                field: format!("{field}[{i}]"),
                value: s,
                expected: "positive and finite",
            });
        }
    }
    Ok(())
}

/// The Gaussian policy: mean τ̄ (the learned parameter), diagonal σ, action bounds with
/// whole-vector redraw, bounds on τ̄. See the [`Score`] docs for the mathematics.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianPolicy<const N: usize> {
    pub(crate) mean: [f64; N],
    pub(crate) sigma: [f64; N],
    pub(crate) action_bounds: [Bounds; N],
    pub(crate) mean_bounds: [Bounds; N],
    pub(crate) score: Score,
    pub(crate) max_redraws: u32,
}

impl<const N: usize> GaussianPolicy<N> {
    /// Builds the policy from a checked configuration.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field (relative to the policy config, e.g. `"sigma[1]"`):
    /// σ not positive and finite, bounds NaN or unordered (action bounds need lower < upper,
    /// mean bounds lower ≤ upper), initial mean not finite or outside the mean bounds,
    /// `max_redraws` = 0.
    pub fn new(config: PolicyConfig<N>) -> Result<Self, ConfigError> {
        validate_sigma(&config.sigma, "sigma")?;
        for i in 0..N {
            config.action_bounds[i].validate(&format!("action_bounds[{i}]"), true)?;
            config.mean_bounds[i].validate(&format!("mean_bounds[{i}]"), false)?;
            let m = config.initial_mean[i];
            if !(m.is_finite() && config.mean_bounds[i].contains(m)) {
                return Err(ConfigError::OutOfRange {
                    field: format!("initial_mean[{i}]"),
                    value: m,
                    expected: "finite and inside mean_bounds",
                });
            }
        }
        if config.max_redraws == 0 {
            return Err(ConfigError::BadCount {
                field: "max_redraws".to_owned(),
                value: 0,
                expected: "at least 1",
            });
        }
        Ok(Self {
            mean: config.initial_mean,
            sigma: config.sigma,
            action_bounds: config.action_bounds,
            mean_bounds: config.mean_bounds,
            score: config.score,
            max_redraws: config.max_redraws,
        })
    }

    /// The mean τ̄: the deterministic action.
    #[must_use]
    pub fn mean(&self) -> &[f64; N] {
        &self.mean
    }

    /// The current standard deviations σ.
    #[must_use]
    pub fn sigma(&self) -> &[f64; N] {
        &self.sigma
    }

    /// The action bounds.
    #[must_use]
    pub fn action_bounds(&self) -> &[Bounds; N] {
        &self.action_bounds
    }

    /// The bounds on τ̄.
    #[must_use]
    pub fn mean_bounds(&self) -> &[Bounds; N] {
        &self.mean_bounds
    }

    /// Sets τ̄, clamped into the mean bounds.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] (field `"mean[i]"`) if a component is not finite; the
    /// policy is then unchanged.
    pub fn set_mean(&mut self, mean: [f64; N]) -> Result<(), ConfigError> {
        for (i, &m) in mean.iter().enumerate() {
            if !m.is_finite() {
                return Err(ConfigError::OutOfRange {
                    field: format!("mean[{i}]"),
                    value: m,
                    expected: "finite",
                });
            }
        }
        for ((m, &new), b) in self.mean.iter_mut().zip(&mean).zip(&self.mean_bounds) {
            *m = b.clamp(new);
        }
        Ok(())
    }

    /// Sets σ.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] (field `"sigma[i]"`) unless every component is positive
    /// and finite; the policy is then unchanged.
    pub fn set_sigma(&mut self, sigma: [f64; N]) -> Result<(), ConfigError> {
        validate_sigma(&sigma, "sigma")?;
        self.sigma = sigma;
        Ok(())
    }

    /// Draws an action τ ~ π(· | τ̄), redrawing the whole vector while any component is
    /// outside its action bounds.
    ///
    /// # Errors
    /// [`PolicyError::RedrawLimit`] after `max_redraws` rejected tries.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<[f64; N], PolicyError> {
        let mut tau = [0.0; N];
        'tries: for _ in 0..self.max_redraws {
            let params = self.mean.iter().zip(&self.sigma).zip(&self.action_bounds);
            for (out, ((&m, &s), b)) in tau.iter_mut().zip(params) {
                let z: f64 = rng.sample(StandardNormal);
                let t = m + s * z;
                if !b.contains(t) {
                    continue 'tries;
                }
                *out = t;
            }
            return Ok(tau);
        }
        Err(self.redraw_error())
    }

    /// ln Zᵢ, the log-probability that component `i` of one try falls inside its bounds
    /// (`None` if there is no component `i`).
    #[must_use]
    pub fn ln_acceptance(&self, i: usize) -> Option<f64> {
        (i < N).then(|| self.ln_acceptance_of(i))
    }

    /// ln Π Zᵢ, the log-probability that one whole-vector try is accepted.
    #[must_use]
    pub fn ln_acceptance_total(&self) -> f64 {
        (0..N).map(|i| self.ln_acceptance_of(i)).sum()
    }

    fn ln_acceptance_of(&self, i: usize) -> f64 {
        let (lo, hi) = self.standardized_bounds(i);
        normal::ln_interval_mass(lo, hi)
    }

    fn redraw_error(&self) -> PolicyError {
        let mut worst = 0;
        let mut worst_ln = f64::INFINITY;
        for i in 0..N {
            let ln = self.ln_acceptance_of(i);
            if ln < worst_ln {
                worst = i;
                worst_ln = ln;
            }
        }
        PolicyError::RedrawLimit {
            tries: self.max_redraws,
            component: worst,
            mean: self.mean.get(worst).copied().unwrap_or(f64::NAN),
            sigma: self.sigma.get(worst).copied().unwrap_or(f64::NAN),
            bound: self
                .action_bounds
                .get(worst)
                .copied()
                .unwrap_or(Bounds::UNBOUNDED),
            ln_acceptance: worst_ln,
        }
    }

    /// (αᵢ, βᵢ): the action bounds of component `i` in standard units around τ̄ᵢ.
    fn standardized_bounds(&self, i: usize) -> (f64, f64) {
        let (m, s, b) = (self.mean[i], self.sigma[i], self.action_bounds[i]);
        ((b.lower - m) / s, (b.upper - m) / s)
    }

    /// The eligibility e = ∂/∂τ̄ ln π(τ | τ̄) for the configured [`Score`], at the current τ̄.
    #[must_use]
    pub fn eligibility(&self, action: &[f64; N]) -> [f64; N] {
        match self.score {
            Score::Untruncated => self.untruncated_score(action),
            Score::Truncated => self.truncated_score(action),
        }
    }

    /// eᵢ = (τᵢ − τ̄ᵢ)/(σᵢ·σᵢ).
    #[must_use]
    pub fn untruncated_score(&self, action: &[f64; N]) -> [f64; N] {
        let mut e = [0.0; N];
        for i in 0..N {
            let s = self.sigma[i];
            e[i] = (action[i] - self.mean[i]) / (s * s);
        }
        e
    }

    /// eᵢ = (τᵢ − τ̄ᵢ)/(σᵢ·σᵢ) − mᵢ/σᵢ with mᵢ the truncated standard normal mean.
    #[must_use]
    pub fn truncated_score(&self, action: &[f64; N]) -> [f64; N] {
        let mut e = [0.0; N];
        for i in 0..N {
            let s = self.sigma[i];
            let (lo, hi) = self.standardized_bounds(i);
            e[i] = (action[i] - self.mean[i]) / (s * s) - normal::truncated_mean(lo, hi) / s;
        }
        e
    }

    /// ln of the untruncated Gaussian density N(τ; τ̄, Σ) (whose gradient in τ̄ is
    /// [`untruncated_score`](Self::untruncated_score)).
    #[must_use]
    pub fn ln_density_untruncated(&self, action: &[f64; N]) -> f64 {
        let mut l = 0.0;
        for ((&a, &m), &s) in action.iter().zip(&self.mean).zip(&self.sigma) {
            let u = (a - m) / s;
            l += -0.5 * u * u - s.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
        }
        l
    }

    /// ln of the density of what [`sample`](Self::sample) returns: the Gaussian conditioned
    /// on the action box (`−∞` outside it). Its gradient in τ̄ is
    /// [`truncated_score`](Self::truncated_score).
    #[must_use]
    pub fn ln_density(&self, action: &[f64; N]) -> f64 {
        if (0..N).any(|i| !self.action_bounds[i].contains(action[i])) {
            return f64::NEG_INFINITY;
        }
        let l = self.ln_density_untruncated(action);
        l - self.ln_acceptance_total()
    }
}
