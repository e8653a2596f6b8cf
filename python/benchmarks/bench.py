"""Speed of the Python package (figures in docs/performance.md, section "Python").

Times are process CPU time where the comparison is within one thread (the machine is
shared, and CPU time is what the code costs), wall clock for throughput.

1. ``env.step`` on the unwrapped ``KneeWalkerEnv`` against the same walking step taken
   from Rust (``WalkingEpisode::step``, timed inside the extension by
   ``qpdw._qpdw.rust_step_timing``): both at the simulator's default accuracy (DOP853,
   rtol 1e-10, atol 1e-12), τ = (2.1681, 0.1262, 0.9002, 0.1583) from the default start
   (π/6, 58π/180), 20-step episodes (reset/new episode included in both).
2. ``KneeWalkerVectorEnv`` throughput with 1 and 2 threads.
3. Simulated seconds per CPU second, and the same for MuJoCo's Gymnasium environments
   if ``gymnasium[mujoco]`` is installed.

Usage: ``python python/benchmarks/bench.py [--episodes 200] [--num-envs 64] [--vector-steps 200]``.
"""

import argparse
import os
import time

import numpy as np

import qpdw
from qpdw import _qpdw

TAU = (2.1681, 0.1262, 0.9002, 0.1583)


def python_steps(episodes: int) -> tuple[float, int, float]:
    """(CPU seconds, steps, simulated seconds) of `episodes` episodes through env.step."""
    env = qpdw.KneeWalkerEnv()
    tau = np.array(TAU)
    steps, simulated = 0, 0.0
    start = time.process_time()
    for _ in range(episodes):
        env.reset()
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(tau)
            steps += 1
            simulated += info["step_time"]
            done = terminated or truncated
    return time.process_time() - start, steps, simulated


def rust_steps(episodes: int) -> tuple[float, int]:
    """(CPU seconds, steps) of the same episodes through WalkingEpisode::step in Rust."""
    start = time.process_time()
    _, steps = _qpdw.rust_step_timing(TAU, episodes, qpdw.MAX_STEPS)
    return time.process_time() - start, steps


def vector_rate(num_envs: int, threads: int, steps: int) -> tuple[float, float, float]:
    """(steps per wall second, simulated s per wall s, CPU µs per step over all threads)."""
    env = qpdw.KneeWalkerVectorEnv(num_envs, num_threads=threads)
    env.reset(seed=0)
    actions = np.tile(TAU, (num_envs, 1))
    simulated = 0.0
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        *_, info = env.step(actions)
        simulated += float(info["step_time"].sum())
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    n = num_envs * steps
    return n / wall, simulated / wall, cpu / n * 1e6


def mujoco_rates(steps: int) -> dict[str, float]:
    try:
        import gymnasium as gym
        import mujoco  # noqa: F401
    except ImportError:
        return {}
    out = {}
    for env_id in ("Hopper-v5", "Walker2d-v5", "HalfCheetah-v5"):
        env = gym.make(env_id).unwrapped
        env.reset(seed=0)
        env.action_space.seed(0)
        acts = [env.action_space.sample() for _ in range(steps)]
        start = time.process_time()
        for a in acts:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        cpu = time.process_time() - start
        out[env_id] = (steps / cpu, steps * env.dt / cpu)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--vector-steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    python_steps(5)  # warm-up
    # Interleaved, best of `repeats`: the machine is shared, and the minimum is the
    # measurement least disturbed by other load.
    py_runs, rs_runs = [], []
    for _ in range(args.repeats):
        py_runs.append(python_steps(args.episodes))
        rs_runs.append(rust_steps(args.episodes))
    best_py, best_rs = min(py_runs), min(rs_runs)
    py_us = best_py[0] / best_py[1] * 1e6
    rs_us = best_rs[0] / best_rs[1] * 1e6
    print(f"env.step (unwrapped, Python): {py_us:8.1f} CPU µs/step over {best_py[1]} steps")
    print(f"WalkingEpisode::step (Rust):  {rs_us:8.1f} CPU µs/step over {best_rs[1]} steps")
    print(f"Python overhead: {100 * (py_us / rs_us - 1):+.1f} %")
    print(f"single env: {best_py[2] / best_py[0]:.0f} simulated s per CPU s")

    rates = {}
    for threads in (1, 2):
        rates[threads] = max(vector_rate(args.num_envs, threads, args.vector_steps) for _ in range(args.repeats))
        print(
            f"vector env, {args.num_envs} envs, {threads} thread(s): {rates[threads][0]:9.0f} steps/s, "
            f"{rates[threads][1]:.0f} simulated s per wall s, {rates[threads][2]:.1f} CPU µs/step"
        )
    print(f"2 threads / 1 thread: {rates[2][0] / rates[1][0]:.2f}x wall-clock throughput")
    # On a shared machine the wall-clock ratio measures the load, not the code; the CPU
    # cost per step shows whether the second thread adds work (it should not).
    print(f"CPU per step, 2 threads / 1 thread: {rates[2][2] / rates[1][2]:.2f}")
    print(f"load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")

    for env_id, (sps, sim) in mujoco_rates(5000).items():
        print(f"MuJoCo {env_id}: {sps:9.0f} steps per CPU s, {sim:.0f} simulated s per CPU s")


if __name__ == "__main__":
    main()
