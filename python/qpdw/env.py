"""The single Gymnasium environment :class:`KneeWalkerEnv`."""

from __future__ import annotations

import inspect
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _qpdw, render

#: Keys accepted in ``reset(options=...)`` (the vector environment also takes
#: ``reset_mask``); the options are read and checked in Rust.
RESET_OPTIONS = frozenset(_qpdw.RESET_OPTIONS)


def env_config(
    *,
    params: dict | None = None,
    variant: str = "free",
    max_steps: int = _qpdw.MAX_STEPS,
    theta: float = _qpdw.THETA0,
    omega: float = _qpdw.OMEGA0,
    tau_high=None,
    full_obs: bool = False,
    init_noise=(0.0, 0.0),
    regularity: float = 1.0,
    out_of_bounds: str = "clip",
    push_probability: float = 0.0,
) -> _qpdw.EnvConfig:
    """The settings of :class:`KneeWalkerEnv` and :class:`~qpdw.KneeWalkerVectorEnv`,
    the keyword arguments both take: read and checked in Rust, each error naming the
    argument (``ValueError`` out of range, ``TypeError`` of the wrong type).

    - ``params``: a card-§10 dict laid over :func:`qpdw.default_params`;
    - ``variant``: ``"free"`` or ``"locked"``;
    - ``max_steps``: the step cap (1 … :data:`qpdw.MAX_SIM_STEPS`);
    - ``theta``, ``omega``: the start (finite, |θ| < π, |ω| ≤ :data:`qpdw.MAX_ABS_OMEGA`);
    - ``tau_high``: the action box's upper bounds (default :data:`qpdw.TAU_HIGH`);
    - ``full_obs``: also observe the segment angles and rates;
    - ``init_noise``: half-widths (dθ, dω) of the uniform noise on every start (dθ < π,
      dω ≤ :data:`qpdw.MAX_ABS_OMEGA`; off by default);
    - ``regularity``: κ of the reward (finite, ≥ 0);
    - ``out_of_bounds``: ``"clip"`` or ``"raise"`` for actions outside the box;
    - ``push_probability``: the probability in [0, 1] that a step is pushed.

    The noise and the random pushes are the Rust ``WalkerEnv``'s own
    (``qpdw_control::Randomization``), drawn from the environment's ``np_random``.
    """
    return _qpdw.EnvConfig(
        params=params,
        variant=variant,
        max_steps=max_steps,
        theta=theta,
        omega=omega,
        tau_high=tau_high,
        full_obs=full_obs,
        init_noise=init_noise,
        regularity=regularity,
        out_of_bounds=out_of_bounds,
        push_probability=push_probability,
    )


def with_config_signature(init):
    """``init`` (an ``__init__(self, ..., **config)``) shown with :func:`env_config`'s
    keyword arguments in place of ``**config``, before its own keyword-only ones, so
    that ``help()`` and ``inspect.signature`` list every argument."""
    own = inspect.signature(init)
    rest = [p for p in own.parameters.values() if p.kind is not p.VAR_KEYWORD]
    positional = [p for p in rest if p.kind is not p.KEYWORD_ONLY]
    keyword = [p for p in rest if p.kind is p.KEYWORD_ONLY]
    config = list(inspect.signature(env_config).parameters.values())
    init.__signature__ = own.replace(parameters=positional + config + keyword)
    return init


def observation_space(dim: int) -> spaces.Box:
    """(θ_n, ω_n) (``dim`` 2), or with ``full_obs`` also the post-impact segment angles
    q and rates q̇ (``dim`` :data:`_qpdw.FULL_OBS_DIM`)."""
    # Unbounded: after a fall the legs may have swung round to any angle.
    return spaces.Box(low=-np.inf, high=np.inf, shape=(dim,), dtype=np.float64)


def action_space(tau_high) -> spaces.Box:
    """The four τ components, each in [0, tau_high]."""
    return spaces.Box(low=0.0, high=np.asarray(tau_high, dtype=np.float64), dtype=np.float64)


class KneeWalkerEnv(gym.Env):
    """The kneed round-foot walker of Shibata et al. (2007), one walking step per env step.

    - **action**: τ = (τ_HipAmp [N·m], τ_HipDur [s], τ_KneFlx [N·m], τ_KneExt [N·m]),
      a ``Box`` from 0 to ``tau_high`` (default :data:`qpdw.TAU_HIGH` = (5, 1, 5, 5)).
      A finite action outside it is clipped into it (``info["action_clipped"]`` is then
      true), as Gymnasium's environments with actuator limits do; with
      ``out_of_bounds="raise"`` it raises ``ValueError`` naming the component instead.
      NaN, ±inf and a wrong shape always raise ``ValueError``.
    - **observation**: (θ_n, ω_n) right after heel strike n; with ``full_obs=True`` also
      the segment angles q₀…q₃ and rates q̇₀…q̇₃ (stance shank, stance thigh, swing thigh,
      swing shank).
    - **reward**: eq. (8), r_n = θ_{n+1}·exp(−κ(θ_{n+1} − θ_n)²) with the regularity
      weight κ = ``regularity`` (default 1, the paper's); 0 on a failure. The transition
      is the Rust learner's own (``qpdw_control::TransitionRules``).
    - **terminated** on any failure (fall, stance lift-off, ..., or a numerical
      breakdown), **truncated** at heel strike ``max_steps`` (default 20, the paper's).
    - **info**: ``outcome`` (``walking``, ``max_steps``, the failure's name, or ``reset``),
      ``n``, ``t``, ``step_time`` [s], ``stumble``, ``distance`` [m] and ``w_act`` [J]
      since the episode start, ``step_w_act`` [J], ``action_clipped``, ``pushed``.
    - **pushes**: the paper's hip push (−1 N·m for 0.1 s from 0.4 s into the step) on
      the steps of ``reset(options={"disturb_steps": [...]})`` (step n starts at heel
      strike n; 0 is the first step) and, with ``push_probability=p``, on each step
      with probability p, drawn at the reset from ``self.np_random``.
      ``info["pushed"]`` says whether the step just taken was a pushed one.

    ``reset(seed=..., options={"theta": ..., "omega": ..., "slope": ..., "params": {...},
    "disturb_steps": [...]})``
    overrides the start and the model for that episode (``params`` is laid over the
    environment's). ``init_noise=(dθ, dω)`` adds uniform noise of these half-widths to
    every start, drawn from ``self.np_random`` (so seeded by ``reset(seed=...)``); it is
    off by default, and the environment is then deterministic.

    ``render_mode="rgb_array"``: :meth:`render` draws the walker (a 240 × 320 RGB array)
    in the state of the last observation, one frame per walking step; for the motion
    within a step use :func:`qpdw.simulate` with ``trajectory=``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    @with_config_signature
    def __init__(self, *, render_mode: str | None = None, **config) -> None:
        """``config``: the keyword arguments of :func:`env_config`."""
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"invalid `render_mode` = {render_mode!r}: expected None or 'rgb_array'")
        self.render_mode = render_mode
        cfg = env_config(**config)
        self._core = _qpdw.WalkerCore(cfg)
        self.action_space = action_space(self._core.tau_high)
        self.observation_space = observation_space(self._core.obs_dim)
        self.theta0, self.omega0 = cfg.start
        self.init_noise = cfg.init_noise
        self.push_probability = cfg.push_probability
        self.max_steps = self._core.max_steps

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts an episode at (θ, ω) (the constructor's, or ``options``), plus the noise,
        with its pushed steps (all read, checked and drawn in Rust)."""
        super().reset(seed=seed)
        return self._core.reset(self.np_random, options)

    def step(self, action):
        """One walking step under τ = ``action``."""
        return self._core.step(action)

    def render(self):
        """The walker as an RGB array (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode != "rgb_array":
            return None
        pose = self._core.pose()
        if pose is None:
            raise RuntimeError("render() called before reset(): call reset() first")
        return render.draw(pose)

    @property
    def params(self) -> dict:
        """The environment's model parameters (as a dict)."""
        return self._core.params
