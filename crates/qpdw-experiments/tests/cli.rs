//! The `qpdw` binary's scripting interface (`qpdw simulate ... --json`) and its exit
//! statuses.

use std::process::Command;

fn qpdw(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_qpdw"))
        .args(args)
        .output()
        .expect("the qpdw binary runs")
}

#[test]
fn simulate_json_has_the_documented_shape() {
    let out = qpdw(&[
        "simulate",
        "--variant",
        "free",
        "--theta",
        "0.5235987755982988",
        "--omega",
        "1.1344640137963142",
        "--tau",
        "1,0.2,0.9,0.5",
        "--max-steps",
        "3",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "outcome", "steps", "stumbles", "distance", "w_act", "w_grav", "w_dist", "c_mt",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    assert_eq!(v["outcome"], "max_steps");
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 4, "step 0 plus three heel strikes");
    assert_eq!(steps[0]["n"], 0);
    assert_eq!(steps[0]["theta"].as_f64().unwrap(), 0.5235987755982988);
    assert_eq!(steps[0]["stumble"], false);
    for key in ["n", "t", "theta", "omega", "x_hip", "stumble"] {
        assert!(steps[1].get(key).is_some(), "missing `{key}` in a step");
    }
    assert!(
        v["w_act"].as_f64().unwrap() > 0.0,
        "the hip pulse does work"
    );
}

#[test]
fn a_failed_walk_is_a_normal_result() {
    let out = qpdw(&[
        "simulate",
        "--variant",
        "locked",
        "--theta",
        "0.5236",
        "--omega",
        "0",
        "--json",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "fall", "with ω = 0 the walker falls back");
    assert!(v["distance"].as_f64().unwrap() < 0.0);
}

#[test]
fn bad_arguments_exit_with_status_2() {
    for args in [
        &[
            "simulate",
            "--variant",
            "sideways",
            "--theta",
            "0.5",
            "--omega",
            "1",
            "--json",
        ][..],
        &[
            "simulate",
            "--variant",
            "free",
            "--theta",
            "0.5",
            "--omega",
            "1",
            "--tau",
            "-1,0,0,0",
            "--json",
        ],
        &[
            "simulate",
            "--variant",
            "free",
            "--theta",
            "0.5",
            "--omega",
            "1",
            "--tau",
            "1,2",
            "--json",
        ],
        &["simulate", "--variant", "free", "--omega", "1", "--json"],
        &[
            "simulate",
            "--variant",
            "free",
            "--theta",
            "0.5",
            "--omega",
            "1",
            "--params",
            "/nonexistent.json",
        ],
    ] {
        let out = qpdw(args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "args {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            !out.stderr.is_empty(),
            "a clear message on stderr for {args:?}"
        );
    }
}

/// `qpdw train --json` prints exactly one JSON object on stdout: preset, episodes and per
/// seed the returned τ, first 20-step episode, deterministic steps and spectral radius.
#[test]
fn train_json_has_the_documented_shape() {
    let dir = std::env::temp_dir().join(format!("qpdw-cli-train-{}", std::process::id()));
    let out = qpdw(&[
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
        "--seed",
        "5",
        "train",
        "--seeds",
        "2",
        "--episodes",
        "20",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one line: {text}");
    let v: serde_json::Value = serde_json::from_str(&text).expect("one JSON object");
    assert_eq!(v["preset"], "stable");
    assert_eq!(v["episodes"], 20);
    let seeds = v["seeds"].as_array().unwrap();
    assert_eq!(seeds.len(), 2);
    assert_eq!(seeds[0]["seed"], 5);
    assert_eq!(seeds[1]["seed"], 6);
    for s in seeds {
        let tau = s["tau"].as_array().unwrap();
        assert_eq!(tau.len(), 4);
        assert!(tau.iter().all(|x| x.as_f64().unwrap() >= 0.0));
        assert!(s["first_success"].is_null() || s["first_success"].as_u64().is_some());
        assert!(s["steps"].as_u64().unwrap() <= 50);
        assert!(s["spectral_radius"].is_null() || s["spectral_radius"].as_f64().is_some());
        let keys: Vec<&String> = s.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 5, "exactly the documented fields: {keys:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
