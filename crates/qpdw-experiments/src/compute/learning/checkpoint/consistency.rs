//! Internal consistency of a checkpoint that passed its checksums (docs/reliability.md
//! §5): the checksums only show that nobody edited the file carelessly, so a forged
//! checkpoint with recomputed checksums is held to what a real run can write.
//!
//! * The learner's state is one a run can reach ([`Checkpointable::check_resumed`],
//!   the learner's own check; the actor-critic's: a generator that is not all zero, σ
//!   within its schedule's range or the trust region's σ once settled).
//! * The counters lie within the run: the learner has completed exactly the episodes of
//!   the history, every evaluation happened after an episode of the history (in order),
//!   and the best evaluated controller, the last progress of the selection, the
//!   restarts and the returned controller's episode are no later than the episodes
//!   done.
//!
//! The selector is read through its JSON (pg-rl keeps its fields private), by the names
//! pg-rl writes.

use std::path::Path;

use serde_json::Value;

use pg_rl::training::Checkpointable;

use super::{Checkpoint, CheckpointError};

/// Every check of the module docs; the first failure names the field and its value.
pub(super) fn validate<L: Checkpointable<4>>(
    cp: &Checkpoint<L>,
    path: &Path,
) -> Result<(), CheckpointError> {
    validate_counters(cp).map_err(|reason| CheckpointError::Inconsistent {
        path: path.to_path_buf(),
        reason,
    })
}

fn validate_counters<L: Checkpointable<4>>(cp: &Checkpoint<L>) -> Result<(), String> {
    let done = cp.run.episodes.len() as u64;
    let learner = &cp.learner.state;
    learner.check_resumed(cp.identity.learner.trust_region.as_ref())?;
    let n = learner.episodes();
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
