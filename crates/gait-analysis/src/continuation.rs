//! Continuation and bifurcations (documented in the crate docs, section "Continuation and bifurcations").

use biped_dynamics::{ModelParams, SimOptions, StepOutcome, Variant, WalkProgress};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::fixed_point::{
    FixedPoint, Multiplier, NewtonSettings, Stability, find_fixed_point, real_eigenvector,
};
use crate::map::{Control, StrideMap};
use crate::section::{self, SectionState};

/// A physical parameter to continue in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// Slope ε \[rad\].
    Slope,
    /// Hip mass \[kg\].
    HipMass,
    /// Foot radius R \[m\].
    FootRadius,
    /// Gravity g \[m/s²\].
    Gravity,
}

impl Parameter {
    /// The model-§10 field name.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::Slope => "slope",
            Parameter::HipMass => "hip_mass",
            Parameter::FootRadius => "foot.radius",
            Parameter::Gravity => "gravity",
        }
    }

    /// `params` with this parameter set to `value`.
    pub fn apply(self, params: &ModelParams, value: f64) -> ModelParams {
        let mut p = *params;
        match self {
            Parameter::Slope => p.slope = value,
            Parameter::HipMass => p.hip_mass = value,
            Parameter::FootRadius => p.foot.radius = value,
            Parameter::Gravity => p.gravity = value,
        }
        p
    }

    /// The parameter's value in `params`.
    pub fn value(self, params: &ModelParams) -> f64 {
        match self {
            Parameter::Slope => params.slope,
            Parameter::HipMass => params.hip_mass,
            Parameter::FootRadius => params.foot.radius,
            Parameter::Gravity => params.gravity,
        }
    }
}

/// Settings of the continuation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinuationSettings {
    /// The parameter continued in.
    pub parameter: Parameter,
    /// First parameter value (where the initial guess is a good one).
    pub start: f64,
    /// Last parameter value (either side of `start`).
    pub end: f64,
    /// Step size |Δμ| (> 0).
    pub step: f64,
    /// Cap on points per branch.
    pub max_points: usize,
    /// Newton settings at every point.
    pub newton: NewtonSettings,
    /// Follow period doublings up to this period (1 = detect, but do not switch).
    pub max_period: usize,
    /// Parameter tolerance of the located bifurcation.
    pub locate_tolerance: f64,
    /// Offsets a along the critical eigenvector tried for the branch switch.
    pub switch_amplitudes: Vec<f64>,
    /// Where Newton fails (or a period-2k solution collapses onto period k), the step is
    /// halved down to this fraction of `step` before the branch is ended (default 1/16).
    pub min_step_fraction: f64,
}

impl ContinuationSettings {
    /// Continuation in the slope from `start` to `end` with step `step`, default numerics
    /// (periods up to 4).
    pub fn slope(start: f64, end: f64, step: f64) -> ContinuationSettings {
        ContinuationSettings {
            parameter: Parameter::Slope,
            start,
            end,
            step,
            max_points: 10_000,
            newton: NewtonSettings::default(),
            max_period: 4,
            locate_tolerance: 1e-7,
            switch_amplitudes: vec![1e-2, 3e-3, 3e-2, 1e-3],
            min_step_fraction: 1.0 / 16.0,
        }
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |field, reason: &str| {
            Err(AnalysisError::InvalidSetting {
                field,
                reason: reason.into(),
            })
        };
        if !(self.start.is_finite() && self.end.is_finite()) {
            return bad("start", "start and end must be finite");
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad("step", "must be finite and > 0");
        }
        if !(self.min_step_fraction > 0.0 && self.min_step_fraction <= 1.0) {
            return bad("min_step_fraction", "must be in (0, 1]");
        }
        if self.max_period == 0 {
            return bad("max_period", "must be ≥ 1");
        }
        if !(self.locate_tolerance.is_finite() && self.locate_tolerance > 0.0) {
            return bad("locate_tolerance", "must be finite and > 0");
        }
        self.newton.validate()
    }
}

/// One point of a branch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BranchPoint {
    /// Parameter value μ.
    pub parameter: f64,
    /// θ of every point of the period-k orbit \[rad\].
    pub theta: Vec<f64>,
    /// The orbit in section coordinates.
    pub orbit: Vec<[f64; 3]>,
    /// Multipliers (eigenvalues of DP^k).
    pub multipliers: Vec<Multiplier>,
    /// Largest |λ|.
    pub spectral_radius: f64,
    /// Verdict.
    pub stability: Stability,
    /// Step durations along the orbit \[s\].
    pub step_durations: Vec<f64>,
}

impl BranchPoint {
    fn from_fixed_point(parameter: f64, fp: &FixedPoint) -> BranchPoint {
        BranchPoint {
            parameter,
            theta: fp.theta.clone(),
            orbit: fp.orbit.clone(),
            multipliers: fp.multipliers.clone(),
            spectral_radius: fp.spectral_radius,
            stability: fp.stability,
            step_durations: fp.step_durations.clone(),
        }
    }
}

/// Why a branch ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchEnd {
    /// The parameter range was covered.
    RangeEnd,
    /// The point cap was reached.
    PointCap,
    /// Newton or the map failed at this parameter value (the reason's short name and
    /// message).
    Failed {
        /// Parameter value of the failed attempt.
        parameter: f64,
        /// Short machine-readable reason.
        reason: String,
        /// Message.
        message: String,
    },
}

/// A continued branch of period-k fixed points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// Period k.
    pub period: usize,
    /// Points in continuation order.
    pub points: Vec<BranchPoint>,
    /// Why it ended.
    pub end: BranchEnd,
}

/// A detected period doubling.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodDoubling {
    /// Located parameter value μ_PD.
    pub parameter: f64,
    /// Period of the branch that loses stability (the new branch has twice this).
    pub period: usize,
    /// θ of the orbit at μ_PD.
    pub theta: Vec<f64>,
    /// Whether a period-2k branch was found and continued.
    pub switched: bool,
}

/// Everything the continuation found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContinuationResult {
    /// The parameter.
    pub parameter: Parameter,
    /// Branches: the period-1 branch first, then those born at period doublings.
    pub branches: Vec<Branch>,
    /// The period doublings, in order of detection.
    pub period_doublings: Vec<PeriodDoubling>,
}

struct Problem<'a> {
    base: &'a ModelParams,
    variant: Variant,
    control: Control,
    options: SimOptions,
    settings: &'a ContinuationSettings,
}

impl Problem<'_> {
    fn map(&self, mu: f64) -> Result<StrideMap, AnalysisError> {
        let model = self
            .settings
            .parameter
            .apply(self.base, mu)
            .check(self.variant)?;
        StrideMap::with_options(model, self.control, self.options)
    }

    fn solve(
        &self,
        mu: f64,
        guess: &SectionState,
        period: usize,
    ) -> Result<FixedPoint, AnalysisError> {
        let map = self.map(mu)?;
        find_fixed_point(&map, guess, period, &self.settings.newton)
    }

    /// Rejects a period-k solution that is really of a lower period (the period-k/2 orbit
    /// is also a fixed point of P^k, and Newton may fall back onto it).
    fn check_period(&self, mu: f64, fp: FixedPoint) -> Result<FixedPoint, AnalysisError> {
        if fp.period == 1 {
            return Ok(fp);
        }
        let map = self.map(mu)?;
        let half = fp.period / 2;
        let img = map.image(&fp.x(), half)?;
        if (img - fp.x()).abs().max() > 100.0 * self.settings.newton.tolerance {
            Ok(fp)
        } else {
            Err(AnalysisError::NoConvergence {
                period: fp.period,
                iterations: fp.iterations,
                residual: fp.residual,
                x: fp.orbit[0],
                reason: format!("collapsed onto the period-{half} orbit"),
            })
        }
    }
}

/// The most negative real multiplier (real = exactly zero imaginary part in the real Schur
/// form).
fn min_real(m: &[Multiplier]) -> Option<f64> {
    m.iter()
        .filter(|l| l.im == 0.0)
        .map(|l| l.re)
        .min_by(|a, b| a.total_cmp(b))
}

/// Continues the period-1 fixed point from `guess` at `settings.start` (see the module
/// docs), with period doublings and branch switching.
pub fn continuation(
    base: &ModelParams,
    variant: Variant,
    control: Control,
    options: SimOptions,
    guess: &SectionState,
    settings: &ContinuationSettings,
) -> Result<ContinuationResult, AnalysisError> {
    settings.validate()?;
    options.validate()?;
    let problem = Problem {
        base,
        variant,
        control,
        options,
        settings,
    };
    let first = problem.solve(settings.start, guess, 1)?;
    let mut result = ContinuationResult {
        parameter: settings.parameter,
        branches: Vec::new(),
        period_doublings: Vec::new(),
    };
    follow(&problem, settings.start, first, &mut result);
    Ok(result)
}

fn follow(problem: &Problem<'_>, mu0: f64, first: FixedPoint, result: &mut ContinuationResult) {
    let s = problem.settings;
    let period = first.period;
    let dir = if s.end >= s.start { 1.0 } else { -1.0 };
    let mut points = vec![BranchPoint::from_fixed_point(mu0, &first)];
    let mut prev: Option<(f64, FixedPoint)> = None;
    let mut cur = (mu0, first);
    let mut step = s.step;
    let min_step = s.step * s.min_step_fraction;
    let mut pending_switches: Vec<(f64, FixedPoint, PeriodDoubling)> = Vec::new();
    let end = loop {
        if points.len() >= s.max_points {
            break BranchEnd::PointCap;
        }
        let remaining = (s.end - cur.0) * dir;
        if remaining <= 1e-12 * s.step.max(cur.0.abs()) {
            break BranchEnd::RangeEnd;
        }
        let mu = cur.0 + dir * step.min(remaining);
        let next = match next_point(problem, mu, &cur, prev.as_ref(), period) {
            Ok(fp) => fp,
            Err(e) => {
                if step * 0.5 >= min_step {
                    step *= 0.5;
                    continue;
                }
                break failed(mu, &e);
            }
        };
        pending_switches.extend(flip_between(problem, &cur, (mu, &next), period));
        points.push(BranchPoint::from_fixed_point(mu, &next));
        prev = Some(cur);
        cur = (mu, next);
        step = (step * 2.0).min(s.step);
    };
    result.branches.push(Branch {
        period,
        points,
        end,
    });
    for (mu, fp, mut pd) in pending_switches {
        let switched = if 2 * period <= s.max_period {
            switch_branch(problem, mu, &fp)
        } else {
            None
        };
        pd.switched = switched.is_some();
        result.period_doublings.push(pd);
        if let Some(fp2) = switched {
            follow(problem, mu, fp2, result);
        }
    }
}

/// The corrector at `mu` from the secant predictor through the previous two points (or
/// from the current point when there is no previous one, or when the predictor fails).
fn next_point(
    problem: &Problem<'_>,
    mu: f64,
    cur: &(f64, FixedPoint),
    prev: Option<&(f64, FixedPoint)>,
    period: usize,
) -> Result<FixedPoint, AnalysisError> {
    let x_cur = cur.1.x();
    let guess = match prev {
        Some((mu_p, fp_p)) => x_cur + (x_cur - fp_p.x()) * ((mu - cur.0) / (cur.0 - mu_p)),
        None => x_cur,
    };
    problem
        .solve(mu, &guess, period)
        .or_else(|e| {
            if prev.is_some() {
                problem.solve(mu, &x_cur, period)
            } else {
                Err(e)
            }
        })
        .and_then(|fp| problem.check_period(mu, fp))
}

/// A period doubling between the current point and the next one (the smallest real
/// multiplier crosses −1), located, with the point to switch branches from: the side
/// where the multiplier is beyond −1 (where the period-2k orbit of a supercritical
/// doubling exists).
fn flip_between(
    problem: &Problem<'_>,
    cur: &(f64, FixedPoint),
    (mu, next): (f64, &FixedPoint),
    period: usize,
) -> Option<(f64, FixedPoint, PeriodDoubling)> {
    let (a, b) = (min_real(&cur.1.multipliers)?, min_real(&next.multipliers)?);
    let crosses = (a + 1.0) * (b + 1.0) < 0.0;
    if !crosses {
        return None;
    }
    let (mu_pd, theta_pd) = locate(problem, (cur.0, &cur.1, a), (mu, next, b), period);
    let pd = PeriodDoubling {
        parameter: mu_pd,
        period,
        theta: theta_pd,
        switched: false,
    };
    let beyond = if b < -1.0 {
        (mu, next.clone())
    } else {
        cur.clone()
    };
    Some((beyond.0, beyond.1, pd))
}

fn failed(mu: f64, e: &AnalysisError) -> BranchEnd {
    BranchEnd::Failed {
        parameter: mu,
        reason: e.reason_name(),
        message: e.to_string(),
    }
}

/// Illinois regula falsi on λ_min(μ) + 1 between two bracketing branch points.
fn locate(
    problem: &Problem<'_>,
    a: (f64, &FixedPoint, f64),
    b: (f64, &FixedPoint, f64),
    period: usize,
) -> (f64, Vec<f64>) {
    // (μ, f used by the secant (Illinois-scaled), true f, fixed point)
    let mut lo = (a.0, a.2 + 1.0, a.2 + 1.0, a.1.clone());
    let mut hi = (b.0, b.2 + 1.0, b.2 + 1.0, b.1.clone());
    for _ in 0..60 {
        if (hi.0 - lo.0).abs() <= problem.settings.locate_tolerance {
            break;
        }
        let mu = hi.0 - hi.1 * (hi.0 - lo.0) / (hi.1 - lo.1);
        let w = (mu - lo.0) / (hi.0 - lo.0);
        let guess = lo.3.x() + (hi.3.x() - lo.3.x()) * w;
        let Ok(fp) = problem.solve(mu, &guess, period) else {
            break;
        };
        let Some(l) = min_real(&fp.multipliers) else {
            break;
        };
        let f = l + 1.0;
        if f * hi.2 < 0.0 {
            lo = hi;
        } else {
            // The same end is retained again: halve its weight (Illinois).
            lo.1 *= 0.5;
        }
        hi = (mu, f, f, fp);
        if f == 0.0 {
            break;
        }
    }
    let best = if lo.2.abs() < hi.2.abs() { lo } else { hi };
    (best.0, best.3.theta)
}

fn switch_branch(problem: &Problem<'_>, mu: f64, fp: &FixedPoint) -> Option<FixedPoint> {
    let s = problem.settings;
    let lambda = min_real(&fp.multipliers)?;
    let v = real_eigenvector(&fp.jacobian_matrix(), lambda);
    let map = problem.map(mu).ok()?;
    let x = fp.x();
    for &a in &s.switch_amplitudes {
        for sign in [1.0, -1.0] {
            let guess = x + v * (sign * a);
            let Ok(fp2) = find_fixed_point(&map, &guess, 2 * fp.period, &s.newton) else {
                continue;
            };
            // A genuine period-2k orbit: P^k moves its first point.
            let Ok(img) = map.image(&fp2.x(), fp.period) else {
                continue;
            };
            if (img - fp2.x()).abs().max() > 100.0 * s.newton.tolerance {
                return Some(fp2);
            }
        }
    }
    None
}

/// Settings of the brute-force bifurcation diagram.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BruteForceSettings {
    /// The parameter.
    pub parameter: Parameter,
    /// Parameter values (one column each).
    pub values: Vec<f64>,
    /// Steps simulated and discarded first (default 150).
    pub transient: usize,
    /// Steps whose θ_n are kept (default 50).
    pub keep: usize,
    /// Section state the first run starts from.
    pub start: [f64; 3],
    /// Sweep (default true): the values run in order, each from the last state of the
    /// previous one (from `start` again after a failure), which follows the attractor as
    /// the parameter moves, the classic way to draw this diagram. Without it every value
    /// starts from `start`, in parallel.
    pub sweep: bool,
}

impl BruteForceSettings {
    /// `count` evenly spaced values of `parameter` over [lo, hi], 150 + 50 steps, a sweep
    /// from `start`.
    pub fn linspace(
        parameter: Parameter,
        lo: f64,
        hi: f64,
        count: usize,
        start: [f64; 3],
    ) -> BruteForceSettings {
        let values = (0..count)
            .map(|i| {
                if count <= 1 {
                    lo
                } else {
                    lo + (hi - lo) * i as f64 / (count - 1) as f64
                }
            })
            .collect();
        BruteForceSettings {
            parameter,
            values,
            transient: 150,
            keep: 50,
            start,
            sweep: true,
        }
    }
}

/// One column of the brute-force diagram.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BruteForceColumn {
    /// Parameter value.
    pub parameter: f64,
    /// θ_n of the kept steps (fewer, or none, if the walker failed first) \[rad\].
    pub theta: Vec<f64>,
    /// Steps walked.
    pub steps: usize,
    /// `walked`, a failure name (`fall`, ...), or a numerical reason.
    pub outcome: String,
    /// Section state the column started from.
    pub start: [f64; 3],
}

/// The brute-force diagram (see the module docs and [`BruteForceSettings::sweep`]). The
/// columns come back in the order of `settings.values`; without `sweep` they run in
/// parallel, with identical results for any thread count.
pub fn brute_force(
    base: &ModelParams,
    variant: Variant,
    control: Control,
    options: SimOptions,
    settings: &BruteForceSettings,
) -> Result<Vec<BruteForceColumn>, AnalysisError> {
    options.validate()?;
    let start = SectionState::from(settings.start);
    let column = |mu: f64,
                  from: SectionState|
     -> Result<(BruteForceColumn, Option<SectionState>), AnalysisError> {
        let model = settings.parameter.apply(base, mu).check(variant)?;
        let map = StrideMap::with_options(model, control, options)?;
        let state = section::decode(map.model(), &from)?;
        let mut run = WalkProgress {
            state,
            step_index: 0,
            started_by_stumble: false,
        };
        let mut walker = map.walker();
        let mut act = map.actuation();
        let total = settings.transient + settings.keep;
        let mut theta = Vec::with_capacity(settings.keep);
        let mut outcome = "walked".to_string();
        let mut steps = 0;
        let mut last = None;
        for n in 0..total {
            match map.step_run(&mut walker, &mut run, act.as_mut()) {
                Ok(StepOutcome::HeelStrike(r)) => {
                    steps += 1;
                    if n >= settings.transient {
                        theta.push(r.theta);
                    }
                    last = section::encode(map.model(), &r.state).ok();
                }
                Ok(StepOutcome::Failed(f)) => {
                    outcome = f.failure.name().to_string();
                    last = None;
                    break;
                }
                Err(e) => {
                    outcome = e.reason_name();
                    last = None;
                    break;
                }
            }
        }
        let col = BruteForceColumn {
            parameter: mu,
            theta,
            steps,
            outcome,
            start: [from[0], from[1], from[2]],
        };
        Ok((col, last))
    };
    if settings.sweep {
        let mut from = start;
        let mut out = Vec::with_capacity(settings.values.len());
        for &mu in &settings.values {
            let (col, last) = column(mu, from)?;
            from = last.unwrap_or(start);
            out.push(col);
        }
        Ok(out)
    } else {
        settings
            .values
            .par_iter()
            .map(|&mu| column(mu, start).map(|c| c.0))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::references::goswami1998;

    #[test]
    fn brute_force_is_identical_serial_and_parallel() {
        let params = goswami1998::params(0.0525);
        let start = goswami1998::fixed_point(0.0525).unwrap().orbit[0];
        let mut s = BruteForceSettings::linspace(Parameter::Slope, 0.0525, 0.06, 6, start);
        s.sweep = false;
        s.transient = 20;
        s.keep = 5;
        let run = || {
            brute_force(
                &params,
                Variant::KneeLocked,
                Control::Passive,
                SimOptions::default(),
                &s,
            )
            .unwrap()
        };
        let par = run();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let ser = pool.install(run);
        assert_eq!(par.len(), 6);
        assert_eq!(par, ser);
        assert!(
            par.iter()
                .all(|c| c.outcome == "walked" && c.theta.len() == 5)
        );
    }

    #[test]
    fn parameters_apply_to_their_field() {
        let p = ModelParams::default();
        for (param, v) in [
            (Parameter::Slope, 0.05),
            (Parameter::HipMass, 3.0),
            (Parameter::FootRadius, 0.1),
            (Parameter::Gravity, 9.8),
        ] {
            assert_eq!(param.value(&param.apply(&p, v)), v);
        }
        assert_eq!(Parameter::FootRadius.name(), "foot.radius");
    }
}
