"""pycma drives the environment as a new user would: its candidates go straight to
`env.step`, out-of-box ones included (they are clipped, not an error)."""

import os

import gymnasium as gym
import numpy as np
import pytest

import qpdw  # noqa: F401  (registers the environment)

if os.environ.get("QPDW_TEST_CMA") == "1":
    import cma  # CI installs it: a missing pycma is a failure there, not a skip
else:
    cma = pytest.importorskip("cma")


def episode_return(env, tau):
    env.reset()
    total, done, clipped = 0.0, False, False
    while not done:
        _, reward, terminated, truncated, info = env.step(tau)
        total += reward
        clipped |= info["action_clipped"]
        done = terminated or truncated
    return total, clipped


def test_cma_es_runs_100_evaluations_through_the_env():
    env = gym.make("qpdw/KneeWalker-v0")
    # Starting near τ_HipDur's bound 1 with a wide σ: many candidates leave the box.
    es = cma.CMAEvolutionStrategy([1.0, 0.9, 1.0, 0.5], 0.6, {"seed": 3, "verbose": -9, "maxfevals": 100})
    evaluations, clipped, returns = 0, 0, []
    while not es.stop():
        xs = es.ask()
        scores = [episode_return(env, x) for x in xs]
        es.tell(xs, [-r for r, _ in scores])
        evaluations += len(xs)
        clipped += sum(c for _, c in scores)
        returns += [r for r, _ in scores]
    assert evaluations >= 100
    assert clipped > 0, "the run must exercise out-of-box candidates"
    assert np.all(np.isfinite(returns)) and max(returns) > 0.0
