//! The Python binding's own input bounds (docs/reliability.md, "The Python binding"):
//! sizes of a vector environment, trajectory samples of `qpdw.simulate`, the action
//! box `tau_high` and the initial-state noise `init_noise`. Everything else the binding
//! accepts is bounded as the command line bounds it ([`qpdw_experiments::limits`]);
//! a value out of range is the same [`LimitError`], naming the argument.

use qpdw_experiments::limits::{
    LimitError, MAX_ABS_OMEGA, MAX_PULSE_DURATION, MAX_SIM_STEPS, MAX_STEP_DURATION, MAX_TORQUE,
    count, out_of_range, real,
};

/// Most environments of one `qpdw.KneeWalkerVectorEnv`. Measured (python/,
/// `ru_maxrss`, docs/reliability.md "The Python binding"): about 2 kB each once built
/// and 80 kB each after the first reset whatever `max_steps` is (the walker's
/// integrator keeps a 76 kB event-loop scratch: guard samples on the grazing grid,
/// stage samples), plus ~110 bytes per step an episode holds; a vector step of 10 000
/// took 8 s on the shared two-core machine. So 4000 environments hold ~320 MB after a
/// reset, and at most ~90 MB of step history ([`MAX_VECTOR_ENV_STEPS`]).
pub const MAX_VECTOR_ENVS: usize = 4_000;
/// Most steps the episodes of one vector environment can hold at once (num_envs ×
/// max_steps): ~90 MB of step history at ~110 bytes a step.
pub const MAX_VECTOR_ENV_STEPS: usize = 800_000;
/// Most trajectory samples of one `qpdw.simulate` run, counted for the longest walk its
/// step cap allows (every step ends by the simulator's stall time, 3 s): 200 bytes
/// each in Rust and again in the NumPy arrays returned, so at most ~200 MB (the same
/// budget as an animation's frames, [`qpdw_experiments::limits::MAX_ANIMATION_FRAMES`]).
pub const MAX_TRAJECTORY_SAMPLES: usize = 500_000;

/// A vector environment of `num_envs` environments with episodes of at most
/// `max_steps` steps: 1 ≤ num_envs ≤ [`MAX_VECTOR_ENVS`], 1 ≤ max_steps ≤
/// [`MAX_SIM_STEPS`], num_envs × max_steps ≤ [`MAX_VECTOR_ENV_STEPS`].
pub fn vector_env(num_envs: usize, max_steps: usize) -> Result<(), LimitError> {
    count("num_envs", num_envs, 1, MAX_VECTOR_ENVS)?;
    count("max_steps", max_steps, 1, MAX_SIM_STEPS)?;
    if num_envs * max_steps > MAX_VECTOR_ENV_STEPS {
        return Err(out_of_range(
            "num_envs",
            num_envs,
            format!(
                "num_envs × max_steps ≤ {MAX_VECTOR_ENV_STEPS} (here max_steps = {max_steps}: num_envs ≤ {})",
                MAX_VECTOR_ENV_STEPS / max_steps
            ),
        ));
    }
    Ok(())
}

/// The trajectory sampling interval `interval` \[s\] of a walk of at most `max_steps`
/// steps: finite, > 0, and at most [`MAX_TRAJECTORY_SAMPLES`] samples over the longest
/// walk that cap allows (`max_steps` × [`MAX_STEP_DURATION`]).
pub fn trajectory_interval(interval: f64, max_steps: usize) -> Result<(), LimitError> {
    let longest = max_steps.max(1) as f64 * MAX_STEP_DURATION;
    let min = longest / MAX_TRAJECTORY_SAMPLES as f64;
    if !(interval.is_finite() && interval >= min) {
        return Err(out_of_range(
            "trajectory",
            real(interval),
            format!(
                "a sampling interval ≥ {} s for max_steps = {max_steps} (at most {MAX_TRAJECTORY_SAMPLES} samples over {} s, the longest walk of {max_steps} steps)",
                real(min),
                real(longest)
            ),
        ));
    }
    Ok(())
}

/// The upper bounds of an action space (`tau_high` of the Python environments): four
/// finite numbers > 0, torques ≤ [`MAX_TORQUE`], the pulse ≤ [`MAX_PULSE_DURATION`].
pub fn tau_high(v: &[f64]) -> Result<[f64; 4], LimitError> {
    let a: [f64; 4] = v.try_into().map_err(|_| {
        out_of_range(
            "tau_high",
            format!("{} numbers", v.len()),
            "4 numbers (hip_amplitude, hip_duration, knee_flex, knee_extend)",
        )
    })?;
    const FIELDS: [(&str, f64, &str); 4] = [
        ("tau_high.hip_amplitude", MAX_TORQUE, "N·m"),
        ("tau_high.hip_duration", MAX_PULSE_DURATION, "s"),
        ("tau_high.knee_flex", MAX_TORQUE, "N·m"),
        ("tau_high.knee_extend", MAX_TORQUE, "N·m"),
    ];
    for (&x, (field, max, unit)) in a.iter().zip(FIELDS) {
        if !(x.is_finite() && x > 0.0 && x <= max) {
            return Err(out_of_range(
                field,
                real(x),
                format!("0 < {field} ≤ {max} {unit}"),
            ));
        }
    }
    Ok(a)
}

/// The half-widths (θ \[rad\], ω \[rad/s\]) of the Python environments' uniform
/// initial-state noise `init_noise`: finite, ≥ 0, θ's below π, ω's ≤ [`MAX_ABS_OMEGA`].
/// (Each noisy start is checked again by [`qpdw_experiments::limits::initial_condition`].)
pub fn init_noise(theta: f64, omega: f64) -> Result<(), LimitError> {
    if !(theta.is_finite() && (0.0..std::f64::consts::PI).contains(&theta)) {
        return Err(out_of_range(
            "init_noise.theta",
            real(theta),
            "0 ≤ init_noise.theta < π rad",
        ));
    }
    if !(omega.is_finite() && (0.0..=MAX_ABS_OMEGA).contains(&omega)) {
        return Err(out_of_range(
            "init_noise.omega",
            real(omega),
            format!("0 ≤ init_noise.omega ≤ {MAX_ABS_OMEGA} rad/s"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_envs_are_bounded_in_size_and_held_steps() {
        assert!(vector_env(1, 1).is_ok());
        assert!(vector_env(MAX_VECTOR_ENVS, 200).is_ok());
        for (n, steps) in [
            (0, 20),
            (MAX_VECTOR_ENVS + 1, 1),
            (1, MAX_SIM_STEPS + 1),
            (MAX_VECTOR_ENVS, 201),
            (usize::MAX, usize::MAX),
        ] {
            let e = vector_env(n, steps).unwrap_err().to_string();
            assert!(e.contains("num_envs") || e.contains("max_steps"), "{e}");
        }
        let e = vector_env(4_000, 201).unwrap_err().to_string();
        assert!(e.contains("num_envs ≤ 3980"), "{e}");
    }

    #[test]
    fn trajectories_are_bounded_in_samples() {
        let stall = biped_dynamics::SimOptions::default().stall_time;
        for max_steps in [1, 50, MAX_SIM_STEPS] {
            let least = max_steps as f64 * stall / MAX_TRAJECTORY_SAMPLES as f64;
            assert!(trajectory_interval(least, max_steps).is_ok());
            assert!(trajectory_interval(least * 0.999, max_steps).is_err());
        }
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300] {
            let e = trajectory_interval(bad, 50).unwrap_err().to_string();
            assert!(
                e.contains("`trajectory`") && e.contains("max_steps = 50"),
                "{e}"
            );
        }
        // The walk of the trajectory test in run.rs (5 steps, every 0.05 s) is allowed.
        assert!(trajectory_interval(0.05, 5).is_ok());
    }

    #[test]
    fn tau_high_and_noise_are_bounded() {
        assert_eq!(
            tau_high(&crate::core::TAU_HIGH).unwrap(),
            crate::core::TAU_HIGH
        );
        assert!(tau_high(&[100.0, 10.0, 100.0, 100.0]).is_ok());
        for (v, name) in [
            ([0.0, 1.0, 1.0, 1.0], "tau_high.hip_amplitude"),
            ([1.0, 10.5, 1.0, 1.0], "tau_high.hip_duration"),
            ([1.0, 1.0, 1e300, 1.0], "tau_high.knee_flex"),
            ([1.0, 1.0, 1.0, f64::NAN], "tau_high.knee_extend"),
        ] {
            let e = tau_high(&v).unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        assert!(tau_high(&[1.0; 3]).is_err());
        assert!(init_noise(0.0, 0.0).is_ok());
        assert!(init_noise(3.0, 100.0).is_ok());
        assert!(init_noise(std::f64::consts::PI, 0.0).is_err());
        assert!(init_noise(0.0, 100.5).is_err());
        assert!(init_noise(-0.1, 0.0).is_err());
        assert!(init_noise(0.0, f64::NAN).is_err());
    }
}
