"""The single environment: Gymnasium's checker, the MDP's definition, determinism."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import qpdw
from conftest import PASSIVE, WALK


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"full_obs": True}, {"init_noise": (0.02, 0.05)}, {"variant": "locked", "max_steps": 5}],
)
def test_gymnasium_env_checker_passes(kwargs):
    check_env(qpdw.KneeWalkerEnv(**kwargs), skip_render_check=True)


def test_registered_on_import_and_made_by_gymnasium():
    env = gym.make(qpdw.ENV_ID)
    assert env.spec.id == "qpdw/KneeWalker-v0"
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(np.array(WALK))
    assert info["outcome"] == "walking" and not terminated and not truncated


def test_reward_is_eq8_and_info_accumulates():
    env = qpdw.KneeWalkerEnv()
    obs, info = env.reset()
    assert info["outcome"] == "reset" and info["n"] == 0
    assert obs[0] == pytest.approx(qpdw.THETA0, abs=1e-12)
    distance, w_act, t = 0.0, 0.0, 0.0
    for n in range(1, 6):
        theta = obs[0]
        obs, reward, terminated, truncated, info = env.step(WALK)
        assert info["n"] == n and not terminated
        # Eq. (8): r_n = θ_{n+1} exp(−(θ_{n+1} − θ_n)²).
        assert reward == pytest.approx(obs[0] * math.exp(-((obs[0] - theta) ** 2)), rel=1e-14)
        assert info["distance"] > distance and info["step_time"] > 0.0
        assert info["t"] == pytest.approx(t + info["step_time"], abs=1e-12)
        assert info["w_act"] == pytest.approx(w_act + info["step_w_act"], abs=1e-12)
        assert info["step_w_act"] > 0.0  # the hip pulse does positive work
        distance, w_act, t = info["distance"], info["w_act"], info["t"]


@pytest.mark.parametrize("kappa", [0.0, 4.0])
def test_reward_has_the_learners_regularity_weight(kappa):
    env, paper = qpdw.KneeWalkerEnv(regularity=kappa), qpdw.KneeWalkerEnv()
    obs, _ = env.reset()
    paper.reset()
    for _ in range(4):
        theta = obs[0]
        obs, reward, *_ = env.step(WALK)
        _, paper_reward, *_ = paper.step(WALK)
        # r_n = θ_{n+1} exp(−κ(θ_{n+1} − θ_n)²); the walk itself does not depend on κ.
        assert reward == pytest.approx(obs[0] * math.exp(-kappa * (obs[0] - theta) ** 2), rel=1e-14)
        assert reward != paper_reward


def test_truncated_at_the_step_cap():
    env = qpdw.KneeWalkerEnv(max_steps=4)
    env.reset()
    flags = [env.step(WALK)[2:4] for _ in range(4)]
    assert flags[:3] == [(False, False)] * 3
    assert flags[3] == (False, True)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(WALK)


def test_terminated_on_failure_with_zero_reward():
    env = qpdw.KneeWalkerEnv()
    env.reset()
    obs, reward, terminated, truncated, info = env.step(PASSIVE)
    assert terminated and not truncated and reward == 0.0
    assert info["outcome"] not in ("walking", "max_steps", "reset")
    assert np.all(np.isfinite(obs))
    with pytest.raises(RuntimeError):
        env.step(WALK)
    env.reset()
    assert env.step(WALK)[4]["outcome"] == "walking"


def test_full_observation_starts_with_theta_omega():
    reduced, full = qpdw.KneeWalkerEnv(), qpdw.KneeWalkerEnv(full_obs=True)
    assert full.observation_space.shape == (10,)
    o1, _ = reduced.reset()
    o2, _ = full.reset()
    np.testing.assert_array_equal(o1, o2[:2])
    o1 = reduced.step(WALK)[0]
    o2 = full.step(WALK)[0]
    np.testing.assert_array_equal(o1, o2[:2])
    # θ is the angle between the thighs (q₁, q₂).
    assert abs(o2[0]) == pytest.approx(abs(o2[3] - o2[4]), abs=1e-12)


def test_reset_options_apply_to_one_episode():
    env = qpdw.KneeWalkerEnv()
    obs, _ = env.reset(options={"theta": 0.5, "omega": 1.1})
    assert obs[0] == pytest.approx(0.5, abs=1e-12)
    assert obs[1] == pytest.approx(1.1, abs=1e-12)
    env.reset()
    default = env.step(WALK)[0]
    env.reset(options={"slope": 0.04})
    steeper = env.step(WALK)[0]
    env.reset(options={"params": {"slope": 0.04}})
    same = env.step(WALK)[0]
    np.testing.assert_array_equal(steeper, same)
    assert not np.allclose(default, steeper, rtol=0, atol=1e-9)
    env.reset()  # back to the constructor's model
    np.testing.assert_array_equal(env.step(WALK)[0], default)
    assert env.params["slope"] == 0.03


def test_noise_is_off_by_default_and_seeded_when_on():
    quiet = qpdw.KneeWalkerEnv()
    assert np.array_equal(quiet.reset(seed=1)[0], quiet.reset(seed=2)[0])
    noisy = qpdw.KneeWalkerEnv(init_noise=(0.02, 0.05))

    def episode(env, seed):
        out = [env.reset(seed=seed)[0]]
        for _ in range(3):
            out.append(env.step(WALK)[0])
            out.append(env.reset()[0])  # unseeded resets continue the seeded stream
        return np.array(out)

    a = episode(noisy, 7)
    b = episode(qpdw.KneeWalkerEnv(init_noise=(0.02, 0.05)), 7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, episode(noisy, 8))
    start = a[0]
    assert abs(start[0] - qpdw.THETA0) <= 0.02 and abs(start[1] - qpdw.OMEGA0) <= 0.05


def test_action_space_sampler_is_seeded():
    env = qpdw.KneeWalkerEnv()
    env.action_space.seed(3)
    a = [env.action_space.sample() for _ in range(5)]
    env.action_space.seed(3)
    b = [env.action_space.sample() for _ in range(5)]
    np.testing.assert_array_equal(a, b)
    assert all(env.action_space.contains(x) for x in a)
    np.testing.assert_array_equal(env.action_space.high, qpdw.TAU_HIGH)


@pytest.mark.parametrize("variant", ["free", "locked"])
def test_observations_stay_in_the_space_under_random_actions(variant):
    env = qpdw.KneeWalkerEnv(variant=variant, max_steps=5, full_obs=True)
    env.action_space.seed(0)
    for k in range(20):
        obs, _ = env.reset(seed=k)
        done = False
        while not done:
            assert env.observation_space.contains(obs)
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            assert np.isfinite(reward)
            done = terminated or truncated
        assert env.observation_space.contains(obs)


def test_rgb_array_render_draws_the_walker():
    env = gym.make(qpdw.ENV_ID, render_mode="rgb_array")
    check_env(env.unwrapped)  # includes Gymnasium's render checks
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    drawn = (first != 255).any(axis=2)
    assert drawn.sum() > 500  # legs, soles, ground and hip are there
    assert (first == 0).all(axis=2).any()  # the black hip mass
    env.step(WALK)
    assert not np.array_equal(env.render(), first)  # the pose after the heel strike
    assert qpdw.KneeWalkerEnv().render() is None
    with pytest.raises(RuntimeError, match="reset"):
        qpdw.KneeWalkerEnv(render_mode="rgb_array").render()
