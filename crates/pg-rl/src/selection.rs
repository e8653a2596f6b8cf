//! Selection of the returned controller and the trust region that steers the policy
//! (documented on [`Selector`] and [`TrustRegion`]).

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::serde_util::{arr, opt_arr};
use crate::training::Steerable;

/// When τ̄ is evaluated and when exploration restarts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionConfig {
    /// Evaluate τ̄ after every this many episodes (≥ 1).
    pub every: u64,
    /// Restart after this many episodes without an improvement of the best score (`None`:
    /// never restart).
    pub patience: Option<u64>,
    /// No restart from the initial τ̄ once the best score reaches this value (e.g. "walks
    /// the step cap"); from then on a [`RestartPoint::Best`] restart continues from the
    /// best candidate instead.
    pub target: f64,
    /// Where a restart puts τ̄.
    #[serde(default)]
    pub restart: RestartPoint,
}

/// Where an exploration restart puts τ̄.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RestartPoint {
    /// Always the configured initial τ̄ (a fresh attempt); no restarts once the target is
    /// reached.
    #[default]
    Initial,
    /// No restart while the best score is below the target; the best candidate's τ̄ after
    /// (exploring afresh around the best controller found, with the initial σ).
    Best,
}

impl SelectionConfig {
    /// Validates the fields.
    ///
    /// # Errors
    /// [`ConfigError::BadCount`] for `every` = 0 or `patience` = 0,
    /// [`ConfigError::OutOfRange`] for a NaN `target`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.every == 0 {
            return Err(ConfigError::BadCount {
                field: "selection.every".to_owned(),
                value: 0,
                expected: "at least 1",
            });
        }
        if self.patience == Some(0) {
            return Err(ConfigError::BadCount {
                field: "selection.patience".to_owned(),
                value: 0,
                expected: "at least 1",
            });
        }
        if self.target.is_nan() {
            return Err(ConfigError::OutOfRange {
                field: "selection.target".to_owned(),
                value: self.target,
                expected: "not NaN",
            });
        }
        Ok(())
    }
}

/// One evaluated controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate<const N: usize> {
    /// Episodes completed when it was evaluated.
    pub episode: u64,
    /// The evaluated mean action τ̄.
    #[serde(with = "arr")]
    pub mean: [f64; N],
    /// Its score (higher is better).
    pub score: f64,
}

/// Keeps the best evaluated controller and decides restarts.
///
/// Choosing the controller a training run returns: periodic deterministic evaluation of
/// the mean action τ̄, keeping the best evaluated one (as RL libraries' evaluation
/// callbacks keep the best model), and exploration restarts when the evaluations stagnate.
///
/// The learner's last τ̄ is not necessarily its best: an online learner can pass through
/// a good controller and leave it again, or settle in a local optimum. A [`Selector`] is
/// offered a score for τ̄ every [`SelectionConfig::every`] episodes (higher is better; what
/// the score measures is the caller's business, e.g. steps walked and then a stability
/// measure) and remembers the best candidate; [`Selector::should_restart`] says when no
/// evaluation has improved on the best for [`SelectionConfig::patience`] episodes while the
/// best is still below [`SelectionConfig::target`], so the caller can restart exploration
/// ([`ActorCritic::restart`](crate::ActorCritic::restart)).
///
/// Everything here is deterministic: ties keep the earlier candidate, and the whole state
/// serializes (for checkpoints) and continues bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selector<const N: usize> {
    config: SelectionConfig,
    best: Option<Candidate<N>>,
    /// Episode of the last improvement of the best score, or of the last restart.
    last_progress: u64,
    restarts: u64,
}

impl<const N: usize> Selector<N> {
    /// A selector with no candidate yet.
    ///
    /// # Errors
    /// As [`SelectionConfig::validate`].
    pub fn new(config: SelectionConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            best: None,
            last_progress: 0,
            restarts: 0,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SelectionConfig {
        &self.config
    }

    /// Whether τ̄ is to be evaluated after `episodes` completed episodes.
    #[must_use]
    pub fn due(&self, episodes: u64) -> bool {
        episodes > 0 && episodes.is_multiple_of(self.config.every)
    }

    /// Offers an evaluated controller; returns whether it became the best. A NaN score
    /// never does; an equal score keeps the earlier candidate.
    pub fn offer(&mut self, candidate: Candidate<N>) -> bool {
        let better = match &self.best {
            None => !candidate.score.is_nan(),
            Some(b) => candidate.score > b.score,
        };
        if better {
            self.best = Some(candidate);
            self.last_progress = candidate.episode;
        }
        better
    }

    /// The best candidate so far.
    #[must_use]
    pub fn best(&self) -> Option<&Candidate<N>> {
        self.best.as_ref()
    }

    /// Gives the best candidate the score `score`, measured again (e.g. after the
    /// environment changed: [`TrustRegion::reopen`]); it stays the best until a candidate
    /// beats that score. Nothing without a best candidate.
    pub fn remeasure(&mut self, score: f64) {
        if let Some(b) = &mut self.best {
            b.score = score;
        }
    }

    /// Whether exploration should restart after `episodes` completed episodes, and from
    /// where: `None` unless restarts are enabled and neither an improvement nor a restart
    /// happened in the last `patience` episodes; then, as [`RestartPoint`] says,
    /// `Some(None)` for the initial τ̄ or `Some(Some(τ̄_best))` for the best candidate's.
    #[must_use]
    pub fn should_restart(&self, episodes: u64) -> Option<Option<[f64; N]>> {
        let patience = self.config.patience?;
        if episodes < self.last_progress + patience {
            return None;
        }
        match &self.best {
            Some(b) if b.score >= self.config.target => match self.config.restart {
                RestartPoint::Initial => None,
                RestartPoint::Best => Some(Some(b.mean)),
            },
            _ => match self.config.restart {
                RestartPoint::Initial => Some(None),
                RestartPoint::Best => None,
            },
        }
    }

    /// Records a restart after `episodes` completed episodes (the patience counts anew).
    pub fn restarted(&mut self, episodes: u64) {
        self.last_progress = episodes;
        self.restarts += 1;
    }

    /// Restarts so far.
    #[must_use]
    pub fn restarts(&self) -> u64 {
        self.restarts
    }
}

/// Steers the policy by what the evaluations find: once the best evaluated controller
/// scores at least [`threshold`](Self::threshold) (e.g. "walks the step cap"), every
/// evaluation projects τ̄ into the box `best ± radius` and the learner settles
/// ([`ActorCritic::settle`](crate::ActorCritic::settle)): σ and α_p drop to their settled
/// values. The online updates go on inside the box, so τ̄ keeps learning, but it can no
/// longer drift away from the gait the evaluations found (the reward of eq. 8 does not see
/// stability: left alone, τ̄ drifts towards longer, less stable strides).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrustRegion<const N: usize> {
    /// Best score at and above which the region acts.
    pub threshold: f64,
    /// Half-widths of the box around the best τ̄ (each ≥ 0 and finite).
    #[serde(with = "arr")]
    pub radius: [f64; N],
    /// σ once settled (each positive and finite).
    #[serde(with = "arr")]
    pub sigma: [f64; N],
    /// α_p multiplier once settled, in [0, 1].
    pub rate: f64,
    /// Guarded update: after an evaluation that did not improve on the best, τ̄ moves
    /// this fraction of the way back to the best τ̄ (0: not at all, 1: all the way; in
    /// [0, 1]). An update of τ̄ that made the evaluated controller worse is thereby
    /// undone in part, as a line search rejects a step that does not improve.
    #[serde(default)]
    pub pull: f64,
    /// A second, lower threshold that applies from this many completed episodes on (so a
    /// learner that has not found a controller as good as `threshold` settles on a
    /// lesser one in time): `(episodes, threshold)`.
    #[serde(default)]
    pub deadline: Option<(u64, f64)>,
    /// Annealing: at every evaluation after the one that settled the learner, its α_p
    /// multiplier is multiplied by this factor (in (0, 1]; 1: constant), so that τ̄
    /// converges (the step sizes of a stochastic approximation must go to zero for its
    /// iterate to settle).
    #[serde(default = "one")]
    pub rate_decay: f64,
    /// Evaluation period once the learner has settled (`None`: the selection's own
    /// `every` throughout). Frequent evaluations find a walking τ̄ the learner passes
    /// through; once it has settled near one, fewer suffice.
    #[serde(default)]
    pub settled_every: Option<u64>,
    /// The best score from which the settled learner anneals (`rate_decay`) and the
    /// evaluations thin out (`settled_every`); `None`: as soon as the region acts. Below
    /// it a settled learner keeps its settled rate and the selection's schedule: it walks
    /// near the best but goes on searching for the controller it is after, instead of
    /// freezing on the first one that passes `threshold`.
    #[serde(default)]
    pub anneal_from: Option<f64>,
    /// σ once the learner anneals (`None`: [`sigma`](Self::sigma) throughout): a wider
    /// σ searches near the best until it reaches [`anneal_from`](Self::anneal_from), a
    /// narrower one then lets the stochastic policy walk the gait found.
    #[serde(default, with = "opt_arr")]
    pub anneal_sigma: Option<[f64; N]>,
    /// Re-opening (`false`: off, and then not written out): when an evaluation of a
    /// settled learner's mean scores below what the best claims (below
    /// [`anneal_from`](Self::anneal_from) when the best reached it, else below the
    /// threshold), the best is scored again on the current environment and keeps that
    /// score (the environment may have changed: a stale best would pull τ̄ back to a
    /// controller that no longer does what it did). A best that no longer reaches the
    /// threshold releases the learner ([`Steerable::unsettle`]: σ schedule and α_p
    /// back) and no longer pulls; one below `anneal_from` stops the annealing (the
    /// region's rate and the selection's schedule again). In an unchanged environment
    /// the best scores as before and nothing changes but the cost of that evaluation
    /// (measured on the walker's `stable` preset: docs/results-notes.md, "Re-opening
    /// after a change").
    #[serde(default, skip_serializing_if = "is_false")]
    pub reopen: bool,
}

fn one() -> f64 {
    1.0
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's `skip_serializing_if` takes a reference
fn is_false(b: &bool) -> bool {
    !*b
}

impl<const N: usize> TrustRegion<N> {
    /// Validates the fields.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: String, value: f64, expected: &'static str| ConfigError::OutOfRange {
            field,
            value,
            expected,
        };
        if !self.threshold.is_finite() {
            return Err(bad(
                "trust_region.threshold".into(),
                self.threshold,
                "finite",
            ));
        }
        for (i, &r) in self.radius.iter().enumerate() {
            if !(r.is_finite() && r >= 0.0) {
                return Err(bad(
                    format!("trust_region.radius[{i}]"),
                    r,
                    "non-negative and finite",
                ));
            }
        }
        crate::policy::validate_sigma(&self.sigma, "trust_region.sigma")?;
        if let Some(sigma) = &self.anneal_sigma {
            crate::policy::validate_sigma(sigma, "trust_region.anneal_sigma")?;
        }
        if !(0.0..=1.0).contains(&self.rate) {
            return Err(bad("trust_region.rate".into(), self.rate, "in [0, 1]"));
        }
        if !(0.0..=1.0).contains(&self.pull) {
            return Err(bad("trust_region.pull".into(), self.pull, "in [0, 1]"));
        }
        if self.settled_every == Some(0) {
            return Err(ConfigError::BadCount {
                field: "trust_region.settled_every".to_owned(),
                value: 0,
                expected: "at least 1",
            });
        }
        if !(self.rate_decay > 0.0 && self.rate_decay <= 1.0) {
            return Err(bad(
                "trust_region.rate_decay".into(),
                self.rate_decay,
                "in (0, 1]",
            ));
        }
        if let Some(t) = self.anneal_from
            && !(t.is_finite() && t >= self.threshold)
        {
            return Err(bad(
                "trust_region.anneal_from".into(),
                t,
                "finite and at least the threshold",
            ));
        }
        if let Some((_, t)) = self.deadline
            && !(t.is_finite() && t <= self.threshold)
        {
            return Err(bad(
                "trust_region.deadline".into(),
                t,
                "finite and at most the threshold",
            ));
        }
        Ok(())
    }

    /// Whether an evaluation is due after `episodes` completed episodes: the selection's
    /// schedule until `learner` settles (and its best reaches
    /// [`anneal_from`](Self::anneal_from), if set), then every
    /// [`settled_every`](Self::settled_every) episodes if set.
    #[must_use]
    pub fn due<L: Steerable<N>>(&self, selector: &Selector<N>, learner: &L, episodes: u64) -> bool {
        let annealing = learner.settled().is_some() && self.anneals(selector.best());
        match self.settled_every {
            Some(every) if annealing => episodes > 0 && episodes.is_multiple_of(every),
            _ => selector.due(episodes),
        }
    }

    /// The threshold in effect after `episodes` completed episodes (the
    /// [`deadline`](Self::deadline)'s once it applies).
    #[must_use]
    pub fn threshold_at(&self, episodes: u64) -> f64 {
        match self.deadline {
            Some((from, t)) if episodes >= from => t,
            _ => self.threshold,
        }
    }

    /// Whether an evaluation `score` of the mean puts the best's in doubt
    /// ([`reopen`](Self::reopen)): below [`anneal_from`](Self::anneal_from) when the best
    /// reached it, else below the threshold when the best reached that.
    #[must_use]
    pub fn doubts(&self, best: &Candidate<N>, score: f64) -> bool {
        let claimed = match self.anneal_from {
            Some(t) if best.score >= t => t,
            _ if best.score >= self.threshold => self.threshold,
            _ => return false,
        };
        self.reopen && score < claimed
    }

    /// Whether a settled learner with this best anneals ([`anneal_from`](Self::anneal_from)).
    fn anneals(&self, best: Option<&Candidate<N>>) -> bool {
        self.anneal_from
            .is_none_or(|t| best.is_some_and(|b| b.score >= t))
    }

    /// Applies the region to `learner` given the best candidate so far and whether the
    /// latest evaluation improved on it: pulls τ̄ back towards the best (after no
    /// improvement), projects it into the box and settles the learner, if the best reaches
    /// the threshold. Returns whether it acted. Any [`Steerable`] learner; the
    /// actor-critic is one.
    ///
    /// # Errors
    /// As [`validate`](Self::validate), and as [`Steerable::settle`].
    pub fn apply<L: Steerable<N>>(
        &self,
        learner: &mut L,
        best: Option<&Candidate<N>>,
        improved: bool,
        episodes: u64,
    ) -> Result<bool, ConfigError> {
        self.validate()?;
        let threshold = self.threshold_at(episodes);
        let Some(best) = best.filter(|b| b.score >= threshold) else {
            return Ok(false);
        };
        let keep = if improved { 1.0 } else { 1.0 - self.pull };
        let mut mean = learner.mean_action();
        for ((m, &b), &r) in mean.iter_mut().zip(&best.mean).zip(&self.radius) {
            *m = b + (keep * (*m - b)).clamp(-r, r);
        }
        learner.set_mean(mean)?;
        let annealing = self.anneals(Some(best));
        let rate = match learner.settled() {
            Some(s) if annealing => s.rate * self.rate_decay,
            _ => self.rate,
        };
        let sigma = match self.anneal_sigma {
            Some(sigma) if annealing => sigma,
            _ => self.sigma,
        };
        learner.settle(sigma, rate)?;
        Ok(true)
    }
}
