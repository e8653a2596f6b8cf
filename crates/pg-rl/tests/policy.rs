//! The Gaussian policy: sampling respects the bounds, the redraw limit ends in a typed
//! error, and both scores are the derivatives of the right log-densities.

// Components are compared across several parallel arrays; index loops read best.
#![allow(clippy::needless_range_loop)]

use approx::assert_relative_eq;
use pg_rl::normal::{cdf, pdf, truncated_mean};
use pg_rl::{Bounds, GaussianPolicy, PolicyConfig, PolicyError, Score};
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

fn policy<const N: usize>(
    mean: [f64; N],
    sigma: [f64; N],
    bounds: [Bounds; N],
    score: Score,
) -> GaussianPolicy<N> {
    let mut c = PolicyConfig::new(sigma);
    c.action_bounds = bounds;
    c.mean_bounds = [Bounds::UNBOUNDED; N];
    c.initial_mean = mean;
    c.score = score;
    GaussianPolicy::new(c).unwrap()
}

/// Action bounds: a finite interval, a half-line either way, or the whole line.
fn bounds_strategy() -> impl Strategy<Value = Bounds> {
    (-2.0f64..1.0, 0.05f64..3.0, 0u8..4).prop_map(|(lo, w, kind)| match kind {
        0 => Bounds::new(lo, lo + w),
        1 => Bounds::new(lo, f64::INFINITY),
        2 => Bounds::new(f64::NEG_INFINITY, lo + w),
        _ => Bounds::UNBOUNDED,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Every returned action is inside its bounds; a failure happens only when one try's
    /// acceptance probability Π Zᵢ is so small that 10 000 tries plausibly all fail
    /// (Σ ln Zᵢ < −5 means p < 0.7 %, (1 − p)^10000 < e^−67 otherwise).
    #[test]
    fn samples_respect_bounds(
        mean in prop::array::uniform3(-3.0f64..3.0),
        sigma in prop::array::uniform3(0.01f64..2.0),
        bounds in prop::array::uniform3(bounds_strategy()),
        seed in any::<u64>(),
    ) {
        let p = policy(mean, sigma, bounds, Score::Untruncated);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let ln_accept = p.ln_acceptance_total();
        prop_assert!(p.ln_acceptance(3).is_none());
        for _ in 0..20 {
            match p.sample(&mut rng) {
                Ok(tau) => {
                    for i in 0..3 {
                        prop_assert!(bounds[i].contains(tau[i]), "τ{i} = {} outside {:?}", tau[i], bounds[i]);
                    }
                }
                Err(PolicyError::RedrawLimit { .. }) => prop_assert!(ln_accept < -5.0, "ln p = {ln_accept}"),
                Err(e) => prop_assert!(false, "unexpected {e}"),
            }
        }
    }

    /// The paper's eligibility is Σ⁻¹(τ − τ̄), bit for bit as eᵢ = (τᵢ − τ̄ᵢ)/(σᵢ·σᵢ), and
    /// it is the τ̄-gradient of ln N(τ; τ̄, Σ) (central differences, h = 1e-5: truncation
    /// error h²/6·|∂³| = 0 for a quadratic, rounding ≈ ε|ln N|/h ≈ 1e-10).
    #[test]
    fn untruncated_score_is_sigma_inverse_times_deviation(
        mean in prop::array::uniform4(-2.0f64..2.0),
        sigma in prop::array::uniform4(0.05f64..1.0),
        dev in prop::array::uniform4(-3.0f64..3.0),
    ) {
        let p = policy(mean, sigma, [Bounds::UNBOUNDED; 4], Score::Untruncated);
        let tau: [f64; 4] = std::array::from_fn(|i| mean[i] + dev[i] * sigma[i]);
        let e = p.eligibility(&tau);
        for i in 0..4 {
            let want = (tau[i] - mean[i]) / (sigma[i] * sigma[i]);
            prop_assert_eq!(e[i].to_bits(), want.to_bits());
            let fd = central_difference(&p, &tau, i, GaussianPolicy::ln_density_untruncated);
            assert_relative_eq!(e[i], fd, epsilon = 1e-6, max_relative = 1e-6);
        }
    }

    /// The truncated score is the τ̄-gradient of the log-density of what `sample` returns:
    /// the Gaussian conditioned on the action box (central differences of `ln_density`,
    /// h = 1e-5; the box mass makes ln p non-quadratic, truncation error ≈ h²|∂³ ln Z|/6 ≲ 1e-9).
    #[test]
    fn truncated_score_is_gradient_of_truncated_log_density(
        mean in prop::array::uniform3(-2.0f64..2.0),
        sigma in prop::array::uniform3(0.05f64..1.0),
        bounds in prop::array::uniform3(bounds_strategy()),
        seed in any::<u64>(),
    ) {
        let p = policy(mean, sigma, bounds, Score::Truncated);
        prop_assume!(p.ln_acceptance_total() > -5.0);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let tau = p.sample(&mut rng).unwrap();
        let e = p.eligibility(&tau);
        for i in 0..3 {
            let fd = central_difference(&p, &tau, i, GaussianPolicy::ln_density);
            assert_relative_eq!(e[i], fd, epsilon = 1e-5, max_relative = 1e-6);
        }
    }

    /// For the paper's bounds [0, ∞) the truncated score is the model's
    /// eᵢ = (τᵢ − τ̄ᵢ)/σᵢ² − φ(τ̄ᵢ/σᵢ)/(σᵢ Φ(τ̄ᵢ/σᵢ)) (to rounding: a few ulps of the terms).
    #[test]
    fn truncated_score_matches_model_card(
        mean in prop::array::uniform4(-1.0f64..2.0),
        sigma in prop::array::uniform4(0.05f64..1.0),
        seed in any::<u64>(),
    ) {
        let p = policy(mean, sigma, [Bounds::NON_NEGATIVE; 4], Score::Truncated);
        prop_assume!(p.ln_acceptance_total() > -5.0);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let tau = p.sample(&mut rng).unwrap();
        let e = p.eligibility(&tau);
        for i in 0..4 {
            let (m, s) = (mean[i], sigma[i]);
            let card = (tau[i] - m) / (s * s) - pdf(m / s) / (s * cdf(m / s));
            assert_relative_eq!(e[i], card, epsilon = 1e-12, max_relative = 1e-12);
        }
    }
}

/// ∂/∂τ̄ᵢ of `f(policy)(τ)` by central differences with h = 1e-5.
fn central_difference<const N: usize>(
    p: &GaussianPolicy<N>,
    tau: &[f64; N],
    i: usize,
    f: fn(&GaussianPolicy<N>, &[f64; N]) -> f64,
) -> f64 {
    let h = 1e-5;
    let shifted = |d: f64| {
        let mut q = p.clone();
        let mut m = *p.mean();
        m[i] += d;
        q.set_mean(m).unwrap();
        f(&q, tau)
    };
    (shifted(h) - shifted(-h)) / (2.0 * h)
}

/// The mean of the redrawn samples is τ̄ + σ·m(α, β) (the truncated mean), and under that
/// distribution the truncated score averages 0 while the paper's averages m/σ. 200 000
/// samples of a standard-deviation-≤-σ variable give a standard error ≤ σ/447; the
/// tolerances are 5 standard errors.
#[test]
fn redrawn_distribution_is_the_truncated_gaussian() {
    let (mean, sigma) = ([0.1, 0.5], [0.3, 0.2]);
    let bounds = [Bounds::NON_NEGATIVE, Bounds::new(0.3, 0.6)];
    let p_tr = policy(mean, sigma, bounds, Score::Truncated);
    let p_un = policy(mean, sigma, bounds, Score::Untruncated);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let n = 200_000;
    let (mut sum, mut e_tr, mut e_un) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for _ in 0..n {
        let tau = p_tr.sample(&mut rng).unwrap();
        let (a, b) = (p_tr.eligibility(&tau), p_un.eligibility(&tau));
        for i in 0..2 {
            sum[i] += tau[i];
            e_tr[i] += a[i];
            e_un[i] += b[i];
        }
    }
    let nf = f64::from(n);
    let se = 5.0 / nf.sqrt();
    for i in 0..2 {
        let (lo, hi) = (
            (bounds[i].lower - mean[i]) / sigma[i],
            (bounds[i].upper - mean[i]) / sigma[i],
        );
        let m = truncated_mean(lo, hi);
        assert!(
            (sum[i] / nf - (mean[i] + sigma[i] * m)).abs() < sigma[i] * se,
            "mean {i}"
        );
        assert!((e_tr[i] / nf).abs() < se / sigma[i], "truncated score {i}");
        assert!(
            (e_un[i] / nf - m / sigma[i]).abs() < se / sigma[i],
            "untruncated score {i}"
        );
    }
}

/// Mean −50σ below the bound 0: no try can succeed; `sample` gives up after `max_redraws`
/// tries with the typed error, naming the component and its parameters, instead of hanging.
#[test]
fn impossible_redraw_is_a_typed_error() {
    let mut c = PolicyConfig::new([0.3, 0.05]);
    c.mean_bounds = [Bounds::UNBOUNDED; 2];
    c.initial_mean = [1.0, -50.0 * 0.05];
    let p = GaussianPolicy::new(c).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let start = std::time::Instant::now();
    let err = p.sample(&mut rng).unwrap_err();
    assert!(start.elapsed().as_secs_f64() < 1.0);
    match err {
        PolicyError::RedrawLimit {
            tries,
            component,
            mean,
            sigma,
            bound,
            ln_acceptance,
        } => {
            assert_eq!(tries, 10_000);
            assert_eq!(component, 1);
            assert_eq!(mean, -2.5);
            assert_eq!(sigma, 0.05);
            assert_eq!(bound, Bounds::NON_NEGATIVE);
            // ln Q(50) = −1254.83…
            assert_relative_eq!(ln_acceptance, -1_254.831_361_139_42, max_relative = 1e-12);
        }
        other => panic!("unexpected {other:?}"),
    }
    // The truncated score there stays finite: the tail formulas do not underflow.
    let e = policy(
        [1.0, -2.5],
        [0.3, 0.05],
        [Bounds::NON_NEGATIVE; 2],
        Score::Truncated,
    )
    .eligibility(&[1.0, 0.0]);
    assert!(e.iter().all(|x| x.is_finite()), "{e:?}");
}

#[test]
fn mean_is_clamped_into_its_bounds() {
    let mut p = GaussianPolicy::new(PolicyConfig::new([0.3, 0.3])).unwrap();
    p.set_mean([-1.0, 2.0]).unwrap();
    assert_eq!(p.mean(), &[0.0, 2.0]);
    assert!(p.set_mean([f64::NAN, 0.0]).is_err());
    assert_eq!(p.mean(), &[0.0, 2.0], "unchanged after an error");
}

#[test]
fn bad_policy_configs_name_the_field() {
    let base = PolicyConfig::new([0.3, 0.05]);
    let mut c = base.clone();
    c.sigma[1] = 0.0;
    assert_eq!(GaussianPolicy::new(c).unwrap_err().field(), "sigma[1]");
    let mut c = base.clone();
    c.action_bounds[0] = Bounds::new(1.0, 1.0);
    assert_eq!(
        GaussianPolicy::new(c).unwrap_err().field(),
        "action_bounds[0]"
    );
    let mut c = base.clone();
    c.mean_bounds[1] = Bounds::new(2.0, 1.0);
    assert_eq!(
        GaussianPolicy::new(c).unwrap_err().field(),
        "mean_bounds[1]"
    );
    let mut c = base.clone();
    c.initial_mean[0] = -0.1;
    assert_eq!(
        GaussianPolicy::new(c).unwrap_err().field(),
        "initial_mean[0]"
    );
    let mut c = base;
    c.max_redraws = 0;
    assert_eq!(GaussianPolicy::new(c).unwrap_err().field(), "max_redraws");
}
