"""Training from Python: :func:`train` (the ``qpdw train --json`` run) and :func:`sweep`
(presets × seeds, in-process or as Ray tasks)."""

from __future__ import annotations

import itertools
import json
import os
import sys
from collections.abc import Iterable
from typing import Any

import numpy as np

from . import _qpdw

#: The learner presets, in report order (``qpdw train --preset``).
PRESETS = tuple(_qpdw.preset_names())
#: Most presets of one :func:`sweep` (as ``qpdw report``).
MAX_PRESETS = 64


#: Deepest nesting of one learner option's value (the spec's deepest field,
#: ``learner.critic.discretizer.axes[0].component``, is five levels down).
MAX_OPTION_DEPTH = 64


def _json_value(o):
    """NumPy scalars and arrays as plain JSON values."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"{type(o).__name__} is not a JSON value")


def _text(name: str, value) -> str:
    """A string argument that the native module can take: a ``str`` (else
    ``TypeError``) holding valid text (a lone surrogate such as ``"\\ud800"`` is a
    ``ValueError`` naming the argument, not a ``UnicodeEncodeError``)."""
    if not isinstance(value, str):
        raise TypeError(f"invalid `{name}` = {value!r:.200}: expected a str")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"invalid `{name}` = {value!r:.200}: not valid text (it holds a lone surrogate)") from None
    return value


def _short_int(n: int) -> str:
    """An int as a message shows it: in full up to 21 digits, else as ``1.000e400``."""
    text = str(abs(n))
    if len(text) <= 21:
        return str(n)
    sign = "-" if n < 0 else ""
    return f"{sign}{text[0]}.{text[1:4]}e{len(text) - 1}"


def _check_option(key: str, value) -> None:
    """Walks one option's value (without recursion, so a 10**5-deep value is refused
    rather than a ``RecursionError``), naming the first part that cannot be a learner
    option by its path (``learner.alpha_p``): nesting deeper than
    :data:`MAX_OPTION_DEPTH`, a key that is not a ``str`` or not valid text, an int
    outside the 64-bit range, a float that is not finite."""
    stack = [(_text("learner option", key), value, 1)]
    while stack:
        path, v, depth = stack.pop()
        if depth > MAX_OPTION_DEPTH:
            raise ValueError(f"invalid learner option `{path:.200}`: nested deeper than {MAX_OPTION_DEPTH} levels")
        if isinstance(v, (np.generic, np.ndarray)):
            v = _json_value(v)
        if isinstance(v, bool) or v is None:
            continue
        if isinstance(v, int):
            if not -(2**63) <= v < 2**64:
                raise ValueError(
                    f"invalid learner option `{path:.200}` = {_short_int(v)}: out of range: a number must fit a 64-bit integer or a finite float"
                )
        elif isinstance(v, float):
            if not np.isfinite(v):
                raise ValueError(f"invalid learner option `{path:.200}` = {v!r}: not a finite number")
        elif isinstance(v, str):
            _text(path, v)
        elif isinstance(v, dict):
            for k, item in v.items():
                if not isinstance(k, str):
                    raise TypeError(f"invalid learner option `{path:.200}`: key {k!r:.200} is not a str")
                stack.append((f"{path}.{_text(path, k)}", item, depth + 1))
        elif isinstance(v, (list, tuple)):
            stack.extend((f"{path}[{i}]", item, depth + 1) for i, item in enumerate(v))


def _options_json(options: dict[str, Any]) -> str:
    """The learner options as one JSON object, naming an option that is not JSON."""
    for key, value in options.items():
        _check_option(key, value)
        try:
            json.dumps(value, allow_nan=False, default=_json_value)
        except (TypeError, ValueError) as e:
            raise ValueError(f"invalid learner option `{key:.200}` = {value!r:.200}: {e}") from None
    return json.dumps(options, allow_nan=False, default=_json_value)


def _schedule_json(schedule) -> str | None:
    """A walker schedule (a dict ``{"phases": [...]}``, as ``qpdw train --schedule``'s
    file holds) as JSON text, or ``None``."""
    if schedule is None:
        return None
    if not isinstance(schedule, dict):
        raise TypeError(f"invalid `schedule` = {schedule!r:.200}: expected a dict {{'phases': [...]}}")
    try:
        return json.dumps(schedule, allow_nan=False, default=_json_value)
    except (TypeError, ValueError, RecursionError) as e:
        raise ValueError(f"invalid `schedule` = {schedule!r:.200}: {e}") from None


def _init_from(path) -> str | None:
    """A warm start's checkpoint path (``str`` or path-like) as text, or ``None``."""
    if path is None:
        return None
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"invalid `init_from` = {path!r:.200}: expected a path to a checkpoint file")
    return _text("init_from", os.fsdecode(os.fspath(path)))


def learner_spec(preset: str = "adaptive", **options) -> dict:
    """The learner spec (the Rust ``LearnerSpec``) that :func:`train` would use for
    ``preset`` with these ``options``: the way to see every option's name and value."""
    return json.loads(_qpdw.learner_spec_json(_text("preset", preset), _options_json(options)))


def train(
    preset: str = "adaptive",
    seeds: Iterable[int] = range(16),
    episodes: int = 500,
    accuracy: str = "default",
    threads: int | None = None,
    params: dict | None = None,
    schedule: dict | None = None,
    init_from: str | os.PathLike | None = None,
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
    range raises ``ValueError`` naming it. Every option is checked before the first
    episode.

    ``schedule`` changes the walker by episode, as ``qpdw train --schedule FILE``: a
    dict ``{"phases": [{"from_episode": 500, "params": {"slope": 0.06}}, ...]}``
    (0-based episodes; each phase's ``params`` a card-§10 dict laid over ``params``
    from that episode on; a ``{"ramp": {"from_episode", "to_episode", "every",
    "params_from", "params_to"}}`` entry changes it linearly). The evaluations that
    steer use the walker of the episodes that follow them, and the returned τ is
    judged on the walker of the last phase.

    ``init_from`` (a checkpoint file written by ``qpdw train``) starts every seed's
    learner from that checkpoint's learner, as ``qpdw train --init-from``: its τ̄, σ and
    critic, not its history, selection or episode count, its generator seeded from the
    seed. The result's ``init_from`` records the file, its checksum and its episodes.
    An invalid schedule or checkpoint raises ``ValueError`` naming the field or the
    file, before the first episode.

    Ctrl-C stops the run between episodes (within about one episode and an
    evaluation: the native call asks Python for signals every 50 ms) and raises
    ``KeyboardInterrupt``; nothing is returned or written.
    """
    preset, accuracy = _text("preset", preset), _text("accuracy", accuracy)
    text = _qpdw.train_json(
        preset, seeds, episodes, accuracy, threads, params, _options_json(options),
        _schedule_json(schedule), _init_from(init_from),
    )
    return json.loads(text)


def _cell(preset: str, seed: int, episodes: int, accuracy: str, params, options_json: str,
          schedule_json: str | None = None, init_from: str | None = None) -> dict:
    """One (preset, seed) of a sweep: its row, trained on one thread."""
    report = json.loads(
        _qpdw.train_json(preset, [seed], episodes, accuracy, 1, params, options_json, schedule_json, init_from)
    )
    return {"preset": preset, **report["seeds"][0]}


_remote_cell = None


def _ray():
    """The ``ray`` module when the caller has initialised Ray, else ``None`` (Ray is not
    imported here: a caller who uses it has imported it)."""
    ray = sys.modules.get("ray")
    return ray if ray is not None and ray.is_initialized() else None


def sweep(
    presets: Iterable[str] = ("adaptive",),
    seeds: Iterable[int] = range(16),
    episodes: int = 500,
    accuracy: str = "default",
    threads: int | None = None,
    params: dict | None = None,
    schedule: dict | None = None,
    init_from: str | os.PathLike | None = None,
    **options,
) -> list[dict]:
    """Trains every (preset, seed) and returns one row per pair, presets in the order
    given and seeds within each: the per-seed object of :func:`train` plus ``preset``.

    When Ray is initialised (``ray.init()`` by the caller, on this machine or
    ``ray.init(address=...)`` on a cluster), each pair is one Ray task (one CPU, one
    thread); otherwise each preset trains in this process on ``threads`` threads. The
    rows are identical either way: every seed's run is deterministic and independent.
    ``options``, ``schedule`` and ``init_from`` are those of :func:`train`, applied to
    every preset (a warm start's checkpoint holds one learner configuration: presets
    whose learner cannot hold its state are refused). Every argument (presets, seeds,
    episodes, accuracy, params, the schedule against the run, the checkpoint, options
    against every preset) is checked before anything trains or any Ray task is
    submitted. In-process, Ctrl-C
    stops the sweep between episodes as it stops :func:`train`.
    """
    if isinstance(presets, (str, bytes)) or not isinstance(presets, Iterable):
        raise TypeError(f"invalid `presets` = {presets!r:.200}: expected a list of preset names, e.g. ['stable']")
    presets = list(itertools.islice(presets, MAX_PRESETS + 1))
    if not presets or len(presets) > MAX_PRESETS:
        raise ValueError(f"invalid `presets`: expected 1 to {MAX_PRESETS} preset names")
    presets = [_text("presets", p) for p in presets]
    accuracy = _text("accuracy", accuracy)
    seeds, episodes, threads = _qpdw.check_run(seeds, episodes, threads, len(presets))
    options_json = _options_json(options)
    schedule_json, init_from = _schedule_json(schedule), _init_from(init_from)
    for p in presets:
        _qpdw.check_train(p, accuracy, params, options_json, schedule_json, episodes, init_from)
    ray = _ray()
    if ray is None:
        rows = []
        for p in presets:
            report = json.loads(
                _qpdw.train_json(p, seeds, episodes, accuracy, threads, params, options_json, schedule_json, init_from)
            )
            rows.extend({"preset": p, **row} for row in report["seeds"])
        return rows
    global _remote_cell
    if _remote_cell is None:
        _remote_cell = ray.remote(num_cpus=1)(_cell)
    refs = [
        _remote_cell.remote(p, s, episodes, accuracy, params, options_json, schedule_json, init_from)
        for p in presets
        for s in seeds
    ]
    return ray.get(refs)
