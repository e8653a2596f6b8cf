//! The observer contract of [`Walker::step`] and a guard that dips across zero inside
//! one integrator step (grazing detection, model §4 event accuracy). Written to kill
//! mutants of `sim/` (docs/reliability.md, mutation testing).

use biped_dynamics::integrate::{DenseStep, Direction, GuardSpec};
use biped_dynamics::{
    Actuation, ActuatorTorques, Model, ModelParams, Observation, Passive, STATE_DIM, SimEvent,
    SimObserver, StepOutcome, StepStart, Variant, WalkProgress, Walker,
};
use std::f64::consts::FRAC_PI_6;

/// Records every event and the time span of every dense step.
#[derive(Default, Debug, PartialEq)]
struct Recorder {
    events: Vec<SimEvent>,
    dense: Vec<(f64, f64)>,
}

impl SimObserver for Recorder {
    fn wants_dense(&self) -> bool {
        true
    }
    fn on_dense(&mut self, _model: &Model, dense: &DenseStep<STATE_DIM>, _roll_origin: f64) {
        self.dense.push((dense.t_start(), dense.t_end()));
    }
    fn on_event(&mut self, event: &SimEvent) {
        self.events.push(*event);
    }
}

/// One passive knee-free step from (π/6, 1 rad/s) on a fresh walker; the outcome and
/// the integrator's statistics.
fn passive_step<O: SimObserver>(
    observer: &mut O,
) -> (StepOutcome, biped_dynamics::integrate::Stats) {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let mut walker = Walker::new(model);
    let out = walker.step(&mut run, &mut Passive, observer).unwrap();
    (out, walker.integrator_stats())
}

/// Observing changes nothing but the cost: the same outcome with and without an
/// observer, dense interpolants for every accepted step only when the observer asks
/// (without one, only for the steps with an event candidate), and an observer behind a
/// `&mut` reference sees what it sees directly.
#[test]
fn observing_changes_the_cost_not_the_step() {
    let (blind, blind_stats) = passive_step(&mut ());
    assert!(matches!(blind, StepOutcome::HeelStrike(_)), "{blind:?}");
    assert!(
        blind_stats.dense_outputs < blind_stats.accepted_steps,
        "{blind_stats:?}"
    );
    let (by_ref, by_ref_stats) = passive_step(&mut &mut ());
    assert_eq!((by_ref, by_ref_stats), (blind, blind_stats));

    let mut direct = Recorder::default();
    let (seen, seen_stats) = passive_step(&mut direct);
    assert_eq!(seen, blind);
    assert!(seen_stats.dense_outputs >= seen_stats.accepted_steps);
    assert_eq!(direct.dense.len() as u64, seen_stats.accepted_steps);
    // The dense steps tile the step's time span; its last event is the heel strike.
    let StepOutcome::HeelStrike(rec) = seen else {
        unreachable!()
    };
    assert_eq!(direct.dense.first().map(|d| d.0), Some(0.0));
    assert_eq!(direct.dense.last().map(|d| d.1), Some(rec.t));
    assert!(direct.dense.windows(2).all(|w| w[0].1 == w[1].0));
    assert!(matches!(
        direct.events.last(),
        Some(SimEvent::HeelStrike { t, .. }) if *t == rec.t
    ));

    let mut through = Recorder::default();
    let (seen_through, through_stats) = passive_step(&mut &mut through);
    assert_eq!((seen_through, through_stats), (seen, seen_stats));
    assert_eq!(through, direct);
}

/// A torque-free law with one switching function g(t) = (t − t*)² − ε² (falling,
/// grazing): far side only for |t − t*| < ε, a dip much narrower than an integrator
/// step. Inactive (constant 1) once it has fired.
struct NarrowDip {
    t_star: f64,
    eps: f64,
    fired_at: Vec<f64>,
}

impl Actuation for NarrowDip {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques::ZERO
    }
    fn num_switches(&self) -> usize {
        1
    }
    fn switch_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::grazing(Direction::Falling)
    }
    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        out[0] = if self.fired_at.is_empty() {
            (obs.t - self.t_star).powi(2) - self.eps.powi(2)
        } else {
            1.0
        };
    }
    fn on_switch(&mut self, _i: usize, obs: &Observation<'_>) {
        self.fired_at.push(obs.t);
    }
}

/// A grazing guard that crosses its level and comes back within one integrator step
/// is located at its first zero t* − ε (model §4: such a crossing counts); the walk is
/// otherwise the passive one (the law has no torque).
#[test]
fn dip_inside_one_integrator_step_is_located() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let (passive, passive_stats) = passive_step(&mut ());
    let StepOutcome::HeelStrike(passive) = passive else {
        unreachable!()
    };
    // Integrator steps are far wider than the dip (2ε = 2 µs).
    let mean_step = passive.t / passive_stats.accepted_steps as f64;
    let (t_star, eps) = (0.37 * passive.t, 1e-6);
    assert!(mean_step > 1e3 * eps, "mean step {mean_step}");

    let mut law = NarrowDip {
        t_star,
        eps,
        fired_at: Vec::new(),
    };
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let mut walker = Walker::new(model);
    let mut obs = Recorder::default();
    let out = walker.step(&mut run, &mut law, &mut obs).unwrap();
    assert_eq!(law.fired_at.len(), 1, "{:?}", law.fired_at);
    // The first root of g, t* − ε, to well within an integrator step: the root finder's
    // final bracket is 4ε_mach·max(|t|, 1) ≈ 1e-15 s wide; 1e-12 s leaves room for the
    // rounding of g itself (|g'| = 2ε there).
    let t = law.fired_at[0];
    assert!(
        (t - (t_star - eps)).abs() <= 1e-12,
        "switch at {t}, expected {}",
        t_star - eps
    );
    let switches: Vec<_> = obs
        .events
        .iter()
        .filter(|e| matches!(e, SimEvent::Switch { .. }))
        .collect();
    assert_eq!(switches, [&SimEvent::Switch { t, index: 0 }]);
    // No torque: the same heel strike as the passive step, up to the integrator's
    // accuracy (the event restarts the integration at t).
    let StepOutcome::HeelStrike(rec) = out else {
        panic!("{out:?}")
    };
    assert!(
        (rec.t - passive.t).abs() < 1e-9,
        "{} vs {}",
        rec.t,
        passive.t
    );
}

/// A torque-free law with two identical time thresholds t − t_s (rising); each becomes
/// inactive (constant −1) once it has fired.
struct TwinThresholds {
    t_s: f64,
    fired: Vec<(usize, f64)>,
}

impl Actuation for TwinThresholds {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques::ZERO
    }
    fn num_switches(&self) -> usize {
        2
    }
    fn switch_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::new(Direction::Rising)
    }
    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        for (i, g) in out.iter_mut().enumerate() {
            let done = self.fired.iter().any(|&(j, _)| j == i);
            *g = if done { -1.0 } else { obs.t - self.t_s };
        }
    }
    fn on_switch(&mut self, i: usize, obs: &Observation<'_>) {
        self.fired.push((i, obs.t));
    }
}

/// Guards crossing at the same instant are all handled, in index order, at that
/// instant (not only the one that ended the segment).
#[test]
fn simultaneous_crossings_are_all_handled() {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let mut law = TwinThresholds {
        t_s: 0.05,
        fired: Vec::new(),
    };
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let mut obs = Recorder::default();
    Walker::new(model)
        .step(&mut run, &mut law, &mut obs)
        .unwrap();
    assert_eq!(law.fired.len(), 2, "{:?}", law.fired);
    let t = law.fired[0].1;
    assert!((t - 0.05).abs() <= 1e-12, "t = {t}");
    assert_eq!(law.fired, [(0, t), (1, t)]);
    let switches: Vec<_> = obs
        .events
        .iter()
        .filter(|e| matches!(e, SimEvent::Switch { .. }))
        .copied()
        .collect();
    assert_eq!(
        switches,
        [
            SimEvent::Switch { t, index: 0 },
            SimEvent::Switch { t, index: 1 }
        ]
    );
}

/// A constant extending torque `hold` that keeps the stance knee on its extension stop,
/// plus a smooth flexing bump `peak·sin²(π(s − s0)/width)` for step times s in
/// [s0, s0 + width]. While the knee is locked the stop absorbs both:
/// the motion (and so the integrator's error control) does not see it, only the stop
/// torque, a force guard, does: it dips through zero for part of the bump.
struct StanceKneeBump {
    hold: f64,
    s0: f64,
    width: f64,
    peak: f64,
}

impl Actuation for StanceKneeBump {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, obs: &Observation<'_>) -> ActuatorTorques {
        let x = (obs.step_time() - self.s0) / self.width;
        let mut u = ActuatorTorques::ZERO;
        u.control.stance_knee = -self.hold;
        if (0.0..=1.0).contains(&x) {
            u.control.stance_knee += self.peak * (std::f64::consts::PI * x).sin().powi(2);
        }
        u
    }
}

/// The first stance-knee unlock of one step under the bump, and the dense steps.
fn bump_step(bump: &mut StanceKneeBump, graze_forces: bool) -> (Option<f64>, Vec<(f64, f64)>) {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let options = biped_dynamics::SimOptions {
        grazing_force_guards: graze_forces,
        ..Default::default()
    };
    let mut walker = Walker::with_options(model, options).unwrap();
    let mut rec = Recorder::default();
    let _ = walker.step(&mut run, bump, &mut rec).unwrap();
    let unlock = rec.events.iter().find_map(|e| match e {
        SimEvent::KneeUnlock {
            t,
            leg: biped_dynamics::Leg::Stance,
        } => Some(*t),
        _ => None,
    });
    (unlock, rec.dense)
}

/// Model §4 (event accuracy) for a force guard: a stop torque that dips through zero and
/// back inside one integrator step unlocks the knee. The force guards are screened on
/// the step's stage states (`StageSampled::rhs_sampled`); without grazing detection of the
/// force guards the same dip is stepped over.
#[test]
fn a_stop_torque_dip_inside_one_integrator_step_unlocks_the_knee() {
    let mut bump = StanceKneeBump {
        hold: 30.0,
        s0: 0.132,
        width: 0.012,
        peak: 200.0,
    };
    let (missed, dense) = bump_step(&mut bump, false);
    assert_eq!(
        missed, None,
        "without force-guard grazing the dip is stepped over"
    );
    // ... because one integrator step covers the whole bump.
    assert!(
        dense
            .iter()
            .any(|&(a, b)| a < bump.s0 && b > bump.s0 + bump.width),
        "{dense:?}"
    );
    let (unlock, _) = bump_step(&mut bump, true);
    let t = unlock.expect("the dip is found");
    assert!(t > bump.s0 && t < bump.s0 + bump.width, "unlock at {t}");
}
