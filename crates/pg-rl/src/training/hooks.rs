//! The training loop's hooks: evaluation ([`Steering`]), [`Checkpointer`] and
//! [`EpisodeObserver`], each with a do-nothing implementation.

use crate::selection::{Candidate, Selector, TrustRegion};

use super::Steerable;
use super::episode::{EpisodeRecord, StepRecord};
use super::error::TrainError;

/// What the loop passes to [`EpisodeObserver::on_episode`] after an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeOutcome<const N: usize, R> {
    /// The episode. Its `mean` is the mean action after the whole end-of-episode update:
    /// the learner's own and the evaluation's steering (trust region), before an
    /// exploration restart.
    pub record: EpisodeRecord<N>,
    /// The evaluation's report, if an evaluation was due after this episode.
    pub evaluation: Option<R>,
    /// Whether that evaluation improved on the best controller.
    pub improved: bool,
    /// Whether exploration restarted after this episode.
    pub restarted: bool,
}

/// Receives every step and every episode of a training run (progress, logging, the
/// caller's own statistics). Implemented for `()` (nothing), for closures
/// `FnMut(&EpisodeOutcome, &L, &E) -> Result<(), H>` (per episode) and for pairs `(A, B)`
/// (both, in order).
pub trait EpisodeObserver<L, E, R, H, const N: usize> {
    /// Called after each step's [`learn`](super::Learner::learn).
    ///
    /// # Errors
    /// The observer's own; the run stops with [`TrainError::Hook`].
    fn on_step(&mut self, step: &StepRecord<N>) -> Result<(), H> {
        let _ = step;
        Ok(())
    }

    /// Called after each episode and its evaluation, with the learner and the environment
    /// as the episode left them.
    ///
    /// # Errors
    /// The observer's own; the run stops with [`TrainError::Hook`].
    fn on_episode(&mut self, outcome: &EpisodeOutcome<N, R>, learner: &L, env: &E)
    -> Result<(), H>;
}

impl<L, E, R, H, const N: usize> EpisodeObserver<L, E, R, H, N> for () {
    fn on_episode(&mut self, _: &EpisodeOutcome<N, R>, _: &L, _: &E) -> Result<(), H> {
        Ok(())
    }
}

impl<L, E, R, H, const N: usize, F> EpisodeObserver<L, E, R, H, N> for F
where
    F: FnMut(&EpisodeOutcome<N, R>, &L, &E) -> Result<(), H>,
{
    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<N, R>,
        learner: &L,
        env: &E,
    ) -> Result<(), H> {
        self(outcome, learner, env)
    }
}

impl<L, E, R, H, const N: usize, A, B> EpisodeObserver<L, E, R, H, N> for (A, B)
where
    A: EpisodeObserver<L, E, R, H, N>,
    B: EpisodeObserver<L, E, R, H, N>,
{
    fn on_step(&mut self, step: &StepRecord<N>) -> Result<(), H> {
        self.0.on_step(step)?;
        self.1.on_step(step)
    }
    fn on_episode(
        &mut self,
        outcome: &EpisodeOutcome<N, R>,
        learner: &L,
        env: &E,
    ) -> Result<(), H> {
        self.0.on_episode(outcome, learner, env)?;
        self.1.on_episode(outcome, learner, env)
    }
}

/// What a [`Checkpointer`] saves: everything a resumed loop is built from.
#[derive(Debug)]
pub struct Snapshot<'a, L, O, const N: usize> {
    /// Episodes completed.
    pub episodes: u64,
    /// Episodes the run is to complete.
    pub total: u64,
    /// The learner (its state, e.g. through `Serialize`).
    pub learner: &'a L,
    /// The evaluation's selection state (`None` without evaluation).
    pub selector: Option<&'a Selector<N>>,
    /// The observer (what it recorded so far, e.g. the history).
    pub observer: &'a O,
}

/// Saves the loop's state when due; implemented for `()` (never) and `Option` (`None`:
/// never). Resuming is building
/// the [`Trainer`](super::Trainer) again from the saved parts, with
/// [`completed`](super::Trainer::completed) set to the saved episode count.
pub trait Checkpointer<L, O, H, const N: usize> {
    /// Whether a checkpoint is due after `episodes` of `total` episodes.
    fn due(&self, episodes: u64, total: u64) -> bool;

    /// Saves the snapshot.
    ///
    /// # Errors
    /// The checkpointer's own; the run stops with [`TrainError::Hook`].
    fn save(&mut self, snapshot: &Snapshot<'_, L, O, N>) -> Result<(), H>;
}

impl<L, O, H, const N: usize> Checkpointer<L, O, H, N> for () {
    fn due(&self, _: u64, _: u64) -> bool {
        false
    }
    fn save(&mut self, _: &Snapshot<'_, L, O, N>) -> Result<(), H> {
        Ok(())
    }
}

/// An optional checkpointer: `None` is never due.
impl<L, O, H, C: Checkpointer<L, O, H, N>, const N: usize> Checkpointer<L, O, H, N> for Option<C> {
    fn due(&self, episodes: u64, total: u64) -> bool {
        self.as_ref().is_some_and(|c| c.due(episodes, total))
    }
    fn save(&mut self, snapshot: &Snapshot<'_, L, O, N>) -> Result<(), H> {
        match self {
            Some(c) => c.save(snapshot),
            None => Ok(()),
        }
    }
}

/// Scores a deterministic controller (higher is better), with a report of the caller's
/// type. Implemented for closures `FnMut(mean, best_so_far, episodes) -> Result<(score,
/// report), H>`.
pub trait Scorer<H, const N: usize> {
    /// What an evaluation reports besides its score.
    type Report;

    /// Scores `mean` after `episodes` completed episodes; `best` is the best score so far
    /// (a scorer may stop early once a controller cannot beat it).
    ///
    /// # Errors
    /// The scorer's own; the run stops with [`TrainError::Hook`].
    fn score(
        &mut self,
        mean: [f64; N],
        best: Option<f64>,
        episodes: u64,
    ) -> Result<(f64, Self::Report), H>;
}

impl<H, R, const N: usize, F> Scorer<H, N> for F
where
    F: FnMut([f64; N], Option<f64>, u64) -> Result<(f64, R), H>,
{
    type Report = R;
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
}

impl<R> Evaluated<R> {
    fn nothing() -> Self {
        Evaluated {
            report: None,
            improved: false,
            restarted: false,
        }
    }
}

/// The evaluation stage of the loop: [`NoEvaluation`] for any learner, [`Steering`] for a
/// [`Steerable`] one, and `Option` of either (`None`: nothing).
pub trait Evaluation<L, H, const N: usize> {
    /// What an evaluation reports.
    type Report;

    /// After `episodes` completed episodes: evaluates if due and steers `learner`; sets
    /// `record.mean` to the mean after the steering.
    ///
    /// # Errors
    /// [`TrainError::Hook`] from the scorer, [`TrainError::Steering`] from the steering.
    fn after_episode<X>(
        &mut self,
        learner: &mut L,
        record: &mut EpisodeRecord<N>,
        episodes: u64,
    ) -> Result<Evaluated<Self::Report>, TrainError<X, H>>;

    /// The selection state (`None` without evaluation).
    fn selector(&self) -> Option<&Selector<N>>;
}

/// No evaluation: the loop only runs episodes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoEvaluation;

impl<L, H, const N: usize> Evaluation<L, H, N> for NoEvaluation {
    type Report = ();
    fn after_episode<X>(
        &mut self,
        _: &mut L,
        _: &mut EpisodeRecord<N>,
        _: u64,
    ) -> Result<Evaluated<()>, TrainError<X, H>> {
        Ok(Evaluated::nothing())
    }
    fn selector(&self) -> Option<&Selector<N>> {
        None
    }
}

/// An optional evaluation: `None` evaluates nothing.
impl<L, H, V: Evaluation<L, H, N>, const N: usize> Evaluation<L, H, N> for Option<V> {
    type Report = V::Report;
    fn after_episode<X>(
        &mut self,
        learner: &mut L,
        record: &mut EpisodeRecord<N>,
        episodes: u64,
    ) -> Result<Evaluated<V::Report>, TrainError<X, H>> {
        match self {
            Some(v) => v.after_episode(learner, record, episodes),
            None => Ok(Evaluated::nothing()),
        }
    }
    fn selector(&self) -> Option<&Selector<N>> {
        self.as_ref().and_then(Evaluation::selector)
    }
}

/// Periodic evaluation that selects and steers (paper-external; see
/// [`selection`](crate::selection)): when due (the selector's schedule, or the trust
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

    /// The selection state, taken out.
    pub fn into_selector(self) -> Selector<N> {
        self.selector
    }
}

impl<L: Steerable<N>, H, S: Scorer<H, N>, const N: usize> Evaluation<L, H, N> for Steering<S, N> {
    type Report = S::Report;

    fn after_episode<X>(
        &mut self,
        learner: &mut L,
        record: &mut EpisodeRecord<N>,
        done: u64,
    ) -> Result<Evaluated<S::Report>, TrainError<X, H>> {
        let due = match &self.trust_region {
            Some(region) => region.due(&self.selector, learner, done),
            None => self.selector.due(done),
        };
        if !due {
            return Ok(Evaluated::nothing());
        }
        let mean = learner.mean_action();
        let best = self.selector.best().map(|b| b.score);
        let (score, report) = self
            .scorer
            .score(mean, best, done)
            .map_err(TrainError::Hook)?;
        let improved = self.selector.offer(Candidate {
            episode: done,
            mean,
            score,
        });
        if let Some(region) = &self.trust_region {
            region
                .apply(learner, self.selector.best(), improved, done)
                .map_err(TrainError::Steering)?;
            record.mean = learner.mean_action();
        }
        let mut restarted = false;
        if let Some(from) = self.selector.should_restart(done) {
            learner.restart();
            if let Some(mean) = from {
                learner.set_mean(mean).map_err(TrainError::Steering)?;
            }
            self.selector.restarted(done);
            restarted = true;
        }
        Ok(Evaluated {
            report: Some(report),
            improved,
            restarted,
        })
    }

    fn selector(&self) -> Option<&Selector<N>> {
        Some(&self.selector)
    }
}
