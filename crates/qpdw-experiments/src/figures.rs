//! Each experiment run and written out: JSON (and CSV for series) into a data
//! directory, SVG figures into a figure directory. The `qpdw` subcommands and
//! `qpdw report` call these. (Statistics over learning runs are computed in
//! [`crate::learning_summary`]; this module only writes and draws them.)

use std::path::{Path, PathBuf};

use biped_dynamics::ModelParams;
use qpdw_control::{ControlVector, DisturbanceSchedule, WalkerEnvConfig};

use crate::learning::{Preset, SeedRun};
use crate::learning_summary::LearningSummary;
use crate::plot::{LinePlot, Marker, Panels, ScatterPlot, Series, StickDiagram, palette};
use crate::stage1::{Stage1Config, Stage1Result};
use crate::walks::{self, DisturbanceRun, RecordedWalk, SlopeRun};
use crate::{ExperimentError, io, stats};

/// Where an experiment writes.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// JSON and CSV results.
    pub data: PathBuf,
    /// SVG figures.
    pub figures: PathBuf,
}

impl Outputs {
    /// `dir/data` and `dir/figures`.
    pub fn under(dir: &Path) -> Outputs {
        Outputs {
            data: dir.join("data"),
            figures: dir.join("figures"),
        }
    }

    /// Data and figures in separate directories.
    pub fn new(data: PathBuf, figures: PathBuf) -> Outputs {
        Outputs { data, figures }
    }

    fn data(&self, name: &str) -> PathBuf {
        self.data.join(name)
    }

    fn fig(&self, name: &str) -> PathBuf {
        self.figures.join(name)
    }
}

/// Stage 1: scan, JSON/CSV, and the distance/steps-against-ω figure.
pub fn stage1(params: &ModelParams, out: &Outputs) -> Result<Stage1Result, ExperimentError> {
    let r = crate::stage1::run(params, &Stage1Config::default())?;
    io::write_json_atomic(out.data("stage1.json"), &r)?;
    let rows: Vec<[f64; 3]> = r
        .rows
        .iter()
        .map(|x| [x.omega, x.steps as f64, x.distance])
        .collect();
    io::write_csv(
        out.data("stage1.csv"),
        &["omega", "steps", "distance"],
        &rows,
    )?;
    let deg: Vec<f64> = r.rows.iter().map(|x| x.omega.to_degrees()).collect();
    let dist: Vec<f64> = r.rows.iter().map(|x| x.distance).collect();
    let steps: Vec<f64> = r.rows.iter().map(|x| x.steps as f64).collect();
    Panels::new("Stage 1: knee-locked walker from θ = π/6 (50-step cap)")
        .push(
            LinePlot::new("distance walked")
                .series(Series::new("distance", deg.clone(), dist).markers(Marker::Circle))
                .vline(r.best.omega.to_degrees(), "chosen ωˢ")
                .vline(58.0, "paper: 58°/s")
                .y_label("distance [m]"),
        )
        .push(
            LinePlot::new("steps walked")
                .series(Series::new("steps", deg, steps).markers(Marker::Circle))
                .hline(7.0, "paper: 7 steps")
                .x_label("initial ω [deg/s]")
                .y_label("steps"),
        )
        .save(out.fig("stage1_scan.svg"))?;
    Ok(r)
}

/// The passive knee walker (τ = 0) from (θˢ, ωˢ): Fig. 6 (stick diagram every 50 ms) and
/// Fig. 7 (hip trajectory).
pub fn passive(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    out: &Outputs,
) -> Result<RecordedWalk, ExperimentError> {
    let w = walks::recorded_walk(
        params,
        env.theta0,
        env.omega0,
        ControlVector::ZERO,
        50,
        0.001,
        DisturbanceSchedule::none(),
    )?;
    io::write_json_atomic(out.data("passive.json"), &w.summary)?;
    stick(
        &w,
        params,
        "Fig. 6: passive knee walker (τ = 0), every 50 ms",
    )
    .save(out.fig("fig6_passive_stick.svg"))?;
    hip_plot(&w, "Fig. 7: hip trajectory of the passive knee walker")
        .hline(0.8 * params.leg_length(), "fall threshold 0.8 L")
        .save(out.fig("fig7_passive_hip.svg"))?;
    Ok(w)
}

fn stick(w: &RecordedWalk, params: &ModelParams, title: &str) -> StickDiagram {
    let every = (0.05 / w.interval).round().max(1.0) as usize;
    StickDiagram::new(title)
        .frames(walks::stick_frames(w, every, params.foot.radius))
        .inclined(params.slope)
        .fit_height(360, 4000)
}

fn hip_plot(w: &RecordedWalk, title: &str) -> LinePlot {
    let x: Vec<f64> = w.trajectory.iter().map(|s| s.pose.hip[0]).collect();
    let y: Vec<f64> = w.trajectory.iter().map(|s| s.pose.hip[1]).collect();
    LinePlot::new(title)
        .line("hip H", x, y)
        .x_label("x along the slope [m]")
        .y_label("hip height y(H) [m]")
}

/// Writes one preset's results: the summary (JSON) and the across-seed band of steps
/// per episode (CSV); with `full`, also every seed's every episode (JSON, several MB for
/// 16 seeds × 1000 episodes, so the report leaves it out).
pub fn write_learning(
    preset: Preset,
    runs: &[SeedRun],
    summary: &LearningSummary,
    out: &Outputs,
    full: bool,
) -> Result<(), ExperimentError> {
    if full {
        io::write_json_atomic(out.data(&format!("learning_{}.json", preset.name())), runs)?;
    }
    io::write_json_atomic(
        out.data(&format!("learning_{}_summary.json", preset.name())),
        summary,
    )?;
    let band = moving_band(runs, |e| e.steps as f64)?;
    let episodes: Vec<f64> = (1..=band.len()).map(|i| i as f64).collect();
    io::write_csv_columns(
        out.data(&format!("learning_{}_steps.csv", preset.name())),
        &["episode", "mean", "q25", "q75", "min", "max"],
        &[
            episodes,
            band.mean.clone(),
            band.lower.clone(),
            band.upper.clone(),
            band.min.clone(),
            band.max,
        ],
    )?;
    Ok(())
}

/// Moving average (±20 episodes) of a per-episode quantity, per seed, then aggregated
/// across seeds (mean, 25–75 % band).
pub fn moving_band(
    runs: &[SeedRun],
    f: impl Fn(&crate::learning::EpisodeStat) -> f64,
) -> Result<stats::SeriesBand, ExperimentError> {
    let series: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| {
            let xs: Vec<f64> = r.episodes.iter().map(&f).collect();
            stats::moving_average(&xs, 20)
        })
        .collect();
    stats::aggregate(&series).map_err(|e| ExperimentError::Config {
        field: "runs",
        reason: e.to_string(),
    })
}

/// Fig. 8: moving averages (±20 episodes) of steps, return and distance, mean and the
/// 25–75 % band across seeds, one series per preset.
pub fn fig8(all: &[(Preset, Vec<SeedRun>)], path: &Path) -> Result<(), ExperimentError> {
    let mut panels: Vec<LinePlot> = vec![
        LinePlot::new("steps per episode (moving average ±20)").y_label("steps"),
        LinePlot::new("return per episode").y_label("cumulative reward"),
        LinePlot::new("distance per episode")
            .y_label("distance [m]")
            .x_label("episode"),
    ];
    type Quantity = fn(&crate::learning::EpisodeStat) -> f64;
    let quantities: [Quantity; 3] = [|e| e.steps as f64, |e| e.total_reward, |e| e.distance];
    for (k, (preset, runs)) in all.iter().enumerate() {
        for (panel, q) in panels.iter_mut().zip(quantities) {
            let band = moving_band(runs, q)?;
            let x: Vec<f64> = (1..=band.len()).map(|i| i as f64).collect();
            let s = Series::new(preset.name(), x, band.mean.clone())
                .band_with_opacity(band.lower.clone(), band.upper.clone(), 0.15)
                .color(palette(k));
            *panel = std::mem::replace(panel, LinePlot::new("")).series(s);
        }
    }
    let mut p = Panels::new(format!(
        "Fig. 8: learning over {} seeds (mean and 25–75 % band)",
        all.first().map_or(0, |(_, r)| r.len())
    ));
    for (i, panel) in panels.into_iter().enumerate() {
        p = p.push(if i == 0 {
            panel.vline(500.0, "paper: ~20 steps after 500")
        } else {
            panel
        });
    }
    p.save(path)?;
    Ok(())
}

/// The learned gait: 50 steps of the deterministic τ̄ (Fig. 9, Fig. 10).
pub fn gait(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    out: &Outputs,
) -> Result<RecordedWalk, ExperimentError> {
    let w = walks::recorded_walk(
        params,
        env.theta0,
        env.omega0,
        tau,
        50,
        0.001,
        DisturbanceSchedule::none(),
    )?;
    io::write_json_atomic(out.data("gait.json"), &w.summary)?;
    theta_omega_panels(
        "Fig. 9: θ_n and ω_n of the learned controller",
        &[("learned τ̄".to_string(), &w.summary)],
        Some(0.60),
    )
    .save(out.fig("fig9_learned_theta_omega.svg"))?;
    // The first ~3 s as the stick diagram, as in the paper's Fig. 10.
    let mut short = w.clone();
    short.trajectory.retain(|s| s.t <= 3.0);
    stick(&short, params, "Fig. 10: learned gait, every 50 ms")
        .save(out.fig("fig10_learned_stick.svg"))?;
    Ok(w)
}

fn theta_omega_panels(
    title: &str,
    walks_: &[(String, &qpdw_control::WalkSummary)],
    paper_theta: Option<f64>,
) -> Panels {
    let mut th = LinePlot::new("θ_n").y_label("θ_n [rad]");
    let mut om = LinePlot::new("ω_n")
        .y_label("ω_n [rad/s]")
        .x_label("step n");
    for (k, (name, s)) in walks_.iter().enumerate() {
        let n: Vec<f64> = s.steps.iter().map(|p| p.n as f64).collect();
        th = th.series(
            Series::new(
                name.clone(),
                n.clone(),
                s.steps.iter().map(|p| p.theta).collect::<Vec<_>>(),
            )
            .markers(Marker::Circle)
            .color(palette(k)),
        );
        om = om.series(
            Series::new(
                name.clone(),
                n,
                s.steps.iter().map(|p| p.omega).collect::<Vec<_>>(),
            )
            .markers(Marker::Circle)
            .color(palette(k)),
        );
    }
    if let Some(t) = paper_theta {
        th = th.hline(t, "paper: ⟨θ⟩ ≈ 0.60");
    }
    Panels::new(title).push(th).push(om)
}

/// Slopes (Fig. 11): the four paper slopes and a finer sweep.
pub fn slopes(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    out: &Outputs,
) -> Result<(Vec<SlopeRun>, Vec<SlopeRun>), ExperimentError> {
    let main = walks::slopes(
        params,
        env.theta0,
        env.omega0,
        tau,
        &[0.02, 0.03, 0.04, 0.05],
        50,
    )?;
    let sweep_slopes: Vec<f64> = (0..=16).map(|i| 0.005 * i as f64).collect();
    let sweep = walks::slopes(params, env.theta0, env.omega0, tau, &sweep_slopes, 50)?;
    io::write_json_atomic(out.data("slopes.json"), &(&main, &sweep))?;
    let named: Vec<(String, &qpdw_control::WalkSummary)> = main
        .iter()
        .map(|r| (format!("ε = {:.2}", r.slope), &r.summary))
        .collect();
    theta_omega_panels(
        "Fig. 11: the learned controller on other slopes",
        &named,
        None,
    )
    .save(out.fig("fig11_slopes.svg"))?;
    let x: Vec<f64> = sweep.iter().map(|r| r.slope).collect();
    let y: Vec<f64> = sweep
        .iter()
        .map(|r| r.summary.steps_walked as f64)
        .collect();
    LinePlot::new("Steps walked (50-step cap) against the slope")
        .series(Series::new("learned τ̄", x, y).markers(Marker::Circle))
        .vline(0.03, "training slope")
        .x_label("slope ε [rad]")
        .y_label("steps")
        .save(out.fig("slope_sweep.svg"))?;
    Ok((main, sweep))
}

/// Disturbance (Fig. 12, Fig. 15): pushes on `push_steps` of a 50-step walk.
pub fn disturbance(
    params: &ModelParams,
    env: &WalkerEnvConfig,
    tau: ControlVector,
    push_steps: &[usize],
    out: &Outputs,
) -> Result<DisturbanceRun, ExperimentError> {
    let r = walks::disturbance(params, env.theta0, env.omega0, tau, push_steps, 50)?;
    io::write_json_atomic(out.data("disturbance.json"), &r)?;
    let n: Vec<f64> = r.pushed.steps.iter().map(|p| p.n as f64).collect();
    let th: Vec<f64> = r.pushed.steps.iter().map(|p| p.theta).collect();
    let mut plot =
        LinePlot::new("Fig. 12: θ_n with −1 N·m hip pushes (0.1 s, 0.4 s into the step)")
            .series(Series::new("pushed", n, th).markers(Marker::Circle))
            .x_label("step n")
            .y_label("θ_n [rad]");
    for &k in push_steps {
        plot = plot.vline(k as f64 + 1.0, format!("push in step {k}"));
    }
    if let Some(t) = r.theta_star {
        plot = plot.hline(t, "θ* (undisturbed)");
    }
    plot.save(out.fig("fig12_disturbance.svg"))?;
    return_map(&r).save(out.fig("fig15_return_maps.svg"))?;
    Ok(r)
}

fn return_map(r: &DisturbanceRun) -> ScatterPlot {
    let pairs = |steps: &[qpdw_control::StepPoint], pick: &dyn Fn(usize) -> bool| {
        let mut x = Vec::new();
        let mut y = Vec::new();
        for w in steps.windows(2) {
            if pick(w[0].n) {
                x.push(w[0].theta);
                y.push(w[1].theta);
            }
        }
        (x, y)
    };
    let steady = pairs(&r.steady.steps, &|n| n >= walks::STEADY_FROM);
    let after = |d: usize| {
        let pushes = r.push_steps.clone();
        move |n: usize| pushes.iter().any(|&k| n == k + 1 + d)
    };
    let a0 = pairs(&r.pushed.steps, &after(0));
    let a1 = pairs(&r.pushed.steps, &after(1));
    let a2 = pairs(&r.pushed.steps, &after(2));
    ScatterPlot::new("Fig. 15: return maps θ_n → θ_{n+1}")
        .points("steady state", steady.0, steady.1)
        .points("right after a push", a0.0, a0.1)
        .points("next step", a1.0, a1.1)
        .points("two steps after", a2.0, a2.1)
        .identity("θ_{n+1} = θ_n")
        .x_label("θ_n [rad]")
        .y_label("θ_{n+1} [rad]")
}
