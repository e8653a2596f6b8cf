//! Where the simulator's guards fire (model §4): a fall at the fall height, a scuff at
//! c₀ − δ, the knee stops at κ_min and κ_max (also with a knee offset), and a stance
//! knee that unlocks when its stop torque falls through zero. Each is checked on the
//! state at the event, to the event accuracy |g| ≤ 1e-12. Written to kill mutants of
//! `sim/` (docs/reliability.md, mutation testing).

use biped_dynamics::integrate::DenseStep;
use biped_dynamics::{
    Actuation, ActuatorTorques, Failure, FullState, JointTorques, KneeState, Leg, Locks, Model,
    ModelParams, Observation, Passive, STATE_DIM, SimEvent, SimObserver, SimOptions, StepOutcome,
    StepStart, Variant, WalkProgress, Walker,
};
use std::f64::consts::FRAC_PI_6;

/// Records every event with the state at its instant (the end of the last dense step,
/// which ends at the event).
#[derive(Default)]
struct AtEvents {
    end: Option<(f64, [f64; STATE_DIM])>,
    events: Vec<(SimEvent, [f64; STATE_DIM])>,
}

impl SimObserver for AtEvents {
    fn wants_dense(&self) -> bool {
        true
    }
    fn on_dense(&mut self, _model: &Model, dense: &DenseStep<STATE_DIM>, _roll_origin: f64) {
        self.end = Some((dense.t_end(), dense.eval(dense.t_end())));
    }
    fn on_event(&mut self, event: &SimEvent) {
        // Events at the start (before any integration) are not located by a guard.
        let Some((t_end, y)) = self.end else { return };
        let t = match *event {
            SimEvent::KneeLock { t, .. }
            | SimEvent::KneeUnlock { t, .. }
            | SimEvent::Failed { t, .. } => t,
            _ => return,
        };
        // Only events located by a guard inside the integration (not at its start).
        if t == t_end && t > 0.0 {
            self.events.push((*event, y));
        }
    }
}

fn q_of(y: &[f64; STATE_DIM]) -> [f64; 4] {
    [y[0], y[1], y[2], y[3]]
}

fn qd_of(y: &[f64; STATE_DIM]) -> [f64; 4] {
    [y[4], y[5], y[6], y[7]]
}

/// Knee angle (thigh minus shank) of a leg.
fn knee(q: &[f64; 4], leg: Leg) -> f64 {
    match leg {
        Leg::Stance => q[1] - q[0],
        Leg::Swing => q[2] - q[3],
    }
}

/// Constant joint torques.
struct Constant(JointTorques);

impl Actuation for Constant {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques {
            control: self.0,
            disturbance: JointTorques::ZERO,
        }
    }
}

/// The compass gait from rest cannot step (model §5: ω = 0) and falls back: the fall is
/// located where the hip is at the fall fraction of the leg length.
#[test]
fn fall_is_located_at_the_fall_height() {
    let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 0.0).unwrap();
    let mut obs = AtEvents::default();
    let out = Walker::new(model.clone())
        .step(&mut run, &mut Passive, &mut obs)
        .unwrap();
    let StepOutcome::Failed(f) = out else {
        panic!("{out:?}")
    };
    assert_eq!(f.failure, Failure::Fall);
    assert!(f.t > 0.0);
    let level = SimOptions::default().fall_fraction * model.leg_length();
    let h = model.hip_height(&f.state.q);
    assert!((h - level).abs() <= 1e-12, "hip at {h}, fall level {level}");
}

/// The passive knee walker from (π/6, 0.2): its swing foot never rises through h_arm and
/// comes back through c₀ − δ (c₀ = min(0, c at the start)), where the scuff is located.
#[test]
fn scuff_is_located_at_the_scuff_level() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let delta = SimOptions::default().contact_tolerance;
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 0.2).unwrap();
    let c0 = model.swing_clearance(&run.state.q).min(0.0);
    let out = Walker::new(model.clone())
        .step(&mut run, &mut Passive, &mut ())
        .unwrap();
    let StepOutcome::Failed(f) = out else {
        panic!("{out:?}")
    };
    assert_eq!(f.failure, Failure::Scuff);
    let c = model.swing_clearance(&f.state.q);
    assert!((c - (c0 - delta)).abs() <= 1e-12, "scuff at c = {c:e}");
}

/// A knee model with an extension stop off zero (κ_min = −0.1, a slight hyperextension).
fn offset_knee_model() -> Model {
    let mut p = ModelParams::default();
    p.knee.min = -0.1;
    p.check(Variant::KneeFree).unwrap()
}

/// The swing knee, started free at 0.5 rad, locks at the stop it moves to, at that
/// stop's angle: flexing fast it reaches κ_max, driven into extension it reaches κ_min
/// (with a knee offset, so that the level is not zero).
#[test]
fn knee_stops_are_located_at_their_angles() {
    let extend = JointTorques {
        hip: 0.0,
        stance_knee: -1.0,
        swing_knee: -5.0,
    };
    for (model, rates, torques, stop) in [
        (
            ModelParams::default().check(Variant::KneeFree).unwrap(),
            [-1.2, -1.2, 1.0, -4.0],
            JointTorques::ZERO,
            KneeState::AtFlexionStop,
        ),
        (
            offset_knee_model(),
            [-1.2, -1.2, 1.0, 0.5],
            extend,
            KneeState::AtExtensionStop,
        ),
    ] {
        let k = model.params().knee;
        // Stance knee at its extension stop, swing knee bent at 0.5 with the sole up
        // (swing thigh ahead, for the extension).
        let thigh = if stop == KneeState::AtFlexionStop {
            -0.1
        } else {
            0.4
        };
        let full = FullState {
            angles: [0.25, 0.25 - k.min, thigh, thigh - 0.5],
            rates,
        };
        let mut run = WalkProgress::from_full_state(&model, &full).unwrap();
        assert_eq!(run.state.knees.swing, KneeState::Free);
        let mut obs = AtEvents::default();
        Walker::new(model.clone())
            .step(&mut run, &mut Constant(torques), &mut obs)
            .unwrap();
        let (_, y) = obs
            .events
            .iter()
            .find(|(e, _)| {
                matches!(e, SimEvent::KneeLock { leg: Leg::Swing, stop: s, .. } if *s == stop)
            })
            .unwrap_or_else(|| panic!("no swing-knee lock at {stop:?}: {:?}", obs.events));
        let angle = knee(&q_of(y), Leg::Swing);
        let expected = match stop {
            KneeState::AtFlexionStop => k.max,
            _ => k.min,
        };
        // Located to |g| ≤ 1e-12 on the integrator's state; the dense output read here
        // agrees with that state to the integrator's accuracy (1e-10 allowed).
        assert!(
            (angle - expected).abs() <= 1e-10,
            "{stop:?}: knee at {angle}, stop {expected}"
        );
    }
}

/// Joint torques ramping up: the stance knee is first pressed into its extension stop,
/// then flexed more and more until the stop would have to pull; the swing knee is held
/// in its extension stop.
struct StanceKneeRamp;

impl StanceKneeRamp {
    fn torques_at(t: f64) -> JointTorques {
        JointTorques {
            hip: 0.0,
            stance_knee: -2.0 + 400.0 * t,
            swing_knee: -5.0,
        }
    }
}

impl Actuation for StanceKneeRamp {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques {
            control: Self::torques_at(obs.t),
            disturbance: JointTorques::ZERO,
        }
    }
}

/// The stance knee (unilateral stop, the model's default) unlocks where its stop torque
/// falls through zero, and not where the swing knee's does.
#[test]
fn stance_knee_unlocks_at_zero_stop_torque() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let mut obs = AtEvents::default();
    Walker::new(model.clone())
        .step(&mut run, &mut StanceKneeRamp, &mut obs)
        .unwrap();
    let (event, y) = obs
        .events
        .iter()
        .find(|(e, _)| matches!(e, SimEvent::KneeUnlock { .. }))
        .unwrap_or_else(|| panic!("no knee unlock: {:?}", obs.events));
    let SimEvent::KneeUnlock { t, leg } = *event else {
        unreachable!()
    };
    assert_eq!(leg, Leg::Stance);
    // The stop torques just before the unlock, both knees held.
    let acc = model
        .accelerations(
            &q_of(y),
            &qd_of(y),
            &StanceKneeRamp::torques_at(t),
            Locks::BOTH,
        )
        .unwrap();
    assert!(
        acc.stance_stop_torque.abs() <= 1e-9,
        "stance stop torque {} at the unlock (t = {t})",
        acc.stance_stop_torque
    );
    assert!(acc.swing_stop_torque.abs() > 0.1, "{acc:?}");
    // Constant torques with the same swing-knee hold never unlock the stance knee.
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let mut obs = AtEvents::default();
    let mut hold = Constant(StanceKneeRamp::torques_at(0.0));
    Walker::new(model)
        .step(&mut run, &mut hold, &mut obs)
        .unwrap();
    assert!(
        !obs.events.iter().any(|(e, _)| matches!(
            e,
            SimEvent::KneeUnlock {
                leg: Leg::Stance,
                ..
            }
        )),
        "{:?}",
        obs.events
    );
}

/// Splayed legs (hip below the fall height from the start): a fall at once, at the
/// start, before any integration.
#[test]
fn a_start_below_the_fall_height_is_a_fall_at_once() {
    let level = SimOptions::default().fall_fraction;
    for variant in [Variant::KneeFree, Variant::KneeLocked] {
        let model = ModelParams::default().check(variant).unwrap();
        // Straight legs at ±θ/2, wide apart.
        let mut run = WalkProgress::from_initial(&model, 2.0, 0.5).unwrap();
        assert!(model.hip_height(&run.state.q) < level * model.leg_length());
        let out = Walker::new(model)
            .step(&mut run, &mut Passive, &mut ())
            .unwrap();
        let StepOutcome::Failed(f) = out else {
            panic!("{out:?}")
        };
        assert_eq!((f.failure, f.t), (Failure::Fall, 0.0), "{variant:?}");
    }
}

/// The stance foot's normal force at the (π/6, ω) start, with the knees held as the
/// walker holds them (both straight and locked) and with both knees free.
fn start_normal_forces(model: &Model, omega: f64) -> (f64, f64) {
    let run = WalkProgress::from_initial(model, FRAC_PI_6, omega).unwrap();
    let (q, qd) = (run.state.q, run.state.qd);
    let n = |locks| {
        model
            .accelerations(&q, &qd, &JointTorques::ZERO, locks)
            .unwrap()
            .normal_force
    };
    (n(Locks::BOTH), n(Locks::NONE))
}

/// The ω at which a normal force of `start_normal_forces` changes sign, by bisection.
fn lift_off_rate(model: &Model, locked: bool) -> f64 {
    let n = |w: f64| {
        let (both, none) = start_normal_forces(model, w);
        if locked { both } else { none }
    };
    let (mut lo, mut hi) = (0.0, 50.0);
    assert!(n(lo) > 0.0 && n(hi) < 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if n(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    lo
}

/// A start spinning so fast that the stance foot would have to be pulled down is a
/// `StanceLiftOff` at once, decided with the knees held as the walker holds them: for
/// rates between the lift-off rate with locked knees and the one with free knees, and
/// either side of them.
#[test]
fn a_start_that_would_pull_the_foot_is_a_lift_off_at_once() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let (w_locked, w_free) = (lift_off_rate(&model, true), lift_off_rate(&model, false));
    assert!((w_locked - w_free).abs() > 1e-3, "{w_locked} vs {w_free}");
    let between = 0.5 * (w_locked + w_free);
    for omega in [
        0.5 * w_locked.min(w_free),
        between,
        1.2 * w_locked.max(w_free),
    ] {
        let (both, _) = start_normal_forces(&model, omega);
        let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, omega).unwrap();
        let out = Walker::new(model.clone())
            .step(&mut run, &mut Passive, &mut ())
            .unwrap();
        let at_once = matches!(out, StepOutcome::Failed(f)
            if f.failure == Failure::StanceLiftOff && f.t == 0.0);
        assert_eq!(at_once, both < 0.0, "ω = {omega}: {out:?}");
    }
}

/// A start with the swing sole above h_arm is armed from the start: the foot's first
/// descent through δ is a heel strike, with no arming event and no scuff; the same
/// posture with the sole below h_arm (a higher h_arm) starts unarmed and scuffs.
#[test]
fn a_raised_swing_foot_is_armed_from_the_start() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let full = FullState {
        angles: [0.25, 0.25, -0.1, -0.6],
        rates: [-1.2, -1.2, 1.0, 0.5],
    };
    let c = model.swing_clearance(
        &WalkProgress::from_full_state(&model, &full)
            .unwrap()
            .state
            .q,
    );
    let default_arming = SimOptions::default().arming_height;
    assert!(c > default_arming, "c = {c}");
    for (arming_height, armed) in [(default_arming, true), (2.0 * c, false)] {
        let options = SimOptions {
            arming_height,
            ..SimOptions::default()
        };
        let mut run = WalkProgress::from_full_state(&model, &full).unwrap();
        let mut events = Vec::new();
        struct Events<'a>(&'a mut Vec<SimEvent>);
        impl SimObserver for Events<'_> {
            fn on_event(&mut self, e: &SimEvent) {
                self.0.push(*e);
            }
        }
        let out = Walker::with_options(model.clone(), options)
            .unwrap()
            .step(&mut run, &mut Passive, &mut Events(&mut events))
            .unwrap();
        let arm_events = events
            .iter()
            .filter(|e| matches!(e, SimEvent::Armed { .. }))
            .count();
        // A touchdown (a heel strike, or a `NoLiftOff` at it) needs the foot armed;
        // unarmed, it first rises through h_arm, or it scuffs.
        let touchdown = events
            .iter()
            .position(|e| matches!(e, SimEvent::HeelStrike { .. }));
        let first_arm = events
            .iter()
            .position(|e| matches!(e, SimEvent::Armed { .. }));
        if armed {
            assert!(touchdown.is_some() && arm_events == 0, "{events:?}");
        } else if let Some(k) = touchdown {
            assert!(first_arm.is_some_and(|a| a < k), "{events:?}");
        } else {
            assert!(
                matches!(out, StepOutcome::Failed(f) if f.failure == Failure::Scuff),
                "{out:?}"
            );
        }
    }
}

/// A heel strike is a stumble exactly when the swing foot lands at most the stumble
/// threshold ahead of the stance foot (model §4), read on the pre-impact posture; the
/// record counts the steps and their durations.
#[test]
fn stumble_flag_follows_the_swing_lead() {
    let threshold = SimOptions::default().stumble_threshold;
    let mut flags = Vec::new();
    for variant in [Variant::KneeFree, Variant::KneeLocked] {
        let model = ModelParams::default().check(variant).unwrap();
        for (theta, omega) in [(FRAC_PI_6, 1.0), (0.4, 0.8)] {
            let mut run = WalkProgress::from_initial(&model, theta, omega).unwrap();
            let mut walker = Walker::new(model.clone());
            for n in 1..=3 {
                let start = run.state.t;
                let out = walker.step(&mut run, &mut Passive, &mut ()).unwrap();
                let StepOutcome::HeelStrike(rec) = out else {
                    break;
                };
                // Step bookkeeping: the n-th heel strike ends step n, which lasted from
                // the previous one.
                assert_eq!((rec.index, run.step_index), (n, n));
                assert_eq!(rec.duration, rec.t - start);
                // The legs swap at the impact: the old posture is the new one reversed.
                let q = rec.state.q;
                let lead = model.swing_lead(&[q[3], q[2], q[1], q[0]]);
                assert_eq!(rec.stumble, lead <= threshold, "lead {lead}");
                assert_eq!(rec.stumble, run.started_by_stumble);
                flags.push(rec.stumble);
            }
        }
    }
    assert!(flags.contains(&false), "{flags:?}");
}

/// A touchdown whose impact would drive the old stance foot into the ground is
/// `NoLiftOff`, one that lifts it is a heel strike: the simulator's verdict agrees with
/// the impact map evaluated here on the pre-impact state. The raised swing foot of
/// `a_raised_swing_foot_is_armed_from_the_start` comes down behind and fails; the
/// walker from (π/6, 1 rad/s) steps.
#[test]
fn no_lift_off_follows_the_impact_map() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let tolerance = SimOptions::default().lift_off_tolerance;
    let raised = FullState {
        angles: [0.25, 0.25, -0.1, -0.6],
        rates: [-1.2, -1.2, 1.0, 0.5],
    };
    let starts = [
        WalkProgress::from_full_state(&model, &raised).unwrap(),
        WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap(),
    ];
    let mut verdicts = Vec::new();
    for mut run in starts {
        let out = Walker::new(model.clone())
            .step(&mut run, &mut Passive, &mut ())
            .unwrap();
        // A failure keeps the pre-impact state; a record holds the post-impact one.
        match out {
            StepOutcome::Failed(f) => {
                assert_eq!(f.failure, Failure::NoLiftOff, "{f:?}");
                let s = f.state;
                let imp = model.heel_strike(&s.q, &s.qd, s.knees.locks()).unwrap();
                assert!(imp.old_contact_vertical_velocity < -tolerance, "{imp:?}");
                verdicts.push(false);
            }
            StepOutcome::HeelStrike(rec) => {
                // After the impact the old stance foot (now the swing foot) lifts.
                let s = rec.state;
                assert!(model.swing_contact_velocity(&s.q, &s.qd)[1] >= -tolerance);
                verdicts.push(true);
            }
        }
    }
    assert_eq!(verdicts, [false, true]);
}
