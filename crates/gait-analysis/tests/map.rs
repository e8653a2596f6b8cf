//! The section is complete and the map is a pure function.

use biped_dynamics::{ModelParams, StepOutcome, Variant, WalkProgress};
use gait_analysis::{Control, StrideMap};

use gait_analysis::{AnalysisError, NewtonSettings, find_fixed_point};
use nalgebra::Vector3;

const TAU: [f64; 4] = [1.0, 0.2, 0.9, 0.5];

fn maps() -> Vec<StrideMap> {
    vec![
        StrideMap::new(
            ModelParams::default().check(Variant::KneeLocked).unwrap(),
            Control::Passive,
        ),
        StrideMap::new(
            ModelParams::default().check(Variant::KneeFree).unwrap(),
            Control::intermittent(TAU).unwrap(),
        ),
    ]
}

/// Completeness of the 3-coordinate section: walking continuously (the full hybrid state
/// carried from step to step, time and rolling origin included) and mapping the encoded
/// post-impact state through P give the same next section state. Knee-locked, the tolerance
/// 1e-8 is the reproducibility of one step with the analysis tolerances (rtol 1e-11) after
/// the rounding-level changes decode makes (t = 0, x = 0, exact mirror posture), amplified
/// by the integrator's adaptive step sequence. Knee-free, decode puts the swing sole on the
/// ground (c = 0, a valid full-state start of model §5), while after a touchdown the
/// simulator's new swing sole is at c = −δ (the δ drop of model §4): a posture offset of
/// δ/(L sin(θ/2)) ≈ 6e-9 rad, which one step amplifies to ~1.3e-8; 5e-8 bounds it.
#[test]
fn minimal_section_state_is_complete_for_both_variants() {
    for map in maps() {
        let model = map.model().clone();
        let mut run = WalkProgress::from_initial(&model, std::f64::consts::FRAC_PI_6, 1.1).unwrap();
        let mut walker = map.walker();
        let mut act = map.actuation();
        let mut prev = gait_analysis::encode(&model, &run.state).unwrap();
        for n in 0..12 {
            let StepOutcome::HeelStrike(r) =
                map.step_run(&mut walker, &mut run, act.as_mut()).unwrap()
            else {
                panic!("{:?} fell at step {n}", model.variant());
            };
            // Knee-free: both knees at their extension stops after every heel strike,
            // rigid (equal thigh and shank rates) and both feet on the ground.
            assert!(r.state.knees.stance.is_locked() && r.state.knees.swing.is_locked());
            assert!((r.state.qd[0] - r.state.qd[1]).abs() < 1e-12);
            assert!((r.state.qd[3] - r.state.qd[2]).abs() < 1e-12);
            let x = gait_analysis::encode(&model, &r.state).unwrap();
            let mapped = map.apply(&prev).unwrap().x;
            let err = (mapped - x).abs().max();
            let tol = match model.variant() {
                Variant::KneeLocked => 1e-8,
                Variant::KneeFree => 5e-8,
            };
            assert!(
                err < tol,
                "{:?} step {n}: |P(x_n) - x_n+1| = {err:e}",
                model.variant()
            );
            prev = x;
        }
    }
}

#[test]
fn map_is_bitwise_reproducible() {
    for map in maps() {
        let x = Vector3::new(0.6, -1.3, -0.9);
        let a = map.apply(&x).unwrap().x;
        let b = map.apply(&x).unwrap().x;
        let c = map.clone().apply(&x).unwrap().x;
        for i in 0..3 {
            assert_eq!(a[i].to_bits(), b[i].to_bits());
            assert_eq!(a[i].to_bits(), c[i].to_bits());
        }
    }
}

#[test]
fn failures_and_non_convergence_are_typed_errors() {
    let map = &maps()[0];
    // Far too slow to get over the stance foot: the walker falls back.
    let slow = Vector3::new(0.6, -0.05, -0.05);
    match map.apply(&slow) {
        Err(AnalysisError::StepFailed { steps: 0, .. }) => {}
        other => panic!("expected StepFailed, got {other:?}"),
    }
    assert!(matches!(
        find_fixed_point(map, &slow, 1, &NewtonSettings::default()),
        Err(AnalysisError::StepFailed { .. })
    ));
    // One iteration from a rough guess cannot reach 1e-10.
    let settings = NewtonSettings {
        max_iterations: 1,
        ..NewtonSettings::default()
    };
    match find_fixed_point(map, &Vector3::new(0.6, -1.25, -0.85), 1, &settings) {
        Err(AnalysisError::NoConvergence {
            period: 1,
            iterations: 1,
            residual,
            ..
        }) => assert!(residual > 1e-10),
        other => panic!("expected NoConvergence, got {other:?}"),
    }
    assert!(matches!(
        find_fixed_point(map, &slow, 0, &NewtonSettings::default()),
        Err(AnalysisError::InvalidSetting {
            field: "period",
            ..
        })
    ));
}

/// The Jacobian's accuracy as documented in `gait_analysis::fixed_point`: on Goswami's
/// compass gait the plain central difference at h = 1e-4 is off by its h² truncation
/// (measured 2.1e-6), h = 3e-6 sits at the noise floor (~1e-9), and the Richardson
/// combination at h = 1e-4 agrees with it to better than 1e-8.
#[test]
fn jacobian_accuracy_matches_the_documented_plateau() {
    use gait_analysis::references::goswami1998;
    use gait_analysis::{JacobianSettings, jacobian};
    let fp = goswami1998::fixed_point(goswami1998::SLOPE).unwrap();
    let map = StrideMap::new(
        goswami1998::params(goswami1998::SLOPE)
            .check(Variant::KneeLocked)
            .unwrap(),
        Control::Passive,
    );
    let x = fp.x();
    let j = |step, richardson| {
        jacobian(&map, &x, 1, &JacobianSettings { step, richardson })
            .unwrap()
            .matrix
    };
    let fine = j(3e-6, false);
    let coarse = j(1e-4, false);
    let rich = j(1e-4, true);
    let trunc = (coarse - fine).abs().max();
    assert!(
        (5e-7..1e-5).contains(&trunc),
        "truncation at h = 1e-4: {trunc:e}"
    );
    assert!(
        (rich - fine).abs().max() < 1e-8,
        "{:e}",
        (rich - fine).abs().max()
    );
    // The fixed point's own (Richardson) Jacobian is that matrix.
    assert!((fp.jacobian_matrix() - rich).abs().max() < 1e-12);
    // And its error estimate is conservative.
    assert!(fp.jacobian_error.unwrap() >= (rich - fine).abs().max());
}
