"""The native vector environment :class:`KneeWalkerVectorEnv`."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _qpdw
from .env import (
    action_space,
    check_noise,
    check_options,
    check_push_probability,
    check_start,
    draw_pushes,
    draw_start,
    observation_space,
)


def _object_array(values) -> np.ndarray:
    a = np.empty(len(values), dtype=object)
    a[:] = values
    return a


class KneeWalkerVectorEnv(VectorEnv):
    """``num_envs`` :class:`~qpdw.KneeWalkerEnv` walkers stepped together in Rust.

    Every ``step`` hands all actions to Rust at once; the walkers move on a rayon pool
    of ``num_threads`` threads (default: one per core) with the GIL released. The
    results are those of ``gymnasium.vector.SyncVectorEnv`` over ``num_envs``
    ``KneeWalkerEnv`` with the same arguments and seeds, step for step: the same
    observations, rewards, flags and info dicts (``info[key]`` an array over the
    environments, ``info["_key"]`` its mask), and the same autoreset
    (``autoreset_mode`` ``NEXT_STEP`` (default), ``SAME_STEP`` or ``DISABLED``, as
    Gymnasium defines them). ``reset(seed=s)`` seeds environment i with ``s + i``.
    Actions are clipped into the box as in the single environment (``out_of_bounds``),
    and pushes (``push_probability``, ``reset(options={"disturb_steps": ...})``) are
    drawn from each sub-environment's own generator, as N single environments would.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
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
        num_threads: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"invalid `render_mode` = {render_mode!r}: this environment does not render")
        self.render_mode = None
        self._core = _qpdw.VectorCore(
            num_envs, params, variant, max_steps, tau_high, full_obs, num_threads, regularity, out_of_bounds
        )
        self.num_envs = self._core.num_envs
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.single_action_space = action_space(self._core.tau_high)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = observation_space(full_obs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.theta0, self.omega0 = _qpdw.check_start(theta, omega)
        self.init_noise = check_noise(init_noise)
        self.push_probability = check_push_probability(push_probability)
        self.max_steps = self._core.max_steps
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False
        self._obs = np.zeros(self.observation_space.shape)

    @property
    def num_threads(self) -> int:
        """Threads of the Rust pool."""
        return self._core.num_threads

    @property
    def sub_np_random(self) -> tuple[np.random.Generator, ...]:
        """The random generators of the sub-environments (initial-state noise)."""
        return tuple(self._rng(i) for i in range(self.num_envs))

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        return self._rngs[i]

    def _starts(self, mask: np.ndarray, theta: float, omega: float) -> np.ndarray:
        """Initial conditions; noise is drawn (in index order) only where ``mask`` is set."""
        starts = np.empty((self.num_envs, 2))
        starts[:] = (theta, omega)
        for i in np.flatnonzero(mask):
            starts[i] = draw_start(self._rng(i), theta, omega, self.init_noise)
        return starts

    def _pushes(self, mask: np.ndarray, steps=None) -> list[list[int]]:
        """The pushed steps of the episodes starting where ``mask`` is set (drawn after
        their noise, from each one's generator)."""
        return [
            draw_pushes(self._rng(i), self.push_probability, self.max_steps, steps) if mask[i] else []
            for i in range(self.num_envs)
        ]

    def _infos(self, info: dict[str, Any], mask: np.ndarray | None = None) -> dict[str, Any]:
        """The Rust info columns as Gymnasium's vector info (values and ``_key`` masks)."""
        out: dict[str, Any] = {}
        for key, values in info.items():
            if key == "outcome":
                values = _object_array(values)
            if mask is not None:
                full = np.full(self.num_envs, None, dtype=object) if values.dtype == object else np.zeros(self.num_envs, dtype=values.dtype)
                full[mask] = values
                values = full
            out[key] = values
            out[f"_{key}"] = np.ones(self.num_envs, dtype=np.bool_) if mask is None else mask.copy()
        return out

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Resets every environment (or those of ``options["reset_mask"]``)."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            if isinstance(seed, (str, bytes)) or not hasattr(seed, "__iter__"):
                raise TypeError(f"invalid `seed` = {seed!r:.200}: expected an int or a list of num_envs seeds")
            seeds = list(itertools.islice(seed, self.num_envs + 1))
            if len(seeds) != self.num_envs:
                raise ValueError(f"invalid `seed`: expected {self.num_envs} seeds, got {len(seeds)}")
        opts = check_options(options)
        mask = opts.pop("reset_mask", None)
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError("invalid `reset_mask`: expected a bool array of shape (num_envs,) with a True value")
        for i, s in enumerate(seeds):
            if s is not None and (mask is None or mask[i]):
                self._rngs[i], _ = seeding.np_random(s)
        select = np.ones(self.num_envs, dtype=np.bool_) if mask is None else mask
        starts = self._starts(select, *check_start(opts, self.theta0, self.omega0))
        pushes = self._pushes(select, opts.get("disturb_steps"))
        obs, _, _, _, info = self._core.reset(starts, select, opts.get("params"), opts.get("slope"), pushes)
        self._started = True
        self._autoreset[select] = False
        if mask is None:
            self._obs = obs
            return obs.copy(), self._infos(info)
        self._obs[select] = obs
        return self._obs.copy(), self._infos(info, select)

    def step(self, actions):
        """Steps every walker (autoresetting as ``autoreset_mode`` says)."""
        if not self._started:
            raise RuntimeError("step() called before reset(): call reset() first")
        actions = self._actions(actions)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            mask = self._autoreset
        else:
            mask = np.zeros(self.num_envs, dtype=np.bool_)
        starts = self._starts(mask, self.theta0, self.omega0)
        pushes = self._pushes(mask)
        obs, reward, terminated, truncated, info = self._core.step(actions, mask, starts, pushes)
        infos = self._infos(info)
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            infos = self._same_step_reset(obs, infos, done)
        self._autoreset = done
        self._obs = obs
        return obs.copy(), reward, terminated, truncated, infos

    def _actions(self, actions) -> np.ndarray:
        """The actions as a float array of shape (num_envs, 4): a real dtype (float or
        int; not complex, bool, str or object), else ``TypeError``; another shape,
        ``ValueError``."""
        try:
            a = np.asarray(actions)
        except (TypeError, ValueError) as e:
            raise ValueError(f"invalid `actions`: {e}") from None
        if a.dtype.kind not in "fiu":
            raise TypeError(f"invalid `actions` of dtype {a.dtype}: expected real numbers (a float or int dtype)")
        if a.shape != (self.num_envs, 4):
            raise ValueError(f"invalid `actions` of shape {a.shape}: expected ({self.num_envs}, 4), one row per environment")
        return a.astype(np.float64, copy=False)

    def _same_step_reset(self, obs: np.ndarray, infos: dict[str, Any], done: np.ndarray) -> dict[str, Any]:
        """SAME_STEP: the ended environments restart now; their last step goes to
        ``final_obs`` / ``final_info``, and the reset's info replaces theirs."""
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = obs[i].copy()
        final_info: dict[str, Any] = {}
        for key, values in infos.items():
            if key.startswith("_"):
                continue
            kept = np.full(self.num_envs, None, dtype=object) if values.dtype == object else np.zeros(self.num_envs, dtype=values.dtype)
            kept[done] = values[done]
            final_info[key], final_info[f"_{key}"] = kept, done.copy()
        starts = self._starts(done, self.theta0, self.omega0)
        r_obs, _, _, _, r_info = self._core.reset(starts, done, None, None, self._pushes(done))
        obs[done] = r_obs
        for key, values in self._infos(r_info, done).items():
            if not key.startswith("_"):
                infos[key][done] = values[done]
        return {"final_obs": final_obs, "_final_obs": done.copy(), "final_info": final_info, "_final_info": done.copy(), **infos}
