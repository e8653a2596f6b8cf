//! The energy front's figure and files ([`crate::compute::energy_front`]).

use crate::ExperimentError;
use crate::compute::energy_front::{EnergyFront, FrontRun};
use crate::compute::stability::ReturnedController;
use crate::infra::io;
use crate::plot::{LegendPosition, Marker, RefLine, Rgb, ScatterPlot, Series, viridis};

use super::{Outputs, SaveSvg};

/// Published cost of transport (the paper's Table 2).
pub const PUBLISHED_C_MT: [(&str, f64); 4] = [
    ("human", 0.05),
    ("Dynamite", 0.04),
    ("paper's learned gait", 0.093),
    ("ASIMO", 1.6),
];

/// Recovery classes of the figure's colours: the mean recovery from the card's four
/// pushes (a walk that is not a stable gait, or a push not recovered, is the last).
const RECOVERY_CLASSES: [(&str, f64); 3] = [
    ("recovers in ≤ 2 steps", 2.0),
    ("in ≤ 2.5 steps", 2.5),
    ("in ≤ 4 steps", 4.0),
];

fn recovery_class(r: &ReturnedController) -> usize {
    let rec = r.recovery_all.filter(|_| r.steps >= 50);
    RECOVERY_CLASSES
        .iter()
        .position(|c| rec.is_some_and(|x| x <= c.1))
        .unwrap_or(RECOVERY_CLASSES.len())
}

fn class_colour(k: usize) -> Rgb {
    viridis(k as f64 / RECOVERY_CLASSES.len() as f64)
}

fn class_name(k: usize) -> &'static str {
    RECOVERY_CLASSES
        .get(k)
        .map_or("slower, or not a stable gait", |c| c.0)
}

/// The label of one (slope, weight) run.
pub fn run_label(r: &FrontRun) -> String {
    if r.weight == 0.0 {
        format!("ε = {}: stable", r.slope)
    } else {
        format!("ε = {}: efficient (w = {})", r.slope, r.weight)
    }
}

/// c_mt against speed of every final τ̄ (marker: the run; colour: its recovery class),
/// the constrained optima (large diamonds) and the published c_mt as lines.
pub fn energy_front_figure(front: &EnergyFront) -> ScatterPlot {
    let mut plot = ScatterPlot::new("Cost of transport against speed of the learned gaits")
        .no_identity()
        .size(1100, 750)
        .equal_ranges(false)
        .legend(LegendPosition::UpperRight)
        .x_label("speed [m/s] (undisturbed 50-step walk)")
        .y_label("c_mt = (W_act + W_grav)/(m g d)");
    for (i, run) in front.runs.iter().enumerate() {
        let Some(policy) = &run.study.final_policy else {
            continue;
        };
        for k in 0..=RECOVERY_CLASSES.len() {
            let (x, y): (Vec<f64>, Vec<f64>) = policy
                .rows
                .iter()
                .filter(|r| recovery_class(r) == k)
                .filter_map(|r| Some((r.speed?, r.c_mt?)))
                .unzip();
            if x.is_empty() {
                continue;
            }
            let name = format!("{}, {}", run_label(run), class_name(k));
            plot = plot.series(
                Series::new(name, x, y)
                    .points_only(Marker::nth(i))
                    .color(class_colour(k)),
            );
        }
    }
    for o in front.optima.iter().flatten() {
        if let (Some(v), Some(c)) = (o.judged.speed, o.judged.c_mt) {
            let name = format!("ε = {}: model-based constrained optimum", o.slope);
            plot = plot.series(
                Series::new(name, vec![v], vec![c])
                    .points_only(Marker::Diamond)
                    .marker_size(9)
                    .color(Rgb(0xd6, 0x27, 0x28)),
            );
        }
    }
    for (name, c) in PUBLISHED_C_MT.iter().filter(|p| p.1 < 1.0) {
        plot = plot.reference(RefLine::horizontal(*c, format!("{name}: {c}")));
    }
    // ASIMO's 1.6 would squash every other point to the axis: named, not drawn.
    plot = plot.series(Series::new(
        "ASIMO: 1.6 (off the scale)",
        Vec::new(),
        Vec::new(),
    ));
    plot
}

/// The energy front's files: `energy_front.json` and `energy_front.svg`.
pub fn write_energy_front(front: &EnergyFront, out: &Outputs) -> Result<(), ExperimentError> {
    io::write_json_atomic(out.data("energy_front.json"), front)?;
    energy_front_figure(front).save(out.fig("energy_front.svg"))?;
    Ok(())
}
