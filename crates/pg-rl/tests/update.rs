//! One learner update computed by hand equals the library's, bit for bit.

use pg_rl::{ActorCritic, ActorCriticConfig, Bounds, Discretizer, Score, Status, Transition};

/// Two components, cells of a 4-interval grid on [0, 4] (state 0.5 → cell 1, 2.5 → cell 3).
fn config() -> ActorCriticConfig<2> {
    let mut c = ActorCriticConfig::new([0.5, 0.25], Discretizer::uniform(0, 0.0, 4.0, 4).unwrap());
    c.alpha = 0.5;
    c.alpha_p = 0.25;
    c.beta = 0.5;
    c.gamma = 0.75;
    c.policy.action_bounds = [Bounds::UNBOUNDED; 2];
    c.policy.mean_bounds = [Bounds::UNBOUNDED; 2];
    c
}

/// Dyadic numbers throughout, so every intermediate is exact in binary and the hand values
/// are the real-number values: the library must give exactly these bits, in whatever order
/// it evaluates. Two steps, so the second one has a non-zero trace.
#[test]
fn two_updates_by_hand_exact() {
    let mut l = ActorCritic::from_config(config(), 0).unwrap();
    l.critic_mut().set_value(1, 1.0).unwrap();
    l.critic_mut().set_value(3, 2.0).unwrap();
    l.set_mean([1.0, 2.0]).unwrap();
    l.begin_episode();

    // Step 1: δ = 0.5 + 0.75·2 − 1 = 1; V₁ = 1 + 0.5·1 = 1.5;
    // e = ((1.5 − 1)/0.25, (1.75 − 2)/0.0625) = (2, −4); D = e; τ̄ = (1, 2) + 0.25·1·D = (1.5, 1).
    let u = l
        .learn(&Transition {
            state: &0.5,
            action: &[1.5, 1.75],
            reward: 0.5,
            next_state: &2.5,
            status: Status::Continue,
        })
        .unwrap();
    assert_eq!(u.td_error, 1.0);
    assert_eq!((u.cell, u.next_cell), (1, Some(3)));
    assert_eq!(u.eligibility, [2.0, -4.0]);
    assert_eq!(l.trace(), &[2.0, -4.0]);
    assert_eq!(l.critic().values()[1], 1.5);
    assert_eq!(l.mean_action(), [1.5, 1.0]);

    // Step 2, terminated (V(s′) = 0; s′ = NaN is never read): δ = −1 + 0 − 2 = −3;
    // V₃ = 2 + 0.5·(−3) = 0.5; e = ((2 − 1.5)/0.25, (0.5 − 1)/0.0625) = (2, −8);
    // D = e + 0.5·(2, −4) = (3, −10); τ̄ = (1.5, 1) + 0.25·(−3)·D = (−0.75, 8.5).
    let u = l
        .learn(&Transition {
            state: &2.5,
            action: &[2.0, 0.5],
            reward: -1.0,
            next_state: &f64::NAN,
            status: Status::Terminated,
        })
        .unwrap();
    assert_eq!(u.td_error, -3.0);
    assert_eq!(u.next_cell, None);
    assert_eq!(u.eligibility, [2.0, -8.0]);
    assert_eq!(l.trace(), &[3.0, -10.0]);
    assert_eq!(l.critic().values(), &[0.0, 1.5, 0.0, 0.5, 0.0, 0.0]);
    assert_eq!(l.mean_action(), [-0.75, 8.5]);
    assert_eq!(l.total_steps(), 2);
}

/// Non-dyadic values (the paper's rates, σ = (0.3, 0.05)), with the natural gradient,
/// learning-rate multipliers and a mean clamped at its bound. The hand computation follows
/// the documented order of operations, δ = (r + γV′) − V, eᵢ = (τᵢ − τ̄ᵢ)/(σᵢσᵢ),
/// Dᵢ = eᵢ + βDᵢ, τ̄ᵢ = clamp(τ̄ᵢ + ((α_p δ)·Dᵢ)·(kᵢ·(σᵢσᵢ))); each IEEE operation is
/// correctly rounded and Rust never contracts a·b + c into an FMA, so the same order gives
/// the same bits: equality is exact, not within an ulp.
#[test]
fn one_update_by_hand_bitwise() {
    let sigma = [0.3, 0.05];
    let mut c = ActorCriticConfig::new(sigma, Discretizer::uniform(0, 0.0, 1.0, 5).unwrap());
    c.natural_gradient = true;
    c.lr_scale = [0.7, 3.0];
    c.policy.mean_bounds = [Bounds::NON_NEGATIVE, Bounds::new(0.0, 0.171)];
    let mut l = ActorCritic::from_config(c, 0).unwrap();
    l.set_mean([0.7, 0.17]).unwrap();
    let (s, s2) = (0.33, 0.61); // cells 2 and 4
    l.critic_mut().set_value(2, 0.123).unwrap();
    l.critic_mut().set_value(4, 0.456).unwrap();
    let (tau, r) = ([0.91, 0.23], 0.37);

    let u = l
        .learn(&Transition {
            state: &s,
            action: &tau,
            reward: r,
            next_state: &s2,
            status: Status::Truncated,
        })
        .unwrap();

    let (alpha, alpha_p, beta, gamma) = (0.5, 0.01, 0.95, 0.95);
    let delta = r + gamma * 0.456 - 0.123;
    let v = 0.123 + alpha * delta;
    let mean = [0.7, 0.17];
    let e: [f64; 2] = std::array::from_fn(|i| (tau[i] - mean[i]) / (sigma[i] * sigma[i]));
    let d: [f64; 2] = std::array::from_fn(|i| e[i] + beta * 0.0);
    let k = [0.7 * (sigma[0] * sigma[0]), 3.0 * (sigma[1] * sigma[1])];
    let g = alpha_p * delta;
    let new_mean = [
        (mean[0] + g * d[0] * k[0]).max(0.0),
        (mean[1] + g * d[1] * k[1]).clamp(0.0, 0.171),
    ];

    assert_eq!(u.td_error.to_bits(), delta.to_bits());
    assert_eq!(l.critic().values()[2].to_bits(), v.to_bits());
    assert_eq!(u.eligibility.map(f64::to_bits), e.map(f64::to_bits));
    assert_eq!(l.trace().map(f64::to_bits), d.map(f64::to_bits));
    assert_eq!(
        l.mean_action().map(f64::to_bits),
        new_mean.map(f64::to_bits)
    );
    assert_eq!(l.mean_action()[1], 0.171, "component 1 hit its upper bound");
}

/// The truncated score in an update: eᵢ = (τᵢ − τ̄ᵢ)/(σᵢσᵢ) − mᵢ/σᵢ with mᵢ the truncated
/// standard normal mean of the action box.
#[test]
fn truncated_score_update_by_hand() {
    let mut c = ActorCriticConfig::new([0.3], Discretizer::uniform(0, -1.0, 1.0, 1).unwrap());
    c.policy.score = Score::Truncated;
    let mut l = ActorCritic::from_config(c, 0).unwrap();
    l.set_mean([0.2]).unwrap();
    let u = l
        .learn(&Transition {
            state: &0.0,
            action: &[0.4],
            reward: 1.0,
            next_state: &0.0,
            status: Status::Terminated,
        })
        .unwrap();
    let m = pg_rl::normal::truncated_mean((0.0 - 0.2) / 0.3, f64::INFINITY);
    let e = (0.4 - 0.2) / (0.3 * 0.3) - m / 0.3;
    assert_eq!(u.td_error, 1.0);
    assert_eq!(u.eligibility[0].to_bits(), e.to_bits());
    assert_eq!(
        l.mean_action()[0].to_bits(),
        (0.2 + 0.01 * 1.0 * e * 1.0).to_bits()
    );
}

/// A failed update changes nothing.
#[test]
fn failed_update_leaves_the_learner_unchanged() {
    let mut l = ActorCritic::from_config(config(), 3).unwrap();
    let before = l.clone();
    let bad = [
        Transition {
            state: &0.5,
            action: &[f64::NAN, 0.0],
            reward: 0.0,
            next_state: &0.5,
            status: Status::Continue,
        },
        Transition {
            state: &0.5,
            action: &[0.0, 0.0],
            reward: f64::INFINITY,
            next_state: &0.5,
            status: Status::Continue,
        },
        Transition {
            state: &f64::NAN,
            action: &[0.0, 0.0],
            reward: 0.0,
            next_state: &0.5,
            status: Status::Continue,
        },
        Transition {
            state: &0.5,
            action: &[0.0, 0.0],
            reward: 0.0,
            next_state: &f64::NAN,
            status: Status::Truncated,
        },
        Transition {
            state: &0.5,
            action: &[2.0, 0.0],
            reward: f64::MAX,
            next_state: &0.5,
            status: Status::Continue,
        },
    ];
    for t in &bad {
        // The last overflows: α_p·δ·D = 0.25·f64::MAX·8 = ∞ in the mean.
        let _ = l.learn(t).unwrap_err();
        assert_eq!(l, before);
    }
}
