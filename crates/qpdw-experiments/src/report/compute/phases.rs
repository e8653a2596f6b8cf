//! The report's long runs in two phases (issue 33).
//!
//! **Phase 1** ([`run_phase_one`]) runs every independent job of the learning, returned-
//! controller and black-box sections in one parallel loop: each preset's learning run on
//! every tuning seed, each preset's study run on every held-out seed, each black-box
//! learner on every seed of both sets, and the Nelder–Mead search for the most stable
//! gait. Run section after section, the cores idled in each section's tail (the last
//! long seeds, the single-threaded search); in one loop, sorted longest first, they
//! stay busy.
//!
//! **Phase 2** ([`judge_phase_two`]) judges what phase 1 ran, every preset at once: the
//! learning summaries, and the returned controllers of both seed sets. The study's runs
//! on the tuning seeds are not trained again: the first `study_episodes` episodes of
//! the learning run are the study's run ([`crate::compute::stability::prefix`]); a run whose
//! history does not determine its prefix (restarts, numerical failures) is trained.
//!
//! The learning runs of the adaptation section's learner, on the tuning seeds and (when
//! the section runs there) the held-out seeds, keep their state after the episodes the
//! section's scenarios share ([`LearningBranch`]): the section branches from them
//! instead of training those episodes again.
//!
//! Every job is deterministic and the results are collected in job order, so the report
//! is the same for any thread count.

use std::time::Instant;

use biped_dynamics::{Model, ModelParams};
use qpdw_control::WalkerEnvConfig;
use rayon::prelude::*;

use super::super::{BlackBoxReport, ReportConfig, ReturnedStudy};
use crate::ExperimentError;
use crate::compute::adapt::Branches;
use crate::compute::baselines::{self, BlackBox, BlackBoxRun, MostStable};
use crate::compute::learning::branch::{self, Branch};
use crate::compute::learning::{self, Preset, SeedRun, TrainConfig};
use crate::compute::learning_summary::{self, LearningSummary};
use crate::compute::stability::{self, BasinPlan};

/// The Nelder–Mead starts of the most stable gait.
const MOST_STABLE_STARTS: [[f64; 4]; 3] = [
    crate::compute::analysis::REFERENCE_TAU,
    [0.9, 0.2, 0.9, 0.5],
    [2.0, 0.1, 0.9, 0.1],
];

/// Nelder–Mead iterations per start of the most stable gait.
pub(super) const MOST_STABLE_ITERATIONS: usize = 60;

/// One independent job of phase 1.
#[derive(Clone, Copy, Debug)]
enum Job {
    /// A preset's learning run (`episodes`) on the i-th tuning seed: (preset index,
    /// seed index, seed).
    Learn(usize, usize, u64),
    /// A preset's study run (`study_episodes`) on the i-th held-out seed.
    HeldOut(usize, usize, u64),
    /// A black-box learner (its index in [`BlackBox::ALL`]) on the i-th seed of the
    /// tuning seeds followed by the held-out seeds (`study_episodes`).
    BlackBox(usize, usize, u64),
    /// The most stable gait.
    MostStable,
}

impl Job {
    /// The timing row the job's seconds are summed into.
    fn kind(self) -> &'static str {
        match self {
            Job::Learn(..) => "learning (all presets)",
            Job::HeldOut(..) => "returned-controller training, held-out seeds",
            Job::BlackBox(..) => "black-box learners",
            Job::MostStable => "the most stable gait (Nelder–Mead)",
        }
    }

    /// A rough cost rank (larger first) so that the long jobs do not end the loop: the
    /// steered presets evaluate often and learn longest, the search is one long job.
    fn rank(self, presets: &[Preset]) -> usize {
        let preset = |i: usize| match presets[i] {
            Preset::Adaptive => 8,
            Preset::Efficient => 7,
            Preset::Stable => 6,
            Preset::Selecting => 5,
            _ => 1,
        };
        match self {
            Job::MostStable => 10,
            Job::Learn(p, ..) => 2 * preset(p),
            Job::HeldOut(p, ..) => preset(p),
            Job::BlackBox(..) => 3,
        }
    }
}

/// The learning runs that keep a branch: those of `preset`, after `episodes` episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct LearningBranch {
    /// The preset.
    pub(super) preset: Preset,
    /// Episodes before the branch point.
    pub(super) episodes: usize,
}

/// What a job returns.
enum Done {
    Run(SeedRun),
    /// A learning run and its branch.
    Branched(SeedRun, Box<Branch<pg_rl::ActorCritic<4>>>),
    BlackBox(Box<BlackBoxRun>),
    MostStable(Box<MostStable>),
}

/// Phase 1's results, by job, in the report's order.
pub(super) struct PhaseOne {
    presets: Vec<Preset>,
    /// Per preset, its learning runs on the tuning seeds.
    learning: Vec<Vec<SeedRun>>,
    /// Per preset, its study runs on the held-out seeds.
    held_out: Vec<Vec<SeedRun>>,
    /// The branches of the [`LearningBranch`] preset's learning runs, by tuning seed.
    branches: Vec<Branch<pg_rl::ActorCritic<4>>>,
    /// The same of its held-out study runs, by held-out seed (with the held-out
    /// adaptation set only).
    held_out_branches: Vec<Branch<pg_rl::ActorCritic<4>>>,
    /// Per black-box learner, its runs on the tuning then the held-out seeds.
    black_box: Vec<(Vec<BlackBoxRun>, Vec<BlackBoxRun>)>,
    most_stable: Option<MostStable>,
    /// Seconds of the jobs, summed per kind (job order: not thread-dependent).
    seconds: Vec<(&'static str, f64)>,
}

impl PhaseOne {
    /// The summed seconds of the jobs of each kind (rows of the timing table).
    pub(super) fn job_seconds(&self) -> Vec<(String, f64)> {
        self.seconds
            .iter()
            .map(|(k, s)| (format!("  {k}: job-seconds, summed over the threads"), *s))
            .collect()
    }

    /// The branches of the [`LearningBranch`] preset's runs, one per seed in order, of
    /// the tuning seeds and of the held-out seeds (each `None` without a branch plan for
    /// that set, or once taken).
    pub(super) fn take_branches(&mut self, n: usize) -> [Option<Branches>; 2] {
        [&mut self.branches, &mut self.held_out_branches].map(|b| {
            let branches = std::mem::take(b);
            (n > 0 && branches.len() == n).then_some(branches)
        })
    }

    /// The black-box section's results.
    pub(super) fn black_box_report(
        &mut self,
        config: &ReportConfig,
    ) -> Result<BlackBoxReport, ExperimentError> {
        let budget = config.study_episodes;
        let runs = std::mem::take(&mut self.black_box);
        let (learners, held_out) = BlackBox::ALL
            .iter()
            .zip(runs)
            .map(|(&l, (tuning, held))| {
                (
                    baselines::aggregate_black_box(l, budget, tuning),
                    baselines::aggregate_black_box(l, budget, held),
                )
            })
            .unzip();
        Ok(BlackBoxReport {
            learners,
            held_out,
            most_stable: self.most_stable.take().ok_or(ExperimentError::Config {
                field: "most_stable",
                reason: "the search did not run".into(),
            })?,
        })
    }
}

/// The held-out seeds: the tuning seeds shifted to `held_out_base`.
fn held_out_seeds(seeds: &[u64], config: &ReportConfig) -> Vec<u64> {
    seeds
        .iter()
        .map(|s| s - config.base_seed + config.held_out_base)
        .collect()
}

fn train_config(preset: Preset, episodes: usize, env: &WalkerEnvConfig) -> TrainConfig {
    TrainConfig {
        preset,
        episodes,
        env: *env,
        checkpoint_every: 0,
        ..TrainConfig::default()
    }
}

/// Phase 1 (module docs): every independent run, in one parallel loop; the most stable
/// gait with `iterations` Nelder–Mead iterations per start; the learning runs of
/// `branch`'s preset keep their branch.
pub(super) fn run_phase_one(
    params: &ModelParams,
    model: &Model,
    env: &WalkerEnvConfig,
    seeds: &[u64],
    config: &ReportConfig,
    iterations: usize,
    branch: Option<LearningBranch>,
) -> Result<PhaseOne, ExperimentError> {
    crate::infra::limits::train(seeds.len(), config.study_episodes, 0, config.presets.len())?;
    let held = held_out_seeds(seeds, config);
    let mut jobs: Vec<Job> = vec![Job::MostStable];
    for p in 0..config.presets.len() {
        jobs.extend(seeds.iter().enumerate().map(|(i, &s)| Job::Learn(p, i, s)));
        jobs.extend(held.iter().enumerate().map(|(i, &s)| Job::HeldOut(p, i, s)));
    }
    for l in 0..BlackBox::ALL.len() {
        let both = seeds.iter().chain(&held).enumerate();
        jobs.extend(both.map(|(i, &s)| Job::BlackBox(l, i, s)));
    }
    // Longest first (a stable sort: ties keep the report's order).
    jobs.sort_by_key(|j| std::cmp::Reverse(j.rank(&config.presets)));
    let episodes = seeds.len() * config.presets.len() * (config.episodes + config.study_episodes);
    let bar = crate::infra::progress::bar(episodes as u64, "training", config.progress);
    let done: Vec<(Done, f64)> = jobs
        .par_iter()
        .with_max_len(1)
        .map(|&job| {
            let clock = Instant::now();
            let tick = || bar.inc(1);
            let done = run_job(job, (params, model, env), config, iterations, branch, &tick)?;
            Ok((done, clock.elapsed().as_secs_f64()))
        })
        .collect::<Result<_, ExperimentError>>()?;
    bar.finish_and_clear();
    Ok(sort_out(&jobs, done, config, seeds.len()))
}

/// Runs one job of phase 1 (`tick` after every training episode).
fn run_job(
    job: Job,
    (params, model, env): (&ModelParams, &Model, &WalkerEnvConfig),
    config: &ReportConfig,
    iterations: usize,
    branch: Option<LearningBranch>,
    tick: &(dyn Fn() + Sync),
) -> Result<Done, ExperimentError> {
    Ok(match job {
        Job::Learn(p, _, s) => {
            let tc = train_config(config.presets[p], config.episodes, env);
            learning_run(model, &tc, branch, s, tick)?
        }
        Job::HeldOut(p, _, s) => {
            let tc = train_config(config.presets[p], config.study_episodes, env);
            let branch = branch.filter(|_| config.adaptation_held_out);
            learning_run(model, &tc, branch, s, tick)?
        }
        Job::BlackBox(l, _, s) => Done::BlackBox(Box::new(baselines::run_black_box(
            params,
            &baselines::black_box_env(env),
            BlackBox::ALL[l],
            s,
            config.study_episodes,
        )?)),
        Job::MostStable => Done::MostStable(Box::new(baselines::most_stable(
            params,
            env,
            &MOST_STABLE_STARTS,
            iterations,
        )?)),
    })
}

/// The run of `tc` on `seed`: through its branch if `branch` names its preset and ends
/// within the run, else trained straight through.
fn learning_run(
    model: &Model,
    tc: &TrainConfig,
    branch: Option<LearningBranch>,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Done, ExperimentError> {
    match branch.filter(|b| b.preset == tc.preset && b.episodes <= tc.episodes) {
        Some(b) => branched_run(model, tc, b.episodes, seed, tick),
        None => Ok(Done::Run(learning::train_seed(
            model, tc, seed, None, tick,
        )?)),
    }
}

/// The learning run of `tc` on `seed` through its branch after `episodes` episodes
/// (bit for bit the run trained straight through: `branch::train_from_branch`).
fn branched_run(
    model: &Model,
    tc: &TrainConfig,
    episodes: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Done, ExperimentError> {
    let spec = tc.preset.spec();
    spec.validate()?;
    let short = TrainConfig {
        episodes,
        ..tc.clone()
    };
    let b = branch::branch_at::<pg_rl::ActorCritic<4>>(model, &spec, &short, seed)?;
    let run = branch::train_from_branch(model, &spec, tc, &b)?;
    // The branched loops take no progress hook: the run's episodes, counted at its end.
    (0..tc.episodes).for_each(|_| tick());
    Ok(Done::Branched(run, Box::new(b)))
}

/// Phase 1's results put back by job (jobs ran in cost order).
fn sort_out(jobs: &[Job], done: Vec<(Done, f64)>, config: &ReportConfig, n: usize) -> PhaseOne {
    let presets = config.presets.clone();
    let np = presets.len();
    let slot = |v: Vec<Option<SeedRun>>| v.into_iter().flatten().collect::<Vec<_>>();
    let mut learn: Vec<Vec<Option<SeedRun>>> = vec![vec![None; n]; np];
    let mut held: Vec<Vec<Option<SeedRun>>> = vec![vec![None; n]; np];
    let mut branches: Vec<Option<Branch<pg_rl::ActorCritic<4>>>> = (0..n).map(|_| None).collect();
    let mut held_branches: Vec<Option<Branch<pg_rl::ActorCritic<4>>>> =
        (0..n).map(|_| None).collect();
    let mut black: Vec<Vec<Option<BlackBoxRun>>> = vec![vec![None; 2 * n]; BlackBox::ALL.len()];
    let mut most_stable = None;
    let mut seconds: Vec<(&'static str, f64)> = Vec::new();
    for (&job, (result, secs)) in jobs.iter().zip(done) {
        match seconds.iter_mut().find(|(k, _)| *k == job.kind()) {
            Some((_, t)) => *t += secs,
            None => seconds.push((job.kind(), secs)),
        }
        match (job, result) {
            (Job::Learn(p, i, _), Done::Run(r)) => learn[p][i] = Some(r),
            (Job::Learn(p, i, _), Done::Branched(r, b)) => {
                learn[p][i] = Some(r);
                branches[i] = Some(*b);
            }
            (Job::HeldOut(p, i, _), Done::Run(r)) => held[p][i] = Some(r),
            (Job::HeldOut(p, i, _), Done::Branched(r, b)) => {
                held[p][i] = Some(r);
                held_branches[i] = Some(*b);
            }
            (Job::BlackBox(l, i, _), Done::BlackBox(r)) => black[l][i] = Some(*r),
            (Job::MostStable, Done::MostStable(m)) => most_stable = Some(*m),
            _ => unreachable!("every job returns its own kind of result"),
        }
    }
    let black_box = black
        .into_iter()
        .map(|runs| {
            let mut runs: Vec<BlackBoxRun> = runs.into_iter().flatten().collect();
            let held = runs.split_off(n.min(runs.len()));
            (runs, held)
        })
        .collect();
    PhaseOne {
        presets,
        learning: learn.into_iter().map(slot).collect(),
        held_out: held.into_iter().map(slot).collect(),
        branches: branches.into_iter().flatten().collect(),
        held_out_branches: held_branches.into_iter().flatten().collect(),
        black_box,
        most_stable,
        seconds,
    }
}

/// Phase 2's results: every preset's runs, its learning summary, its study.
type Judged = (
    Vec<(Preset, Vec<SeedRun>)>,
    Vec<LearningSummary>,
    Vec<ReturnedStudy>,
);

/// Phase 2 (module docs): the learning summaries and both studies of every preset.
pub(super) fn judge_phase_two(
    params: &ModelParams,
    model: &Model,
    env: &WalkerEnvConfig,
    first: &mut PhaseOne,
    config: &ReportConfig,
) -> Result<Judged, ExperimentError> {
    let learning = std::mem::take(&mut first.learning);
    let held_out = std::mem::take(&mut first.held_out);
    let per_preset: Vec<(LearningSummary, ReturnedStudy)> = first
        .presets
        .par_iter()
        .zip(&learning)
        .zip(&held_out)
        .map(|((&preset, runs), held)| {
            let summary = learning_summary::summarize_learning(
                params,
                &train_config(preset, config.episodes, env),
                runs,
            )?;
            let tc = train_config(preset, config.study_episodes, env);
            let plan = (config.study_basin > 0 && preset.spec().selection.is_some())
                .then(|| BasinPlan::sampled(config.study_basin));
            let tuning = study_runs_of(model, &tc, runs)?;
            let (a, b) = rayon::join(
                || stability::study_runs_with(params, &tc, &tuning, plan.as_ref()),
                || stability::study_runs_with(params, &tc, held, plan.as_ref()),
            );
            Ok((summary, (preset, a?, b?)))
        })
        .collect::<Result<_, ExperimentError>>()?;
    let (summaries, studies) = per_preset.into_iter().unzip();
    let learning = first.presets.iter().copied().zip(learning).collect();
    Ok((learning, summaries, studies))
}

/// The study's runs on the tuning seeds: the learning runs' first `tc.episodes`
/// episodes, or (where the history does not determine them) trained.
fn study_runs_of(
    model: &Model,
    tc: &TrainConfig,
    learning: &[SeedRun],
) -> Result<Vec<SeedRun>, ExperimentError> {
    learning
        .par_iter()
        .map(
            |run| match stability::prefix::first_episodes(model, tc, run, tc.episodes)? {
                Some(short) => Ok(short),
                None => learning::train_seed(model, tc, run.seed, None, &|| {}),
            },
        )
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> ReportConfig {
        ReportConfig {
            seeds: 2,
            episodes: 40,
            presets: vec![Preset::Recommended, Preset::Stable],
            progress: false,
            study_episodes: 30,
            study_basin: 6,
            ..ReportConfig::default()
        }
    }

    /// Both phases on `threads` threads, as JSON.
    fn phases_json(threads: usize) -> (String, PhaseOne) {
        let params = ModelParams::default();
        let model = learning::knee_free(&params).unwrap();
        let env = crate::compute::stage1::learning_env(&params).unwrap();
        let config = small();
        let seeds = [0, 1];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut first = run_phase_one(&params, &model, &env, &seeds, &config, 2, None).unwrap();
            let judged = judge_phase_two(&params, &model, &env, &mut first, &config).unwrap();
            let bb = first.black_box_report(&config).unwrap();
            (serde_json::to_string(&(judged, bb)).unwrap(), first)
        })
    }

    /// Learning and held-out runs that keep a branch are the runs trained straight
    /// through, and keep one branch per seed of the asked length.
    #[test]
    fn branched_learning_runs_are_the_runs_and_keep_their_branches() {
        let params = ModelParams::default();
        let model = learning::knee_free(&params).unwrap();
        let env = crate::compute::stage1::learning_env(&params).unwrap();
        let config = ReportConfig {
            presets: vec![Preset::Stable],
            ..small()
        };
        let branch = LearningBranch {
            preset: Preset::Stable,
            episodes: 15,
        };
        let phase = |b| run_phase_one(&params, &model, &env, &[0, 1], &config, 0, b).unwrap();
        let (mut branched, plain) = (phase(Some(branch)), phase(None));
        assert_eq!(branched.learning, plain.learning);
        assert_eq!(branched.held_out, plain.held_out);
        let [kept, held] = branched.take_branches(2).map(Option::unwrap);
        let seeds: Vec<(u64, usize)> = kept.iter().map(|b| (b.seed(), b.episodes())).collect();
        assert_eq!(seeds, [(0, 15), (1, 15)]);
        let seeds: Vec<u64> = held.iter().map(|b| b.seed()).collect();
        assert_eq!(seeds, [100, 101]);
        assert_eq!(
            kept[1].run().episodes[..],
            plain.learning[0][1].episodes[..15]
        );
        assert_eq!(
            held[0].run().episodes[..],
            plain.held_out[0][0].episodes[..15]
        );
        assert!(
            branched.take_branches(2).iter().all(Option::is_none),
            "taken once"
        );
    }

    /// The two phases give the same results on one thread and on three, and what they
    /// give is what the sections run one after another gave: the tuning seeds' study
    /// (read off the learning runs) is the study of runs trained for it, and the black
    /// boxes are `study_black_box`'s.
    #[test]
    fn phases_are_the_sections_for_any_thread_count() {
        let (one, _) = phases_json(1);
        let (three, _) = phases_json(3);
        assert_eq!(one, three);
        let params = ModelParams::default();
        let env = crate::compute::stage1::learning_env(&params).unwrap();
        let config = small();
        let ((learning, _, studies), bb): (Judged, BlackBoxReport) =
            serde_json::from_str(&one).unwrap();
        assert_eq!(learning.len(), 2);
        for (preset, tuning, held) in &studies {
            let tc = train_config(*preset, config.study_episodes, &env);
            let plan =
                (preset.spec().selection.is_some()).then(|| BasinPlan::sampled(config.study_basin));
            let trained = stability::study(&params, &tc, &[0, 1], plan.as_ref()).unwrap();
            assert_eq!(tuning, &trained, "{preset:?}");
            let trained_held = stability::study(&params, &tc, &[100, 101], plan.as_ref()).unwrap();
            assert_eq!(held, &trained_held, "{preset:?}");
        }
        // The black boxes learn at their own accuracy: at the model's accuracy the runs
        // differ (in their best returns at least).
        let bb_env = baselines::black_box_env(&env);
        assert_eq!(bb_env.accuracy, baselines::BLACK_BOX_ACCURACY);
        for (l, study) in BlackBox::ALL.iter().zip(&bb.learners) {
            let direct =
                baselines::study_black_box(&params, &bb_env, *l, &[0, 1], config.study_episodes)
                    .unwrap();
            assert_eq!(study, &direct);
            let model =
                baselines::study_black_box(&params, &env, *l, &[0, 1], config.study_episodes)
                    .unwrap();
            assert_ne!(study, &model, "{l:?}");
        }
        assert_eq!(bb.held_out[0].runs[0].seed, 100);
    }
}
