//! Learning on problems with known answers, 20 fixed seeds each. Each test states its
//! tolerance from a small-noise analysis of the update as a linear stochastic recursion:
//! near the optimum τ̄ − τ* follows x ← (1 − a)x + ξ with drift rate a and noise variance
//! v per episode, whose stationary standard deviation is √(v / 2a). Tolerances are ≥ 3 of
//! those standard deviations, so a seed fails with probability well under 1 %; ≥ 18 of 20
//! must pass.

use pg_rl::toy::{DelayedChain, QuadraticBandit};
use pg_rl::{ActorCritic, ActorCriticConfig, Status};

const SEEDS: u64 = 20;
const NEED: usize = 18;

/// Final τ̄ for each of the 20 seeds.
fn train<const N: usize, E: pg_rl::Environment<N>>(
    config: &ActorCriticConfig<N>,
    mut make_env: impl FnMut() -> E,
    episodes: usize,
    max_steps: usize,
) -> Vec<[f64; N]> {
    (0..SEEDS)
        .map(|seed| {
            let mut env = make_env();
            let mut learner = ActorCritic::from_config(config.clone(), 1000 + seed).unwrap();
            for _ in 0..episodes {
                learner.run_episode(&mut env, Some(max_steps)).unwrap();
            }
            learner.mean_action()
        })
        .collect()
}

/// Number of seeds whose |τ̄ᵢ − τ*ᵢ| ≤ tolᵢ for every i; prints the worst error per seed.
fn successes<const N: usize>(
    name: &str,
    finals: &[[f64; N]],
    opt: [f64; N],
    tol: [f64; N],
) -> usize {
    let mut ok = 0;
    let mut worst_all: f64 = 0.0;
    for f in finals {
        let worst = (0..N)
            .map(|i| (f[i] - opt[i]).abs() / tol[i])
            .fold(0.0, f64::max);
        worst_all = worst_all.max(worst);
        if std::env::var("RL_DEBUG").is_ok() {
            let e: Vec<String> = (0..N)
                .map(|i| format!("{:+.4}", (f[i] - opt[i]) / tol[i]))
                .collect();
            eprintln!("  {name}: {}", e.join(" "));
        }
        if worst <= 1.0 {
            ok += 1;
        }
    }
    eprintln!("{name}: {ok}/{SEEDS} within tolerance; worst |error|/tol = {worst_all:.3}");
    ok
}

/// 1-D bandit r = −(τ − 1.5)², paper parameters (α = 0.5, α_p = 0.01, σ = 0.3), one-step
/// terminated episodes; τ* = 5σ above the action bound 0, so redraws are negligible. Near
/// the optimum E[δe] = −2(τ̄ − τ*) (the score-function gradient): a = 2α_p = 0.02. With
/// δ = −σ²(z² − 1) + (baseline noise: V tracks E[r] with variance α/(2 − α)·Var r = ⅔σ⁴)
/// and e = z/σ, Var(δe) = σ²(E[(z² − 1)²z²] + ⅔) = 10.7σ² ≈ 0.96, v = α_p²·0.96, stationary
/// sd ≈ 0.05. Tolerance 0.2 ≈ 4 sd. 1000 episodes ≫ (1/a)·ln(1.5/0.05) = 170.
#[test]
fn bandit_1d_terminated() {
    let config = ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap());
    let finals = train(&config, || QuadraticBandit::new([1.5]), 1000, 1);
    assert!(successes("bandit 1-D terminated", &finals, [1.5], [0.2]) >= NEED);
}

/// As [`bandit_1d_terminated`] but every episode is truncated: V(s′) = V(s) is
/// bootstrapped, V → E[r]/(1 − γ), and the effective baseline (1 − γ)V is smoother, so the
/// same tolerance holds a fortiori.
#[test]
fn bandit_1d_truncated() {
    let config = ActorCriticConfig::new([0.3], QuadraticBandit::<1>::discretizer().unwrap());
    let mut env = QuadraticBandit::new([1.5]);
    env.end = Status::Truncated;
    let finals = train(&config, || env.clone(), 1000, 1);
    assert!(successes("bandit 1-D truncated", &finals, [1.5], [0.2]) >= NEED);
}

/// The 4-D bandit, reward in σ units: r = −Σ((τᵢ − τ*ᵢ)/σᵢ)², peak at the paper's learned
/// τ̄ = (0.70, 0.17, 0.93, 0.51), and its config: the paper's, but with unbounded actions.
/// (With the paper's redraw at 0 the maximiser of the expected reward is no longer τ*:
/// lowering τ̄ towards the bound shrinks the redrawn distribution's variance, and component
/// 3, τ* = 1.7σ, then settles ≈ 0.17 below τ*, with either score.) At the optimum,
/// Var r = 2N = 8, and E[δ²zᵢ²] ≈ 3·2 + 10 + 8/3 ≈ 18.7 (the other components' reward
/// noise, the own component's, the baseline's).
fn bandit_4d() -> (QuadraticBandit<4>, ActorCriticConfig<4>) {
    let mut env = QuadraticBandit::new([0.70, 0.17, 0.93, 0.51]);
    env.weights = pg_rl::PAPER_SIGMA.map(|s| 1.0 / (s * s));
    let mut config = ActorCriticConfig::default();
    config.policy.action_bounds = [pg_rl::Bounds::UNBOUNDED; 4];
    (env, config)
}

/// The paper's update (untruncated score, no natural gradient) on the 4-D bandit.
/// Component i drifts at a = 2α_p/σᵢ², which is stable only for α_p ≪ σ²_min = 0.0025, so
/// α_p = 1e-5 (the paper's 0.01 gives a = 8 for the duration: unstable). Noise v = α_p²·18.7/σᵢ², stationary sd
/// √(α_p·18.7/4) ≈ 0.0068 in every component: 0.14σ for the duration (σ₁ = 0.05), less for
/// the others. Tolerance 0.5σᵢ (≥ 3.6 sd). The slowest components (σ = 0.3) have time
/// constant σ²/(2α_p) = 4500 episodes; 25 000 episodes cover (4500)·ln(0.93/0.01).
#[test]
fn bandit_4d_paper_update() {
    let (env, mut config) = bandit_4d();
    config.alpha_p = 1e-5;
    let finals = train(&config, || env.clone(), 25_000, 1);
    let tol = pg_rl::PAPER_SIGMA.map(|s| 0.5 * s);
    assert!(successes("bandit 4-D paper update", &finals, env.optimum, tol) >= NEED);
}

/// Natural gradient (update × Σ) on the same bandit: every component drifts at
/// a = 2α_p whatever its σ, v = α_p²σᵢ²·18.7, stationary sd σᵢ√(α_p·18.7/4) ≈ 0.11σᵢ for
/// α_p = 0.0025. Tolerance 0.5σᵢ (≥ 4.6 sd); 4000 episodes ≫ (1/a)·ln(3.4/0.05) = 840.
/// The rate is 250 times the paper update's, for the same accuracy relative to σ.
#[test]
fn bandit_4d_natural_gradient() {
    let (env, mut config) = bandit_4d();
    config.natural_gradient = true;
    config.alpha_p = 0.0025;
    let finals = train(&config, || env.clone(), 4000, 1);
    let tol = pg_rl::PAPER_SIGMA.map(|s| 0.5 * s);
    assert!(successes("bandit 4-D natural gradient", &finals, env.optimum, tol) >= NEED);
}

/// A 3-step chain: only the first action matters (q = −(τ₀ − 1)²) and the only reward, q,
/// comes at the end. β = 0 (no trace), so the first action's credit can only come through
/// the critic: δ₀ = γV(1, q) − V(0, 0), with V on a grid resolving q into 20 cells of width
/// 0.1 on [−2, 0]. Then E[δ₀e₀] ≈ γ²·∂E[q]/∂τ̄ = −2γ²(τ̄ − τ*), a = 2α_pγ² ≈ 0.018; noise
/// Var(δ₀e₀) ≈ γ⁴(4/3)·10σ² ≈ 1 plus the zero-mean noise of steps 1–2 (the within-cell
/// spread of q, sd ≤ 0.03, times e), stationary sd ≈ 0.06. Tolerance 0.2 (≥ 3 sd); 3000
/// episodes let V settle and τ̄ cover ln(1/0.05)/0.018 ≈ 170 episodes several times.
#[test]
fn chain_needs_bootstrapping() {
    let chain = DelayedChain::new([1.0], 3);
    let mut config = ActorCriticConfig::new([0.3], chain.discretizer(-2.0, 20).unwrap());
    config.beta = 0.0;
    let finals = train(&config, || chain.clone(), 3000, 10);
    assert!(successes("chain, beta = 0", &finals, [1.0], [0.2]) >= NEED);

    // Negative control: with γ = 0 the critic cannot pass the final reward back to step 0,
    // nothing correlates δ with the first action, and τ̄ does not find τ* = 1 (it stays
    // near τ̄₀ = 0 in every seed).
    config.gamma = 0.0;
    let finals = train(&config, || chain.clone(), 3000, 10);
    let found = successes(
        "chain, beta = 0, gamma = 0 (control)",
        &finals,
        [1.0],
        [0.2],
    );
    assert!(found <= 2, "{found} seeds found τ* without bootstrapping");
}

/// The same chain with the paper's β = γ = 0.95: trace and bootstrap together.
#[test]
fn chain_paper_parameters() {
    let chain = DelayedChain::new([1.0], 3);
    let config = ActorCriticConfig::new([0.3], chain.discretizer(-2.0, 20).unwrap());
    let finals = train(&config, || chain.clone(), 3000, 10);
    assert!(successes("chain, paper beta/gamma", &finals, [1.0], [0.2]) >= NEED);
}
