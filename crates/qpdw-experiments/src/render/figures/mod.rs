//! The render layer: figures (SVG) and data files (JSON, CSV) drawn from result values.
//! Nothing here runs an experiment: each `*_figure` function takes a result and returns
//! the plot (whose `to_svg` gives the text), each `write_*` function writes a result's
//! files into [`Outputs`]. The experiments that produce the results live in their own
//! modules ([`crate::compute::stage1`], [`crate::compute::walks`], [`crate::compute::learning`],
//! [`crate::compute::analysis`]); [`crate::commands`] composes experiment and render for each
//! `qpdw` subcommand, and [`crate::report`] for docs/results.md. (Statistics over
//! learning runs are computed in [`crate::compute::learning_summary`].)
//!
//! | result | writer | data | figures |
//! |---|---|---|---|
//! | [`Stage1Result`] | [`write_stage1`] | `stage1.json`, `stage1.csv` | `stage1_scan.svg` |
//! | passive [`RecordedWalk`] | [`write_passive`] | `passive.json` | `fig6_passive_stick.svg`, `fig7_passive_hip.svg` |
//! | learning runs | [`write_learning`], [`write_fig8`] | `learning_*.json`, `learning_*_steps.csv` | `fig8_learning.svg` |
//! | learned [`RecordedWalk`] | [`write_gait`] | `gait.json` | `fig9_learned_theta_omega.svg`, `fig10_learned_stick.svg` |
//! | [`SlopeStudy`] | [`write_slopes`] | `slopes.json` | `fig11_slopes.svg`, `slope_sweep.svg` |
//! | [`DisturbanceRun`] | [`write_disturbance`] | `disturbance.json` | `fig12_disturbance.svg`, `fig15_return_maps.svg` |
//! | [`crate::compute::reward_landscape::RewardGrid`] | [`reward::write_fig3_with`] | `fig3_reward_landscape.csv` (beside the figure) | `fig3_reward_landscape.svg` |
//! | [`crate::compute::energy_front::EnergyFront`] | [`energy::write_energy_front`] | `energy_front.json` | `energy_front.svg` |
//! | [`crate::compute::adapt::AdaptStudy`], [`crate::compute::adapt::slopes::SlopeTable`] | [`adapt::write_adapt`], [`adapt::write_slopes`] | `adapt.json`, `adapt_slopes.json` | `adapt.svg` |
//! | gait analysis | [`analysis`] | `limit_cycle.json`, `continuation.json`, `basin.json`, ... | `multipliers.svg`, `bifurcation.svg`, `basin.svg`, ... |

pub mod adapt;
pub mod analysis;
pub mod energy;
pub mod reward;

use std::path::{Path, PathBuf};

use biped_dynamics::ModelParams;

use crate::ExperimentError;
use crate::compute::learning::{Preset, SeedRun};
use crate::compute::learning_summary::{self, LearningSummary};
use crate::compute::stage1::Stage1Result;
use crate::compute::walks::{self, DisturbanceRun, RecordedWalk, SlopeStudy};
use crate::infra::io;
use crate::plot::{
    Figure, LinePlot, Marker, Panels, ScatterPlot, Series, StickDiagram, StickFrame, arc_points,
    palette,
};

/// Saving a figure: its SVG text written atomically ([`io::write_text_atomic`]; parent
/// directories are created). The drawing crate ([`crate::plot`]) only renders.
pub trait SaveSvg {
    /// Renders the figure and writes it to `path`.
    fn save(&self, path: impl AsRef<Path>) -> Result<(), ExperimentError>;
}

impl<F: Figure + ?Sized> SaveSvg for F {
    fn save(&self, path: impl AsRef<Path>) -> Result<(), ExperimentError> {
        io::write_text_atomic(path, &self.to_svg()?)?;
        Ok(())
    }
}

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

/// Stage 1's figure: distance and steps against the initial ω, with the chosen ωˢ and
/// the paper's values.
pub fn stage1_figure(r: &Stage1Result) -> Panels {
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
}

/// Stage 1's files: `stage1.json`, `stage1.csv` (ω, steps, distance) and
/// `stage1_scan.svg`.
pub fn write_stage1(r: &Stage1Result, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("stage1.json"), r)?;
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
    stage1_figure(r).save(out.fig("stage1_scan.svg"))?;
    Ok(())
}

/// The passive knee walker's files: `passive.json` (the summary), Fig. 6 (stick diagram
/// every 50 ms) and Fig. 7 (hip trajectory).
pub fn write_passive(
    w: &RecordedWalk,
    params: &ModelParams,
    out: &Outputs,
) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("passive.json"), &w.summary)?;
    stick_figure(
        w,
        params,
        "Fig. 6: passive knee walker (τ = 0), every 50 ms",
    )
    .save(out.fig("fig6_passive_stick.svg"))?;
    hip_figure(w, "Fig. 7: hip trajectory of the passive knee walker")
        .hline(0.8 * params.leg_length(), "fall threshold 0.8 L")
        .save(out.fig("fig7_passive_hip.svg"))?;
    Ok(())
}

/// A stick diagram of a recorded walk, one frame every 50 ms, on the inclined ground.
pub fn stick_figure(w: &RecordedWalk, params: &ModelParams, title: &str) -> StickDiagram {
    let every = (0.05 / w.interval).round().max(1.0) as usize;
    StickDiagram::new(title)
        .frames(stick_frames(w, every, params.foot.radius))
        .inclined(params.slope)
        .fit_height(360, 4000)
}

/// Stick-diagram frames (every `every`-th sample): both legs as one polyline
/// (stance ankle → knee → hip → swing knee → swing ankle) and the two foot soles.
pub fn stick_frames(walk: &RecordedWalk, every: usize, radius: f64) -> Vec<StickFrame> {
    walk.trajectory
        .iter()
        .step_by(every.max(1))
        .map(|s| {
            let p = &s.pose;
            let sole = |centre: [f64; 2], shank: f64| {
                // The sole faces the ankle direction e(φ) = (sin φ, −cos φ): angle φ − π/2.
                let a = shank - std::f64::consts::FRAC_PI_2;
                arc_points(centre, radius, a - 0.9, a + 0.9, 12)
            };
            let mut segments = vec![vec![
                p.stance_ankle,
                p.stance_knee,
                p.hip,
                p.swing_knee,
                p.swing_ankle,
            ]];
            if radius > 0.0 {
                segments.push(sole(p.stance_centre, s.q[0]));
                segments.push(sole(p.swing_centre, s.q[3]));
            }
            StickFrame {
                segments,
                circles: vec![(p.hip, 0.012)],
            }
        })
        .collect()
}

/// The hip's path of a recorded walk (height against distance along the slope).
pub fn hip_figure(w: &RecordedWalk, title: &str) -> LinePlot {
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
    let band = learning_summary::moving_band(runs, |e| e.steps as f64)?;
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

/// Fig. 8: moving averages (±20 episodes) of steps, return and distance, mean and the
/// 25–75 % band across seeds, one series per preset.
pub fn fig8_figure(all: &[(Preset, Vec<SeedRun>)]) -> Result<Panels, ExperimentError> {
    let mut panels: Vec<LinePlot> = vec![
        LinePlot::new("steps per episode (moving average ±20)").y_label("steps"),
        LinePlot::new("return per episode").y_label("cumulative reward"),
        LinePlot::new("distance per episode")
            .y_label("distance [m]")
            .x_label("episode"),
    ];
    type Quantity = fn(&crate::compute::learning::EpisodeStat) -> f64;
    let quantities: [Quantity; 3] = [|e| e.steps as f64, |e| e.total_reward, |e| e.distance];
    for (k, (preset, runs)) in all.iter().enumerate() {
        for (panel, q) in panels.iter_mut().zip(quantities) {
            let band = learning_summary::moving_band(runs, q)?;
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
    Ok(p)
}

/// Writes Fig. 8 ([`fig8_figure`]) to `out/figures/fig8_learning.svg`.
pub fn write_fig8(all: &[(Preset, Vec<SeedRun>)], out: &Outputs) -> Result<(), ExperimentError> {
    fig8_figure(all)?.save(out.fig("fig8_learning.svg"))?;
    Ok(())
}

/// The learned gait's files: `gait.json` (the summary), Fig. 9 (θ_n and ω_n) and
/// Fig. 10 (the first ~3 s as a stick diagram, as in the paper).
pub fn write_gait(
    w: &RecordedWalk,
    params: &ModelParams,
    out: &Outputs,
) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("gait.json"), &w.summary)?;
    theta_omega_figure(
        "Fig. 9: θ_n and ω_n of the learned controller",
        &[("learned τ̄".to_string(), &w.summary)],
        Some(0.60),
    )
    .save(out.fig("fig9_learned_theta_omega.svg"))?;
    // The first ~3 s as the stick diagram, as in the paper's Fig. 10.
    let mut short = w.clone();
    short.trajectory.retain(|s| s.t <= 3.0);
    stick_figure(&short, params, "Fig. 10: learned gait, every 50 ms")
        .save(out.fig("fig10_learned_stick.svg"))?;
    Ok(())
}

/// θ_n and ω_n against the step number of several walks (one colour each), with the
/// paper's ⟨θ⟩ if given.
pub fn theta_omega_figure(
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

/// The slope sweep: steps walked against the slope.
pub fn slope_sweep_figure(study: &SlopeStudy) -> LinePlot {
    let x: Vec<f64> = study.sweep.iter().map(|r| r.slope).collect();
    let y: Vec<f64> = study
        .sweep
        .iter()
        .map(|r| r.summary.steps_walked as f64)
        .collect();
    LinePlot::new("Steps walked (50-step cap) against the slope")
        .series(Series::new("learned τ̄", x, y).markers(Marker::Circle))
        .vline(0.03, "training slope")
        .x_label("slope ε [rad]")
        .y_label("steps")
}

/// The slope experiment's files: `slopes.json` (the pair [main, sweep]), Fig. 11 (θ_n and
/// ω_n on the paper's slopes) and `slope_sweep.svg`.
pub fn write_slopes(study: &SlopeStudy, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("slopes.json"), &(&study.main, &study.sweep))?;
    let named: Vec<(String, &qpdw_control::WalkSummary)> = study
        .main
        .iter()
        .map(|r| (format!("ε = {:.2}", r.slope), &r.summary))
        .collect();
    theta_omega_figure(
        "Fig. 11: the learned controller on other slopes",
        &named,
        None,
    )
    .save(out.fig("fig11_slopes.svg"))?;
    slope_sweep_figure(study).save(out.fig("slope_sweep.svg"))?;
    Ok(())
}

/// Fig. 12: θ_n of the pushed walk, with the pushes and θ* marked.
pub fn disturbance_figure(r: &DisturbanceRun) -> LinePlot {
    let n: Vec<f64> = r.pushed.steps.iter().map(|p| p.n as f64).collect();
    let th: Vec<f64> = r.pushed.steps.iter().map(|p| p.theta).collect();
    let mut plot =
        LinePlot::new("Fig. 12: θ_n with −1 N·m hip pushes (0.1 s, 0.4 s into the step)")
            .series(Series::new("pushed", n, th).markers(Marker::Circle))
            .x_label("step n")
            .y_label("θ_n [rad]");
    for &k in &r.push_steps {
        plot = plot.vline(k as f64 + 1.0, format!("push in step {k}"));
    }
    if let Some(t) = r.theta_star {
        plot = plot.hline(t, "θ* (undisturbed)");
    }
    plot
}

/// The disturbance experiment's files: `disturbance.json`, Fig. 12 and Fig. 15.
pub fn write_disturbance(r: &DisturbanceRun, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("disturbance.json"), r)?;
    disturbance_figure(r).save(out.fig("fig12_disturbance.svg"))?;
    return_map_figure(r).save(out.fig("fig15_return_maps.svg"))?;
    Ok(())
}

/// Fig. 15: return maps θ_n → θ_{n+1} of the steady walk and of the steps after a push.
pub fn return_map_figure(r: &DisturbanceRun) -> ScatterPlot {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_figure_is_its_svg_written_atomically() {
        let dir = std::env::temp_dir().join(format!("qpdw-figures-save-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let plot = LinePlot::new("").line("a label", vec![0.0, 1.0], vec![0.5, 0.6]);
        let path = dir.join("nested/line.svg");
        plot.save(&path).unwrap();
        assert_eq!(io::read_text(&path).unwrap(), plot.to_svg().unwrap());
        assert!(!io::tmp_path(&path).exists());
        // Invalid data is the drawing crate's typed error, and nothing is written.
        let bad = LinePlot::new("").line("bad", vec![0.0, 1.0], vec![0.5]);
        let e = bad.save(dir.join("bad.svg")).unwrap_err();
        assert!(
            matches!(
                e,
                ExperimentError::Plot(crate::plot::PlotError::InvalidData(_))
            ),
            "{e:?}"
        );
        assert!(!dir.join("bad.svg").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
