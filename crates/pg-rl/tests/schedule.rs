//! The performance-adaptive σ schedule: full σ for short episodes, shrinking towards
//! the floor as the moving-average episode length passes `onset` towards `horizon`.

use pg_rl::{
    ActorCritic, ActorCriticConfig, Axis, ConfigError, Discretizer, Environment, SigmaSchedule,
    Status, Step,
};
use rand::Rng;

/// Episodes of exactly `len` steps (truncated), reward 0, one state.
struct FixedLength {
    len: usize,
    t: usize,
}

impl Environment<2> for FixedLength {
    type State = f64;
    type Error = std::convert::Infallible;
    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<f64, Self::Error> {
        self.t = 0;
        Ok(0.0)
    }
    fn step(&mut self, _a: &[f64; 2]) -> Result<Step<f64>, Self::Error> {
        self.t += 1;
        let status = if self.t >= self.len {
            Status::Truncated
        } else {
            Status::Continue
        };
        Ok(Step {
            state: 0.0,
            reward: 0.0,
            status,
        })
    }
}

fn config(onset: f64, horizon: f64) -> ActorCriticConfig<2> {
    let axis = Axis::new(0, -1.0, 1.0, 2).unwrap();
    let mut c = ActorCriticConfig::new([0.4, 0.2], Discretizer::from(axis));
    c.policy.initial_mean = [1.0, 1.0];
    c.sigma_schedule = SigmaSchedule::Adaptive {
        horizon,
        onset,
        smoothing: 0.1,
        floor: [0.04, 0.02],
    };
    c
}

fn sigma_after(len: usize, episodes: usize) -> ([f64; 2], f64) {
    let mut l = ActorCritic::from_config(config(4.0, 12.0), 1).unwrap();
    let mut env = FixedLength { len, t: 0 };
    for _ in 0..episodes {
        l.run_episode(&mut env, None).unwrap();
    }
    (l.sigma(), l.length_average())
}

#[test]
fn short_episodes_keep_the_full_sigma() {
    let (sigma, avg) = sigma_after(3, 200);
    // L̄ converges to 3 < onset = 4: no shrinking at all.
    assert!((avg - 3.0).abs() < 1e-6, "L̄ = {avg}");
    assert_eq!(sigma, [0.4, 0.2]);
}

#[test]
fn long_episodes_shrink_sigma_to_the_floor() {
    let (sigma, avg) = sigma_after(20, 200);
    // L̄ → 20 > horizon = 12: σ0·(1 − (L̄ − 4)/8) < 0, clamped to the floor.
    assert!((avg - 20.0).abs() < 1e-6, "L̄ = {avg}");
    assert_eq!(sigma, [0.04, 0.02]);
}

#[test]
fn intermediate_length_interpolates() {
    let (sigma, avg) = sigma_after(8, 300);
    // L̄ → 8: shrink = 1 − (8 − 4)/(12 − 4) = 0.5 (to within the EMA's residual).
    let shrink = 1.0 - (avg - 4.0) / 8.0;
    assert!((shrink - 0.5).abs() < 1e-6);
    assert!((sigma[0] - 0.4 * shrink).abs() < 1e-12);
    assert!((sigma[1] - 0.2 * shrink).abs() < 1e-12);
}

#[test]
fn adaptive_schedule_is_validated() {
    let bad = config(12.0, 12.0).check().unwrap_err();
    assert_eq!(bad.field(), "sigma_schedule.onset");
    let mut c = config(4.0, 12.0);
    if let SigmaSchedule::Adaptive { floor, .. } = &mut c.sigma_schedule {
        floor[1] = 0.5; // above σ = 0.2
    }
    let err: ConfigError = c.check().unwrap_err();
    assert_eq!(err.field(), "sigma_schedule.floor[1]");
}
