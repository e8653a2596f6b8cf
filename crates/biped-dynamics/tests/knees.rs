//! The knee modes at one instant (`resolve_knees`) and the knee locks (`apply_knee_change`):
//! a free knee resting on a stop locks only if the stop must push, the bilateral latch
//! holds the stance knee only, a locking knee is put exactly on its stop with the stance
//! foot kept in place, and the step's knee-impact counts. Written to kill mutants of
//! `sim/` (docs/reliability.md, mutation testing).

use biped_dynamics::integrate::DenseStep;
use biped_dynamics::{
    Actuation, ActuatorTorques, FullState, JointTorques, KneeState, Knees, Leg, Locks, Model,
    ModelParams, Observation, Passive, STATE_DIM, SimEvent, SimObserver, SimOptions, StanceLock,
    StepOutcome, StepStart, Variant, WalkProgress, Walker,
};
use std::f64::consts::FRAC_PI_6;

/// A dense step: (t_start, y(t_start), t_end, y(t_end), rolling origin).
type DenseEnds = (f64, [f64; STATE_DIM], f64, [f64; STATE_DIM], f64);

/// Every event and every dense step.
#[derive(Default)]
struct Trace {
    events: Vec<SimEvent>,
    dense: Vec<DenseEnds>,
}

impl SimObserver for Trace {
    fn wants_dense(&self) -> bool {
        true
    }
    fn on_dense(&mut self, _model: &Model, d: &DenseStep<STATE_DIM>, roll_origin: f64) {
        let (a, b) = (d.t_start(), d.t_end());
        self.dense.push((a, d.eval(a), b, d.eval(b), roll_origin));
    }
    fn on_event(&mut self, event: &SimEvent) {
        self.events.push(*event);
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

fn knee_free() -> Model {
    ModelParams::default().check(Variant::KneeFree).unwrap()
}

fn q_of(y: &[f64; STATE_DIM]) -> [f64; 4] {
    [y[0], y[1], y[2], y[3]]
}

fn qd_of(y: &[f64; STATE_DIM]) -> [f64; 4] {
    [y[4], y[5], y[6], y[7]]
}

fn swing_torque(t: f64) -> JointTorques {
    JointTorques {
        hip: 0.0,
        stance_knee: -1.0,
        swing_knee: t,
    }
}

/// A free swing knee resting exactly on a stop (κ̇ = 0) locks at once, without an
/// impact, when a torque presses it into the stop, and stays free when the torque pulls
/// it away: the unilateral stop only pushes.
#[test]
fn a_knee_resting_on_a_stop_locks_only_if_pressed() {
    let model = knee_free();
    let kmax = model.params().knee.max;
    // (flexion stop?, swing-knee torque, expected lock)
    for (at_max, u, lock) in [
        (false, -5.0, Some(KneeState::AtExtensionStop)),
        (false, 5.0, None),
        (true, 5.0, Some(KneeState::AtFlexionStop)),
        (true, -5.0, None),
    ] {
        // The (π/6, 1 rad/s) start turns rigidly: every knee rate is zero.
        let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
        run.state.knees.swing = KneeState::Free;
        if at_max {
            run.state.q[3] = run.state.q[2] - kmax;
        }
        let mut trace = Trace::default();
        Walker::new(model.clone())
            .step(&mut run, &mut Constant(swing_torque(u)), &mut trace)
            .unwrap();
        // The swing knee's mode change at the start, if any (the stance knee may
        // unlock there too).
        let swing_lock = trace.events.iter().find_map(|e| match *e {
            SimEvent::KneeLock {
                t: 0.0,
                leg: Leg::Swing,
                stop,
                impact,
            } => Some((stop, impact)),
            _ => None,
        });
        assert_eq!(swing_lock, lock.map(|stop| (stop, false)), "u = {u}");
    }
}

/// The bilateral latch holds the stance knee only: pulled off its stop the stance knee
/// stays locked, while the swing knee of the passive walker still unlocks.
#[test]
fn the_bilateral_latch_holds_the_stance_knee_only() {
    let model = knee_free();
    let options = SimOptions {
        stance_lock: StanceLock::Bilateral,
        ..SimOptions::default()
    };
    let unlocks = |act: &mut dyn Actuation, options: SimOptions| {
        let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
        let mut trace = Trace::default();
        Walker::with_options(model.clone(), options)
            .unwrap()
            .step(&mut run, &mut &mut *act, &mut trace)
            .unwrap();
        trace
            .events
            .iter()
            .filter_map(|e| match e {
                SimEvent::KneeUnlock { leg, .. } => Some(*leg),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    // A torque that flexes the stance knee hard: the unilateral stop lets go at once.
    let flex = JointTorques {
        hip: 0.0,
        stance_knee: 20.0,
        swing_knee: -5.0,
    };
    assert!(unlocks(&mut Constant(flex), SimOptions::default()).contains(&Leg::Stance));
    assert!(!unlocks(&mut Constant(flex), options).contains(&Leg::Stance));
    assert!(unlocks(&mut Passive, options).contains(&Leg::Swing));
}

/// A model with an extension stop off zero (κ_min = −0.1).
fn offset_knee_model() -> Model {
    let mut p = ModelParams::default();
    p.knee.min = -0.1;
    p.check(Variant::KneeFree).unwrap()
}

/// A free stance knee driven into its (offset) extension stop is put exactly on it, and
/// the stance foot stays where it is (its arc centre x = x₀ − R·q₀ does not move).
#[test]
fn a_locking_stance_knee_is_put_on_its_stop_in_place() {
    let model = offset_knee_model();
    let k = model.params().knee;
    let rad = model.foot_radius();
    // Stance knee free at κ = −0.09, extending towards −0.1; swing knee at its stop.
    let full = FullState {
        angles: [0.25, 0.34, 0.3, 0.3 - k.min],
        rates: [-1.0, 1.0, 0.5, 0.5],
    };
    let mut run = WalkProgress::from_full_state(&model, &full).unwrap();
    assert_eq!(run.state.knees.stance, KneeState::Free);
    let mut trace = Trace::default();
    let hold = JointTorques {
        hip: 0.0,
        stance_knee: -1.0,
        swing_knee: -5.0,
    };
    Walker::new(model.clone())
        .step(&mut run, &mut Constant(hold), &mut trace)
        .unwrap();
    let t_lock = trace
        .events
        .iter()
        .find_map(|e| match e {
            SimEvent::KneeLock {
                t,
                leg: Leg::Stance,
                stop: KneeState::AtExtensionStop,
                ..
            } => Some(*t),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no stance lock: {:?}", trace.events));
    let before = trace.dense.iter().find(|d| d.2 == t_lock).unwrap();
    let after = trace.dense.iter().find(|d| d.0 == t_lock).unwrap();
    let (q_before, q_after) = (q_of(&before.3), q_of(&after.1));
    // On the stop exactly (the shank is snapped onto it; rounding of q₁ − (q₁ − κ_min)
    // only). The state before is read from the interpolant at the event, which agrees
    // with the integrator's state to ~1e-14: positions and the foot to 1e-12.
    assert!(
        ((q_after[1] - q_after[0]) - k.min).abs() <= 1e-15,
        "{q_after:?}"
    );
    for j in 1..4 {
        assert!(
            (q_after[j] - q_before[j]).abs() <= 1e-12,
            "{q_before:?} → {q_after:?}"
        );
    }
    let centre = |q: &[f64; 4], roll: f64| roll - rad * q[0];
    let (c_before, c_after) = (centre(&q_before, before.4), centre(&q_after, after.4));
    assert!(
        (c_after - c_before).abs() <= 1e-12,
        "{c_before} → {c_after}"
    );
}

/// The step's knee-impact counts: every lock with an impact, and among them those whose
/// stance-foot impulse is negative (the ground had to pull), recomputed here with the
/// impact map at each lock's state.
#[test]
fn knee_impacts_are_counted() {
    let model = knee_free();
    let mut totals = (0, 0, 0);
    let cases: [(f64, f64, JointTorques); 3] = [
        (FRAC_PI_6, 1.0, JointTorques::ZERO),
        (0.4, 0.8, JointTorques::ZERO),
        (
            FRAC_PI_6,
            1.0,
            JointTorques {
                hip: 0.5,
                stance_knee: -1.0,
                swing_knee: 0.3,
            },
        ),
    ];
    for (theta, omega, u) in cases {
        let mut run = WalkProgress::from_initial(&model, theta, omega).unwrap();
        let mut trace = Trace::default();
        let out = Walker::new(model.clone())
            .step(&mut run, &mut Constant(u), &mut trace)
            .unwrap();
        let stats = match out {
            StepOutcome::HeelStrike(r) => r.stats,
            StepOutcome::Failed(f) => f.stats,
        };
        let mut knees = Knees::STRAIGHT;
        let (mut impacts, mut pulling) = (0, 0);
        for e in &trace.events {
            match *e {
                SimEvent::KneeUnlock { leg, .. } => match leg {
                    Leg::Stance => knees.stance = KneeState::Free,
                    Leg::Swing => knees.swing = KneeState::Free,
                },
                SimEvent::KneeLock {
                    t,
                    leg,
                    stop,
                    impact,
                } => {
                    if impact {
                        let y = trace.dense.iter().find(|d| d.2 == t).unwrap().3;
                        let mut rigid: Locks = knees.locks();
                        match leg {
                            Leg::Stance => rigid.stance = true,
                            Leg::Swing => rigid.swing = true,
                        }
                        let imp = model
                            .knee_stop_impact(&q_of(&y), &qd_of(&y), rigid)
                            .unwrap();
                        impacts += 1;
                        pulling += usize::from(imp.contact_impulse[1] < 0.0);
                    }
                    match leg {
                        Leg::Stance => knees.stance = stop,
                        Leg::Swing => knees.swing = stop,
                    }
                }
                _ => {}
            }
        }
        assert_eq!(
            (stats.knee_impacts, stats.pulling_knee_impacts),
            (impacts, pulling),
            "(θ, ω) = ({theta}, {omega})"
        );
        totals.0 += impacts;
        totals.1 += pulling;
        totals.2 += impacts - pulling;
    }
    assert!(totals.0 > 0, "{totals:?}");
}
