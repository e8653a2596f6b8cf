"""The native vector env equals N single envs (Gymnasium's SyncVectorEnv), autoreset included."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import qpdw
from conftest import PASSIVE, WALK

KW = {"max_steps": 3, "init_noise": (0.01, 0.03)}
N = 4


def actions(rng, n):
    """Mostly walking τ, sometimes the passive τ = 0 that fails at once."""
    a = np.tile(WALK, (n, 1)) * rng.uniform(0.95, 1.05, size=(n, 4))
    a[rng.random(n) < 0.25] = PASSIVE
    return a


def assert_same(x, y, path="info"):
    if isinstance(x, dict):
        assert set(x) == set(y), (path, set(x) ^ set(y))
        for k in x:
            assert_same(x[k], y[k], f"{path}.{k}")
    elif isinstance(x, np.ndarray) and x.dtype == object:
        assert y.dtype == object and len(x) == len(y), path
        for a, b in zip(x, y):
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(a, b, err_msg=path)
            else:
                assert a == b, (path, a, b)
    else:
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype, (path, x.dtype, y.dtype)
        np.testing.assert_array_equal(x, y, err_msg=path)


def wild_actions(rng, n):
    """Walking τ scaled by up to ×8 or flipped in sign: often outside the box (clipped)."""
    a = actions(rng, n)
    a[:, 0] *= rng.choice([1.0, -1.0, 8.0], size=n)
    return a


def run_both(mode, num_threads, steps=14, kw=KW, act=actions):
    sync = SyncVectorEnv([lambda: qpdw.KneeWalkerEnv(**kw) for _ in range(N)], autoreset_mode=mode)
    native = qpdw.KneeWalkerVectorEnv(N, num_threads=num_threads, autoreset_mode=mode, **kw)
    results = []
    for env in (sync, native):
        out = [env.reset(seed=11, options={"disturb_steps": [1]})]
        rng = np.random.default_rng(0)
        for _ in range(steps):
            out.append(env.step(act(rng, N)))
        results.append(out)
    return results


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("num_threads", [1, 2])
def test_equals_sync_vector_env_step_for_step(mode, num_threads):
    sync, native = run_both(mode, num_threads)
    dones = 0
    for s, v in zip(sync, native):
        assert len(s) == len(v)
        for a, b in zip(s, v):
            assert_same(a, b)
        if len(s) == 5:
            dones += int(np.sum(s[2] | s[3]))
    assert dones >= 4, "the run must exercise autoreset"


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_clipping_and_random_pushes_equal_sync_vector_env(mode):
    kw = {**KW, "max_steps": 4, "push_probability": 0.4}
    sync, native = run_both(mode, 2, steps=16, kw=kw, act=wild_actions)
    for s, v in zip(sync, native):
        for a, b in zip(s, v):
            assert_same(a, b)
    infos = [step[4] for step in native[1:]]
    pushed = sum(int(np.sum(i["pushed"] & i["_pushed"])) for i in infos)
    clipped = sum(int(np.sum(i["action_clipped"] & i["_action_clipped"])) for i in infos)
    assert pushed >= 5 and clipped >= 5, (pushed, clipped)


def test_strict_vector_env_raises_on_out_of_box_actions():
    env = qpdw.KneeWalkerVectorEnv(2, out_of_bounds="raise")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="hip_duration"):
        env.step(np.array([WALK, (0.1, 1.5, 0.0, 0.0)]))
    _, _, _, _, info = env.step(np.array([WALK, WALK]))
    assert info["n"].tolist() == [1, 1] and not info["action_clipped"].any()


def test_metadata_spaces_and_make_vec():
    env = qpdw.KneeWalkerVectorEnv(3, num_threads=2)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.num_threads == 2
    assert env.action_space.shape == (3, 4) and env.observation_space.shape == (3, 2)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    made = gym.make_vec(qpdw.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(made.unwrapped, qpdw.KneeWalkerVectorEnv)
    np.testing.assert_array_equal(made.reset(seed=0)[0], obs)


def test_disabled_autoreset_needs_a_reset_mask():
    env = qpdw.KneeWalkerVectorEnv(2, autoreset_mode=AutoresetMode.DISABLED)
    env.reset(seed=0)
    _, _, terminated, _, _ = env.step(np.array([WALK, PASSIVE]))
    assert terminated.tolist() == [False, True]
    with pytest.raises(RuntimeError):
        env.step(np.array([WALK, WALK]))
    obs, info = env.reset(options={"reset_mask": terminated})
    assert info["_outcome"].tolist() == [False, True] and info["outcome"][1] == "reset"
    _, _, terminated, _, info = env.step(np.array([WALK, WALK]))
    assert not terminated.any() and info["n"].tolist() == [2, 1]


def test_a_bad_action_raises_and_leaves_the_batch_as_it_was():
    env = qpdw.KneeWalkerVectorEnv(2)
    twin = qpdw.KneeWalkerVectorEnv(2)
    env.reset(seed=0)
    twin.reset(seed=0)
    for bad in ([WALK, (0.1, -np.inf, 0.0, 0.0)], [WALK, (0.1, np.nan, 0.0, 0.0)], [WALK], np.zeros((2, 3))):
        with pytest.raises(ValueError):
            env.step(np.array(bad))
    a = env.step(np.array([WALK, WALK]))
    b = twin.step(np.array([WALK, WALK]))
    assert_same(a[0], b[0])
    assert_same(a[4], b[4])


def test_vector_reset_options_reach_every_environment():
    env = qpdw.KneeWalkerVectorEnv(2)
    obs, _ = env.reset(options={"theta": 0.4, "omega": 1.2, "slope": 0.02})
    np.testing.assert_allclose(obs, [[0.4, 1.2], [0.4, 1.2]], atol=1e-12)
    single = qpdw.KneeWalkerEnv()
    single.reset(options={"theta": 0.4, "omega": 1.2, "slope": 0.02})
    np.testing.assert_array_equal(env.step(np.array([WALK, WALK]))[0][0], single.step(WALK)[0])


def test_masked_reset_matches_sync_vector_env():
    sync = SyncVectorEnv([lambda: qpdw.KneeWalkerEnv(**KW) for _ in range(3)], autoreset_mode=AutoresetMode.DISABLED)
    native = qpdw.KneeWalkerVectorEnv(3, autoreset_mode=AutoresetMode.DISABLED, **KW)
    mask = np.array([False, True, False])
    out = []
    for env in (sync, native):
        first = env.reset(seed=[1, 2, 3])
        step = env.step(np.array([WALK, PASSIVE, WALK]))
        again = env.reset(seed=[None, 5, None], options={"reset_mask": mask})
        out.append((first, step, again, env.step(np.array([WALK, WALK, WALK]))))
    for a, b in zip(*out):
        for x, y in zip(a, b):
            assert_same(x, y)
