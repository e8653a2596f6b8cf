"""The single Gymnasium environment :class:`KneeWalkerEnv`."""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _qpdw, render

#: Keys accepted in ``reset(options=...)``.
RESET_OPTIONS = frozenset({"theta", "omega", "slope", "params", "disturb_steps"})


def observation_space(full_obs: bool) -> spaces.Box:
    """(θ_n, ω_n), or with ``full_obs`` also the post-impact segment angles q and rates q̇."""
    # Unbounded: after a fall the legs may have swung round to any angle.
    dim = _qpdw.FULL_OBS_DIM if full_obs else 2
    return spaces.Box(low=-np.inf, high=np.inf, shape=(dim,), dtype=np.float64)


def action_space(tau_high) -> spaces.Box:
    """The four τ components, each in [0, tau_high]."""
    return spaces.Box(low=0.0, high=np.asarray(tau_high, dtype=np.float64), dtype=np.float64)


def check_noise(init_noise) -> tuple[float, float]:
    """The half-widths (θ [rad], ω [rad/s]) of the uniform initial-state noise: two
    finite numbers >= 0, θ's below π and ω's at most :data:`qpdw.MAX_ABS_OMEGA`."""
    return _qpdw.check_init_noise(init_noise)


def check_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """The reset options, rejecting unknown keys."""
    if options is not None and not isinstance(options, Mapping):
        raise TypeError(f"invalid `options` = {options!r:.200}: expected a dict")
    opts = dict(options or {})
    unknown = set(opts) - RESET_OPTIONS - {"reset_mask"}
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {sorted(map(repr, unknown))!s:.300}; expected {sorted(RESET_OPTIONS)}"
        )
    return opts


def check_start(opts: dict[str, Any], theta0: float, omega0: float) -> tuple[float, float]:
    """The episode's (θ, ω) before the noise: the options' or the environment's, within
    the command line's range (finite, |θ| < π, |ω| <= :data:`qpdw.MAX_ABS_OMEGA`)."""
    return _qpdw.check_start(opts.get("theta", theta0), opts.get("omega", omega0))


def check_push_probability(p) -> float:
    """The per-step push probability, in [0, 1]."""
    if isinstance(p, (bool, np.bool_)) or not isinstance(p, numbers.Real):
        raise TypeError(f"invalid `push_probability` = {p!r:.200}: expected a number in [0, 1]")
    x = float(p)
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"invalid `push_probability` = {x}: must be in [0, 1]")
    return x


def check_disturb_steps(steps, max_steps: int) -> list[int]:
    """The explicitly pushed steps of ``reset(options={"disturb_steps": ...})``: at most
    :data:`qpdw.MAX_PUSHES` step indices 0 ≤ n ≤ ``max_steps`` (step n starts at heel
    strike n; 0 is the first), as ``qpdw simulate --disturb-steps``."""
    return _qpdw.check_disturb_steps(steps, max_steps)


def draw_pushes(rng: np.random.Generator, probability: float, max_steps: int, steps) -> list[int]:
    """The pushed steps of one episode: ``steps`` and, with ``probability`` > 0, each of
    the steps 0 … max_steps − 1 with that probability (``max_steps`` uniforms drawn from
    ``rng`` at the reset, after the start's noise; nothing drawn when it is 0)."""
    pushed = set(check_disturb_steps(steps, max_steps))
    if probability > 0.0:
        pushed.update(int(n) for n in np.flatnonzero(rng.random(max_steps) < probability))
    return sorted(pushed)


def draw_start(rng: np.random.Generator, theta: float, omega: float, noise) -> tuple[float, float]:
    """(θ, ω) plus uniform noise of half-widths ``noise``; draws nothing when it is off."""
    if noise[0] > 0.0 or noise[1] > 0.0:
        u = rng.uniform(-1.0, 1.0, size=2)
        theta = theta + noise[0] * u[0]
        omega = omega + noise[1] * u[1]
    return float(theta), float(omega)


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

    def __init__(
        self,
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
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"invalid `render_mode` = {render_mode!r}: expected None or 'rgb_array'")
        self.render_mode = render_mode
        self._core = _qpdw.WalkerCore(params, variant, max_steps, tau_high, full_obs, regularity, out_of_bounds)
        self.action_space = action_space(self._core.tau_high)
        self.observation_space = observation_space(full_obs)
        self.theta0, self.omega0 = _qpdw.check_start(theta, omega)
        self.init_noise = check_noise(init_noise)
        self.push_probability = check_push_probability(push_probability)
        self.max_steps = self._core.max_steps

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts an episode at (θ, ω) (the constructor's, or ``options``), plus the noise,
        with its pushed steps."""
        super().reset(seed=seed)
        opts = check_options(options)
        theta, omega = draw_start(self.np_random, *check_start(opts, self.theta0, self.omega0), self.init_noise)
        pushes = draw_pushes(self.np_random, self.push_probability, self.max_steps, opts.get("disturb_steps"))
        return self._core.reset(theta, omega, opts.get("params"), opts.get("slope"), pushes)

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
