//! Test 6: the pg-rl environment (`WalkerEnv: pg_rl::Environment<4>`, model §8): reset
//! returns (θˢ, ωˢ) exactly, a failed step is `Terminated` with reward 0, the step cap is
//! `Truncated`, and the reward is eq. (8).

use approx::assert_relative_eq;
use pg_rl::{Environment, Status};
use qpdw_control::{
    ControlError, ControlVector, DisturbanceSchedule, InitNoise, StepResult, WalkerEnv,
    WalkerEnvConfig, WalkingEpisode, reward,
};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

use super::common::{OMEGA0, THETA0, knee_free, walking_tau};

fn config(max_steps: usize) -> WalkerEnvConfig {
    WalkerEnvConfig {
        theta0: THETA0,
        omega0: OMEGA0,
        max_steps,
        numerical_failure_is_terminal: true,
        ..WalkerEnvConfig::default()
    }
}

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(7)
}

#[test]
fn reset_returns_the_initial_state_exactly() {
    let mut env = WalkerEnv::new(knee_free(), config(20)).unwrap();
    for _ in 0..2 {
        let s = env.reset(&mut rng()).unwrap();
        assert_eq!(s[0].to_bits(), THETA0.to_bits(), "θ₀ = {:e}", s[0] - THETA0);
        assert_eq!(
            s[1].to_bits(),
            OMEGA0.to_bits(),
            "ω₀ − ωˢ = {:e}",
            s[1] - OMEGA0
        );
        assert_eq!(
            env.episode().unwrap().points().len(),
            1,
            "reset starts a fresh episode"
        );
        env.step(&walking_tau().to_array()).unwrap();
    }
}

#[test]
fn reward_is_equation_8() {
    assert_eq!(reward(0.6, 0.6), 0.6);
    assert_relative_eq!(
        reward(0.5, 0.7),
        0.7 * (-0.04_f64).exp(),
        max_relative = 1e-15
    );
    assert_relative_eq!(
        reward(0.7, 0.5),
        0.5 * (-0.04_f64).exp(),
        max_relative = 1e-15
    );
    assert_eq!(reward(0.3, 0.0), 0.0);
    assert!(reward(0.3, -0.1) < 0.0, "a step backwards is punished");
}

/// A walking episode: Continue for steps 1..19, Truncated on the 20th; state and reward of
/// every step are the episode's (θ_{n+1}, ω_{n+1}) and eq. (8).
#[test]
fn the_twentieth_step_is_truncated() {
    let mut env = WalkerEnv::new(knee_free(), config(20)).unwrap();
    env.reset(&mut rng()).unwrap();
    let action = walking_tau().to_array();
    for n in 0..20 {
        let step = env.step(&action).unwrap();
        let pts = env.episode().unwrap().points();
        assert_eq!(pts.len(), n + 2);
        let (prev, next) = (pts[n], pts[n + 1]);
        assert_eq!(
            step.state.map(f64::to_bits),
            [next.theta, next.omega].map(f64::to_bits)
        );
        assert_eq!(
            step.reward.to_bits(),
            reward(prev.theta, next.theta).to_bits()
        );
        let d = next.theta - prev.theta;
        assert_relative_eq!(
            step.reward,
            next.theta * (-d * d).exp(),
            max_relative = 1e-15
        );
        assert!(
            step.reward > 0.3,
            "walking steps earn about θ: {}",
            step.reward
        );
        let expected = if n == 19 {
            Status::Truncated
        } else {
            Status::Continue
        };
        assert_eq!(step.status, expected, "step {}", n + 1);
    }
    // The cap follows the configuration.
    let mut env = WalkerEnv::new(knee_free(), config(3)).unwrap();
    env.reset(&mut rng()).unwrap();
    let statuses: Vec<Status> = (0..3).map(|_| env.step(&action).unwrap().status).collect();
    assert_eq!(
        statuses,
        [Status::Continue, Status::Continue, Status::Truncated]
    );
    assert!(WalkerEnv::new(knee_free(), config(0)).is_err());
}

/// A failed step is terminal with reward 0.
#[test]
fn a_failed_step_is_terminated_with_zero_reward() {
    // (1.5, 0.1, 0, 0): the first touchdown is a stumble that ends in NoLiftOff.
    let mut env = WalkerEnv::new(knee_free(), config(20)).unwrap();
    env.reset(&mut rng()).unwrap();
    let step = env.step(&[1.5, 0.1, 0.0, 0.0]).unwrap();
    assert_eq!(step.status, Status::Terminated);
    assert_eq!(step.reward, 0.0);
    assert!(env.episode().unwrap().has_failed());
    assert_eq!(
        env.numerical_failures(),
        0,
        "a physical failure, not a numerical one"
    );

    // The passive knee walker (τ = 0) fails within a few steps: every step before the
    // failure continues, the failing one is terminal with reward 0.
    env.reset(&mut rng()).unwrap();
    let mut terminated = false;
    for n in 0..20 {
        let step = env.step(&ControlVector::ZERO.to_array()).unwrap();
        if step.status == Status::Terminated {
            assert_eq!(step.reward, 0.0);
            assert!(env.episode().unwrap().has_failed());
            assert_eq!(env.episode().unwrap().points().len(), n + 1);
            terminated = true;
            break;
        }
        assert_eq!(step.status, Status::Continue);
    }
    assert!(terminated, "τ = 0 should fail within 20 steps");
}

#[test]
fn step_before_reset_is_an_error() {
    let mut env = WalkerEnv::new(knee_free(), config(20)).unwrap();
    assert!(matches!(
        env.step(&walking_tau().to_array()),
        Err(ControlError::NotReset)
    ));
}

/// The regularity weight κ: κ = 1 is eq. (8) bit for bit; a larger κ pays less for a
/// stride that differs from the last, the same for a regular one; the environment uses
/// its configured κ, deterministically, and refuses a negative or non-finite one.
#[test]
fn the_regularity_weight_scales_the_stride_change_penalty() {
    use qpdw_control::regular_reward;
    for (a, b) in [(0.5, 0.7), (0.6, 0.6), (0.7, 0.45)] {
        assert_eq!(regular_reward(a, b, 1.0).to_bits(), reward(a, b).to_bits());
    }
    assert_eq!(regular_reward(0.6, 0.6, 50.0), 0.6);
    assert_relative_eq!(
        regular_reward(0.5, 0.7, 25.0),
        0.7 * (-1.0_f64).exp(),
        max_relative = 1e-15
    );
    assert!(regular_reward(0.55, 0.6, 20.0) < regular_reward(0.55, 0.6, 1.0));
    let run = |kappa: f64| {
        let cfg = WalkerEnvConfig {
            regularity: kappa,
            ..config(5)
        };
        let mut env = WalkerEnv::new(knee_free(), cfg).unwrap();
        env.reset(&mut rng()).unwrap();
        let action = walking_tau().to_array();
        let rewards: Vec<u64> = (0..5)
            .map(|_| env.step(&action).unwrap().reward.to_bits())
            .collect();
        let pts = env.episode().unwrap().points().to_vec();
        (rewards, pts)
    };
    let (r10, pts) = run(10.0);
    assert_eq!(r10, run(10.0).0, "bitwise deterministic");
    for n in 0..5 {
        let expected = regular_reward(pts[n].theta, pts[n + 1].theta, 10.0);
        assert_eq!(r10[n], expected.to_bits());
    }
    assert_ne!(
        r10,
        run(1.0).0,
        "κ changes the reward of the transient steps"
    );
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let cfg = WalkerEnvConfig {
            regularity: bad,
            ..config(5)
        };
        assert!(matches!(
            WalkerEnv::new(knee_free(), cfg),
            Err(ControlError::InvalidConfig {
                field: "regularity",
                ..
            })
        ));
    }
}

/// The default configuration draws nothing at a reset: the generator is left as it was,
/// so a learner's stream of draws does not depend on the environment.
#[test]
fn a_default_reset_draws_nothing() {
    let mut env = WalkerEnv::new(knee_free(), config(20)).unwrap();
    let mut r = rng();
    env.reset(&mut r).unwrap();
    assert_eq!(r, rng());
    let json = serde_json::to_value(WalkerEnvConfig::default()).unwrap();
    let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
    assert!(
        !keys
            .iter()
            .any(|k| *k == "init_noise" || *k == "push_probability"),
        "the options are off and not written out: {keys:?}"
    );
}

fn noisy(max_steps: usize, p: f64) -> WalkerEnvConfig {
    WalkerEnvConfig {
        init_noise: InitNoise {
            theta: 0.02,
            omega: 0.05,
        },
        push_probability: p,
        ..config(max_steps)
    }
}

/// A noisy start is the nominal one plus the noise drawn from the reset's generator:
/// within the half-widths, the same for the same seed, another for another seed.
#[test]
fn noisy_starts_come_from_the_resets_generator() {
    let mut env = WalkerEnv::new(knee_free(), noisy(5, 0.0)).unwrap();
    let seeded = |env: &mut WalkerEnv, seed| {
        env.reset(&mut Xoshiro256PlusPlus::seed_from_u64(seed))
            .unwrap()
    };
    let a = seeded(&mut env, 1);
    assert_eq!(a, seeded(&mut env, 1));
    assert_ne!(a, seeded(&mut env, 2));
    assert!((a[0] - THETA0).abs() <= 0.02 && (a[1] - OMEGA0).abs() <= 0.05);
    let expected =
        noisy(5, 0.0)
            .init_noise
            .draw(&mut Xoshiro256PlusPlus::seed_from_u64(1), THETA0, OMEGA0);
    // The observation is the episode's start, read back from the walker's state.
    let p = WalkingEpisode::new(knee_free(), expected.0, expected.1)
        .unwrap()
        .current();
    assert_eq!(a, [p.theta, p.omega]);
}

/// Random pushes: with probability 1 every step is pushed, and the episode walks as one
/// with those steps pushed explicitly; with 0.5 the pushes follow the seed.
#[test]
fn random_pushes_walk_as_the_same_explicit_pushes() {
    let action = walking_tau().to_array();
    let cfg = WalkerEnvConfig {
        push_probability: 1.0,
        ..config(4)
    };
    let mut env = WalkerEnv::new(knee_free(), cfg).unwrap();
    env.reset(&mut rng()).unwrap();
    let mut explicit = WalkingEpisode::new(knee_free(), THETA0, OMEGA0)
        .unwrap()
        .with_disturbances(DisturbanceSchedule::on_steps(0..4))
        .unwrap();
    let mut plain = WalkingEpisode::new(knee_free(), THETA0, OMEGA0).unwrap();
    for n in 0..4 {
        let s = env.step(&action).unwrap();
        let (Ok(StepResult::Walked(e)), Ok(StepResult::Walked(p))) =
            (explicit.step(walking_tau()), plain.step(walking_tau()))
        else {
            panic!("step {n} does not walk");
        };
        assert_eq!(s.state, [e.record.theta, e.record.omega], "step {n}");
        assert_ne!(
            s.state,
            [p.record.theta, p.record.omega],
            "step {n} is pushed"
        );
    }
    // With 0.5 (and noise), the episode is the one the reset's draws describe.
    let cfg = noisy(6, 0.5);
    let walk = |seed| {
        let mut env = WalkerEnv::new(knee_free(), cfg).unwrap();
        env.reset(&mut Xoshiro256PlusPlus::seed_from_u64(seed))
            .unwrap();
        (0..6)
            .map(|_| env.step(&action).unwrap().state)
            .collect::<Vec<_>>()
    };
    for seed in 0..4 {
        let d = cfg.randomization().draw(
            &mut Xoshiro256PlusPlus::seed_from_u64(seed),
            THETA0,
            OMEGA0,
            6,
        );
        let mut ep = WalkingEpisode::new(knee_free(), d.theta, d.omega)
            .unwrap()
            .with_disturbances(DisturbanceSchedule::on_steps(d.pushes))
            .unwrap();
        let expected: Vec<_> = (0..6)
            .map(|_| match ep.step(walking_tau()).unwrap() {
                StepResult::Walked(s) => [s.record.theta, s.record.omega],
                StepResult::Failed(_) => [f64::NAN, f64::NAN],
            })
            .collect();
        let got = walk(seed);
        assert_eq!(format!("{got:?}"), format!("{expected:?}"), "seed {seed}");
    }
}

#[test]
fn bad_noise_and_probabilities_are_refused_naming_the_field() {
    for (cfg, field) in [
        (noisy(5, 1.5), "push_probability"),
        (noisy(5, f64::NAN), "push_probability"),
        (
            WalkerEnvConfig {
                init_noise: InitNoise {
                    theta: -0.1,
                    omega: 0.0,
                },
                ..config(5)
            },
            "init_noise.theta",
        ),
    ] {
        match WalkerEnv::new(knee_free(), cfg) {
            Err(ControlError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(64))]

    /// Whatever the seed and the half-widths, a noisy reset starts within them of
    /// (θˢ, ωˢ) (up to the rounding of reading ω back from the walker's state), and the
    /// same seed gives the same start.
    #[test]
    fn a_noisy_reset_stays_within_its_half_widths(
        seed in proptest::prelude::any::<u64>(),
        d_theta in 0.0f64..0.1,
        d_omega in 0.0f64..0.3,
    ) {
        let cfg = WalkerEnvConfig {
            init_noise: InitNoise { theta: d_theta, omega: d_omega },
            ..config(5)
        };
        let mut env = WalkerEnv::new(knee_free(), cfg).unwrap();
        let a = env.reset(&mut Xoshiro256PlusPlus::seed_from_u64(seed)).unwrap();
        let b = env.reset(&mut Xoshiro256PlusPlus::seed_from_u64(seed)).unwrap();
        proptest::prop_assert_eq!(a, b);
        proptest::prop_assert!((a[0] - THETA0).abs() <= d_theta + 1e-15, "θ = {}", a[0]);
        proptest::prop_assert!((a[1] - OMEGA0).abs() <= d_omega + 1e-12, "ω = {}", a[1]);
    }
}
