//! The model-based polish of a learned controller: Nelder–Mead on the spectral radius
//! among τ that walk the 50-step cap, inside the search box of τ; the objective counts
//! every walker step it simulates. [`crate::compute::baselines::most_stable`] runs the same
//! search from several starts.

use biped_dynamics::Model;
use qpdw_control::{ControlVector, WalkerEnvConfig};

use super::gait::{FirstStable, STABLE_RADIUS, walked_gait};
use super::{EVALUATION_CAP, steps_simulated};
use crate::ExperimentError;

/// The search box of τ = (HipAmp \[N·m\], HipDur \[s\], KneFlx \[N·m\], KneExt \[N·m\]).
pub const SEARCH_BOX: [[f64; 2]; 4] = [[0.0, 3.0], [0.0, 0.3], [0.0, 1.5], [0.0, 1.5]];

/// An initial Nelder–Mead simplex step of `fraction` of the [`SEARCH_BOX`] width per
/// component (the polish, the descent and the model-based searches).
pub fn box_step(fraction: f64) -> [f64; 4] {
    std::array::from_fn(|i| fraction * (SEARCH_BOX[i][1] - SEARCH_BOX[i][0]))
}

/// τ clamped into [`SEARCH_BOX`].
pub fn clamp_box(t: [f64; 4]) -> [f64; 4] {
    clamp_into(t, &SEARCH_BOX)
}

/// τ clamped into `bounds` (per component `[lower, upper]`).
pub fn clamp_into(mut t: [f64; 4], bounds: &[[f64; 2]; 4]) -> [f64; 4] {
    for (x, b) in t.iter_mut().zip(bounds) {
        *x = x.clamp(b[0], b[1]);
    }
    t
}

/// What the model-based search has simulated, and its first stable walker.
#[derive(Debug, Default)]
pub(crate) struct SearchCost {
    pub(crate) simulated: u64,
    pub(crate) evaluations: usize,
    pub(crate) first_stable: Option<FirstStable>,
}

/// Objective of [`most_stable`]: the spectral radius of the periodic gait (5 for a walk
/// that is not periodic) if τ walks the 50-step cap, else
/// 10 + the steps missing (so walking always wins); τ outside the box is clamped. Every
/// step it simulates (the walk and the gait search) is counted into `cost`.
pub(crate) fn radius_objective(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: [f64; 4],
    cost: &mut SearchCost,
) -> Result<f64, ExperimentError> {
    let tau = ControlVector::from_array(clamp_box(tau))?;
    cost.evaluations += 1;
    let counter = gait_analysis::StepCounter::new();
    let walked = walked_gait(model, env, tau, Some(&counter))?;
    cost.simulated += steps_simulated(&walked.summary) + counter.get();
    if walked.summary.steps_walked < EVALUATION_CAP {
        return Ok(10.0 + (EVALUATION_CAP - walked.summary.steps_walked) as f64);
    }
    // A walk that is not periodic has no gait: it counts as unstable.
    let rho = walked.spectral_radius().unwrap_or(5.0);
    if cost.first_stable.is_none() && rho <= STABLE_RADIUS {
        cost.first_stable = Some(FirstStable {
            simulated_steps: cost.simulated,
            episodes: cost.evaluations,
        });
    }
    Ok(rho)
}

/// Relative initial simplex size of [`polish`] (of the box width per component): a local
/// search around the learned controller, not a new global one.
pub const POLISH_STEP: f64 = 0.03;

/// The model-based polish of a learned controller: Nelder–Mead on the spectral radius
/// among τ that walk the 50-step cap (the objective of [`most_stable`](crate::compute::baselines::most_stable)), from `tau` with an initial
/// simplex of [`POLISH_STEP`] × the box width, `iterations` iterations. Returns `tau`
/// itself unless a walking τ of smaller radius was found (a `tau` that does not walk the
/// cap is returned unchanged: the polish does not do the learning).
pub fn polish(
    model: &Model,
    env: &WalkerEnvConfig,
    tau: [f64; 4],
    iterations: usize,
) -> Result<[f64; 4], ExperimentError> {
    let mut cost = SearchCost::default();
    let mut f = |x: [f64; 4]| radius_objective(model, env, x, &mut cost);
    let at_start = f(tau)?;
    if at_start >= 10.0 || clamp_box(tau) != tau {
        return Ok(tau);
    }
    let step = box_step(POLISH_STEP);
    let (x, v) = nelder_mead(&mut f, tau, step, iterations)?;
    Ok(if v < at_start { clamp_box(x) } else { tau })
}

/// Nelder–Mead minimisation of `f` from `start` (simplex: start and start + step_i e_i),
/// `iterations` iterations; the best vertex and its value.
pub(crate) fn nelder_mead(
    f: &mut dyn FnMut([f64; 4]) -> Result<f64, ExperimentError>,
    start: [f64; 4],
    step: [f64; 4],
    iterations: usize,
) -> Result<([f64; 4], f64), ExperimentError> {
    let mut simplex: Vec<([f64; 4], f64)> = Vec::with_capacity(5);
    simplex.push((start, f(start)?));
    for i in 0..4 {
        let mut x = start;
        x[i] += step[i];
        let v = f(x)?;
        simplex.push((x, v));
    }
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let c: [f64; 4] =
            std::array::from_fn(|i| simplex[..4].iter().map(|p| p.0[i]).sum::<f64>() / 4.0);
        let worst = simplex[4];
        let at = |t: f64| -> [f64; 4] { std::array::from_fn(|i| c[i] + t * (worst.0[i] - c[i])) };
        let xr = at(-1.0);
        let fr = f(xr)?;
        if fr < simplex[0].1 {
            let xe = at(-2.0);
            let fe = f(xe)?;
            simplex[4] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[3].1 {
            simplex[4] = (xr, fr);
        } else {
            let xc = at(0.5);
            let fc = f(xc)?;
            if fc < worst.1 {
                simplex[4] = (xc, fc);
            } else {
                let x0 = simplex[0].0;
                for p in simplex.iter_mut().skip(1) {
                    p.0 = std::array::from_fn(|i| x0[i] + 0.5 * (p.0[i] - x0[i]));
                    p.1 = f(p.0)?;
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    Ok(simplex[0])
}
