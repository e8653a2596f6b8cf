//! Test 8: the controller's phase machine driven directly through the `Actuation` trait
//! on crafted observations (no simulation): the switch specifications, which τ starts a
//! hip pulse, the switching functions and torques of the disturbance window, and that a
//! switch reported for an inactive phase changes nothing. Written to kill the mutants
//! of `intermittent.rs` that the simulated walks cannot tell apart (docs/reliability.md).

use std::collections::BTreeSet;

use biped_dynamics::integrate::{Direction, GuardSpec};
use biped_dynamics::{Actuation, Model, Observation, StepStart, Variant};
use qpdw_control::switch::{COUNT, FOOT_PASS, HIP_END, PUSH_END, PUSH_START, SWING_DOWN};
use qpdw_control::{
    DisturbanceSchedule, HipPhase, HipPush, IntermittentController, PushPhase, SwingPhase,
};

use super::common::{knee_free, tau};

/// Legs together, knees straight: swing lead exactly 0 (Flex stays on at the start).
const LEVEL: [f64; 4] = [0.0; 4];
/// Swing thigh swinging up.
const UP: [f64; 4] = [0.0, -0.5, 0.7, 0.7];

fn obs<'a>(model: &'a Model, t: f64, start: f64, qd: &'a [f64; 4]) -> Observation<'a> {
    Observation {
        model,
        t,
        step_start: start,
        q: &LEVEL,
        qd,
    }
}

fn start(index: usize, t: f64) -> StepStart {
    StepStart {
        index,
        t,
        stumble: false,
    }
}

/// Only the swing-down switch falls; only the two state-dependent switches are grazing.
#[test]
fn switch_specs() {
    let c = IntermittentController::new(tau([1.0, 0.2, 0.9, 0.5]), Variant::KneeFree);
    assert_eq!(c.num_switches(), COUNT);
    assert_eq!(COUNT, 5);
    let spec = |direction, grazing| GuardSpec { direction, grazing };
    assert_eq!(c.switch_spec(HIP_END), spec(Direction::Rising, false));
    assert_eq!(c.switch_spec(FOOT_PASS), spec(Direction::Rising, true));
    assert_eq!(c.switch_spec(SWING_DOWN), spec(Direction::Falling, true));
    assert_eq!(c.switch_spec(PUSH_START), spec(Direction::Rising, false));
    assert_eq!(c.switch_spec(PUSH_END), spec(Direction::Rising, false));
}

/// A hip pulse needs a positive duration and a nonzero amplitude.
#[test]
fn hip_pulse_needs_duration_and_amplitude() {
    let model = knee_free();
    let o = obs(&model, 1.0, 1.0, &UP);
    for (v, expected) in [
        ([1.0, 0.2, 0.9, 0.5], HipPhase::Pulse),
        ([1.0, 0.0, 0.9, 0.5], HipPhase::Off),
        ([0.0, 0.2, 0.9, 0.5], HipPhase::Off),
        ([0.0, 0.0, 0.9, 0.5], HipPhase::Off),
    ] {
        let mut c = IntermittentController::new(tau(v), Variant::KneeFree);
        c.begin_step(&start(0, 1.0), &o);
        assert_eq!(c.phases().0, expected, "τ = {v:?}");
        let mut f = [0.0; COUNT];
        c.switch_functions(&o, &mut f);
        let u = c.torques(&o);
        match expected {
            HipPhase::Pulse => assert_eq!((u.control.hip, f[HIP_END]), (1.0, -0.2)),
            // Inactive: no torque, and a constant that cannot rise through 0.
            HipPhase::Off => assert_eq!((u.control.hip, f[HIP_END]), (0.0, 1.0)),
        }
    }
}

/// The disturbance window: Waiting on a scheduled step with a positive delay, its
/// switching functions s − delay and s − delay − duration, the push torque only while
/// Active, and the recorded times.
#[test]
fn disturbance_window_phases() {
    let model = knee_free();
    let schedule = DisturbanceSchedule {
        steps: BTreeSet::from([2]),
        push: HipPush {
            amplitude: -0.75,
            delay: 0.4,
            duration: 0.25,
        },
    };
    let mut c = IntermittentController::new(tau([1.0, 0.2, 0.9, 0.5]), Variant::KneeFree)
        .with_disturbances(schedule.clone());
    assert_eq!(c.schedule(), &schedule);

    // An undisturbed step: Done, both push functions inactive.
    let o = obs(&model, 1.0, 1.0, &UP);
    c.begin_step(&start(1, 1.0), &o);
    assert_eq!(c.phases().2, PushPhase::Done);
    let mut f = [0.0; COUNT];
    c.switch_functions(&o, &mut f);
    assert_eq!((f[PUSH_START], f[PUSH_END]), (1.0, 1.0));

    // The disturbed step starting at t = 2: Waiting, start function s − 0.4.
    c.begin_step(&start(2, 2.0), &obs(&model, 2.0, 2.0, &UP));
    assert_eq!(c.phases().2, PushPhase::Waiting);
    let o = obs(&model, 2.1, 2.0, &UP);
    c.switch_functions(&o, &mut f);
    approx::assert_abs_diff_eq!(f[PUSH_START], 0.1 - 0.4, epsilon = 1e-12);
    assert_eq!(f[PUSH_END], 1.0);
    assert_eq!(c.torques(&o).disturbance.hip, 0.0);
    // A push-end report while Waiting is ignored.
    c.on_switch(PUSH_END, &o);
    assert_eq!(c.phases().2, PushPhase::Waiting);

    let o = obs(&model, 2.4, 2.0, &UP);
    c.on_switch(PUSH_START, &o);
    assert_eq!(c.phases().2, PushPhase::Active);
    assert_eq!(c.switch_times().push_start, Some(2.4));
    assert_eq!(c.torques(&o).disturbance.hip, -0.75);
    assert_eq!(c.torques(&o).control.hip, 1.0);
    let o = obs(&model, 2.5, 2.0, &UP);
    c.switch_functions(&o, &mut f);
    assert_eq!(f[PUSH_START], 1.0);
    approx::assert_abs_diff_eq!(f[PUSH_END], 0.5 - 0.4 - 0.25, epsilon = 1e-12);
    // A second push-start report while Active is ignored.
    c.on_switch(PUSH_START, &o);
    assert_eq!(c.switch_times().push_start, Some(2.4));

    let o = obs(&model, 2.65, 2.0, &UP);
    c.on_switch(PUSH_END, &o);
    assert_eq!(c.phases().2, PushPhase::Done);
    assert_eq!(c.switch_times().push_end, Some(2.65));
    assert_eq!(c.torques(&o).disturbance.hip, 0.0);
    c.on_switch(PUSH_END, &obs(&model, 2.7, 2.0, &UP));
    assert_eq!(c.switch_times().push_end, Some(2.65));
}

/// A switch reported for a phase that is not active changes neither phase nor times;
/// the active ones move Pulse → Off, Flex → Coast → Extend.
#[test]
fn switches_of_inactive_phases_are_ignored() {
    let model = knee_free();
    let mut c = IntermittentController::new(tau([1.0, 0.2, 0.9, 0.5]), Variant::KneeFree);
    let o = obs(&model, 0.0, 0.0, &UP);
    c.begin_step(&start(0, 0.0), &o);
    assert_eq!(
        c.phases(),
        (HipPhase::Pulse, SwingPhase::Flex, PushPhase::Done)
    );
    let before = (c.phases(), c.switch_times());
    // Swing down while in Flex, push switches on an undisturbed step: nothing happens.
    for i in [SWING_DOWN, PUSH_START, PUSH_END] {
        c.on_switch(i, &obs(&model, 0.05, 0.0, &UP));
        assert_eq!((c.phases(), c.switch_times()), before, "switch {i}");
    }

    c.on_switch(HIP_END, &obs(&model, 0.2, 0.0, &UP));
    assert_eq!(c.phases().0, HipPhase::Off);
    assert_eq!(c.switch_times().hip_end, Some(0.2));
    c.on_switch(HIP_END, &obs(&model, 0.3, 0.0, &UP));
    assert_eq!(c.switch_times().hip_end, Some(0.2));

    // The foot passes with the thigh still swinging up: Coast.
    c.on_switch(FOOT_PASS, &obs(&model, 0.3, 0.0, &UP));
    assert_eq!(c.phases().1, SwingPhase::Coast);
    assert_eq!(c.switch_times().flex_end, Some(0.3));
    assert_eq!(c.switch_times().extend_start, None);
    c.on_switch(FOOT_PASS, &obs(&model, 0.35, 0.0, &UP));
    assert_eq!(c.switch_times().flex_end, Some(0.3));

    c.on_switch(SWING_DOWN, &obs(&model, 0.4, 0.0, &UP));
    assert_eq!(c.phases().1, SwingPhase::Extend);
    assert_eq!(c.switch_times().extend_start, Some(0.4));
    c.on_switch(SWING_DOWN, &obs(&model, 0.45, 0.0, &UP));
    c.on_switch(FOOT_PASS, &obs(&model, 0.45, 0.0, &UP));
    assert_eq!(c.phases().1, SwingPhase::Extend);
    assert_eq!(c.switch_times().extend_start, Some(0.4));
    assert_eq!(c.switch_times().flex_end, Some(0.3));
}

/// `set_tau` takes effect on the next step; `tau` reports it.
#[test]
fn set_tau_applies_from_the_next_step() {
    let model = knee_free();
    let mut c = IntermittentController::new(tau([1.0, 0.2, 0.9, 0.5]), Variant::KneeFree);
    let next = tau([2.0, 0.3, 0.4, 0.6]);
    c.set_tau(next);
    assert_eq!(c.tau(), next);
    let o = obs(&model, 0.0, 0.0, &UP);
    c.begin_step(&start(0, 0.0), &o);
    let u = c.torques(&o);
    assert_eq!((u.control.hip, u.control.swing_knee), (2.0, 0.4));
}
