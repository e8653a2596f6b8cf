//! The environment interface (documented on [`Environment`]).

use rand::Rng;

/// Read access to the real components of a state, for the critic's discretizer.
///
/// Implemented for `f64` (one component), `[f64; M]`, `Vec<f64>` and `&S`. A walker would
/// implement it for its `(θ, ω)` state with `0 → θ`, `1 → ω`.
pub trait StateVector {
    /// Component `index`, or `None` if the state has no such component.
    fn component(&self, index: usize) -> Option<f64>;
}

impl StateVector for f64 {
    fn component(&self, index: usize) -> Option<f64> {
        (index == 0).then_some(*self)
    }
}

impl<const M: usize> StateVector for [f64; M] {
    fn component(&self, index: usize) -> Option<f64> {
        self.get(index).copied()
    }
}

impl StateVector for Vec<f64> {
    fn component(&self, index: usize) -> Option<f64> {
        self.get(index).copied()
    }
}

impl StateVector for [f64] {
    fn component(&self, index: usize) -> Option<f64> {
        self.get(index).copied()
    }
}

impl<S: StateVector + ?Sized> StateVector for &S {
    fn component(&self, index: usize) -> Option<f64> {
        (**self).component(index)
    }
}

/// How a step left the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The episode goes on; the TD target bootstraps from V(s′).
    Continue,
    /// The episode ended in an absorbing (failure or goal) state: the TD target is r alone,
    /// V(s′) = 0, and s′ is not even discretized (it may hold anything, NaN included).
    Terminated,
    /// The episode was cut off (a time limit): the TD target bootstraps from V(s′), as for
    /// [`Status::Continue`], and the episode ends.
    Truncated,
}

/// What one environment step returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Step<S> {
    /// The next state s′.
    pub state: S,
    /// The reward r for the transition.
    pub reward: f64,
    /// Whether the episode continues, terminated or was truncated.
    pub status: Status,
}

/// An episodic problem with a continuous action `[f64; N]`.
///
/// An environment whose steps cannot fail uses `type Error = std::convert::Infallible`.
/// Its own randomness, if any, should be drawn from the `rng` given to
/// [`reset`](Self::reset) (the learner passes its own generator, so one seed fixes
/// everything); an environment that needs noise during steps can draw a seed for its own
/// generator there.
///
/// The environment interface: an episodic, step-wise problem with a continuous action
/// `[f64; N]`.
///
/// The learner calls [`Environment::reset`] once per episode and then
/// [`Environment::step`] until the returned [`Status`] is not [`Status::Continue`] (or a
/// step cap is reached). As in Gymnasium, ending an episode comes in two kinds, because the
/// TD target differs: after a [`Status::Terminated`] step the next state's value is taken
/// as 0 (the failure is absorbing), after a [`Status::Truncated`] step (a time limit) the
/// learner bootstraps from V(s′) exactly as if the episode went on.
pub trait Environment<const N: usize> {
    /// The state type.
    type State: StateVector;
    /// Errors for broken numerics or invalid input (not for episode failure, which is
    /// [`Status::Terminated`]).
    type Error: std::error::Error + 'static;

    /// Starts a new episode and returns its initial state.
    ///
    /// # Errors
    /// When the environment cannot start an episode.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Self::State, Self::Error>;

    /// Applies `action` for one step from the current state.
    ///
    /// # Errors
    /// When the step cannot be computed (numerical breakdown, an action the environment
    /// rejects, …).
    fn step(&mut self, action: &[f64; N]) -> Result<Step<Self::State>, Self::Error>;
}
