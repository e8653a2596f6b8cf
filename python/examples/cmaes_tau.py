"""Optimise the control vector τ through the Gymnasium environment with CMA-ES.

A deterministic policy (one τ for every step) is scored by the return of one 20-step
episode of ``qpdw/KneeWalker-v0`` (eq. 8 summed); CMA-ES (``pip install cma``) searches
τ inside the action space, then the best τ is walked for 50 steps and reported.

Usage: ``python python/examples/cmaes_tau.py [--iterations 30] [--seed 1]``.
"""

import argparse

import cma
import gymnasium as gym
import numpy as np

import qpdw


def episode_return(env: gym.Env, tau: np.ndarray) -> tuple[float, dict]:
    env.reset()
    total, done, info = 0.0, False, {}
    while not done:
        _, reward, terminated, truncated, info = env.step(tau)
        total += reward
        done = terminated or truncated
    return total, info


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    env = gym.make("qpdw/KneeWalker-v0").unwrapped
    high = env.action_space.high
    # Search in the unit box (CMA-ES likes comparable scales), mapped onto [0, high].
    es = cma.CMAEvolutionStrategy(
        [0.2, 0.15, 0.2, 0.1], 0.1, {"bounds": [0.0, 1.0], "seed": args.seed, "verbose": -9}
    )
    for it in range(args.iterations):
        xs = es.ask()
        losses = [-episode_return(env, np.asarray(x) * high)[0] for x in xs]
        es.tell(xs, losses)
        print(f"iteration {it + 1:3d}: best return {-es.result.fbest:.3f}")
    tau = np.asarray(es.result.xbest) * high
    print("best τ (amp, dur, flex, ext):", np.round(tau, 4).tolist())
    run = qpdw.simulate(qpdw.THETA0, qpdw.OMEGA0, tau=tau, max_steps=50)
    print(
        f"walking 50 steps: {run['outcome']}, {run['steps_walked']} steps "
        f"({run['stumbles']} stumbles), distance {run['distance']:.3f} m, "
        f"W_act {run['w_act']:.3f} J, c_mt {run['c_mt']}"
    )


if __name__ == "__main__":
    main()
