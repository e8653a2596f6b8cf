//! The model-based energy descent of the `efficient` learner (issue 30): from a new best
//! τ̄ that walks the cap, Nelder–Mead on [`descent_cost`] (the actuator cost of
//! transport among stable gaits at the speed floor) for
//! [`EnergyTerm::descent_iterations`] iterations. Its result is offered to the selection
//! as a candidate; if it is the new best, the policy mean moves there and the
//! actor-critic goes on learning around it. Every walker step of the descent is counted
//! as an evaluation step.
//!
//! Why a model-based step inside the learner. The evaluations that steer the `stable`
//! learner accept or refuse the points the actor-critic's updates reach; with energy in
//! the score the learner finds cheap gaits (c_mt about 0.057 on the card's slope with
//! slow knee rates) but, in 500 or 1000 episodes, rarely one that is also a stable gait
//! (6 of 16 seeds; docs/results-notes.md): the cheap gaits that recover in ≤ 2.5 steps
//! are a thin set the stochastic search does not hit. A short descent from the walking
//! best finds one nearby far more often.

use biped_dynamics::Model;
use qpdw_control::{ControlVector, WalkerEnvConfig};

use super::energy::EnergyTerm;
use super::polish::{box_step, clamp_box, nelder_mead};
use super::pushed::{PushedStop, walk_pushed};
use super::{
    ControllerScore, EVALUATION_CAP, EvaluationConfig, RECOVERY_CAP, energy_measure,
    evaluation_pushes, recovery_costs, score_controller_with, undisturbed_walk,
};
use crate::ExperimentError;
use crate::compute::walks;

/// Relative initial simplex size of the descent (of the [`SEARCH_BOX`](super::polish::SEARCH_BOX) width per
/// component).
pub const DESCENT_STEP: f64 = 0.05;

/// Objective of the descent (lower is better): c_act of a gait the energy term admits
/// ([`EnergyTerm::admits`]: stable, at the speed floor); otherwise a penalty above every
/// such value, graded so that the search climbs back: 10 + steps missing for a walk
/// short of the cap, 2 + recovery cost/10 for a walk that is not a stable gait, 1 + the
/// speed shortfall for a slow one.
pub fn descent_cost(score: &ControllerScore, term: &EnergyTerm) -> f64 {
    if score.steps < EVALUATION_CAP {
        return 10.0 + (EVALUATION_CAP - score.steps) as f64;
    }
    match score.energy {
        Some(m) if m.admitted => m.c_act,
        Some(m)
            if m.speed < term.speed_floor
                && score.recovery_cost.is_some_and(|c| c <= term.recovery_gate) =>
        {
            1.0 + (term.speed_floor - m.speed)
        }
        _ => 2.0 + score.recovery_cost.unwrap_or(10.0) / 10.0,
    }
}

/// What [`descent_cost`] reads of τ's score under `weights` (steps, mean recovery
/// cost, the energy measure), bit for bit those of [`score_controller_with`], walking
/// only what they need: no spectral radius and no recovery deviation; no pushed walk for
/// a walk that settles on no periodic orbit (every push then counts as not recovered);
/// the pushed walk stopped once its last push's recovery is final
/// ([`PushedStop::LastRecovered`]). Its `simulated_steps` count what it walked; the
/// other fields are not the score's (`pushed_steps` and `score` are left out).
pub fn descent_probe(
    model: &Model,
    env: &WalkerEnvConfig,
    weights: &EvaluationConfig,
    term: &EnergyTerm,
    tau: ControlVector,
) -> Result<ControllerScore, ExperimentError> {
    let (pushes, pushed_cap) = evaluation_pushes(weights);
    let (_, branch, steady) = undisturbed_walk(model, env, tau, pushes[0])?;
    let mut score = ControllerScore::of_walk(&steady);
    if score.steps < EVALUATION_CAP {
        return Ok(score);
    }
    let orbit = walks::attractor_of(&steady.steps)?.orbit_theta();
    let recoveries = if orbit.is_empty() {
        vec![None; pushes.len()]
    } else {
        let pushed = walk_pushed(
            branch,
            tau,
            &pushes,
            pushed_cap,
            &orbit,
            PushedStop::LastRecovered,
        )?;
        score.simulated_steps += pushed.simulated_steps;
        pushed.recoveries(&pushes, &orbit)
    };
    let (costs, cost) = recovery_costs(&recoveries);
    score.recovery_cost = Some(cost);
    let all_recovered = costs.iter().all(|&c| c < RECOVERY_CAP);
    score.energy = energy_measure(model, term, &steady, all_recovered, cost);
    Ok(score)
}

/// The descent from `start` (a τ̄ inside the [`SEARCH_BOX`](super::polish::SEARCH_BOX); `None` for one outside
/// it, or for weights without an energy term or descent): the τ it ends on with that
/// τ's full score under `weights`, whose `simulated_steps` count every step of the
/// descent.
pub fn energy_descent(
    model: &Model,
    env: &WalkerEnvConfig,
    weights: &EvaluationConfig,
    start: [f64; 4],
) -> Result<Option<([f64; 4], ControllerScore)>, ExperimentError> {
    let Some(term) = weights.energy.filter(|t| t.descent_iterations > 0) else {
        return Ok(None);
    };
    if clamp_box(start) != start {
        return Ok(None);
    }
    weights.validate()?;
    let mut simulated = 0u64;
    let mut f = |x: [f64; 4]| -> Result<f64, ExperimentError> {
        let tau = ControlVector::from_array(clamp_box(x))?;
        let s = descent_probe(model, env, weights, &term, tau)?;
        simulated += s.simulated_steps;
        Ok(descent_cost(&s, &term))
    };
    let step = box_step(DESCENT_STEP);
    let (x, _) = nelder_mead(&mut f, start, step, term.descent_iterations)?;
    let tau = clamp_box(x);
    let mut score =
        score_controller_with(model, env, weights, ControlVector::from_array(tau)?, None)?;
    score.simulated_steps += simulated;
    Ok(Some((tau, score)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::evaluation::EnergyMeasure;

    fn score(steps: usize, cost: Option<f64>, energy: Option<EnergyMeasure>) -> ControllerScore {
        ControllerScore {
            episode: 0,
            steps,
            pushed_steps: None,
            recovery_cost: cost,
            spectral_radius: None,
            score: 0.0,
            simulated_steps: 0,
            recovery_deviation: None,
            attractor: None,
            energy,
        }
    }

    /// Every admitted gait costs less than every slow stable one, which costs less than
    /// every walk that is not a stable gait, which costs less than every fall; within
    /// each class the grading points the search back (fewer steps missing, a faster or
    /// a better-recovering walk).
    #[test]
    fn the_descent_cost_orders_falls_unstable_slow_and_admitted_gaits() {
        let t = EnergyTerm::default();
        let m = |c_act, speed, admitted| {
            Some(EnergyMeasure {
                c_act,
                speed,
                admitted,
            })
        };
        let admitted = descent_cost(&score(50, Some(2.0), m(0.9, 0.5, true)), &t);
        let slow = descent_cost(&score(50, Some(2.0), m(0.01, 0.3, false)), &t);
        let slower = descent_cost(&score(50, Some(2.0), m(0.01, 0.2, false)), &t);
        let unstable = descent_cost(&score(50, Some(4.0), m(0.01, 0.5, false)), &t);
        let fall = descent_cost(&score(49, None, None), &t);
        let worse_fall = descent_cost(&score(10, None, None), &t);
        assert_eq!(admitted, 0.9);
        assert!(admitted < slow && slow < slower && slower < unstable);
        assert!(unstable < fall && fall < worse_fall);
    }

    /// The descent's probe gives the full score's descent cost bit for bit (no radius,
    /// as the descent scored before), on every kind of walk, with fewer steps walked
    /// wherever the pushed walk stops early or is not needed.
    #[test]
    fn the_probe_gives_the_scores_descent_cost() {
        let model =
            crate::compute::learning::knee_free(&biped_dynamics::ModelParams::default()).unwrap();
        let env = crate::compute::stage1::learning_env(model.params()).unwrap();
        let weights = EvaluationConfig::efficient();
        let term = weights.energy.unwrap();
        let full_weights = EvaluationConfig {
            radius_weight: 0.0,
            ..weights
        };
        let mut saved = 0;
        for tau in crate::compute::stability::PROBE_TAUS {
            let tau = ControlVector::from_array(tau).unwrap();
            let full = score_controller_with(&model, &env, &full_weights, tau, None).unwrap();
            let probe = descent_probe(&model, &env, &weights, &term, tau).unwrap();
            let (a, b) = (descent_cost(&full, &term), descent_cost(&probe, &term));
            assert_eq!(a.to_bits(), b.to_bits(), "{tau:?}");
            assert_eq!(
                (probe.steps, probe.recovery_cost),
                (full.steps, full.recovery_cost)
            );
            assert_eq!(probe.energy, full.energy, "{tau:?}");
            assert!(probe.simulated_steps <= full.simulated_steps);
            saved += usize::from(probe.simulated_steps < full.simulated_steps);
        }
        assert!(saved > 0, "no probe walked less: the test shows nothing");
    }
}
