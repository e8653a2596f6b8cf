//! Output failures and concurrent runs (docs/reliability.md §4): a failed stdout ends
//! with status 1 and one line, never a panic; two runs into one `--out` either both
//! succeed with the results of one of them or one is refused, never a mix.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};

use crate::cli::{entries_under, files_under, qpdw_guarded, scratch};

/// A walk of 2000 steps: about 250 kB of JSON, more than a pipe holds.
const LONG_WALK: &str = "simulate --variant free --theta 0.5235987755982988 \
     --omega 1.1344640137963142 --tau 1,0.2,0.9,0.5 --max-steps 2000 --json";

fn args(text: &str) -> Vec<String> {
    text.split_whitespace().map(String::from).collect()
}

fn assert_one_line_about_stdout(stderr: &[u8]) {
    let stderr = String::from_utf8_lossy(stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr:?}");
    assert!(stderr.contains("stdout"), "{stderr}");
}

#[test]
fn a_closed_pipe_ends_with_status_1_and_one_line() {
    // `qpdw simulate ... --json | head -c 10`.
    let mut child = Command::new(env!("CARGO_BIN_EXE_qpdw"))
        .args(args(LONG_WALK))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 10];
    child.stdout.take().unwrap().read_exact(&mut head).unwrap();
    // The reader is gone: the rest of the output meets a closed pipe.
    let out = child.wait_with_output().unwrap();
    assert_eq!(&head, br#"{"c_mt":0."#);
    assert_eq!(out.status.code(), Some(1));
    assert_one_line_about_stdout(&out.stderr);
    assert!(String::from_utf8_lossy(&out.stderr).contains("Broken pipe"));
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_on_stdout_ends_with_status_1_and_writes_no_results() {
    let dir = scratch("devfull");
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let out = Command::new(env!("CARGO_BIN_EXE_qpdw"))
        .args(args(
            "simulate --variant locked --theta 0.5 --omega 1.2 --json",
        ))
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_one_line_about_stdout(&out.stderr);
    // A command with result files moves them in only after its output was written.
    let out = Command::new(env!("CARGO_BIN_EXE_qpdw"))
        .args(["--quiet", "--out"])
        .arg(dir.join("out"))
        .arg("stage1")
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_one_line_about_stdout(&out.stderr);
    assert!(entries_under(&dir).is_empty(), "{:?}", entries_under(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `qpdw` twice at once in `dir`; returns both outputs.
fn twice_at_once(dir: &Path, a: &[String], b: &[String]) -> [std::process::Output; 2] {
    std::thread::scope(|s| {
        let first = s.spawn(|| qpdw_guarded(dir, a));
        let second = s.spawn(|| qpdw_guarded(dir, b));
        [first.join().unwrap(), second.join().unwrap()]
    })
}

/// The contents of every file under `dir` (checkpoints and results), by path.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files_under(dir)
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(dir.join(&f)).unwrap();
            (f, bytes)
        })
        .collect()
}

/// Each run either succeeded or was refused because the other held `--out`.
fn succeeded_or_refused(outs: &[std::process::Output]) -> Vec<bool> {
    outs.iter()
        .map(|o| {
            let stderr = String::from_utf8_lossy(&o.stderr);
            match o.status.code() {
                Some(0) => true,
                Some(2) => {
                    // Refused by the lock, or (a run that started after the other had
                    // finished) by the other's checkpoints.
                    assert!(
                        stderr.contains("another qpdw run is writing to")
                            || stderr.contains("pass --resume"),
                        "{stderr}"
                    );
                    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
                    assert!(o.stdout.is_empty());
                    false
                }
                other => panic!("status {other:?}: {stderr}"),
            }
        })
        .collect()
}

#[test]
fn identical_trainings_into_one_out_give_the_results_of_one() {
    let dir = scratch("concurrent-train");
    let run = |out: &str| {
        args(&format!(
            "--quiet --out {} train --seeds 2 --episodes 120 --checkpoint-every 10 --json",
            dir.join(out).display()
        ))
    };
    let solo = qpdw_guarded(&dir, &run("solo"));
    assert!(solo.status.success());
    let expected = contents(&dir.join("solo"));
    for round in 0..3 {
        let out = format!("shared{round}");
        let outs = twice_at_once(&dir, &run(&out), &run(&out));
        let ok = succeeded_or_refused(&outs);
        assert!(ok.contains(&true), "round {round}: one of them ran");
        for (o, _) in outs.iter().zip(&ok).filter(|(_, ok)| **ok) {
            assert_eq!(o.stdout, solo.stdout, "round {round}");
        }
        assert_eq!(contents(&dir.join(&out)), expected, "round {round}");
        assert!(!dir.join(format!(".{out}.qpdw-lock")).exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stage1_runs_with_different_parameters_never_mix_their_results() {
    let dir = scratch("concurrent-stage1");
    std::fs::write(dir.join("heavy.json"), r#"{"hip_mass": 4.4}"#).unwrap();
    let run = |out: &str, heavy: bool| {
        let params = if heavy { "--params heavy.json" } else { "" };
        args(&format!(
            "--quiet --out {} {params} stage1",
            dir.join(out).display()
        ))
    };
    let card = contents_after(&dir, &run("card", false), "card");
    let heavy = contents_after(&dir, &run("heavy", true), "heavy");
    assert_ne!(card, heavy, "the two parameter sets give different results");
    for round in 0..4 {
        let out = format!("shared{round}");
        let outs = twice_at_once(&dir, &run(&out, false), &run(&out, true));
        let ok = succeeded_or_refused(&outs);
        let got = contents(&dir.join(&out));
        // Both may succeed one after the other: the later one's set replaces the earlier.
        match (ok[0], ok[1]) {
            (true, false) => assert_eq!(got, card, "round {round}"),
            (false, true) => assert_eq!(got, heavy, "round {round}"),
            (true, true) => assert!(got == card || got == heavy, "round {round}: a mix"),
            (false, false) => panic!("round {round}: both refused"),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn contents_after(dir: &Path, args: &[String], out: &str) -> Vec<(String, Vec<u8>)> {
    let o = qpdw_guarded(dir, args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    contents(&dir.join(out))
}

#[test]
fn an_animation_file_is_staged_and_replaced_whole() {
    let dir = scratch("animate-file");
    let run = |title: &str| {
        let mut a = args("--quiet animate --tau 1,0.2,0.9,0.5 --max-steps 2 --out walk.svg");
        a.extend(["--title".into(), title.into()]);
        qpdw_guarded(&dir, &a)
    };
    let first = run("first <walk> & \"more\"");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(String::from_utf8_lossy(&first.stdout).contains("wrote walk.svg"));
    let svg = std::fs::read_to_string(dir.join("walk.svg")).unwrap();
    assert!(svg.contains("first &lt;walk&gt; &amp; &quot;more&quot;"));
    assert_eq!(entries_under(&dir), ["walk.svg"], "no staging or lock left");
    // A refused second run leaves the first file as it was.
    let refused = run("bad\u{7}");
    assert_eq!(refused.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(dir.join("walk.svg")).unwrap(), svg);
    assert_eq!(entries_under(&dir), ["walk.svg"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(target_os = "linux")]
#[test]
fn help_and_version_into_a_full_disk_end_with_status_1() {
    for a in [
        "--help",
        "--version",
        "simulate --help",
        "train --help",
        "help simulate",
        "help",
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_qpdw"))
            .args(args(a))
            .stdout(
                std::fs::OpenOptions::new()
                    .write(true)
                    .open("/dev/full")
                    .unwrap(),
            )
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{a}");
        assert_one_line_about_stdout(&out.stderr);
        // Into a pipe the same commands still print and succeed.
        let ok = Command::new(env!("CARGO_BIN_EXE_qpdw"))
            .args(args(a))
            .output()
            .unwrap();
        assert_eq!(ok.status.code(), Some(0), "{a}");
        assert!(!ok.stdout.is_empty(), "{a}");
    }
}

/// `qpdw ARGS >&-`: the command with its stdout closed (not redirected: closed).
#[cfg(unix)]
fn with_stdout_closed(dir: &Path, a: &[String]) -> std::process::Output {
    Command::new("sh")
        .arg("-c")
        .arg(r#"exec "$0" "$@" >&-"#)
        .arg(env!("CARGO_BIN_EXE_qpdw"))
        .args(a)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_with_status_1_and_moves_no_results_in() {
    let dir = scratch("closed-stdout");
    let out = with_stdout_closed(&dir, &args(LONG_WALK));
    assert_eq!(out.status.code(), Some(1));
    assert_one_line_about_stdout(&out.stderr);
    for cmd in [
        "--quiet --out out train --seeds 1 --episodes 3 --json",
        "--quiet --out out stage1",
        "--help",
        "--version",
    ] {
        let out = with_stdout_closed(&dir, &args(cmd));
        assert_eq!(out.status.code(), Some(1), "{cmd}");
        assert_one_line_about_stdout(&out.stderr);
        assert!(
            entries_under(&dir).is_empty(),
            "{cmd}: {:?}",
            entries_under(&dir)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
