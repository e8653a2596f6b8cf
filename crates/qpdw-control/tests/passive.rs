//! Test 3: with τ = 0 in the knee-locked variant the controller changes nothing: its step
//! records equal those of `biped_dynamics::Passive` bit for bit (its switching functions
//! are inactive constants, its torques exact zeros, so even the integrator's step-size
//! sequence must be the same).

use biped_dynamics::{Actuation, Passive, StepOutcome, Variant, WalkProgress, Walker};
use qpdw_control::{ControlVector, IntermittentController};

use super::common::{
    Bits, OMEGA0, THETA0, assert_same_bits, failure_bits, knee_locked, record_bits, tau,
};

/// The flattened outcomes of a knee-locked run of at most `n` steps, and the step count.
fn run_bits<A: Actuation>(mut act: A, n: usize) -> (Bits, usize) {
    let model = knee_locked();
    let mut run = WalkProgress::from_initial(&model, THETA0, OMEGA0).unwrap();
    let mut walker = Walker::new(model);
    let mut bits = Bits::new();
    for k in 0..n {
        match walker.step(&mut run, &mut act, &mut ()).unwrap() {
            StepOutcome::HeelStrike(r) => record_bits(&mut bits, &format!("step {k}: "), &r),
            StepOutcome::Failed(f) => {
                failure_bits(&mut bits, &format!("step {k}: "), &f);
                return (bits, k);
            }
        }
    }
    (bits, n)
}

#[test]
fn zero_tau_knee_locked_equals_passive_bit_for_bit() {
    let (passive, steps) = run_bits(Passive, 50);
    assert!(
        steps >= 2,
        "the passive knee-locked walker should walk a few steps"
    );
    let zero = IntermittentController::new(ControlVector::ZERO, Variant::KneeLocked);
    let (controlled, _) = run_bits(zero, 50);
    assert_same_bits(&passive, &controlled, "τ = 0 vs Passive");

    // Knee torques do not act in the knee-locked variant: a knee-only τ is passive too.
    let knees_only = IntermittentController::new(tau([0.0, 0.0, 1.3, 0.7]), Variant::KneeLocked);
    assert_same_bits(
        &passive,
        &run_bits(knees_only, 50).0,
        "knee-only τ vs Passive",
    );
    // A hip amplitude without duration is no pulse.
    let no_pulse = IntermittentController::new(tau([2.0, 0.0, 0.0, 0.0]), Variant::KneeLocked);
    assert_same_bits(
        &passive,
        &run_bits(no_pulse, 50).0,
        "zero-duration pulse vs Passive",
    );
}

/// The comparison above is sensitive: a tiny hip pulse does change the records.
#[test]
fn a_hip_pulse_changes_the_knee_locked_records() {
    let (passive, _) = run_bits(Passive, 3);
    let small = IntermittentController::new(tau([1e-6, 0.05, 0.0, 0.0]), Variant::KneeLocked);
    let (pulsed, _) = run_bits(small, 3);
    assert_ne!(passive, pulsed);
}
