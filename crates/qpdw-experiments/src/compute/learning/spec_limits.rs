//! Every option of a [`LearnerSpec`] checked before any episode (docs/reliability.md,
//! "The Python binding"): pg-rl's own checks of the learner, selection and trust region,
//! the evaluation's, and the bounds on the work and the torques a spec can ask for,
//! those of the command line's `--tau` ([`limits::MAX_TORQUE`],
//! [`limits::MAX_PULSE_DURATION`]). A spec that passes trains without a configuration
//! error; one that does not is refused naming its field (`learner.alpha_p`,
//! `trust_region.sigma[1]`) as the options set it.
//!
//! The bounds beyond pg-rl's own:
//!
//! * τ: every finite bound of an action or of τ̄, τ̄₀ and σ within the `--tau` range of
//!   its component (torques ≤ 100 N·m, the pulse ≤ 10 s) and every lower bound ≥ 0 (a
//!   τ is never negative, so the policy must not draw one). An upper bound may be +∞,
//!   the paper's `[0, ∞)` that every preset keeps; what the policy then reaches is
//!   bounded by the rates below.
//! * Rates: α_p ≤ [`MAX_ALPHA_P`], each `lr_scale` ≤ [`MAX_LR_SCALE`], |V₀| ≤
//!   [`MAX_CRITIC_VALUE`] (the presets use α_p ≤ 0.3, `lr_scale` ≤ 3, V₀ = 0).
//! * Work: `learner.policy.max_redraws` ≤ [`limits::MAX_POLICY_REDRAWS`],
//!   `evaluation.polish_iterations`, `evaluation.stability_descent` and
//!   `evaluation.energy.descent_iterations` ≤
//!   [`limits::MAX_POLISH_ITERATIONS`] (a descent runs from every new walking best).
//! * The critic reads the walker's state, [`WALKER_STATE_COMPONENTS`] numbers: an axis
//!   on another component is refused (it would fail at the first step).

use super::presets::LearnerSpec;
use crate::ExperimentError;
use crate::infra::limits;

/// Largest policy learning rate α_p of a learner option (the presets use 0.01 … 0.3).
pub const MAX_ALPHA_P: f64 = 10.0;
/// Largest per-component multiplier `lr_scale` of α_p (the presets use 0.3 … 3).
pub const MAX_LR_SCALE: f64 = 100.0;
/// Largest |initial value| of the critic's cells (the presets use 0; a return is a few
/// radians of step angle).
pub const MAX_CRITIC_VALUE: f64 = 1e6;
/// The components of the state the walker's environment gives the critic: θ and ω at
/// heel strike ([`qpdw_control::WalkerEnv`]'s `State`, `[f64; 2]`).
pub const WALKER_STATE_COMPONENTS: usize = 2;

/// The largest value of each τ component (`--tau`'s range): torques, pulse, torques.
const TAU_MAX: [(f64, &str); 4] = [
    (limits::MAX_TORQUE, "N·m"),
    (limits::MAX_PULSE_DURATION, "s"),
    (limits::MAX_TORQUE, "N·m"),
    (limits::MAX_TORQUE, "N·m"),
];

/// An option of a learner spec out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid learner option `{field}` = {value}: allowed {allowed}")]
pub struct SpecError {
    /// The option's path in the spec's serde form (`learner.policy.sigma[0]`).
    pub field: String,
    /// The value, as text.
    pub value: String,
    /// The allowed range, in words.
    pub allowed: String,
}

fn bad(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> SpecError {
    SpecError {
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// pg-rl's error as the option it names, under `prefix` (`learner.`; the selection's
/// and trust region's fields already start with their group).
fn from_config(prefix: &str, e: pg_rl::ConfigError) -> SpecError {
    use pg_rl::ConfigError as C;
    let field = format!("{prefix}{}", e.field());
    match e {
        C::OutOfRange {
            value, expected, ..
        } => bad(field, format!("{value:?}"), expected),
        C::Unordered {
            lower,
            upper,
            expected,
            ..
        } => bad(
            field,
            format!("[{lower:?}, {upper:?}]"),
            format!("a lower bound {expected} the upper bound"),
        ),
        C::BadCount {
            value, expected, ..
        } => bad(field, value, expected),
        other => bad(field, "", other.to_string()),
    }
}

impl LearnerSpec {
    /// Checks every option (see the [module docs](self)); the first one out of range
    /// is named.
    ///
    /// # Errors
    /// [`SpecError`] naming the option, its value and the allowed range.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.learner
            .clone()
            .check()
            .map_err(|e| from_config("learner.", e))?;
        self.validate_rates()?;
        self.validate_policy()?;
        self.validate_critic()?;
        self.validate_steering()
    }
}

impl<C> LearnerSpec<C> {
    /// Checks what every learner's spec holds beside its learner's configuration: κ, λ,
    /// the selection, the trust region (its σ within the `--tau` range) and the
    /// evaluation (a learner's own configuration is checked by the learner, or for the
    /// actor-critic by [`validate`](LearnerSpec::validate)).
    ///
    /// # Errors
    /// [`SpecError`] naming the option, its value and the allowed range.
    pub fn validate_steering(&self) -> Result<(), SpecError> {
        if !(self.regularity.is_finite() && self.regularity >= 0.0) {
            return Err(bad(
                "regularity",
                format!("{:?}", self.regularity),
                "a finite κ ≥ 0",
            ));
        }
        if !(self.energy_cost.is_finite() && self.energy_cost >= 0.0) {
            return Err(bad(
                "energy_cost",
                format!("{:?}", self.energy_cost),
                "a finite λ ≥ 0",
            ));
        }
        if let Some(sel) = &self.selection {
            sel.validate().map_err(|e| from_config("", e))?;
        }
        if let Some(tr) = &self.trust_region {
            tr.validate().map_err(|e| from_config("", e))?;
            within_tau("trust_region.sigma", &tr.sigma)?;
        }
        self.evaluation.validate().map_err(|e| match e {
            ExperimentError::Config { field, reason } => bad(field, "", reason),
            other => bad("evaluation", "", other.to_string()),
        })?;
        let polish = self.evaluation.polish_iterations;
        if polish > limits::MAX_POLISH_ITERATIONS {
            return Err(bad(
                "evaluation.polish_iterations",
                polish,
                format!(
                    "0 ≤ evaluation.polish_iterations ≤ {}",
                    limits::MAX_POLISH_ITERATIONS
                ),
            ));
        }
        let stability = self.evaluation.stability_descent;
        if stability > limits::MAX_POLISH_ITERATIONS {
            return Err(bad(
                "evaluation.stability_descent",
                stability,
                format!(
                    "0 ≤ evaluation.stability_descent ≤ {}",
                    limits::MAX_POLISH_ITERATIONS
                ),
            ));
        }
        let descent = self.evaluation.energy.map_or(0, |e| e.descent_iterations);
        if descent > limits::MAX_POLISH_ITERATIONS {
            return Err(bad(
                "evaluation.energy.descent_iterations",
                descent,
                format!(
                    "0 ≤ evaluation.energy.descent_iterations ≤ {}",
                    limits::MAX_POLISH_ITERATIONS
                ),
            ));
        }
        Ok(())
    }
}

impl LearnerSpec {
    fn validate_rates(&self) -> Result<(), SpecError> {
        let ap = self.learner.alpha_p;
        if ap > MAX_ALPHA_P {
            return Err(bad(
                "learner.alpha_p",
                format!("{ap:?}"),
                format!("0 < learner.alpha_p ≤ {MAX_ALPHA_P}"),
            ));
        }
        for (i, &k) in self.learner.lr_scale.iter().enumerate() {
            if k > MAX_LR_SCALE {
                return Err(bad(
                    format!("learner.lr_scale[{i}]"),
                    format!("{k:?}"),
                    format!("0 ≤ learner.lr_scale[{i}] ≤ {MAX_LR_SCALE}"),
                ));
            }
        }
        Ok(())
    }

    fn validate_policy(&self) -> Result<(), SpecError> {
        let p = &self.learner.policy;
        within_tau("learner.policy.sigma", &p.sigma)?;
        within_tau("learner.policy.initial_mean", &p.initial_mean)?;
        for (group, bounds) in [
            ("learner.policy.action_bounds", &p.action_bounds),
            ("learner.policy.mean_bounds", &p.mean_bounds),
        ] {
            for (i, (b, (max, unit))) in bounds.iter().zip(TAU_MAX).enumerate() {
                let lower_ok = b.lower.is_finite() && (0.0..=max).contains(&b.lower);
                if !lower_ok {
                    return Err(bad(
                        format!("{group}[{i}].lower"),
                        format!("{:?}", b.lower),
                        format!("0 ≤ lower ≤ {max} {unit} (a τ is never negative)"),
                    ));
                }
                if b.upper.is_nan() || (b.upper > max && b.upper != f64::INFINITY) {
                    return Err(bad(
                        format!("{group}[{i}].upper"),
                        format!("{:?}", b.upper),
                        format!("upper ≤ {max} {unit} (the walker's τ range), or inf"),
                    ));
                }
            }
        }
        let redraws = p.max_redraws;
        if u64::from(redraws) > limits::MAX_POLICY_REDRAWS {
            return Err(bad(
                "learner.policy.max_redraws",
                redraws,
                format!(
                    "1 ≤ learner.policy.max_redraws ≤ {}",
                    limits::MAX_POLICY_REDRAWS
                ),
            ));
        }
        Ok(())
    }

    fn validate_critic(&self) -> Result<(), SpecError> {
        let critic = &self.learner.critic;
        for (k, axis) in critic.discretizer.axes().iter().enumerate() {
            if axis.component() >= WALKER_STATE_COMPONENTS {
                return Err(bad(
                    format!("learner.critic.discretizer.axes[{k}].component"),
                    axis.component(),
                    format!(
                        "a component of the walker's state (θ, ω): 0 … {}",
                        WALKER_STATE_COMPONENTS - 1
                    ),
                ));
            }
        }
        let v = critic.initial_value;
        if v.abs() > MAX_CRITIC_VALUE {
            return Err(bad(
                "learner.critic.initial_value",
                format!("{v:?}"),
                format!("|learner.critic.initial_value| ≤ {MAX_CRITIC_VALUE:e}"),
            ));
        }
        Ok(())
    }
}

/// Four numbers each within the `--tau` range of its component.
fn within_tau(field: &str, v: &[f64; 4]) -> Result<(), SpecError> {
    for (i, (&x, (max, unit))) in v.iter().zip(TAU_MAX).enumerate() {
        if x.is_nan() || x > max {
            return Err(bad(
                format!("{field}[{i}]"),
                format!("{x:?}"),
                format!("{field}[{i}] ≤ {max} {unit} (the walker's τ range)"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::Preset;
    use pg_rl::{Axis, Bounds, Discretizer};

    fn refused(edit: impl Fn(&mut LearnerSpec)) -> SpecError {
        let mut s = Preset::Stable.spec();
        edit(&mut s);
        s.validate().unwrap_err()
    }

    #[test]
    fn every_preset_passes() {
        for p in Preset::ALL {
            p.spec()
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", p.name()));
        }
    }

    #[test]
    fn each_option_is_named() {
        type Edit = Box<dyn Fn(&mut LearnerSpec)>;
        let cases: Vec<(&str, Edit)> = vec![
            ("learner.alpha_p", Box::new(|s| s.learner.alpha_p = 1e300)),
            ("learner.alpha_p", Box::new(|s| s.learner.alpha_p = -1.0)),
            (
                "learner.lr_scale[2]",
                Box::new(|s| s.learner.lr_scale[2] = 1e308),
            ),
            (
                "learner.policy.sigma[0]",
                Box::new(|s| s.learner.policy.sigma[0] = 1e300),
            ),
            (
                "learner.policy.sigma[1]",
                Box::new(|s| s.learner.policy.sigma[1] = 11.0),
            ),
            (
                "learner.policy.action_bounds[0].upper",
                Box::new(|s| s.learner.policy.action_bounds[0] = Bounds::new(0.0, 1e6)),
            ),
            (
                "learner.policy.action_bounds[3].lower",
                Box::new(|s| s.learner.policy.action_bounds[3] = Bounds::UNBOUNDED),
            ),
            (
                "learner.policy.mean_bounds[2].upper",
                Box::new(|s| s.learner.policy.mean_bounds[2] = Bounds::new(0.0, 101.0)),
            ),
            (
                "learner.policy.initial_mean[1]",
                Box::new(|s| {
                    s.learner.policy.mean_bounds[1] = Bounds::NON_NEGATIVE;
                    s.learner.policy.initial_mean[1] = 20.0;
                }),
            ),
            (
                "learner.policy.max_redraws",
                Box::new(|s| s.learner.policy.max_redraws = u32::MAX),
            ),
            (
                "learner.critic.discretizer.axes[0].component",
                Box::new(|s| {
                    s.learner.critic.discretizer =
                        Discretizer::from(Axis::new(5, 0.0, 1.0, 4).unwrap());
                }),
            ),
            (
                "learner.critic.initial_value",
                Box::new(|s| s.learner.critic.initial_value = -1e300),
            ),
            ("regularity", Box::new(|s| s.regularity = f64::INFINITY)),
            ("energy_cost", Box::new(|s| s.energy_cost = -1.0)),
            (
                "selection.every",
                Box::new(|s| s.selection.as_mut().unwrap().every = 0),
            ),
            (
                "trust_region.rate",
                Box::new(|s| s.trust_region.as_mut().unwrap().rate = 2.0),
            ),
            (
                "trust_region.sigma[3]",
                Box::new(|s| s.trust_region.as_mut().unwrap().sigma[3] = 1e300),
            ),
            (
                "trust_region.settled_every",
                Box::new(|s| s.trust_region.as_mut().unwrap().settled_every = Some(0)),
            ),
            (
                "evaluation.push_count",
                Box::new(|s| s.evaluation.push_count = 9),
            ),
            (
                "evaluation.polish_iterations",
                Box::new(|s| s.evaluation.polish_iterations = usize::MAX),
            ),
            (
                "evaluation.stability_descent",
                Box::new(|s| s.evaluation.stability_descent = usize::MAX),
            ),
            (
                "evaluation.energy.descent_iterations",
                Box::new(|s| {
                    s.evaluation.energy = Some(crate::compute::evaluation::EnergyTerm {
                        weight: 0.0,
                        descent_iterations: usize::MAX,
                        ..Default::default()
                    })
                }),
            ),
        ];
        for (field, edit) in cases {
            let e = refused(edit);
            assert_eq!(e.field, field, "{e}");
            assert!(e.to_string().contains(&format!("`{field}`")), "{e}");
        }
    }

    #[test]
    fn the_largest_accepted_values_pass() {
        let mut s = Preset::Stable.spec();
        s.learner.alpha_p = MAX_ALPHA_P;
        s.learner.lr_scale = [MAX_LR_SCALE; 4];
        s.learner.policy.action_bounds = [
            Bounds::new(0.0, limits::MAX_TORQUE),
            Bounds::new(0.0, limits::MAX_PULSE_DURATION),
            Bounds::new(0.0, f64::INFINITY),
            Bounds::new(0.0, limits::MAX_TORQUE),
        ];
        s.learner.policy.max_redraws = limits::MAX_POLICY_REDRAWS as u32;
        s.learner.critic.initial_value = -MAX_CRITIC_VALUE;
        s.validate().unwrap();
    }

    #[test]
    fn the_walker_state_has_as_many_components_as_said() {
        let state: <qpdw_control::WalkerEnv as pg_rl::Environment<4>>::State = Default::default();
        assert_eq!(state.len(), WALKER_STATE_COMPONENTS);
    }
}
