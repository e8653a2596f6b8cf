//! Gait analysis experiments (issue 5), on [`gait_analysis`]: limit cycles with their
//! Floquet multipliers, continuation in a parameter with the bifurcation diagram, and
//! basins of attraction. Each `run_*` function takes a settings struct (serde, with the
//! model walker's defaults) and returns its report (a serializable value); the files and
//! figures of a report are written by [`crate::render::figures::analysis`].

use biped_dynamics::{ModelParams, SimOptions, Variant};
use gait_analysis::analysis_options;
use gait_analysis::fixed_point_from_starts;
use gait_analysis::{ATTRACTOR_STEPS, AttractorGait, GuessSettings, attractor_gait};
use gait_analysis::{
    AnalysisError, Attractor, AttractorSettings, Basin, BasinSettings, ContinuationResult,
    ContinuationSettings, Control, FixedPoint, NewtonSettings, StrideMap, brute_force,
    continuation,
};
use gait_analysis::{BruteForceColumn, BruteForceSettings};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// The model's closed-loop reference control vector τ = (1.0, 0.2, 0.9, 0.5), which walks
/// stably at θ_n ≈ 0.66.
pub const REFERENCE_TAU: [f64; 4] = [1.0, 0.2, 0.9, 0.5];

/// Which gait to analyse: a model variant and a torque law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSpec {
    /// Legend and report label.
    pub label: String,
    /// Model variant.
    pub variant: Variant,
    /// Control vector τ of the intermittent controller on every step; `None` is passive.
    pub tau: Option<[f64; 4]>,
}

impl GaitSpec {
    /// The passive knee-locked walker (stage 1).
    pub fn card_passive() -> GaitSpec {
        GaitSpec {
            label: "passive, knee-locked (stage 1)".into(),
            variant: Variant::KneeLocked,
            tau: None,
        }
    }

    /// The knee-free walker under the intermittent controller with `tau`.
    pub fn card_closed_loop(label: impl Into<String>, tau: [f64; 4]) -> GaitSpec {
        GaitSpec {
            label: label.into(),
            variant: Variant::KneeFree,
            tau: Some(tau),
        }
    }

    /// The torque law.
    pub fn control(&self) -> Result<Control, ExperimentError> {
        match self.tau {
            None => Ok(Control::Passive),
            Some(t) => Ok(Control::intermittent(t)?),
        }
    }

    fn map(&self, params: &ModelParams, options: SimOptions) -> Result<StrideMap, ExperimentError> {
        let model = params.check(self.variant)?;
        Ok(StrideMap::with_options(model, self.control()?, options)?)
    }

    /// The gait a walk settles on ([`attractor_gait`]: the walk from the guess's first
    /// walking start classified over [`ATTRACTOR_STEPS`] steps; a periodic orbit of any
    /// period up to 16 solved exactly; for an aperiodic walk, the unstable orbit nearby)
    /// at `params`, with the analysis tolerances: what `qpdw limit-cycle`, `qpdw basin`
    /// and the report's limit cycles show for this gait. The outer error is an invalid
    /// gait (parameters, τ); the inner one says why no walk was found.
    pub fn gait(
        &self,
        params: &ModelParams,
        guess: &GuessSettings,
        newton: &NewtonSettings,
    ) -> Result<Result<AttractorGait, AnalysisError>, ExperimentError> {
        let map = self.map(params, analysis_options())?;
        Ok(attractor_gait(
            &map,
            guess,
            newton,
            &AttractorSettings::default(),
            ATTRACTOR_STEPS,
        ))
    }

    /// The periodic gait of [`GaitSpec::gait`], or why there is none: no walk
    /// ([`AnalysisError::NoGait`]), or a walk that settles on no periodic orbit (also
    /// `NoGait`, naming the attractor).
    pub fn periodic_gait(
        &self,
        params: &ModelParams,
        guess: &GuessSettings,
        newton: &NewtonSettings,
    ) -> Result<Result<FixedPoint, AnalysisError>, ExperimentError> {
        Ok(self.gait(params, guess, newton)?.and_then(periodic_only))
    }
}

/// The periodic gait of a walk, or [`AnalysisError::NoGait`] naming its attractor.
fn periodic_only(g: AttractorGait) -> Result<FixedPoint, AnalysisError> {
    let a = &g.attractor;
    g.gait.ok_or_else(|| AnalysisError::NoGait {
        reason: format!(
            "the walk settles on no periodic orbit: {}{}",
            a.kind.name(),
            a.lyapunov.map_or(String::new(), |l| format!(
                " (Lyapunov exponent {l:.3} per step)"
            ))
        ),
    })
}

/// Settings of [`run_limit_cycle`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitCycleSettings {
    /// The gaits (default: the passive knee-locked walker and the closed loop with
    /// [`REFERENCE_TAU`]).
    pub gaits: Vec<GaitSpec>,
    /// Starts and warm-up for the Newton guess.
    pub guess: GuessSettings,
    /// Newton settings.
    pub newton: NewtonSettings,
}

impl Default for LimitCycleSettings {
    fn default() -> Self {
        LimitCycleSettings {
            gaits: vec![
                GaitSpec::card_passive(),
                GaitSpec::card_closed_loop("closed loop, τ = (1.0, 0.2, 0.9, 0.5)", REFERENCE_TAU),
            ],
            guess: GuessSettings::default(),
            newton: NewtonSettings::default(),
        }
    }
}

/// One gait's result: what its walk settles on and the periodic orbit's fixed point, or
/// why there is none (e.g. the passive knee-free walker falls: no gait).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitResult {
    /// The gait.
    pub gait: GaitSpec,
    /// What the walk settled on (`None`: no walk).
    pub attractor: Option<Attractor>,
    /// The periodic gait's fixed point with multipliers (periodic walks only).
    pub fixed_point: Option<FixedPoint>,
    /// For a walk that is not periodic: the unstable orbit nearby.
    pub unstable_orbit: Option<FixedPoint>,
    /// The analysis error's message when there is no walk.
    pub error: Option<String>,
}

/// What [`run_limit_cycle`] computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitCycleReport {
    /// Physical parameters.
    pub params: ModelParams,
    /// Settings.
    pub settings: LimitCycleSettings,
    /// One result per gait, in settings order.
    pub gaits: Vec<GaitResult>,
}

/// The gait of every gait spec of `settings` ([`GaitSpec::gait`]), with multipliers (a
/// gait without a fixed point is reported with the reason, not an error).
pub fn run_limit_cycle(
    params: &ModelParams,
    settings: &LimitCycleSettings,
) -> Result<LimitCycleReport, ExperimentError> {
    let mut gaits = Vec::with_capacity(settings.gaits.len());
    for g in &settings.gaits {
        let result = match g.gait(params, &settings.guess, &settings.newton)? {
            Ok(a) => GaitResult {
                gait: g.clone(),
                attractor: Some(a.attractor),
                fixed_point: a.gait,
                unstable_orbit: a.unstable_orbit,
                error: None,
            },
            Err(e @ (AnalysisError::NoGait { .. } | AnalysisError::NoConvergence { .. })) => {
                GaitResult {
                    gait: g.clone(),
                    attractor: None,
                    fixed_point: None,
                    unstable_orbit: None,
                    error: Some(e.to_string()),
                }
            }
            Err(e) => return Err(e.into()),
        };
        gaits.push(result);
    }
    let report = LimitCycleReport {
        params: *params,
        settings: settings.clone(),
        gaits,
    };
    Ok(report)
}

/// Settings of [`run_continuation`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContinuationRunSettings {
    /// The gait continued.
    pub gait: GaitSpec,
    /// Continuation from the model's value upwards (its `start` is also where the initial
    /// fixed point is found).
    pub continuation: ContinuationSettings,
    /// Also continue from `start` down to this value.
    pub lower: Option<f64>,
    /// Brute-force columns over the whole range (0 for none).
    pub brute_force_count: usize,
    /// Brute force: steps discarded.
    pub transient: usize,
    /// Brute force: steps kept.
    pub keep: usize,
    /// Starts and warm-up for the initial fixed point.
    pub guess: GuessSettings,
}

impl Default for ContinuationRunSettings {
    /// The passive knee-locked model walker in the slope: 0.03 → 0.08 and 0.03 → 0.005 in
    /// steps of 0.001 rad (periods up to 4), and 150 brute-force columns (150 + 50 steps).
    fn default() -> Self {
        ContinuationRunSettings {
            gait: GaitSpec::card_passive(),
            continuation: ContinuationSettings::slope(0.03, 0.08, 0.001),
            lower: Some(0.005),
            brute_force_count: 150,
            transient: 150,
            keep: 50,
            guess: GuessSettings::default(),
        }
    }
}

/// What [`run_continuation`] computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContinuationReport {
    /// Physical parameters (the continued one at its `start` value).
    pub params: ModelParams,
    /// Settings.
    pub settings: ContinuationRunSettings,
    /// The fixed point the continuation starts from.
    pub start: FixedPoint,
    /// From `start` to `end`.
    pub up: ContinuationResult,
    /// From `start` to `lower`, if asked.
    pub down: Option<ContinuationResult>,
    /// Brute-force columns in increasing parameter order (two sweeps from the start's
    /// fixed point, upwards and downwards).
    pub brute_force: Vec<BruteForceColumn>,
}

/// Continuation of the gait in a parameter with period doublings, and the brute-force
/// cross-check.
pub fn run_continuation(
    params: &ModelParams,
    settings: &ContinuationRunSettings,
) -> Result<ContinuationReport, ExperimentError> {
    let c = &settings.continuation;
    let base = c.parameter.apply(params, c.start);
    let control = settings.gait.control()?;
    let map = settings.gait.map(&base, analysis_options())?;
    let start = fixed_point_from_starts(&map, &settings.guess, &c.newton)?;
    let variant = settings.gait.variant;
    let up = continuation(&base, variant, control, analysis_options(), &start.x(), c)?;
    let down = match settings.lower {
        Some(lo) => Some(continuation(
            &base,
            variant,
            control,
            analysis_options(),
            &start.x(),
            &ContinuationSettings {
                end: lo,
                ..c.clone()
            },
        )?),
        None => None,
    };
    let mut brute = Vec::new();
    if settings.brute_force_count > 0 {
        let lo = settings.lower.unwrap_or(c.start).min(c.start);
        let hi = c.end.max(c.start);
        let n = settings.brute_force_count;
        let values: Vec<f64> = (0..n)
            .map(|i| {
                if n == 1 {
                    lo
                } else {
                    lo + (hi - lo) * i as f64 / (n - 1) as f64
                }
            })
            .collect();
        let (below, above): (Vec<f64>, Vec<f64>) = values.iter().partition(|&&v| v < c.start);
        let sweep = |vals: Vec<f64>| -> Result<Vec<BruteForceColumn>, ExperimentError> {
            if vals.is_empty() {
                return Ok(Vec::new());
            }
            let bf = BruteForceSettings {
                parameter: c.parameter,
                values: vals,
                transient: settings.transient,
                keep: settings.keep,
                start: start.orbit[0],
                sweep: true,
            };
            Ok(brute_force(
                &base,
                variant,
                control,
                SimOptions::default(),
                &bf,
            )?)
        };
        let mut down_cols = sweep(below.into_iter().rev().collect())?;
        down_cols.reverse();
        brute = down_cols;
        brute.extend(sweep(above)?);
    }
    let report = ContinuationReport {
        params: base,
        settings: settings.clone(),
        start,
        up,
        down,
        brute_force: brute,
    };
    Ok(report)
}

/// Settings of [`run_basin`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BasinRunSettings {
    /// The gait whose basin is scanned.
    pub gait: GaitSpec,
    /// Grid, step cap and "reached" tolerance.
    pub grid: BasinSettings,
    /// Starts and warm-up for the target fixed point.
    pub guess: GuessSettings,
    /// Newton settings for the target fixed point.
    pub newton: NewtonSettings,
}

impl Default for BasinRunSettings {
    /// The closed-loop model walker with [`REFERENCE_TAU`] on the 100 × 100 grid of
    /// [`BasinSettings::card_default`] (θ ∈ [0.1, 1], ω ∈ [0, 3], N = 20, 1e-3).
    fn default() -> Self {
        BasinRunSettings {
            gait: GaitSpec::card_closed_loop(
                "closed loop, τ = (1.0, 0.2, 0.9, 0.5)",
                REFERENCE_TAU,
            ),
            grid: BasinSettings::card_default(),
            guess: GuessSettings::default(),
            newton: NewtonSettings::default(),
        }
    }
}

/// What [`run_basin`] computed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinReport {
    /// Physical parameters.
    pub params: ModelParams,
    /// Settings.
    pub settings: BasinRunSettings,
    /// The target gait ([`GaitSpec::periodic_gait`]: the periodic orbit the walk settles
    /// on, any period up to 16).
    pub fixed_point: FixedPoint,
    /// The scan.
    pub basin: Basin,
}

/// The basin of the gait of `settings` over model-§5 starts (θ, ω): the periodic gait
/// ([`GaitSpec::periodic_gait`]; a start reaches a period-p gait at any point of its
/// orbit) with the analysis tolerances, the scan with the model's default simulator
/// options (what the experiments run). A walk that settles on no periodic orbit has no
/// basin: [`AnalysisError::NoGait`] naming its attractor.
pub fn run_basin(
    params: &ModelParams,
    settings: &BasinRunSettings,
) -> Result<BasinReport, ExperimentError> {
    let fixed_point = settings
        .gait
        .periodic_gait(params, &settings.guess, &settings.newton)??;
    let scan_map = settings.gait.map(params, SimOptions::default())?;
    let basin = gait_analysis::basin(&scan_map, &fixed_point, &settings.grid)?;
    let report = BasinReport {
        params: *params,
        settings: settings.clone(),
        fixed_point,
        basin,
    };
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infra::io;
    use crate::render::figures::Outputs;
    use crate::render::figures::analysis::{write_basin, write_continuation, write_limit_cycle};
    use gait_analysis::GridAxis;

    fn scratch(name: &str) -> Outputs {
        let dir = std::env::temp_dir().join(format!("qpdw-analysis-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Outputs::under(&dir)
    }

    #[test]
    fn analysis_errors_stay_typed_through_the_question_mark() {
        // The passive knee-free walker has no gait: the analysis's own failure, typed.
        let s = BasinRunSettings {
            gait: GaitSpec::card_closed_loop("passive knee-free", [0.0; 4]),
            ..BasinRunSettings::default()
        };
        let e = run_basin(&ModelParams::default(), &s).unwrap_err();
        assert!(
            matches!(e, ExperimentError::Analysis(AnalysisError::NoGait { .. })),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("no initial guess: "), "{e}");
        // An invalid grid is an invalid setting that names its field.
        let mut s = BasinRunSettings::default();
        s.grid.tolerance = 0.0;
        let e = run_basin(&ModelParams::default(), &s).unwrap_err();
        assert!(
            matches!(
                e,
                ExperimentError::Config {
                    field: "tolerance",
                    ..
                }
            ),
            "{e:?}"
        );
        // An invalid τ is the controller's error, as everywhere else.
        let gait = GaitSpec::card_closed_loop("bad", [f64::NAN, 0.2, 0.9, 0.5]);
        assert!(matches!(gait.control(), Err(ExperimentError::Control(_))));
    }

    #[test]
    fn limit_cycle_writes_json_csv_and_svg() {
        let out = scratch("lc");
        let mut s = LimitCycleSettings::default();
        s.gaits
            .push(GaitSpec::card_closed_loop("passive knee-free", [0.0; 4]));
        let r = run_limit_cycle(&ModelParams::default(), &s).unwrap();
        write_limit_cycle(&r, &out).unwrap();
        assert_eq!(r.gaits.len(), 3);
        assert!(r.gaits[0].fixed_point.is_some() && r.gaits[1].fixed_point.is_some());
        // The passive knee-free walker falls: no gait, reported, not an error.
        assert!(r.gaits[2].fixed_point.is_none() && r.gaits[2].error.is_some());
        let back: LimitCycleReport = io::read_json(out.data.join("limit_cycle.json")).unwrap();
        assert_eq!(back, r);
        let svg = io::read_text(out.figures.join("multipliers.svg")).unwrap();
        assert!(svg.contains("unit circle"));
        assert!(out.data.join("limit_cycle_multipliers.csv").exists());
        let _ = std::fs::remove_dir_all(out.data.parent().unwrap());
    }

    #[test]
    fn continuation_and_basin_write_their_outputs() {
        let out = scratch("cb");
        let s = ContinuationRunSettings {
            continuation: ContinuationSettings::slope(0.03, 0.056, 0.0026),
            lower: Some(0.026),
            brute_force_count: 5,
            transient: 20,
            keep: 10,
            ..ContinuationRunSettings::default()
        };
        let r = run_continuation(&ModelParams::default(), &s).unwrap();
        write_continuation(&r, &out).unwrap();
        // The model walker's first period doubling lies at 0.0533 rad.
        assert_eq!(r.up.period_doublings.len(), 1);
        assert!((r.up.period_doublings[0].parameter - 0.0533).abs() < 5e-4);
        assert_eq!(r.brute_force.len(), 5);
        assert!(
            r.brute_force
                .windows(2)
                .all(|w| w[0].parameter < w[1].parameter)
        );
        assert!(
            io::read_text(out.figures.join("bifurcation.svg"))
                .unwrap()
                .contains("period 2")
        );
        let b = BasinRunSettings {
            gait: GaitSpec::card_passive(),
            grid: BasinSettings {
                theta: GridAxis {
                    min: 0.4,
                    max: 0.7,
                    count: 4,
                },
                omega: GridAxis {
                    min: 0.9,
                    max: 1.3,
                    count: 3,
                },
                max_steps: 20,
                tolerance: 1e-3,
            },
            ..BasinRunSettings::default()
        };
        let r = run_basin(&ModelParams::default(), &b).unwrap();
        write_basin(&r, &out).unwrap();
        assert_eq!(r.basin.cells.len(), 12);
        assert!(
            io::read_text(out.figures.join("basin.svg"))
                .unwrap()
                .contains("falls")
        );
        assert!(out.figures.join("basin_steps.svg").exists());
        let _ = std::fs::remove_dir_all(out.data.parent().unwrap());
    }
}
