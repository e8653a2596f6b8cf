//! Resume safety (docs/reliability.md): a checkpoint resumes only the run it was written
//! by, and a damaged or edited one is refused with an error that says what is wrong.

use std::path::{Path, PathBuf};

use biped_dynamics::{Model, ModelParams};
use qpdw_control::WalkerEnvConfig;
use qpdw_experiments::ExperimentError;
use qpdw_experiments::learning::checkpoint::CheckpointError;
use qpdw_experiments::learning::{self, Preset, TrainConfig};
use serde_json::Value;

const SEED: u64 = 3;

fn config(preset: Preset) -> TrainConfig {
    TrainConfig {
        preset,
        episodes: 6,
        env: WalkerEnvConfig {
            omega0: 65.0 * std::f64::consts::PI / 180.0,
            ..WalkerEnvConfig::default()
        },
        checkpoint_every: 2,
        ..TrainConfig::default()
    }
}

fn model(params: &ModelParams) -> Model {
    learning::knee_free(params).unwrap()
}

/// A scratch directory holding the checkpoint of a 6-episode run killed during episode
/// 5 (its last checkpoint is at episode 4), and the checkpoint's path.
fn killed_run(name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("qpdw-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = config(Preset::Recommended);
    let count = std::sync::atomic::AtomicUsize::new(0);
    let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        learning::train_seed(
            &model(&ModelParams::default()),
            &cfg,
            SEED,
            Some(&dir),
            &|| {
                if count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == 5 {
                    panic!("simulated kill");
                }
            },
        )
    }));
    assert!(killed.is_err());
    let path = learning::checkpoint_path(&dir, cfg.preset, SEED);
    assert!(path.exists());
    (dir, path)
}

fn resume(dir: &Path, params: &ModelParams, preset: Preset, seed: u64) -> ExperimentError {
    learning::train_seed(&model(params), &config(preset), seed, Some(dir), &|| {})
        .expect_err("the checkpoint must be refused")
}

fn edit(path: &Path, f: impl FnOnce(&mut Value)) {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(path, serde_json::to_vec(&v).unwrap()).unwrap();
}

#[test]
fn the_untouched_checkpoint_resumes() {
    let (dir, _) = killed_run("ok");
    let cfg = config(Preset::Recommended);
    let m = model(&ModelParams::default());
    let resumed = learning::train_seed(&m, &cfg, SEED, Some(&dir), &|| {}).unwrap();
    let fresh = learning::train_seed(&m, &cfg, SEED, None, &|| {}).unwrap();
    assert_eq!(resumed, fresh, "bit-identical to an uninterrupted run");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn other_physical_parameters_are_refused_naming_the_field() {
    let (dir, _) = killed_run("params");
    let params = ModelParams {
        hip_mass: 4.5,
        ..ModelParams::default()
    };
    let err = resume(&dir, &params, Preset::Recommended, SEED);
    assert!(
        matches!(&err, ExperimentError::Checkpoint(CheckpointError::Mismatch { field, .. }) if field == "params.hip_mass"),
        "{err}"
    );
    assert!(err.to_string().contains("4.5"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_checkpoint_relabelled_as_another_preset_or_seed_is_refused() {
    let (dir, path) = killed_run("relabel");
    std::fs::copy(&path, learning::checkpoint_path(&dir, Preset::Paper, SEED)).unwrap();
    let err = resume(&dir, &ModelParams::default(), Preset::Paper, SEED);
    assert!(
        matches!(&err, ExperimentError::Checkpoint(CheckpointError::Mismatch { field, .. }) if field == "train.preset"),
        "{err}"
    );
    std::fs::copy(
        &path,
        learning::checkpoint_path(&dir, Preset::Recommended, SEED + 1),
    )
    .unwrap();
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED + 1);
    assert!(
        matches!(&err, ExperimentError::Checkpoint(CheckpointError::Mismatch { field, .. }) if field == "seed"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_edited_seed_or_preset_inside_the_file_is_refused() {
    let (dir, path) = killed_run("edit-id");
    edit(&path, |v| v["identity"]["seed"] = Value::from(SEED + 1));
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(
        matches!(
            &err,
            ExperimentError::Checkpoint(CheckpointError::Checksum { .. })
        ),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let (dir, path) = killed_run("edit-preset");
    edit(&path, |v| v["run"]["preset"] = Value::from("paper"));
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(
        matches!(
            &err,
            ExperimentError::Checkpoint(CheckpointError::Checksum { .. })
        ),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_edited_or_cut_history_is_refused() {
    let (dir, path) = killed_run("history");
    edit(&path, |v| {
        v["run"]["episodes"][1]["steps"] = Value::from(20)
    });
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(err.to_string().contains("checksum"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);

    let (dir, path) = killed_run("cut");
    edit(&path, |v| {
        v["run"]["episodes"].as_array_mut().unwrap().pop();
        v["history_len"] = Value::from(3);
    });
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(err.to_string().contains("checksum"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_truncated_or_old_format_checkpoint_is_refused() {
    let (dir, path) = killed_run("truncated");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(
        matches!(
            &err,
            ExperimentError::Checkpoint(CheckpointError::Corrupt { .. })
        ),
        "{err}"
    );
    std::fs::write(&path, b"").unwrap();
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(err.to_string().contains("truncated"), "{err}");

    std::fs::write(
        &path,
        br#"{"config": {}, "seed": 3, "learner": "", "run": {}}"#,
    )
    .unwrap();
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(
        matches!(
            &err,
            ExperimentError::Checkpoint(CheckpointError::Format { found: 1, .. })
        ),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A checkpoint of format 3 (the simulator before model revision 5's work and grazing
/// numerics) would resume with other numerics than it started with: refused, before
/// its checksums.
#[test]
fn a_checkpoint_of_the_previous_numerics_is_refused() {
    let (dir, path) = killed_run("format3");
    edit(&path, |v| {
        assert_eq!(
            v["format"],
            Value::from(qpdw_experiments::learning::checkpoint::FORMAT)
        );
        v["format"] = Value::from(3);
    });
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(
        matches!(
            &err,
            ExperimentError::Checkpoint(CheckpointError::Format { found: 3, .. })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("--force"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_oversized_checkpoint_is_not_read_to_the_end() {
    let (dir, path) = killed_run("huge");
    let limit = qpdw_experiments::learning::checkpoint::read_limit(6);
    std::fs::write(&path, vec![b' '; limit as usize + 1]).unwrap();
    let err = resume(&dir, &ModelParams::default(), Preset::Recommended, SEED);
    assert!(err.to_string().contains("larger than"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn prepare_refuses_overwrite_and_empty_resume() {
    use qpdw_experiments::learning::checkpoint::prepare;
    let (dir, path) = killed_run("prepare");
    let seeds = [SEED, SEED + 1];
    assert!(matches!(
        prepare(&dir, Preset::Recommended, &seeds, false, false),
        Err(CheckpointError::Exists { count: 1, .. })
    ));
    assert!(path.exists(), "refusing deletes nothing");
    assert!(prepare(&dir, Preset::Recommended, &seeds, true, false).is_ok());
    assert!(matches!(
        prepare(&dir, Preset::Paper, &seeds, true, false),
        Err(CheckpointError::NothingToResume { .. })
    ));
    assert!(matches!(
        prepare(&dir, Preset::Recommended, &seeds, true, true),
        Err(CheckpointError::ResumeAndForce)
    ));
    assert!(prepare(&dir, Preset::Recommended, &seeds, false, true).is_ok());
    assert!(!path.exists(), "--force discards the old checkpoint");
    let _ = std::fs::remove_dir_all(&dir);
}
