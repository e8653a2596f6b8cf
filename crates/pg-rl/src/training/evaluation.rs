//! The loop's evaluation: [`Evaluation`] ([`NoEvaluation`] for any learner, [`Steering`]
//! around a caller's [`Scorer`] for a [`Steerable`] one).

use std::convert::Infallible;

use crate::selection::{Candidate, Selector, TrustRegion};

use crate::error::ConfigError;

use super::Steerable;
use super::episode::EpisodeRecord;

/// Why an evaluation stopped the run: its scorer's own error, or a steering that was
/// refused (the loop reports them as
/// [`TrainError::Evaluation`](super::TrainError::Evaluation) and
/// [`TrainError::Steering`](super::TrainError::Steering)).
#[derive(Debug)]
pub enum EvaluationError<E> {
    /// The scorer failed.
    Scorer(E),
    /// The steering (trust region, restart) was refused.
    Steering(ConfigError),
}

/// Scores a deterministic controller (higher is better), with a report of the caller's
/// type. Implemented for closures `FnMut(mean, best_so_far, episodes) -> Result<(score,
/// report), H>`.
pub trait Scorer<const N: usize> {
    /// What an evaluation reports besides its score.
    type Report;
    /// The scorer's own error
    /// ([`TrainError::Evaluation`](super::TrainError::Evaluation)).
    type Error;

    /// Scores `mean` after `episodes` completed episodes; `best` is the best score so far
    /// (a scorer may stop early once a controller cannot beat it).
    ///
    /// # Errors
    /// The scorer's own; the run stops with it.
    fn score(
        &mut self,
        mean: [f64; N],
        best: Option<f64>,
        episodes: u64,
    ) -> Result<(f64, Self::Report), Self::Error>;

    /// Asked after an evaluation that improved on the best controller: a better one
    /// near `best` found by the caller's own search (e.g. a model-based descent), as a
    /// candidate with its score, and the search's report. [`Steering`] offers it to the
    /// selector and, if it is the new best, moves the learner's mean there. The
    /// default (and every closure): no search.
    ///
    /// # Errors
    /// The scorer's own; the run stops with it.
    fn refine(
        &mut self,
        best: &Candidate<N>,
        episodes: u64,
    ) -> Result<Option<(Candidate<N>, Self::Report)>, Self::Error> {
        let _ = (best, episodes);
        Ok(None)
    }

    /// The scorer's own search after the environment changed: [`Steering`] asks it when
    /// a re-measurement ([`TrustRegion::reopen`]) found the best scoring less than it
    /// did, with the best at its new score (it may no longer reach anything a
    /// [`refine`](Self::refine) starts from). As `refine`, it returns a candidate that
    /// [`Steering`] offers to the selector and, if it is the new best, makes the
    /// learner's mean. The default (and every closure): no search.
    ///
    /// # Errors
    /// The scorer's own; the run stops with it.
    fn relocate(
        &mut self,
        best: &Candidate<N>,
        episodes: u64,
    ) -> Result<Option<(Candidate<N>, Self::Report)>, Self::Error> {
        let _ = (best, episodes);
        Ok(None)
    }
}

impl<H, R, const N: usize, F> Scorer<N> for F
where
    F: FnMut([f64; N], Option<f64>, u64) -> Result<(f64, R), H>,
{
    type Report = R;
    type Error = H;
    fn score(&mut self, mean: [f64; N], best: Option<f64>, episodes: u64) -> Result<(f64, R), H> {
        self(mean, best, episodes)
    }
}

/// What the evaluation did after an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated<R> {
    /// The report, if an evaluation was due.
    pub report: Option<R>,
    /// Whether it improved on the best controller.
    pub improved: bool,
    /// Whether exploration restarted.
    pub restarted: bool,
    /// The report of the scorer's own search after an improvement
    /// ([`Scorer::refine`]), if it searched.
    pub refined: Option<R>,
    /// The reports of the other evaluations the steering ran (see
    /// [`EpisodeOutcome::extra_evaluations`](super::EpisodeOutcome::extra_evaluations)).
    pub extra: Vec<R>,
}

impl<R> Evaluated<R> {
    fn nothing() -> Self {
        Evaluated {
            report: None,
            improved: false,
            restarted: false,
            refined: None,
            extra: Vec::new(),
        }
    }
}

/// The evaluation stage of the loop: [`NoEvaluation`] for any learner, [`Steering`] for a
/// [`Steerable`] one, and `Option` of either (`None`: nothing).
pub trait Evaluation<L, const N: usize> {
    /// What an evaluation reports.
    type Report;
    /// The evaluation's own error (the scorer's).
    type Error;

    /// After `episodes` completed episodes: evaluates if due and steers `learner`; sets
    /// `record.mean` to the mean after the steering.
    ///
    /// # Errors
    /// [`EvaluationError`]: the scorer's, or a refused steering.
    fn after_episode(
        &mut self,
        learner: &mut L,
        record: &mut EpisodeRecord<N>,
        episodes: u64,
    ) -> Result<Evaluated<Self::Report>, EvaluationError<Self::Error>>;

    /// The selection state (`None` without evaluation).
    fn selector(&self) -> Option<&Selector<N>>;

    /// The selection state, for a checkpoint to restore it (`None` without evaluation).
    fn selector_mut(&mut self) -> Option<&mut Selector<N>>;
}

/// No evaluation: the loop only runs episodes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoEvaluation;

impl<L, const N: usize> Evaluation<L, N> for NoEvaluation {
    type Report = ();
    type Error = Infallible;
    fn after_episode(
        &mut self,
        _: &mut L,
        _: &mut EpisodeRecord<N>,
        _: u64,
    ) -> Result<Evaluated<()>, EvaluationError<Infallible>> {
        Ok(Evaluated::nothing())
    }
    fn selector(&self) -> Option<&Selector<N>> {
        None
    }
    fn selector_mut(&mut self) -> Option<&mut Selector<N>> {
        None
    }
}

/// An optional evaluation: `None` evaluates nothing.
impl<L, V: Evaluation<L, N>, const N: usize> Evaluation<L, N> for Option<V> {
    type Report = V::Report;
    type Error = V::Error;
    fn after_episode(
        &mut self,
        learner: &mut L,
        record: &mut EpisodeRecord<N>,
        episodes: u64,
    ) -> Result<Evaluated<V::Report>, EvaluationError<V::Error>> {
        match self {
            Some(v) => v.after_episode(learner, record, episodes),
            None => Ok(Evaluated::nothing()),
        }
    }
    fn selector(&self) -> Option<&Selector<N>> {
        self.as_ref().and_then(Evaluation::selector)
    }
    fn selector_mut(&mut self) -> Option<&mut Selector<N>> {
        self.as_mut().and_then(Evaluation::selector_mut)
    }
}

/// Periodic evaluation that selects and steers (paper-external; see
/// [`Selector`](crate::Selector)): when due (the selector's schedule, or the trust
/// region's once the learner has settled), the scorer scores the mean action, the
/// selector is offered it, the trust region (if any) is applied, and exploration restarts
/// if the selector says so.
#[derive(Debug, Clone)]
pub struct Steering<S, const N: usize> {
    selector: Selector<N>,
    trust_region: Option<TrustRegion<N>>,
    scorer: S,
}

impl<S, const N: usize> Steering<S, N> {
    /// Steering with `selector` (fresh, or restored from a checkpoint), an optional trust
    /// region and the scorer.
    pub fn new(selector: Selector<N>, trust_region: Option<TrustRegion<N>>, scorer: S) -> Self {
        Steering {
            selector,
            trust_region,
            scorer,
        }
    }

    /// The selection state.
    pub fn selector(&self) -> &Selector<N> {
        &self.selector
    }

    /// The scorer.
    pub fn scorer(&self) -> &S {
        &self.scorer
    }

    /// The selection state, taken out.
    pub fn into_selector(self) -> Selector<N> {
        self.selector
    }

    /// The scorer's search from the new best ([`Scorer::refine`]), or, with `changed`,
    /// from the re-measured best after the environment changed ([`Scorer::relocate`]):
    /// a candidate it finds that the selector takes as the new best becomes the
    /// learner's mean.
    fn refine<L: Steerable<N>>(
        &mut self,
        learner: &mut L,
        done: u64,
        changed: bool,
    ) -> Result<Option<S::Report>, EvaluationError<S::Error>>
    where
        S: Scorer<N>,
    {
        let Some(best) = self.selector.best().copied() else {
            return Ok(None);
        };
        let found = if changed {
            self.scorer.relocate(&best, done)
        } else {
            self.scorer.refine(&best, done)
        };
        let Some((candidate, report)) = found.map_err(EvaluationError::Scorer)? else {
            return Ok(None);
        };
        if self.selector.offer(candidate) {
            learner
                .set_mean(candidate.mean)
                .map_err(EvaluationError::Steering)?;
        }
        Ok(Some(report))
    }
}

impl<S: Scorer<N>, const N: usize> Steering<S, N> {
    /// [`TrustRegion::reopen`]: when a settled learner's mean scores below what the best
    /// claims ([`TrustRegion::doubts`]), the best is scored again on the current
    /// environment and keeps that score; if it no longer reaches the region's threshold,
    /// the learner's settling is undone ([`Steerable::unsettle`]). Returns the new score
    /// when it is lower than the old one (the environment changed); the re-measurement's
    /// report goes to `extra`.
    fn remeasure<L: Steerable<N>>(
        &mut self,
        learner: &mut L,
        score: f64,
        done: u64,
        extra: &mut Vec<S::Report>,
    ) -> Result<Option<f64>, EvaluationError<S::Error>> {
        let (Some(region), Some(best)) = (&self.trust_region, self.selector.best().copied()) else {
            return Ok(None);
        };
        if learner.settled().is_none() || !region.doubts(&best, score) {
            return Ok(None);
        }
        let (again, report) = self
            .scorer
            .score(best.mean, None, done)
            .map_err(EvaluationError::Scorer)?;
        extra.push(report);
        self.selector.remeasure(again);
        if again < region.threshold_at(done) {
            learner.unsettle();
        }
        Ok((again < best.score).then_some(again))
    }
}

impl<L: Steerable<N>, S: Scorer<N>, const N: usize> Evaluation<L, N> for Steering<S, N> {
    type Report = S::Report;
    type Error = S::Error;

    fn after_episode(
        &mut self,
        learner: &mut L,
        record: &mut EpisodeRecord<N>,
        done: u64,
    ) -> Result<Evaluated<S::Report>, EvaluationError<S::Error>> {
        let due = match &self.trust_region {
            Some(region) => region.due(&self.selector, learner, done),
            None => self.selector.due(done),
        };
        if !due {
            return Ok(Evaluated::nothing());
        }
        let mean = learner.mean_action();
        let best = self.selector.best().map(|b| b.score);
        let (mut score, mut report) = self
            .scorer
            .score(mean, best, done)
            .map_err(EvaluationError::Scorer)?;
        let mut extra = Vec::new();
        let changed = self.remeasure(learner, score, done, &mut extra)?;
        if let Some(again) = changed {
            // The best's score fell: the mean's was scored against the higher one (a
            // scorer may leave out what could not beat it), so it is scored again.
            let (s, r) = self
                .scorer
                .score(mean, Some(again), done)
                .map_err(EvaluationError::Scorer)?;
            extra.push(std::mem::replace(&mut report, r));
            score = s;
        }
        let improved = self.selector.offer(Candidate {
            episode: done,
            mean,
            score,
        });
        let refined = if improved {
            self.refine(learner, done, false)?
        } else {
            None
        };
        if changed.is_some()
            && let Some(report) = self.refine(learner, done, true)?
        {
            extra.push(report);
        }
        if let Some(region) = &self.trust_region {
            region
                .apply(learner, self.selector.best(), improved, done)
                .map_err(EvaluationError::Steering)?;
            record.mean = learner.mean_action();
        }
        if refined.is_some() {
            record.mean = learner.mean_action();
        }
        let mut restarted = false;
        if let Some(from) = self.selector.should_restart(done) {
            learner.restart();
            if let Some(mean) = from {
                learner.set_mean(mean).map_err(EvaluationError::Steering)?;
            }
            self.selector.restarted(done);
            restarted = true;
        }
        Ok(Evaluated {
            report: Some(report),
            improved,
            restarted,
            refined,
            extra,
        })
    }

    fn selector(&self) -> Option<&Selector<N>> {
        Some(&self.selector)
    }
    fn selector_mut(&mut self) -> Option<&mut Selector<N>> {
        Some(&mut self.selector)
    }
}
