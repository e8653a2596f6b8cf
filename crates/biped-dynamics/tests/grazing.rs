//! The walker's own guards at the grazing resolution (model §4, revision 5): with steps
//! forced long (h_max 0.1 s, rtol 1e-6), a 1 ms-scale excursion of a kinematic guard (a
//! controller's switching function, screened on the interpolant) and of a force guard
//! (the stance knee's stop torque, flipped by a narrow torque bump; screened at the
//! stages and, in their wide gaps, with a dynamics solve) is found wherever it falls in
//! the step, and at the instant the excursion starts. With rate bounds declared
//! (`Actuation::switch_rate_bound`, constant torques: the walker's own guards bounded
//! too) the steps proven free are not sampled and the same events are found at the
//! same times, bit for bit.

use biped_dynamics::integrate::{Direction, GuardSpec, Tolerances};
use biped_dynamics::{
    Actuation, ActuatorTorques, JointTorques, Leg, ModelParams, MotionRegion, Observation,
    SimEvent, SimObserver, SimOptions, StepStart, Variant, WalkProgress, Walker,
};
use std::f64::consts::{FRAC_PI_6, LN_2};

/// A bump exp(−((t − t_c)/w)²) whose level 1/2 is exceeded for exactly 1 ms.
fn bump(t: f64, centre: f64) -> f64 {
    let w = 0.5e-3 / LN_2.sqrt();
    (-((t - centre) / w).powi(2)).exp()
}

/// The stance knee held by −1 N·m; a switching function 1 − 2·bump (kinematic guard)
/// or, with `torque_bump`, a 60 N·m flexing bump on the stance knee (it flips the stop
/// torque for a few ms: a force-guard excursion).
struct Probe {
    centre: f64,
    torque_bump: bool,
    /// Declare the switch's rate bound and the torques constant (without the bump).
    bounded: bool,
}

/// max |d/dt (1 − 2·bump)| over `[a, b]`: (4/w)·|u|·exp(−u²) with u = (t − t_c)/w peaks at
/// |u| = 1/√2 and is monotone on either side.
fn switch_slope_bound(a: f64, b: f64, centre: f64) -> f64 {
    let w = 0.5e-3 / LN_2.sqrt();
    let (ua, ub) = ((a - centre) / w, (b - centre) / w);
    let phi = |u: f64| u.abs() * (-u * u).exp();
    let p = std::f64::consts::FRAC_1_SQRT_2;
    let m = if (ua <= p && p <= ub) || (ua <= -p && -p <= ub) {
        phi(p)
    } else {
        phi(ua).max(phi(ub))
    };
    4.0 / w * m
}

impl Actuation for Probe {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, obs: &Observation<'_>) -> ActuatorTorques {
        let extra = if self.torque_bump {
            60.0 * bump(obs.t, self.centre)
        } else {
            0.0
        };
        ActuatorTorques {
            control: JointTorques {
                stance_knee: -1.0 + extra,
                ..JointTorques::ZERO
            },
            disturbance: JointTorques::ZERO,
        }
    }
    fn num_switches(&self) -> usize {
        usize::from(!self.torque_bump)
    }
    fn switch_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::grazing(Direction::Falling)
    }
    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        out[0] = 1.0 - 2.0 * bump(obs.t, self.centre);
    }
    fn switch_rate_bound(&self, _i: usize, region: &MotionRegion<'_>) -> f64 {
        if self.bounded {
            switch_slope_bound(region.t_a, region.t_b, self.centre)
        } else {
            f64::INFINITY
        }
    }
    fn torques_constant_between_switches(&self) -> bool {
        self.bounded && !self.torque_bump
    }
}

/// The first switch or stance-knee unlock.
#[derive(Default)]
struct First(Option<f64>);

impl SimObserver for First {
    fn on_event(&mut self, e: &SimEvent) {
        let t = match *e {
            SimEvent::Switch { t, .. } => t,
            SimEvent::KneeUnlock {
                t,
                leg: Leg::Stance,
            } => t,
            _ => return,
        };
        self.0.get_or_insert(t);
    }
}

/// For 40 centres in [0.1, 0.3] s of the first step: the first event's time minus the
/// excursion's start (NaN if none), at the given resolution.
fn first_events(torque_bump: bool, graze_resolution: f64) -> Vec<(f64, Option<f64>)> {
    first_events_with(torque_bump, graze_resolution, false, true).0
}

/// [`first_events`], the probe declaring its bounds if `bounded`, the force guards
/// screened if `graze_forces`; also the guard evaluations of all the runs.
fn first_events_with(
    torque_bump: bool,
    graze_resolution: f64,
    bounded: bool,
    graze_forces: bool,
) -> (Vec<(f64, Option<f64>)>, u64) {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let options = SimOptions {
        tolerances: Tolerances {
            rtol: 1e-6,
            atol: 1e-8,
            h_max: 0.1,
            graze_resolution,
            ..Tolerances::default()
        },
        grazing_force_guards: graze_forces,
        ..SimOptions::default()
    };
    let mut evals = 0;
    let events = (0..40)
        .map(|k| {
            let centre = 0.1 + 0.2 * (k as f64 + 0.5) / 40.0;
            let mut walker = Walker::with_options(model.clone(), options).unwrap();
            let mut run =
                WalkProgress::from_initial(&model, FRAC_PI_6, 65f64.to_radians()).unwrap();
            let mut act = Probe {
                centre,
                torque_bump,
                bounded,
            };
            let mut seen = First::default();
            // Errors (a chattering knee after the bump) do not matter: the event came first.
            let _ = walker.step(&mut run, &mut act, &mut seen);
            evals += walker.integrator_stats().guard_evals;
            (centre, seen.0)
        })
        .collect();
    (events, evals)
}

#[test]
fn rate_bounds_skip_free_steps_and_keep_every_switch_excursion() {
    // Both runs without the force guards' screen, whose stage-gap samples every long
    // step needs whatever the bounds say, so that the counts compare the interpolant
    // screen alone.
    let (sampled, sampled_evals) = first_events_with(false, 1e-3, false, false);
    let (proven, proven_evals) = first_events_with(false, 1e-3, true, false);
    assert_eq!(proven, sampled);
    assert!(proven.iter().all(|(_, t)| t.is_some()));
    assert!(
        proven_evals < sampled_evals,
        "{proven_evals} guard evaluations with the bounds, {sampled_evals} without"
    );
}

#[test]
fn a_1_ms_excursion_of_a_switching_function_is_found_in_long_steps() {
    for (centre, t) in first_events(false, 1e-3) {
        let t = t.unwrap_or_else(|| panic!("missed the excursion at {centre}"));
        // The crossing t_c − 0.5 ms, located on the dense output (rtol 1e-6).
        assert!((t - (centre - 0.5e-3)).abs() < 1e-8, "{t} for {centre}");
    }
    let coarse = first_events(false, f64::INFINITY);
    assert!(
        coarse.iter().any(|(_, t)| t.is_none()),
        "the long steps must hide some"
    );
}

#[test]
fn a_stop_torque_flipped_by_a_narrow_bump_unlocks_the_knee_in_long_steps() {
    for (centre, t) in first_events(true, 1e-3) {
        let t = t.unwrap_or_else(|| panic!("missed the unlock at {centre}"));
        // The stop torque turns where the bump outweighs the hold (within 2 ms of t_c).
        assert!(t < centre && t > centre - 2e-3, "{t} for {centre}");
    }
    let coarse = first_events(true, f64::INFINITY);
    assert!(
        coarse.iter().any(|(_, t)| t.is_none()),
        "the long steps must hide some"
    );
}

/// The passive walker with nothing declared (torques not declared constant): the force
/// guards get no rate bound, so they are sampled at every 1 ms as without the proofs.
struct Undeclared;

impl Actuation for Undeclared {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques::ZERO
    }
}

/// The walk's observable record, step by step: every step's outcome and the state after
/// it, printed with shortest round-trip floats (so equal text is equal bits).
fn locked_walk<A: Actuation>(
    act: &mut A,
    theta: f64,
    omega: f64,
    steps: usize,
) -> (Vec<String>, u64) {
    let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
    let mut walker = Walker::with_options(model.clone(), SimOptions::default()).unwrap();
    let mut run = WalkProgress::from_initial(&model, theta, omega).unwrap();
    let mut record = Vec::new();
    for _ in 0..steps {
        let outcome = walker.step(&mut run, act, &mut ());
        record.push(format!("{outcome:?} {:?}", run.state));
        if !matches!(outcome, Ok(biped_dynamics::StepOutcome::HeelStrike(_))) {
            break;
        }
    }
    (record, walker.integrator_stats().guard_evals)
}

/// The force guards' rate bounds at walker level (model revision 5 with issue 24's
/// proofs): on the knee-locked passive walker every long step proves the stance lift-off
/// guard one-sided and skips its 1 ms samples; the walk (every heel strike, every state)
/// is the same, bit for bit, as the walk that samples every guard without proofs.
#[test]
fn force_guard_proofs_leave_the_knee_locked_walk_unchanged() {
    for (theta, omega) in [
        (0.5425492360, 1.0928668106),
        (0.50, 1.05),
        (0.56, 1.12),
        (0.53, 1.00),
    ] {
        let (proven, proven_evals) = locked_walk(&mut biped_dynamics::Passive, theta, omega, 40);
        let (sampled, sampled_evals) = locked_walk(&mut Undeclared, theta, omega, 40);
        // The force guards' samples are what the proofs skip (the kinematic guards are
        // proven from the walker's geometry either way).
        assert!(
            2 * proven_evals < sampled_evals,
            "{proven_evals} guard evaluations with the force proofs, {sampled_evals} without"
        );
        assert!(
            proven.len() > 1,
            "walks at least two steps from ({theta}, {omega})"
        );
        assert_eq!(proven, sampled, "from ({theta}, {omega})");
    }
}
