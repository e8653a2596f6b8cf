//! One controlled walk with a fixed control vector, as `qpdw simulate` runs it: the
//! settings ([`SimulateSpec`]), the run ([`simulate`]) and the record it returns
//! ([`SimulationRecord`], the object `qpdw simulate --json` prints), so library users get
//! the same record the command line prints. [`walk`] is the same run with everything the
//! episode observed (the whole summary, and the sampled trajectory when asked): the
//! Python binding's `qpdw.simulate` returns it.

use biped_dynamics::{Accuracy, FullState, ModelParams, SimOptions, TrajectorySample, Variant};
use qpdw_control::{ControlVector, DisturbanceSchedule, StepPoint, WalkSummary, WalkingEpisode};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// How a walk starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// The model-§5 (θ, ω) start (κ_min = 0 only).
    ThetaOmega {
        /// Inter-thigh angle θ \[rad\].
        theta: f64,
        /// Angular velocity ω about the stance contact \[rad/s\].
        omega: f64,
    },
    /// A full state in the model-§3 convention.
    Full(FullState),
}

/// Settings of one walk.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulateSpec {
    /// Knee-locked or knee-free.
    pub variant: Variant,
    /// Simulator accuracy.
    pub accuracy: Accuracy,
    /// The start.
    pub start: Start,
    /// Slope ε \[rad\] instead of the parameters' (None: keep it).
    pub slope: Option<f64>,
    /// The control vector applied at every step.
    pub tau: ControlVector,
    /// Step cap: the walk ends after this many heel strikes.
    pub max_steps: usize,
    /// Steps that receive the paper's hip push.
    pub disturb_steps: Vec<usize>,
}

/// One heel strike of a [`SimulationRecord`] (n = 0: the start). Fields in alphabetical
/// order: the order `qpdw simulate --json` has always printed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimulatedStep {
    /// n (0 = the initial condition).
    pub n: usize,
    /// ω_n \[rad/s\].
    pub omega: f64,
    /// Whether heel strike n was a stumble.
    pub stumble: bool,
    /// t_n \[s\].
    pub t: f64,
    /// θ_n \[rad\].
    pub theta: f64,
    /// x(H) \[m\].
    pub x_hip: f64,
}

impl From<&StepPoint> for SimulatedStep {
    fn from(p: &StepPoint) -> Self {
        SimulatedStep {
            n: p.n,
            omega: p.omega,
            stumble: p.stumble,
            t: p.t,
            theta: p.theta,
            x_hip: p.x_hip,
        }
    }
}

/// What one walk gives: the object `qpdw simulate --json` prints (fields in
/// alphabetical order, as it has always printed them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimulationRecord {
    /// Cost of transport (model §6; None when the walker did not move forward).
    pub c_mt: Option<f64>,
    /// Distance walked along the slope \[m\].
    pub distance: f64,
    /// `max_steps`, a failure's name (`fall`, `scuff`, ...) or a numerical breakdown's.
    pub outcome: String,
    /// Every heel strike, the start first.
    pub steps: Vec<SimulatedStep>,
    /// Heel strikes that were stumbles.
    pub stumbles: usize,
    /// Actuator work W_act \[J\].
    pub w_act: f64,
    /// Disturbance work W_dist \[J\].
    pub w_dist: f64,
    /// Gravity's work W_grav \[J\].
    pub w_grav: f64,
    /// Successful heel strikes (not in the JSON: it is `steps.len() − 1` for a walk that
    /// did not end in `no_lift_off`).
    #[serde(skip)]
    pub steps_walked: usize,
}

/// One walk as [`simulate`] runs it, with all the episode observed.
#[derive(Clone, Debug, PartialEq)]
pub struct Walk {
    /// `max_steps`, a failure's name or a numerical breakdown's (as the record's).
    pub outcome: String,
    /// The model-§6 summary with every step.
    pub summary: WalkSummary,
    /// The trajectory sampled every `trajectory` seconds (empty without).
    pub trajectory: Vec<TrajectorySample>,
}

/// Walks `spec` on the walker of `params`: steps until the cap or the first failure; a
/// numerical breakdown ends the walk too, named in the outcome, as a failure would.
pub fn simulate(
    params: &ModelParams,
    spec: &SimulateSpec,
) -> Result<SimulationRecord, ExperimentError> {
    let w = walk(params, spec, None)?;
    let s = w.summary;
    Ok(SimulationRecord {
        c_mt: s.c_mt,
        distance: s.distance,
        outcome: w.outcome,
        steps: s.steps.iter().map(SimulatedStep::from).collect(),
        stumbles: s.stumbles,
        w_act: s.w_act,
        w_dist: s.w_dist,
        w_grav: s.w_grav,
        steps_walked: s.steps_walked,
    })
}

/// The walk of [`simulate`], its trajectory sampled every `trajectory` seconds when
/// given (finite, > 0; the caller bounds the number of samples).
pub fn walk(
    params: &ModelParams,
    spec: &SimulateSpec,
    trajectory: Option<f64>,
) -> Result<Walk, ExperimentError> {
    let mut p = *params;
    if let Some(s) = spec.slope {
        p.slope = s;
    }
    let model = p.check(spec.variant)?;
    let options = SimOptions::with_accuracy(spec.accuracy);
    let episode = match spec.start {
        Start::ThetaOmega { theta, omega } => {
            WalkingEpisode::with_options(model, options, theta, omega)
        }
        Start::Full(full) => WalkingEpisode::from_full_state_with_options(model, options, full),
    };
    let pushes = DisturbanceSchedule::on_steps(spec.disturb_steps.iter().copied());
    let mut ep = episode?.with_disturbances(pushes)?;
    if let Some(dt) = trajectory {
        ep = ep.with_trajectory(dt)?;
    }
    let outcome = ep.walk_to_end(spec.tau, spec.max_steps)?;
    Ok(Walk {
        outcome,
        summary: ep.summary(),
        trajectory: ep.trajectory().to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(tau: [f64; 4], max_steps: usize) -> SimulateSpec {
        SimulateSpec {
            variant: Variant::KneeFree,
            accuracy: Accuracy::Default,
            start: Start::ThetaOmega {
                theta: std::f64::consts::FRAC_PI_6,
                omega: 65f64.to_radians(),
            },
            slope: None,
            tau: ControlVector::from_array(tau).unwrap(),
            max_steps,
            disturb_steps: vec![],
        }
    }

    #[test]
    fn the_record_is_the_episode_walked_step_by_step() {
        let params = ModelParams::default();
        let s = spec([1.0, 0.2, 0.9, 0.5], 8);
        let r = simulate(&params, &s).unwrap();
        let model = params.check(Variant::KneeFree).unwrap();
        let Start::ThetaOmega { theta, omega } = s.start else {
            unreachable!()
        };
        let mut ep = WalkingEpisode::new(model, theta, omega).unwrap();
        let summary = ep.walk(s.tau, s.max_steps).unwrap();
        assert_eq!(r.steps.len(), summary.steps.len());
        for (a, b) in r.steps.iter().zip(&summary.steps) {
            assert_eq!(a, &SimulatedStep::from(b));
        }
        assert_eq!(r.steps_walked, summary.steps_walked);
        assert_eq!(r.distance.to_bits(), summary.distance.to_bits());
    }

    #[test]
    fn the_walk_samples_its_trajectory_and_names_bad_inputs() {
        let params = ModelParams::default();
        let s = spec([0.724, 0.160, 0.565, 0.068], 5);
        let w = walk(&params, &s, Some(0.05)).unwrap();
        let plain = walk(&params, &s, None).unwrap();
        assert!(plain.trajectory.is_empty());
        assert_eq!(w.summary, plain.summary, "recording changes nothing");
        assert_eq!(w.outcome, simulate(&params, &s).unwrap().outcome);
        let end = w.summary.end_time;
        let last = w.trajectory.last().expect("samples").t;
        assert!(
            last <= end + 1e-12 && end - last < 0.05 + 1e-12,
            "{last} {end}"
        );
        for (k, sample) in w.trajectory.iter().enumerate() {
            approx::assert_relative_eq!(sample.t, k as f64 * 0.05, epsilon = 1e-12);
        }
        let e = walk(&params, &s, Some(0.0)).unwrap_err().to_string();
        assert!(e.contains("interval"), "{e}");
        let bad_slope = SimulateSpec {
            slope: Some(2.0),
            ..s.clone()
        };
        let e = walk(&params, &bad_slope, None).unwrap_err().to_string();
        assert!(e.contains("slope"), "{e}");
        let bad_start = SimulateSpec {
            start: Start::ThetaOmega {
                theta: f64::NAN,
                omega: 1.0,
            },
            ..s
        };
        let e = walk(&params, &bad_start, None).unwrap_err().to_string();
        assert!(e.contains("theta"), "{e}");
    }

    #[test]
    fn the_json_record_has_the_documented_fields() {
        let r = simulate(&ModelParams::default(), &spec([0.0; 4], 5)).unwrap();
        assert_ne!(r.outcome, "max_steps", "the passive knee walker fails");
        let v: serde_json::Value = serde_json::to_value(&r).unwrap();
        let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
        let expected = [
            "c_mt", "distance", "outcome", "steps", "stumbles", "w_act", "w_dist", "w_grav",
        ];
        assert_eq!(keys, expected);
        let step = v["steps"][0].as_object().unwrap();
        let step_keys: Vec<&String> = step.keys().collect();
        assert_eq!(step_keys, ["n", "omega", "stumble", "t", "theta", "x_hip"]);
        // The record prints its fields in sorted order, as the CLI's earlier ad-hoc JSON
        // object (a sorted map) did: the text is that of the sorted value.
        let text = serde_json::to_string(&r).unwrap();
        assert_eq!(text, serde_json::to_string(&v).unwrap());
    }
}
