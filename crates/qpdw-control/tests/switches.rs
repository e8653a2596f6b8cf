//! Test 1: every phase switch happens exactly at its defining condition (model §7).
//!
//! The state at a switch is the one the simulator hands to `Actuation::on_switch` (and
//! restarts the integration from), captured by [`Spy`]; the dense output of every
//! accepted step is sampled too, to check that no earlier crossing was skipped.

use std::collections::BTreeSet;

use biped_dynamics::{
    Actuation, Model, Observation, SimEvent, StepOutcome, StepStart, Variant, WalkProgress, Walker,
    WalkerState,
};
use qpdw_control::switch::{FOOT_PASS, HIP_END, PUSH_END, PUSH_START, SWING_DOWN};
use qpdw_control::{
    ControlVector, DisturbanceSchedule, HipPhase, HipPush, IntermittentController, PushPhase,
    SwingPhase, SwitchTimes,
};

use super::common::{
    EventLog, OMEGA0, Spy, SwitchSeen, THETA0, knee_free, knee_locked, tau, walking_tau,
};

/// One simulated step with everything the tests look at.
struct Trace {
    start: StepStart,
    before: WalkerState,
    outcome: StepOutcome,
    switches: SwitchTimes,
    seen: Vec<SwitchSeen>,
    log: EventLog,
}

impl Trace {
    fn t_end(&self) -> f64 {
        match &self.outcome {
            StepOutcome::HeelStrike(r) => r.t,
            StepOutcome::Failed(f) => f.t,
        }
    }
    fn seen(&self, index: usize) -> Vec<SwitchSeen> {
        self.seen
            .iter()
            .copied()
            .filter(|s| s.index == index)
            .collect()
    }
}

/// Runs `n` steps (or to a failure) of the knee-free walker from (θˢ, ωˢ).
fn trace(ctrl: IntermittentController, model: Model, n: usize, dense: bool) -> Vec<Trace> {
    let mut run = WalkProgress::from_initial(&model, THETA0, OMEGA0).unwrap();
    let mut walker = Walker::new(model);
    let mut spy = Spy::new(ctrl);
    let mut out = Vec::new();
    for _ in 0..n {
        let before = run.state;
        let mut log = EventLog {
            dense,
            ..EventLog::default()
        };
        let outcome = walker.step(&mut run, &mut spy, &mut log).unwrap();
        let failed = matches!(outcome, StepOutcome::Failed(_));
        out.push(Trace {
            start: *spy.starts.last().unwrap(),
            before,
            outcome,
            switches: spy.inner.switch_times(),
            seen: std::mem::take(&mut spy.seen),
            log,
        });
        if failed {
            break;
        }
    }
    out
}

fn controller(t: ControlVector) -> IntermittentController {
    IntermittentController::new(t, Variant::KneeFree)
}

/// Control vectors that between them produce every kind of switch, stumbles included
/// (found by exploration under model revision 4: (1.5, 0.3, 2, 0) stumbles at the pass on
/// its 2nd step; (0.4, 0.1, 1, 0), (0, 0.1, 2, 0) and (1.5, 0.1, 1, 0) at the pass, on
/// their 3rd, 3rd and 4th; at least two of these leave the new swing foot a hair ahead).
fn varied_taus() -> Vec<ControlVector> {
    vec![
        tau([0.4, 0.1, 1.0, 0.0]),
        tau([0.0, 0.1, 2.0, 0.0]),
        tau([1.5, 0.1, 1.0, 0.0]),
        walking_tau(),
        tau([0.4, 0.3, 2.0, 0.0]),
        tau([1.5, 0.1, 2.0, 2.0]),
        tau([0.0, 0.0, 1.0, 0.0]),
        tau([1.5, 0.3, 2.0, 0.0]),
        tau([1.5, 0.3, 0.0, 2.0]),
        ControlVector::ZERO,
    ]
}

/// Foot pass at x(C_sw) = x(C_st), swing-down at φ̇_thigh,sw = 0, hip pulse end at
/// t_n + τ_HipDur, and the controller's recorded switch times are those instants.
#[test]
fn switches_happen_exactly_at_their_conditions() {
    let model = knee_free();
    let (mut n_pass, mut n_down, mut n_hip) = (0, 0, 0);
    for t in varied_taus() {
        for (k, tr) in trace(controller(t), model.clone(), 8, true)
            .iter()
            .enumerate()
        {
            let ctx = format!("τ = {:?}, step {k}", t.to_array());
            let t_n = tr.start.t;
            assert_eq!(tr.switches.start, t_n, "{ctx}");
            assert_eq!(tr.before.t, t_n, "{ctx}");
            // The simulator's Switch events are exactly the switches the law saw.
            let events: Vec<(f64, usize)> = tr
                .log
                .events
                .iter()
                .filter_map(|e| match *e {
                    SimEvent::Switch { t, index } => Some((t, index)),
                    _ => None,
                })
                .collect();
            let seen: Vec<(f64, usize)> = tr.seen.iter().map(|s| (s.t, s.index)).collect();
            assert_eq!(events, seen, "{ctx}");
            for s in &tr.seen {
                assert_eq!(s.step_start, t_n, "{ctx}");
                assert!(
                    s.t > t_n && s.t <= tr.t_end(),
                    "{ctx}: switch outside the step"
                );
            }
            // Each switching function fires at most once per step (an inactive one is a
            // constant: no spurious switches).
            for i in [HIP_END, FOOT_PASS, SWING_DOWN, PUSH_START, PUSH_END] {
                assert!(tr.seen(i).len() <= 1, "{ctx}: switch {i} fired twice");
            }
            assert!(tr.seen(PUSH_START).is_empty() && tr.seen(PUSH_END).is_empty());

            // Hip pulse end: exactly t_n + τ_HipDur (Brent's time tolerance is
            // 4ε·max(1, |t|) ≈ 1e-14 s here; 1e-12 s leaves a margin for the nudge onto
            // the far side).
            match tr.seen(HIP_END).first() {
                Some(s) => {
                    n_hip += 1;
                    assert!(
                        (s.t - (t_n + t.hip_duration)).abs() < 1e-12,
                        "{ctx}: hip pulse ended at t_n + {} s, τ_HipDur = {}",
                        s.t - t_n,
                        t.hip_duration
                    );
                    assert_eq!(s.hip, HipPhase::Off, "{ctx}");
                    assert_eq!(tr.switches.hip_end, Some(s.t), "{ctx}");
                }
                None => {
                    assert_eq!(tr.switches.hip_end, None, "{ctx}");
                    // No pulse, or a step shorter than the pulse.
                    assert!(
                        t.hip_amplitude == 0.0
                            || t.hip_duration == 0.0
                            || tr.t_end() - t_n <= t.hip_duration + 1e-12,
                        "{ctx}: the hip pulse never ended"
                    );
                }
            }

            // Foot pass: x(C_sw) − x(C_st) = 0 at the switch, on the far side (≥ 0);
            // before it (in Flex) the swing foot is behind at every dense sample.
            // Tolerance 1e-10 m: the crossing is located on the 7th-order dense output
            // and the state is then recomputed by a real DOP853 step (and nudged onto the
            // far side), so the residual is the interpolant's error, not Brent's time
            // tolerance (~1e-14 s · 1 m/s). Observed worst: 9e-12 m.
            let t_pass = match tr.seen(FOOT_PASS).first() {
                Some(s) => {
                    n_pass += 1;
                    assert!(
                        s.lead.abs() < 1e-10,
                        "{ctx}: lead {:e} m at foot pass",
                        s.lead
                    );
                    assert!(s.lead >= 0.0, "{ctx}: foot pass switched on the near side");
                    // The same through the pose: x(C_sw) − x(C_st) of the named points.
                    let pose = model.pose(&s.q, 0.3);
                    let dx = pose.swing_centre[0] - pose.stance_centre[0];
                    assert!(dx.abs() < 1e-10, "{ctx}: pose lead {dx:e} m");
                    assert_ne!(s.swing, SwingPhase::Flex, "{ctx}");
                    assert_eq!(tr.switches.flex_end, Some(s.t), "{ctx}");
                    for &(ts, lead, _) in &tr.log.samples {
                        if ts < s.t - 1e-9 && ts >= t_n {
                            assert!(lead <= 1e-10, "{ctx}: swing foot ahead at t = {ts} in Flex");
                        }
                    }
                    Some(s.t)
                }
                None => {
                    // Either Flex ended at the start (the swing foot was ahead, after a
                    // stumble) or the step ended in Flex.
                    let lead0 = model.swing_lead(&tr.before.q);
                    if lead0 > 0.0 {
                        assert_eq!(tr.switches.flex_end, Some(t_n), "{ctx}");
                    } else {
                        assert_eq!(tr.switches.flex_end, None, "{ctx}");
                    }
                    tr.switches.flex_end
                }
            };

            // Swing down: φ̇_thigh,sw = 0 at the switch (≤ 0: far side); in Coast, before
            // it, the thigh still swings up. Tolerance 1e-9 rad/s, by the same argument
            // (interpolant vs real step; the time tolerance alone would give ~1e-13
            // rad/s at φ̈ ~ 10 rad/s²). Observed worst: 2.6e-10 rad/s.
            match tr.seen(SWING_DOWN).first() {
                Some(s) => {
                    n_down += 1;
                    let t_pass = t_pass.expect("swing-down before the foot passed");
                    assert!(s.t >= t_pass, "{ctx}");
                    assert!(s.qd[2].abs() < 1e-9, "{ctx}: φ̇_thigh,sw = {:e}", s.qd[2]);
                    assert!(s.qd[2] <= 0.0, "{ctx}: swing-down on the near side");
                    assert_eq!(s.swing, SwingPhase::Extend, "{ctx}");
                    assert_eq!(tr.switches.extend_start, Some(s.t), "{ctx}");
                    for &(ts, _, rate) in &tr.log.samples {
                        if ts > t_pass && ts < s.t - 1e-9 {
                            assert!(rate > -1e-9, "{ctx}: thigh swinging down at {ts} in Coast");
                        }
                    }
                }
                None => {
                    if let Some(tp) = t_pass {
                        // Coast skipped (thigh already swinging down) or never ended.
                        if let Some(te) = tr.switches.extend_start {
                            assert_eq!(te, tp, "{ctx}: Extend began without a switch");
                        }
                    } else {
                        assert_eq!(tr.switches.extend_start, None, "{ctx}");
                    }
                }
            }
            // Order of the swing-knee phases.
            if let (Some(a), Some(b)) = (tr.switches.flex_end, tr.switches.extend_start) {
                assert!(a <= b && b <= tr.t_end(), "{ctx}");
            }
        }
    }
    // The test must have seen every kind of switch.
    assert!(
        n_pass >= 20 && n_down >= 20 && n_hip >= 20,
        "{n_pass} {n_down} {n_hip}"
    );
}

/// After a stumble the swing foot is ahead already: Flex ends at once (model §7), at the
/// step start, without a foot-pass switch; Coast ends at once too if the thigh already
/// swings down.
#[test]
fn flex_ends_at_once_after_a_stumble() {
    let model = knee_free();
    let mut found = 0;
    for t in varied_taus() {
        let traces = trace(controller(t), model.clone(), 8, false);
        for tr in traces.iter().filter(|tr| tr.start.stumble) {
            let lead0 = model.swing_lead(&tr.before.q);
            if lead0 <= 0.0 {
                continue; // a stumble within the 0.1 mm threshold: the foot is not ahead
            }
            found += 1;
            let t_n = tr.start.t;
            assert_eq!(tr.switches.flex_end, Some(t_n));
            assert!(
                tr.seen(FOOT_PASS).is_empty(),
                "foot pass fired after a stumble"
            );
            if tr.before.qd[2] <= 0.0 {
                assert_eq!(tr.switches.extend_start, Some(t_n));
                assert!(tr.seen(SWING_DOWN).is_empty());
            } else if let Some(s) = tr.seen(SWING_DOWN).first() {
                assert_eq!(tr.switches.extend_start, Some(s.t));
                assert!(s.qd[2].abs() < 1e-9);
            }
        }
    }
    assert!(found >= 2, "no stumble was constructed ({found})");
}

fn obs<'a>(model: &'a Model, t: f64, q: &'a [f64; 4], qd: &'a [f64; 4]) -> Observation<'a> {
    Observation {
        model,
        t,
        step_start: t,
        q,
        qd,
    }
}

/// `begin_step`'s logic on crafted observations, and the torques of every phase.
#[test]
fn begin_step_phase_logic_and_torques() {
    let model = knee_free();
    let t = tau([1.25, 0.2, 0.75, 0.5]);
    let start = StepStart {
        index: 3,
        t: 2.0,
        stumble: true,
    };
    // Swing foot ahead: the model-§5 posture with θ < 0 (swing thigh in front).
    let ahead = WalkerState::initial(&model, -0.4, 0.0).unwrap().q;
    assert!(model.swing_lead(&ahead) > 0.0);
    let behind = WalkerState::initial(&model, 0.4, 0.0).unwrap().q;
    assert!(model.swing_lead(&behind) < 0.0);
    let level = [0.0; 4]; // legs together, knees straight: lead exactly 0
    assert_eq!(model.swing_lead(&level), 0.0);
    let up = [0.0, -0.5, 0.7, 0.7]; // swing thigh swinging up (φ̇ > 0)
    let down = [0.0, -0.5, -0.3, -0.3];
    let still = [0.0, -0.5, 0.0, 0.0];

    let cases: [(&[f64; 4], &[f64; 4], SwingPhase); 5] = [
        (&ahead, &up, SwingPhase::Coast),
        (&ahead, &down, SwingPhase::Extend),
        (&ahead, &still, SwingPhase::Extend), // ≤ 0 counts as swinging down
        (&behind, &up, SwingPhase::Flex),
        (&level, &up, SwingPhase::Flex), // "not ahead": x(C_sw) ≤ x(C_st)
    ];
    for (q, qd, expected) in cases {
        let mut c = controller(t);
        let o = obs(&model, start.t, q, qd);
        c.begin_step(&start, &o);
        let (hip, swing, push) = c.phases();
        assert_eq!(
            (hip, swing, push),
            (HipPhase::Pulse, expected, PushPhase::Done)
        );
        let times = c.switch_times();
        assert_eq!(times.start, start.t);
        assert_eq!(times.hip_end, None);
        let u = c.torques(&o);
        assert_eq!(u.control.hip, 1.25);
        assert_eq!(u.control.stance_knee, -1.0);
        assert_eq!(u.disturbance.hip, 0.0);
        let mut f = [0.0; 5];
        c.switch_functions(&o, &mut f);
        match expected {
            SwingPhase::Flex => {
                assert_eq!(times.flex_end, None);
                assert_eq!(u.control.swing_knee, 0.75);
                assert_eq!(f[FOOT_PASS], model.swing_lead(q));
            }
            SwingPhase::Coast => {
                assert_eq!(times.flex_end, Some(start.t));
                assert_eq!(times.extend_start, None);
                assert_eq!(u.control.swing_knee, 0.0);
                assert_eq!(f[SWING_DOWN], qd[2]);
                assert!(
                    f[FOOT_PASS] > 0.0,
                    "inactive foot-pass function must not cross"
                );
            }
            SwingPhase::Extend => {
                assert_eq!(times.flex_end, Some(start.t));
                assert_eq!(times.extend_start, Some(start.t));
                assert_eq!(u.control.swing_knee, -0.5);
                assert!(
                    f[SWING_DOWN] < 0.0,
                    "inactive swing-down function must not cross"
                );
            }
        }
        // The hip pulse's switching function is s − τ_HipDur.
        assert_eq!(f[HIP_END], -0.2);
    }

    // Knee-locked variant: only the hip torque acts, and only the hip switch is live.
    let mut c = IntermittentController::new(t, Variant::KneeLocked);
    let o = obs(&model, start.t, &behind, &up);
    c.begin_step(&start, &o);
    let u = c.torques(&o);
    assert_eq!(
        (u.control.hip, u.control.stance_knee, u.control.swing_knee),
        (1.25, 0.0, 0.0)
    );
    let mut f = [0.0; 5];
    c.switch_functions(&o, &mut f);
    assert!(f[FOOT_PASS] > 0.0 && f[SWING_DOWN] < 0.0);
}

/// Disturbance: −1 N·m on the hip from t_n + 0.4 s to t_n + 0.5 s on the scheduled steps
/// only; its work is W_dist, not W_act.
#[test]
fn disturbance_window_is_exact() {
    let model = knee_free();
    let ctrl = controller(walking_tau()).with_disturbances(DisturbanceSchedule::on_steps([1, 3]));
    let traces = trace(ctrl, model.clone(), 5, false);
    assert_eq!(traces.len(), 5);
    for (k, tr) in traces.iter().enumerate() {
        let StepOutcome::HeelStrike(r) = tr.outcome else {
            panic!("step {k} failed");
        };
        let t_n = tr.start.t;
        if k == 1 || k == 3 {
            assert!(
                r.duration > 0.5,
                "step too short for the window: {}",
                r.duration
            );
            let s0 = tr.seen(PUSH_START)[0];
            let s1 = tr.seen(PUSH_END)[0];
            assert!(
                (s0.t - (t_n + 0.4)).abs() < 1e-12,
                "push start at t_n + {}",
                s0.t - t_n
            );
            assert!(
                (s1.t - (t_n + 0.5)).abs() < 1e-12,
                "push end at t_n + {}",
                s1.t - t_n
            );
            assert_eq!(tr.switches.push_start, Some(s0.t));
            assert_eq!(tr.switches.push_end, Some(s1.t));
            assert!(r.work.disturbance > 0.0);
        } else {
            assert!(tr.seen(PUSH_START).is_empty() && tr.seen(PUSH_END).is_empty());
            assert_eq!((tr.switches.push_start, tr.switches.push_end), (None, None));
            assert_eq!(r.work.disturbance, 0.0);
        }
    }
    // The push changes the walk from step 1 on, not before.
    let plain = trace(controller(walking_tau()), model, 2, false);
    let (StepOutcome::HeelStrike(a0), StepOutcome::HeelStrike(b0)) =
        (&traces[0].outcome, &plain[0].outcome)
    else {
        panic!()
    };
    assert_eq!(a0, b0);
    let (StepOutcome::HeelStrike(a1), StepOutcome::HeelStrike(b1)) =
        (&traces[1].outcome, &plain[1].outcome)
    else {
        panic!()
    };
    assert_ne!(a1.theta, b1.theta);
    assert_ne!(a1.duration, b1.duration);
    // The control pulses of this τ are over before t_n + 0.4 s, so the push leaves the
    // actuator's work alone (to the integrator's accuracy): W_dist is not booked as W_act.
    assert!(
        (a1.work.actuator - b1.work.actuator).abs() < 1e-9,
        "W_act moved by the push: {} vs {}",
        a1.work.actuator,
        b1.work.actuator
    );
}

/// A heel strike inside the window ends the push; a push with zero delay starts at the
/// step start (not a crossing).
#[test]
fn disturbance_cut_by_heel_strike_and_zero_delay() {
    let model = knee_free();
    let sched = |delay, duration| DisturbanceSchedule {
        steps: BTreeSet::from([0]),
        push: HipPush {
            amplitude: -1.0,
            delay,
            duration,
        },
    };
    // Step 0 lasts ~0.68 s: a window from 0.6 s for 0.5 s is cut by the heel strike.
    let traces = trace(
        controller(walking_tau()).with_disturbances(sched(0.6, 0.5)),
        model.clone(),
        2,
        false,
    );
    let t0 = &traces[0];
    assert!(t0.t_end() < 1.1 && t0.t_end() > 0.6);
    assert!((t0.switches.push_start.unwrap() - 0.6).abs() < 1e-12);
    assert_eq!(t0.switches.push_end, None);
    assert!(t0.seen(PUSH_END).is_empty());
    // Step 1 is not disturbed: the push ended with the heel strike.
    let StepOutcome::HeelStrike(r1) = traces[1].outcome else {
        panic!()
    };
    assert_eq!(r1.work.disturbance, 0.0);
    assert_eq!(traces[1].switches.push_start, None);

    let traces = trace(
        controller(walking_tau()).with_disturbances(sched(0.0, 0.1)),
        model,
        1,
        false,
    );
    let t0 = &traces[0];
    assert_eq!(t0.switches.push_start, Some(0.0));
    assert!(t0.seen(PUSH_START).is_empty());
    assert!((t0.seen(PUSH_END)[0].t - 0.1).abs() < 1e-12);
}

/// The knee-locked variant never fires a knee phase switch.
#[test]
fn knee_locked_has_no_knee_switches() {
    let model = knee_locked();
    let ctrl = IntermittentController::new(walking_tau(), Variant::KneeLocked);
    for tr in trace(ctrl, model, 5, false) {
        assert!(tr.seen(FOOT_PASS).is_empty() && tr.seen(SWING_DOWN).is_empty());
        assert_eq!(
            (tr.switches.flex_end, tr.switches.extend_start),
            (None, None)
        );
    }
}
