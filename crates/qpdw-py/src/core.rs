//! The Python-free core of the bindings: one walking episode per environment, stepped
//! by the learning environment's own transition ([`TransitionRules::transition`]: reward
//! of eq. (8) with the regularity weight κ, terminated on a failure or a numerical
//! breakdown, truncated at the step cap) under a [`ControlVector`], and a batch of them
//! stepped on a rayon pool.
//!
//! It adds no physics: it only tracks what Gymnasium needs around an episode (done
//! flags, the observation vector, the info values) and checks actions against the
//! action space before they reach the simulator.

use biped_dynamics::{Model, ModelParams, Pose, Variant, WalkerState};
use pg_rl::Status;
use qpdw_control::{
    COMPONENT_NAMES, ControlError, ControlVector, DisturbanceSchedule, Randomization, StepEnd,
    TransitionRules, WalkerEnvConfig, WalkingEpisode,
};
use qpdw_experiments::limits::{self, LimitError};
use rand::Rng;
use rayon::prelude::*;

use crate::bounds;

/// Default upper bounds of the action space, (τ_HipAmp \[N·m\], τ_HipDur \[s\],
/// τ_KneFlx \[N·m\], τ_KneExt \[N·m\]). They are several times the paper's learned
/// τ̄ = (0.70, 0.17, 0.93, 0.51); a hip pulse longer than 1 s outlasts every step.
pub const TAU_HIGH: [f64; 4] = [5.0, 1.0, 5.0, 5.0];

/// Length of the full observation: (θ, ω, q₀…q₃, q̇₀…q̇₃).
pub const FULL_OBS_DIM: usize = 10;

/// Which observation the environment returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObsMode {
    /// The paper's state s_n = (θ_n, ω_n).
    Reduced,
    /// (θ_n, ω_n) followed by the post-impact segment angles q and rates q̇.
    Full,
}

impl ObsMode {
    /// Length of the observation vector.
    pub fn dim(self) -> usize {
        match self {
            ObsMode::Reduced => 2,
            ObsMode::Full => FULL_OBS_DIM,
        }
    }
}

/// An error of the bindings: invalid input (a `ValueError` in Python) or misuse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BindError {
    /// The controller or the simulator rejected an input, or a simulation broke down.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// Invalid physical parameters.
    #[error(transparent)]
    Params(#[from] biped_dynamics::ParamsError),
    /// An input of the bindings themselves (shape, bound, option) is invalid.
    #[error("invalid `{field}` = {value}: {reason}")]
    Input {
        /// Field name (a parameter path such as `thigh.mass`, or an argument name).
        field: String,
        /// The offending value, as text.
        value: String,
        /// What is expected.
        reason: String,
    },
    /// An argument of the wrong type (a `TypeError` in Python).
    #[error("invalid `{field}` = {value}: expected {expected}")]
    Type {
        /// Argument name.
        field: String,
        /// The offending value, as text (its `repr`).
        value: String,
        /// The type expected.
        expected: String,
    },
    /// `step` was called before `reset` or after the episode ended.
    #[error("step() called {0}: call reset() first")]
    NeedsReset(&'static str),
    /// A Python exception that is not an `Exception` (`KeyboardInterrupt`,
    /// `SystemExit`) was raised while an argument was read: it is raised again as it is,
    /// not turned into a `ValueError` (the Python glue keeps it until then).
    #[error("a KeyboardInterrupt or SystemExit was raised while an argument was read")]
    Raised,
    /// A training run failed (the experiments crate's error, as text).
    #[error("{message}")]
    Train {
        /// The error's message (it names the field of an invalid setting).
        message: String,
        /// Whether the caller's input was invalid (else the run failed).
        input: bool,
    },
}

impl BindError {
    /// An [`BindError::Input`] error (field and value [`shown`] bounded and escaped).
    pub fn input(
        field: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        BindError::Input {
            field: shown(&field.into()),
            value: shown(&value.to_string()),
            reason: reason.into(),
        }
    }

    /// A [`BindError::Type`] error (field and value [`shown`] bounded and escaped).
    pub fn wrong_type(
        field: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        BindError::Type {
            field: shown(&field.into()),
            value: shown(&value.to_string()),
            expected: expected.into(),
        }
    }
}

/// Longest text of a caller's value or key quoted in a message; a longer one keeps its
/// first 60 and last 20 characters around a count of what was left out.
pub const MAX_SHOWN_CHARS: usize = 200;

/// `text` as quoted in a message: control characters escaped (`\u{1b}`), and at most
/// about [`MAX_SHOWN_CHARS`] characters.
pub fn shown(text: &str) -> String {
    let escape = |c: char| -> String {
        if c.is_control() {
            c.escape_default().collect()
        } else {
            c.to_string()
        }
    };
    let n = text.chars().count();
    if n <= MAX_SHOWN_CHARS {
        return text.chars().map(escape).collect();
    }
    let head: String = text.chars().take(60).map(escape).collect();
    let tail: String = text.chars().skip(n - 20).map(escape).collect();
    format!("{head}…({} characters left out)…{tail}", n - 80)
}

/// A setting out of its range in the command line's terms, in the binding's: the CLI's
/// option names with `_` for `-` (`max-steps` → `max_steps`), the same value and range.
impl From<LimitError> for BindError {
    fn from(e: LimitError) -> Self {
        match e {
            LimitError::OutOfRange {
                field,
                value,
                allowed,
            } => {
                let name = field.replace('-', "_");
                let allowed = allowed.replace(field, &name);
                BindError::Input {
                    field: name,
                    value: shown(&value),
                    reason: format!("out of range: allowed {allowed}"),
                }
            }
            other => BindError::input("argument", "", other.to_string()),
        }
    }
}

/// The model variant named `name` (`free`/`knee_free` or `locked`/`knee_locked`).
pub fn variant_of(name: &str) -> Result<Variant, BindError> {
    match name {
        "free" | "knee_free" => Ok(Variant::KneeFree),
        "locked" | "knee_locked" => Ok(Variant::KneeLocked),
        other => Err(BindError::input(
            "variant",
            other,
            "expected \"free\" or \"locked\"",
        )),
    }
}

/// What one reset or step returns: the observation, reward, flags and info values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOut {
    /// Observation, full length; the first [`ObsMode::dim`] entries are used.
    pub obs: [f64; FULL_OBS_DIM],
    /// Reward of eq. (8) (0 on a failure and on a reset).
    pub reward: f64,
    /// The step ended in a failure (or a numerical breakdown).
    pub terminated: bool,
    /// The step reached the step cap.
    pub truncated: bool,
    /// `walking`, `max_steps`, a failure's name, a numerical breakdown's reason, or
    /// `reset`.
    pub outcome: &'static str,
    /// Step index n after the step (0 after a reset).
    pub n: usize,
    /// Simulation time at the end of the step \[s\].
    pub t: f64,
    /// Duration of the step \[s\].
    pub step_time: f64,
    /// Whether the heel strike ending the step was a stumble.
    pub stumble: bool,
    /// Hip distance travelled since the start of the episode \[m\].
    pub distance: f64,
    /// Actuator work W_act since the start of the episode \[J\].
    pub w_act: f64,
    /// Actuator work of this step \[J\].
    pub step_w_act: f64,
    /// The action was clipped into the action space (false after a reset).
    pub action_clipped: bool,
    /// The step was one of the episode's pushed steps (the paper's −1 N·m hip push,
    /// 0.1 s from 0.4 s into the step; false after a reset).
    pub pushed: bool,
}

/// What the environment does with an action outside its box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutOfBounds {
    /// Clip each component into [0, `tau_high`] (Gymnasium's convention for physical
    /// actuator limits); NaN and ±∞ are still rejected.
    Clip,
    /// Reject it, naming the component.
    Raise,
}

impl OutOfBounds {
    /// The mode named `name` (`clip` or `raise`).
    pub fn from_name(name: &str) -> Result<Self, BindError> {
        match name {
            "clip" => Ok(OutOfBounds::Clip),
            "raise" => Ok(OutOfBounds::Raise),
            other => Err(BindError::input(
                "out_of_bounds",
                other,
                "expected \"clip\" or \"raise\"",
            )),
        }
    }
}

/// A checked action: the control vector applied and whether it was clipped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Action {
    /// The control vector, inside the action space.
    pub tau: ControlVector,
    /// Some component was moved onto the box's boundary.
    pub clipped: bool,
}

/// The full observation of `state`, whose (θ, ω) are given.
fn full_obs(theta: f64, omega: f64, state: &WalkerState) -> [f64; FULL_OBS_DIM] {
    let mut o = [0.0; FULL_OBS_DIM];
    o[0] = theta;
    o[1] = omega;
    o[2..6].copy_from_slice(&state.q);
    o[6..10].copy_from_slice(&state.qd);
    o
}

/// The fixed settings of one environment.
#[derive(Clone, Debug)]
pub struct EnvSettings {
    /// The default model (its parameters and variant).
    pub model: Model,
    /// The transition: step cap (the episode is truncated at heel strike `max_steps`),
    /// regularity weight κ of the reward, numerical breakdowns terminal.
    pub rules: TransitionRules,
    /// Upper bounds of the action space.
    pub tau_high: [f64; 4],
    /// Observation kind.
    pub obs: ObsMode,
    /// Clip or reject actions outside the box.
    pub out_of_bounds: OutOfBounds,
    /// The default start (θ, ω) of an episode (the Rust environment's (θˢ, ωˢ) unless
    /// set), before its noise.
    pub start: (f64, f64),
    /// What a reset draws: noise on the start and random pushes (off unless set), as
    /// the Rust environment draws them ([`qpdw_control::WalkerEnv`]).
    pub randomization: Randomization,
}

impl EnvSettings {
    /// Checked settings.
    pub fn new(
        params: ModelParams,
        variant: Variant,
        rules: TransitionRules,
        tau_high: [f64; 4],
        obs: ObsMode,
    ) -> Result<Self, BindError> {
        limits::count("max_steps", rules.max_steps, 1, limits::MAX_SIM_STEPS)?;
        rules.validate()?;
        bounds::tau_high(&tau_high)?;
        let c = WalkerEnvConfig::default();
        Ok(EnvSettings {
            model: params.check(variant)?,
            rules,
            tau_high,
            obs,
            out_of_bounds: OutOfBounds::Clip,
            start: (c.theta0, c.omega0),
            randomization: c.randomization(),
        })
    }

    /// The same settings with another default start, checked as `qpdw simulate`'s
    /// (`limits::initial_condition`).
    pub fn with_start(self, theta: f64, omega: f64) -> Result<Self, BindError> {
        limits::initial_condition(theta, omega)?;
        Ok(EnvSettings {
            start: (theta, omega),
            ..self
        })
    }

    /// The same settings drawing `randomization` at every reset: the noise within the
    /// binding's bounds ([`bounds::init_noise`]), the whole checked by the Rust
    /// environment's own rules ([`Randomization::validate`]).
    pub fn with_randomization(self, randomization: Randomization) -> Result<Self, BindError> {
        let noise = randomization.init_noise;
        bounds::init_noise(noise.theta, noise.omega)?;
        randomization.validate()?;
        Ok(EnvSettings {
            randomization,
            ..self
        })
    }

    /// An episode's start and pushed steps: (θ, ω) plus the noise, and the steps
    /// `explicit` with the random pushes, drawn from `rng` in the Rust environment's
    /// order ([`Randomization::draw`]; nothing is drawn when both are off). The start
    /// is checked when the episode is reset ([`EnvCore::reset`]).
    pub fn draw_start<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        (theta, omega): (f64, f64),
        explicit: &[usize],
    ) -> (f64, f64, Vec<usize>) {
        let d = self
            .randomization
            .draw(rng, theta, omega, self.rules.max_steps);
        let mut pushes = d.pushes;
        pushes.extend(explicit.iter().copied());
        (d.theta, d.omega, pushes.into_iter().collect())
    }

    /// The same settings with another treatment of out-of-box actions.
    pub fn with_out_of_bounds(self, out_of_bounds: OutOfBounds) -> Self {
        EnvSettings {
            out_of_bounds,
            ..self
        }
    }

    /// The action as a control vector in the action space (0 ≤ τ_i ≤ `tau_high`_i):
    /// clipped into it, or rejected naming the component, as `out_of_bounds` says. A
    /// NaN or infinite component is always rejected.
    pub fn action(&self, a: [f64; 4]) -> Result<Action, BindError> {
        let mut v = a;
        for (i, (x, &h)) in v.iter_mut().zip(&self.tau_high).enumerate() {
            if !x.is_finite() {
                return Err(BindError::input(COMPONENT_NAMES[i], *x, "must be finite"));
            }
            if (0.0..=h).contains(x) {
                continue;
            }
            if self.out_of_bounds == OutOfBounds::Raise {
                let reason = if *x < 0.0 {
                    "below the action space's lower bound 0".to_string()
                } else {
                    format!("above the action space's upper bound {h}")
                };
                return Err(BindError::input(COMPONENT_NAMES[i], *x, reason));
            }
            *x = x.clamp(0.0, h);
        }
        Ok(Action {
            tau: ControlVector::from_array(v)?,
            clipped: v != a,
        })
    }
}

/// One environment: the current [`WalkingEpisode`] and whether it has ended.
#[derive(Clone, Debug)]
pub struct EnvCore {
    episode: Option<WalkingEpisode>,
    done: bool,
    last: Option<StepOut>,
    /// The state the last observation was read from (for drawing it).
    state: Option<WalkerState>,
    /// The pushed steps of the current episode.
    pushes: DisturbanceSchedule,
}

impl Default for EnvCore {
    fn default() -> Self {
        Self::new()
    }
}

impl EnvCore {
    /// An environment that has not been reset yet.
    pub fn new() -> Self {
        EnvCore {
            episode: None,
            done: true,
            last: None,
            state: None,
            pushes: DisturbanceSchedule::none(),
        }
    }

    /// Every named point of the walker in the state of the last observation (slope
    /// coordinates); `None` before the first reset.
    pub fn pose(&self) -> Option<Pose> {
        let (ep, s) = (self.episode.as_ref()?, self.state.as_ref()?);
        Some(ep.model().pose(&s.q, s.stance_centre_x(ep.model())))
    }

    /// Whether the episode has ended (or never started).
    pub fn needs_reset(&self) -> bool {
        self.done
    }

    /// Starts an episode of `model` from the card-§5 initial condition (θ, ω), with the
    /// paper's hip push on the steps `pushes` (step n starts at heel strike n; 0 is the
    /// first step), as `qpdw simulate --disturb-steps` does.
    pub fn reset(
        &mut self,
        model: Model,
        theta: f64,
        omega: f64,
        pushes: &[usize],
    ) -> Result<StepOut, BindError> {
        limits::initial_condition(theta, omega)?;
        let schedule = DisturbanceSchedule::on_steps(pushes.iter().copied());
        let ep = WalkingEpisode::new(model, theta, omega)?.with_disturbances(schedule.clone())?;
        let p = ep.current();
        let out = StepOut {
            obs: full_obs(p.theta, p.omega, &ep.run().state),
            reward: 0.0,
            terminated: false,
            truncated: false,
            outcome: "reset",
            n: 0,
            t: p.t,
            step_time: 0.0,
            stumble: false,
            distance: 0.0,
            w_act: 0.0,
            step_w_act: 0.0,
            action_clipped: false,
            pushed: false,
        };
        self.pushes = schedule;
        self.state = Some(ep.run().state);
        self.episode = Some(ep);
        self.done = false;
        self.last = Some(out);
        Ok(out)
    }

    /// One walking step under the checked `action`, by `rules`' transition: a numerical
    /// breakdown of the simulator ends the episode as a failure, as in
    /// [`qpdw_control::WalkerEnvConfig::numerical_failure_is_terminal`].
    pub fn step(&mut self, action: Action, rules: &TransitionRules) -> Result<StepOut, BindError> {
        let (Some(ep), Some(last)) = (self.episode.as_mut(), self.last) else {
            return Err(BindError::NeedsReset("before reset()"));
        };
        if self.done {
            return Err(BindError::NeedsReset("after the episode ended"));
        }
        let x0 = ep.points()[0].x_hip;
        let work_before = ep.work().actuator;
        let t = rules.transition(ep, action.tau)?;
        let mut out = StepOut {
            reward: t.reward,
            terminated: t.status == Status::Terminated,
            truncated: t.status == Status::Truncated,
            action_clipped: action.clipped,
            pushed: self.pushes.disturbs(last.n),
            ..last
        };
        match &t.end {
            StepEnd::Walked(s) => {
                let r = &s.record;
                out.obs = full_obs(r.theta, r.omega, &r.state);
                out.outcome = if out.truncated {
                    "max_steps"
                } else {
                    "walking"
                };
                out.n = r.index;
                out.t = r.t;
                out.step_time = r.duration;
                out.stumble = r.stumble;
                out.distance = r.x_hip - x0;
                self.state = Some(r.state);
            }
            StepEnd::Failed(f) => {
                out.obs = full_obs(f.state.theta(), f.state.omega(ep.model()), &f.state);
                out.outcome = f.failure.name();
                out.step_time = f.t - last.t;
                out.t = f.t;
                out.stumble = false;
                out.distance = f.x_hip - x0;
                self.state = Some(f.state);
            }
            StepEnd::Breakdown(e) => {
                out.outcome = e.reason_name();
                out.stumble = false;
            }
        }
        out.w_act = ep.work().actuator;
        out.step_w_act = out.w_act - work_before;
        self.done = out.terminated || out.truncated;
        self.last = Some(out);
        Ok(out)
    }
}

/// What the batch does with one environment in [`step_batch`].
#[derive(Clone, Debug, PartialEq)]
pub enum Slot {
    /// Take one step with this action.
    Step([f64; 4]),
    /// Reset to the initial condition (θ, ω) with the default model, pushed on these
    /// steps.
    Reset(f64, f64, Vec<usize>),
}

/// Steps (or resets) every environment on `pool`; all actions are checked before any
/// environment moves, so a bad action leaves the batch untouched. Each environment is
/// independent, so the results do not depend on the thread count.
pub fn step_batch(
    pool: &rayon::ThreadPool,
    settings: &EnvSettings,
    envs: &mut [EnvCore],
    slots: Vec<Slot>,
) -> Result<Vec<StepOut>, BindError> {
    if slots.len() != envs.len() {
        return Err(BindError::input(
            "actions",
            slots.len(),
            format!("expected one per environment ({})", envs.len()),
        ));
    }
    let mut checked = Vec::with_capacity(slots.len());
    for (i, slot) in slots.into_iter().enumerate() {
        checked.push(match slot {
            Slot::Step(a) => {
                if envs[i].needs_reset() {
                    return Err(BindError::NeedsReset("on an ended sub-environment"));
                }
                Ok(settings.action(a)?)
            }
            Slot::Reset(theta, omega, pushes) => {
                limits::initial_condition(theta, omega)?;
                Err((theta, omega, pushes))
            }
        });
    }
    pool.install(|| {
        envs.par_iter_mut()
            .zip(checked)
            .map(|(env, c)| match c {
                Ok(action) => env.step(action, &settings.rules),
                Err((theta, omega, pushes)) => {
                    env.reset(settings.model.clone(), theta, omega, &pushes)
                }
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use qpdw_control::StepResult;
    use rand::SeedableRng;

    fn settings(max_steps: usize) -> EnvSettings {
        EnvSettings::new(
            ModelParams::default(),
            Variant::KneeFree,
            TransitionRules {
                max_steps,
                ..TransitionRules::default()
            },
            TAU_HIGH,
            ObsMode::Full,
        )
        .unwrap()
    }

    /// A one-thread pool and two environments reset to the default start.
    fn two_reset_envs(s: &EnvSettings) -> (rayon::ThreadPool, Vec<EnvCore>) {
        let c = WalkerEnvConfig::default();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut envs = vec![EnvCore::new(); 2];
        let reset = vec![Slot::Reset(c.theta0, c.omega0, vec![]); 2];
        step_batch(&pool, s, &mut envs, reset).unwrap();
        (pool, envs)
    }

    const TAU: [f64; 4] = [0.724, 0.160, 0.565, 0.068];

    #[test]
    fn steps_follow_the_walking_episode_and_eq8() {
        let s = settings(20);
        let c = WalkerEnvConfig::default();
        let mut env = EnvCore::new();
        let first = env.reset(s.model.clone(), c.theta0, c.omega0, &[]).unwrap();
        let mut reference = WalkingEpisode::new(s.model.clone(), c.theta0, c.omega0).unwrap();
        let tau = s.action(TAU).unwrap();
        let mut theta = first.obs[0];
        for _ in 0..5 {
            let out = env.step(tau, &s.rules).unwrap();
            match reference.step(tau.tau).unwrap() {
                StepResult::Walked(r) => {
                    assert_eq!(out.obs[0], r.record.theta);
                    assert_eq!(out.obs[1], r.record.omega);
                    assert_relative_eq!(
                        out.reward,
                        qpdw_control::reward(theta, r.record.theta),
                        epsilon = 0.0
                    );
                    theta = r.record.theta;
                }
                StepResult::Failed(f) => {
                    assert!(out.terminated);
                    assert_eq!(out.outcome, f.failure.name());
                    return;
                }
            }
        }
    }

    #[test]
    fn the_pose_is_that_of_the_last_observed_state() {
        let s = settings(20);
        let c = WalkerEnvConfig::default();
        let mut env = EnvCore::new();
        assert!(env.pose().is_none());
        env.reset(s.model.clone(), c.theta0, c.omega0, &[]).unwrap();
        let start = env.pose().unwrap();
        // Card §5: the stance contact of the initial condition is at x = 0.
        assert_relative_eq!(start.contact[0], 0.0, epsilon = 1e-12);
        let out = env.step(s.action(TAU).unwrap(), &s.rules).unwrap();
        let after = env.pose().unwrap();
        // Right after a heel strike the hip has moved on by the step's distance.
        assert_relative_eq!(after.hip[0] - start.hip[0], out.distance, epsilon = 1e-12);
    }

    #[test]
    fn truncates_at_the_cap_and_then_needs_reset() {
        let s = settings(2);
        let c = WalkerEnvConfig::default();
        let mut env = EnvCore::new();
        let zero = s.action([0.0; 4]).unwrap();
        assert!(matches!(
            env.step(zero, &s.rules),
            Err(BindError::NeedsReset(_))
        ));
        env.reset(s.model.clone(), c.theta0, c.omega0, &[]).unwrap();
        let tau = s.action(TAU).unwrap();
        let mut last = env.step(tau, &s.rules).unwrap();
        while !(last.terminated || last.truncated) {
            last = env.step(tau, &s.rules).unwrap();
        }
        if last.truncated {
            assert_eq!(last.n, 2);
            assert_eq!(last.outcome, "max_steps");
        }
        assert!(env.needs_reset());
        assert!(env.step(tau, &s.rules).is_err());
    }

    #[test]
    fn actions_outside_the_space_are_rejected_naming_the_component() {
        let s = settings(20).with_out_of_bounds(OutOfBounds::Raise);
        let e = s.action([0.1, 2.0, 0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("hip_duration"), "{e}");
        let e = s.action([0.1, 0.1, f64::NAN, 0.0]).unwrap_err();
        assert!(e.to_string().contains("knee_flex"), "{e}");
        let e = s.action([-0.1, 0.1, 0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("hip_amplitude"), "{e}");
    }

    #[test]
    fn batch_results_do_not_depend_on_the_thread_count() {
        let s = settings(20);
        let c = WalkerEnvConfig::default();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut envs = vec![EnvCore::new(); 3];
            let resets: Vec<_> = (0..3)
                .map(|i| Slot::Reset(c.theta0 + 0.01 * i as f64, c.omega0, vec![i]))
                .collect();
            let mut outs = step_batch(&pool, &s, &mut envs, resets).unwrap();
            for _ in 0..3 {
                let slots: Vec<_> = envs
                    .iter()
                    .map(|e| {
                        if e.needs_reset() {
                            Slot::Reset(c.theta0, c.omega0, vec![1])
                        } else {
                            Slot::Step(TAU)
                        }
                    })
                    .collect();
                outs.extend(step_batch(&pool, &s, &mut envs, slots).unwrap());
            }
            outs
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn a_bad_action_leaves_the_batch_untouched() {
        let s = settings(20);
        let (pool, mut envs) = two_reset_envs(&s);
        let before = envs.clone();
        let bad = vec![Slot::Step(TAU), Slot::Step([0.0, f64::NAN, 0.0, 0.0])];
        assert!(step_batch(&pool, &s, &mut envs, bad).is_err());
        assert_eq!(format!("{before:?}"), format!("{envs:?}"));
    }

    #[test]
    fn non_finite_actions_are_rejected_even_when_clipping() {
        let s = settings(20);
        for (a, name) in [
            ([f64::NAN, 0.1, 0.0, 0.0], "hip_amplitude"),
            ([0.1, f64::INFINITY, 0.0, 0.0], "hip_duration"),
            ([0.1, 0.1, 0.0, f64::NEG_INFINITY], "knee_extend"),
        ] {
            let e = s.action(a).unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
    }

    #[test]
    fn pushed_steps_are_flagged_and_walk_as_simulate_does() {
        let s = settings(20);
        let c = WalkerEnvConfig::default();
        let walk = [2.1681, 0.1262, 0.9002, 0.1583];
        let mut env = EnvCore::new();
        env.reset(s.model.clone(), c.theta0, c.omega0, &[1, 3])
            .unwrap();
        let spec = qpdw_experiments::simulate::SimulateSpec {
            variant: Variant::KneeFree,
            accuracy: biped_dynamics::Accuracy::Default,
            start: qpdw_experiments::simulate::Start::ThetaOmega {
                theta: c.theta0,
                omega: c.omega0,
            },
            slope: None,
            tau: ControlVector::from_array(walk).unwrap(),
            max_steps: 5,
            disturb_steps: vec![1, 3],
        };
        let reference = qpdw_experiments::simulate::walk(&ModelParams::default(), &spec, None)
            .unwrap()
            .summary;
        for n in 0..5 {
            let out = env.step(s.action(walk).unwrap(), &s.rules).unwrap();
            assert_eq!(out.pushed, n == 1 || n == 3, "step {n}");
            assert_eq!(out.obs[0], reference.steps[n + 1].theta, "step {n}");
        }
    }

    /// A fixed-word generator that counts its draws.
    struct Counting(u64);
    impl rand::TryRng for Counting {
        type Error = std::convert::Infallible;
        fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
            self.0 += 1;
            Ok(0)
        }
        fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
            self.0 += 1;
            Ok(0)
        }
        fn try_fill_bytes(&mut self, _: &mut [u8]) -> Result<(), Self::Error> {
            self.0 += 1;
            Ok(())
        }
    }

    #[test]
    fn starts_are_drawn_as_the_rust_environment_draws_them() {
        let s = settings(6);
        let mut none = Counting(0);
        let start = s.draw_start(&mut none, s.start, &[4, 2]);
        assert_eq!(start, (s.start.0, s.start.1, vec![2, 4]));
        assert_eq!(none.0, 0, "nothing is drawn by default");
        let r = Randomization {
            init_noise: qpdw_control::InitNoise {
                theta: 0.1,
                omega: 0.2,
            },
            push_probability: 1.0,
        };
        let s = s.with_randomization(r).unwrap();
        let mut words = Counting(0);
        let (theta, omega, pushes) = s.draw_start(&mut words, (0.5, 1.0), &[6]);
        // Word 0 is the uniform 0: u = −1 for both, then every step is pushed.
        assert_eq!((theta, omega), (0.5 - 0.1, 1.0 - 0.2));
        assert_eq!(pushes, vec![0, 1, 2, 3, 4, 5, 6]);
        assert_eq!(words.0, 2 + 6, "two uniforms for the start, one per step");
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut again = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(5);
        let d = r.draw(&mut again, 0.5, 1.0, 6);
        let mine = s.draw_start(&mut rng, (0.5, 1.0), &[]);
        assert_eq!(mine, (d.theta, d.omega, d.pushes.into_iter().collect()));
    }

    #[test]
    fn bad_randomizations_and_starts_name_the_argument() {
        let bad = |theta, omega, p| {
            settings(6)
                .with_randomization(Randomization {
                    init_noise: qpdw_control::InitNoise { theta, omega },
                    push_probability: p,
                })
                .unwrap_err()
                .to_string()
        };
        assert!(bad(-0.1, 0.0, 0.0).contains("init_noise.theta"));
        assert!(bad(0.0, 1e300, 0.0).contains("`init_noise.omega` = 1e300"));
        let e = bad(0.0, 0.0, 1.5);
        assert!(e.contains("`push_probability` = 1.5"), "{e}");
        let e = settings(6)
            .with_start(0.5, f64::NAN)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`omega` = NaN"), "{e}");
    }

    #[test]
    fn limit_errors_use_the_python_names() {
        let e = BindError::from(limits::simulate(None, 0, &[]).unwrap_err()).to_string();
        assert!(
            e.contains("`max_steps` = 0") && e.contains("1 ≤ max_steps ≤ 10000"),
            "{e}"
        );
        assert!(!e.contains("max-steps"), "{e}");
        let e = BindError::from(limits::pushes_within(&[9], 5).unwrap_err()).to_string();
        assert!(e.contains("`disturb_steps` = 9"), "{e}");
    }

    #[test]
    fn quoted_values_are_bounded_and_escaped() {
        assert_eq!(shown("thigh.mass"), "thigh.mass");
        assert_eq!(shown("a\u{1b}[31m"), "a\\u{1b}[31m");
        let long = "k".repeat(1_000_000);
        let e = BindError::input(long.clone(), long, "unknown").to_string();
        assert!(e.len() < 2 * MAX_SHOWN_CHARS + 200, "{}", e.len());
        assert!(e.contains("999920 characters left out"), "{e}");
    }

    #[test]
    fn starts_out_of_range_are_refused_before_any_environment_moves() {
        let s = settings(20);
        let c = WalkerEnvConfig::default();
        let (pool, mut envs) = two_reset_envs(&s);
        let before = format!("{envs:?}");
        let bad = vec![Slot::Step(TAU), Slot::Reset(c.theta0, 1e300, vec![])];
        let e = step_batch(&pool, &s, &mut envs, bad).unwrap_err();
        assert!(e.to_string().contains("`omega` = 1e300"), "{e}");
        assert_eq!(before, format!("{envs:?}"));
        let e = EnvCore::new()
            .reset(s.model.clone(), 4.0, c.omega0, &[])
            .unwrap_err();
        assert!(e.to_string().contains("`theta` = 4.0"), "{e}");
    }

    #[test]
    fn step_caps_beyond_the_simulate_cap_are_refused() {
        let rules = |max_steps| TransitionRules {
            max_steps,
            ..TransitionRules::default()
        };
        let new = |max_steps| {
            EnvSettings::new(
                ModelParams::default(),
                Variant::KneeFree,
                rules(max_steps),
                TAU_HIGH,
                ObsMode::Reduced,
            )
        };
        assert!(new(limits::MAX_SIM_STEPS).is_ok());
        let e = new(limits::MAX_SIM_STEPS + 1).unwrap_err().to_string();
        assert!(e.contains("`max_steps` = 10001"), "{e}");
        assert!(new(0).is_err());
    }

    proptest::proptest! {
        /// Strict: an action is accepted exactly when it lies in the action space.
        #[test]
        fn actions_are_accepted_iff_inside_the_box(a in proptest::array::uniform4(-1.0f64..6.0)) {
            let s = settings(20).with_out_of_bounds(OutOfBounds::Raise);
            let inside = a.iter().zip(&TAU_HIGH).all(|(&x, &h)| (0.0..=h).contains(&x));
            proptest::prop_assert_eq!(s.action(a).is_ok(), inside);
        }

        /// Clipping: every finite action becomes the nearest point of the box, flagged
        /// exactly when it was outside.
        #[test]
        fn clipping_moves_an_action_onto_the_nearest_point_of_the_box(
            a in proptest::array::uniform4(-1.0f64..6.0)
        ) {
            let s = settings(20);
            let act = s.action(a).unwrap();
            let inside = a.iter().zip(&TAU_HIGH).all(|(&x, &h)| (0.0..=h).contains(&x));
            let v = act.tau.to_array();
            for i in 0..4 {
                proptest::prop_assert_eq!(v[i], a[i].clamp(0.0, TAU_HIGH[i]));
            }
            proptest::prop_assert_eq!(act.clipped, !inside);
        }
    }
}
