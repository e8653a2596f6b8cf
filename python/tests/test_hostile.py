"""Property tests of the input contract: seeded random hostile values for every bounded
argument of every entry point, each call checked against an oracle written from the
documented range (docs/reliability.md, "The Python binding"):

- a value of the wrong type raises ``TypeError``;
- a value of the right type out of range raises ``ValueError``;
- a value in range is accepted;

and every refusal names the argument. Nothing else may happen (no ``OverflowError``, no
abort, no silent conversion). The walks are short: the passive walker (τ = 0) from the
default start falls on its first step, so even the largest accepted step cap is cheap.
"""

import math

import numpy as np
import pytest

import qpdw
from qpdw import _qpdw

#: Draws per property (seeded: the same values on every run).
DRAWS = 60
STALL_TIME = 3.0

EDGE_INTS = [-(2**70), -(2**64), -1, 0, 1, 2, 20, 50, 10_000, 10_001, 10**6, 2**63 - 1, 2**63, 2**64, 2**200]
EDGE_FLOATS = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -0.0, 1e-300, 3.2, -3.2, 100.0, 100.5]
WRONG_TYPES = ["1", b"1", None, 1j, np.complex128(1.0), True, np.bool_(False), [1.0], {}, object()]


def draw(rng: np.random.Generator, scale: float):
    """A hostile value: an edge int or float, a random int or float around `scale`
    (either sign, several decades), or a value of the wrong type."""
    kind = rng.integers(6)
    if kind == 0:
        return EDGE_INTS[rng.integers(len(EDGE_INTS))]
    if kind == 1:
        return EDGE_FLOATS[rng.integers(len(EDGE_FLOATS))]
    if kind == 2:
        return WRONG_TYPES[rng.integers(len(WRONG_TYPES))]
    x = scale * 10.0 ** rng.uniform(-2, 2) * rng.choice([-1, 1, 1])
    if kind == 3:
        return int(x)
    if kind == 4:
        return np.float32(x) if rng.random() < 0.3 else float(x)
    return np.int64(int(x))


def is_int(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def is_real(x) -> bool:
    return is_int(x) or isinstance(x, (float, np.floating))


def int_oracle(lo: int, hi: int, none_ok: bool = False):
    """Ints lo … hi (and `None`, the default, when `none_ok`)."""

    def expect(x):
        if x is None and none_ok:
            return None
        if not is_int(x):
            return TypeError
        return None if lo <= int(x) <= hi else ValueError

    return expect


def real_oracle(ok):
    def expect(x):
        if not is_real(x):
            return TypeError
        try:
            v = float(x)
        except OverflowError:
            return ValueError
        return None if math.isfinite(v) and ok(v) else ValueError

    return expect


def check(call, value, expected, name: str):
    """`call(value)` raises `expected` naming `name` (or succeeds when it is None)."""
    if expected is None:
        try:
            call(value)
        except (TypeError, ValueError) as e:  # pragma: no cover - the failure message
            pytest.fail(f"{name} = {value!r} refused: {e}")
        return
    with pytest.raises(expected) as info:
        call(value)
    assert f"`{name}" in str(info.value), (value, str(info.value))


def run_property(seed: int, scale: float, call, expect, name: str, extra=()):
    rng = np.random.default_rng(seed)
    values = [*extra, *(draw(rng, scale) for _ in range(DRAWS))]
    for v in values:
        check(call, v, expect(v), name)


def passive(**kwargs):
    return qpdw.simulate(qpdw.THETA0, qpdw.OMEGA0, **kwargs)


def test_simulate_max_steps():
    run_property(1, 5000.0, lambda n: passive(max_steps=n), int_oracle(1, qpdw.MAX_SIM_STEPS, True), "max_steps")


def test_simulate_omega():
    def call(w):
        return qpdw.simulate(qpdw.THETA0, w, max_steps=2)

    run_property(2, 50.0, call, real_oracle(lambda v: abs(v) <= qpdw.MAX_ABS_OMEGA), "omega")


def test_simulate_theta():
    def call(t):
        return qpdw.simulate(t, qpdw.OMEGA0, max_steps=2)

    run_property(3, 1.0, call, real_oracle(lambda v: abs(v) < math.pi), "theta")


@pytest.mark.parametrize("component", range(4))
def test_simulate_tau(component):
    top = qpdw.MAX_PULSE_DURATION if component == 1 else qpdw.MAX_TORQUE
    name = f"tau.{qpdw.COMPONENT_NAMES[component]}"

    def call(x):
        tau = [0.0] * 4
        tau[component] = x
        return passive(tau=tau, max_steps=2)

    def expect(x):
        e = real_oracle(lambda v: 0.0 <= v <= top)(x)
        return e

    # A wrong type is named as the argument `tau`.
    rng = np.random.default_rng(10 + component)
    for v in [top, -0.0, *(draw(rng, top) for _ in range(DRAWS))]:
        e = expect(v)
        check(call, v, e, "tau" if e is TypeError else name)


def test_simulate_trajectory():
    rng = np.random.default_rng(4)
    for _ in range(DRAWS):
        max_steps = int(rng.choice([1, 5, 50]))
        least = max_steps * STALL_TIME / qpdw.MAX_TRAJECTORY_SAMPLES
        value = draw(rng, least * 10) if rng.random() < 0.8 else least * float(rng.uniform(0.5, 2.0))
        # None: no trajectory.
        expect = None if value is None else real_oracle(lambda v, least=least: v >= least)(value)
        check(lambda dt, n=max_steps: passive(max_steps=n, trajectory=dt), value, expect, "trajectory")


def test_simulate_disturb_steps():
    rng = np.random.default_rng(5)
    for _ in range(DRAWS):
        max_steps = int(rng.choice([1, 50, 5000]))
        size = int(rng.choice([0, 1, 3, qpdw.MAX_PUSHES, qpdw.MAX_PUSHES + 1]))
        steps = [int(x) for x in rng.integers(-2, max_steps + 3, size=size)]
        if size and rng.random() < 0.2:
            steps[int(rng.integers(size))] = WRONG_TYPES[int(rng.integers(len(WRONG_TYPES)))]
        # The count is checked first, then each entry in order.
        expect = ValueError if size > qpdw.MAX_PUSHES else None
        for s in steps if expect is None else []:
            if not is_int(s):
                expect = TypeError
                break
            if not 0 <= s <= max_steps:
                expect = ValueError
                break
        check(lambda p, n=max_steps: passive(max_steps=n, disturb_steps=p), steps, expect, "disturb_steps")


def test_vector_env_size():
    run_property(
        6,
        3000.0,
        lambda n: qpdw.KneeWalkerVectorEnv(n),
        int_oracle(1, qpdw.MAX_VECTOR_ENVS),
        "num_envs",
        extra=[qpdw.MAX_VECTOR_ENVS, qpdw.MAX_VECTOR_ENVS + 1],
    )


def test_vector_env_size_times_step_cap():
    rng = np.random.default_rng(7)
    for _ in range(DRAWS // 2):
        n = int(rng.integers(1, qpdw.MAX_VECTOR_ENVS + 1))
        steps = int(rng.integers(1, qpdw.MAX_SIM_STEPS + 1))
        ok = n * steps <= qpdw.MAX_VECTOR_ENV_STEPS
        if ok and n > 200:
            continue  # accepted sizes are built by test_vector_env_size; keep this one fast
        check(lambda m, s=steps: qpdw.KneeWalkerVectorEnv(m, max_steps=s), n, None if ok else ValueError, "num_envs")


def test_env_max_steps():
    run_property(8, 5000.0, lambda n: qpdw.KneeWalkerEnv(max_steps=n), int_oracle(1, qpdw.MAX_SIM_STEPS, True), "max_steps")


@pytest.mark.parametrize("component", range(4))
def test_env_tau_high(component):
    top = qpdw.MAX_PULSE_DURATION if component == 1 else qpdw.MAX_TORQUE
    name = f"tau_high.{qpdw.COMPONENT_NAMES[component]}"
    rng = np.random.default_rng(20 + component)

    def call(x):
        high = list(qpdw.TAU_HIGH)
        high[component] = x
        return qpdw.KneeWalkerEnv(tau_high=high)

    for v in [top, 0.0, *(draw(rng, top) for _ in range(DRAWS))]:
        e = real_oracle(lambda x: 0.0 < x <= top)(v)
        check(call, v, e, "tau_high" if e is TypeError else name)


def test_env_start_and_noise():
    rng = np.random.default_rng(9)
    for _ in range(DRAWS):
        w = draw(rng, 50.0)
        check(lambda x: qpdw.KneeWalkerEnv(omega=x), w, real_oracle(lambda v: abs(v) <= qpdw.MAX_ABS_OMEGA)(w), "omega")
        check(
            lambda x: qpdw.KneeWalkerEnv().reset(options={"omega": x}),
            w,
            real_oracle(lambda v: abs(v) <= qpdw.MAX_ABS_OMEGA)(w),
            "omega",
        )
        d = draw(rng, 50.0)
        expect = real_oracle(lambda v: 0.0 <= v <= qpdw.MAX_ABS_OMEGA)(d)
        check(lambda x: qpdw.KneeWalkerEnv(init_noise=(0.0, x)), d, expect, "init_noise")


def test_env_actions():
    """Actions of random dtypes, shapes and values: accepted exactly when they are four
    finite real numbers (clipped into the box)."""
    rng = np.random.default_rng(11)
    env = qpdw.KneeWalkerEnv(max_steps=qpdw.MAX_SIM_STEPS)
    dtypes = [np.float64, np.float32, np.int64, np.uint8, np.complex128, np.bool_, object, "U3"]
    for _ in range(DRAWS):
        env.reset()
        shape = [(4,), (4,), (4,), (3,), (5,), (1, 4), (2, 2), ()][int(rng.integers(8))]
        dtype = dtypes[int(rng.integers(len(dtypes)))]
        values = rng.choice([0.0, 0.5, 2.0, 9.0, -1.0, np.inf, np.nan], size=shape)
        with np.errstate(invalid="ignore"):
            try:
                a = values.astype(dtype)
            except (ValueError, OverflowError):
                continue
        kind = np.asarray(a).dtype.kind
        if kind not in "fiu":
            expect = TypeError
        elif np.shape(a) != (4,) or not np.all(np.isfinite(np.asarray(a, dtype=np.float64))):
            expect = ValueError
        else:
            expect = None
        with pytest.raises(expect, match="action|hip_|knee_") if expect else _nothing():
            env.step(a)


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_train_sizes():
    """`qpdw.train` and `qpdw.sweep` check their sizes with `_qpdw.check_run` before
    anything trains; it accepts exactly the command line's ranges."""
    rng = np.random.default_rng(12)
    for _ in range(DRAWS):
        n_seeds = int(rng.choice([0, 1, 16, qpdw.MAX_SEEDS, qpdw.MAX_SEEDS + 1]))
        first = int(rng.choice([0, 7, 2**64 - 1, 2**64, -1]))
        seeds = range(first, first + n_seeds)
        episodes = draw(rng, 50_000.0)
        presets = int(rng.integers(1, 4))
        # The seeds are read first, then the episodes.
        if n_seeds > qpdw.MAX_SEEDS or (n_seeds and (first < 0 or first + n_seeds > 2**64)):
            expect, name = ValueError, "seeds"
        elif not is_int(episodes):
            expect, name = TypeError, "episodes"
        elif not 1 <= episodes <= qpdw.MAX_EPISODES:
            expect, name = ValueError, "episodes"
        elif n_seeds == 0:
            expect, name = ValueError, "seeds"
        elif n_seeds * episodes * presets > qpdw.MAX_TOTAL_EPISODES:
            expect, name = ValueError, "episodes"
        else:
            expect, name = None, "episodes"
        check(lambda e, s=seeds, p=presets: _qpdw.check_run(s, e, None, p), episodes, expect, name)
