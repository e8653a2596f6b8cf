//! Walker schedules and warm starts in the walker's training runs (issue 31): a
//! scheduled run's episodes see the new walker from the change on and not before, it
//! resumes bit for bit on either side of a change, its schedule is part of its identity,
//! and a warm start begins where its source checkpoint's learner ended.

use std::path::{Path, PathBuf};

use biped_dynamics::ModelParams;
use pg_rl::ActorCritic;
use qpdw_experiments::ExperimentError;
use qpdw_experiments::learning::checkpoint::{Checkpoint, CheckpointError};
use qpdw_experiments::learning::{self, InitFrom, Schedule, SeedRun, TrainConfig};

use super::{bits, config};

/// The change of the scheduled runs below (the stable preset evaluates every 10
/// episodes: one evaluation falls on it).
const CHANGE: usize = 20;

fn steeper(from: usize, slope: f64) -> Schedule {
    Schedule::from_json_str(&format!(
        r#"{{"phases": [{{"from_episode": {from}, "params": {{"slope": {slope}}}}}]}}"#
    ))
    .unwrap()
}

fn scheduled(episodes: usize, every: usize, slope: f64) -> TrainConfig {
    TrainConfig {
        schedule: Some(steeper(CHANGE, slope)),
        ..config(episodes, every)
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("qpdw-adapt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `cfg`'s run of `seed` into `dir`, killed after `after` episodes.
fn kill(cfg: &TrainConfig, seed: u64, dir: &Path, after: usize) {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    let count = std::sync::atomic::AtomicUsize::new(0);
    let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        learning::train_seed(&model, cfg, seed, Some(dir), &|| {
            if count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == after {
                panic!("simulated kill");
            }
        })
    }));
    assert!(killed.is_err(), "the run should have been killed");
}

fn run(cfg: &TrainConfig, seed: u64, dir: Option<&Path>) -> Result<SeedRun, ExperimentError> {
    let model = learning::knee_free(&ModelParams::default()).unwrap();
    learning::train_seed(&model, cfg, seed, dir, &|| {})
}

#[test]
fn a_scheduled_run_sees_the_new_walker_from_its_change_on_and_not_before() {
    let plain = run(&config(30, 0), 9, None).unwrap();
    let steep = run(&scheduled(30, 0, 0.09), 9, None).unwrap();
    assert_eq!(
        plain.episodes[..CHANGE],
        steep.episodes[..CHANGE],
        "the same episodes before the change"
    );
    let before = |r: &SeedRun| r.evaluations.iter().filter(|e| e.episode < CHANGE).count();
    assert_eq!(
        plain.evaluations[..before(&plain)],
        steep.evaluations[..before(&steep)]
    );
    let walked = |r: &SeedRun| (r.episodes[CHANGE].steps, r.episodes[CHANGE].distance);
    assert_ne!(
        walked(&plain),
        walked(&steep),
        "another walker from episode {CHANGE}"
    );
    // The evaluation at the change scores τ̄ on the walker of the episodes after it.
    let at = |r: &SeedRun| r.evaluations.iter().find(|e| e.episode == CHANGE).copied();
    assert!(at(&plain).is_some(), "an evaluation at the change");
    assert_ne!(at(&plain), at(&steep));
}

#[test]
fn a_scheduled_run_resumes_bit_for_bit_on_either_side_of_the_change() {
    let cfg = scheduled(30, 5, 0.09);
    let fresh = run(&cfg, 9, None).unwrap();
    for (name, after) in [("before", 12), ("at", 22), ("after", 27)] {
        // Killed after 12 episodes: the last checkpoint (10) is before the change at 20;
        // after 22: it is at the change (the next episode is the first on the new
        // walker); after 27: it is after the change (25).
        let dir = scratch(name);
        kill(&cfg, 9, &dir, after);
        let resumed = run(&cfg, 9, Some(&dir)).unwrap();
        assert_eq!(
            bits(std::slice::from_ref(&resumed)),
            bits(std::slice::from_ref(&fresh)),
            "{name}"
        );
        assert_eq!(resumed, fresh, "{name}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn the_schedule_is_part_of_the_runs_identity() {
    let dir = scratch("identity");
    let cfg = scheduled(30, 5, 0.09);
    kill(&cfg, 9, &dir, 7);
    let refused = |other: &TrainConfig| match run(other, 9, Some(&dir)) {
        Err(ExperimentError::Checkpoint(CheckpointError::Mismatch { field, .. })) => field,
        other => panic!("not refused as another run: {other:?}"),
    };
    assert_eq!(
        refused(&scheduled(30, 5, 0.06)),
        "train.schedule.phases[0].params.slope"
    );
    assert_eq!(refused(&config(30, 5)), "train.schedule");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_invalid_schedule_stops_the_run_before_its_first_episode() {
    let cfg = TrainConfig {
        schedule: Some(steeper(30, 0.09)),
        ..config(30, 0)
    };
    let err = run(&cfg, 9, None).unwrap_err();
    assert!(
        matches!(&err, ExperimentError::Schedule(e) if e.field == "schedule.phases[0].from_episode" && e.value == "30"),
        "{err}"
    );
}

/// A finished 20-episode run of seed 1 with its checkpoint in `dir`.
fn source(dir: &Path) -> PathBuf {
    run(&config(20, 20), 1, Some(dir)).unwrap();
    learning::checkpoint_path(dir, config(20, 20).preset, 1)
}

#[test]
fn a_warm_start_begins_at_the_source_learners_mean_and_draws_its_own_numbers() {
    let dir = scratch("warm");
    let path = source(&dir);
    let cp = Checkpoint::<ActorCritic<4>>::load_any(&path).unwrap();
    let init = InitFrom::read::<ActorCritic<4>>(&path).unwrap();
    assert_eq!((init.episodes, &init.checksum), (20, &cp.checksum));
    let end = cp.learner.state.mean_action();
    assert_ne!(end, [0.0; 4], "the source has learned something");
    let cfg = TrainConfig {
        init_from: Some(init.clone()),
        ..config(6, 0)
    };
    let warm = run(&cfg, 5, None).unwrap();
    assert_eq!(
        warm.initial_mean.as_deref(),
        Some(&end),
        "the source's τ̄ (within the same bounds)"
    );
    assert_eq!(warm.mean_after(0), Some(end));
    let fresh = run(&config(6, 0), 5, None).unwrap();
    assert_eq!(fresh.initial_mean, None);
    assert_ne!(warm.episodes[0], fresh.episodes[0]);
    // The same source under another seed draws other episodes.
    let other = run(&cfg, 6, None).unwrap();
    assert_ne!(other.episodes, warm.episodes);
    // `train --json`'s report records the source.
    let settings = qpdw_experiments::commands::RunSettings {
        episodes: 2,
        init_from: Some(path.clone()),
        ..Default::default()
    };
    let p = ModelParams::default();
    let preset = config(2, 0).preset;
    let report = qpdw_experiments::commands::train_in_memory_until(
        &p,
        preset,
        &preset.spec(),
        &[5],
        &settings,
        &|| false,
    )
    .unwrap();
    assert_eq!(report.init_from, Some(init));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_corrupt_wrong_kind_or_changed_source_is_refused() {
    let dir = scratch("warm-bad");
    let path = source(&dir);
    let read = |p: &Path| InitFrom::read::<ActorCritic<4>>(p).unwrap_err();
    assert!(matches!(
        read(&dir.join("none.json")),
        CheckpointError::Io(_)
    ));
    let text = std::fs::read_to_string(&path).unwrap();
    let cut = dir.join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    assert!(matches!(read(&cut), CheckpointError::Corrupt { .. }));
    let kind = dir.join("kind.json");
    std::fs::write(
        &kind,
        text.replace("\"kind\":\"actor-critic\"", "\"kind\":\"es\""),
    )
    .unwrap();
    assert!(
        matches!(read(&kind), CheckpointError::Learner { field, .. } if field == "learner.kind")
    );
    // A source that changed after the run recorded it is refused when a seed starts.
    let init = InitFrom::read::<ActorCritic<4>>(&path).unwrap();
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    run(&config(21, 21), 1, Some(&other)).unwrap();
    std::fs::copy(
        learning::checkpoint_path(&other, config(21, 21).preset, 1),
        &path,
    )
    .unwrap();
    let cfg = TrainConfig {
        init_from: Some(init),
        ..config(4, 0)
    };
    let err = run(&cfg, 5, None).unwrap_err();
    assert!(
        matches!(
            &err,
            ExperimentError::Checkpoint(CheckpointError::SourceChanged { .. })
        ),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
