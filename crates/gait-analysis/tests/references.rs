//! The validation ladder (issue 5, item 4): the model against the published walkers, with
//! the parameters in model §10 JSON (`gait_analysis::references`). Each test asserts the
//! comparison verdicts *as documented*: a reference that is met must pass at its published
//! tolerance, and one that is not met must fail it, with the documented cause checked.

use biped_dynamics::Variant;
use gait_analysis::references::{garcia1998, goswami1998, hsu_chen2007, mcgeer1990};
use gait_analysis::{ContinuationSettings, Stability, continuation};
use gait_analysis::{Control, analysis_options};

fn verdict(cs: &[gait_analysis::references::Comparison], quantity: &str) -> bool {
    cs.iter()
        .find(|c| c.quantity == quantity)
        .unwrap_or_else(|| panic!("no comparison {quantity}"))
        .pass
}

#[test]
fn garcia_simplest_walker_fixed_points_and_foot_mass_limit() {
    let cs = garcia1998::compare(garcia1998::FOOT_MASS).unwrap();
    for q in [
        "stable theta*",
        "stable theta_dot*",
        "unstable theta*",
        "unstable theta_dot*",
    ] {
        assert!(verdict(&cs, q), "{q}: {cs:#?}");
    }
    // How small is small enough: the error in θ* shrinks linearly with β (×10 per decade,
    // within a factor 2), from 1.5e-5 at β = 1e-4.
    let err = |beta: f64| {
        let fp = garcia1998::fixed_point(beta, true).unwrap();
        (garcia1998::from_section(&fp.x()).0 - garcia1998::STABLE_THETA.value).abs()
    };
    let (e4, e5, e6) = (err(1e-4), err(1e-5), err(1e-6));
    assert!(
        (5.0..20.0).contains(&(e4 / e5)) && (5.0..20.0).contains(&(e5 / e6)),
        "{e4:e} {e5:e} {e6:e}"
    );
    assert!(e6 < 5e-7);
    // The stable gait is stable, the other one unstable (one real multiplier ≈ 4).
    assert_eq!(
        garcia1998::fixed_point(1e-6, true).unwrap().stability,
        Stability::Stable
    );
    let un = garcia1998::fixed_point(1e-6, false).unwrap();
    assert_eq!(un.stability, Stability::Unstable);
    assert!(
        (un.spectral_radius - 4.0039).abs() < 1e-3,
        "{}",
        un.spectral_radius
    );
}

#[test]
fn garcia_published_eigenvalues_are_off_and_the_oracle_agrees_with_the_model() {
    let cs = garcia1998::compare(garcia1998::FOOT_MASS).unwrap();
    // Documented as not met (source).
    assert!(!verdict(&cs, "stable eigenvalue real part"));
    assert!(!verdict(&cs, "stable eigenvalue |imaginary part|"));
    // The independent β = 0 oracle reproduces Garcia's fixed point to 1e-9 ...
    let o = garcia1998::limit_oracle(garcia1998::SLOPE, 1e-3).unwrap();
    assert!(
        (o.theta - garcia1998::STABLE_THETA.value).abs() < 1e-9,
        "{o:?}"
    );
    assert!(
        (o.theta_dot - garcia1998::STABLE_THETA_DOT.value).abs() < 1e-9,
        "{o:?}"
    );
    // ... and its RK4 step does not matter at this level ...
    let o2 = garcia1998::limit_oracle(garcia1998::SLOPE, 5e-4).unwrap();
    assert!((o2.eigenvalue - o.eigenvalue).norm() < 1e-8);
    // ... but its eigenvalue is 1.1e-3 from the published one and within the model's
    // O(β) + Jacobian uncertainty (5e-5) of ours: the source is at fault.
    let published = nalgebra::Complex::new(garcia1998::EIGEN_RE.value, garcia1998::EIGEN_IM.value);
    assert!((o.eigenvalue - published).norm() > 1e-3);
    let ours = garcia1998::fixed_point(garcia1998::FOOT_MASS, true).unwrap();
    let pair = ours
        .multipliers
        .iter()
        .find(|m| m.im > 0.0)
        .unwrap()
        .complex();
    assert!(
        (pair - o.eigenvalue).norm() < 5e-5,
        "{pair} vs {}",
        o.eigenvalue
    );
    // The third multiplier of the 3-D section vanishes with β (the swing rate is slaved).
    assert!(ours.multipliers[2].modulus < 1e-4);
}

#[test]
fn goswami_compass_gait() {
    // The first period doubling from a short continuation bracketing it.
    let s = ContinuationSettings {
        max_period: 1,
        ..ContinuationSettings::slope(0.074, 0.079, 0.001)
    };
    let guess = goswami1998::fixed_point(0.074).unwrap().x();
    let r = continuation(
        &goswami1998::params(0.074),
        Variant::KneeLocked,
        Control::Passive,
        analysis_options(),
        &guess,
        &s,
    )
    .unwrap();
    let pd = r.period_doublings[0].parameter.to_degrees();
    let cs = goswami1998::compare(Some(pd)).unwrap();
    for c in &cs {
        assert!(c.pass, "{c:#?}");
    }
    assert_eq!(
        goswami1998::fixed_point(goswami1998::SLOPE)
            .unwrap()
            .stability,
        Stability::Stable
    );
}

#[test]
fn hsu_chen_kneed_walker_and_the_sources_euler_integration() {
    let fp = hsu_chen2007::fixed_point().unwrap();
    assert_eq!(fp.stability, Stability::Stable);
    let cs = hsu_chen2007::compare().unwrap();
    // Not met, as documented ...
    for c in &cs {
        assert!(!c.pass, "{c:#?}");
    }
    // ... because the source integrates by forward Euler with dt = 1e-3: this model with
    // that scheme lands within 1e-3 of every published fixed-point coordinate (the
    // emulation is not bit-identical to the source's scheme, e.g. in how it sub-steps to
    // the events, and its result moves by O(dt) = 1e-3 with such details) ...
    let (x_euler, eig_euler) = hsu_chen2007::euler_emulation(1e-3).unwrap();
    let published = hsu_chen2007::published();
    assert!((x_euler - published).abs().max() < 1e-3, "{x_euler:?}");
    // ... and as dt → 0 the emulation converges to this model's fixed point.
    let fine = hsu_chen2007::euler_emulation(1e-5).unwrap().0;
    assert!(
        (fine - fp.x()).abs().max() < 5e-4,
        "{fine:?} vs {:?}",
        fp.x()
    );
    // ... while the converged model is 1.1e-3 … 1.7e-2 away.
    assert!((fp.x() - published).abs().max() > 1e-2);
    // The Euler-emulated map's eigenvalues are still far from the published least-squares
    // estimate (spectral radius 0.63 against 0.41): that estimate is the outlier.
    let rho = eig_euler.iter().map(|c| c.norm()).fold(0.0, f64::max);
    assert!(rho > 0.55, "{eig_euler:?}");
}

#[test]
fn mcgeer_kneed_round_foot_walker() {
    let fp = mcgeer1990::fixed_point().unwrap();
    assert_eq!(fp.stability, Stability::Stable);
    // Same structure as McGeer's: a complex pair and (here one) small real multiplier.
    let pair = fp.multipliers.iter().find(|m| m.im > 0.0).unwrap();
    assert!((pair.modulus - 0.5231).abs() < 1e-3 && (pair.argument - 1.1225).abs() < 1e-3);
    let real = fp.multipliers.iter().find(|m| m.im == 0.0).unwrap();
    assert!(real.modulus < 0.1);
    assert!((fp.theta[0] - 0.7108).abs() < 1e-3);
    // Moduli not met (documented: the model's knee latch at heel strike, the shank offset).
    let cs = mcgeer1990::compare().unwrap();
    assert!(!cs.iter().any(|c| c.pass), "{cs:#?}");
}
