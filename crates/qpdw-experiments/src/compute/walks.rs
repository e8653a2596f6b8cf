//! The deterministic walking experiments: the passive knee walker (§4.1), the learned
//! gait (§4.2), its energy (§4.3), slopes and disturbances (§4.4).
//!
//! **Recovery** (Table 3, used everywhere) is only defined against a *periodic*
//! attractor: the undisturbed walk's heel strikes (θ_n, ω_n) are classified by
//! [`gait_analysis::classify`] ([`attractor_of`]); an aperiodic or unsettled walk has no
//! recovery count (`None`, null in JSON) and is not a stable gait. For a periodic walk of
//! period p with orbit θ*_0 … θ*_{p−1} (in walk order), a push acts during step k
//! (between heel strikes k and k + 1), and the walker has *recovered* after m steps when
//! θ_{k+m} is the first post-push θ_n from which the walk follows the orbit in its cyclic
//! order for a full period, each θ within [`RECOVERY_TOLERANCE`] of its orbit point
//! (phase-aware: any phase of the orbit, the next strikes the next points; cut short by
//! the next push or the walk's end). For p = 1 this is the first θ_n within the
//! tolerance of θ*. A walk that falls, or is pushed again, before that has not recovered
//! (`None` for that push). θ* (reported) is the mean θ_n over steps [`STEADY_FROM`]..

use biped_dynamics::{ModelParams, TrajectorySample, Variant};
use gait_analysis::{Attractor, AttractorSettings};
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

/// θ_n of the steady-state steps (n ≥ [`STEADY_FROM`]).
fn steady_tail(steps: &[StepPoint]) -> Vec<f64> {
    steps
        .iter()
        .filter(|p| p.n >= STEADY_FROM)
        .map(|p| p.theta)
        .collect()
}

/// Mean θ_n over the steady-state steps (n ≥ [`STEADY_FROM`]); `None` if too short.
pub fn steady_theta(steps: &[StepPoint]) -> Option<f64> {
    crate::infra::stats::mean(&steady_tail(steps))
}

/// Speed of a walk: distance / time \[m/s\] (`None` for a walk that took no time).
pub fn speed(walk: &WalkSummary) -> Option<f64> {
    (walk.end_time > 0.0).then(|| walk.distance / walk.end_time)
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
    /// What the undisturbed walk settled on ([`attractor_of`]).
    pub attractor: Attractor,
    /// Pushed walk.
    pub pushed: WalkSummary,
    /// The pushed steps.
    pub push_steps: Vec<usize>,
    /// Recovery steps after each push (an entry `None`: that push not recovered);
    /// `None` (null) as a whole when the undisturbed walk is not periodic.
    pub recovery: Option<Vec<Option<usize>>>,
    /// Mean recovery over the recovered pushes (`None` when none recovered or the walk is
    /// not periodic).
    pub mean_recovery: Option<f64>,
}

impl DisturbanceRun {
    /// Pushes recovered (0 for a walk that is not periodic).
    pub fn recovered(&self) -> usize {
        self.recovery
            .as_ref()
            .map_or(0, |r| r.iter().filter(|m| m.is_some()).count())
    }

    /// Mean recovery over the pushes when every push recovers, else `None`.
    pub fn recovery_of_all(&self) -> Option<f64> {
        let all: Vec<usize> = self
            .recovery
            .as_ref()?
            .iter()
            .copied()
            .collect::<Option<_>>()?;
        Some(all.iter().sum::<usize>() as f64 / all.len().max(1) as f64)
    }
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
    let steady = WalkingEpisode::new(model, theta, omega)?.walk(tau, max_steps)?;
    disturbance_of(params, theta, omega, tau, push_steps, max_steps, steady)
}

/// [`disturbance`] for an undisturbed walk already taken (`steady`: `tau` from (θ, ω)
/// under the cap `max_steps`): only the pushed walk is simulated.
pub fn disturbance_of(
    params: &ModelParams,
    theta: f64,
    omega: f64,
    tau: ControlVector,
    push_steps: &[usize],
    max_steps: usize,
    steady: WalkSummary,
) -> Result<DisturbanceRun, ExperimentError> {
    let model = params.check(Variant::KneeFree)?;
    let theta_star = steady_theta(&steady.steps);
    let attractor = attractor_of(&steady.steps)?;
    let pushed = WalkingEpisode::new(model, theta, omega)?
        .with_disturbances(DisturbanceSchedule::on_steps(push_steps.iter().copied()))?
        .walk(tau, max_steps)?;
    let recovery = attractor.is_periodic().then(|| {
        let orbit = attractor.orbit_theta();
        push_steps
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let next_push = push_steps.get(i + 1).copied().unwrap_or(usize::MAX);
                recovery_steps(&pushed.steps, k, next_push, &orbit)
            })
            .collect::<Vec<_>>()
    });
    let rec: Vec<f64> = recovery
        .iter()
        .flatten()
        .flatten()
        .map(|&m| m as f64)
        .collect();
    Ok(DisturbanceRun {
        tau,
        steady,
        theta_star,
        attractor,
        pushed,
        push_steps: push_steps.to_vec(),
        recovery,
        mean_recovery: crate::infra::stats::mean(&rec),
    })
}

/// The attractor of a walk: its heel strikes (θ_n, ω_n), n = 0, 1, …, classified by
/// [`gait_analysis::classify`] with the default settings (periods up to 16 to 1e-6;
/// a 50-step walk tests every period up to 16).
pub fn attractor_of(steps: &[StepPoint]) -> Result<Attractor, ExperimentError> {
    let points: Vec<[f64; 2]> = steps.iter().map(|p| [p.theta, p.omega]).collect();
    Ok(gait_analysis::classify(
        &points,
        &AttractorSettings::default(),
    )?)
}

/// Steps m ≥ 1 until the walk is back on the periodic `orbit` (θ*_0 … θ*_{p−1} in walk
/// order) after a push during step k: θ_{k+m} is the first θ_n from which p consecutive
/// heel strikes (fewer if the next push, at step `next_push`, or the walk's end comes
/// first) each lie within [`RECOVERY_TOLERANCE`] of the orbit point of their phase, for
/// some phase. `None` if the walk ends or is pushed again first, or the orbit is empty.
pub fn recovery_steps(
    steps: &[StepPoint],
    k: usize,
    next_push: usize,
    orbit: &[f64],
) -> Option<usize> {
    let p = orbit.len();
    let window: Vec<&StepPoint> = steps
        .iter()
        .filter(|s| s.n > k && s.n <= next_push)
        .collect();
    let follows = |i: usize, phase: usize| {
        window[i..]
            .iter()
            .take(p)
            .enumerate()
            .all(|(l, s)| (s.theta - orbit[(phase + l) % p]).abs() <= RECOVERY_TOLERANCE)
    };
    (0..window.len())
        .find(|&i| (0..p).any(|phase| follows(i, phase)))
        .map(|i| window[i].n - k)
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
    let tail = steady_tail(steps);
    Some(crate::infra::stats::max(&tail)? - crate::infra::stats::min(&tail)?)
}
