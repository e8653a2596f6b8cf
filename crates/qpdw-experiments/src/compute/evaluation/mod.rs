//! The deterministic evaluation of a controller τ̄ that selects and steers: steps walked
//! from (θˢ, ωˢ) (cap [`EVALUATION_CAP`]), then, for a τ̄ that walks the cap, survival of
//! and recovery from the card's pushes and the spectral radius of its gait, folded into
//! one score ([`score_controller_with`]), with the walker steps it simulated.
//!
//! The lowest layer of the experiments' learning side: the training run, the cost
//! study, the stability study and the baselines all depend down on it, and it on none
//! of them. [`gait`] finds a fixed τ's gait and says whether it is a stable walker;
//! [`polish`] is the model-based local search on the spectral radius.

pub mod descent;
pub mod energy;
pub mod gait;
pub mod polish;
pub mod pushed;
pub mod stability_descent;

pub use energy::{EnergyMeasure, EnergyTerm};

use biped_dynamics::Model;
use gait_analysis::StepCounter;
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkerEnvConfig, WalkingEpisode, walk};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::walks;

/// Step cap of the deterministic evaluations (the "walks 50 steps").
pub const EVALUATION_CAP: usize = 50;

/// Walker steps a walk simulated: its heel strikes, plus the step that failed.
pub fn steps_simulated(summary: &qpdw_control::WalkSummary) -> u64 {
    summary.steps_walked as u64
        + u64::from(matches!(
            summary.outcome,
            qpdw_control::WalkOutcome::Failed(_)
        ))
}

/// The weights of [`score_controller`] and the optional model-based polish of the selected
/// controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvaluationConfig {
    /// Score weight of surviving the pushes.
    pub pushed_weight: f64,
    /// Score weight of a fast recovery.
    pub recovery_weight: f64,
    /// Score weight of a small spectral radius.
    pub radius_weight: f64,
    /// Spectral radius at and below which the radius term is full (0: every decrease of
    /// ρ down to 0 still counts).
    pub saturating_radius: f64,
    /// Nelder–Mead iterations on the spectral radius from the selected τ̄ after training
    /// (0: none; the returned controller is then the learner's own).
    pub polish_iterations: usize,
    /// Pushes of the evaluation's pushed walk: on steps 10, 20, …, 10·count (1 to 4;
    /// 4 is the card's Table-3 test that the final judgement uses); the pushed walk
    /// ends 10 steps after the last one.
    pub push_count: usize,
    /// Score weight of a small deviation after the pushes
    /// ([`walks::recovery_deviation`], a continuous measure of recovery; 0: not scored).
    pub deviation_weight: f64,
    /// The energy term ([`EnergyTerm`]: less actuator work per metre scores higher,
    /// for a stable gait at the speed floor); `None`: energy is not scored (and not
    /// written out).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergyTerm>,
    /// Nelder–Mead iterations of the model-based stability descent from each new best
    /// that walks the cap but is not yet a stable gait ([`stability_descent::stability_descent`]; 0: none,
    /// and then not written out).
    #[serde(skip_serializing_if = "is_zero")]
    pub stability_descent: usize,
    /// Score credit of a stable gait (0: none, and then not written out): added in full
    /// when the evaluation's own walks make τ̄ a stable gait
    /// ([`stability_descent::is_stable_score`]: the cap walked on a periodic gait that
    /// recovers from the pushes in ≤ 2.5 steps on average). With it, every stable gait
    /// scores at least [`stable_gait_floor`](Self::stable_gait_floor) and, for a credit
    /// larger than the other terms can add to a gait that is not one, every other
    /// evaluation less: the score alone tells a settling rule whether the best is a
    /// stable gait.
    #[serde(skip_serializing_if = "is_zero_weight")]
    pub stable_weight: f64,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_weight(w: &f64) -> bool {
    *w == 0.0
}

impl Default for EvaluationConfig {
    /// The first stable learner's weights (0.2, 0.5, 0.29, ρ_s = 0.5), no polish.
    fn default() -> Self {
        EvaluationConfig {
            pushed_weight: SCORE_PUSHED,
            recovery_weight: SCORE_RECOVERY,
            radius_weight: SCORE_RADIUS,
            saturating_radius: SATURATING_RADIUS,
            polish_iterations: 0,
            push_count: EVALUATION_PUSHES.len(),
            deviation_weight: 0.0,
            energy: None,
            stability_descent: 0,
            stable_weight: 0.0,
        }
    }
}

impl EvaluationConfig {
    /// The stable preset's evaluation: recovery from the card's four pushes weighted most
    /// (0.65), the spectral radius 0.25 without saturation (ρ_s = 0: every decrease
    /// counts), push survival 0.09; no polish.
    pub fn stable() -> Self {
        EvaluationConfig {
            pushed_weight: 0.09,
            recovery_weight: 0.65,
            radius_weight: 0.25,
            saturating_radius: 0.0,
            polish_iterations: 0,
            push_count: 4,
            deviation_weight: 0.0,
            energy: None,
            stability_descent: 0,
            stable_weight: 0.0,
        }
    }

    /// The efficient preset's evaluation: the stable one's tests with smaller weights
    /// (push survival 0.05, recovery 0.3, radius 0.15) beside the energy term
    /// ([`EnergyTerm::default`], weight 0.45), so that among stable gaits the cheaper
    /// one wins.
    pub fn efficient() -> Self {
        EvaluationConfig {
            pushed_weight: 0.05,
            recovery_weight: 0.3,
            radius_weight: 0.15,
            energy: Some(EnergyTerm {
                descent_iterations: 25,
                ..EnergyTerm::default()
            }),
            ..EvaluationConfig::stable()
        }
    }

    /// The lowest score of a stable gait: the cap, the stable-gait credit and the
    /// recovery term at the stable-gait test's mean recovery
    /// ([`STABLE_RECOVERY`](stability_descent::STABLE_RECOVERY) steps); push
    /// survival, the radius and energy may add to it.
    pub fn stable_gait_floor(&self) -> f64 {
        let recovery = stability_descent::STABLE_RECOVERY;
        EVALUATION_CAP as f64
            + self.stable_weight
            + self.recovery_weight * (RECOVERY_CAP - recovery) / (RECOVERY_CAP - 1.0)
    }

    /// The adaptive preset's evaluation: the stable one's tests at 0.6 of their weights
    /// (push survival 0.054, recovery 0.39, radius 0.15) beside a stable-gait credit of
    /// 0.4 ([`stable_weight`](Self::stable_weight)), and the stability descent (25
    /// iterations). A gait that is not a stable gait scores at most 50.52, every stable
    /// gait at least [`stable_gait_floor`](Self::stable_gait_floor), 50.725: a settling
    /// rule on the score settles exactly on stable gaits, which the stable preset's
    /// weights cannot promise (a gait recovering in 3 steps with ρ < 0.47 outscores one
    /// recovering in 2.5 with ρ = 0.5).
    pub fn adaptive() -> Self {
        let stable = EvaluationConfig::stable();
        EvaluationConfig {
            pushed_weight: 0.6 * stable.pushed_weight,
            recovery_weight: 0.6 * stable.recovery_weight,
            radius_weight: 0.6 * stable.radius_weight,
            stable_weight: 0.4,
            stability_descent: 25,
            ..stable
        }
    }

    /// The largest credit the energy term can give (0 without one).
    fn energy_weight(&self) -> f64 {
        self.energy.map_or(0.0, |e| e.weight)
    }

    /// Validates the weights: each finite and ≥ 0, summing to less than 1 (so one more
    /// step walked always outranks them), and 0 ≤ ρ_s < 1.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let weights = [
            ("evaluation.pushed_weight", self.pushed_weight),
            ("evaluation.recovery_weight", self.recovery_weight),
            ("evaluation.radius_weight", self.radius_weight),
            ("evaluation.deviation_weight", self.deviation_weight),
            ("evaluation.energy.weight", self.energy_weight()),
            ("evaluation.stable_weight", self.stable_weight),
        ];
        for (field, w) in weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(ExperimentError::Config {
                    field,
                    reason: format!("{w} is not a finite weight ≥ 0"),
                });
            }
        }
        let sum: f64 = weights.iter().map(|w| w.1).sum();
        if sum >= 1.0 {
            return Err(ExperimentError::Config {
                field: "evaluation.radius_weight",
                reason: format!("the weights sum to {sum}, not below 1"),
            });
        }
        if let Some(e) = &self.energy {
            e.validate()?;
        }
        if !(1..=4).contains(&self.push_count) {
            return Err(ExperimentError::Config {
                field: "evaluation.push_count",
                reason: format!("{} is not in 1..=4", self.push_count),
            });
        }
        if !(0.0..1.0).contains(&self.saturating_radius) {
            return Err(ExperimentError::Config {
                field: "evaluation.saturating_radius",
                reason: format!("{} is not in [0, 1)", self.saturating_radius),
            });
        }
        Ok(())
    }
}

/// One deterministic evaluation of a controller τ̄ (see [`score_controller`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerScore {
    /// Episodes completed when it was evaluated (0 outside training).
    pub episode: usize,
    /// Steps walked undisturbed from (θˢ, ωˢ), cap [`EVALUATION_CAP`].
    pub steps: usize,
    /// Steps walked with the card's pushes on steps 10, 20, … ([`EvaluationConfig::push_count`]
    /// of them; only evaluated when the undisturbed walk reaches the cap).
    pub pushed_steps: Option<usize>,
    /// Mean recovery cost over the pushes: the steps until the walk is back on the
    /// undisturbed walk's periodic orbit ([`walks::recovery_steps`]), [`RECOVERY_CAP`] for
    /// a push not recovered, and for every push when the undisturbed walk is not
    /// periodic (only when the pushed walk was run).
    pub recovery_cost: Option<f64>,
    /// Spectral radius of the periodic gait ([`gait::periodic_gait`]; only when the
    /// pushed walk was run; `None` then means no periodic gait).
    pub spectral_radius: Option<f64>,
    /// The score: steps, + w_push·pushed_steps/pushed_cap (pushed_cap = 10 + 10·pushes), +
    /// w_rec·(cap_r − cost)/(cap_r − 1) with cap_r = [`RECOVERY_CAP`], +
    /// w_ρ·clamp((1 − ρ)/(1 − ρ_s), 0, 1) (no gait, or not computed: 0), with the weights
    /// and ρ_s of the [`EvaluationConfig`] ([`score_controller`]: its default, the
    /// constants below), + the energy credit and the stable-gait credit where the
    /// config has them. The weights sum to less than 1, so walking one step further
    /// always outranks them.
    pub score: f64,
    /// Walker steps this evaluation simulated (walks, fixed-point search, Jacobians).
    #[serde(default)]
    pub simulated_steps: u64,
    /// Mean over the pushes of [`walks::recovery_deviation`] \[rad\] (only when the
    /// pushed walk was run and the score weighs it; a push the walk does not survive
    /// counts [`DEVIATION_CAP`]).
    #[serde(default)]
    pub recovery_deviation: Option<f64>,
    /// What the undisturbed walk settled on (only when it walked the cap).
    #[serde(default)]
    pub attractor: Option<gait_analysis::AttractorSummary>,
    /// c_act and speed of the undisturbed walk (only when the score has an energy term
    /// and the walk reached the cap; not written out otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergyMeasure>,
}

/// Recovery deviation of a push the pushed walk does not survive \[rad\].
pub const DEVIATION_CAP: f64 = 1.0;
/// Deviation at which the deviation term of the score is half its weight \[rad\].
pub const DEVIATION_SCALE: f64 = 0.05;

/// Pushes of the default evaluation's disturbed walk (the card's push, §7, on these
/// steps; the stable preset uses four, [`EvaluationConfig::stable`]).
pub const EVALUATION_PUSHES: [usize; 2] = [10, 20];
/// Step cap of the default evaluation's pushed walk (10 steps after the last push: a push
/// not recovered by then costs [`RECOVERY_CAP`] anyway).
pub const PUSHED_CAP: usize = 30;
/// Spectral radius at and below which the score's stability term is full (smaller radii
/// are not preferred further: recovery then decides).
pub const SATURATING_RADIUS: f64 = 0.5;
/// Score weight of surviving the pushes.
pub const SCORE_PUSHED: f64 = 0.2;
/// Score weight of a fast recovery (the largest: it is the paper's measure of stability).
pub const SCORE_RECOVERY: f64 = 0.5;
/// Score weight of a small spectral radius.
pub const SCORE_RADIUS: f64 = 0.29;
/// Recovery cost of a push that is not recovered.
pub const RECOVERY_CAP: f64 = 10.0;

/// Scores τ̄ for the selection (higher is better): walking the cap first, then surviving
/// the card's pushes, then recovering from them quickly (what the paper's Table 3
/// measures) and a small spectral radius of the gait. Recovery and radius are only
/// credited to a walk that settles on a periodic orbit ([`walks::attractor_of`]): an
/// aperiodic or unsettled walk is not a stable gait, so every push counts as not
/// recovered and the radius term is 0.
///
/// The spectral radius (the expensive part: a Newton solve) is only computed when the
/// candidate could still beat `best`, the best score so far; otherwise the score leaves
/// its term out (it stays below `best` either way, so the selection is the same).
pub fn score_controller(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    best: Option<f64>,
) -> Result<ControllerScore, ExperimentError> {
    score_controller_with(model, env, &EvaluationConfig::default(), tau, best)
}

/// [`score_controller`] with explicit weights (the spec's [`EvaluationConfig`]).
pub fn score_controller_with(
    model: &Model,
    env: &WalkerEnvConfig,
    weights: &EvaluationConfig,
    tau: ControlVector,
    best: Option<f64>,
) -> Result<ControllerScore, ExperimentError> {
    // The pushed walk is the undisturbed one up to the first push: it continues from a
    // copy of the undisturbed episode at that step instead of walking it twice.
    weights.validate()?;
    let (pushes, pushed_cap) = evaluation_pushes(weights);
    let (undisturbed, branch, steady) = undisturbed_walk(model, env, tau, pushes[0])?;
    let steps = steady.steps_walked;
    let mut score = ControllerScore::of_walk(&steady);
    if steps < EVALUATION_CAP {
        return Ok(score);
    }
    let pushed = branch
        .with_disturbances(DisturbanceSchedule::on_steps(pushes.iter().copied()))?
        .walk(tau, pushed_cap)?;
    // The branch shares the undisturbed walk's first steps (counted above).
    score.simulated_steps += steps_simulated(&pushed) - pushes[0] as u64;
    let attractor = walks::attractor_of(&steady.steps)?;
    score.attractor = Some(gait_analysis::AttractorSummary::from(&attractor));
    // No recovery is defined against a walk that is not periodic (an empty orbit).
    let orbit = attractor.orbit_theta();
    let recoveries: Vec<Option<usize>> = pushes
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let next = pushes.get(i + 1).copied().unwrap_or(usize::MAX);
            walks::recovery_steps(&pushed.steps, k, next, &orbit)
        })
        .collect();
    let (costs, cost) = recovery_costs(&recoveries);
    score.pushed_steps = Some(pushed.steps_walked);
    score.recovery_cost = Some(cost);
    if weights.deviation_weight > 0.0 {
        let deviation = mean_deviation(&pushed.steps, &pushes, pushed_cap, &orbit);
        score.recovery_deviation = Some(deviation);
        score.score += weights.deviation_weight * DEVIATION_SCALE / (DEVIATION_SCALE + deviation);
    }
    score.score += weights.pushed_weight * pushed.steps_walked as f64 / pushed_cap as f64
        + weights.recovery_weight * (RECOVERY_CAP - cost) / (RECOVERY_CAP - 1.0);
    if let Some(term) = &weights.energy {
        let all_recovered = costs.iter().all(|&c| c < RECOVERY_CAP);
        score.energy = energy_measure(model, term, &steady, all_recovered, cost);
        score.score += score
            .energy
            .map_or(0.0, |m| term.credit(m, all_recovered, cost));
    }
    if weights.stable_weight > 0.0 && stability_descent::is_stable_score(&score) {
        score.score += weights.stable_weight;
    }
    // The spectral radius (a Newton solve: the expensive part) only when it can count:
    // a periodic walk, and a candidate that could still beat the best.
    if weights.radius_weight == 0.0
        || !attractor.is_periodic()
        || best.is_some_and(|b| score.score + weights.radius_weight <= b)
    {
        return Ok(score);
    }
    // Newton on P^p starts from the undisturbed walk's last heel strike: it is on the
    // orbit to the repeat tolerance, so no warm-up walks are needed.
    let counter = StepCounter::new();
    let rho = gait::periodic_gait(
        model,
        tau,
        &attractor,
        &undisturbed.run().state,
        Some(&counter),
    )?
    .map(|g| g.spectral_radius);
    score.simulated_steps += counter.get();
    score.spectral_radius = rho;
    score.score += weights.radius_weight
        * rho.map_or(0.0, |r| {
            ((1.0 - r) / (1.0 - weights.saturating_radius)).clamp(0.0, 1.0)
        });
    Ok(score)
}

impl ControllerScore {
    /// The score of an undisturbed walk alone: its steps (the pushed walk, the gait and
    /// the energy term not yet scored), with the steps it simulated.
    fn of_walk(steady: &qpdw_control::WalkSummary) -> ControllerScore {
        ControllerScore {
            episode: 0,
            steps: steady.steps_walked,
            pushed_steps: None,
            recovery_cost: None,
            spectral_radius: None,
            score: steady.steps_walked as f64,
            simulated_steps: steps_simulated(steady),
            recovery_deviation: None,
            attractor: None,
            energy: None,
        }
    }
}

/// The evaluation's pushes (steps 10, 20, …, 10·[`EvaluationConfig::push_count`]) and
/// its pushed walk's cap (10 steps after the last).
fn evaluation_pushes(weights: &EvaluationConfig) -> (Vec<usize>, usize) {
    let pushes = (1..=weights.push_count).map(|i| 10 * i).collect();
    (pushes, 10 * weights.push_count + 10)
}

/// The undisturbed walk of `tau` from `env`'s start to [`EVALUATION_CAP`]: the episode at
/// its end, a copy of it at step `branch_at` (where the pushed walk branches off: it is
/// the undisturbed one up to its first push), and the walk's summary.
fn undisturbed_walk(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    branch_at: usize,
) -> Result<(WalkingEpisode, WalkingEpisode, qpdw_control::WalkSummary), ExperimentError> {
    let mut undisturbed = WalkingEpisode::new(model.clone(), env.theta0, env.omega0)?;
    undisturbed.walk(tau, branch_at)?;
    let branch = undisturbed.clone();
    let steady = undisturbed.walk(tau, EVALUATION_CAP)?;
    Ok((undisturbed, branch, steady))
}

/// Each push's recovery cost (its recovery steps, at most [`RECOVERY_CAP`];
/// [`RECOVERY_CAP`] when not recovered) and their mean.
fn recovery_costs(recoveries: &[Option<usize>]) -> (Vec<f64>, f64) {
    let costs: Vec<f64> = recoveries
        .iter()
        .map(|r| r.map_or(RECOVERY_CAP, |m| (m as f64).min(RECOVERY_CAP)))
        .collect();
    let cost = costs.iter().sum::<f64>() / costs.len() as f64;
    (costs, cost)
}

/// What the energy term measures of the undisturbed walk `steady`, with whether it
/// admits the gait (every push recovered, mean recovery cost `cost`).
fn energy_measure(
    model: &Model,
    term: &EnergyTerm,
    steady: &qpdw_control::WalkSummary,
    all_recovered: bool,
    cost: f64,
) -> Option<EnergyMeasure> {
    energy::measure(model.params(), steady).map(|m| EnergyMeasure {
        admitted: term.admits(m, all_recovered, cost),
        ..m
    })
}

/// Mean over `pushes` of the recovery deviation, [`DEVIATION_CAP`] for a push whose
/// window (to the next push, or to `cap`) the walk does not complete.
fn mean_deviation(
    steps: &[qpdw_control::StepPoint],
    pushes: &[usize],
    cap: usize,
    attractor: &[f64],
) -> f64 {
    let walked = steps.last().map_or(0, |p| p.n);
    let per: Vec<f64> = pushes
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let next = pushes.get(i + 1).copied().unwrap_or(cap);
            if walked < next {
                return DEVIATION_CAP;
            }
            walks::recovery_deviation(steps, k, next, attractor)
                .map_or(DEVIATION_CAP, |d| d.min(DEVIATION_CAP))
        })
        .collect();
    per.iter().sum::<f64>() / per.len().max(1) as f64
}

/// Deterministic evaluation of a τ̄: steps walked (cap `max_steps`) from the
/// environment's initial condition.
pub fn evaluate(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    max_steps: usize,
) -> Result<qpdw_control::WalkSummary, ExperimentError> {
    Ok(walk(
        model.clone(),
        env.theta0,
        env.omega0,
        tau,
        max_steps,
        DisturbanceSchedule::none(),
    )?)
}

#[cfg(test)]
mod tests {
    use super::gait::walked_gait;
    use super::polish::polish;
    use super::*;

    fn cv(tau: [f64; 4]) -> ControlVector {
        ControlVector::from_array(tau).unwrap()
    }
    use crate::compute::learning::knee_free;
    use biped_dynamics::ModelParams;

    /// Invalid weights are typed errors naming the field; the presets' weights pass.
    #[test]
    fn evaluation_weights_are_checked() {
        assert!(EvaluationConfig::default().validate().is_ok());
        assert!(EvaluationConfig::stable().validate().is_ok());
        let too_heavy = EvaluationConfig {
            recovery_weight: 0.8,
            ..EvaluationConfig::default()
        };
        assert!(matches!(
            too_heavy.validate(),
            Err(ExperimentError::Config {
                field: "evaluation.radius_weight",
                ..
            })
        ));
        let negative = EvaluationConfig {
            pushed_weight: -0.1,
            ..EvaluationConfig::default()
        };
        assert!(matches!(
            negative.validate(),
            Err(ExperimentError::Config {
                field: "evaluation.pushed_weight",
                ..
            })
        ));
        let pushes = EvaluationConfig {
            push_count: 5,
            ..EvaluationConfig::default()
        };
        assert!(matches!(
            pushes.validate(),
            Err(ExperimentError::Config {
                field: "evaluation.push_count",
                ..
            })
        ));
    }

    /// The stable preset's score of the card's stable example gait: walks the cap, so it
    /// scores in (50, 51), with a recovery cost and spectral radius computed; bitwise
    /// repeatable; a falling controller scores exactly its steps.
    #[test]
    fn stable_score_orders_walking_first_and_is_repeatable() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let env = WalkerEnvConfig {
            omega0: 65f64.to_radians(),
            ..WalkerEnvConfig::default()
        };
        let w = EvaluationConfig::stable();
        let s = score_controller_with(&model, &env, &w, cv([0.9, 0.2, 0.9, 0.5]), None).unwrap();
        assert_eq!(s.steps, EVALUATION_CAP);
        assert!(s.score > 50.0 && s.score < 51.0, "{s:?}");
        assert!(s.recovery_cost.is_some() && s.spectral_radius.is_some());
        let again =
            score_controller_with(&model, &env, &w, cv([0.9, 0.2, 0.9, 0.5]), None).unwrap();
        assert_eq!(s.score.to_bits(), again.score.to_bits());
        let passive = score_controller_with(&model, &env, &w, cv([0.0; 4]), None).unwrap();
        assert!(passive.steps < EVALUATION_CAP);
        assert_eq!(passive.score, passive.steps as f64);
    }

    /// The polish never returns a controller with a larger spectral radius, and it still
    /// walks the cap; a controller that does not walk is returned unchanged.
    #[test]
    fn polish_keeps_walking_and_does_not_raise_the_radius() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let env = WalkerEnvConfig {
            omega0: 65f64.to_radians(),
            ..WalkerEnvConfig::default()
        };
        let start = [0.9, 0.2, 0.9, 0.5];
        let rho = |t: [f64; 4]| {
            walked_gait(&model, &env, cv(t), None)
                .unwrap()
                .spectral_radius()
        };
        let polished = polish(&model, &env, start, 4).unwrap();
        assert_eq!(
            evaluate(&model, &env, cv(polished), EVALUATION_CAP)
                .unwrap()
                .steps_walked,
            EVALUATION_CAP
        );
        if let (Some(after), Some(before)) = (rho(polished), rho(start)) {
            assert!(after <= before, "{after} > {before}");
        }
        assert_eq!(polish(&model, &env, [0.0; 4], 4).unwrap(), [0.0; 4]);
    }
}
