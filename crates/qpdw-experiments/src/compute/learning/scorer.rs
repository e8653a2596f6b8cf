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

    /// The energy descent from a best that walks the cap but is not yet a gait the
    /// energy term admits (stable, at the speed floor): the descent finds one near it
    /// and lowers its c_act; from an admitted best on, the energy term of the score
    /// steers the learner by itself (nothing for a spec without a descent, or a best
    /// that does not walk).
    fn refine(
        &mut self,
        best: &Candidate<4>,
        episodes: u64,
    ) -> Result<Option<(Candidate<4>, ControllerScore)>, ExperimentError> {
        let admitted = self
            .latest
            .filter(|(mean, _)| *mean == best.mean)
            .and_then(|(_, s)| s.energy)
            .is_some_and(|m| m.admitted);
        if best.score < EVALUATION_CAP as f64 || admitted {
            return Ok(None);
        }
        let walker = self.walker(episodes);
        let found = energy_descent(walker, self.env, &self.evaluation, best.mean)?;
        Ok(found.map(|(mean, mut score)| {
            score.episode = episodes as usize;
            let candidate = Candidate {
                episode: episodes,
                mean,
                score: score.score,
            };
            (candidate, score)
        }))
    }
}
