//! Checkpoints that pass their checksums but could not have been written by a run
//! (docs/reliability.md §5), and checkpoints that are symbolic links: `--resume` refuses
//! them at once with one line naming the file and what is wrong.

use std::path::{Path, PathBuf};

use qpdw_experiments::learning::checkpoint::Checkpoint;
use serde_json::{Value, json};

use crate::cli::{files_under, qpdw_guarded, scratch};

const RUN: &str = "--quiet train --seeds 1 --episodes 30 --checkpoint-every 10";

fn train(dir: &Path, extra: &str) -> std::process::Output {
    let mut a: Vec<String> = format!("{RUN} {extra}")
        .split_whitespace()
        .map(String::from)
        .collect();
    a.extend(["--out".into(), dir.join("out").display().to_string()]);
    qpdw_guarded(dir, &a)
}

fn checkpoint_path(dir: &Path) -> PathBuf {
    dir.join("out/checkpoints/checkpoint_adaptive_seed0.json")
}

/// Saves at `path` the checkpoint `original` (its bytes) with its learner and its run
/// and selector edited by `forge`, the checksums recomputed.
fn resign(original: &[u8], path: &Path, forge: impl FnOnce(&mut Value, &mut Value)) {
    let cp: Checkpoint = serde_json::from_slice(original).unwrap();
    let mut learner: Value = serde_json::to_value(&cp.learner.state).unwrap();
    let mut rest = json!({"run": cp.run, "selector": cp.selector});
    forge(&mut learner, &mut rest);
    let again: Checkpoint = Checkpoint::new(
        cp.identity.clone(),
        serde_json::from_value(learner).unwrap(),
        serde_json::from_value(rest["run"].take()).unwrap(),
        serde_json::from_value(rest["selector"].take()).unwrap(),
    )
    .unwrap();
    again.save(path).unwrap();
}

/// A finished run's checkpoint, edited by `forge` and saved with its checksums
/// recomputed (as a deliberate forger would).
fn forged(name: &str, forge: impl FnOnce(&mut Value, &mut Value)) -> PathBuf {
    let dir = scratch(name);
    let first = train(&dir, "");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let path = checkpoint_path(&dir);
    resign(&std::fs::read(&path).unwrap(), &path, forge);
    dir
}

fn assert_refused(dir: &Path, names: &[&str]) {
    let before = files_under(&dir.join("out"));
    let out = train(dir, "--resume");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    for n in names {
        assert!(stderr.contains(n), "should name `{n}`: {stderr}");
    }
    assert!(
        stderr.contains("checkpoint_adaptive_seed0.json"),
        "{stderr}"
    );
    assert_eq!(files_under(&dir.join("out")), before, "nothing written");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_unforged_round_trip_resumes() {
    // The forging helper itself changes nothing: the checkpoint still resumes.
    let dir = forged("forged-none", |_, _| {});
    let out = train(&dir, "--resume");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_all_zero_generator_state_is_refused_instead_of_spinning() {
    let dir = forged("forged-rng", |learner, _| {
        learner["rng"]["s"] = json!([0, 0, 0, 0]);
    });
    assert_refused(&dir, &["inconsistent", "rng.s", "all zero"]);
}

#[test]
fn counters_beyond_the_run_are_refused() {
    let dir = forged("forged-eval", |_, rest| {
        rest["run"]["evaluations"][0]["episode"] = json!(999);
    });
    assert_refused(&dir, &["evaluation 0", "999"]);
    let dir = forged("forged-best", |_, rest| {
        rest["selector"]["best"]["episode"] = json!(1_000_000);
    });
    assert_refused(&dir, &["selector.best.episode", "1000000"]);
    let dir = forged("forged-learner", |learner, _| {
        learner["episodes"] = json!(31);
    });
    assert_refused(&dir, &["31 episodes"]);
    let dir = forged("forged-returned", |_, rest| {
        rest["run"]["returned_episode"] = json!(61);
    });
    assert_refused(&dir, &["run.returned_episode", "61"]);
}

#[test]
fn a_repeated_key_is_refused() {
    let dir = scratch("forged-duplicate");
    assert!(train(&dir, "").status.success());
    let path = checkpoint_path(&dir);
    let text = std::fs::read_to_string(&path).unwrap();
    // The last `format` would win silently in serde_json.
    std::fs::write(&path, text.replacen('{', "{\"format\":3,", 1)).unwrap();
    assert_refused(&dir, &["duplicate key `format`"]);
}

#[cfg(unix)]
#[test]
fn a_symlinked_checkpoint_is_refused_dangling_or_not() {
    let dir = scratch("symlink");
    assert!(train(&dir, "").status.success());
    let path = checkpoint_path(&dir);
    let real = dir.join("elsewhere.json");
    std::fs::rename(&path, &real).unwrap();
    std::os::unix::fs::symlink(&real, &path).unwrap();
    let out = train(&dir, "--resume");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("symbolic link"));
    // Dangling: not "absent" (which would restart the seed silently).
    std::fs::remove_file(&real).unwrap();
    for extra in ["--resume", ""] {
        let out = train(&dir, extra);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra}: {stderr}");
        assert!(stderr.contains("symbolic link"), "{extra}: {stderr}");
    }
    assert!(path.symlink_metadata().is_ok(), "the link is left alone");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A checkpoint's learner and selector carry their own configuration, which the
/// checksums do not protect: re-signed with another α_p, a selector that `Selector::new`
/// refuses (`every` = 0), no selector, or a redraw budget that would spin on a box of
/// width 1e-9, it is refused against the run's spec; so are a σ or a settled state the
/// run's schedule cannot give. One run, each forgery written over its checkpoint.
#[test]
fn a_learner_or_selector_other_than_the_run_spec_is_refused() {
    type Forge = Box<dyn Fn(&mut Value, &mut Value)>;
    let cases: Vec<(Forge, Vec<&str>)> = vec![
        (
            Box::new(|l, _| l["config"]["alpha_p"] = json!(0.2)),
            vec!["learner.state.config.alpha_p", "0.2", "0.3"],
        ),
        (
            Box::new(|l, _| {
                l["config"]["policy"]["max_redraws"] = json!(u32::MAX);
                l["config"]["policy"]["mean_bounds"][0] =
                    json!({"lower": 1.0, "upper": 1.000000001});
                l["config"]["policy"]["initial_mean"][0] = json!(1.0);
                l["mean"][0] = json!(1.0);
            }),
            // The first field that differs, in key order.
            vec!["learner.state.config.policy.initial_mean[0]", "1.0"],
        ),
        (
            Box::new(|l, _| l["config"]["policy"]["max_redraws"] = json!(u32::MAX)),
            vec![
                "learner.state.config.policy.max_redraws",
                "4294967295",
                "10000",
            ],
        ),
        (
            Box::new(|_, r| r["selector"]["config"]["every"] = json!(0)),
            vec!["selector.config.every", "0"],
        ),
        (
            Box::new(|_, r| r["selector"] = Value::Null),
            vec!["`selector`", "null"],
        ),
        (
            Box::new(|l, _| l["sigma"] = json!([5.0, 0.05, 0.3, 0.3])),
            vec!["learner.sigma[0]", "5.0"],
        ),
        (
            Box::new(|l, _| {
                l["settled"] = json!({"sigma": [0.5, 0.5, 0.5, 0.5], "rate": 0.1});
                l["sigma"] = json!([0.5, 0.5, 0.5, 0.5]);
            }),
            vec!["learner.settled.sigma"],
        ),
    ];
    let dir = scratch("forged-spec");
    let first = train(&dir, "");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let path = checkpoint_path(&dir);
    let original = std::fs::read(&path).unwrap();
    for (forge, names) in cases {
        resign(&original, &path, forge);
        let before = files_under(&dir.join("out"));
        let out = train(&dir, "--resume");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{names:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        for n in &names {
            assert!(stderr.contains(n), "should name `{n}`: {stderr}");
        }
        assert_eq!(files_under(&dir.join("out")), before, "nothing written");
    }
    // The original still resumes (the forgeries were refused, not the file's place).
    std::fs::write(&path, &original).unwrap();
    assert!(train(&dir, "--resume").status.success());
    let _ = std::fs::remove_dir_all(&dir);
}
