"""Training from Python: :func:`train` (the ``qpdw train --json`` run) and :func:`sweep`
(presets × seeds, in-process or as Ray tasks)."""

from __future__ import annotations

import itertools
import json
import sys
from collections.abc import Iterable
from typing import Any

import numpy as np

from . import _qpdw

#: The learner presets, in report order (``qpdw train --preset``).
PRESETS = tuple(_qpdw.preset_names())
#: Most presets of one :func:`sweep` (as ``qpdw report``).
MAX_PRESETS = 64


def _json_value(o):
    """NumPy scalars and arrays as plain JSON values."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"{type(o).__name__} is not a JSON value")


def _options_json(options: dict[str, Any]) -> str:
    """The learner options as one JSON object, naming an option that is not JSON."""
    for key, value in options.items():
        try:
            json.dumps(value, allow_nan=False, default=_json_value)
        except (TypeError, ValueError) as e:
            raise ValueError(f"invalid learner option `{key:.200}` = {value!r:.200}: {e}") from None
    return json.dumps(options, allow_nan=False, default=_json_value)


def learner_spec(preset: str = "stable", **options) -> dict:
    """The learner spec (the Rust ``LearnerSpec``) that :func:`train` would use for
    ``preset`` with these ``options``: the way to see every option's name and value."""
    return json.loads(_qpdw.learner_spec_json(preset, _options_json(options)))


def train(
    preset: str = "stable",
    seeds: Iterable[int] = range(16),
    episodes: int = 500,
    accuracy: str = "default",
    threads: int | None = None,
    params: dict | None = None,
    **options,
) -> dict:
    """Trains ``preset``'s learner on every seed and returns the object that
    ``qpdw train --json`` prints (``preset``, ``episodes``, and per seed in the order
    given: ``seed``, the returned ``tau``, ``first_success``, ``steps``, ``attractor``
    (``{"kind": "periodic" | "aperiodic" | "unsettled", "period": p or None}``: what the
    returned τ's walk settles on), ``spectral_radius`` and ``recovery`` (both ``None``
    unless that walk is periodic: a chaotic walk is not a stable gait), …), with the
    same numbers bit for bit.

    The run is the command's own library function: the learning episodes start at
    stage 1's (θˢ, ωˢ) of ``params`` (a card-§10 dict over the defaults, as the CLI's
    ``--params``), simulated at ``accuracy`` (``"default"`` or ``"training"``). Seeds
    train in parallel on ``threads`` threads (default: one per core; the numbers do not
    depend on it) with the GIL released. Nothing is written to disk.

    ``options`` set fields of the preset's learner spec (see :func:`learner_spec`): a
    top-level field (``regularity=2.0``), a group as a dict laid over the preset's
    (``learner={"alpha_p": 0.2}``, ``selection={"every": 5}``), or a dotted path
    (``**{"learner.alpha_p": 0.2}``). An unknown field, a wrong type or a value out of
    range raises ``ValueError`` naming it.
    """
    text = _qpdw.train_json(preset, seeds, episodes, accuracy, threads, params, _options_json(options))
    return json.loads(text)


def _cell(preset: str, seed: int, episodes: int, accuracy: str, params, options_json: str) -> dict:
    """One (preset, seed) of a sweep: its row, trained on one thread."""
    report = json.loads(_qpdw.train_json(preset, [seed], episodes, accuracy, 1, params, options_json))
    return {"preset": preset, **report["seeds"][0]}


_remote_cell = None


def _ray():
    """The ``ray`` module when the caller has initialised Ray, else ``None`` (Ray is not
    imported here: a caller who uses it has imported it)."""
    ray = sys.modules.get("ray")
    return ray if ray is not None and ray.is_initialized() else None


def sweep(
    presets: Iterable[str] = ("stable",),
    seeds: Iterable[int] = range(16),
    episodes: int = 500,
    accuracy: str = "default",
    threads: int | None = None,
    params: dict | None = None,
    **options,
) -> list[dict]:
    """Trains every (preset, seed) and returns one row per pair, presets in the order
    given and seeds within each: the per-seed object of :func:`train` plus ``preset``.

    When Ray is initialised (``ray.init()`` by the caller, on this machine or
    ``ray.init(address=...)`` on a cluster), each pair is one Ray task (one CPU, one
    thread); otherwise each preset trains in this process on ``threads`` threads. The
    rows are identical either way: every seed's run is deterministic and independent.
    ``options`` are those of :func:`train`, applied to every preset; they are checked
    against every preset before anything trains.
    """
    if isinstance(presets, (str, bytes)) or not isinstance(presets, Iterable):
        raise TypeError(f"invalid `presets` = {presets!r:.200}: expected a list of preset names, e.g. ['stable']")
    presets = list(itertools.islice(presets, MAX_PRESETS + 1))
    if not presets or len(presets) > MAX_PRESETS:
        raise ValueError(f"invalid `presets`: expected 1 to {MAX_PRESETS} preset names")
    seeds, episodes, threads = _qpdw.check_run(seeds, episodes, threads, len(presets))
    options_json = _options_json(options)
    for p in presets:
        _qpdw.learner_spec_json(p, options_json)
    ray = _ray()
    if ray is None:
        rows = []
        for p in presets:
            report = json.loads(_qpdw.train_json(p, seeds, episodes, accuracy, threads, params, options_json))
            rows.extend({"preset": p, **row} for row in report["seeds"])
        return rows
    global _remote_cell
    if _remote_cell is None:
        _remote_cell = ray.remote(num_cpus=1)(_cell)
    refs = [_remote_cell.remote(p, s, episodes, accuracy, params, options_json) for p in presets for s in seeds]
    return ray.get(refs)
