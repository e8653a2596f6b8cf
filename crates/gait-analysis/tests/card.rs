//! The model walker's gaits (issue 5, item 5).

use biped_dynamics::{ModelParams, Variant};
use gait_analysis::{AnalysisError, Stability};
use gait_analysis::{Control, StrideMap};
use gait_analysis::{JacobianSettings, jacobian, multipliers};
use gait_analysis::{closed_loop_fixed_point, passive_limit_cycle};
use qpdw_control::ControlVector;

/// Regression values of this model (not published numbers): θ*, ω* to 1e-5 (the Newton
/// solution is reproducible to 1e-10; 1e-5 leaves room for integrator changes that keep
/// the dynamics right), multipliers to 1e-4 (central differences reach ~1e-7).
#[test]
fn passive_knee_locked_limit_cycle_of_the_card_walker() {
    let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
    let gait = passive_limit_cycle(&model).unwrap();
    assert_eq!(gait.period, 1);
    assert_eq!(gait.stability, Stability::Stable);
    assert!((gait.theta[0] - 0.640513).abs() < 1e-5, "{:?}", gait.theta);
    assert!((gait.omega[0] - 1.309364).abs() < 1e-5, "{:?}", gait.omega);
    assert!((gait.step_durations[0] - 0.7694).abs() < 1e-3);
    let pair = gait.multipliers.iter().find(|m| m.im > 0.0).unwrap();
    assert!((pair.re + 0.1286).abs() < 1e-4 && (pair.im - 0.3059).abs() < 1e-4);
    assert!((gait.spectral_radius - 0.3318).abs() < 1e-4);
    assert!(gait.residual <= 1e-10);
}

#[test]
fn closed_loop_fixed_point_of_the_card_controller() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let tau = ControlVector::new(1.0, 0.2, 0.9, 0.5).unwrap();
    let gait = closed_loop_fixed_point(&model, tau).unwrap();
    assert_eq!(gait.stability, Stability::Stable);
    assert!(!gait.stumbles);
    assert!((gait.theta[0] - 0.660547).abs() < 1e-5, "{:?}", gait.theta);
    assert!((gait.omega[0] - 1.374256).abs() < 1e-5, "{:?}", gait.omega);
    // Three real multipliers, the largest −0.6466: the gait converges by alternating steps.
    let m = &gait.multipliers;
    assert!(m.iter().all(|l| l.im == 0.0), "{m:?}");
    assert!((m[0].re + 0.6466).abs() < 1e-4, "{m:?}");
    // The Jacobian error estimate (Richardson) is small against the multipliers.
    assert!(gait.jacobian_error.unwrap() < 1e-5);
    // The same Jacobian with a plain central difference at h/10 agrees to 1e-5.
    let map = StrideMap::new(model, Control::Intermittent(tau));
    let j = jacobian(
        &map,
        &gait.x(),
        1,
        &JacobianSettings {
            step: 1e-5,
            richardson: false,
        },
    )
    .unwrap();
    let m2 = multipliers(&j.matrix);
    assert!((m2[0].re - m[0].re).abs() < 1e-5);
}

#[test]
fn the_passive_knee_free_walker_has_no_gait_to_analyse() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    match closed_loop_fixed_point(&model, ControlVector::ZERO) {
        Err(AnalysisError::NoGait { .. }) => {}
        other => panic!("expected NoGait, got {other:?}"),
    }
}
