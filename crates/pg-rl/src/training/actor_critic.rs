//! The actor-critic as a learner of the loop: [`Learner`], [`Steerable`] and
//! [`Checkpointable`] for [`ActorCritic`], with the checks a resumed actor-critic is held
//! to (a state a run can reach).

use serde_json::Value;

use crate::ActorCritic;
use crate::actor_critic::{Settled, Transition};
use crate::config::{ActorCriticConfig, SigmaSchedule};
use crate::env::StateVector;
use crate::error::{ConfigError, LearnError, PolicyError};
use crate::selection::TrustRegion;

use super::checkpointer::Checkpointable;
use super::{Learner, Steerable};

impl<const N: usize> Learner<N> for ActorCritic<N> {
    fn begin_episode(&mut self) -> Result<(), LearnError> {
        ActorCritic::begin_episode(self);
        Ok(())
    }
    fn act(&mut self) -> Result<[f64; N], PolicyError> {
        ActorCritic::act(self)
    }
    fn learn<S: StateVector + ?Sized>(
        &mut self,
        t: &Transition<'_, S, N>,
    ) -> Result<(), LearnError> {
        ActorCritic::learn(self, t).map(|_| ())
    }
    fn end_episode(&mut self) -> Result<(), LearnError> {
        ActorCritic::end_episode(self);
        Ok(())
    }
    fn mean_action(&self) -> [f64; N] {
        ActorCritic::mean_action(self)
    }
    fn sigma(&self) -> [f64; N] {
        ActorCritic::sigma(self)
    }
    fn rng_mut(&mut self) -> &mut dyn rand::Rng {
        ActorCritic::rng_mut(self)
    }
}

impl<const N: usize> Steerable<N> for ActorCritic<N> {
    fn set_mean(&mut self, mean: [f64; N]) -> Result<(), ConfigError> {
        ActorCritic::set_mean(self, mean)
    }
    fn restart(&mut self) {
        ActorCritic::restart(self);
    }
    fn settle(&mut self, sigma: [f64; N], rate: f64) -> Result<(), ConfigError> {
        ActorCritic::settle(self, sigma, rate)
    }
    fn settled(&self) -> Option<&Settled<N>> {
        ActorCritic::settled(self)
    }
    fn unsettle(&mut self) {
        ActorCritic::unsettle(self);
    }
}

impl<const N: usize> Checkpointable<N> for ActorCritic<N> {
    const KIND: &'static str = "actor-critic";
    type Config = ActorCriticConfig<N>;

    fn from_config(config: &ActorCriticConfig<N>, seed: u64) -> Result<Self, ConfigError> {
        ActorCritic::from_config(config.clone(), seed)
    }

    fn config(&self) -> ActorCriticConfig<N> {
        ActorCritic::config(self).get().clone()
    }

    fn episodes(&self) -> u64 {
        ActorCritic::episodes(self)
    }

    /// [`ActorCritic::warm_start`].
    fn warm_start(
        config: &ActorCriticConfig<N>,
        seed: u64,
        from: &Self,
    ) -> Result<Option<Self>, ConfigError> {
        ActorCritic::warm_start(config.clone(), seed, from).map(Some)
    }

    /// The generator is not all zero (xoshiro256++ would then draw zeros for ever, and
    /// the normal sampler waiting for a non-zero draw would spin); σ is one the run can
    /// reach: the configured σ under a constant schedule, between the schedule's floor
    /// and the configured σ otherwise, and the trust region's σ once settled; a learner
    /// settles only under a trust region, at its σ, with an α_p multiplier no larger
    /// than the region's (it anneals down).
    fn check_resumed(&self, trust_region: Option<&TrustRegion<N>>) -> Result<(), String> {
        let state = serde_json::to_value(self).map_err(|e| e.to_string())?;
        check_generator(&state)?;
        check_exploration(self, trust_region)
    }
}

/// σ and the settled state against the configuration (see
/// [`Checkpointable::check_resumed`]).
fn check_exploration<const N: usize>(
    learner: &ActorCritic<N>,
    trust_region: Option<&TrustRegion<N>>,
) -> Result<(), String> {
    let config = learner.config();
    let sigma0 = config.policy.sigma;
    let (lo, hi) = match (learner.settled(), trust_region) {
        (Some(s), Some(tr)) => {
            check_settled(s, tr)?;
            (s.sigma, s.sigma)
        }
        (Some(_), None) => {
            return Err("`learner.settled` is set, but the run's spec has no trust region".into());
        }
        (None, _) => match &config.sigma_schedule {
            SigmaSchedule::Constant => (sigma0, sigma0),
            SigmaSchedule::Geometric { floor, .. } | SigmaSchedule::Adaptive { floor, .. } => {
                (*floor, sigma0)
            }
        },
    };
    let sigma = learner.sigma();
    for i in 0..N {
        if !(lo[i] <= sigma[i] && sigma[i] <= hi[i]) {
            return Err(format!(
                "`learner.sigma[{i}]` = {:?} is outside [{:?}, {:?}], the σ this run's schedule gives",
                sigma[i], lo[i], hi[i]
            ));
        }
    }
    Ok(())
}

fn check_settled<const N: usize>(s: &Settled<N>, tr: &TrustRegion<N>) -> Result<(), String> {
    if s.sigma != tr.sigma {
        return Err(format!(
            "the settled σ `learner.settled.sigma` = {:?} is not the trust region's {:?}",
            s.sigma, tr.sigma
        ));
    }
    if s.rate > tr.rate {
        return Err(format!(
            "the settled α_p multiplier `learner.settled.rate` = {:?} exceeds the trust region's {:?}",
            s.rate, tr.rate
        ));
    }
    Ok(())
}

/// The xoshiro256 state `rng.s` (four 64-bit words) must not be all zero.
fn check_generator(state: &Value) -> Result<(), String> {
    let Some(words) = state
        .get("rng")
        .and_then(|r| r.get("s"))
        .and_then(Value::as_array)
    else {
        return Ok(());
    };
    if words.iter().all(|w| w.as_u64() == Some(0)) {
        return Err(
            "the learner's generator state `rng.s` is all zero (xoshiro256++ would draw zeros for ever)"
                .into(),
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn an_all_zero_generator_is_refused() {
        assert!(check_generator(&json!({"rng": {"s": [0, 0, 0, 0]}})).is_err());
        assert!(check_generator(&json!({"rng": {"s": [0, 0, 1, 0]}})).is_ok());
        assert!(check_generator(&json!({"mean": [0.0]})).is_ok());
    }
}
