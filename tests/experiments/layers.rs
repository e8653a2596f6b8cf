//! The compute, render and commands layers of the experiments crate: a command writes
//! exactly what its experiment returned, and a figure is a function of its result alone.

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, WalkSummary};
use qpdw_experiments::analysis::REFERENCE_TAU;
use qpdw_experiments::commands::{self, TauChoice};
use qpdw_experiments::figures::{self, Outputs};
use qpdw_experiments::stage1::{self, Stage1Result};
use qpdw_experiments::{io, walks};

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("qpdw-layers-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_gait_command_writes_what_the_experiment_returns() {
    let params = ModelParams::default();
    let dir = scratch("gait");
    let out = Outputs::under(&dir);
    let tau = ControlVector::from_array(REFERENCE_TAU).unwrap();
    let run = commands::gait(&params, TauChoice::Given(tau), &out).unwrap();
    assert_eq!(run.tau.learned_seed, None);
    // The command's walk is the compute layer's, run on its own.
    let env = stage1::learning_env(&params).unwrap();
    let walk = walks::learned_gait(&params, &env, tau).unwrap();
    assert_eq!(run.walk, walk);
    assert_eq!(run.energy, walks::energy(&params, &walk.summary));
    // And the files hold that result.
    let summary: WalkSummary = io::read_json(out.data.join("gait.json")).unwrap();
    assert_eq!(summary, walk.summary);
    let energy: walks::Energy = io::read_json(out.data.join("energy.json")).unwrap();
    assert_eq!(energy, run.energy);
    let fig9 = io::read_text(out.figures.join("fig9_learned_theta_omega.svg")).unwrap();
    assert!(fig9.contains("Fig. 9"), "fig9 has no title");
    assert!(out.figures.join("fig10_learned_stick.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_figure_is_a_function_of_its_result_alone() {
    let params = ModelParams::default();
    let r = stage1::run(&params, &stage1::Stage1Config::default()).unwrap();
    let svg = figures::stage1_figure(&r).to_svg().unwrap();
    assert_eq!(svg, figures::stage1_figure(&r.clone()).to_svg().unwrap());
    assert!(svg.contains("chosen ωˢ"));
    let dir = scratch("stage1");
    let out = Outputs::under(&dir);
    io::ensure_dir(&out.data).unwrap();
    io::ensure_dir(&out.figures).unwrap();
    figures::write_stage1(&r, &out).unwrap();
    let back: Stage1Result = io::read_json(out.data.join("stage1.json")).unwrap();
    assert_eq!(back, r);
    assert_eq!(
        io::read_text(out.figures.join("stage1_scan.svg")).unwrap(),
        svg
    );
    // A different result draws a different figure (the chosen ω is marked).
    let mut other = r.clone();
    other.best.omega += 0.1;
    assert_ne!(figures::stage1_figure(&other).to_svg().unwrap(), svg);
    let _ = std::fs::remove_dir_all(&dir);
}
