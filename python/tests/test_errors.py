"""Bad input raises a Python exception naming what is wrong; nothing crashes."""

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
        ("abcd", "action"),
        (None, "action"),
    ],
)
def test_bad_actions_raise_value_error(env, action, match):
    with pytest.raises(ValueError, match=match):
        env.step(action)
    # The episode is untouched and goes on.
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
        ({"thigh": 1.0}, "thigh"),
        ({"gravity": "9.81"}, "gravity"),
        ({"hip_mass": True}, "hip_mass"),
        ({1: 2.0}, "params"),
        ([("slope", 0.03)], "params"),
    ],
)
def test_bad_params_raise_value_error_naming_the_field(params, match):
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerEnv(params=params)
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerVectorEnv(2, params=params)
    with pytest.raises(ValueError, match=match):
        qpdw.simulate(0.5, 1.0, params=params)
    e = qpdw.KneeWalkerEnv()
    with pytest.raises(ValueError, match=match):
        e.reset(options={"params": params})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_steps": 0}, "max_steps"),
        ({"max_steps": -3}, "max_steps"),
        ({"variant": "wobbly"}, "variant"),
        ({"tau_high": (1.0, 1.0, -1.0, 1.0)}, "knee_flex"),
        ({"init_noise": (-0.1, 0.0)}, "init_noise"),
        ({"init_noise": 3}, "init_noise"),
        ({"render_mode": "human"}, "render_mode"),
        ({"regularity": -1.0}, "regularity"),
        ({"out_of_bounds": "wrap"}, "out_of_bounds"),
        ({"push_probability": 1.5}, "push_probability"),
        ({"push_probability": float("nan")}, "push_probability"),
        ({"push_probability": "often"}, "push_probability"),
        ({"regularity": float("nan")}, "regularity"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerVectorEnv(2, **kwargs)


def test_bad_vector_sizes():
    for kwargs in ({"num_envs": 0}, {"num_envs": 2, "num_threads": 0}):
        with pytest.raises(ValueError, match=next(iter(kwargs.keys() - {"num_envs"}), "num_envs")):
            qpdw.KneeWalkerVectorEnv(**kwargs)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"theta": float("nan")}, "theta"),
        ({"omega": float("inf")}, "omega"),
        ({"slope": 3.0}, "slope"),
        ({"speed": 1}, "speed"),
        ({"disturb_steps": [1, -2]}, "disturb_steps"),
        ({"disturb_steps": [21]}, "disturb_steps"),
        ({"disturb_steps": [1.5]}, "disturb_steps"),
        ({"disturb_steps": 3}, "disturb_steps"),
    ],
)
def test_bad_reset_options(options, match):
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerEnv().reset(options=options)
    with pytest.raises(ValueError, match=match):
        qpdw.KneeWalkerVectorEnv(2).reset(options=options)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"theta": float("nan")}, "theta"),
        ({"tau": (0.1, -1.0, 0.0, 0.0)}, "hip_duration"),
        ({"tau": (0.1, 1.0)}, "tau"),
        ({"trajectory": 0.0}, "interval"),
        ({"variant": "x"}, "variant"),
        ({"max_steps": -1}, "max_steps"),
    ],
)
def test_bad_simulate_input(kwargs, match):
    args = {"theta": 0.5, "omega": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        qpdw.simulate(args.pop("theta"), args.pop("omega"), **args)


def test_stepping_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        qpdw.KneeWalkerEnv().step(WALK)
    with pytest.raises(RuntimeError, match="reset"):
        qpdw.KneeWalkerVectorEnv(2).step(np.array([WALK, WALK]))
