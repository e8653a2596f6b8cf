//! Black-box searches as learners: one candidate action per episode, told the episode's
//! return. A search implements [`AskTell`] (ask for a candidate, tell it its return);
//! [`AskTellLearner`] is the one adapter that makes any such search a [`Learner`] of the
//! training loop, with the bookkeeping every search shares (the episode's return, the
//! best candidate so far, the finiteness of rewards).

use rand::Rng;

use crate::actor_critic::Transition;
use crate::env::StateVector;
use crate::error::{LearnError, PolicyError};

use super::Learner;

/// The best candidate of a search so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BestReturn<const N: usize> {
    /// Its episode's return.
    pub total_reward: f64,
    /// The candidate action.
    pub action: [f64; N],
}

/// A black-box search over N-dimensional actions, episode by episode (ask/tell, as in
/// CMA-ES implementations): [`ask`](Self::ask) gives the candidate of the next episode,
/// [`tell`](Self::tell) its return.
pub trait AskTell<const N: usize> {
    /// The candidate of the next episode.
    ///
    /// # Errors
    /// When the search cannot propose one.
    fn ask(&mut self) -> Result<[f64; N], LearnError>;

    /// The return of the episode of `candidate` (the last one asked), after the
    /// adapter has updated the best candidate.
    ///
    /// # Errors
    /// When the search cannot take it.
    fn tell(&mut self, candidate: [f64; N], total_reward: f64) -> Result<(), LearnError>;

    /// The deterministic controller the search stands for now, given the best candidate
    /// so far (a random search returns it; an evolution strategy its mean).
    fn mean_action(&self, best: Option<&BestReturn<N>>) -> [f64; N];

    /// The search's exploration scale per component (reported per episode). By default
    /// zero.
    fn sigma(&self) -> [f64; N] {
        [0.0; N]
    }

    /// The search's generator (the environment's resets draw from it too).
    fn rng_mut(&mut self) -> &mut dyn Rng;
}

/// A search as a [`Learner`]: asks at the start of an episode, acts with the candidate
/// for every step, sums the rewards, and tells the return at the end, after keeping the
/// best candidate (a tie keeps the earlier one).
#[derive(Debug, Clone, PartialEq)]
pub struct AskTellLearner<S, const N: usize> {
    search: S,
    candidate: Option<[f64; N]>,
    episode_return: f64,
    best: Option<BestReturn<N>>,
}

impl<S: AskTell<N>, const N: usize> AskTellLearner<S, N> {
    /// The learner of `search`, before any episode.
    pub fn new(search: S) -> Self {
        AskTellLearner {
            search,
            candidate: None,
            episode_return: 0.0,
            best: None,
        }
    }

    /// The best candidate so far.
    pub fn best(&self) -> Option<BestReturn<N>> {
        self.best
    }

    /// The search.
    pub fn search(&self) -> &S {
        &self.search
    }

    /// The search, taken out.
    pub fn into_search(self) -> S {
        self.search
    }
}

impl<S: AskTell<N>, const N: usize> Learner<N> for AskTellLearner<S, N> {
    fn begin_episode(&mut self) -> Result<(), LearnError> {
        self.candidate = Some(self.search.ask()?);
        self.episode_return = 0.0;
        Ok(())
    }

    fn act(&mut self) -> Result<[f64; N], PolicyError> {
        // Before the first episode began (a caller driving the learner by hand), the
        // search's own controller.
        Ok(self
            .candidate
            .unwrap_or_else(|| self.search.mean_action(self.best.as_ref())))
    }

    fn learn<T: StateVector + ?Sized>(
        &mut self,
        t: &Transition<'_, T, N>,
    ) -> Result<(), LearnError> {
        if !t.reward.is_finite() {
            return Err(LearnError::NonFiniteReward(t.reward));
        }
        self.episode_return += t.reward;
        Ok(())
    }

    fn end_episode(&mut self) -> Result<(), LearnError> {
        let Some(candidate) = self.candidate.take() else {
            return Ok(());
        };
        let r = std::mem::replace(&mut self.episode_return, 0.0);
        if self.best.is_none_or(|b| r > b.total_reward) {
            self.best = Some(BestReturn {
                total_reward: r,
                action: candidate,
            });
        }
        self.search.tell(candidate, r)
    }

    fn mean_action(&self) -> [f64; N] {
        self.search.mean_action(self.best.as_ref())
    }

    fn sigma(&self) -> [f64; N] {
        self.search.sigma()
    }

    fn rng_mut(&mut self) -> &mut dyn Rng {
        self.search.rng_mut()
    }
}
