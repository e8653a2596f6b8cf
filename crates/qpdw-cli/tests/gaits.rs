//! One gait finder (issue 21): a period-2 gait gets the same period, spectral radius and
//! basin through `qpdw limit-cycle`, `qpdw basin` and the stability study
//! ([`qpdw_experiments::stability::judge`]), all of which ask
//! [`gait_analysis::find_gait`]. Before, the two commands reported the flip-unstable
//! period-1 point (ρ 1.257) and a basin of 0 of 144 starts for this gait.

use biped_dynamics::ModelParams;
use qpdw_experiments::{stability, stage1};
use serde_json::Value;

use crate::cli::{qpdw_guarded, scratch};

/// A control vector past the closed loop's flip: its gait has period 2.
const TAU: [f64; 4] = [1.02, 0.227, 0.92, 0.48];
/// Basin grid points per axis (12 × 12 starts: a small, fast grid).
const N: usize = 12;

fn run(dir: &std::path::Path, args: &[&str]) -> String {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let out = qpdw_guarded(dir, &args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn read_json(path: std::path::PathBuf) -> Value {
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
fn a_period_two_gait_is_one_gait_in_limit_cycle_basin_and_the_study() {
    let dir = scratch("period-two");
    let tau = "1.02,0.227,0.92,0.48";
    let n = N.to_string();
    let printed = run(
        &dir,
        &[
            "--quiet",
            "--out",
            "lc",
            "limit-cycle",
            "--variant",
            "free",
            "--tau",
            tau,
        ],
    );
    run(
        &dir,
        &["--quiet", "--out", "b", "basin", "--tau", tau, "--n", &n],
    );
    let lc = read_json(dir.join("lc/data/limit_cycle.json"));
    let basin = read_json(dir.join("b/data/basin.json"));

    let params = ModelParams::default();
    let env = stage1::learning_env(&params).unwrap();
    let grid = stability::basin_grid(N);
    let judged = stability::judge(
        &params,
        &env,
        qpdw_control::ControlVector::from_array(TAU).unwrap(),
        None,
        Some(&grid),
    )
    .unwrap();

    assert_eq!(judged.period, Some(2));
    assert_eq!(judged.attractor.period, Some(2));
    assert!(
        printed.starts_with("periodic attractor, period 2:"),
        "{printed}"
    );
    assert!(printed.contains("(Stable)"), "{printed}");
    let rho = judged.spectral_radius.unwrap();
    assert!(rho < 1.0, "{rho}");
    assert_eq!(lc["attractor"]["kind"], "periodic");
    assert_eq!(lc["attractor"]["period"], 2);
    // limit-cycle and basin share one finder on one map (the analysis tolerances): one
    // number, bit for bit (serde_json's float_roundtrip). The judgement solves the same
    // orbit by Newton from its own walk (the model's start, not the guess's): its
    // fixed point agrees to Newton's tolerance (1e-10), and ρ to 1e-6 (the
    // central-difference Jacobian's error, about 1e-7, bounds the difference).
    assert_eq!(
        lc["spectral_radius"],
        basin["fixed_point"]["spectral_radius"]
    );
    for fp in [&lc, &basin["fixed_point"]] {
        assert_eq!(fp["period"].as_u64(), Some(2));
        assert_eq!(fp["orbit"].as_array().map(Vec::len), Some(2));
        let r = fp["spectral_radius"].as_f64().unwrap();
        assert!((r - rho).abs() < 1e-6, "{r} vs {rho}");
    }
    let cells = basin["basin"]["cells"].as_array().unwrap().len();
    let converged = basin["basin"]["counts"]["converged"].as_u64().unwrap() as usize;
    assert_eq!(cells, N * N);
    assert!(converged > 0);
    assert_eq!(Some(converged as f64 / cells as f64), judged.basin);
    let _ = std::fs::remove_dir_all(&dir);
}
