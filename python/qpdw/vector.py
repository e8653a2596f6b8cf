"""The native vector environment :class:`KneeWalkerVectorEnv`."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _qpdw
from .env import action_space, env_config, observation_space, with_config_signature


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

    @with_config_signature
    def __init__(
        self,
        num_envs: int,
        *,
        num_threads: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **config,
    ) -> None:
        """``config``: the keyword arguments of :func:`qpdw.env.env_config`, as
        :class:`~qpdw.KneeWalkerEnv` takes them."""
        if render_mode is not None:
            raise ValueError(f"invalid `render_mode` = {render_mode!r}: this environment does not render")
        self.render_mode = None
        cfg = env_config(**config)
        self._core = _qpdw.VectorCore(num_envs, cfg, num_threads)
        self.num_envs = self._core.num_envs
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.single_action_space = action_space(self._core.tau_high)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = observation_space(self._core.obs_dim)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.theta0, self.omega0 = cfg.start
        self.init_noise = cfg.init_noise
        self.push_probability = cfg.push_probability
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
        """The random generators of the sub-environments (their noise and random pushes)."""
        return tuple(self._rng(i) for i in range(self.num_envs))

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        return self._rngs[i]

    def _generators(self, mask: np.ndarray) -> list[np.random.Generator | None]:
        """The generators of the environments where ``mask`` is set (``None`` elsewhere):
        Rust draws each one's noise and random pushes from its own."""
        return [self._rng(i) if m else None for i, m in enumerate(mask)]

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
        request = self._core.reset_options(options)
        select = request.mask
        for i, s in enumerate(seeds):
            if s is not None and select[i]:
                self._rngs[i], _ = seeding.np_random(s)
        obs, _, _, _, info = self._core.reset(self._generators(select), request)
        self._started = True
        self._autoreset[select] = False
        if not request.masked:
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
        obs, reward, terminated, truncated, info = self._core.step(actions, mask, self._generators(mask))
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
        request = self._core.reset_options({"reset_mask": done})
        r_obs, _, _, _, r_info = self._core.reset(self._generators(done), request)
        obs[done] = r_obs
        for key, values in self._infos(r_info, done).items():
            if not key.startswith("_"):
                infos[key][done] = values[done]
        return {"final_obs": final_obs, "_final_obs": done.copy(), "final_info": final_info, "_final_info": done.copy(), **infos}
