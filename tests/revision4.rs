//! Model revision 4 (docs/model.md §4–§6): touchdown arming at h_arm and `Scuff`, the
//! contact tolerance δ and the 0.1 mm stumble threshold, the event accuracy with grazing
//! detection, full-state starts, and the arming height and stall time as options.

use std::f64::consts::{FRAC_PI_6, PI};

use biped_dynamics::{
    Actuation, ActuatorTorques, Failure, FullState, JointTorques, KneeState, Knees, Model,
    ModelParams, Observation, Passive, SimError, SimEvent, SimObserver, SimOptions, StepOutcome,
    StepStart, Variant, WalkProgress, Walker, WalkerState,
};
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkOutcome, WalkingEpisode};

/// ωˢ of this model (stage 1 at the default parameters: 65°/s).
const OMEGA_S: f64 = 65.0 * PI / 180.0;

fn knee_free() -> Model {
    ModelParams::default().check(Variant::KneeFree).unwrap()
}

fn knee_locked() -> Model {
    ModelParams::default().check(Variant::KneeLocked).unwrap()
}

/// Records every simulator event.
#[derive(Default)]
struct Events(Vec<SimEvent>);

impl SimObserver for Events {
    fn on_event(&mut self, event: &SimEvent) {
        self.0.push(*event);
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

/// The passive knee walker (τ = 0, stance knee held) from (π/6, 0.2) and (π/6, 0.1):
/// under revision 3 it logged bursts of heel strikes milliseconds apart (7 "steps" in
/// 22 ms from 0.2 rad/s); under revision 4 its swing foot never rises through h_arm and
/// comes back through −δ: `Scuff` before any touchdown, at the crossing.
#[test]
fn passive_walker_scuffs_instead_of_micro_steps() {
    let delta = SimOptions::default().contact_tolerance;
    for omega in [0.2, 0.1] {
        let model = knee_free();
        let start = WalkerState::initial(&model, FRAC_PI_6, omega).unwrap();
        let c0 = model.swing_clearance(&start.q).min(0.0);
        let mut ep = WalkingEpisode::new(model.clone(), FRAC_PI_6, omega).unwrap();
        let s = ep.walk(ControlVector::ZERO, 20).unwrap();
        assert_eq!(
            s.outcome,
            WalkOutcome::Failed(Failure::Scuff),
            "ω = {omega}"
        );
        assert_eq!(
            s.steps_walked, 0,
            "ω = {omega}: no touchdown before the scuff"
        );
        // The failure instant is the crossing of c₀ − δ, located to 1e-12 m.
        let run = ep.run();
        let c = model.swing_clearance(&run.state.q);
        assert!(
            (c - (c0 - delta)).abs() <= 1e-12,
            "ω = {omega}: scuff at c = {c:e}"
        );
        assert!(s.end_time > 0.0 && s.end_time < 0.1, "ω = {omega}");
    }
}

/// With ω = 0 the rear foot does not lift (model §5): knee-free it scuffs, knee-locked
/// (no arming, no Scuff) the walker falls back.
#[test]
fn zero_omega_scuffs_knee_free_and_falls_knee_locked() {
    let free = WalkingEpisode::new(knee_free(), FRAC_PI_6, 0.0)
        .unwrap()
        .walk(ControlVector::ZERO, 5)
        .unwrap();
    assert_eq!(free.outcome, WalkOutcome::Failed(Failure::Scuff));
    let locked = WalkingEpisode::new(knee_locked(), FRAC_PI_6, 0.0)
        .unwrap()
        .walk(ControlVector::ZERO, 5)
        .unwrap();
    assert_eq!(locked.outcome, WalkOutcome::Failed(Failure::Fall));
    assert!(locked.distance < 0.0, "falls back: {}", locked.distance);
}

/// Arming is located at c = h_arm within 1e-12 m, for the default 1 mm and for another
/// arming height given as an option; every touchdown then comes after it.
#[test]
fn arming_is_located_at_the_arming_height() {
    let tau = ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap();
    for h_arm in [1e-3, 5e-3] {
        let model = knee_free();
        let options = SimOptions {
            arming_height: h_arm,
            ..SimOptions::default()
        };
        let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, OMEGA_S).unwrap();
        let mut walker = Walker::with_options(model.clone(), options).unwrap();
        let mut ctrl = qpdw_control::IntermittentController::new(tau, Variant::KneeFree);
        for step in 0..4 {
            let mut events = Events::default();
            let out = walker.step(&mut run, &mut ctrl, &mut events).unwrap();
            let StepOutcome::HeelStrike(rec) = out else {
                panic!("h_arm = {h_arm}: step {step} failed: {out:?}");
            };
            let armed: Vec<(f64, f64)> = events
                .0
                .iter()
                .filter_map(|e| match e {
                    SimEvent::Armed { t, clearance } => Some((*t, *clearance)),
                    _ => None,
                })
                .collect();
            assert_eq!(armed.len(), 1, "h_arm = {h_arm}, step {step}: {armed:?}");
            let (t_arm, c_arm) = armed[0];
            assert!(
                (c_arm - h_arm).abs() <= 1e-12,
                "h_arm = {h_arm}, step {step}: armed at c = {c_arm:e}"
            );
            assert!(t_arm < rec.t);
        }
    }
}

/// A return through c₀ − δ before arming is a `Scuff`, located there to 1e-12 m, also
/// from a full-state start with the swing sole above the ground (c₀ = 0) and below h_arm:
/// a straight swing leg hanging still just above the ground, ahead of the stance leg,
/// swings back through the ground.
#[test]
fn scuff_is_located_at_c0_minus_delta() {
    let model = knee_free();
    let delta = SimOptions::default().contact_tolerance;
    // Straight legs, the swing foot ahead and 0.5 mm up (unarmed), everything still.
    let a = swing_angle_for_clearance(&model, 0.1, 5e-4, 0.3);
    let full = FullState {
        angles: [0.1, 0.1, a, a - model.params().knee.min],
        rates: [0.0; 4],
    };
    let mut run = WalkProgress::from_full_state(&model, &full).unwrap();
    let c_start = model.swing_clearance(&run.state.q);
    assert!((c_start - 5e-4).abs() < 1e-12);
    let mut walker = Walker::new(model.clone());
    let mut events = Events::default();
    // Both knees pressed into their extension stops: the legs stay straight.
    let mut hold = Constant(JointTorques {
        hip: 0.0,
        stance_knee: -1.0,
        swing_knee: -5.0,
    });
    let out = walker.step(&mut run, &mut hold, &mut events).unwrap();
    let StepOutcome::Failed(f) = out else {
        panic!("expected a scuff, got {out:?}");
    };
    assert_eq!(f.failure, Failure::Scuff);
    assert!(!events.0.iter().any(|e| matches!(e, SimEvent::Armed { .. })));
    // c₀ = min(0, 0.5 mm) = 0: the Scuff level is −δ.
    let c = model.swing_clearance(&f.state.q);
    assert!((c + delta).abs() <= 1e-12, "scuff at c = {c:e}");
}

/// The swing-thigh angle that puts the swing sole at clearance `c` (knees at κ_min, the
/// stance thigh at `stance`), by Newton's method from `guess`.
fn swing_angle_for_clearance(model: &Model, stance: f64, c: f64, guess: f64) -> f64 {
    let k = model.params().knee.min;
    let c_of = |a: f64| model.swing_clearance(&[stance - k, stance, a, a - k]);
    let mut a = guess;
    for _ in 0..60 {
        let h = 1e-7;
        let d = (c_of(a + h) - c_of(a - h)) / (2.0 * h);
        a -= (c_of(a) - c) / d;
    }
    assert!((c_of(a) - c).abs() < 1e-14);
    a
}

/// The tangential touch at the pass: τ of issue 9, from (π/6, ωˢ). Heel strike 2 comes
/// with both knees at their extension stops and the legs parallel (θ₂ ≈ 0): under
/// revision 3 two implementations split on it (one walked 6 steps, the other stumbled at
/// the pass). Under δ and the event accuracy it is a touchdown within 0.1 mm of the
/// stance foot, a stumble, and the whole walk is the same under 1e-12 perturbations of
/// the start.
#[test]
fn tangential_touch_at_the_pass_is_a_deterministic_stumble() {
    let tau = ControlVector::new(
        1.3225556412828194,
        0.32547358011270877,
        0.18675107799179158,
        1.8158620033983282,
    )
    .unwrap();
    let mut reference: Option<(WalkOutcome, usize, Vec<bool>, f64)> = None;
    for (dt, dw) in [
        (0.0, 0.0),
        (1e-12, 0.0),
        (-1e-12, 0.0),
        (0.0, 1e-12),
        (0.0, -1e-12),
    ] {
        let model = knee_free();
        let mut ep = WalkingEpisode::new(model.clone(), FRAC_PI_6 + dt, OMEGA_S + dw).unwrap();
        let mut knees_at_pass = None;
        while !ep.has_failed() && ep.points().len() <= 20 {
            if let qpdw_control::StepResult::Walked(s) = ep.step(tau).unwrap()
                && s.record.index == 2
            {
                knees_at_pass = Some((s.record.state.knees, s.record.state.q));
            }
        }
        let s = ep.summary();
        let (knees, q) = knees_at_pass.expect("heel strike 2");
        assert_eq!(knees, Knees::STRAIGHT);
        let theta2 = s.steps[2].theta;
        assert!(
            theta2.abs() < 1e-6,
            "parallel legs at the pass: θ₂ = {theta2}"
        );
        assert!(s.steps[2].stumble);
        // After the swap the new swing foot is the old stance foot: the old swing foot
        // touched down within 0.1 mm of it.
        assert!(model.swing_lead(&q).abs() <= 1e-4);
        let flags: Vec<bool> = s.steps.iter().map(|p| p.stumble).collect();
        let this = (s.outcome, s.steps_walked, flags, theta2);
        match &reference {
            None => reference = Some(this),
            Some(r) => {
                assert_eq!((r.0, r.1, &r.2), (this.0, this.1, &this.2), "({dt}, {dw})");
                assert!((r.3 - this.3).abs() < 1e-9);
            }
        }
    }
    let r = reference.unwrap();
    assert_eq!((r.0, r.1), (WalkOutcome::Failed(Failure::Fall), 6));
}

/// The start of the grazing test: straight legs (swing knee pressed into its extension
/// stop), the swing foot 2 cm up and ahead, swinging down at `v` rad/s while a constant
/// 3 N·m hip torque turns it forward again. Its clearance has a minimum near the ground.
fn grazing_run(v: f64, contact_tolerance: f64) -> (StepOutcome, Model) {
    let model = knee_free();
    let full = FullState {
        angles: [0.1, 0.1, 0.3, 0.3],
        rates: [-1.0, -1.0, -v, -v],
    };
    let mut run = WalkProgress::from_full_state(&model, &full).unwrap();
    let options = SimOptions {
        contact_tolerance,
        ..SimOptions::default()
    };
    let mut walker = Walker::with_options(model.clone(), options).unwrap();
    let mut act = Constant(JointTorques {
        hip: 3.0,
        stance_knee: -1.0,
        swing_knee: -5.0,
    });
    (walker.step(&mut run, &mut act, &mut ()).unwrap(), model)
}

/// Grazing detection (model §4): a dip of the clearance through δ and back within one
/// integrator step is a touchdown. `V_GRAZE` is 1e-8 rad/s above the touchdown threshold
/// of this start (found by bisection on v with this simulator: 2.694123002750389): the
/// clearance then dips less than δ below δ (with δ' = 0 the foot does not touch down),
/// i.e. for well under 0.1 ms, inside one integrator step of several ms, and both ends of
/// that step see the foot above δ. Without the samples inside the step (an empty
/// `grazing_guards` of the simulator) the dip is stepped over and this test fails.
#[test]
fn a_dip_through_delta_within_one_step_is_a_touchdown() {
    const V_GRAZE: f64 = 2.694123012750389;
    let delta = SimOptions::default().contact_tolerance;
    let (out, model) = grazing_run(V_GRAZE, delta);
    let StepOutcome::HeelStrike(rec) = out else {
        panic!("the graze must be a touchdown, got {out:?}");
    };
    // Located at c = δ to the event accuracy (after the swap: the new swing foot at −δ).
    let c = -model.swing_clearance(&rec.state.q);
    assert!((c - delta).abs() <= 1e-12, "touchdown at c = {c:e}");
    assert!(rec.t > 0.2 && rec.t < 0.25, "t = {}", rec.t);
    // The dip is shallower than δ: with the contact at c = 0 the foot never touches down
    // there and the walker goes on until it falls.
    let (out0, _) = grazing_run(V_GRAZE, 0.0);
    match out0 {
        StepOutcome::Failed(f) => assert!(f.t > 0.5, "{f:?}"),
        StepOutcome::HeelStrike(r) => assert!(r.t > 0.5, "touchdown at {}", r.t),
    }
}

/// τ = (0.70, 0.25, 0.93, 0.51) from (π/6, ωˢ), slope 0.03, 50 steps: every θ_n within
/// 1e-6 of revision 3. The values were recorded with the revision-3 code (commit e207223,
/// before this change) by `qpdw simulate --variant free --theta 0.5235987755982988
/// --omega 1.1344640137963142 --tau 0.70,0.25,0.93,0.51 --max-steps 50 --json`.
/// Revision 4 moves each touchdown from c = 0 to c = δ = 1e-9 m and drops the walker by
/// δ: measured max |Δθ_n| = 1.9e-8.
#[test]
fn walking_gait_matches_revision_3_within_1e_6() {
    const REV3: [f64; 51] = [
        0.5235987755982988,
        0.5800602624444428,
        0.6540865432652019,
        0.6640558142148507,
        0.6508610745670064,
        0.6595177489489613,
        0.6542090276640415,
        0.6574782064252072,
        0.6554657699114557,
        0.6567058568690065,
        0.6559418020232277,
        0.6564126832499755,
        0.6561225096688568,
        0.6563013398978759,
        0.6561911337538102,
        0.6562590515481752,
        0.6562171959044714,
        0.6562429905298701,
        0.6562270940270826,
        0.6562368906353213,
        0.6562308532512653,
        0.6562345739331676,
        0.6562322809764172,
        0.6562336940651778,
        0.656232823216057,
        0.6562333598974297,
        0.6562330291548603,
        0.6562332329827415,
        0.6562331073691001,
        0.6562331847813709,
        0.6562331370743959,
        0.6562331664749328,
        0.656233148356026,
        0.6562331595222195,
        0.6562331526409341,
        0.6562331568816958,
        0.6562331542680879,
        0.6562331558787915,
        0.6562331548861072,
        0.6562331554980547,
        0.6562331551209469,
        0.6562331553531604,
        0.6562331552100624,
        0.6562331552984564,
        0.6562331552437568,
        0.6562331552774909,
        0.6562331552567042,
        0.6562331552697545,
        0.6562331552616174,
        0.6562331552666831,
        0.6562331552633603,
    ];
    let tau = ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap();
    let s = WalkingEpisode::new(knee_free(), 0.5235987755982988, 1.1344640137963142)
        .unwrap()
        .walk(tau, 50)
        .unwrap();
    assert_eq!(s.outcome, WalkOutcome::MaxSteps);
    assert_eq!(s.steps.len(), REV3.len());
    assert_eq!(s.stumbles, 0);
    for (p, r) in s.steps.iter().zip(REV3) {
        assert!(
            (p.theta - r).abs() <= 1e-6,
            "θ_{} = {} vs revision 3 {r}",
            p.n,
            p.theta
        );
    }
}

/// A valid full state runs, and the (θ, ω) posture written as a full state reproduces
/// the (θ, ω) start exactly (state and whole walk, bit for bit).
#[test]
fn full_state_start_reproduces_the_theta_omega_start() {
    let tau = ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap();
    for model in [knee_free(), knee_locked()] {
        for (theta, omega) in [(FRAC_PI_6, OMEGA_S), (0.4, 0.9)] {
            let a = WalkerState::initial(&model, theta, omega).unwrap();
            let b =
                WalkerState::from_full_state(&model, &FullState::straight(theta, omega)).unwrap();
            assert_eq!(a, b);
            assert_eq!(FullState::of(&a), FullState::straight(theta, omega));
            let sa = WalkingEpisode::new(model.clone(), theta, omega)
                .unwrap()
                .walk(tau, 10)
                .unwrap();
            let sb =
                WalkingEpisode::from_full_state(model.clone(), FullState::straight(theta, omega))
                    .unwrap()
                    .walk(tau, 10)
                    .unwrap();
            assert_eq!(sa, sb);
        }
    }
    // A swing foot in the air with a bent knee: armed from the start, its first
    // touchdown is a heel strike (no arming event, no scuff).
    let model = knee_free();
    let full = FullState {
        angles: [0.25, 0.25, -0.1, -0.6],
        rates: [-1.2, -1.2, 1.0, 0.5],
    };
    let s = WalkerState::from_full_state(&model, &full).unwrap();
    assert!(model.swing_clearance(&s.q) > 1e-3);
    assert_eq!(s.knees.swing, KneeState::Free);
    assert_eq!(s.knees.stance, KneeState::AtExtensionStop);
    let mut walker = Walker::new(model.clone());
    let mut run = WalkProgress::from_full_state(&model, &full).unwrap();
    let mut events = Events::default();
    let out = walker.step(&mut run, &mut Passive, &mut events).unwrap();
    assert!(!matches!(out, StepOutcome::Failed(f) if f.failure == Failure::Scuff));
    assert!(!events.0.iter().any(|e| matches!(e, SimEvent::Armed { .. })));
    assert!(
        events
            .0
            .iter()
            .any(|e| matches!(e, SimEvent::HeelStrike { .. })),
        "{out:?}"
    );
}

fn refused_field(model: &Model, full: FullState) -> &'static str {
    match WalkerState::from_full_state(model, &full) {
        Err(SimError::InvalidState { field, .. }) => field,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// Invalid full states are refused with a typed error naming the field (model §5).
#[test]
fn invalid_full_states_are_refused_naming_the_field() {
    let model = knee_free();
    let base = FullState::straight(0.5, 1.0);
    // The swing sole below the ground: swing leg straight but shorter in angle than the
    // mirror posture (its foot under the ground).
    let mut f = base;
    f.angles[2] = -0.2;
    f.angles[3] = -0.2;
    assert_eq!(refused_field(&model, f), "swing_clearance");
    // By 1e-12 m or less it is accepted (the tolerance of model §5).
    assert!(WalkerState::from_full_state(&model, &base).is_ok());
    // A knee outside its stops: hyperextended, and past the flexion stop.
    let mut f = base;
    f.angles[1] = f.angles[0] + 1e-9; // stance shank ahead of its thigh: κ < 0
    assert_eq!(refused_field(&model, f), "knee_stance");
    let mut f = base;
    f.angles[3] = f.angles[2] - 0.8; // κ_swing = 0.8 > π/4
    assert_eq!(refused_field(&model, f), "knee_swing");
    // Within 1e-12 rad of the stop: put on it.
    let mut f = base;
    f.angles[1] = f.angles[0] + 5e-13;
    let s = WalkerState::from_full_state(&model, &f).unwrap();
    assert_eq!(s.q[1] - s.q[0], 0.0);
    // A knee at a stop closing into it.
    let mut f = base;
    f.rates[3] += 0.1; // swing shank turning forward faster than its thigh: κ̇ < 0 at κ = 0
    assert_eq!(refused_field(&model, f), "knee_rate_swing");
    let mut f = base;
    f.angles[3] = f.angles[2] - std::f64::consts::FRAC_PI_4;
    f.rates[3] -= 0.1; // at the flexion stop, flexing further
    assert_eq!(refused_field(&model, f), "knee_rate_swing");
    let mut f = base;
    f.rates[1] += 0.1;
    assert_eq!(refused_field(&model, f), "knee_rate_stance");
    // Non-finite components.
    let mut f = base;
    f.rates[2] = f64::NAN;
    assert_eq!(refused_field(&model, f), "rate_thigh_swing");
    // Knee-locked: the knees are rigid at the extension stop.
    let mut f = base;
    f.rates[3] -= 0.1; // opening: fine knee-free, not knee-locked
    assert!(WalkerState::from_full_state(&model, &f).is_ok());
    assert_eq!(refused_field(&knee_locked(), f), "knee_rate_swing");
}

/// The (θ, ω) start with a knee offset is refused (model §5), naming `knee.min`; a full
/// state starts such a model.
#[test]
fn theta_omega_start_with_knee_offset_is_refused() {
    let mut p = ModelParams::default();
    p.knee.min = -0.1;
    for variant in [Variant::KneeFree, Variant::KneeLocked] {
        let model = p.check(variant).unwrap();
        match WalkerState::initial(&model, FRAC_PI_6, 1.0) {
            Err(SimError::InvalidState { field, value, .. }) => {
                assert_eq!(field, "knee.min");
                assert_eq!(value, -0.1);
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
        assert!(WalkingEpisode::new(model.clone(), FRAC_PI_6, 1.0).is_err());
        // Knees at the offset stop, the swing foot 2 mm up behind: a valid full state.
        let st = FRAC_PI_6 / 2.0;
        let sw = swing_angle_for_clearance(&model, st, 2e-3, -st - 0.2);
        assert!(sw < 0.0);
        let full = FullState {
            angles: [st, st + 0.1, sw, sw + 0.1],
            rates: [-1.0; 4],
        };
        assert!(WalkerState::from_full_state(&model, &full).is_ok());
    }
}

/// The arming height, contact tolerance, stumble threshold and stall time are options
/// with the model's defaults, validated with typed errors naming the field.
#[test]
fn revision_4_options_have_the_model_defaults_and_are_validated() {
    let d = SimOptions::default();
    assert_eq!(d.arming_height, 1e-3);
    assert_eq!(d.contact_tolerance, 1e-9);
    assert_eq!(d.stumble_threshold, 1e-4);
    assert_eq!(d.stall_time, 3.0);
    let bad = |o: SimOptions| match Walker::with_options(knee_free(), o) {
        Err(SimError::InvalidOption { field, .. }) => field,
        other => panic!("expected a refusal, got {other:?}"),
    };
    for (o, field) in [
        (
            SimOptions {
                arming_height: f64::NAN,
                ..d
            },
            "arming_height",
        ),
        (
            SimOptions {
                arming_height: 1e-9,
                ..d
            },
            "arming_height",
        ),
        (
            SimOptions {
                arming_height: -1e-3,
                ..d
            },
            "arming_height",
        ),
        (
            SimOptions {
                contact_tolerance: -1e-9,
                ..d
            },
            "contact_tolerance",
        ),
        (
            SimOptions {
                contact_tolerance: f64::INFINITY,
                ..d
            },
            "contact_tolerance",
        ),
        (
            SimOptions {
                stumble_threshold: f64::NAN,
                ..d
            },
            "stumble_threshold",
        ),
        (
            SimOptions {
                stall_time: 0.0,
                ..d
            },
            "stall_time",
        ),
        (
            SimOptions {
                stall_time: f64::NAN,
                ..d
            },
            "stall_time",
        ),
    ] {
        assert_eq!(bad(o), field);
    }
    // A shorter stall time ends a slow step there (the failure instant is t_n + T).
    let o = SimOptions {
        stall_time: 0.05,
        ..d
    };
    let mut ep = WalkingEpisode::with_options(knee_free(), o, FRAC_PI_6, OMEGA_S).unwrap();
    let s = ep
        .walk(ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap(), 5)
        .unwrap();
    assert_eq!(s.outcome, WalkOutcome::Failed(Failure::Stalled));
    assert_eq!(s.end_time, 0.05);
}

/// The training accuracy (rtol 1e-7, not held to the event accuracy) follows the
/// default one closely on a walking gait: every θ_n within 1e-5 over 50 steps (measured:
/// 4e-8), same outcome; its name round-trips.
/// Issue 11: event states taken from the dense output instead of a re-step (the default
/// since then) move no θ_n or ω_n of a 50-step walk by more than 1e-9, pushed or not.
#[test]
fn interpolated_event_states_agree_with_re_stepped_ones() {
    use biped_dynamics::integrate::EventState;
    assert_eq!(SimOptions::default().event_state, EventState::Interpolant);
    let restep = SimOptions {
        event_state: EventState::Restep,
        ..SimOptions::default()
    };
    let walk = |options: SimOptions, tau: ControlVector, pushed: bool| {
        let mut episode =
            WalkingEpisode::with_options(knee_free(), options, FRAC_PI_6, OMEGA_S).unwrap();
        if pushed {
            episode = episode
                .with_disturbances(DisturbanceSchedule::on_steps([5, 10]))
                .unwrap();
        }
        episode.walk(tau, 50).unwrap()
    };
    let gaits = [
        (ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap(), false),
        (ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap(), true),
        (ControlVector::new(1.0, 0.2, 0.9, 0.5).unwrap(), false),
    ];
    for (tau, pushed) in gaits {
        let a = walk(restep, tau, pushed);
        let b = walk(SimOptions::default(), tau, pushed);
        assert_eq!(a.outcome, WalkOutcome::MaxSteps);
        assert_eq!((b.outcome, b.steps.len()), (a.outcome, a.steps.len()));
        for (x, y) in a.steps.iter().zip(&b.steps) {
            assert!(
                (x.theta - y.theta).abs() <= 1e-9 && (x.omega - y.omega).abs() <= 1e-9,
                "τ {tau:?}, pushed {pushed}, step {}: θ {} vs {}, ω {} vs {}",
                x.n,
                x.theta,
                y.theta,
                x.omega,
                y.omega
            );
        }
    }
}

#[test]
fn training_accuracy_agrees_with_the_default_on_a_gait() {
    use biped_dynamics::Accuracy;
    let tau = ControlVector::new(0.70, 0.25, 0.93, 0.51).unwrap();
    let walk = |a: Accuracy| {
        WalkingEpisode::with_options(
            knee_free(),
            SimOptions::with_accuracy(a),
            FRAC_PI_6,
            OMEGA_S,
        )
        .unwrap()
        .walk(tau, 50)
        .unwrap()
    };
    let d = walk(Accuracy::Default);
    let t = walk(Accuracy::Training);
    assert_eq!(d, walk(Accuracy::Default), "deterministic");
    assert_eq!(d.outcome, WalkOutcome::MaxSteps);
    assert_eq!(t.outcome, d.outcome);
    assert_eq!(t.steps.len(), d.steps.len());
    for (a, b) in d.steps.iter().zip(&t.steps) {
        assert!(
            (a.theta - b.theta).abs() <= 1e-5,
            "θ_{}: {} vs {}",
            a.n,
            a.theta,
            b.theta
        );
    }
    assert_eq!(
        SimOptions::with_accuracy(Accuracy::Default),
        SimOptions::default()
    );
    assert!(
        SimOptions::with_accuracy(Accuracy::Training)
            .tolerances
            .rtol
            > 1e-8
    );
    for a in Accuracy::ALL {
        assert_eq!(Accuracy::from_name(a.name()), Some(a));
    }
    assert_eq!(Accuracy::from_name("fast"), None);
}
