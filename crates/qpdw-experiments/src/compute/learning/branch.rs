//! Branching a run: the whole state of a seed's run after its first episodes
//! ([`Branch`]: the learner, the selection state and the history, cloned in memory), and
//! runs that go on from it under other walker schedules ([`train_from_branch`]).
//!
//! Several scheduled runs that share their first episodes (the same walker up to a
//! change, then different changes) need those episodes only once: [`branch_at`] runs
//! them and keeps the state, [`train_from_branch`] restores it into pg-rl's loop (through
//! the loop's own [`Checkpointer::restore`], as a resumed run does, with nothing
//! written) and runs the rest. The result is the run trained from scratch with the
//! later schedule, bit for bit, because what a resumed run restores is its whole state
//! (the resume tests hold it so) and the shared episodes saw the same walkers.
//!
//! A branch is only continued by a run it is a prefix of: the same walker parameters,
//! learner spec, environment, preset, warm start and seed, and the same walker for every
//! episode up to the branch point and for the evaluation after it (an evaluation after
//! `n` episodes scores τ̄ on the walker of episode `n`, so a change at episode `c` is
//! shared by a branch of at most `c − 1` episodes). Anything else is refused, naming
//! what differs ([`ExperimentError::Config`] with field `branch`).

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::Selector;
use pg_rl::training::{Checkpointer, Restore, Snapshot};
use qpdw_control::WalkerEnvConfig;

use super::hooks::{CheckpointFile, Hooks, SeedRecorder};
use super::run::{InitFrom, SeedRun, TrainConfig};
use super::schedule::WalkerPhases;
use super::{LearnerSpec, Preset, WalkerLearner, run_loop, run_to_end};
use crate::ExperimentError;

/// What a run must share with the branch it continues.
#[derive(Clone, Debug, PartialEq)]
struct Origin<C> {
    params: ModelParams,
    variant: Variant,
    spec: LearnerSpec<C>,
    env: WalkerEnvConfig,
    preset: Preset,
    init_from: Option<InitFrom>,
    seed: u64,
}

/// A seed's run after its first [`episodes`](Self::episodes) episodes: everything a run
/// that goes on from there is built from ([`train_from_branch`]).
#[derive(Clone, Debug)]
pub struct Branch<L: WalkerLearner> {
    origin: Origin<L::Config>,
    /// The walkers of the branch's episodes (and of the evaluation after the last).
    phases: WalkerPhases,
    learner: L,
    selector: Option<Selector<4>>,
    run: SeedRun,
}

impl<L: WalkerLearner> Branch<L> {
    /// Episodes the branch has completed.
    pub fn episodes(&self) -> usize {
        self.run.episodes.len()
    }

    /// The history of the branch's episodes.
    pub fn run(&self) -> &SeedRun {
        &self.run
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.origin.seed
    }
}

/// Runs the first `config.episodes` episodes of seed `seed` (on `config`'s walkers, with
/// `spec`) and keeps the run's state to branch from. The learner checks its own
/// configuration, the spec's steering is checked as [`super::train_learner`] checks it.
pub fn branch_at<L: WalkerLearner>(
    model: &Model,
    spec: &LearnerSpec<L::Config>,
    config: &TrainConfig,
    seed: u64,
) -> Result<Branch<L>, ExperimentError> {
    crate::infra::limits::train(1, config.episodes, 0, 1)?;
    spec.validate_steering()?;
    let phases = config.walkers(model)?;
    let none: Option<CheckpointFile<L::Config>> = None;
    let hooks = Hooks::uninterrupted(&|| {});
    let looped = run_loop::<L, _>(model, spec, config, seed, &phases, none, hooks)?;
    Ok(Branch {
        origin: origin(model, spec, config, seed),
        phases,
        learner: looped.learner,
        selector: looped.selector,
        run: looped.run,
    })
}

fn origin<C: Clone>(
    model: &Model,
    spec: &LearnerSpec<C>,
    config: &TrainConfig,
    seed: u64,
) -> Origin<C> {
    Origin {
        params: *model.params(),
        variant: model.variant(),
        spec: spec.clone(),
        env: config.env,
        preset: config.preset,
        init_from: config.init_from.clone(),
        seed,
    }
}

/// The run of `config` (all its episodes, its schedule) for the branch's seed, going on
/// from `branch` instead of from episode 0: equal, bit for bit, to
/// [`super::train_learner`] of the same arguments without checkpoints (see the [module
/// docs](self) for what the run must share with the branch; anything else is refused).
/// The returned controller is picked and polished as a whole run's.
pub fn train_from_branch<L: WalkerLearner>(
    model: &Model,
    spec: &LearnerSpec<L::Config>,
    config: &TrainConfig,
    branch: &Branch<L>,
) -> Result<SeedRun, ExperimentError> {
    crate::infra::limits::train(1, config.episodes, 0, 1)?;
    spec.validate_steering()?;
    let seed = branch.origin.seed;
    if origin(model, spec, config, seed) != branch.origin {
        return Err(refuse(
            "the run's parameters, spec, environment, preset or warm start differ from the branch's",
        ));
    }
    let n = branch.episodes();
    if config.episodes < n {
        return Err(refuse(format!(
            "the run has {} episodes, the branch already {n}",
            config.episodes
        )));
    }
    let phases = config.walkers(model)?;
    if let Some(e) = (0..=n).find(|&e| phases.at(e).params() != branch.phases.at(e).params()) {
        return Err(refuse(format!(
            "the walker of episode {e} differs from the branch's (a change at episode c is \
             shared by a branch of at most c − 1 episodes)"
        )));
    }
    let hooks = Hooks::uninterrupted(&|| {});
    let restore = FromBranch { branch };
    run_to_end::<L, _>(model, spec, config, seed, &phases, restore, hooks)
}

fn refuse(reason: impl Into<String>) -> ExperimentError {
    ExperimentError::Config {
        field: "branch",
        reason: reason.into(),
    }
}

/// The loop's "checkpointer" of a branched run: restores the branch's state before the
/// first episode, saves nothing.
struct FromBranch<'b, L: WalkerLearner> {
    branch: &'b Branch<L>,
}

impl<'a, L: WalkerLearner> Checkpointer<L, SeedRecorder<'a>, 4> for FromBranch<'_, L> {
    type Error = ExperimentError;

    fn due(&self, _: u64, _: u64) -> bool {
        false
    }

    fn save(&mut self, _: &Snapshot<'_, L, SeedRecorder<'a>, 4>) -> Result<(), ExperimentError> {
        Ok(())
    }

    fn restore(
        &mut self,
        into: Restore<'_, L, SeedRecorder<'a>, 4>,
    ) -> Result<Option<u64>, ExperimentError> {
        *into.learner = self.branch.learner.clone();
        if let (Some(slot), Some(selector)) = (into.selector, &self.branch.selector) {
            *slot = selector.clone();
        }
        into.observer.resume(self.branch.run.clone());
        Ok(Some(self.branch.episodes() as u64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::{Schedule, knee_free, train_spec};
    use pg_rl::ActorCritic;

    fn config(episodes: usize, schedule: Option<&str>) -> TrainConfig {
        TrainConfig {
            preset: Preset::Stable,
            episodes,
            schedule: schedule.map(|s| Schedule::from_json_str(s).unwrap()),
            ..TrainConfig::default()
        }
    }

    const STEEPER: &str = r#"{"phases": [{"from_episode": 30, "params": {"slope": 0.06}}]}"#;
    const LEVEL: &str = r#"{"phases": [{"from_episode": 30, "params": {"slope": 0.0}}]}"#;

    /// Two schedules that share their first 30 episodes, each run from one branch of 29
    /// episodes, equal the runs trained from scratch (evaluations every 20 episodes fall
    /// on both sides of the branch).
    #[test]
    fn a_branched_run_equals_the_run_from_scratch() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let spec = Preset::Stable.spec();
        let branch: Branch<ActorCritic<4>> =
            branch_at(&model, &spec, &config(29, None), 5).unwrap();
        assert_eq!(branch.episodes(), 29);
        for schedule in [STEEPER, LEVEL] {
            let full = config(70, Some(schedule));
            let scratch = train_spec(&model, &spec, &full, 5).unwrap();
            let branched = train_from_branch(&model, &spec, &full, &branch).unwrap();
            assert!(!scratch.evaluations.is_empty());
            assert_eq!(branched, scratch, "{schedule}");
        }
    }

    /// A branch is refused by a run it is not a prefix of, naming the branch.
    #[test]
    fn a_branch_is_refused_by_a_run_it_is_not_a_prefix_of() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let spec = Preset::Stable.spec();
        let branch: Branch<ActorCritic<4>> =
            branch_at(&model, &spec, &config(30, None), 1).unwrap();
        let is_branch = |r: Result<SeedRun, ExperimentError>| {
            matches!(
                r,
                Err(ExperimentError::Config {
                    field: "branch",
                    ..
                })
            )
        };
        // The evaluation after episode 30 scores on the new walker: not shared.
        assert!(is_branch(train_from_branch(
            &model,
            &spec,
            &config(40, Some(STEEPER)),
            &branch
        )));
        // Another spec, a run shorter than the branch.
        let mut other = spec.clone();
        other.regularity += 0.1;
        assert!(is_branch(train_from_branch(
            &model,
            &other,
            &config(40, None),
            &branch
        )));
        assert!(is_branch(train_from_branch(
            &model,
            &spec,
            &config(20, None),
            &branch
        )));
    }
}
