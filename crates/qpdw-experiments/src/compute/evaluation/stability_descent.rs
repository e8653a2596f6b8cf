//! The model-based stability descent of a steered learner (issue 31): from a new best τ̄
//! that walks the cap but is not yet a stable gait ([`is_stable_score`]), Nelder–Mead on
//! the evaluation score itself (walks, push survival, recovery, spectral radius) for
//! [`EvaluationConfig::stability_descent`] iterations. Like the energy descent
//! ([`super::descent`]) its result is offered to the selection as a candidate; if it is
//! the new best, the policy mean moves there and the actor-critic goes on learning
//! around it. Every walker step of the descent is counted as an evaluation step.
//!
//! Why. After the walker changes (a steeper slope, heavier shanks) the stable gaits of
//! the new walker are a thin set: at ε = 0.06, of 300 random τ only 9 walk the 50-step
//! cap and none recovers from the card's pushes in ≤ 2.5 steps, while a search that
//! lowers the recovery from a walking τ finds one recovering in 1.5 steps. The
//! evaluations of the `stable` learner only accept or refuse the points its updates
//! reach; once the learner has re-found a walking τ̄ on the new walker, a short descent
//! of the same score the evaluations use finds a stable gait near it far more often
//! (docs/results-notes.md, "Adaptation").

use biped_dynamics::Model;
use qpdw_control::{ControlVector, WalkerEnvConfig};

use super::polish::{box_step, clamp_into, nelder_mead};
use super::{ControllerScore, EVALUATION_CAP, EvaluationConfig, score_controller_with};
use crate::ExperimentError;

/// Mean recovery at and below which a periodic gait counts as recovering (issue 28's
/// target: the paper's 1.2–2.3 steps). Defined here, the lowest layer that tests it (the
/// evaluations'), and re-exported by [`stability`](crate::compute::stability).
pub const STABLE_RECOVERY: f64 = 2.5;

/// Relative initial simplex size of the descent (of the
/// [`SEARCH_BOX`](super::polish::SEARCH_BOX) width per component): as the energy
/// descent's.
pub const STABILITY_DESCENT_STEP: f64 = 0.05;

/// Where the descent searches: τ̄ ≥ 0 (the card's bounds) and the hip pulse at most
/// 0.3 s (the [`SEARCH_BOX`](super::polish::SEARCH_BOX)'s, and the steered presets'
/// own bound on τ̄_HipDur). The amplitudes are not capped at the search box's 3 and
/// 1.5 N·m: a third of the stable learner's gaits use a larger hip or knee-flexion
/// amplitude (up to 9 N·m), and a descent that refused to start there left those seeds
/// without one after every change.
pub const STABILITY_BOX: [[f64; 2]; 4] = [
    [0.0, f64::INFINITY],
    [0.0, 0.3],
    [0.0, f64::INFINITY],
    [0.0, f64::INFINITY],
];

/// τ clamped into [`STABILITY_BOX`].
fn clamp_stability_box(t: [f64; 4]) -> [f64; 4] {
    clamp_into(t, &STABILITY_BOX)
}

/// Whether an evaluation found a stable gait: the cap walked on a periodic gait whose
/// mean recovery from the evaluation's pushes is at most [`STABLE_RECOVERY`] steps (the
/// test of [`ReturnedController::is_stable_gait`](crate::compute::stability::ReturnedController::is_stable_gait)
/// on the evaluation's own walks).
pub fn is_stable_score(score: &ControllerScore) -> bool {
    score.steps >= EVALUATION_CAP
        && score
            .attractor
            .is_some_and(|a| a.kind == gait_analysis::AttractorKind::Periodic)
        && score.recovery_cost.is_some_and(|c| c <= STABLE_RECOVERY)
}

/// The descent from `start` (a τ̄ inside the [`STABILITY_BOX`]; `None` for one outside
/// it, or for weights without a stability descent): the τ it
/// ends on with that τ's full score under `weights`, whose `simulated_steps` count every
/// step of the descent.
pub fn stability_descent(
    model: &Model,
    env: &WalkerEnvConfig,
    weights: &EvaluationConfig,
    start: [f64; 4],
) -> Result<Option<([f64; 4], ControllerScore)>, ExperimentError> {
    if weights.stability_descent == 0 || clamp_stability_box(start) != start {
        return Ok(None);
    }
    let mut simulated = 0u64;
    let mut best: Option<([f64; 4], ControllerScore)> = None;
    let mut f = |x: [f64; 4]| -> Result<f64, ExperimentError> {
        let tau = clamp_stability_box(x);
        let s = score_controller_with(model, env, weights, ControlVector::from_array(tau)?, None)?;
        simulated += s.simulated_steps;
        if best.is_none_or(|(_, b)| s.score > b.score) {
            best = Some((tau, s));
        }
        Ok(-s.score)
    };
    let step = box_step(STABILITY_DESCENT_STEP);
    nelder_mead(&mut f, start, step, weights.stability_descent)?;
    // The best point the descent scored, kept as it went (Nelder–Mead's own best is one
    // of them): no evaluation is repeated.
    Ok(best.map(|(tau, mut score)| {
        score.simulated_steps = simulated;
        (tau, score)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::knee_free;
    use biped_dynamics::ModelParams;

    fn setting() -> (Model, WalkerEnvConfig) {
        let model = knee_free(&ModelParams::default()).unwrap();
        let env = WalkerEnvConfig {
            omega0: 65f64.to_radians(),
            ..WalkerEnvConfig::default()
        };
        (model, env)
    }

    /// The descent never ends below where it started (its start is one of the points it
    /// scores), counts every step it simulated, and does nothing when switched off or
    /// from outside its box (but does from a hip amplitude past the search box's).
    #[test]
    fn the_stability_descent_keeps_its_best_point_and_counts_its_steps() {
        let (model, env) = setting();
        let weights = EvaluationConfig {
            stability_descent: 4,
            ..EvaluationConfig::stable()
        };
        let start = [0.9, 0.2, 0.9, 0.5];
        let at_start = score_controller_with(
            &model,
            &env,
            &weights,
            ControlVector::from_array(start).unwrap(),
            None,
        )
        .unwrap();
        let (tau, found) = stability_descent(&model, &env, &weights, start)
            .unwrap()
            .expect("a descent from inside the box");
        assert!(found.score >= at_start.score, "{found:?} vs {at_start:?}");
        // Five simplex vertices and at least one step of four iterations, each a full
        // evaluation at least as long as a fall on the first step.
        assert!(
            found.simulated_steps > 5 * at_start.simulated_steps / 2,
            "{found:?}"
        );
        let again = score_controller_with(
            &model,
            &env,
            &weights,
            ControlVector::from_array(tau).unwrap(),
            None,
        )
        .unwrap();
        assert_eq!(
            again.score.to_bits(),
            found.score.to_bits(),
            "the point's own score"
        );
        let off = EvaluationConfig::stable();
        assert!(
            stability_descent(&model, &env, &off, start)
                .unwrap()
                .is_none()
        );
        let strong_hip = [4.5515, 0.0597, 1.2118, 0.2402];
        let short = EvaluationConfig {
            stability_descent: 1,
            ..weights
        };
        let (tau, _) = stability_descent(&model, &env, &short, strong_hip)
            .unwrap()
            .expect("a descent from a hip amplitude of 4.6 N·m");
        assert!(tau[0] > 3.0, "{tau:?}");
        let outside = [0.9, 0.5, 0.9, 0.5];
        assert!(
            stability_descent(&model, &env, &weights, outside)
                .unwrap()
                .is_none()
        );
    }

    /// With the adaptive weights the score alone separates stable gaits: each scores at
    /// least the floor, every other evaluation less (on τ of every kind: falls,
    /// aperiodic walks, periodic gaits with slow or unrecovered pushes, stable gaits;
    /// both sides present).
    #[test]
    fn the_stable_gait_credit_puts_every_stable_gait_above_the_floor() {
        let (model, env) = setting();
        let w = EvaluationConfig::adaptive();
        let floor = w.stable_gait_floor();
        // The probes of the shortened judgements (every kind of walk) and two of the
        // stable preset's strong-hip gaits (report of the card's walker).
        let strong_hip = [
            [2.9322, 0.0875, 2.4205, 0.5807],
            [4.5515, 0.0597, 1.2118, 0.2402],
        ];
        let taus = crate::compute::stability::PROBE_TAUS
            .iter()
            .chain(&strong_hip)
            .copied();
        let (mut stable, mut other) = (0, 0);
        let mut seen = Vec::new();
        for tau in taus {
            let s = score_controller_with(
                &model,
                &env,
                &w,
                ControlVector::from_array(tau).unwrap(),
                None,
            )
            .unwrap();
            seen.push((s.steps, s.recovery_cost, s.score));
            if is_stable_score(&s) {
                stable += 1;
                assert!(s.score >= floor, "{tau:?}: {s:?}");
            } else {
                other += 1;
                assert!(s.score < floor, "{tau:?}: {s:?}");
            }
        }
        assert!(
            stable > 0 && other > 1,
            "{stable} stable, {other} not: {seen:?}"
        );
    }

    /// The stable-gait test of an evaluation: the cap, a periodic gait, recovery ≤ 2.5.
    #[test]
    fn a_stable_score_needs_the_cap_a_periodic_gait_and_a_fast_recovery() {
        let (model, env) = setting();
        let w = EvaluationConfig::stable();
        let s = score_controller_with(
            &model,
            &env,
            &w,
            ControlVector::from_array([0.9, 0.2, 0.9, 0.5]).unwrap(),
            None,
        )
        .unwrap();
        let periodic = s
            .attractor
            .is_some_and(|a| a.kind == gait_analysis::AttractorKind::Periodic);
        assert_eq!(
            is_stable_score(&s),
            periodic && s.recovery_cost.unwrap() <= STABLE_RECOVERY
        );
        let slow = ControllerScore {
            recovery_cost: Some(STABLE_RECOVERY + 0.25),
            ..s
        };
        assert!(!is_stable_score(&slow));
        let short = ControllerScore {
            steps: EVALUATION_CAP - 1,
            ..s
        };
        assert!(!is_stable_score(&short));
    }
}
