"""Bad input raises a Python exception naming what is wrong; nothing crashes.

A value out of range is a ``ValueError``, a value of the wrong type a ``TypeError``; each
names the argument. The bounds are the command line's (docs/reliability.md, "The Python
binding"); test_hostile.py tries them as a careless user would."""

import os

import numpy as np
import pytest

import qpdw
from conftest import WALK


@pytest.fixture
def env():
    e = qpdw.KneeWalkerEnv()
    e.reset()
    return e


@pytest.mark.parametrize(
    ("action", "match"),
    [
        ((float("-inf"), 0.1, 0.5, 0.1), "hip_amplitude"),
        ((0.5, float("nan"), 0.5, 0.1), "hip_duration"),
        ((0.5, 0.1, float("inf"), 0.1), "knee_flex"),
        ((0.5, 0.1, 0.5), "action"),
        (np.zeros((1, 4)), "action"),
        (np.zeros((2, 2)), "action"),
        ((0.5, 0.1, 0.5, 0.1, 0.0), "action"),
    ],
)
def test_bad_actions_raise_value_error(env, action, match):
    with pytest.raises(ValueError, match=match):
        env.step(action)
    # The episode is untouched and goes on.
    assert env.step(WALK)[4]["n"] == 1


@pytest.mark.parametrize(
    "action",
    [
        "abcd",
        None,
        3.0,
        np.array([1 + 1j, 0.1, 0.5, 0.1]),
        (1j, 0.1, 0.5, 0.1),
        (np.complex128(1.0), 0.1, 0.5, 0.1),
        np.array([True, False, True, False]),
        (True, 0.1, 0.5, 0.1),
        ("1", 0.1, 0.5, 0.1),
        np.array(["1", "2", "3", "4"]),
    ],
)
def test_actions_of_the_wrong_type_raise_type_error(env, action):
    with pytest.raises(TypeError, match="`action`"):
        env.step(action)
    assert env.step(WALK)[4]["n"] == 1


@pytest.mark.parametrize(
    ("action", "match"),
    [
        ((-0.1, 0.1, 0.5, 0.1), "hip_amplitude.*lower bound 0"),
        ((0.5, 1.2, 0.5, 0.1), "hip_duration.*upper bound 1"),
        ((0.5, 0.1, 0.5, 6.0), "knee_extend.*upper bound 5"),
        ((0.5, float("nan"), 0.5, 0.1), "hip_duration"),
    ],
)
def test_strict_env_raises_on_actions_outside_the_box(action, match):
    env = qpdw.KneeWalkerEnv(out_of_bounds="raise")
    env.reset()
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert env.step(WALK)[4]["n"] == 1


def test_other_action_dtypes_are_accepted(env):
    a = env.step(np.array(WALK, dtype=np.float32))[0]
    b = qpdw.KneeWalkerEnv()
    b.reset()
    np.testing.assert_array_equal(a, b.step(np.array(WALK, dtype=np.float32).astype(np.float64))[0])
    env.step(list(WALK))


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"thigh": {"mass": float("nan")}}, "thigh.mass"),
        ({"shank": {"mass": -1.0}}, "shank.mass"),
        ({"foot": {"radius": 1.0}}, "foot.radius"),
        ({"slope": 2.0}, "slope"),
        ({"slop": 0.03}, "slop"),
        ({"thigh": {"mas": 1.0}}, "thigh.mas"),
        ({"hip_mass": 1e300}, "hip_mass"),
        ({"hip_mass": 10**400}, "hip_mass"),
        ({"gravity": float("inf")}, "gravity"),
        ({"knee": {"max": float("nan")}}, "knee.max"),
    ],
)
def test_bad_params_raise_value_error_naming_the_field(params, match):
    check_params(ValueError, params, match)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"thigh": 1.0}, "thigh"),
        ({"gravity": "9.81"}, "gravity"),
        ({"gravity": 1j}, "gravity"),
        ({"hip_mass": True}, "hip_mass"),
        ({"hip_mass": None}, "hip_mass"),
        ({1: 2.0}, "params"),
        ([("slope", 0.03)], "params"),
    ],
)
def test_params_of_the_wrong_type_raise_type_error_naming_the_field(params, match):
    check_params(TypeError, params, match)


def check_params(error, params, match):
    with pytest.raises(error, match=match):
        qpdw.KneeWalkerEnv(params=params)
    with pytest.raises(error, match=match):
        qpdw.KneeWalkerVectorEnv(2, params=params)
    with pytest.raises(error, match=match):
        qpdw.simulate(0.5, 1.0, params=params)
    with pytest.raises(error, match=match):
        qpdw.train(seeds=[0], episodes=1, params=params)
    e = qpdw.KneeWalkerEnv()
    with pytest.raises(error, match=match):
        e.reset(options={"params": params})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_steps": 0}, "max_steps"),
        ({"max_steps": -3}, "max_steps"),
        ({"variant": "wobbly"}, "variant"),
        ({"max_steps": 10_001}, "max_steps.*10000"),
        ({"max_steps": 2**64}, "max_steps"),
        ({"tau_high": (1.0, 1.0, -1.0, 1.0)}, "tau_high.knee_flex"),
        ({"tau_high": (1e300, 1.0, 1.0, 1.0)}, "tau_high.hip_amplitude.*1e300"),
        ({"tau_high": (1.0, 11.0, 1.0, 1.0)}, "tau_high.hip_duration"),
        ({"tau_high": (1.0, 1.0, 1.0)}, "tau_high"),
        ({"theta": 4.0}, "theta"),
        ({"omega": 1e300}, "omega.*1e300"),
        ({"init_noise": (-0.1, 0.0)}, "init_noise"),
        ({"init_noise": (0.0, 1e300)}, "init_noise.omega"),
        ({"init_noise": (0.1, 0.1, 0.1)}, "init_noise"),
        ({"render_mode": "human"}, "render_mode"),
        ({"regularity": -1.0}, "regularity"),
        ({"out_of_bounds": "wrap"}, "out_of_bounds"),
        ({"push_probability": 1.5}, "push_probability"),
        ({"push_probability": float("nan")}, "push_probability"),
        ({"regularity": float("nan")}, "regularity"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerVectorEnv(2, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_steps": 20.0}, "max_steps"),
        ({"max_steps": True}, "max_steps"),
        ({"max_steps": "20"}, "max_steps"),
        ({"tau_high": "abcd"}, "tau_high"),
        ({"theta": "0.5"}, "theta"),
        ({"omega": 1j}, "omega"),
        ({"init_noise": 3}, "init_noise"),
        ({"push_probability": "often"}, "push_probability"),
        ({"regularity": "high"}, "regularity"),
        ({"variant": 3}, "variant"),
    ],
)
def test_constructor_arguments_of_the_wrong_type(kwargs, match):
    with pytest.raises(TypeError, match=match):
        qpdw.KneeWalkerEnv(**kwargs)
    with pytest.raises(TypeError, match=match):
        qpdw.KneeWalkerVectorEnv(2, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"num_envs": 0}, ValueError, "`num_envs` = 0.*1 ≤ num_envs ≤ 4000"),
        ({"num_envs": 4001}, ValueError, "`num_envs` = 4001.*1 ≤ num_envs ≤ 4000"),
        ({"num_envs": 10**9}, ValueError, "`num_envs` = 1000000000.*num_envs ≤ 4000"),
        ({"num_envs": 2**64}, ValueError, "`num_envs` = 18446744073709551616"),
        ({"num_envs": -(2**70)}, ValueError, "num_envs"),
        ({"num_envs": 4_000, "max_steps": 201}, ValueError, "num_envs × max_steps ≤ 800000"),
        ({"num_envs": 2.0}, TypeError, "num_envs"),
        ({"num_envs": "2"}, TypeError, "num_envs"),
        ({"num_envs": 2, "num_threads": 0}, ValueError, "num_threads"),
        ({"num_envs": 2, "num_threads": -1}, ValueError, "num_threads"),
        ({"num_envs": 2, "num_threads": 2**64}, ValueError, "num_threads"),
        ({"num_envs": 2, "num_threads": 1.5}, TypeError, "num_threads"),
    ],
)
def test_bad_vector_sizes(kwargs, error, match):
    with pytest.raises(error, match=match):
        qpdw.KneeWalkerVectorEnv(**kwargs)


def test_the_largest_vector_env_is_built():
    env = qpdw.KneeWalkerVectorEnv(qpdw.MAX_VECTOR_ENVS)
    assert env.num_envs == qpdw.MAX_VECTOR_ENVS


def test_more_threads_than_cores_are_cut_with_a_warning():
    with pytest.warns(UserWarning, match="num_threads=3000 is more than"):
        env = qpdw.KneeWalkerVectorEnv(2, num_threads=3000)
    assert 1 <= env.num_threads <= (os.cpu_count() or 1)
    with pytest.warns(UserWarning, match="threads=3000 is more than"):
        report = qpdw.train(seeds=[0], episodes=1, threads=3000)
    assert report == qpdw.train(seeds=[0], episodes=1, threads=1)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"theta": float("nan")}, "theta"),
        ({"omega": float("inf")}, "omega"),
        ({"slope": 3.0}, "slope"),
        ({"speed": 1}, "speed"),
        ({"omega": 1e300}, "omega.*1e300"),
        ({"theta": -4.0}, "theta"),
        ({"disturb_steps": [1, -2]}, "disturb_steps"),
        ({"disturb_steps": [21]}, "disturb_steps"),
        ({"disturb_steps": [2**64]}, "disturb_steps"),
        ({"disturb_steps": [0] * 1001}, "disturb_steps.*at most 1000"),
        ({"disturb_steps": range(10**12)}, "disturb_steps.*at most 1000"),
    ],
)
def test_bad_reset_options(options, match):
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerEnv().reset(options=options)
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerVectorEnv(2).reset(options=options)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"theta": "0.5"}, "theta"),
        ({"omega": np.complex128(1.0)}, "omega"),
        ({"slope": "steep"}, "slope"),
        ({"disturb_steps": [1.5]}, "disturb_steps"),
        ({"disturb_steps": [True]}, "disturb_steps"),
        ({"disturb_steps": 3}, "disturb_steps"),
        ({"disturb_steps": "3"}, "disturb_steps"),
        ("theta", "options"),
        (3, "options"),
    ],
)
def test_reset_options_of_the_wrong_type(options, match):
    with pytest.raises(TypeError, match=match):
        qpdw.KneeWalkerEnv().reset(options=options)
    with pytest.raises(TypeError, match=match):
        qpdw.KneeWalkerVectorEnv(2).reset(options=options)


def test_a_noisy_start_out_of_range_is_refused_at_reset():
    env = qpdw.KneeWalkerEnv(theta=3.0, init_noise=(3.0, 0.0))
    outcomes = []
    for seed in range(20):
        try:
            env.reset(seed=seed)
            outcomes.append("ok")
        except ValueError as e:
            assert "`theta`" in str(e) and "π" in str(e), e
            outcomes.append("refused")
    assert {"ok", "refused"} <= set(outcomes)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"theta": float("nan")}, "theta"),
        ({"tau": (0.1, -1.0, 0.0, 0.0)}, "hip_duration"),
        ({"tau": (0.1, 1.0)}, "tau"),
        ({"tau": (1e300, 0.1, 0.1, 0.1)}, "tau.hip_amplitude.*1e300.*100"),
        ({"tau": (0.1, 11.0, 0.1, 0.1)}, "tau.hip_duration.*10 s"),
        ({"trajectory": 0.0}, "trajectory"),
        ({"trajectory": 1e-9}, "trajectory.*1e-9.*0.0003 s for max_steps = 50"),
        ({"trajectory": float("nan")}, "trajectory"),
        ({"trajectory": 1e-3, "max_steps": 167}, "trajectory.*max_steps = 167"),
        ({"variant": "x"}, "variant"),
        ({"max_steps": -1}, "max_steps"),
        ({"max_steps": 0}, "`max_steps` = 0.*1 ≤ max_steps ≤ 10000"),
        ({"max_steps": 100_000}, "`max_steps` = 100000.*1 ≤ max_steps ≤ 10000"),
        ({"max_steps": 2**64}, "`max_steps` = 18446744073709551616"),
        ({"omega": 1e300}, "`omega` = 1e300.*100 rad/s"),
        ({"theta": float("inf")}, "theta"),
        ({"slope": 1.0}, "slope"),
        ({"disturb_steps": [51]}, "disturb_steps.*51"),
        ({"disturb_steps": [-1]}, "disturb_steps.*-1"),
        ({"disturb_steps": list(range(1001)), "max_steps": 2000}, "disturb_steps.*at most 1000"),
    ],
)
def test_bad_simulate_input(kwargs, match):
    args = {"theta": 0.5, "omega": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        qpdw.simulate(args.pop("theta"), args.pop("omega"), **args)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"theta": "0.5"}, "theta"),
        ({"omega": 1j}, "omega"),
        ({"omega": np.complex128(1.0)}, "omega"),
        ({"tau": "abcd"}, "tau"),
        ({"tau": (1j, 0.1, 0.1, 0.1)}, "tau"),
        ({"tau": np.array([1j, 0.1, 0.1, 0.1])}, "tau"),
        ({"max_steps": 5.0}, "max_steps"),
        ({"max_steps": True}, "max_steps"),
        ({"disturb_steps": [1.5]}, "disturb_steps"),
        ({"disturb_steps": "12"}, "disturb_steps"),
        ({"trajectory": "fine"}, "trajectory"),
        ({"slope": "0.03"}, "slope"),
    ],
)
def test_simulate_arguments_of_the_wrong_type(kwargs, match):
    args = {"theta": 0.5, "omega": 1.0, **kwargs}
    with pytest.raises(TypeError, match=match):
        qpdw.simulate(args.pop("theta"), args.pop("omega"), **args)


@pytest.mark.parametrize(
    ("actions", "error", "match"),
    [
        (np.zeros(4), ValueError, r"`actions` of shape \(4,\): expected \(2, 4\)"),
        (np.zeros((2, 4, 1)), ValueError, "actions"),
        ([[0.0] * 4, [0.0] * 3], ValueError, "actions"),
        (np.zeros((2, 4), dtype=complex), TypeError, "actions.*complex"),
        (np.zeros((2, 4), dtype=bool), TypeError, "actions"),
        ([["a"] * 4] * 2, TypeError, "actions"),
        (None, TypeError, "actions"),
    ],
)
def test_bad_vector_actions(actions, error, match):
    env = qpdw.KneeWalkerVectorEnv(2)
    env.reset(seed=0)
    with pytest.raises(error, match=match):
        env.step(actions)
    assert env.step(np.array([WALK, WALK]))[4]["n"].tolist() == [1, 1]


def test_stepping_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        qpdw.KneeWalkerEnv().step(WALK)
    with pytest.raises(RuntimeError, match="reset"):
        qpdw.KneeWalkerVectorEnv(2).step(np.array([WALK, WALK]))


def test_messages_are_bounded_and_escaped():
    key = "k" * 10**6
    for call in (
        lambda: qpdw.KneeWalkerEnv(params={key: 1.0}),
        lambda: qpdw.KneeWalkerEnv(params={"thigh": {key: 1.0}}),
        lambda: qpdw.KneeWalkerEnv().reset(options={key: 1}),
        lambda: qpdw.train(seeds=[0], episodes=1, **{key: 1}),
        lambda: qpdw.learner_spec("stable", learner={"alpha_p": [0.5] * 10**5}),
        lambda: qpdw.simulate(0.5, 1.0, disturb_steps=[0] * 10**6),
    ):
        with pytest.raises(ValueError) as info:
            call()
        assert len(str(info.value)) < 1000, str(info.value)[:300]
    with pytest.raises(ValueError) as info:
        qpdw.KneeWalkerEnv(params={"hip\x1b[31m": 1.0})
    assert "\x1b" not in str(info.value) and "hip" in str(info.value)


def test_huge_numbers_are_shown_short():
    with pytest.raises(ValueError) as info:
        qpdw.simulate(0.5, 1.0, params={"hip_mass": 1e300})
    assert "hip_mass" in str(info.value) and "1e300" in str(info.value) and len(str(info.value)) < 200
