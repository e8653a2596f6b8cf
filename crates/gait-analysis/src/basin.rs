//! Basins of attraction (documented in the crate docs, section "Basins of attraction").

pub mod sampled;

pub use sampled::{BasinEstimate, BasinSampling, sampled_fraction};

use biped_dynamics::{Failure, StepOutcome, WalkProgress};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::fixed_point::FixedPoint;
use crate::map::StrideMap;
use crate::section;

/// One axis of the grid: `count` evenly spaced values from `min` to `max` inclusive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    /// First value.
    pub min: f64,
    /// Last value.
    pub max: f64,
    /// Number of values (≥ 1; one value is `min`).
    pub count: usize,
}

impl GridAxis {
    /// The values.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count)
            .map(|i| {
                if self.count == 1 {
                    self.min
                } else {
                    self.min + (self.max - self.min) * i as f64 / (self.count - 1) as f64
                }
            })
            .collect()
    }
}

/// Settings of a basin scan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinSettings {
    /// Initial inter-leg angle θ \[rad\] (columns).
    pub theta: GridAxis,
    /// Initial angular velocity ω \[rad/s\] (rows).
    pub omega: GridAxis,
    /// Step cap N per run.
    pub max_steps: usize,
    /// "Reached" tolerance on every section coordinate (default 1e-3 rad, rad/s: about
    /// 0.15 % of θ* and ω* of the model's gaits).
    pub tolerance: f64,
}

impl BasinSettings {
    /// The model walker's default scan: θ ∈ [0.1, 1.0] rad, ω ∈ [0, 3] rad/s, 100 × 100,
    /// N = 20, tolerance 1e-3.
    pub fn card_default() -> BasinSettings {
        BasinSettings {
            theta: GridAxis {
                min: 0.1,
                max: 1.0,
                count: 100,
            },
            omega: GridAxis {
                min: 0.0,
                max: 3.0,
                count: 100,
            },
            max_steps: 20,
            tolerance: 1e-3,
        }
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |field, reason: &str| {
            Err(AnalysisError::InvalidSetting {
                field,
                reason: reason.into(),
            })
        };
        for (name, a) in [("theta", self.theta), ("omega", self.omega)] {
            if a.count == 0 || !(a.min.is_finite() && a.max.is_finite()) {
                return bad(name, "needs count ≥ 1 and finite bounds");
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("tolerance", "must be finite and > 0");
        }
        Ok(())
    }
}

/// What a start led to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BasinOutcome {
    /// Reached the gait within the step cap.
    Converged,
    /// Walked the whole step cap without reaching the gait.
    Walked,
    /// Fell (model `Fall`).
    Fell,
    /// Another walking failure (`StanceLiftOff`, `NoLiftOff`, `Stalled`).
    OtherFailure,
    /// Numerical breakdown.
    Error,
}

impl BasinOutcome {
    /// Category index for a categorical heat map (the table in the module docs).
    pub fn category(self) -> usize {
        match self {
            BasinOutcome::Converged => 0,
            BasinOutcome::Walked => 1,
            BasinOutcome::Fell => 2,
            BasinOutcome::OtherFailure => 3,
            BasinOutcome::Error => 4,
        }
    }

    /// Legend labels in category order.
    pub const LABELS: [&'static str; 5] = [
        "reaches the gait",
        "walks N steps, not converged",
        "falls",
        "other failure",
        "numerical error",
    ];
}

/// One cell of the grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinCell {
    /// Initial θ \[rad\].
    pub theta: f64,
    /// Initial ω \[rad/s\].
    pub omega: f64,
    /// The outcome.
    pub outcome: BasinOutcome,
    /// Steps walked (successful heel strikes) before the run stopped.
    pub steps: usize,
    /// Heel strike at which the gait was reached.
    pub reached_at: Option<usize>,
    /// The walking failure, for `Fell` and `OtherFailure`.
    pub failure: Option<Failure>,
    /// The numerical reason, for `Error`.
    pub error: Option<String>,
}

/// Counts per outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct BasinCounts {
    /// [`BasinOutcome::Converged`].
    pub converged: usize,
    /// [`BasinOutcome::Walked`].
    pub walked: usize,
    /// [`BasinOutcome::Fell`].
    pub fell: usize,
    /// [`BasinOutcome::OtherFailure`].
    pub other_failure: usize,
    /// [`BasinOutcome::Error`].
    pub error: usize,
}

/// A basin scan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Basin {
    /// The settings.
    pub settings: BasinSettings,
    /// θ values (columns).
    pub thetas: Vec<f64>,
    /// ω values (rows).
    pub omegas: Vec<f64>,
    /// Cells row-major: `cells[j * thetas.len() + i]` starts from (θ_i, ω_j).
    pub cells: Vec<BasinCell>,
    /// Counts per outcome.
    pub counts: BasinCounts,
}

impl Basin {
    /// Category indices of the cells, in `cells` order (for `Heatmap::categorical`).
    pub fn categories(&self) -> Vec<usize> {
        self.cells.iter().map(|c| c.outcome.category()).collect()
    }
}

/// Runs one model-§5 start (θ, ω) and classifies it.
pub fn classify_start(
    map: &StrideMap,
    target: &FixedPoint,
    theta: f64,
    omega: f64,
    max_steps: usize,
    tolerance: f64,
) -> BasinCell {
    let mut cell = BasinCell {
        theta,
        omega,
        outcome: BasinOutcome::Walked,
        steps: 0,
        reached_at: None,
        failure: None,
        error: None,
    };
    let model = map.model();
    let mut run = match WalkProgress::from_initial(model, theta, omega) {
        Ok(r) => r,
        Err(e) => {
            cell.outcome = BasinOutcome::Error;
            cell.error = Some(e.reason_name().into());
            return cell;
        }
    };
    let reached = |state: &biped_dynamics::WalkerState| {
        section::encode(model, state).is_ok_and(|x| target.distance(&x) <= tolerance)
    };
    if reached(&run.state) {
        cell.outcome = BasinOutcome::Converged;
        cell.reached_at = Some(0);
        return cell;
    }
    let mut walker = map.walker();
    let mut act = map.actuation();
    for _ in 0..max_steps {
        match map.step_run(&mut walker, &mut run, act.as_mut()) {
            Ok(StepOutcome::HeelStrike(r)) => {
                cell.steps += 1;
                if reached(&r.state) {
                    cell.outcome = BasinOutcome::Converged;
                    cell.reached_at = Some(r.index);
                    return cell;
                }
            }
            Ok(StepOutcome::Failed(f)) => {
                cell.outcome = if f.failure == Failure::Fall {
                    BasinOutcome::Fell
                } else {
                    BasinOutcome::OtherFailure
                };
                cell.failure = Some(f.failure);
                return cell;
            }
            Err(e) => {
                cell.outcome = BasinOutcome::Error;
                cell.error = Some(e.reason_name());
                return cell;
            }
        }
    }
    cell
}

/// The basin of `target` under `map` (its model, torque law and simulator options; the
/// model's default options are the natural choice here, they are what the experiments
/// run) over the grid of `settings`.
pub fn basin(
    map: &StrideMap,
    target: &FixedPoint,
    settings: &BasinSettings,
) -> Result<Basin, AnalysisError> {
    settings.validate()?;
    let thetas = settings.theta.values();
    let omegas = settings.omega.values();
    let n_theta = thetas.len();
    let cells: Vec<BasinCell> = (0..n_theta * omegas.len())
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % n_theta, k / n_theta);
            classify_start(
                map,
                target,
                thetas[i],
                omegas[j],
                settings.max_steps,
                settings.tolerance,
            )
        })
        .collect();
    let mut counts = BasinCounts::default();
    for c in &cells {
        match c.outcome {
            BasinOutcome::Converged => counts.converged += 1,
            BasinOutcome::Walked => counts.walked += 1,
            BasinOutcome::Fell => counts.fell += 1,
            BasinOutcome::OtherFailure => counts.other_failure += 1,
            BasinOutcome::Error => counts.error += 1,
        }
    }
    Ok(Basin {
        settings: *settings,
        thetas,
        omegas,
        cells,
        counts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::card::closed_loop_fixed_point;
    use crate::map::Control;
    use biped_dynamics::{ModelParams, SimOptions, Variant};
    use qpdw_control::ControlVector;

    #[test]
    fn grid_axis_values_include_both_ends() {
        let a = GridAxis {
            min: 0.5,
            max: 1.5,
            count: 5,
        };
        assert_eq!(a.values(), vec![0.5, 0.75, 1.0, 1.25, 1.5]);
        let one = GridAxis { count: 1, ..a };
        assert_eq!(one.values(), vec![0.5]);
    }

    #[test]
    fn basin_is_identical_for_any_thread_count() {
        let model = ModelParams::default().check(Variant::KneeFree).unwrap();
        let tau = ControlVector::new(1.0, 0.2, 0.9, 0.5).unwrap();
        let gait = closed_loop_fixed_point(&model, tau).unwrap();
        let map = StrideMap::with_options(model, Control::Intermittent(tau), SimOptions::default())
            .unwrap();
        let s = BasinSettings {
            theta: GridAxis {
                min: 0.3,
                max: 0.8,
                count: 6,
            },
            omega: GridAxis {
                min: 0.6,
                max: 1.6,
                count: 6,
            },
            max_steps: 20,
            tolerance: 1e-3,
        };
        let par = basin(&map, &gait, &s).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let ser = pool.install(|| basin(&map, &gait, &s)).unwrap();
        assert_eq!(par, ser);
        assert!(par.counts.converged > 0, "{:?}", par.counts);
        assert!(
            BasinSettings {
                tolerance: 0.0,
                ..s
            }
            .validate()
            .is_err()
        );
    }
}
