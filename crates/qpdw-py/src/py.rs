//! The PyO3 glue (feature `python`): the classes and functions of `qpdw._qpdw`.

use std::time::Instant;

use biped_dynamics::{ModelParams, Variant};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyMapping};
use qpdw_control::{
    COMPONENT_NAMES, ControlError, ControlVector, InitNoise, Randomization, TransitionRules,
    WalkerEnvConfig, WalkingEpisode,
};
use qpdw_experiments::simulate::{self as sim, SimulateSpec, Start};

use crate::args;
use crate::bounds;
use crate::core::{
    BindError, EnvCore, EnvSettings, ObsMode, OutOfBounds, Slot, StepOut, TAU_HIGH, step_batch,
    variant_of,
};
use crate::py_params::{params_from_py, value_to_py};
use qpdw_experiments::limits;

impl From<BindError> for PyErr {
    fn from(e: BindError) -> PyErr {
        if matches!(e, BindError::Raised) {
            return args::take_raised();
        }
        let runtime = match &e {
            BindError::NeedsReset(_) => true,
            BindError::Control(ControlError::Sim(s)) => s.is_numerical(),
            BindError::Train { input, .. } => !input,
            _ => false,
        };
        // One bounded line, as the command line prints its errors (`1e300`, not 301
        // digits; control characters escaped).
        let text = qpdw_experiments::message::for_terminal(&e.to_string());
        if runtime {
            PyRuntimeError::new_err(text)
        } else if matches!(e, BindError::Type { .. }) {
            PyTypeError::new_err(text)
        } else {
            PyValueError::new_err(text)
        }
    }
}

/// The settings of both environments ([`EnvConfig`]), each checked in the order of the
/// arguments: the model and transition, the action box, then the start, its noise and
/// the push probability.
#[allow(clippy::too_many_arguments)]
fn settings_of(
    params: Option<&Bound<'_, PyAny>>,
    variant: &str,
    max_steps: Option<&Bound<'_, PyAny>>,
    theta: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
    tau_high: Option<&Bound<'_, PyAny>>,
    full_obs: bool,
    init_noise: &Bound<'_, PyAny>,
    regularity: Option<&Bound<'_, PyAny>>,
    out_of_bounds: &str,
    push_probability: &Bound<'_, PyAny>,
) -> Result<(ModelParams, EnvSettings), BindError> {
    let max_steps = args::opt_count(max_steps, "max_steps", 1, limits::MAX_SIM_STEPS)?
        .unwrap_or(WalkerEnvConfig::default().max_steps);
    let regularity = args::opt_real(regularity, "regularity")?.unwrap_or(1.0);
    let tau_high = match tau_high {
        Some(t) if !t.is_none() => Some(args::four(t, "tau_high")?),
        _ => None,
    };
    let out_of_bounds = OutOfBounds::from_name(out_of_bounds)?;
    let base = match params {
        Some(p) if !p.is_none() => params_from_py(&ModelParams::default(), p)?,
        _ => ModelParams::default(),
    };
    let obs = if full_obs {
        ObsMode::Full
    } else {
        ObsMode::Reduced
    };
    let rules = TransitionRules {
        max_steps,
        regularity,
        energy_cost: 0.0,
        numerical_failure_is_terminal: true,
    };
    let (theta, omega) = start_of(theta, omega)?;
    let init_noise = init_noise_of(init_noise)?;
    let push_probability = args::real(push_probability, "push_probability")?;
    let settings = EnvSettings::new(
        base,
        variant_of(variant)?,
        rules,
        tau_high.unwrap_or(TAU_HIGH),
        obs,
    )?
    .with_out_of_bounds(out_of_bounds)
    .with_start(theta, omega)?
    .with_randomization(Randomization {
        init_noise,
        push_probability,
    })?;
    Ok((base, settings))
}

/// The half-widths `init_noise` = (dθ, dω): two real numbers (their range is checked
/// with the settings, [`EnvSettings::with_randomization`]).
fn init_noise_of(init_noise: &Bound<'_, PyAny>) -> Result<InitNoise, BindError> {
    let v = args::items(init_noise, "init_noise", "numbers", 2)?;
    let [a, b] = v.as_slice() else {
        return Err(BindError::input(
            "init_noise",
            args::repr(init_noise),
            "expected two numbers (dθ [rad], dω [rad/s])",
        ));
    };
    Ok(InitNoise {
        theta: args::real(a, "init_noise.theta")?,
        omega: args::real(b, "init_noise.omega")?,
    })
}

/// The settings shared by `qpdw.KneeWalkerEnv` and `qpdw.KneeWalkerVectorEnv`, read and
/// checked once, in Rust; `qpdw.env.env_config` holds their keyword arguments and
/// defaults.
#[pyclass(module = "qpdw._qpdw", frozen)]
#[derive(Clone, Debug)]
pub struct EnvConfig {
    base: ModelParams,
    settings: EnvSettings,
}

#[pymethods]
impl EnvConfig {
    /// Reads and checks every setting, naming a bad one (`ValueError` out of range,
    /// `TypeError` of the wrong type).
    #[new]
    #[pyo3(signature = (*, params, variant, max_steps, theta, omega, tau_high, full_obs, init_noise, regularity, out_of_bounds, push_probability))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        params: Option<&Bound<'_, PyAny>>,
        variant: &str,
        max_steps: Option<&Bound<'_, PyAny>>,
        theta: &Bound<'_, PyAny>,
        omega: &Bound<'_, PyAny>,
        tau_high: Option<&Bound<'_, PyAny>>,
        full_obs: bool,
        init_noise: &Bound<'_, PyAny>,
        regularity: Option<&Bound<'_, PyAny>>,
        out_of_bounds: &str,
        push_probability: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (base, settings) = settings_of(
            params,
            variant,
            max_steps,
            theta,
            omega,
            tau_high,
            full_obs,
            init_noise,
            regularity,
            out_of_bounds,
            push_probability,
        )?;
        Ok(EnvConfig { base, settings })
    }

    /// The default start (θ, ω) of an episode, before its noise.
    #[getter]
    fn start(&self) -> (f64, f64) {
        self.settings.start
    }

    /// The half-widths (dθ, dω) of the noise on every start.
    #[getter]
    fn init_noise(&self) -> (f64, f64) {
        let n = self.settings.randomization.init_noise;
        (n.theta, n.omega)
    }

    /// The probability that a step is pushed.
    #[getter]
    fn push_probability(&self) -> f64 {
        self.settings.randomization.push_probability
    }
}

/// A NumPy `Generator`'s bit generator as a Rust generator: each 64-bit word is one
/// `bit_generator.random_raw()` output, so [`qpdw_control::unit_uniform`] draws the
/// doubles `Generator.random()` would have drawn (with NumPy's 64-bit bit generators,
/// PCG64 the default and Gymnasium's). A Python error while drawing is kept (the words
/// are 0 from then on) and raised by [`NumpyBits::finish`].
struct NumpyBits<'py> {
    bits: Bound<'py, PyAny>,
    error: Option<PyErr>,
}

impl<'py> NumpyBits<'py> {
    /// The bit generator of `generator` (a `numpy.random.Generator`).
    fn of(generator: &Bound<'py, PyAny>) -> Result<Self, BindError> {
        let bits = generator.getattr("bit_generator").map_err(|e| {
            args::passthrough(e, |_| {
                BindError::wrong_type(
                    "np_random",
                    args::repr(generator),
                    "a numpy.random.Generator",
                )
            })
        })?;
        Ok(NumpyBits { bits, error: None })
    }

    /// The error kept while drawing, if any.
    fn finish(self) -> PyResult<()> {
        self.error.map_or(Ok(()), Err)
    }
}

impl rand::TryRng for NumpyBits<'_> {
    type Error = std::convert::Infallible;

    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        if self.error.is_none() {
            match self
                .bits
                .call_method0("random_raw")
                .and_then(|w| w.extract::<u64>())
            {
                Ok(w) => return Ok(w),
                Err(e) => self.error = Some(e),
            }
        }
        Ok(0)
    }

    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok((self.try_next_u64()? >> 32) as u32)
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for chunk in dst.chunks_mut(8) {
            let w = self.try_next_u64()?.to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
        Ok(())
    }
}

/// The keys `reset(options=...)` accepts (the vector environment also `reset_mask`,
/// which the single one ignores).
const RESET_OPTIONS: [&str; 5] = ["theta", "omega", "slope", "params", "disturb_steps"];

/// One `reset(options=...)`, read and checked against the environment's settings.
#[pyclass(module = "qpdw._qpdw", frozen)]
#[derive(Clone, Debug)]
pub struct ResetRequest {
    /// (θ, ω) before the noise: the options' or the environment's.
    start: (f64, f64),
    /// The model of these episodes when `params` or `slope` is given.
    model: Option<biped_dynamics::Model>,
    /// The explicitly pushed steps (`disturb_steps`).
    pushes: Vec<usize>,
    /// Which environments reset (all without `reset_mask`; one for a single one).
    mask: Vec<bool>,
    /// Whether `reset_mask` was given (so that only some environments reset).
    masked: bool,
}

#[pymethods]
impl ResetRequest {
    /// Which environments reset, as a bool array.
    #[getter]
    fn mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.mask)
    }

    /// Whether the options gave a `reset_mask`.
    #[getter]
    fn masked(&self) -> bool {
        self.masked
    }
}

/// The options of a reset of `num_envs` environments (1 for the single environment,
/// which ignores `reset_mask`): a mapping of the [`RESET_OPTIONS`] keys, each value
/// checked as the constructors check it (the start as `qpdw simulate`'s, the pushed
/// steps as `--disturb-steps`), `reset_mask` a bool array of shape (num_envs,) with a
/// True value.
fn reset_request(
    options: Option<&Bound<'_, PyAny>>,
    base: &ModelParams,
    settings: &EnvSettings,
    num_envs: Option<usize>,
) -> Result<ResetRequest, BindError> {
    let n = num_envs.unwrap_or(1);
    let mut request = ResetRequest {
        start: settings.start,
        model: None,
        pushes: Vec::new(),
        mask: vec![true; n],
        masked: false,
    };
    let Some(options) = options.filter(|o| !o.is_none()) else {
        return Ok(request);
    };
    let not_a_dict = || BindError::wrong_type("options", args::repr(options), "a dict");
    let map = options.cast::<PyMapping>().map_err(|_| not_a_dict())?;
    let items = map
        .items()
        .map_err(|e| args::passthrough(e, |_| not_a_dict()))?;
    let mut values: [Option<Bound<'_, PyAny>>; 5] = Default::default();
    let mut mask = None;
    for item in items.iter() {
        let (key, value): (Bound<'_, PyAny>, Bound<'_, PyAny>) =
            item.extract().map_err(|_| not_a_dict())?;
        let name = key.extract::<String>().ok();
        match name.as_deref() {
            Some("reset_mask") => mask = Some(value),
            Some(k) if RESET_OPTIONS.contains(&k) => {
                let i = RESET_OPTIONS.iter().position(|&o| o == k).expect("a key");
                values[i] = Some(value);
            }
            _ => {
                return Err(BindError::input(
                    "options",
                    args::repr(&key),
                    format!(
                        "unknown reset option; expected one of {}",
                        RESET_OPTIONS.join(", ")
                    ),
                ));
            }
        }
    }
    let [theta, omega, slope, params, disturb_steps] = values;
    if let (Some(m), Some(n)) = (mask.filter(|m| !m.is_none()), num_envs) {
        request.mask = mask_of(&m, n)?;
        request.masked = true;
    }
    let real_or = |v: Option<Bound<'_, PyAny>>, field, default| match v {
        Some(v) => args::real(&v, field),
        None => Ok(default),
    };
    let theta = real_or(theta, "theta", settings.start.0)?;
    let omega = real_or(omega, "omega", settings.start.1)?;
    limits::initial_condition(theta, omega)?;
    request.start = (theta, omega);
    request.pushes = args::pushes(disturb_steps.as_ref(), settings.rules.max_steps)?;
    request.model = episode_model(
        base,
        settings.model.variant(),
        params.as_ref(),
        slope.as_ref(),
    )?;
    Ok(request)
}

/// `reset_mask`: anything `numpy.asarray` makes a bool array of shape (n,), with a
/// True value.
fn mask_of(obj: &Bound<'_, PyAny>, n: usize) -> Result<Vec<bool>, BindError> {
    let bad = || {
        BindError::input(
            "reset_mask",
            args::repr(obj),
            format!("expected a bool array of shape ({n},) with a True value"),
        )
    };
    let array = obj
        .py()
        .import("numpy")
        .and_then(|np| np.call_method1("asarray", (obj,)))
        .map_err(|e| args::passthrough(e, |_| bad()))?;
    let array = array
        .extract::<PyReadonlyArray1<'_, bool>>()
        .map_err(|_| bad())?;
    let mask = array.as_array().to_vec();
    if mask.len() != n || !mask.contains(&true) {
        return Err(bad());
    }
    Ok(mask)
}

/// The model of an episode whose reset options give `params` and/or `slope`: laid over
/// the environment's base parameters; `None` when neither is given.
fn episode_model(
    base: &ModelParams,
    variant: Variant,
    params: Option<&Bound<'_, PyAny>>,
    slope: Option<&Bound<'_, PyAny>>,
) -> Result<Option<biped_dynamics::Model>, BindError> {
    let slope = args::opt_real(slope, "slope")?;
    slope.map(limits::slope).transpose()?;
    let params = params.filter(|p| !p.is_none());
    if params.is_none() && slope.is_none() {
        return Ok(None);
    }
    let mut p = match params {
        Some(d) => params_from_py(base, d)?,
        None => *base,
    };
    if let Some(s) = slope {
        p.slope = s;
    }
    Ok(Some(p.check(variant)?))
}

/// An action: a sequence (or 1-D array of a real dtype) of exactly four numbers.
fn action_of(obj: &Bound<'_, PyAny>) -> Result<[f64; 4], BindError> {
    args::four(obj, "action")
}

/// The observation of `out` as a NumPy vector of length `dim`.
fn obs_py<'py>(py: Python<'py>, out: &StepOut, dim: usize) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &out.obs[..dim])
}

/// The info dict of one step (the same keys after a reset).
fn info_py<'py>(py: Python<'py>, out: &StepOut) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("outcome", out.outcome)?;
    d.set_item("n", out.n)?;
    d.set_item("t", out.t)?;
    d.set_item("step_time", out.step_time)?;
    d.set_item("stumble", out.stumble)?;
    d.set_item("distance", out.distance)?;
    d.set_item("w_act", out.w_act)?;
    d.set_item("step_w_act", out.step_w_act)?;
    d.set_item("action_clipped", out.action_clipped)?;
    d.set_item("pushed", out.pushed)?;
    Ok(d)
}

/// Reset or step result: (obs, reward, terminated, truncated, info).
type StepTuple<'py> = (
    Bound<'py, PyArray1<f64>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// One walking environment (the core of `qpdw.KneeWalkerEnv`).
#[pyclass(module = "qpdw._qpdw")]
#[derive(Debug)]
pub struct WalkerCore {
    base: ModelParams,
    settings: EnvSettings,
    env: EnvCore,
}

#[pymethods]
impl WalkerCore {
    /// A new environment with the settings `config`.
    #[new]
    fn new(config: &EnvConfig) -> Self {
        WalkerCore {
            base: config.base,
            settings: config.settings.clone(),
            env: EnvCore::new(),
        }
    }

    /// Starts an episode as `options` (a dict of [`RESET_OPTIONS`], checked here) and
    /// the settings say: at the options' (θ, ω) or the environment's, plus the noise,
    /// pushed on the steps `disturb_steps` and the random ones, the noise and the random
    /// pushes drawn from the NumPy generator `np_random` ([`EnvSettings::draw_start`]).
    #[pyo3(signature = (np_random, options=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        np_random: &Bound<'py, PyAny>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let request = reset_request(options, &self.base, &self.settings, None)?;
        let mut bits = NumpyBits::of(np_random)?;
        let (theta, omega, pushes) =
            self.settings
                .draw_start(&mut bits, request.start, &request.pushes);
        bits.finish()?;
        let model = request.model.unwrap_or_else(|| self.settings.model.clone());
        let out = self.env.reset(model, theta, omega, &pushes)?;
        Ok((
            obs_py(py, &out, self.settings.obs.dim()),
            info_py(py, &out)?,
        ))
    }

    /// One walking step under τ = `action`, with the GIL released.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<StepTuple<'py>> {
        let action = self.settings.action(action_of(action)?)?;
        let (env, rules) = (&mut self.env, &self.settings.rules);
        let out = py.detach(move || env.step(action, rules))?;
        let obs = obs_py(py, &out, self.settings.obs.dim());
        Ok((
            obs,
            out.reward,
            out.terminated,
            out.truncated,
            info_py(py, &out)?,
        ))
    }

    /// Length of the observation vector.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.settings.obs.dim()
    }

    /// Upper bounds of the action space.
    #[getter]
    fn tau_high(&self) -> [f64; 4] {
        self.settings.tau_high
    }

    /// The step cap: episodes are truncated at heel strike `max_steps`.
    #[getter]
    fn max_steps(&self) -> usize {
        self.settings.rules.max_steps
    }

    /// The named points (x, y) of the walker in the state of the last observation, in
    /// slope coordinates; `None` before the first reset.
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = self.env.pose() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        for (name, f) in POINTS {
            d.set_item(name, f(&p))?;
        }
        Ok(Some(d))
    }

    /// The environment's base parameters, as a dict.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        params_py(py, &self.base)
    }
}

/// `num_envs` walking environments stepped together (the core of
/// `qpdw.KneeWalkerVectorEnv`).
#[pyclass(module = "qpdw._qpdw")]
#[derive(Debug)]
pub struct VectorCore {
    base: ModelParams,
    settings: EnvSettings,
    envs: Vec<EnvCore>,
    pool: rayon::ThreadPool,
}

/// A batch of results as (obs (N, d), reward (N), terminated (N), truncated (N), info
/// dict of per-environment lists/arrays).
type BatchTuple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

fn batch_py<'py>(py: Python<'py>, outs: &[StepOut], dim: usize) -> PyResult<BatchTuple<'py>> {
    let col = |f: fn(&StepOut) -> f64| outs.iter().map(f).collect::<Vec<f64>>().into_pyarray(py);
    let flag = |f: fn(&StepOut) -> bool| outs.iter().map(f).collect::<Vec<bool>>().into_pyarray(py);
    let obs: Vec<f64> = outs
        .iter()
        .flat_map(|o| o.obs[..dim].iter().copied())
        .collect();
    let obs = numpy::ndarray::Array2::from_shape_vec((outs.len(), dim), obs)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
        .into_pyarray(py);
    let info = PyDict::new(py);
    info.set_item("outcome", PyList::new(py, outs.iter().map(|o| o.outcome))?)?;
    let n: Vec<i64> = outs.iter().map(|o| o.n as i64).collect();
    info.set_item("n", n.into_pyarray(py))?;
    info.set_item("t", col(|o| o.t))?;
    info.set_item("step_time", col(|o| o.step_time))?;
    info.set_item("stumble", flag(|o| o.stumble))?;
    info.set_item("distance", col(|o| o.distance))?;
    info.set_item("w_act", col(|o| o.w_act))?;
    info.set_item("step_w_act", col(|o| o.step_w_act))?;
    info.set_item("action_clipped", flag(|o| o.action_clipped))?;
    info.set_item("pushed", flag(|o| o.pushed))?;
    Ok((
        obs,
        col(|o| o.reward),
        flag(|o| o.terminated),
        flag(|o| o.truncated),
        info,
    ))
}

/// An episode's (θ, ω) and pushed steps, as [`EnvSettings::draw_start`] draws them.
type DrawnStart = (f64, f64, Vec<usize>);

/// The starts and pushed steps of the environments where `mask` is set, each drawn
/// from its own NumPy generator (`rngs[i]`) in index order, as
/// [`EnvSettings::draw_start`] draws them.
fn draw_starts(
    settings: &EnvSettings,
    rngs: &[Option<Bound<'_, PyAny>>],
    mask: &[bool],
    start: (f64, f64),
    explicit: &[usize],
) -> PyResult<Vec<Option<DrawnStart>>> {
    if rngs.len() != mask.len() {
        return Err(BindError::input(
            "rngs",
            format!("{} generators", rngs.len()),
            format!("expected one per environment ({})", mask.len()),
        )
        .into());
    }
    let mut out = Vec::with_capacity(mask.len());
    for (rng, &m) in rngs.iter().zip(mask) {
        if !m {
            out.push(None);
            continue;
        }
        let Some(rng) = rng else {
            return Err(BindError::input(
                "rngs",
                "None",
                "expected a generator for every environment that resets",
            )
            .into());
        };
        let mut bits = NumpyBits::of(rng)?;
        let drawn = settings.draw_start(&mut bits, start, explicit);
        bits.finish()?;
        out.push(Some(drawn));
    }
    Ok(out)
}

#[pymethods]
impl VectorCore {
    /// `num_envs` environments with the settings `config`, stepped on a pool of
    /// `num_threads` threads (default: one per core).
    #[new]
    #[pyo3(signature = (num_envs, config, num_threads=None))]
    fn new(
        py: Python<'_>,
        num_envs: &Bound<'_, PyAny>,
        config: &EnvConfig,
        num_threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = args::count(num_envs, "num_envs", 1, bounds::MAX_VECTOR_ENVS)?;
        bounds::vector_env(n, config.settings.rules.max_steps).map_err(BindError::from)?;
        let threads = threads_of(py, num_threads, "num_threads")?.unwrap_or(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot build the thread pool: {e}")))?;
        Ok(VectorCore {
            base: config.base,
            settings: config.settings.clone(),
            envs: vec![EnvCore::new(); n],
            pool,
        })
    }

    /// The options of a reset (a dict of [`RESET_OPTIONS`] and `reset_mask`), checked:
    /// what [`VectorCore::reset`] then does.
    #[pyo3(signature = (options=None))]
    fn reset_options(&self, options: Option<&Bound<'_, PyAny>>) -> PyResult<ResetRequest> {
        Ok(reset_request(
            options,
            &self.base,
            &self.settings,
            Some(self.envs.len()),
        )?)
    }

    /// Resets the environments of `request`'s mask, environment i drawing its noise
    /// and random pushes from the NumPy generator `rngs[i]`. Every start is checked
    /// before any environment resets. Returns the batch of the reset environments
    /// only, in index order.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        rngs: Vec<Option<Bound<'py, PyAny>>>,
        request: &ResetRequest,
    ) -> PyResult<BatchTuple<'py>> {
        if request.mask.len() != self.envs.len() {
            return Err(BindError::input(
                "reset_mask",
                request.mask.len(),
                format!("expected length {}", self.envs.len()),
            )
            .into());
        }
        let starts = draw_starts(
            &self.settings,
            &rngs,
            &request.mask,
            request.start,
            &request.pushes,
        )?;
        for &(theta, omega, _) in starts.iter().flatten() {
            limits::initial_condition(theta, omega).map_err(BindError::from)?;
        }
        let model = request
            .model
            .clone()
            .unwrap_or_else(|| self.settings.model.clone());
        let mut outs = Vec::new();
        for (env, start) in self.envs.iter_mut().zip(&starts) {
            if let Some((theta, omega, pushes)) = start {
                outs.push(env.reset(model.clone(), *theta, *omega, pushes)?);
            }
        }
        batch_py(py, &outs, self.settings.obs.dim())
    }

    /// Steps every environment under its row of `actions` (N, 4), except those where
    /// `reset_mask` is true, which restart at the environment's start instead, drawing
    /// their noise and random pushes from their NumPy generators `rngs[i]` (in index
    /// order, before any walker moves); the walkers move in Rust on the pool with the
    /// GIL released.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        reset_mask: PyReadonlyArray1<'py, bool>,
        rngs: Vec<Option<Bound<'py, PyAny>>>,
    ) -> PyResult<BatchTuple<'py>> {
        let n = self.envs.len();
        let a = actions.as_array();
        if a.shape() != [n, 4] {
            return Err(BindError::input(
                "actions",
                format!("shape {:?}", a.shape()),
                format!("expected ({n}, 4)"),
            )
            .into());
        }
        let mask = reset_mask.as_array();
        if mask.len() != n {
            return Err(
                BindError::input("reset_mask", mask.len(), format!("expected length {n}")).into(),
            );
        }
        let mask = mask.to_vec();
        let starts = draw_starts(&self.settings, &rngs, &mask, self.settings.start, &[])?;
        let slots: Vec<Slot> = starts
            .into_iter()
            .enumerate()
            .map(|(i, start)| match start {
                Some((theta, omega, pushes)) => Slot::Reset(theta, omega, pushes),
                None => Slot::Step([a[[i, 0]], a[[i, 1]], a[[i, 2]], a[[i, 3]]]),
            })
            .collect();
        let (pool, settings, envs) = (&self.pool, &self.settings, &mut self.envs);
        let outs = py.detach(move || step_batch(pool, settings, envs, slots))?;
        batch_py(py, &outs, self.settings.obs.dim())
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Threads of the pool.
    #[getter]
    fn num_threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Length of one observation vector.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.settings.obs.dim()
    }

    /// Upper bounds of the action space.
    #[getter]
    fn tau_high(&self) -> [f64; 4] {
        self.settings.tau_high
    }

    /// The step cap: episodes are truncated at heel strike `max_steps`.
    #[getter]
    fn max_steps(&self) -> usize {
        self.settings.rules.max_steps
    }
}

fn params_py<'py>(py: Python<'py>, p: &ModelParams) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(p).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    value_to_py(py, &v)
}

/// The card's default parameters (Table 1) as a nested dict.
#[pyfunction]
fn default_params(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    params_py(py, &ModelParams::default())
}

/// The `qpdw simulate` run: returns a dict with `outcome`, `steps` (a dict of NumPy
/// arrays n, t, theta, omega, x_hip, stumble), the summary values, and with
/// `trajectory` = an interval \[s\] also the sampled trajectory as arrays.
///
/// Every argument is checked first against the bounds of `qpdw simulate` (finite θ with
/// |θ| < π, |ω| ≤ `MAX_ABS_OMEGA`, τ within `MAX_TORQUE` / `MAX_PULSE_DURATION`, 1 ≤
/// `max_steps` ≤ `MAX_SIM_STEPS` (`None`: 50, as the command line), at most
/// `MAX_PUSHES` pushed steps, each ≤ `max_steps`) and, with `trajectory`, at most
/// `MAX_TRAJECTORY_SAMPLES` samples over the longest walk of `max_steps` steps: a value
/// out of range raises `ValueError`, one of the wrong type `TypeError`, naming it.
#[pyfunction]
#[pyo3(signature = (theta, omega, *, tau=None, variant="free", slope=None, max_steps=None, disturb_steps=None, params=None, trajectory=None))]
#[pyo3(
    text_signature = "(theta, omega, *, tau=None, variant='free', slope=None, max_steps=50, disturb_steps=None, params=None, trajectory=None)"
)]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    theta: &Bound<'py, PyAny>,
    omega: &Bound<'py, PyAny>,
    tau: Option<&Bound<'py, PyAny>>,
    variant: &str,
    slope: Option<&Bound<'py, PyAny>>,
    max_steps: Option<&Bound<'py, PyAny>>,
    disturb_steps: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyAny>>,
    trajectory: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let args = simulate_args(
        theta,
        omega,
        tau,
        variant,
        slope,
        max_steps,
        disturb_steps,
        params,
        trajectory,
    )?;
    let (params, spec, interval) = args;
    let out = py
        .detach(|| sim::walk(&params, &spec, interval))
        .map_err(BindError::from)?;
    simulate_py(py, &out)
}

/// The arguments of [`simulate`], every one checked against the bounds of
/// `qpdw simulate` (`limits::simulate`, `limits::tau`, `limits::slope`) and the
/// trajectory budget before anything runs.
#[allow(clippy::too_many_arguments)]
fn simulate_args(
    theta: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
    tau: Option<&Bound<'_, PyAny>>,
    variant: &str,
    slope: Option<&Bound<'_, PyAny>>,
    max_steps: Option<&Bound<'_, PyAny>>,
    disturb_steps: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
    trajectory: Option<&Bound<'_, PyAny>>,
) -> Result<(ModelParams, SimulateSpec, Option<f64>), BindError> {
    let (theta, omega) = start_of(theta, omega)?;
    // `qpdw simulate --max-steps` defaults to 50 as well.
    let max_steps =
        args::opt_count(max_steps, "max_steps", 1, limits::MAX_SIM_STEPS)?.unwrap_or(50);
    let disturb_steps = args::pushes(disturb_steps, max_steps)?;
    limits::simulate(Some((theta, omega)), max_steps, &disturb_steps)?;
    let tau = match tau {
        Some(t) if !t.is_none() => limits::tau(&args::four(t, "tau")?)?,
        _ => ControlVector::ZERO.to_array(),
    };
    let slope = args::opt_real(slope, "slope")?;
    slope.map(limits::slope).transpose()?;
    let interval = args::opt_real(trajectory, "trajectory")?;
    if let Some(dt) = interval {
        bounds::trajectory_interval(dt, max_steps)?;
    }
    let params = match params {
        Some(p) if !p.is_none() => params_from_py(&ModelParams::default(), p)?,
        _ => ModelParams::default(),
    };
    let spec = SimulateSpec {
        variant: variant_of(variant)?,
        accuracy: biped_dynamics::Accuracy::Default,
        start: Start::ThetaOmega { theta, omega },
        slope,
        tau: ControlVector::from_array(tau)?,
        max_steps,
        disturb_steps,
    };
    Ok((params, spec, interval))
}

/// An initial condition (θ, ω): two real numbers within `limits::initial_condition`.
fn start_of(theta: &Bound<'_, PyAny>, omega: &Bound<'_, PyAny>) -> Result<(f64, f64), BindError> {
    let (theta, omega) = (args::real(theta, "theta")?, args::real(omega, "omega")?);
    limits::initial_condition(theta, omega)?;
    Ok((theta, omega))
}

/// A thread count (`None`: one per core): ≥ 1, and cut to the cores available with a
/// `UserWarning`, as `--threads` is (`limits::threads`).
fn threads_of(
    py: Python<'_>,
    threads: Option<&Bound<'_, PyAny>>,
    field: &'static str,
) -> PyResult<Option<usize>> {
    let Some(requested) = args::opt_count(threads, field, 1, usize::MAX)? else {
        return Ok(None);
    };
    let t = limits::threads(requested, limits::available_cores()).map_err(BindError::from)?;
    if t.warning.is_some() {
        let msg = format!(
            "{field}={requested} is more than the {} cores available: using {}",
            t.count, t.count
        );
        let msg = std::ffi::CString::new(msg).expect("no NUL in the message");
        PyErr::warn(py, &py.get_type::<PyUserWarning>(), &msg, 1)?;
    }
    Ok(Some(t.count))
}

fn simulate_py<'py>(py: Python<'py>, out: &sim::Walk) -> PyResult<Bound<'py, PyDict>> {
    let s = &out.summary;
    let d = PyDict::new(py);
    d.set_item("outcome", &out.outcome)?;
    let steps = PyDict::new(py);
    let n: Vec<i64> = s.steps.iter().map(|p| p.n as i64).collect();
    steps.set_item("n", n.into_pyarray(py))?;
    let col = |f: fn(&qpdw_control::StepPoint) -> f64| {
        s.steps.iter().map(f).collect::<Vec<_>>().into_pyarray(py)
    };
    steps.set_item("t", col(|p| p.t))?;
    steps.set_item("theta", col(|p| p.theta))?;
    steps.set_item("omega", col(|p| p.omega))?;
    steps.set_item("x_hip", col(|p| p.x_hip))?;
    steps.set_item(
        "stumble",
        s.steps
            .iter()
            .map(|p| p.stumble)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("steps", steps)?;
    d.set_item("steps_walked", s.steps_walked)?;
    d.set_item("stumbles", s.stumbles)?;
    d.set_item("distance", s.distance)?;
    d.set_item("end_time", s.end_time)?;
    d.set_item("w_act", s.w_act)?;
    d.set_item("w_grav", s.w_grav)?;
    d.set_item("w_dist", s.w_dist)?;
    d.set_item("c_mt", s.c_mt)?;
    d.set_item("impact_loss", s.impact_loss)?;
    d.set_item("pulling_knee_impacts", s.pulling_knee_impacts)?;
    if !out.trajectory.is_empty() {
        d.set_item("trajectory", trajectory_py(py, &out.trajectory)?)?;
    }
    Ok(d)
}

/// Reads one named point of a pose.
type PointOf = fn(&biped_dynamics::Pose) -> [f64; 2];

/// The named points of a pose, by their Python names.
const POINTS: [(&str, PointOf); 8] = [
    ("hip", |p| p.hip),
    ("stance_knee", |p| p.stance_knee),
    ("swing_knee", |p| p.swing_knee),
    ("stance_ankle", |p| p.stance_ankle),
    ("swing_ankle", |p| p.swing_ankle),
    ("stance_centre", |p| p.stance_centre),
    ("swing_centre", |p| p.swing_centre),
    ("contact", |p| p.contact),
];

/// The trajectory samples as arrays: t (K,), q and qd (K, 4), and every named point of
/// the pose (K, 2).
fn trajectory_py<'py>(
    py: Python<'py>,
    tr: &[biped_dynamics::TrajectorySample],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let k = tr.len();
    let mat = |w: usize,
               f: &dyn Fn(&biped_dynamics::TrajectorySample) -> Vec<f64>|
     -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = tr.iter().flat_map(f).collect();
        Ok(numpy::ndarray::Array2::from_shape_vec((k, w), v)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            .into_pyarray(py))
    };
    d.set_item(
        "t",
        tr.iter().map(|s| s.t).collect::<Vec<_>>().into_pyarray(py),
    )?;
    d.set_item("q", mat(4, &|s| s.q.to_vec())?)?;
    d.set_item("qd", mat(4, &|s| s.qd.to_vec())?)?;
    for (name, f) in POINTS {
        d.set_item(name, mat(2, &|s| f(&s.pose).to_vec())?)?;
    }
    Ok(d)
}

/// Times the bare Rust walking step ([`WalkingEpisode::step`], default simulation
/// options) from the environment's default start under `tau`: `episodes` episodes of at
/// most `max_steps` steps. Returns (seconds, steps taken). For the speed comparison in
/// `python/benchmarks/bench.py`.
#[pyfunction]
fn rust_step_timing(
    py: Python<'_>,
    tau: [f64; 4],
    episodes: usize,
    max_steps: usize,
) -> PyResult<(f64, usize)> {
    limits::count("episodes", episodes, 1, limits::MAX_EPISODES).map_err(BindError::from)?;
    limits::count("max-steps", max_steps, 1, limits::MAX_SIM_STEPS).map_err(BindError::from)?;
    let model = ModelParams::default()
        .check(Variant::KneeFree)
        .map_err(BindError::from)?;
    let tau = ControlVector::from_array(tau).map_err(BindError::from)?;
    let c = WalkerEnvConfig::default();
    let run = || -> Result<(f64, usize), BindError> {
        let start = Instant::now();
        let mut steps = 0;
        for _ in 0..episodes {
            let mut ep = WalkingEpisode::new(model.clone(), c.theta0, c.omega0)?;
            for _ in 0..max_steps {
                steps += 1;
                match ep.step(tau) {
                    Ok(qpdw_control::StepResult::Walked(_)) => {}
                    _ => break,
                }
            }
        }
        Ok((start.elapsed().as_secs_f64(), steps))
    };
    Ok(py.detach(run)?)
}

/// The `qpdw train --json` object as JSON text: `preset`'s learner, with the options
/// of `options_json` (a JSON object) laid over its spec, trained on every seed of
/// `seeds` for `episodes` episodes on a pool of `threads` threads (default: one per
/// core; the numbers do not depend on it), with the GIL released; on the walker
/// schedule `schedule_json` (JSON text of a schedule, laid over `params`) and from the
/// checkpoint `init_from` if given. The arguments are checked as [`check_run`] does.
#[pyfunction]
#[pyo3(signature = (preset, seeds, episodes, accuracy="default", threads=None, params=None, options_json="{}", schedule_json=None, init_from=None))]
#[allow(clippy::too_many_arguments)]
fn train_json(
    py: Python<'_>,
    preset: &str,
    seeds: &Bound<'_, PyAny>,
    episodes: &Bound<'_, PyAny>,
    accuracy: &str,
    threads: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
    options_json: &str,
    schedule_json: Option<&str>,
    init_from: Option<std::path::PathBuf>,
) -> PyResult<String> {
    let (seeds, episodes, threads) = check_run(py, seeds, episodes, threads, 1)?;
    let options = options_of(options_json)?;
    let schedule = schedule_json.map(crate::train::schedule_of).transpose()?;
    let args = crate::train::TrainRequest {
        params: match params {
            Some(p) if !p.is_none() => params_from_py(&ModelParams::default(), p)?,
            _ => ModelParams::default(),
        },
        preset: preset.to_string(),
        seeds,
        episodes,
        accuracy: accuracy.to_string(),
        options,
        schedule,
        init_from,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot build the thread pool: {e}")))?;
    train_until_interrupted(py, &pool, &args)
}

/// How often a training call asks Python whether a signal (Ctrl-C) arrived.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// Trains on `pool` with the GIL released while this thread asks Python for signals
/// every [`SIGNAL_POLL`] (`Python::check_signals`, which runs the handlers: only the
/// main thread sees them). A signal whose handler raises (Ctrl-C's
/// `KeyboardInterrupt`) asks the training to stop between episodes; the exception is
/// raised once the seeds have stopped, and nothing is returned. Nothing is written, so
/// nothing is left half done.
fn train_until_interrupted(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    args: &crate::train::TrainRequest,
) -> PyResult<String> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = AtomicBool::new(false);
    let (result, raised) = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = std::sync::mpsc::channel();
            let stop = &stop;
            let worker = scope.spawn(move || {
                let out = pool.install(|| {
                    crate::train::train_json_until(args, &|| stop.load(Ordering::Relaxed))
                });
                let _ = done.send(());
                out
            });
            let mut raised: Option<PyErr> = None;
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                finished.recv_timeout(SIGNAL_POLL)
            {
                if raised.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            let result = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (result, raised)
        })
    });
    match raised {
        Some(e) => Err(e),
        None => Ok(result?),
    }
}

/// Everything [`train_json`] checks before it trains, for `qpdw.sweep` to ask of every
/// preset before a Ray task is submitted: the preset, the accuracy, the parameters,
/// the options (as `options_json`), the schedule (as `schedule_json`, against a run of
/// `episodes`) and the warm start's checkpoint `init_from`, each error naming its
/// argument.
#[pyfunction]
#[pyo3(signature = (preset, accuracy="default", params=None, options_json="{}", schedule_json=None, episodes=1, init_from=None))]
fn check_train(
    preset: &str,
    accuracy: &str,
    params: Option<&Bound<'_, PyAny>>,
    options_json: &str,
    schedule_json: Option<&str>,
    episodes: usize,
    init_from: Option<std::path::PathBuf>,
) -> PyResult<()> {
    let options = options_of(options_json)?;
    let params = match params {
        Some(p) if !p.is_none() => params_from_py(&ModelParams::default(), p)?,
        _ => ModelParams::default(),
    };
    let schedule = schedule_json.map(crate::train::schedule_of).transpose()?;
    let changes = crate::train::Changes {
        schedule: schedule.as_ref(),
        episodes,
        init_from: init_from.as_deref(),
    };
    crate::train::check_train(&params, preset, accuracy, &options, changes)?;
    Ok(())
}

/// A learning run's size, checked as `qpdw train` checks it before any work: `seeds`
/// a sequence of 1 … `MAX_SEEDS` ints in [0, 2⁶⁴) (a longer one is refused before it
/// is read to the end), `episodes` 1 … `MAX_EPISODES`, seeds × episodes × `presets` ≤
/// `MAX_TOTAL_EPISODES`, `threads` ≥ 1 and cut to the cores available (with a
/// `UserWarning`). Returns (seeds, episodes, threads).
#[pyfunction]
#[pyo3(signature = (seeds, episodes, threads=None, presets=1))]
fn check_run(
    py: Python<'_>,
    seeds: &Bound<'_, PyAny>,
    episodes: &Bound<'_, PyAny>,
    threads: Option<&Bound<'_, PyAny>>,
    presets: usize,
) -> PyResult<(Vec<u64>, usize, Option<usize>)> {
    if seeds.is_instance_of::<pyo3::types::PyInt>() {
        return Err(BindError::wrong_type(
            "seeds",
            args::repr(seeds),
            "a sequence of seeds, e.g. range(16)",
        )
        .into());
    }
    let seeds = args::items(seeds, "seeds", "seeds", limits::MAX_SEEDS)?
        .iter()
        .map(|s| args::seed(s, "seeds"))
        .collect::<Result<Vec<u64>, _>>()?;
    let episodes = args::count(episodes, "episodes", 1, limits::MAX_EPISODES)?;
    limits::train(seeds.len(), episodes, 0, presets).map_err(BindError::from)?;
    let threads = threads_of(py, threads, "threads")?;
    Ok((seeds, episodes, threads))
}

/// `preset`'s learner spec with the options of `options_json` laid over it, as JSON
/// text (the options `train` would train with; an invalid option raises `ValueError`).
#[pyfunction]
#[pyo3(signature = (preset, options_json="{}"))]
fn learner_spec_json(preset: &str, options_json: &str) -> PyResult<String> {
    let options = options_of(options_json)?;
    let spec = crate::train::spec_with_options(crate::train::preset_of(preset)?, &options)?;
    serde_json::to_string(&spec).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The JSON object `options_json` as a map.
fn options_of(options_json: &str) -> Result<serde_json::Map<String, serde_json::Value>, BindError> {
    match serde_json::from_str(options_json) {
        Ok(serde_json::Value::Object(map)) => Ok(map),
        Ok(_) => Err(BindError::input(
            "options",
            options_json,
            "expected a JSON object",
        )),
        Err(e) => Err(BindError::input(
            "options",
            options_json,
            format!("not a JSON object of options: {e}"),
        )),
    }
}

/// The names of the learner presets, in report order.
#[pyfunction]
fn preset_names() -> Vec<&'static str> {
    qpdw_experiments::learning::Preset::ALL
        .iter()
        .map(|p| p.name())
        .collect()
}

/// The extension module.
#[pymodule]
fn _qpdw(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let c = WalkerEnvConfig::default();
    m.add("TAU_HIGH", TAU_HIGH)?;
    m.add("COMPONENT_NAMES", COMPONENT_NAMES)?;
    m.add("THETA0", c.theta0)?;
    m.add("OMEGA0", c.omega0)?;
    m.add("MAX_STEPS", c.max_steps)?;
    m.add("FULL_OBS_DIM", crate::core::FULL_OBS_DIM)?;
    m.add("MAX_SIM_STEPS", limits::MAX_SIM_STEPS)?;
    m.add("MAX_PUSHES", limits::MAX_PUSHES)?;
    m.add("MAX_ABS_OMEGA", limits::MAX_ABS_OMEGA)?;
    m.add("MAX_TORQUE", limits::MAX_TORQUE)?;
    m.add("MAX_PULSE_DURATION", limits::MAX_PULSE_DURATION)?;
    m.add("MAX_VECTOR_ENVS", bounds::MAX_VECTOR_ENVS)?;
    m.add("MAX_VECTOR_ENV_STEPS", bounds::MAX_VECTOR_ENV_STEPS)?;
    m.add("MAX_TRAJECTORY_SAMPLES", bounds::MAX_TRAJECTORY_SAMPLES)?;
    m.add("RESET_OPTIONS", RESET_OPTIONS)?;
    m.add("MAX_SEEDS", limits::MAX_SEEDS)?;
    m.add("MAX_EPISODES", limits::MAX_EPISODES)?;
    m.add("MAX_TOTAL_EPISODES", limits::MAX_TOTAL_EPISODES)?;
    m.add_function(wrap_pyfunction!(check_run, m)?)?;
    m.add_class::<EnvConfig>()?;
    m.add_class::<ResetRequest>()?;
    m.add_class::<WalkerCore>()?;
    m.add_class::<VectorCore>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add_function(wrap_pyfunction!(rust_step_timing, m)?)?;
    m.add_function(wrap_pyfunction!(train_json, m)?)?;
    m.add_function(wrap_pyfunction!(check_train, m)?)?;
    m.add_function(wrap_pyfunction!(preset_names, m)?)?;
    m.add_function(wrap_pyfunction!(learner_spec_json, m)?)?;
    Ok(())
}
