//! The `qpdw simulate` run, as a library call: the same loop over
//! [`WalkingEpisode::step`] as the command-line tool, with the same outcome names.

use biped_dynamics::{ModelParams, TrajectorySample, Variant};
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkSummary, WalkingEpisode};

use crate::core::BindError;

/// The arguments of `qpdw simulate`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulateArgs {
    /// Physical parameters (before the slope override).
    pub params: ModelParams,
    /// Model variant.
    pub variant: Variant,
    /// Initial inter-thigh angle θ \[rad\].
    pub theta: f64,
    /// Initial angular velocity ω \[rad/s\].
    pub omega: f64,
    /// Slope ε \[rad\], overriding the parameters' slope.
    pub slope: Option<f64>,
    /// Control vector (amp, dur, flex, ext).
    pub tau: [f64; 4],
    /// Step cap.
    pub max_steps: usize,
    /// Steps pushed by the paper's disturbance.
    pub disturb_steps: Vec<usize>,
    /// Trajectory sampling interval \[s\]; `None` records none.
    pub interval: Option<f64>,
}

/// What the run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulateOut {
    /// `max_steps`, a failure's name, or a numerical breakdown's reason (as the CLI).
    pub outcome: String,
    /// The card-§6 summary with every step record.
    pub summary: WalkSummary,
    /// The sampled trajectory (empty without an interval).
    pub trajectory: Vec<TrajectorySample>,
}

/// Runs one walk as `qpdw simulate` does.
pub fn simulate(args: &SimulateArgs) -> Result<SimulateOut, BindError> {
    let mut p = args.params;
    if let Some(s) = args.slope {
        p.slope = s;
    }
    let model = p.check(args.variant)?;
    let tau = ControlVector::from_array(args.tau)?;
    let mut ep = WalkingEpisode::new(model, args.theta, args.omega)?.with_disturbances(
        DisturbanceSchedule::on_steps(args.disturb_steps.iter().copied()),
    )?;
    if let Some(dt) = args.interval {
        ep = ep.with_trajectory(dt)?;
    }
    let outcome = ep.walk_to_end(tau, args.max_steps)?;
    Ok(SimulateOut {
        outcome,
        summary: ep.summary(),
        trajectory: ep.trajectory().to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args() -> SimulateArgs {
        SimulateArgs {
            params: ModelParams::default(),
            variant: Variant::KneeFree,
            theta: std::f64::consts::FRAC_PI_6,
            omega: 1.0,
            slope: None,
            tau: [0.724, 0.160, 0.565, 0.068],
            max_steps: 5,
            disturb_steps: vec![],
            interval: Some(0.05),
        }
    }

    #[test]
    fn matches_the_episode_walk() {
        let a = args();
        let out = simulate(&a).unwrap();
        let model = a.params.check(a.variant).unwrap();
        let tau = ControlVector::from_array(a.tau).unwrap();
        let reference = WalkingEpisode::new(model, a.theta, a.omega)
            .unwrap()
            .walk(tau, a.max_steps)
            .unwrap();
        assert_eq!(out.summary, reference);
        assert_eq!(out.outcome, reference.outcome.name());
        assert!(!out.trajectory.is_empty());
    }

    #[test]
    fn bad_inputs_are_errors_naming_the_field() {
        let mut a = args();
        a.theta = f64::NAN;
        assert!(simulate(&a).unwrap_err().to_string().contains("theta"));
        let mut a = args();
        a.tau[3] = -1.0;
        assert!(
            simulate(&a)
                .unwrap_err()
                .to_string()
                .contains("knee_extend")
        );
        let mut a = args();
        a.interval = Some(0.0);
        assert!(simulate(&a).unwrap_err().to_string().contains("interval"));
        let mut a = args();
        a.slope = Some(2.0);
        assert!(simulate(&a).unwrap_err().to_string().contains("slope"));
    }
}
