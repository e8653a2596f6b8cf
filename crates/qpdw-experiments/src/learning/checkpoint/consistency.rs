//! Internal consistency of a checkpoint that passed its checksums (docs/reliability.md
//! §5): the checksums only show that nobody edited the file carelessly, so a forged
//! checkpoint with recomputed checksums is held to what a real run can write.
//!
//! * The learner's generator state is valid: xoshiro256++ with an all-zero state
//!   outputs zeros for ever, and the normal sampler waiting for a non-zero draw would
//!   make `--resume` spin.
//! * The counters lie within the run: the learner has completed exactly the episodes of
//!   the history, every evaluation happened after an episode of the history (in order),
//!   and the best evaluated controller, the last progress of the selection, the
//!   restarts and the returned controller's episode are no later than the episodes
//!   done.
//! * The exploration is one the run can reach: σ is the configured σ under a constant
//!   schedule, between the schedule's floor and the configured σ otherwise, and the
//!   trust region's σ once settled; a learner settles only under a trust region, at
//!   its σ, with an α_p multiplier no larger than the region's (it anneals down).
//!
//! The learner's generator and the selector are read through their JSON (pg-rl keeps
//! their fields private), by the names pg-rl writes; everything else about the learner
//! was validated by pg-rl when the checkpoint was read.

use std::path::Path;

use serde_json::Value;

use super::{Checkpoint, CheckpointError};

/// Every check of the module docs; the first failure names the field and its value.
pub(super) fn validate(cp: &Checkpoint, path: &Path) -> Result<(), CheckpointError> {
    validate_counters(cp).map_err(|reason| CheckpointError::Inconsistent {
        path: path.to_path_buf(),
        reason,
    })
}

fn validate_counters(cp: &Checkpoint) -> Result<(), String> {
    let done = cp.run.episodes.len() as u64;
    let learner = serde_json::to_value(&cp.learner).map_err(|e| e.to_string())?;
    validate_generator(&learner)?;
    validate_exploration(cp)?;
    let n = cp.learner.episodes();
    if n != done {
        return Err(format!(
            "the learner has completed {n} episodes, the history holds {done}"
        ));
    }
    let mut previous = 0;
    for (i, e) in cp.run.evaluations.iter().enumerate() {
        let at = e.episode as u64;
        if at == 0 || at > done || at <= previous {
            return Err(format!(
                "evaluation {i} is at episode {at}: evaluations follow episodes 1 … {done} of the history, in order"
            ));
        }
        previous = at;
    }
    within("run.returned_episode", cp.run.returned_episode, done)?;
    within("run.restarts", Some(cp.run.restarts), done)?;
    if let Some(sel) = &cp.selector {
        let sel = serde_json::to_value(sel).map_err(|e| e.to_string())?;
        let best = sel.get("best").and_then(|b| b.get("episode"));
        within_u64("selector.best.episode", best.and_then(Value::as_u64), done)?;
        let last = sel.get("last_progress").and_then(Value::as_u64);
        within_u64("selector.last_progress", last, done)?;
        let restarts = sel.get("restarts").and_then(Value::as_u64);
        within_u64("selector.restarts", restarts, done)?;
    }
    Ok(())
}

/// σ and the settled state against the configuration (see the module docs).
fn validate_exploration(cp: &Checkpoint) -> Result<(), String> {
    use pg_rl::SigmaSchedule;
    let config = cp.learner.config();
    let sigma0 = config.policy.sigma;
    let (lo, hi) = match (cp.learner.settled(), &cp.identity.learner.trust_region) {
        (Some(s), Some(tr)) => {
            if s.sigma != tr.sigma {
                return Err(format!(
                    "the settled σ `learner.settled.sigma` = {:?} is not the trust region's {:?}",
                    s.sigma, tr.sigma
                ));
            }
            if s.rate > tr.rate {
                return Err(format!(
                    "the settled α_p multiplier `learner.settled.rate` = {:?} exceeds the trust region's {:?}",
                    s.rate, tr.rate
                ));
            }
            (s.sigma, s.sigma)
        }
        (Some(_), None) => {
            return Err("`learner.settled` is set, but the run's spec has no trust region".into());
        }
        (None, _) => match &config.sigma_schedule {
            SigmaSchedule::Constant => (sigma0, sigma0),
            SigmaSchedule::Geometric { floor, .. } | SigmaSchedule::Adaptive { floor, .. } => {
                (*floor, sigma0)
            }
        },
    };
    let sigma = cp.learner.sigma();
    for i in 0..4 {
        if !(lo[i] <= sigma[i] && sigma[i] <= hi[i]) {
            return Err(format!(
                "`learner.sigma[{i}]` = {:?} is outside [{:?}, {:?}], the σ this run's schedule gives",
                sigma[i], lo[i], hi[i]
            ));
        }
    }
    Ok(())
}

/// The xoshiro256 state `rng.s` (four 64-bit words) must not be all zero.
fn validate_generator(learner: &Value) -> Result<(), String> {
    let Some(words) = learner
        .get("rng")
        .and_then(|r| r.get("s"))
        .and_then(Value::as_array)
    else {
        return Ok(());
    };
    if words.iter().all(|w| w.as_u64() == Some(0)) {
        return Err(
            "the learner's generator state `rng.s` is all zero (xoshiro256++ would draw zeros for ever)"
                .into(),
        );
    }
    Ok(())
}

fn within(field: &str, value: Option<usize>, done: u64) -> Result<(), String> {
    within_u64(field, value.map(|v| v as u64), done)
}

fn within_u64(field: &str, value: Option<u64>, done: u64) -> Result<(), String> {
    match value {
        Some(v) if v > done => Err(format!(
            "`{field}` = {v}, beyond the {done} episodes of the history"
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn an_all_zero_generator_is_refused() {
        assert!(validate_generator(&json!({"rng": {"s": [0, 0, 0, 0]}})).is_err());
        assert!(validate_generator(&json!({"rng": {"s": [0, 0, 1, 0]}})).is_ok());
        assert!(
            validate_generator(&json!({"mean": [0.0]})).is_ok(),
            "left to pg-rl"
        );
    }

    #[test]
    fn counters_beyond_the_history_are_named() {
        assert!(within_u64("selector.best.episode", Some(60), 60).is_ok());
        let e = within_u64("selector.best.episode", Some(1_000_000), 60).unwrap_err();
        assert!(
            e.contains("selector.best.episode") && e.contains("1000000"),
            "{e}"
        );
        assert!(within("run.returned_episode", None, 0).is_ok());
    }
}
