//! The adaptation figure and files ([`crate::compute::adapt`]).

use crate::ExperimentError;
use crate::compute::adapt::curves::STEPS_SMOOTHING;
use crate::compute::adapt::slopes::SlopeTable;
use crate::compute::adapt::{AdaptStudy, Band, ScenarioResult};
use crate::compute::stability::STABLE_RECOVERY;
use crate::infra::io;
use crate::plot::{LinePlot, Panels, Series, palette};

use super::{Outputs, SaveSvg};

fn series(name: impl Into<String>, b: &Band, k: usize) -> Series {
    let x: Vec<f64> = (0..b.centre.len())
        .map(|i| (b.first_episode + i + 1) as f64)
        .collect();
    Series::new(name, x, b.centre.clone())
        .band_with_opacity(b.lower.clone(), b.upper.clone(), 0.2)
        .color(palette(k))
}

fn marked(mut plot: LinePlot, r: &ScenarioResult) -> LinePlot {
    plot = plot.vline(r.change_episode as f64, "change");
    if r.settled_from != r.change_episode {
        plot = plot.vline(r.settled_from as f64, "ramp's end");
    }
    plot
}

/// Per scenario two panels: steps per episode (mean and 25–75 % band over seeds) of the
/// adapting learner and of the fresh learner placed from the new walker on, the change
/// marked; beneath, the evaluated recovery cost of τ̄ (median and band).
pub fn adapt_figure(study: &AdaptStudy) -> Panels {
    let mut p = Panels::new(format!(
        "Adaptation: {} seeds, {} learner",
        study.config.seeds.len(),
        study.config.preset.name()
    ))
    .panel_size(1000, 260);
    for r in &study.scenarios {
        let steps = LinePlot::new(format!(
            "{}: steps per episode (moving average ±{STEPS_SMOOTHING})",
            r.description
        ))
        .y_label("steps")
        .series(series("adapting learner", &r.steps, 0))
        .series(series("fresh learner on the new walker", &r.fresh_steps, 1));
        p = p.push(marked(steps, r));
        let recovery = LinePlot::new(format!(
            "{}: evaluated recovery cost of τ̄ (10: no walk or not recovered)",
            r.description
        ))
        .y_label("recovery [steps]")
        .x_label("episode")
        .series(series("adapting learner (median)", &r.recovery, 0))
        .hline(STABLE_RECOVERY, "stable gait: ≤ 2.5");
        p = p.push(marked(recovery, r));
    }
    p
}

/// The experiment's files: `adapt.json` and `adapt.svg`.
pub fn write_adapt(study: &AdaptStudy, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("adapt.json"), study)?;
    adapt_figure(study).save(out.fig("adapt.svg"))?;
    Ok(())
}

/// The slopes table's file: `adapt_slopes.json`.
pub fn write_slopes(table: &SlopeTable, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("adapt_slopes.json"), table)?;
    Ok(())
}
