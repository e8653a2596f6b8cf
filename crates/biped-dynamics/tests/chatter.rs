//! The chattering checks of `SimOptions` (`chatter_events` within `chatter_window`, and
//! `max_events_per_step`), driven by a law whose switching function fires at known,
//! evenly spaced times. Written to kill mutants of `sim/` (docs/reliability.md,
//! mutation testing).

use biped_dynamics::integrate::{Direction, GuardSpec};
use biped_dynamics::{
    Actuation, ActuatorTorques, JointTorques, ModelParams, Observation, SimError, SimEvent,
    SimObserver, SimOptions, StepOutcome, StepStart, Variant, WalkProgress, Walker,
};
use std::f64::consts::FRAC_PI_6;

/// Knees held straight (pressed into their extension stops, so no knee event), and a
/// time threshold t − t_k (rising; the controller's kind of switching function) that
/// moves on to the next tick t_{k+1} each time it fires: ticks at t_k = (k − ½)s after
/// the step start for k = 1..=`ticks`, then inactive.
struct Ticks {
    spacing: f64,
    ticks: usize,
    fired: usize,
}

impl Ticks {
    fn new(spacing: f64, ticks: usize) -> Ticks {
        Ticks {
            spacing,
            ticks,
            fired: 0,
        }
    }

    /// The time of the k-th tick (k ≥ 1).
    fn crossing(&self, k: usize) -> f64 {
        (k as f64 - 0.5) * self.spacing
    }
}

impl Actuation for Ticks {
    fn begin_step(&mut self, _start: &StepStart, _obs: &Observation<'_>) {}
    fn torques(&self, _obs: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques {
            control: JointTorques {
                hip: 0.0,
                stance_knee: -1.0,
                swing_knee: -5.0,
            },
            disturbance: JointTorques::ZERO,
        }
    }
    fn num_switches(&self) -> usize {
        1
    }
    fn switch_spec(&self, _i: usize) -> GuardSpec {
        GuardSpec::new(Direction::Rising)
    }
    fn switch_functions(&self, obs: &Observation<'_>, out: &mut [f64]) {
        out[0] = if self.fired < self.ticks {
            obs.step_time() - self.crossing(self.fired + 1)
        } else {
            -1.0
        };
    }
    fn on_switch(&mut self, _i: usize, _obs: &Observation<'_>) {
        self.fired += 1;
    }
}

/// Times of the switch events.
#[derive(Default)]
struct Switches(Vec<f64>);

impl SimObserver for Switches {
    fn on_event(&mut self, e: &SimEvent) {
        if let SimEvent::Switch { t, .. } = e {
            self.0.push(*t);
        }
    }
}

/// A step under `ticks` from (π/6, 1 rad/s), started at t = 2 s (the dynamics are
/// autonomous: the same walk, shifted in time): its outcome, the switch times from the
/// step start, and that start.
fn run(ticks: &mut Ticks, options: SimOptions) -> (Result<StepOutcome, SimError>, Vec<f64>, f64) {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let mut run = WalkProgress::from_initial(&model, FRAC_PI_6, 1.0).unwrap();
    let start = 2.0;
    run.state.t = start;
    let mut walker = Walker::with_options(model, options).unwrap();
    let mut seen = Switches::default();
    let out = walker.step(&mut run, ticks, &mut seen);
    (out, seen.0.iter().map(|t| t - start).collect(), start)
}

/// The switch events are located at the ticks (to 1e-12 s, far below the spacing; the
/// times from the step start lose ~1e-16 s to the subtraction).
fn assert_at_crossings(ticks: &Ticks, seen: &[f64]) {
    for (k, t) in seen.iter().enumerate() {
        let expected = ticks.crossing(k + 1);
        assert!((t - expected).abs() < 1e-12, "event {k}: {t} vs {expected}");
    }
}

/// With N = `chatter_events`: events that close N intervals within the window end the
/// run at the event that closes them (event N + 1, N spacings after the first), before
/// it is handled; events spaced so that N − 1 intervals already exceed the window do
/// not.
#[test]
fn chattering_is_n_events_within_the_window() {
    let n = 8;
    let options = SimOptions {
        chatter_events: n,
        chatter_window: 1e-3,
        ..SimOptions::default()
    };
    // N spacings of 1e-4 s = 8e-4 s < 1e-3 s.
    let mut fast = Ticks::new(1e-4, 100);
    let (out, seen, start) = run(&mut fast, options);
    let Err(SimError::Chattering { t, count, window }) = out else {
        panic!("{out:?}")
    };
    assert_eq!((count, window), (n, 1e-3));
    // The run ends at event N + 1 before it is handled: the observer saw N switches.
    assert_eq!(seen.len(), n);
    assert_at_crossings(&fast, &seen);
    assert!((t - start - fast.crossing(n + 1)).abs() < 1e-12, "t = {t}");
    // N − 1 spacings of 1.5e-4 s = 1.05e-3 s > 1e-3 s: 60 events, no chattering.
    let mut slow = Ticks::new(1.5e-4, 60);
    let (out, seen, _) = run(&mut slow, options);
    assert!(out.is_ok(), "{out:?}");
    assert_eq!(seen.len(), 60, "{out:?}");
    assert_at_crossings(&slow, &seen);
}

/// More than `max_events_per_step` events in one step end it at the first event over
/// the cap, before it is handled, reporting the count and the time since the step
/// started; at the cap, the step goes on.
#[test]
fn events_per_step_are_capped() {
    let ticks = || Ticks::new(1e-3, 40);
    let cap = |max_events_per_step| SimOptions {
        max_events_per_step,
        ..SimOptions::default()
    };
    let (out, seen, _) = run(&mut ticks(), SimOptions::default());
    // Either way (a heel strike, or a failure at the touchdown) the step ends after
    // the ticks.
    let out = out.unwrap();
    let events = match out {
        StepOutcome::HeelStrike(rec) => rec.stats.events,
        StepOutcome::Failed(f) => f.stats.events,
    };
    assert_eq!(seen.len(), 40);
    assert_at_crossings(&ticks(), &seen);
    // Every tick is an event of the step, and the touchdown one more.
    assert!(events > 40, "{events} events");
    let (out_at_cap, _, _) = run(&mut ticks(), cap(events));
    assert_eq!(out_at_cap, Ok(out));
    let (out, seen, start) = run(&mut ticks(), cap(25));
    let Err(SimError::Chattering { t, count, window }) = out else {
        panic!("{out:?}")
    };
    // Event 26 ends the step before it is handled; the ticks seen are the ones before
    // it (the other events of the step are not ticks); the window is the time since
    // the step started.
    assert_eq!(count, 26);
    assert!(seen.len() <= 25, "{}", seen.len());
    assert_at_crossings(&ticks(), &seen);
    assert!(t > start + seen[seen.len() - 1], "t = {t}");
    assert!(
        t <= start + ticks().crossing(seen.len() + 1) + 1e-12,
        "t = {t}"
    );
    assert!(
        (window - (t - start)).abs() <= 1e-15 * t,
        "{window} vs {}",
        t - start
    );
}
