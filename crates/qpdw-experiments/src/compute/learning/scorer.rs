//! The walker's scorer of pg-rl's steering ([`WalkerScorer`]): the deterministic
//! evaluation of a τ̄ ([`score_controller_with`]) on the walker of the episodes that
//! follow it (a scheduled run's phase), and, for a spec whose energy term descends, the
//! model-based energy descent from a new best ([`crate::compute::evaluation::descent`]).

use biped_dynamics::Model;
use pg_rl::Candidate;
use pg_rl::training::Scorer;
use qpdw_control::{ControlVector, WalkerEnvConfig};

use super::schedule::WalkerPhases;
use crate::ExperimentError;
use crate::compute::evaluation::descent::energy_descent;
use crate::compute::evaluation::stability_descent::{is_stable_score, stability_descent};
use crate::compute::evaluation::{
    ControllerScore, EVALUATION_CAP, EvaluationConfig, score_controller_with,
};

/// Scores τ̄ after `episodes` completed episodes on the walker of episode `episodes`
/// (`phases`), from `env`'s start, with `evaluation`'s weights.
pub(super) struct WalkerScorer<'a> {
    phases: &'a WalkerPhases,
    env: &'a WalkerEnvConfig,
    evaluation: EvaluationConfig,
    /// The latest evaluation (τ̄ and its report): the new best's when
    /// [`Scorer::refine`] is asked right after the evaluation that improved, so no state
    /// outlives an evaluation and a resumed run scores as an uninterrupted one.
    latest: Option<([f64; 4], ControllerScore)>,
}

impl<'a> WalkerScorer<'a> {
    /// A scorer with no evaluation yet.
    pub(super) fn new(
        phases: &'a WalkerPhases,
        env: &'a WalkerEnvConfig,
        evaluation: EvaluationConfig,
    ) -> Self {
        WalkerScorer {
            phases,
            env,
            evaluation,
            latest: None,
        }
    }

    /// The walker of the episodes after `episodes` completed ones.
    fn walker(&self, episodes: u64) -> &'a Model {
        self.phases
            .at(usize::try_from(episodes).unwrap_or(usize::MAX))
    }
}

impl Scorer<4> for WalkerScorer<'_> {
    type Report = ControllerScore;
    type Error = ExperimentError;

    fn score(
        &mut self,
        mean: [f64; 4],
        best: Option<f64>,
        episodes: u64,
    ) -> Result<(f64, ControllerScore), ExperimentError> {
        let tau = ControlVector::from_array(mean)?;
        let walker = self.walker(episodes);
        let mut score = score_controller_with(walker, self.env, &self.evaluation, tau, best)?;
        score.episode = episodes as usize;
        self.latest = Some((mean, score));
        Ok((score.score, score))
    }

    /// A model-based descent from a new best that walks the cap: the energy descent
    /// from one the energy term does not admit yet (stable, at the speed floor), for a
    /// spec with one (from an admitted best on, the energy term of the score steers the
    /// learner by itself); else the stability descent from one that is not yet a stable
    /// gait, for a spec with one. Nothing otherwise, or for a best that does not walk.
    fn refine(
        &mut self,
        best: &Candidate<4>,
        episodes: u64,
    ) -> Result<Option<(Candidate<4>, ControllerScore)>, ExperimentError> {
        let latest = self
            .latest
            .filter(|(mean, _)| *mean == best.mean)
            .map(|(_, s)| s);
        if best.score < EVALUATION_CAP as f64 {
            return Ok(None);
        }
        let walker = self.walker(episodes);
        let found = if self
            .evaluation
            .energy
            .is_some_and(|e| e.descent_iterations > 0)
        {
            let admitted = latest.and_then(|s| s.energy).is_some_and(|m| m.admitted);
            if admitted {
                return Ok(None);
            }
            energy_descent(walker, self.env, &self.evaluation, best.mean)?
        } else {
            if latest.is_some_and(|s| is_stable_score(&s)) {
                return Ok(None);
            }
            stability_descent(walker, self.env, &self.evaluation, best.mean)?
        };
        Ok(found.map(|found| candidate(found, episodes)))
    }

    /// The stability descent from the re-measured best after the walker changed
    /// ([`TrustRegion::reopen`](pg_rl::TrustRegion::reopen)), for a spec with one: on
    /// the new walker the old best may no longer walk the cap, and stable gaits there
    /// are a thin set the learner's own search rarely hits (nothing for a spec without a
    /// stability descent).
    fn relocate(
        &mut self,
        best: &Candidate<4>,
        episodes: u64,
    ) -> Result<Option<(Candidate<4>, ControllerScore)>, ExperimentError> {
        let walker = self.walker(episodes);
        let found = stability_descent(walker, self.env, &self.evaluation, best.mean)?;
        Ok(found.map(|found| candidate(found, episodes)))
    }
}

/// A descent's result as the candidate of an evaluation after `episodes` episodes.
fn candidate(
    (mean, mut score): ([f64; 4], ControllerScore),
    episodes: u64,
) -> (Candidate<4>, ControllerScore) {
    score.episode = episodes as usize;
    let candidate = Candidate {
        episode: episodes,
        mean,
        score: score.score,
    };
    (candidate, score)
}
