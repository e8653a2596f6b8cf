//! The `qpdw` binary's scripting interface (`qpdw simulate ... --json`), its exit
//! statuses, and its input contract under hostile and careless input
//! (docs/reliability.md): exit status 2, one line on stderr naming the problem, nothing
//! written to `--out`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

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

/// Hang guard: a refused command returns at once; this generous limit only stops a
/// hung test (it is no speed assertion).
const KILL_AFTER: Duration = Duration::from_secs(300);

/// A fresh scratch directory for one case.
pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("qpdw-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `qpdw` in `cwd` with `args`, killing it after [`KILL_AFTER`].
pub(crate) fn qpdw_guarded(cwd: &Path, args: &[String]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_qpdw"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the qpdw binary runs");
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > KILL_AFTER {
            let _ = child.kill();
            panic!("qpdw {args:?} still ran after {KILL_AFTER:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Every file under `dir` (relative paths), sorted.
pub(crate) fn files_under(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                found.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    found.sort();
    found
}

/// Every file and directory under `dir` (relative paths, directories with a trailing
/// `/`), sorted.
pub(crate) fn entries_under(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                found.push(format!("{rel}/"));
                stack.push(p);
            } else {
                found.push(rel);
            }
        }
    }
    found.sort();
    found
}

/// One hostile or careless invocation.
struct Case {
    /// Class of the issue (1 unbounded work … 6 unbounded reads; 7 cosmetic).
    class: u8,
    /// Arguments (`{dir}` is replaced by the case's scratch directory); `--out
    /// {dir}/out` is appended.
    args: &'static str,
    /// Files to create first (relative path, content).
    setup: &'static [(&'static str, &'static str)],
    /// What stderr must mention.
    names: &'static str,
}

const CASES: &[Case] = &[
    // 1. Unbounded work: refused up front.
    Case {
        class: 1,
        args: "simulate --variant free --theta 0.5 --omega 1 --max-steps 1000000000",
        setup: &[],
        names: "max-steps",
    },
    Case {
        class: 1,
        args: "basin --n 501",
        setup: &[],
        names: "`n`",
    },
    Case {
        class: 1,
        args: "basin --n 400 --max-steps 1000",
        setup: &[],
        names: "max-steps",
    },
    Case {
        class: 1,
        args: "train --seeds 1024 --episodes 100000",
        setup: &[],
        names: "episodes",
    },
    Case {
        class: 1,
        args: "--threads 0 stage1",
        setup: &[],
        names: "threads",
    },
    Case {
        class: 1,
        args: "report --seeds 1000 --episodes 1000",
        setup: &[],
        names: "episodes",
    },
    // 2. Sizes that used to overflow or abort an allocation.
    Case {
        class: 2,
        args: "train --seeds 18446744073709551615",
        setup: &[],
        names: "seeds",
    },
    Case {
        class: 2,
        args: "train --episodes 18446744073709551615",
        setup: &[],
        names: "episodes",
    },
    Case {
        class: 2,
        args: "basin --n 18446744073709551615",
        setup: &[],
        names: "`n`",
    },
    Case {
        class: 2,
        args: "train --seeds 1000000000",
        setup: &[],
        names: "seeds",
    },
    // 3. Nonsense.
    Case {
        class: 3,
        args: "train --episodes 0",
        setup: &[],
        names: "episodes",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", "[9.81,0.03,4.0]")],
        names: "JSON object",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"thigh": [0.33, 0.5]}"#)],
        names: "thigh",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"gravity": 0}"#)],
        names: "gravity",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"hip_mass": 1e300}"#)],
        names: "`hip_mass` = 1e300 is out of range",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"thigh": {"length": 1e9}}"#)],
        names: "thigh.length",
    },
    Case {
        class: 3,
        args: "simulate --variant free --theta 0.5 --omega 1e300",
        setup: &[],
        names: "omega",
    },
    Case {
        class: 3,
        args: "simulate --variant free --state 0.2,0.2,-0.2,-0.3,-1,-1,1.5,1e300",
        setup: &[],
        names: "`state` = 1e300 (component 8)",
    },
    Case {
        class: 3,
        args: "simulate --variant free --state 0.2,0.2,-0.2,-0.3,-1,-101,1.5,1",
        setup: &[],
        names: "|φ̇2| ≤ 100 rad/s",
    },
    Case {
        class: 3,
        args: "simulate --variant free --state 4,0.2,-0.2,-0.3,-1,-1,1.5,1",
        setup: &[],
        names: "|φ1| < π",
    },
    Case {
        class: 3,
        args: "simulate --variant free --theta 0.5 --omega 1 --slope 1.2",
        setup: &[],
        names: "slope",
    },
    Case {
        class: 3,
        args: "continuation --to=-1",
        setup: &[],
        names: "`to`",
    },
    Case {
        class: 3,
        args: "continuation --to 2.0",
        setup: &[],
        names: "`to`",
    },
    Case {
        class: 3,
        args: "gait --tau 1,2",
        setup: &[],
        names: "tau",
    },
    Case {
        class: 3,
        args: "simulate --variant free --theta 0.5 --omega 1 --tau 1e300,0.2,0.9,0.5",
        setup: &[],
        names: "tau.hip_amplitude",
    },
    Case {
        class: 3,
        args: "train --preset fastest",
        setup: &[],
        names: "fastest",
    },
    // 4. Runs that used to fail after writing results.
    Case {
        class: 4,
        args: "train --seeds 0",
        setup: &[],
        names: "seeds",
    },
    Case {
        class: 4,
        args: "--seed 18446744073709551615 train --seeds 2",
        setup: &[],
        names: "seed",
    },
    Case {
        class: 4,
        args: "--seed 18446744073709551615 report --seeds 2",
        setup: &[],
        names: "seed",
    },
    // 5. Resume that would mix or drop data.
    Case {
        class: 5,
        args: "train --resume",
        setup: &[],
        names: "nothing to resume",
    },
    Case {
        class: 5,
        args: "train --seeds 2 --episodes 10",
        setup: &[("out/checkpoints/checkpoint_adaptive_seed1.json", "{}")],
        names: "--force",
    },
    Case {
        class: 5,
        args: "train --seeds 1 --episodes 10 --resume",
        setup: &[(
            "out/checkpoints/checkpoint_adaptive_seed0.json",
            "{\"format\": 2, \"ident",
        )],
        names: "truncated",
    },
    Case {
        class: 5,
        args: "train --seeds 1 --episodes 10 --resume",
        setup: &[(
            "out/checkpoints/checkpoint_adaptive_seed0.json",
            "{\"config\": {}}",
        )],
        names: "format 1",
    },
    Case {
        class: 3,
        args: "simulate --variant free --theta 0.5 --omega 1 --max-steps=-5",
        setup: &[],
        names: "--max-steps",
    },
    Case {
        class: 3,
        args: "simulate --variant sideways --theta 0.5 --omega 1",
        setup: &[],
        names: "sideways",
    },
    // Round 2 (issue 23): `animate` under the bounds of `simulate`, checked before the
    // walk is recorded or its τ learned.
    Case {
        class: 1,
        args: "animate --max-steps 1000000000",
        setup: &[],
        names: "max-steps",
    },
    Case {
        class: 1,
        args: "animate --max-steps 100000 --fps 1000",
        setup: &[],
        names: "max-steps",
    },
    Case {
        class: 1,
        args: "animate --max-steps 200 --fps 1000",
        setup: &[],
        names: "max-steps ≤ 166",
    },
    Case {
        class: 3,
        args: "animate --omega 1e300",
        setup: &[],
        names: "`omega` = 1e300",
    },
    Case {
        class: 3,
        args: "animate --theta=-4",
        setup: &[],
        names: "theta",
    },
    Case {
        class: 3,
        args: "animate --disturb-steps 10,51",
        setup: &[],
        names: "disturb-steps",
    },
    Case {
        class: 3,
        args: "animate --fps 0",
        setup: &[],
        names: "fps",
    },
    Case {
        class: 3,
        args: "animate --speed 1e300",
        setup: &[],
        names: "`speed` = 1e300",
    },
    Case {
        class: 3,
        args: "animate --tau 1,2",
        setup: &[],
        names: "tau",
    },
    Case {
        class: 3,
        args: "animate --title a\u{1b}[2Jb",
        setup: &[],
        names: "control characters",
    },
    Case {
        class: 3,
        args: "continuation --to -1",
        setup: &[],
        names: "`to` = -1.0",
    },
    // Duplicate keys, and parse errors naming the file.
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"hip_mass": 1e300, "hip_mass": 4}"#)],
        names: "p.json: duplicate key `hip_mass`",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"thigh": {"mass": 0.5, "mass": 0.6}}"#)],
        names: "duplicate key `mass`",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"hip_mass": "#)],
        names: "p.json",
    },
    Case {
        class: 3,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", r#"{"hip_mas": 4}"#)],
        names: "parameter file",
    },
    // Results that used to be moved in before a later one failed.
    Case {
        class: 4,
        args: "stage1",
        setup: &[("out/data", "blocked")],
        names: "data",
    },
    Case {
        class: 4,
        args: "animate --tau 1,0.2,0.9,0.5 --max-steps 2",
        setup: &[("out/animation.svg/keep", "blocked")],
        names: "animation.svg",
    },
    Case {
        class: 4,
        args: "animate --tau 1,0.2,0.9,0.5 --max-steps 2",
        setup: &[("out/animation.html/keep", "blocked")],
        names: "animation.html",
    },
    // 6. Unbounded reads.
    Case {
        class: 6,
        args: "--params /dev/zero stage1",
        setup: &[],
        names: "1048576 bytes",
    },
    // 7. I/O errors say the OS message once.
    Case {
        class: 7,
        args: "--params {dir}/missing.json stage1",
        setup: &[],
        names: "missing.json",
    },
    // 7. Messages: a missing required argument is named; control characters in a key
    // are escaped (the loop checks that stderr holds none).
    Case {
        class: 7,
        args: "simulate --variant free --theta 0.5",
        setup: &[],
        names: "not provided: --omega",
    },
    Case {
        class: 7,
        args: "--params {dir}/p.json stage1",
        setup: &[("p.json", "{\"a\\u001b[31mred\\u0007\": 1}")],
        names: "`a\\u{1b}[31mred\\u{7}`",
    },
];

#[test]
fn hostile_input_is_refused_with_status_2_one_line_and_nothing_written() {
    let mut classes = std::collections::BTreeSet::new();
    for (i, case) in CASES.iter().enumerate() {
        let dir = scratch(&format!("case{i}"));
        for (rel, content) in case.setup {
            let p = dir.join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, content).unwrap();
        }
        let before = entries_under(&dir.join("out"));
        let mut args: Vec<String> = case
            .args
            .replace("{dir}", &dir.display().to_string())
            .split(' ')
            .map(String::from)
            .collect();
        args.extend([
            "--quiet".into(),
            "--out".into(),
            dir.join("out").display().to_string(),
        ]);
        let out = qpdw_guarded(&dir, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let ctx = format!(
            "case {i} (class {}) `{}`: stderr {stderr:?}",
            case.class, case.args
        );
        assert_eq!(out.status.code(), Some(2), "{ctx}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {ctx}");
        assert!(
            stderr.contains(case.names),
            "should name `{}`: {ctx}",
            case.names
        );
        assert!(
            stderr.matches("os error").count() <= 1,
            "the OS message once: {ctx}"
        );
        assert!(out.stdout.is_empty(), "no output on stdout: {ctx}");
        assert!(
            !stderr.trim_end().chars().any(char::is_control),
            "control characters escaped: {ctx}"
        );
        assert_eq!(
            entries_under(&dir.join("out")),
            before,
            "nothing written, no directory created: {ctx}"
        );
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.contains(".partial-") || name.ends_with(".qpdw-lock")
            })
            .collect();
        assert!(
            leftovers.is_empty(),
            "no staging directory or lock file left: {ctx}"
        );
        classes.insert(case.class);
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert_eq!(classes.len(), 7, "every class has a case");
}

#[test]
fn too_many_threads_are_capped_with_a_warning() {
    let dir = scratch("threads");
    let args: Vec<String> =
        "--threads 10000 simulate --variant free --theta 0.5 --omega 1.1 --max-steps 2"
            .split(' ')
            .map(String::from)
            .collect();
    let out = qpdw_guarded(&dir, &args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("10000"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !stdout.contains("Some("),
        "plain numbers in text output: {stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_finished_training_keeps_its_checkpoints_and_needs_force_to_restart() {
    let dir = scratch("force");
    let run = |extra: &str| {
        let mut args: Vec<String> =
            format!("--quiet train --seeds 1 --episodes 4 --checkpoint-every 2 {extra}")
                .split_whitespace()
                .map(String::from)
                .collect();
        args.extend(["--out".into(), dir.join("out").display().to_string()]);
        qpdw_guarded(&dir, &args)
    };
    let first = run("");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        stdout.contains("returned controller walks 50 steps: ") && stdout.contains(" of 1 seeds"),
        "the summary counts this run's seeds: {stdout}"
    );
    assert!(
        !stdout.contains("500 episodes") && !stdout.contains("Some("),
        "no episode count of another run, no Option debug text: {stdout}"
    );
    let files = files_under(&dir.join("out"));
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("checkpoint_adaptive_seed0.json")),
        "{files:?}"
    );
    assert!(files.iter().any(|f| f.starts_with("data")), "{files:?}");
    let again = run("");
    assert_eq!(
        again.status.code(),
        Some(2),
        "existing checkpoints are not silently deleted"
    );
    assert_eq!(files_under(&dir.join("out")), files, "and nothing changed");
    let resumed = run("--resume");
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(
        resumed.stdout, first.stdout,
        "resuming a finished run gives its results"
    );
    let forced = run("--force");
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    assert_eq!(
        forced.stdout, first.stdout,
        "a forced fresh run is deterministic"
    );
    let _ = std::fs::remove_dir_all(&dir);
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
    assert_eq!(v["preset"], "adaptive");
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
        assert!(s["recovery"].is_null() || s["recovery"].as_f64().is_some());
        // The attractor of the returned τ's walk; recovery only for a periodic one.
        let kind = s["attractor"]["kind"].as_str().unwrap();
        assert!(
            ["periodic", "aperiodic", "unsettled"].contains(&kind),
            "{kind}"
        );
        assert_eq!(
            kind == "periodic",
            s["attractor"]["period"].as_u64().is_some()
        );
        if kind != "periodic" {
            assert!(s["recovery"].is_null() && s["spectral_radius"].is_null());
        }
        let final_tau = s["final_tau"].as_array().unwrap();
        assert_eq!(final_tau.len(), 4);
        let rate = s["walking_rate_end"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate), "{rate}");
        // 20 episodes of at least one simulated step each; the stable preset evaluates
        // τ̄ after episodes 10 and 20 (each evaluation simulates at least one step), and
        // returns the better of the two.
        let steps = &s["simulated_steps"];
        assert!(steps["learning"].as_u64().unwrap() >= 20);
        assert!(steps["evaluation"].as_u64().unwrap() >= 2);
        let at = s["returned_episode"].as_u64().unwrap();
        assert!(at == 10 || at == 20, "{at}");
        let mut keys: Vec<&str> = s.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "attractor",
                "c_mt",
                "final_tau",
                "first_success",
                "omega0",
                "recovery",
                "returned_episode",
                "seed",
                "simulated_steps",
                "spectral_radius",
                "speed",
                "steps",
                "tau",
                "theta0",
                "walking_rate_end"
            ],
            "exactly the documented fields"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_huge_unknown_key_is_not_echoed_whole() {
    let dir = scratch("hugekey");
    let key = "k".repeat(1_000_000);
    std::fs::write(dir.join("p.json"), format!("{{\"{key}\": 1}}")).unwrap();
    let args: Vec<String> = ["--params", "p.json", "stage1"].map(String::from).to_vec();
    let out = qpdw_guarded(&dir, &args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.len() < 1000, "{} bytes", stderr.len());
    assert!(
        stderr.contains("parameter file p.json") && stderr.contains("characters left out"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn negative_numbers_in_any_notation_are_values() {
    for theta in ["-1e-3", "-0.5", "-.25", "-1E-2"] {
        let out = qpdw(&[
            "simulate",
            "--variant",
            "locked",
            "--theta",
            theta,
            "--omega",
            "-1e-1",
            "--max-steps",
            "2",
        ]);
        assert!(
            out.status.success(),
            "--theta {theta}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// `qpdw energy-front --json`: one run per (slope, weight), each judged with its start,
/// c_mt and speed per seed, level ground from the card slope's start; its figure and
/// data written. An invalid weight is refused naming the field, before any file.
#[test]
fn energy_front_runs_each_slope_and_weight() {
    let dir = scratch("energy-front");
    let out = qpdw(&[
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "energy-front",
        "--seeds",
        "1",
        "--episodes",
        "20",
        "--optimum-iterations",
        "1",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let runs = v["runs"].as_array().unwrap();
    let keys: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| (r["slope"].as_f64().unwrap(), r["weight"].as_f64().unwrap()))
        .collect();
    assert_eq!(keys, [(0.03, 0.0), (0.03, 0.45), (0.0, 0.0), (0.0, 0.45)]);
    assert_eq!(
        runs[0]["start"], runs[2]["start"],
        "level ground starts as the card slope"
    );
    let row = &runs[1]["study"]["final_policy"]["rows"][0];
    assert!(
        row.get("c_mt").is_some() && row.get("speed").is_some(),
        "{row}"
    );
    assert!(dir.join("figures/energy_front.svg").is_file());
    assert!(dir.join("data/energy_front.json").is_file());
    let bad = scratch("energy-front-bad");
    let out = qpdw(&[
        "--out",
        bad.to_str().unwrap(),
        "energy-front",
        "--weights",
        "0.9",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("weight"));
    assert!(!bad.join("data").exists());
}

/// `qpdw train --schedule FILE --init-from CHECKPOINT`: the warm start is recorded in
/// `--json` (file, checksum, episodes); an invalid schedule or a missing checkpoint
/// stops the run before anything is written, naming the field or the file.
#[test]
fn train_takes_a_schedule_and_a_warm_start_and_records_the_source() {
    let dir = scratch("adapt");
    let train = |out: &str, extra: &str| {
        let mut args: Vec<String> = format!("--quiet train --seeds 1 --episodes 6 {extra}")
            .split_whitespace()
            .map(String::from)
            .collect();
        args.extend(["--out".into(), dir.join(out).display().to_string()]);
        qpdw_guarded(&dir, &args)
    };
    let first = train("source", "--checkpoint-every 6");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let source = dir.join("source/checkpoints/checkpoint_adaptive_seed0.json");
    std::fs::write(
        dir.join("schedule.json"),
        r#"{"phases": [{"from_episode": 3, "params": {"slope": 0.05}}]}"#,
    )
    .unwrap();
    let extra = format!(
        "--json --schedule schedule.json --init-from {}",
        source.display()
    );
    let warm = train("warm", &extra);
    assert!(
        warm.status.success(),
        "{}",
        String::from_utf8_lossy(&warm.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&warm.stdout).unwrap();
    assert_eq!(v["init_from"]["episodes"], 6);
    assert_eq!(v["init_from"]["checkpoint"], source.display().to_string());
    let file: serde_json::Value = serde_json::from_slice(&std::fs::read(&source).unwrap()).unwrap();
    assert_eq!(v["init_from"]["checksum"], file["checksum"]);
    // Without either, the report has no `init_from`.
    let plain = train("plain", "--json");
    let p: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert!(p.get("init_from").is_none(), "{p}");
    std::fs::write(
        dir.join("late.json"),
        r#"{"phases": [{"from_episode": 6, "params": {"slope": 0.05}}]}"#,
    )
    .unwrap();
    let late = train("late", "--schedule late.json");
    assert_eq!(late.status.code(), Some(2));
    let err = String::from_utf8_lossy(&late.stderr);
    assert!(err.contains("schedule.phases[0].from_episode"), "{err}");
    assert!(!dir.join("late").exists(), "nothing written");
    let missing = train("missing", "--init-from none.json");
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("none.json"), "{err}");
    assert!(!dir.join("missing").exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `qpdw adapt --json` (2 seeds, a change at episode 30, 40 episodes after it): one
/// result per scenario with both learners' per-seed fields, adapt.svg and adapt.json
/// written; `--slopes` gives one row per slope; an unknown scenario, no seeds or a bad
/// `--set` are refused naming the field, before any file.
#[test]
fn adapt_runs_each_scenario_against_a_fresh_learner() {
    let dir = scratch("adapt-cmd");
    let out = qpdw(&[
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "adapt",
        "--seeds",
        "2",
        "--change-episode",
        "30",
        "--after",
        "40",
        "--ramp-episodes",
        "20",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let scenarios = v["scenarios"].as_array().unwrap();
    let names: Vec<&str> = scenarios
        .iter()
        .map(|s| s["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["steeper", "level", "heavy-shanks", "ramp-to-level"]);
    for s in scenarios {
        for learner in ["adapting", "fresh"] {
            let l = &s[learner];
            assert_eq!(l["seeds"].as_array().unwrap().len(), 2, "{learner}");
            for key in ["policy_walks", "stable_gaits", "adapted", "walked_again"] {
                assert!(l[key].as_u64().unwrap() <= 2, "{learner}.{key}");
            }
            assert!(l.get("median_episodes_to_walk").is_some());
            let seed = &l["seeds"][0];
            for key in [
                "walking_rate_end",
                "policy_walks",
                "episodes_to_walk",
                "final_policy",
                "stable_gait",
                "adapted",
            ] {
                assert!(seed.get(key).is_some(), "{learner}: {key} in {seed}");
            }
        }
        let episodes = s["episodes"].as_u64().unwrap() as usize;
        assert_eq!(s["steps"]["centre"].as_array().unwrap().len(), episodes);
    }
    assert_eq!(scenarios[3]["settled_from"], 50);
    assert_eq!(scenarios[2]["new_walker"]["shank"]["mass"], 0.65);
    assert!(dir.join("figures/adapt.svg").is_file());
    assert!(dir.join("data/adapt.json").is_file());

    let slopes = scratch("adapt-slopes");
    let out = qpdw(&[
        "--out",
        slopes.to_str().unwrap(),
        "--quiet",
        "adapt",
        "--slopes",
        "0,0.06",
        "--seeds",
        "1",
        "--episodes",
        "20",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["slope"], 0.06);
    assert!(rows[0]["study"]["final_policy"]["stable_gaits"].is_u64());

    // Each refusal on a small run, so that a setting wrongly accepted ends soon.
    let small = |k: &str| match k {
        "--scenarios" => "level",
        "--seeds" => "1",
        "--after" => "40",
        _ => "2",
    };
    for (args, field) in [
        (["--scenarios", "uphill"], "scenarios"),
        (["--seeds", "0"], "seeds"),
        (
            ["--set", "learner.no_such_option=1"],
            "learner.no_such_option",
        ),
        (["--set", "learner.alpha=\"fast\""], "learner.alpha"),
        (["--after", "5"], "after"),
    ] {
        let bad = scratch("adapt-bad");
        let mut all = vec!["--out", bad.to_str().unwrap(), "adapt"];
        all.extend(args);
        for k in ["--scenarios", "--seeds", "--after", "--change-episode"] {
            if args[0] != k {
                all.extend([k, small(k)]);
            }
        }
        let out = qpdw(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(field), "{args:?}: {err}");
        assert!(!bad.join("data").exists(), "{args:?}");
    }
}
