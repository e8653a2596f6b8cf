//! The step-to-step map (documented in the crate docs, section "The step-to-step map").

use biped_dynamics::integrate::Tolerances;
use biped_dynamics::{
    Actuation, Model, Passive, SimOptions, StepOutcome, StepRecord, Variant, WalkProgress, Walker,
};
use qpdw_control::{ControlVector, IntermittentController};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::section::{self, SectionState};

/// The torque law during the mapped steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// No torque at all (`biped_dynamics::Passive`).
    Passive,
    /// The model's intermittent controller (model §7) with the same τ on every step.
    Intermittent(ControlVector),
}

impl Control {
    /// The closed loop with control vector `tau` (checked ≥ 0).
    pub fn intermittent(tau: [f64; 4]) -> Result<Control, AnalysisError> {
        Ok(Control::Intermittent(ControlVector::from_array(tau)?))
    }
}

/// Integrator tolerances used for the analysis: ten times tighter than the simulator's
/// defaults (rtol 1e-11, atol 1e-13). The map is then accurate to about 1e-11 and smooth
/// (reproducible under small changes of x) to 1e-15…1e-13, so central differences reach
/// 1e-9 (see [`find_fixed_point`](crate::find_fixed_point)).
pub fn analysis_tolerances() -> Tolerances {
    Tolerances {
        rtol: 1e-11,
        atol: 1e-13,
        ..Tolerances::default()
    }
}

/// Simulator options for the analysis: the model's defaults with [`analysis_tolerances`].
pub fn analysis_options() -> SimOptions {
    SimOptions {
        tolerances: analysis_tolerances(),
        ..SimOptions::default()
    }
}

/// One evaluation of the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapStep {
    /// x_{n+1}.
    pub x: SectionState,
    /// The simulator's record of the step (duration, stumble flag, work, full state).
    pub record: StepRecord,
}

/// Counts the walker steps simulated through a [`StrideMap`] (one per [`StrideMap::step_run`]
/// call: a heel strike or a failure), so that a learner's model-based evaluations can be
/// charged for the simulation they spend. Clones share one count, and the count is atomic:
/// the Jacobian's parallel images all count.
#[derive(Clone, Debug, Default)]
pub struct StepCounter(Arc<AtomicU64>);

impl StepCounter {
    /// A counter at 0.
    pub fn new() -> StepCounter {
        StepCounter::default()
    }

    /// Steps counted so far.
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }

    fn add_one(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

/// The step-to-step map of one model under one torque law.
#[derive(Clone, Debug)]
pub struct StrideMap {
    model: Model,
    control: Control,
    options: SimOptions,
    /// Optional count of the steps simulated (not part of the map's identity).
    counter: Option<StepCounter>,
}

impl PartialEq for StrideMap {
    /// Two maps are equal when they compute the same function (the counter is ignored).
    fn eq(&self, other: &StrideMap) -> bool {
        self.model == other.model && self.control == other.control && self.options == other.options
    }
}

impl StrideMap {
    /// The map with [`analysis_options`].
    pub fn new(model: Model, control: Control) -> StrideMap {
        StrideMap {
            model,
            control,
            options: analysis_options(),
            counter: None,
        }
    }

    /// The same map, counting every step it simulates into `counter`.
    #[must_use]
    pub fn counting(mut self, counter: StepCounter) -> StrideMap {
        self.counter = Some(counter);
        self
    }

    /// The map with explicit simulator options (validated).
    pub fn with_options(
        model: Model,
        control: Control,
        options: SimOptions,
    ) -> Result<StrideMap, AnalysisError> {
        options.validate()?;
        Ok(StrideMap {
            model,
            control,
            options,
            counter: None,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The torque law.
    pub fn control(&self) -> Control {
        self.control
    }

    /// The simulator options.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// A fresh simulator for this map's model and options.
    pub fn walker(&self) -> Walker {
        Walker::with_options(self.model.clone(), self.options)
            .expect("options were validated when the map was built")
    }

    /// A fresh torque law for one run (the controller's phase machine starts clean).
    pub fn actuation(&self) -> Box<dyn Actuation> {
        match self.control {
            Control::Passive => Box::new(Passive),
            Control::Intermittent(tau) => {
                Box::new(IntermittentController::new(tau, self.model.variant()))
            }
        }
    }

    /// Runs one step of `run` with `walker` and this map's torque law, returning the
    /// simulator's outcome (for callers that walk many steps from model-§5 starts).
    pub fn step_run(
        &self,
        walker: &mut Walker,
        run: &mut WalkProgress,
        act: &mut dyn Actuation,
    ) -> Result<StepOutcome, AnalysisError> {
        if let Some(c) = &self.counter {
            c.add_one();
        }
        Ok(walker.step(run, &mut &mut *act, &mut ())?)
    }

    /// P(x): one step from section state `x`.
    pub fn apply(&self, x: &SectionState) -> Result<MapStep, AnalysisError> {
        let state = section::decode(&self.model, x)?;
        let mut run = WalkProgress {
            state,
            step_index: 0,
            started_by_stumble: false,
        };
        let mut walker = self.walker();
        let mut act = self.actuation();
        match self.step_run(&mut walker, &mut run, act.as_mut())? {
            StepOutcome::HeelStrike(record) => {
                let next = section::encode(&self.model, &record.state)?;
                Ok(MapStep { x: next, record })
            }
            StepOutcome::Failed(f) => Err(AnalysisError::StepFailed {
                x: [x[0], x[1], x[2]],
                failure: f.failure,
                steps: 0,
            }),
        }
    }

    /// P^k(x), with the records of the k steps.
    pub fn apply_k(&self, x: &SectionState, k: usize) -> Result<Vec<MapStep>, AnalysisError> {
        let mut out = Vec::with_capacity(k);
        let mut cur = *x;
        for i in 0..k {
            let step = self.apply(&cur).map_err(|e| match e {
                AnalysisError::StepFailed { x, failure, .. } => AnalysisError::StepFailed {
                    x,
                    failure,
                    steps: i,
                },
                other => other,
            })?;
            cur = step.x;
            out.push(step);
        }
        Ok(out)
    }

    /// P^k(x) only.
    pub fn image(&self, x: &SectionState, k: usize) -> Result<SectionState, AnalysisError> {
        Ok(self.apply_k(x, k)?.last().map_or(*x, |s| s.x))
    }

    /// Iterates the map up to `n` times from `x`, stopping early at a failure. Returns the
    /// orbit x_0 = x, x_1, … and the error that stopped it, if any.
    pub fn orbit(&self, x: &SectionState, n: usize) -> (Vec<SectionState>, Option<AnalysisError>) {
        let mut orbit = Vec::with_capacity(n + 1);
        orbit.push(*x);
        let mut cur = *x;
        for i in 0..n {
            match self.apply(&cur) {
                Ok(step) => {
                    cur = step.x;
                    orbit.push(cur);
                }
                Err(AnalysisError::StepFailed { x, failure, .. }) => {
                    return (
                        orbit,
                        Some(AnalysisError::StepFailed {
                            x,
                            failure,
                            steps: i,
                        }),
                    );
                }
                Err(e) => return (orbit, Some(e)),
            }
        }
        (orbit, None)
    }

    /// The variant of the model.
    pub fn variant(&self) -> Variant {
        self.model.variant()
    }
}
