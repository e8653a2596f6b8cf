"""The environments' random starts and pushes, drawn in Rust (``qpdw_control::Randomization``)
from the environment's NumPy generator: the same draws as NumPy's own ``uniform`` and
``random`` (what the Python environment drew before the draws moved to Rust), and none
at all by default."""

import numpy as np

import qpdw
from conftest import WALK


def walk(env, seed, steps):
    """The observations and push flags of one seeded episode under WALK."""
    obs = [env.reset(seed=seed)[0]]
    pushed = []
    for _ in range(steps):
        o, _, terminated, truncated, info = env.step(WALK)
        obs.append(o)
        pushed.append(bool(info["pushed"]))
        if terminated or truncated:
            break
    return np.array(obs), pushed


def test_the_default_environment_draws_nothing_and_walks_the_simulated_walk():
    env = qpdw.KneeWalkerEnv()
    runs = [walk(env, seed, 5)[0] for seed in (0, 1, 12345)]
    for r in runs[1:]:
        np.testing.assert_array_equal(r, runs[0])
    ref = qpdw.simulate(qpdw.THETA0, qpdw.OMEGA0, tau=WALK, max_steps=5)["steps"]
    np.testing.assert_array_equal(runs[0][1:, 0], ref["theta"][1:])
    np.testing.assert_array_equal(runs[0][1:, 1], ref["omega"][1:])
    env.reset(seed=3)
    before = env.np_random.bit_generator.state
    env.reset()
    assert env.np_random.bit_generator.state == before, "a default reset draws nothing"


def test_noisy_starts_and_random_pushes_are_numpys_draws():
    d_theta, d_omega, p, max_steps = 0.02, 0.05, 0.4, 6
    env = qpdw.KneeWalkerEnv(init_noise=(d_theta, d_omega), push_probability=p, max_steps=max_steps)
    seen = set()
    for seed in range(8):
        obs, pushed = walk(env, seed, max_steps)
        rng = np.random.default_rng(seed)  # Gymnasium's `np_random` for this seed
        u = rng.uniform(-1.0, 1.0, size=2)
        theta, omega = qpdw.THETA0 + d_theta * u[0], qpdw.OMEGA0 + d_omega * u[1]
        expected = set(np.flatnonzero(rng.random(max_steps) < p).tolist())
        # The draws consumed exactly what NumPy's calls consume.
        env.reset(seed=seed)
        assert env.np_random.bit_generator.state == rng.bit_generator.state
        # The same episode as a noise-free one from the drawn start with those pushes.
        plain = qpdw.KneeWalkerEnv(theta=theta, omega=omega, max_steps=max_steps)
        ref = [plain.reset(options={"disturb_steps": sorted(expected)})[0]]
        ref += [plain.step(WALK)[0] for _ in range(len(obs) - 1)]
        np.testing.assert_array_equal(obs, np.array(ref))
        assert {n for n, f in enumerate(pushed) if f} == {n for n in expected if n < len(pushed)}
        seen.add(tuple(sorted(expected)))
    assert len(seen) > 3, "the pushes follow the seed"


def test_the_vector_environment_draws_each_start_from_its_own_generator():
    kw = {"init_noise": (0.02, 0.05), "push_probability": 0.3, "max_steps": 4}
    envs = qpdw.KneeWalkerVectorEnv(3, **kw)
    obs, _ = envs.reset(seed=10)
    for i in range(3):
        single = qpdw.KneeWalkerEnv(**kw)
        np.testing.assert_array_equal(obs[i], single.reset(seed=10 + i)[0])
        assert envs.sub_np_random[i].bit_generator.state == single.np_random.bit_generator.state


def test_both_environments_list_the_shared_keyword_arguments():
    import inspect

    config = list(inspect.signature(qpdw.env.env_config).parameters)
    single = list(inspect.signature(qpdw.KneeWalkerEnv).parameters)
    vector = list(inspect.signature(qpdw.KneeWalkerVectorEnv).parameters)
    assert single == [*config, "render_mode"]
    assert vector == ["num_envs", *config, "num_threads", "autoreset_mode", "render_mode"]
