//! The walking episode: from an initial condition (θ, ω) of model §5 (or a full state,
//! for a model with a knee offset), one step at a time
//! under the intermittent controller, with the observables of model §6 (θ_n, ω_n, t_n,
//! x_n, steps walked, stumbles, distance, W_act, W_grav, W_dist, c_mt).

use biped_dynamics::{
    FailureRecord, FullState, Model, SimOptions, StepOutcome, StepRecord, TrajectoryRecorder,
    TrajectorySample, WalkProgress, Walker, Work,
};
use serde::{Deserialize, Serialize};

use biped_dynamics::Failure;

use crate::control_vector::ControlVector;
use crate::disturbance::DisturbanceSchedule;
use crate::error::ControlError;
use crate::intermittent::{IntermittentController, SwitchTimes};

/// One step's observables (model §6), as read right after the impact that starts it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepPoint {
    /// n (0 = the initial condition).
    pub n: usize,
    /// t_n \[s\].
    pub t: f64,
    /// θ_n \[rad\].
    pub theta: f64,
    /// ω_n \[rad/s\].
    pub omega: f64,
    /// x(H) \[m\].
    pub x_hip: f64,
    /// Whether heel strike n was a stumble (false for n = 0).
    pub stumble: bool,
}

/// A completed controlled step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlledStep {
    /// The dynamics' record of the step (post-impact state, work, impacts).
    pub record: StepRecord,
    /// The control vector applied during the step.
    pub tau: ControlVector,
    /// When the controller's phases switched.
    pub switches: SwitchTimes,
}

/// What one call of [`WalkingEpisode::step`] produced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[allow(clippy::large_enum_variant)]
pub enum StepResult {
    /// A heel strike: the walker goes on.
    Walked(ControlledStep),
    /// The step ended in a failure; the episode is over.
    Failed(FailureRecord),
}

/// How a walk ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WalkOutcome {
    /// Reached the step cap.
    MaxSteps,
    /// Failed.
    Failed(Failure),
}

impl WalkOutcome {
    /// The name used in JSON outputs (`max_steps`, `fall`, ...).
    pub fn name(self) -> &'static str {
        match self {
            WalkOutcome::MaxSteps => "max_steps",
            WalkOutcome::Failed(f) => f.name(),
        }
    }
}

/// Summary of a whole walk (model §6 observables).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WalkSummary {
    /// How it ended.
    pub outcome: WalkOutcome,
    /// Step 0 (the initial condition) and the state right after every heel strike.
    pub steps: Vec<StepPoint>,
    /// Successful heel strikes.
    pub steps_walked: usize,
    /// Stumbles among them.
    pub stumbles: usize,
    /// x(H) at the end minus x(H) at t = 0 \[m\].
    pub distance: f64,
    /// End time \[s\].
    pub end_time: f64,
    /// Actuator work W_act \[J\].
    pub w_act: f64,
    /// Gravity's work W_grav = m g d sin ε \[J\].
    pub w_grav: f64,
    /// Disturbance work W_dist (absolute) \[J\].
    pub w_dist: f64,
    /// Cost of transport (W_act + W_grav)/(m g d); `None` if d ≤ 0.
    pub c_mt: Option<f64>,
    /// Kinetic energy lost in impacts \[J\].
    pub impact_loss: f64,
    /// Knee-stop impacts whose ground impulse would have had to pull (model §4).
    pub pulling_knee_impacts: usize,
}

/// A walking episode under the intermittent controller.
#[derive(Clone, Debug)]
pub struct WalkingEpisode {
    walker: Walker,
    run: WalkProgress,
    controller: IntermittentController,
    x_start: f64,
    points: Vec<StepPoint>,
    work: Work,
    impact_loss: f64,
    pulling: usize,
    stumbles: usize,
    ended: Option<(WalkOutcome, f64, f64)>,
    recorder: Option<TrajectoryRecorder>,
}

impl WalkingEpisode {
    /// A new episode of `model` (its variant decides knee-locked or knee-free) from the
    /// model-§5 initial condition (θ, ω), with default simulation options.
    pub fn new(model: Model, theta: f64, omega: f64) -> Result<Self, ControlError> {
        Self::with_options(model, SimOptions::default(), theta, omega)
    }

    /// As [`WalkingEpisode::new`] with explicit simulation options.
    pub fn with_options(
        model: Model,
        options: SimOptions,
        theta: f64,
        omega: f64,
    ) -> Result<Self, ControlError> {
        let run = WalkProgress::from_initial(&model, theta, omega)?;
        Self::from_run(model, options, run)
    }

    /// A new episode from a caller-given full state in the convention of model §3
    /// (stance thigh, stance shank, swing thigh, swing shank angles and their rates),
    /// checked as model §5 says; the start for a model with a knee offset (κ_min ≠ 0).
    /// Default simulation options.
    pub fn from_full_state(model: Model, state: FullState) -> Result<Self, ControlError> {
        Self::from_full_state_with_options(model, SimOptions::default(), state)
    }

    /// As [`WalkingEpisode::from_full_state`] with explicit simulation options.
    pub fn from_full_state_with_options(
        model: Model,
        options: SimOptions,
        state: FullState,
    ) -> Result<Self, ControlError> {
        let run = WalkProgress::from_full_state(&model, &state)?;
        Self::from_run(model, options, run)
    }

    fn from_run(
        model: Model,
        options: SimOptions,
        run: WalkProgress,
    ) -> Result<Self, ControlError> {
        let variant = model.variant();
        let walker = Walker::with_options(model, options)?;
        let s = run.state;
        let x_start = s.hip(walker.model())[0];
        let point = StepPoint {
            n: 0,
            t: s.t,
            theta: s.theta(),
            omega: s.omega(walker.model()),
            x_hip: x_start,
            stumble: false,
        };
        Ok(WalkingEpisode {
            walker,
            run,
            controller: IntermittentController::new(ControlVector::ZERO, variant),
            x_start,
            points: vec![point],
            work: Work::default(),
            impact_loss: 0.0,
            pulling: 0,
            stumbles: 0,
            ended: None,
            recorder: None,
        })
    }

    /// Disturbs the steps of `schedule` (paper §4.4).
    pub fn with_disturbances(
        mut self,
        schedule: DisturbanceSchedule,
    ) -> Result<Self, ControlError> {
        schedule.push.validate()?;
        self.controller = self.controller.with_disturbances(schedule);
        Ok(self)
    }

    /// Records every link's position every `interval` seconds (for stick diagrams and
    /// plots). Without it no interpolant is built.
    pub fn with_trajectory(mut self, interval: f64) -> Result<Self, ControlError> {
        if !(interval.is_finite() && interval > 0.0) {
            return Err(ControlError::InvalidConfig {
                field: "interval",
                value: interval,
                reason: "must be finite and > 0",
            });
        }
        self.recorder = Some(TrajectoryRecorder::new(interval));
        Ok(self)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.walker.model()
    }

    /// The current run (state and step index).
    pub fn run(&self) -> &WalkProgress {
        &self.run
    }

    /// Observables so far: step 0 and every heel strike.
    pub fn points(&self) -> &[StepPoint] {
        &self.points
    }

    /// The latest observables (θ_n, ω_n, ...).
    pub fn current(&self) -> StepPoint {
        *self.points.last().expect("step 0 is always present")
    }

    /// Whether the episode has ended in a failure.
    pub fn has_failed(&self) -> bool {
        matches!(self.ended, Some((WalkOutcome::Failed(_), _, _)))
    }

    /// Recorded trajectory samples (empty without [`WalkingEpisode::with_trajectory`]).
    pub fn trajectory(&self) -> &[TrajectorySample] {
        self.recorder.as_ref().map_or(&[], |r| r.samples())
    }

    /// Runs one step with control vector `tau`.
    pub fn step(&mut self, tau: ControlVector) -> Result<StepResult, ControlError> {
        let tau = tau.check()?;
        if self.has_failed() {
            return Err(ControlError::InvalidConfig {
                field: "step",
                value: self.run.step_index as f64,
                reason: "the episode has already failed",
            });
        }
        self.controller.set_tau(tau);
        let outcome = match self.recorder.as_mut() {
            Some(rec) => self.walker.step(&mut self.run, &mut self.controller, rec),
            None => self
                .walker
                .step(&mut self.run, &mut self.controller, &mut ()),
        }?;
        Ok(match outcome {
            StepOutcome::HeelStrike(record) => {
                self.work = self.work.plus(record.work);
                self.impact_loss += record.stats.impact_loss;
                self.pulling += record.stats.pulling_knee_impacts;
                self.stumbles += usize::from(record.stumble);
                self.points.push(StepPoint {
                    n: record.index,
                    t: record.t,
                    theta: record.theta,
                    omega: record.omega,
                    x_hip: record.x_hip,
                    stumble: record.stumble,
                });
                StepResult::Walked(ControlledStep {
                    record,
                    tau,
                    switches: self.controller.switch_times(),
                })
            }
            StepOutcome::Failed(f) => {
                self.work = self.work.plus(f.work);
                self.impact_loss += f.stats.impact_loss;
                self.pulling += f.stats.pulling_knee_impacts;
                self.ended = Some((WalkOutcome::Failed(f.failure), f.t, f.x_hip));
                StepResult::Failed(f)
            }
        })
    }

    /// Runs the deterministic controller `tau` until `max_steps` heel strikes or a
    /// failure, and summarises the walk.
    pub fn walk(
        &mut self,
        tau: ControlVector,
        max_steps: usize,
    ) -> Result<WalkSummary, ControlError> {
        while !self.has_failed() && self.points.len() <= max_steps {
            self.step(tau)?;
        }
        Ok(self.summary())
    }

    /// Like [`WalkingEpisode::walk`], but a numerical breakdown of the simulator ends the
    /// walk as a failure would, instead of an error: returns how the walk ended
    /// (`max_steps`, a failure's name such as `fall` or `scuff`, or the breakdown's name
    /// such as `chattering`). The run of `qpdw simulate` and of the Python `simulate`.
    pub fn walk_to_end(
        &mut self,
        tau: ControlVector,
        max_steps: usize,
    ) -> Result<String, ControlError> {
        while self.points.len() <= max_steps {
            match self.step(tau) {
                Ok(StepResult::Walked(_)) => {}
                Ok(StepResult::Failed(f)) => return Ok(f.failure.name().to_string()),
                Err(ControlError::Sim(e)) => return Ok(e.reason_name().to_string()),
                Err(e) => return Err(e),
            }
        }
        Ok("max_steps".to_string())
    }

    /// Summary of the walk so far (model §6). If it has not failed, it ends at the last
    /// heel strike.
    pub fn summary(&self) -> WalkSummary {
        let last = self.current();
        let (outcome, end_time, x_end) =
            self.ended
                .unwrap_or((WalkOutcome::MaxSteps, last.t, last.x_hip));
        let model = self.walker.model();
        let p = model.params();
        let distance = x_end - self.x_start;
        let mg = model.total_mass() * p.gravity;
        let w_grav = mg * distance * p.slope.sin();
        let w_act = self.work.actuator;
        let c_mt = (distance > 0.0 && mg > 0.0).then(|| (w_act + w_grav) / (mg * distance));
        WalkSummary {
            outcome,
            steps: self.points.clone(),
            steps_walked: self.points.len() - 1,
            stumbles: self.stumbles,
            distance,
            end_time,
            w_act,
            w_grav,
            w_dist: self.work.disturbance,
            c_mt,
            impact_loss: self.impact_loss,
            pulling_knee_impacts: self.pulling,
        }
    }

    /// Work done so far (actuator, disturbance, signed joint work).
    pub fn work(&self) -> Work {
        self.work
    }
}

/// One deterministic walk: `model` from (θ, ω) under `tau` for at most `max_steps`
/// steps, with optional disturbances.
pub fn walk(
    model: Model,
    theta: f64,
    omega: f64,
    tau: ControlVector,
    max_steps: usize,
    disturbances: DisturbanceSchedule,
) -> Result<WalkSummary, ControlError> {
    WalkingEpisode::new(model, theta, omega)?
        .with_disturbances(disturbances)?
        .walk(tau, max_steps)
}
