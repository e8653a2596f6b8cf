//! The deterministic walking experiments: the passive knee walker (§4.1), the learned
//! gait (§4.2), its energy (§4.3), slopes and disturbances (§4.4).
//!
//! **Recovery** (Table 3, used everywhere): the *attractor* is the set of θ_n of the
//! undisturbed walk over steps [`STEADY_FROM`].. (one value for a period-1 gait, two
//! alternating values for a period-2 gait, which the learned gaits often are); a push
//! acts during step k (between heel strikes k and k + 1), and the walker has *recovered*
//! after m steps when θ_{k+m} is the first post-push θ_n within [`RECOVERY_TOLERANCE`]
//! of an attractor value. A walk that falls, or is pushed again, before that has not
//! recovered (reported as `None`). θ* (reported) is the attractor's mean.

use biped_dynamics::{ModelParams, TrajectorySample, Variant};
use qpdw_control::{
    ControlVector, DisturbanceSchedule, StepPoint, WalkSummary, WalkerEnvConfig, WalkingEpisode,
};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// Steady state starts at this step (earlier steps are the transient from (θˢ, ωˢ)).
pub const STEADY_FROM: usize = 10;

/// |θ_n − θ*| below which a pushed walker counts as recovered \[rad\].
pub const RECOVERY_TOLERANCE: f64 = 0.01;

/// A walk with its dense trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordedWalk {
    /// Slope \[rad\].
    pub slope: f64,
    /// Control vector (deterministic).
    pub tau: ControlVector,
    /// Summary (model §6 observables).
    pub summary: WalkSummary,
    /// Trajectory samples at `interval`.
    pub trajectory: Vec<TrajectorySample>,
    /// Sampling interval \[s\].
    pub interval: f64,
}

/// Runs the knee-free walker from (θ, ω) under `tau` for `max_steps` steps on the
/// parameters' slope, recording the trajectory every `interval` seconds.
pub fn recorded_walk(
    params: &ModelParams,
    theta: f64,
    omega: f64,
    tau: ControlVector,
    max_steps: usize,
    interval: f64,
    disturbances: DisturbanceSchedule,
) -> Result<RecordedWalk, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let mut ep = WalkingEpisode::new(model, theta, omega)?
        .with_disturbances(disturbances)?
        .with_trajectory(interval)?;
    let summary = ep.walk(tau, max_steps)?;
    Ok(RecordedWalk {
        slope: params.slope,
        tau,
        summary,
        trajectory: ep.trajectory().to_vec(),
        interval,
    })
}

/// Steps of the deterministic walks of the paper's figures (Fig. 6, 9, 11, 12).
pub const FIGURE_STEPS: usize = 50;

/// Trajectory sampling interval of the recorded walks \[s\] (the stick diagrams draw
/// every 50th sample: one frame every 50 ms).
pub const FIGURE_INTERVAL: f64 = 0.001;

/// The passive knee walker (τ = 0) from (θˢ, ωˢ) of `env`, 50 steps, recorded: the walk
/// of Fig. 6 and Fig. 7 (paper §4.1).
pub fn passive_walk(
    params: &ModelParams,
    env: &WalkerEnvConfig,
) -> Result<RecordedWalk, ExperimentError> {
    learned_gait(params, env, ControlVector::ZERO)
}

/// 50 deterministic steps of `tau` from (θˢ, ωˢ) of `env`, recorded: the learned gait of
/// Fig. 9 and Fig. 10 (paper §4.2).
pub fn learned_gait(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
) -> Result<RecordedWalk, ExperimentError> {
    recorded_walk(
        params,
        env.theta0,
        env.omega0,
        tau,
        FIGURE_STEPS,
        FIGURE_INTERVAL,
        DisturbanceSchedule::none(),
    )
}

/// Mean θ_n over the steady-state steps (n ≥ [`STEADY_FROM`]); `None` if too short.
pub fn steady_theta(steps: &[StepPoint]) -> Option<f64> {
    let tail: Vec<f64> = steps
        .iter()
        .filter(|p| p.n >= STEADY_FROM)
        .map(|p| p.theta)
        .collect();
    crate::stats::mean(&tail)
}

/// Energy (model §6, paper Table 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    /// Distance walked \[m\].
    pub distance: f64,
    /// W_act \[J\].
    pub w_act: f64,
    /// W_grav \[J\].
    pub w_grav: f64,
    /// c_mt = (W_act + W_grav)/(m g d).
    pub c_mt: Option<f64>,
    /// Actuator part W_act/(m g d).
    pub c_act: Option<f64>,
    /// Gravity part W_grav/(m g d) (= sin ε).
    pub c_grav: Option<f64>,
}

/// The cost of transport of a walk and its two parts.
pub fn energy(params: &ModelParams, s: &WalkSummary) -> Energy {
    let mgd = params.total_mass() * params.gravity * s.distance;
    let part = |w: f64| (s.distance > 0.0).then(|| w / mgd);
    Energy {
        distance: s.distance,
        w_act: s.w_act,
        w_grav: s.w_grav,
        c_mt: s.c_mt,
        c_act: part(s.w_act),
        c_grav: part(s.w_grav),
    }
}

/// One slope of the slope experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlopeRun {
    /// Slope ε \[rad\].
    pub slope: f64,
    /// The walk.
    pub summary: WalkSummary,
    /// Steady-state ⟨θ_n⟩.
    pub mean_theta: Option<f64>,
}

/// The learned controller on every slope of `slopes` (50-step cap by default).
pub fn slopes(
    params: &ModelParams,
    theta: f64,
    omega: f64,
    tau: ControlVector,
    slopes: &[f64],
    max_steps: usize,
) -> Result<Vec<SlopeRun>, ExperimentError> {
    use rayon::prelude::*;
    slopes
        .par_iter()
        .map(|&slope| {
            let p = ModelParams { slope, ..*params };
            let model = p.check(Variant::KneeFree)?;
            let summary = WalkingEpisode::new(model, theta, omega)?.walk(tau, max_steps)?;
            let mean_theta = steady_theta(&summary.steps);
            Ok(SlopeRun {
                slope,
                summary,
                mean_theta,
            })
        })
        .collect()
}

/// The slopes of Fig. 11 (paper §4.4) \[rad\].
pub const PAPER_SLOPES: [f64; 4] = [0.02, 0.03, 0.04, 0.05];

/// The slope experiment (Fig. 11 and the finer sweep).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlopeStudy {
    /// The paper's slopes [`PAPER_SLOPES`].
    pub main: Vec<SlopeRun>,
    /// ε = 0 … 0.08 in steps of 0.005.
    pub sweep: Vec<SlopeRun>,
}

/// `tau` from (θˢ, ωˢ) of `env` on the paper's four slopes and on a finer sweep
/// (50-step cap).
pub fn slope_study(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
) -> Result<SlopeStudy, ExperimentError> {
    let main = slopes(
        params,
        env.theta0,
        env.omega0,
        tau,
        &PAPER_SLOPES,
        FIGURE_STEPS,
    )?;
    let sweep_slopes: Vec<f64> = (0..=16).map(|i| 0.005 * i as f64).collect();
    let sweep = slopes(
        params,
        env.theta0,
        env.omega0,
        tau,
        &sweep_slopes,
        FIGURE_STEPS,
    )?;
    Ok(SlopeStudy { main, sweep })
}

/// A disturbance experiment: the same controller undisturbed and pushed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceRun {
    /// The controller.
    pub tau: ControlVector,
    /// Undisturbed walk.
    pub steady: WalkSummary,
    /// θ* (steady-state mean of the undisturbed walk).
    pub theta_star: Option<f64>,
    /// The attractor: steady-state θ_n values of the undisturbed walk.
    pub attractor: Vec<f64>,
    /// Pushed walk.
    pub pushed: WalkSummary,
    /// The pushed steps.
    pub push_steps: Vec<usize>,
    /// Recovery steps after each push (`None`: not recovered).
    pub recovery: Vec<Option<usize>>,
    /// Mean recovery over the recovered pushes.
    pub mean_recovery: Option<f64>,
}

/// Runs `tau` undisturbed and with the paper's push on `push_steps`.
pub fn disturbance(
    params: &ModelParams,
    theta: f64,
    omega: f64,
    tau: ControlVector,
    push_steps: &[usize],
    max_steps: usize,
) -> Result<DisturbanceRun, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let steady = WalkingEpisode::new(model.clone(), theta, omega)?.walk(tau, max_steps)?;
    let theta_star = steady_theta(&steady.steps);
    let attractor: Vec<f64> = steady
        .steps
        .iter()
        .filter(|p| p.n >= STEADY_FROM)
        .map(|p| p.theta)
        .collect();
    let pushed = WalkingEpisode::new(model, theta, omega)?
        .with_disturbances(DisturbanceSchedule::on_steps(push_steps.iter().copied()))?
        .walk(tau, max_steps)?;
    let recovery = push_steps
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let next_push = push_steps.get(i + 1).copied().unwrap_or(usize::MAX);
            recovery_steps(&pushed.steps, k, next_push, &attractor)
        })
        .collect::<Vec<_>>();
    let rec: Vec<f64> = recovery.iter().flatten().map(|&m| m as f64).collect();
    Ok(DisturbanceRun {
        tau,
        steady,
        theta_star,
        attractor,
        pushed,
        push_steps: push_steps.to_vec(),
        recovery,
        mean_recovery: crate::stats::mean(&rec),
    })
}

/// Steps m ≥ 1 until θ_{k+m} is back within [`RECOVERY_TOLERANCE`] of a value of the
/// `attractor`, for a push during step k; `None` if the walk ends or is pushed again (at
/// step `next_push`) first, or the attractor is empty.
pub fn recovery_steps(
    steps: &[StepPoint],
    k: usize,
    next_push: usize,
    attractor: &[f64],
) -> Option<usize> {
    let near = |theta: f64| {
        attractor
            .iter()
            .any(|a| (theta - a).abs() <= RECOVERY_TOLERANCE)
    };
    steps
        .iter()
        .filter(|p| p.n > k && p.n <= next_push)
        .find(|p| near(p.theta))
        .map(|p| p.n - k)
}

/// How far θ_n strays after a push during step k: Σ over the steps k < n ≤ `next_push` of
/// the distance of θ_n to the nearest value of the `attractor` \[rad\]. A continuous
/// measure of recovery (a fast, small recovery sums little), where [`recovery_steps`]
/// counts whole steps. `None` if the attractor is empty.
pub fn recovery_deviation(
    steps: &[StepPoint],
    k: usize,
    next_push: usize,
    attractor: &[f64],
) -> Option<f64> {
    let distance = |theta: f64| {
        attractor
            .iter()
            .map(|a| (theta - a).abs())
            .fold(f64::INFINITY, f64::min)
    };
    if attractor.is_empty() {
        return None;
    }
    Some(
        steps
            .iter()
            .filter(|p| p.n > k && p.n <= next_push)
            .map(|p| distance(p.theta))
            .sum(),
    )
}

/// Spread max − min of the steady-state θ_n (≈ 0 for a period-1 gait; the gap between
/// the two branches of a period-2 gait).
pub fn steady_spread(steps: &[StepPoint]) -> Option<f64> {
    let tail: Vec<f64> = steps
        .iter()
        .filter(|p| p.n >= STEADY_FROM)
        .map(|p| p.theta)
        .collect();
    Some(crate::stats::max(&tail)? - crate::stats::min(&tail)?)
}
