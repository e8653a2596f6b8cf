//! Figures and files of the gait-analysis results ([`crate::compute::analysis`]): the Floquet
//! multipliers, the bifurcation diagram and the basin of attraction.
//!
//! | result | writer | data | figures |
//! |---|---|---|---|
//! | [`LimitCycleReport`] | [`write_limit_cycle`] | `limit_cycle.json`, `limit_cycle_multipliers.csv` | `multipliers.svg` |
//! | [`ContinuationReport`] | [`write_continuation`] | `continuation.json`, `bifurcation_brute_force.csv` | `bifurcation.svg` |
//! | [`BasinReport`] | [`write_basin`] | `basin.json` | `basin.svg`, `basin_steps.svg` |

use gait_analysis::BasinOutcome;
use gait_analysis::{FixedPoint, Stability};

use super::{Outputs, SaveSvg};
use crate::ExperimentError;
use crate::compute::analysis::{BasinReport, ContinuationReport, LimitCycleReport};
use crate::infra::io;
use crate::plot::{
    Heatmap, LegendPosition, LinePlot, Marker, PALETTE, Rgb, ScatterPlot, Series, palette,
};

/// A limit-cycle report's files: `limit_cycle.json`, `limit_cycle_multipliers.csv` (gait
/// index, re, im, modulus) and `multipliers.svg` (the multipliers in the complex plane
/// with the unit circle).
pub fn write_limit_cycle(report: &LimitCycleReport, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data.join("limit_cycle.json"), report)?;
    let rows: Vec<[f64; 4]> = report
        .gaits
        .iter()
        .enumerate()
        .flat_map(|(k, g)| {
            g.fixed_point.iter().flat_map(move |fp| {
                fp.multipliers
                    .iter()
                    .map(move |m| [k as f64, m.re, m.im, m.modulus])
            })
        })
        .collect();
    io::write_csv(
        out.data.join("limit_cycle_multipliers.csv"),
        &["gait", "re", "im", "modulus"],
        &rows,
    )?;
    let pairs: Vec<(String, &FixedPoint)> = report
        .gaits
        .iter()
        .filter_map(|g| {
            g.fixed_point.as_ref().map(|fp| {
                (
                    format!(
                        "{} (θ* = {:.3}, ρ = {:.3})",
                        g.gait.label, fp.theta[0], fp.spectral_radius
                    ),
                    fp,
                )
            })
        })
        .collect();
    multiplier_figure("Floquet multipliers of the step-to-step map", &pairs)
        .save(out.figures.join("multipliers.svg"))?;
    Ok(())
}

/// The multipliers of several fixed points in the complex plane, with the unit circle.
pub fn multiplier_figure(title: &str, fixed_points: &[(String, &FixedPoint)]) -> ScatterPlot {
    let n = 240;
    let (cx, cy): (Vec<f64>, Vec<f64>) = (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .unzip();
    let mut plot = ScatterPlot::new(title)
        .no_identity()
        .x_label("Re λ")
        .y_label("Im λ")
        .x_range(-1.15, 1.15)
        .y_range(-1.15, 1.15)
        .size(720, 640)
        .series(
            Series::new("unit circle |λ| = 1", cx, cy)
                .color(Rgb::GREY)
                .dashed()
                .line_width(1),
        );
    for (k, (name, fp)) in fixed_points.iter().enumerate() {
        let re: Vec<f64> = fp.multipliers.iter().map(|m| m.re).collect();
        let im: Vec<f64> = fp.multipliers.iter().map(|m| m.im).collect();
        plot = plot.series(
            Series::new(name.clone(), re, im)
                .points_only(Marker::nth(k))
                .marker_size(6)
                .color(palette(k)),
        );
    }
    plot
}

/// A continuation report's files: `continuation.json`, `bifurcation_brute_force.csv`
/// (parameter, θ) and `bifurcation.svg` (every branch, stable ● and unstable ×, over the
/// brute-force dots).
pub fn write_continuation(
    report: &ContinuationReport,
    out: &Outputs,
) -> Result<(), ExperimentError> {
    let c = &report.settings.continuation;
    io::write_json_atomic(out.data.join("continuation.json"), report)?;
    let rows: Vec<[f64; 2]> = report
        .brute_force
        .iter()
        .flat_map(|col| col.theta.iter().map(move |&t| [col.parameter, t]))
        .collect();
    io::write_csv(
        out.data.join("bifurcation_brute_force.csv"),
        &[c.parameter.name(), "theta"],
        &rows,
    )?;
    bifurcation_figure(report).save(out.figures.join("bifurcation.svg"))?;
    Ok(())
}

/// The bifurcation diagram: parameter against θ* of every branch (stable filled circles,
/// unstable crosses, one colour per period), over the brute-force θ_n (grey dots), with the
/// period doublings marked.
pub fn bifurcation_figure(report: &ContinuationReport) -> LinePlot {
    let name = report.settings.continuation.parameter.name();
    let (bx, by): (Vec<f64>, Vec<f64>) = report
        .brute_force
        .iter()
        .flat_map(|c| c.theta.iter().map(move |&t| (c.parameter, t)))
        .unzip();
    let mut plot = LinePlot::new(format!(
        "Bifurcation diagram: {} ({})",
        name, report.settings.gait.label
    ))
    .x_label(format!(
        "{name} [{}]",
        unit(report.settings.continuation.parameter)
    ))
    .legend(LegendPosition::LowerRight)
    .y_label("θ_n after heel strike [rad]")
    .series(
        Series::new("brute force: last 50 of 200 steps", bx, by)
            .points_only(Marker::Circle)
            .marker_size(1)
            .color(Rgb(0x99, 0x99, 0x99)),
    );
    let results = std::iter::once(&report.up).chain(report.down.iter());
    let mut periods: Vec<usize> = results
        .clone()
        .flat_map(|r| r.branches.iter().map(|b| b.period))
        .collect();
    periods.sort_unstable();
    periods.dedup();
    for (k, &period) in periods.iter().enumerate() {
        for (stable, marker, label) in [
            (true, Marker::Circle, "stable"),
            (false, Marker::Cross, "unstable"),
        ] {
            let (x, y): (Vec<f64>, Vec<f64>) = results
                .clone()
                .flat_map(|r| r.branches.iter().filter(|b| b.period == period))
                .flat_map(|b| b.points.iter())
                .filter(|p| (p.stability == Stability::Stable) == stable)
                .flat_map(|p| p.theta.iter().map(move |&t| (p.parameter, t)))
                .unzip();
            if x.is_empty() {
                continue;
            }
            plot = plot.series(
                Series::new(format!("period {period}, {label}"), x, y)
                    .points_only(marker)
                    .marker_size(3)
                    .color(palette(k)),
            );
        }
    }
    for r in results {
        for pd in &r.period_doublings {
            plot = plot.vline(
                pd.parameter,
                format!("{}→{}: {:.4}", pd.period, 2 * pd.period, pd.parameter),
            );
        }
    }
    plot
}

fn unit(p: gait_analysis::Parameter) -> &'static str {
    match p {
        gait_analysis::Parameter::Slope => "rad",
        gait_analysis::Parameter::HipMass => "kg",
        gait_analysis::Parameter::FootRadius => "m",
        gait_analysis::Parameter::Gravity => "m/s²",
    }
}

/// Colours of the basin categories: reaches (green), walks (blue), falls (grey), other
/// failure (orange), numerical error (red).
const BASIN_COLORS: [Rgb; 5] = [PALETTE[2], PALETTE[0], PALETTE[7], PALETTE[1], PALETTE[3]];

/// A basin report's files: `basin.json`, `basin.svg` (categorical) and `basin_steps.svg`
/// (the heel strike at which the gait is reached).
pub fn write_basin(report: &BasinReport, out: &Outputs) -> Result<(), ExperimentError> {
    let settings = &report.settings;
    io::write_json_atomic(out.data.join("basin.json"), report)?;
    let b = &report.basin;
    let title = format!(
        "Basin of attraction: {} (N = {}, tolerance {:e})",
        settings.gait.label, settings.grid.max_steps, settings.grid.tolerance
    );
    Heatmap::categorical(
        b.thetas.clone(),
        b.omegas.clone(),
        b.categories(),
        BasinOutcome::LABELS,
    )
    .category_colors(BASIN_COLORS)
    .title(title.clone())
    .x_label("initial θ [rad]")
    .y_label("initial ω [rad/s]")
    .size(860, 640)
    .save(out.figures.join("basin.svg"))?;
    let steps: Vec<f64> = b
        .cells
        .iter()
        .map(|c| c.reached_at.map_or(f64::NAN, |n| n as f64))
        .collect();
    Heatmap::new(b.thetas.clone(), b.omegas.clone(), steps)
        .title(format!("Steps to reach the gait: {}", settings.gait.label))
        .x_label("initial θ [rad]")
        .y_label("initial ω [rad/s]")
        .value_label("heel strike n at which the gait is reached")
        .value_range(0.0, settings.grid.max_steps as f64)
        .size(860, 640)
        .save(out.figures.join("basin_steps.svg"))?;
    Ok(())
}
