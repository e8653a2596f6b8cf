"""Quasi-passive dynamic walking (Shibata et al. 2007) from Python.

The kneed round-foot biped of the ``qpdw`` Rust workspace as a Gymnasium environment:
one environment step is one walking step under one control vector
τ = (τ_HipAmp, τ_HipDur, τ_KneFlx, τ_KneExt); the simulation itself runs in Rust.

- :class:`KneeWalkerEnv` — the ``gymnasium.Env``, registered as ``qpdw/KneeWalker-v0``
  when this package is imported;
- :class:`KneeWalkerVectorEnv` — ``num_envs`` walkers stepped together in Rust on a
  thread pool, with the GIL released;
- :func:`simulate` — the ``qpdw simulate`` run (step records and, optionally, the
  sampled trajectory as NumPy arrays);
- :func:`default_params` — the model's default parameters as the dict that ``params``
  arguments accept (missing keys keep these defaults);
- :func:`train` — the project's learners from Python: the ``qpdw train --json`` object,
  with learner options by keyword (:func:`learner_spec` shows them);
- :func:`sweep` — presets × seeds, one row each, as Ray tasks when Ray is initialised.

Every argument is checked in Rust before any work against the bounds of the command
line (``qpdw_experiments::limits``) and the binding's own (``qpdw-py``'s ``bounds``;
the ``MAX_*`` constants here): a value out of range raises
``ValueError``, a value of the wrong type ``TypeError``, each naming the argument, the
value and the allowed range (docs/reliability.md, "The Python binding").
"""

import gymnasium as gym

from . import _qpdw
from ._qpdw import (
    COMPONENT_NAMES,
    MAX_ABS_OMEGA,
    MAX_EPISODES,
    MAX_PULSE_DURATION,
    MAX_PUSHES,
    MAX_SEEDS,
    MAX_SIM_STEPS,
    MAX_STEPS,
    MAX_TORQUE,
    MAX_TOTAL_EPISODES,
    MAX_TRAJECTORY_SAMPLES,
    MAX_VECTOR_ENV_STEPS,
    MAX_VECTOR_ENVS,
    OMEGA0,
    TAU_HIGH,
    THETA0,
    default_params,
    simulate,
)
from .env import KneeWalkerEnv
from .training import PRESETS, learner_spec, sweep, train
from .vector import KneeWalkerVectorEnv

ENV_ID = "qpdw/KneeWalker-v0"

__all__ = [
    "COMPONENT_NAMES",
    "ENV_ID",
    "MAX_ABS_OMEGA",
    "MAX_EPISODES",
    "MAX_PULSE_DURATION",
    "MAX_PUSHES",
    "MAX_SEEDS",
    "MAX_SIM_STEPS",
    "MAX_STEPS",
    "MAX_TORQUE",
    "MAX_TOTAL_EPISODES",
    "MAX_TRAJECTORY_SAMPLES",
    "MAX_VECTOR_ENV_STEPS",
    "MAX_VECTOR_ENVS",
    "OMEGA0",
    "PRESETS",
    "TAU_HIGH",
    "THETA0",
    "KneeWalkerEnv",
    "KneeWalkerVectorEnv",
    "default_params",
    "learner_spec",
    "register_envs",
    "simulate",
    "sweep",
    "train",
]


def register_envs() -> None:
    """Registers ``qpdw/KneeWalker-v0`` (single and vector entry points) once."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="qpdw.env:KneeWalkerEnv",
            vector_entry_point="qpdw.vector:KneeWalkerVectorEnv",
        )


register_envs()
