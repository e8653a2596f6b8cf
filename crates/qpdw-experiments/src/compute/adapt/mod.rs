//! Adaptation (issue 31, items 4–5): the walker changes during learning, and the learner
//! must walk again; against a fresh learner given the same budget on the new walker.
//!
//! Per [`Scenario`] and seed, the learner (a preset's spec with `--set` overrides,
//! [`SpecOverride`]) learns on the run's walker, the change comes at
//! [`AdaptConfig::change_episode`] (a ramp: from there over
//! [`AdaptConfig::ramp_episodes`]), and the run goes on for [`AdaptConfig::after`]
//! episodes on the new walker. The scenarios share their first episodes bit for bit, so
//! each seed's run before the change is trained once and branched
//! ([`learning::branch`]: the branched run is the scheduled run from scratch). The
//! fresh learner is the same spec from τ̄ = 0 on the new walker, from that walker's own
//! learning start ([`stage1::learning_env`]), for `after` episodes. Both are judged on the
//! new walker ([`outcome`]): the policy walks (`walking_rate_end` ≥ 0.5, train
//! --json's), its final τ̄ is a stable gait (train --json's and the stability study's
//! judgement), and the episodes to walk again ([`outcome::episodes_to_walk`]). The
//! adapting learner keeps the run's learning start (a schedule changes the walker, not
//! the start) and is judged from it.
//!
//! [`slopes`] is item 5: the learner from scratch on other slopes.

pub mod curves;
pub mod outcome;
pub mod scenario;
pub mod slopes;

use biped_dynamics::{Model, ModelParams, Variant};
use pg_rl::ActorCritic;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::compute::learning::branch::{self, Branch};
use crate::compute::learning::overrides::{SpecOverride, with_overrides};
use crate::compute::learning::{self, LearnerSpec, Preset, SeedRun, TrainConfig};
use crate::compute::stability::WALKING_RATE_WINDOW;
use crate::compute::stage1;
use crate::infra::limits;

pub use curves::Band;
pub use outcome::{AdaptSeed, LearnerOutcome};
pub use scenario::Scenario;

/// Settings of the adaptation experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptConfig {
    /// The scenarios, each at most once.
    pub scenarios: Vec<Scenario>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// The first episode (0-based) on a changed walker.
    pub change_episode: usize,
    /// Episodes on the new walker (after a ramp's end), and the fresh learner's budget.
    pub after: usize,
    /// Episodes of [`Scenario::RampToLevel`]'s ramp.
    pub ramp_episodes: usize,
    /// The learner's preset.
    pub preset: Preset,
    /// Overrides laid over the preset's spec, in order.
    pub overrides: Vec<SpecOverride>,
}

impl Default for AdaptConfig {
    /// The issue's: the four scenarios, seeds 0..16, the change at episode 500, 300
    /// episodes after it, a 500-episode ramp, the [`Preset::Adaptive`] learner.
    fn default() -> Self {
        AdaptConfig {
            scenarios: Scenario::ALL.to_vec(),
            seeds: (0..16).collect(),
            change_episode: 500,
            after: 300,
            ramp_episodes: 500,
            preset: Preset::Adaptive,
            overrides: Vec::new(),
        }
    }
}

fn config_error(field: &'static str, reason: String) -> ExperimentError {
    ExperimentError::Config { field, reason }
}

impl AdaptConfig {
    /// Checks every setting before any work and returns the learner's spec: 1 to 4
    /// scenarios, none twice; the seeds, and the longest run's episodes over every run
    /// trained, as a training run's limits; `change_episode ≥ 1`, `after ≥`
    /// [`WALKING_RATE_WINDOW`] (the window that judges a policy), `ramp_episodes ≥ 1`
    /// with a ramp; the overrides ([`with_overrides`]).
    pub fn validate(&self) -> Result<LearnerSpec, ExperimentError> {
        limits::count("scenarios", self.scenarios.len(), 1, Scenario::ALL.len())?;
        for (i, s) in self.scenarios.iter().enumerate() {
            if self.scenarios[..i].contains(s) {
                return Err(config_error(
                    "scenarios",
                    format!("`{}` is given twice", s.name()),
                ));
            }
        }
        limits::count(
            "change_episode",
            self.change_episode,
            1,
            limits::MAX_EPISODES,
        )?;
        limits::count(
            "after",
            self.after,
            WALKING_RATE_WINDOW,
            limits::MAX_EPISODES,
        )?;
        if self.scenarios.contains(&Scenario::RampToLevel) {
            limits::count("ramp_episodes", self.ramp_episodes, 1, limits::MAX_EPISODES)?;
        }
        // The longest run, and every run: the branched runs and the fresh learners.
        let longest = self.episodes(Scenario::RampToLevel);
        limits::train(self.seeds.len(), longest, 0, 2 * self.scenarios.len())?;
        with_overrides(&self.preset.spec(), &self.overrides)
    }

    /// Episodes every scenario shares before the change: a branch's length (one fewer
    /// than `change_episode`: the evaluation after the change's first episode count
    /// scores on the new walker).
    pub fn shared_episodes(&self) -> usize {
        self.change_episode.saturating_sub(1)
    }

    /// Episodes of a scenario's run: to the change, the ramp if any, then `after`.
    pub fn episodes(&self, s: Scenario) -> usize {
        s.settled_from(self.change_episode, self.ramp_episodes)
            .saturating_add(self.after)
    }

    fn train_config(&self, episodes: usize, env: qpdw_control::WalkerEnvConfig) -> TrainConfig {
        TrainConfig {
            preset: self.preset,
            episodes,
            env,
            ..TrainConfig::default()
        }
    }
}

/// One scenario: both learners on the new walker, and the curves of the figure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioResult {
    /// The scenario.
    pub scenario: Scenario,
    /// What changes, in words.
    pub description: String,
    /// The walker after the change (after the ramp).
    pub new_walker: ModelParams,
    /// The first episode (0-based) on a changed walker.
    pub change_episode: usize,
    /// The first episode on the new walker (the ramp's end for a ramp): episodes to walk
    /// again count from here.
    pub settled_from: usize,
    /// Episodes of the adapting run.
    pub episodes: usize,
    /// The learner that lived through the change.
    pub adapting: LearnerOutcome,
    /// A fresh learner, `after` episodes on the new walker from τ̄ = 0.
    pub fresh: LearnerOutcome,
    /// The fresh learner's start (θˢ, ωˢ): the new walker's learning start.
    pub fresh_start: [f64; 2],
    /// Steps per episode of the adapting runs (mean and quartiles over seeds).
    pub steps: Band,
    /// Steps per episode of the fresh runs, placed from `settled_from` on.
    pub fresh_steps: Band,
    /// The evaluated recovery cost of the adapting runs' τ̄ by episode.
    pub recovery: Band,
}

/// The whole experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptStudy {
    /// The settings.
    pub config: AdaptConfig,
    /// The run's walker before the change.
    pub base: ModelParams,
    /// Its learning start (θˢ, ωˢ), kept through the change.
    pub start: [f64; 2],
    /// One result per scenario, in the config's order.
    pub scenarios: Vec<ScenarioResult>,
}

/// Runs from scratch on a walker that the experiment may read its fresh learners off
/// ([`run_with`]): every seed of the config, in order, at least `after` episodes, the
/// same spec, from the walker's learning start (item 5's runs are such).
#[derive(Clone, Copy, Debug)]
pub struct KnownRuns<'a> {
    /// The walker.
    pub params: &'a ModelParams,
    /// The spec they were trained with.
    pub spec: &'a LearnerSpec,
    /// The runs, in seed order.
    pub runs: &'a [SeedRun],
}

impl<'a> KnownRuns<'a> {
    /// Every slope's runs from scratch ([`slopes::from_scratch_runs`]), all trained
    /// with `spec`, as known runs.
    pub fn of_slopes(runs: &'a [slopes::SlopeRuns], spec: &'a LearnerSpec) -> Vec<Self> {
        runs.iter()
            .map(|(params, runs)| KnownRuns { params, spec, runs })
            .collect()
    }
}

/// Every seed's run before the change, in the config's seed order: [`branch::branch_at`]
/// of [`AdaptConfig::shared_episodes`] episodes of the config's learner on the base
/// walker from its learning start ([`run_reusing`] takes them from a caller that trained
/// those episodes anyway, e.g. the report's learning runs of the same learner).
pub type Branches = Vec<Branch<ActorCritic<4>>>;

/// Runs the experiment ([`run_with`] with no known runs).
pub fn run(params: &ModelParams, config: &AdaptConfig) -> Result<AdaptStudy, ExperimentError> {
    run_with(params, config, &[])
}

/// [`run_reusing`] with the branches trained here.
pub fn run_with(
    params: &ModelParams,
    config: &AdaptConfig,
    known: &[KnownRuns<'_>],
) -> Result<AdaptStudy, ExperimentError> {
    run_reusing(params, config, known, None)
}

/// One job of the parallel loop.
#[derive(Clone, Copy)]
enum Job {
    /// (scenario index, seed index).
    Adapt(usize, usize),
    /// (new walker index, seed index).
    Fresh(usize, usize),
}

/// Runs the experiment on the base walker `params`; a fresh learner whose walker,
/// spec and seeds match one of `known` is read off those runs' first `after` episodes
/// (the runs of `after` episodes, since nothing in a run depends on its length) instead
/// of trained; `given` branches (one per seed, [`Branches`]) replace the runs before the
/// change (a branch of another run, seed count or length is refused, and
/// [`branch::train_from_branch`] refuses one of another walker, learner or start).
/// Every seed's branch, then every branched and fresh run, in parallel and collected in
/// order: identical for any thread count, and to the run with its own branches.
pub fn run_reusing(
    params: &ModelParams,
    config: &AdaptConfig,
    known: &[KnownRuns<'_>],
    given: Option<Branches>,
) -> Result<AdaptStudy, ExperimentError> {
    let spec = config.validate()?;
    let model = learning::knee_free(params)?;
    let env = stage1::learning_env(params)?;
    let branches = match given {
        Some(b) => Some(checked_branches(config, b)?),
        None => branches(&model, &spec, config, env)?,
    };
    let walkers = new_walkers(params, config);
    let reuse: Vec<Option<&KnownRuns>> = walkers
        .iter()
        .map(|w| known_runs_of(known, w, &spec, config))
        .collect();
    let fresh_envs = walkers
        .iter()
        .map(stage1::learning_env)
        .collect::<Result<Vec<_>, _>>()?;
    let n = config.seeds.len();
    let jobs: Vec<Job> = (0..config.scenarios.len())
        .flat_map(|i| (0..n).map(move |k| Job::Adapt(i, k)))
        .chain(
            (0..walkers.len())
                .filter(|&w| reuse[w].is_none())
                .flat_map(|w| (0..n).map(move |k| Job::Fresh(w, k))),
        )
        .collect();
    let done = jobs
        .par_iter()
        .map(|job| match *job {
            Job::Adapt(i, k) => {
                let s = config.scenarios[i];
                let tc = TrainConfig {
                    schedule: Some(s.schedule(params, config.change_episode, config.ramp_episodes)),
                    ..config.train_config(config.episodes(s), env)
                };
                match &branches {
                    Some(b) => branch::train_from_branch(&model, &spec, &tc, &b[k]),
                    None => learning::train_spec(&model, &spec, &tc, config.seeds[k]),
                }
            }
            Job::Fresh(w, k) => {
                let m = learning::knee_free(&walkers[w])?;
                let tc = config.train_config(config.after, fresh_envs[w]);
                learning::train_spec(&m, &spec, &tc, config.seeds[k])
            }
        })
        .collect::<Result<Vec<SeedRun>, ExperimentError>>()?;
    let (adapt_runs, trained_fresh) = done.split_at(config.scenarios.len() * n);
    let fresh_runs = fresh_runs(&reuse, trained_fresh, config);
    let scenarios = config
        .scenarios
        .iter()
        .zip(adapt_runs.chunks(n.max(1)))
        .map(|(&s, runs)| {
            let w = walkers
                .iter()
                .position(|w| *w == s.new_walker(params))
                .unwrap_or(0);
            scenario_result(params, config, s, env, runs, &fresh_runs[w], fresh_envs[w])
        })
        .collect::<Result<_, _>>()?;
    Ok(AdaptStudy {
        config: config.clone(),
        base: *params,
        start: [env.theta0, env.omega0],
        scenarios,
    })
}

/// The new walkers of the config's scenarios, each once ((b) and (d) both end on level
/// ground), in the scenarios' order.
fn new_walkers(params: &ModelParams, config: &AdaptConfig) -> Vec<ModelParams> {
    let mut walkers: Vec<ModelParams> = Vec::new();
    for s in &config.scenarios {
        let w = s.new_walker(params);
        if !walkers.contains(&w) {
            walkers.push(w);
        }
    }
    walkers
}

/// The known runs the fresh learners on `walker` can be read off: the same walker and
/// spec, the config's seeds in order, each at least `after` episodes long.
fn known_runs_of<'k>(
    known: &'k [KnownRuns<'k>],
    walker: &ModelParams,
    spec: &LearnerSpec,
    config: &AdaptConfig,
) -> Option<&'k KnownRuns<'k>> {
    known.iter().find(|k| {
        k.params == walker
            && k.spec == spec
            && k.runs.len() == config.seeds.len()
            && k.runs.iter().zip(&config.seeds).all(|(r, &s)| r.seed == s)
            && k.runs.iter().all(|r| r.episodes.len() >= config.after)
    })
}

/// Per new walker, its fresh learners' runs: the first `after` episodes of its known
/// runs, else the next `n` of the `trained` runs (in walker order).
fn fresh_runs(
    reuse: &[Option<&KnownRuns<'_>>],
    trained: &[SeedRun],
    config: &AdaptConfig,
) -> Vec<Vec<SeedRun>> {
    let mut trained = trained.chunks(config.seeds.len().max(1));
    reuse
        .iter()
        .map(|r| match r {
            Some(k) => k
                .runs
                .iter()
                .map(|r| outcome::first_episodes(r, config.after))
                .collect(),
            None => trained.next().map(<[SeedRun]>::to_vec).unwrap_or_default(),
        })
        .collect()
}

/// Every seed's run before the change, trained once (`None` for a change at episode
/// 1, which leaves nothing to share). A branch holds one episode fewer than the change:
/// the evaluation after the change's first episode count scores on the new walker.
fn branches(
    model: &Model,
    spec: &LearnerSpec,
    config: &AdaptConfig,
    env: qpdw_control::WalkerEnvConfig,
) -> Result<Option<Vec<Branch<ActorCritic<4>>>>, ExperimentError> {
    let shared = config.shared_episodes();
    if shared == 0 {
        return Ok(None);
    }
    let tc = config.train_config(shared, env);
    config
        .seeds
        .par_iter()
        .map(|&s| branch::branch_at::<ActorCritic<4>>(model, spec, &tc, s))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// `given` if it holds one branch per seed of the config, in order, each of
/// [`AdaptConfig::shared_episodes`] episodes.
fn checked_branches(config: &AdaptConfig, given: Branches) -> Result<Branches, ExperimentError> {
    let seeds: Vec<u64> = given.iter().map(Branch::seed).collect();
    if seeds != config.seeds {
        return Err(config_error(
            "branches",
            format!(
                "branches of seeds {seeds:?}, the config's are {:?}",
                config.seeds
            ),
        ));
    }
    let shared = config.shared_episodes();
    if let Some(b) = given.iter().find(|b| b.episodes() != shared || shared == 0) {
        return Err(config_error(
            "branches",
            format!(
                "a branch of {} episodes, the scenarios share {shared}",
                b.episodes()
            ),
        ));
    }
    Ok(given)
}

fn scenario_result(
    params: &ModelParams,
    config: &AdaptConfig,
    s: Scenario,
    env: qpdw_control::WalkerEnvConfig,
    runs: &[SeedRun],
    fresh: &[SeedRun],
    fresh_env: qpdw_control::WalkerEnvConfig,
) -> Result<ScenarioResult, ExperimentError> {
    let new_walker = s.new_walker(params);
    new_walker.check(Variant::KneeFree)?;
    let settled_from = s.settled_from(config.change_episode, config.ramp_episodes);
    Ok(ScenarioResult {
        scenario: s,
        description: s.description(params, config.ramp_episodes),
        new_walker,
        change_episode: config.change_episode,
        settled_from,
        episodes: config.episodes(s),
        adapting: outcome::outcome(&new_walker, &env, runs, settled_from)?,
        fresh: outcome::outcome(&new_walker, &fresh_env, fresh, 0)?,
        fresh_start: [fresh_env.theta0, fresh_env.omega0],
        steps: curves::steps_band(runs, 0)?,
        fresh_steps: curves::steps_band(fresh, settled_from)?,
        recovery: curves::recovery_band(runs)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> AdaptConfig {
        AdaptConfig {
            seeds: vec![0, 1],
            change_episode: 30,
            after: WALKING_RATE_WINDOW,
            ramp_episodes: 20,
            ..AdaptConfig::default()
        }
    }

    fn field_of(c: &AdaptConfig) -> String {
        match c.validate() {
            Err(ExperimentError::Config { field, .. }) => field.to_string(),
            Err(ExperimentError::Limit(limits::LimitError::OutOfRange { field, .. })) => {
                field.to_string()
            }
            Err(ExperimentError::Spec(e)) => e.field,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn invalid_settings_are_refused_naming_the_field() {
        let ok = small();
        assert!(ok.validate().is_ok());
        let cases: Vec<(AdaptConfig, &str)> = vec![
            (
                AdaptConfig {
                    seeds: vec![],
                    ..small()
                },
                "seeds",
            ),
            (
                AdaptConfig {
                    seeds: (0..2000).collect(),
                    ..small()
                },
                "seeds",
            ),
            (
                AdaptConfig {
                    scenarios: vec![],
                    ..small()
                },
                "scenarios",
            ),
            (
                AdaptConfig {
                    scenarios: vec![Scenario::Level, Scenario::Level],
                    ..small()
                },
                "scenarios",
            ),
            (
                AdaptConfig {
                    change_episode: 0,
                    ..small()
                },
                "change_episode",
            ),
            (
                AdaptConfig {
                    after: 10,
                    ..small()
                },
                "after",
            ),
            (
                AdaptConfig {
                    ramp_episodes: 0,
                    ..small()
                },
                "ramp_episodes",
            ),
            (
                AdaptConfig {
                    change_episode: 90_000,
                    ..small()
                },
                "episodes",
            ),
            (
                AdaptConfig {
                    overrides: vec![SpecOverride::parse("regularty=1").unwrap()],
                    ..small()
                },
                "regularty",
            ),
        ];
        for (c, field) in cases {
            assert_eq!(field_of(&c), field, "{c:?}");
        }
        // No ramp, no ramp check.
        let no_ramp = AdaptConfig {
            scenarios: vec![Scenario::Level],
            ramp_episodes: 0,
            ..small()
        };
        assert!(no_ramp.validate().is_ok());
        // An unknown scenario in a JSON config names it.
        let e = serde_json::from_str::<AdaptConfig>(r#"{"scenarios": ["uphill"]}"#).unwrap_err();
        assert!(e.to_string().contains("uphill"), "{e}");
    }

    /// The whole experiment on 2 seeds is the same on 1 and on 2 threads; every
    /// scenario's adapting runs are as long as its schedule, its curves cover them.
    #[test]
    fn the_experiment_is_the_same_for_any_thread_count() {
        let params = ModelParams::default();
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(&params, &small()))
                .unwrap()
        };
        let one = on(1);
        assert_eq!(one, on(2));
        for r in &one.scenarios {
            assert_eq!(r.adapting.seeds.len(), 2);
            assert_eq!(r.steps.centre.len(), small().episodes(r.scenario));
            assert_eq!(r.fresh_steps.centre.len(), small().after);
            assert_eq!(r.fresh_steps.first_episode, r.settled_from);
        }
        let ramp = &one.scenarios[3];
        assert_eq!((ramp.settled_from, ramp.episodes), (50, 90));
        // (b) and (d) end on the same walker: one fresh learner for both.
        assert_eq!(one.scenarios[1].fresh, one.scenarios[3].fresh);
    }

    /// Every scenario's adapting runs (branched from one run per seed) are the scheduled
    /// runs trained from scratch: the same outcome and the same curves.
    #[test]
    fn branched_scenarios_are_the_scheduled_runs_from_scratch() {
        let params = ModelParams::default();
        let config = small();
        let study = run(&params, &config).unwrap();
        let spec = config.validate().unwrap();
        let model = learning::knee_free(&params).unwrap();
        let env = stage1::learning_env(&params).unwrap();
        for r in &study.scenarios {
            let s = r.scenario;
            let tc = TrainConfig {
                schedule: Some(s.schedule(&params, config.change_episode, config.ramp_episodes)),
                ..config.train_config(config.episodes(s), env)
            };
            let scratch: Vec<SeedRun> = config
                .seeds
                .iter()
                .map(|&seed| learning::train_spec(&model, &spec, &tc, seed).unwrap())
                .collect();
            let judged = outcome::outcome(&r.new_walker, &env, &scratch, r.settled_from).unwrap();
            assert_eq!(judged, r.adapting, "{s:?}");
            assert_eq!(curves::steps_band(&scratch, 0).unwrap(), r.steps, "{s:?}");
            assert_eq!(
                curves::recovery_band(&scratch).unwrap(),
                r.recovery,
                "{s:?}"
            );
        }
    }

    /// Fresh learners read off longer runs from scratch (item 5's) equal trained ones.
    #[test]
    fn fresh_learners_read_off_longer_runs_equal_trained_ones() {
        let params = ModelParams::default();
        let config = AdaptConfig {
            scenarios: vec![Scenario::Steeper],
            ..small()
        };
        let spec = config.validate().unwrap();
        let steep = Scenario::Steeper.new_walker(&params);
        let slopes = slopes::SlopesConfig {
            slopes: vec![steep.slope],
            seeds: config.seeds.clone(),
            episodes: config.after + 25,
            ..slopes::SlopesConfig::default()
        };
        let (_, runs) = slopes::from_scratch_runs(&params, &slopes).unwrap();
        let known = KnownRuns {
            params: &runs[0].0,
            spec: &spec,
            runs: &runs[0].1,
        };
        let read = run_with(&params, &config, &[known]).unwrap();
        assert_eq!(read, run(&params, &config).unwrap());
    }

    /// Branches trained elsewhere (as the report's learning runs keep them) give the
    /// study with its own branches; branches of other seeds, another length or another
    /// learner are refused, naming the branches.
    #[test]
    fn given_branches_give_the_study_and_foreign_ones_are_refused() {
        let params = ModelParams::default();
        let config = AdaptConfig {
            scenarios: vec![Scenario::Level],
            ..small()
        };
        let spec = config.validate().unwrap();
        let model = learning::knee_free(&params).unwrap();
        let env = stage1::learning_env(&params).unwrap();
        let own = run(&params, &config).unwrap();
        let train = |spec: &LearnerSpec, episodes: usize, seeds: &[u64]| -> Branches {
            let tc = config.train_config(episodes, env);
            seeds
                .iter()
                .map(|&s| branch::branch_at(&model, spec, &tc, s).unwrap())
                .collect()
        };
        let shared = config.shared_episodes();
        let given = train(&spec, shared, &config.seeds);
        assert_eq!(
            run_reusing(&params, &config, &[], Some(given)).unwrap(),
            own
        );
        let foreign = [
            train(&spec, shared, &[config.seeds[0]]),
            train(&spec, shared - 1, &config.seeds),
            train(&Preset::Stable.spec(), shared, &config.seeds),
        ];
        for b in foreign {
            match run_reusing(&params, &config, &[], Some(b)) {
                Err(ExperimentError::Config { field, .. }) => {
                    assert!(["branches", "branch"].contains(&field), "{field}")
                }
                other => panic!("{other:?}"),
            }
        }
    }
}
