"""Wall time of one ``qpdw.sweep`` in one process and on a local Ray cluster (the figures
in docs/python.md, "Sweeps on Ray").

The same sweep (presets × seeds × episodes) runs three ways, and the rows are checked to
be identical:

1. in this process on one thread (``threads=1``): the baseline "one process";
2. in this process on the rayon pool of ``--threads`` threads (seeds in parallel);
3. as Ray tasks on a local cluster started here with ``ray.init(num_cpus=--cpus)``
   (one task per (preset, seed), one thread each). Starting the cluster is timed apart
   and not counted in the sweep's time.

Each is run ``--repeat`` times; the best (least disturbed) wall time is reported, with
every time listed. Usage:
``python python/benchmarks/sweep_ray.py [--presets stable,recommended] [--seeds 8] [--episodes 300] [--cpus 2]``.
"""

import argparse
import time

import ray

import qpdw


def timed(f, repeat):
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - start)
    return min(times), times, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--presets", default="stable,recommended")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--cpus", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    presets, seeds = a.presets.split(","), range(a.seeds)
    sweep = lambda **kw: qpdw.sweep(presets, seeds=seeds, episodes=a.episodes, **kw)  # noqa: E731

    one, one_all, rows = timed(lambda: sweep(threads=1), a.repeat)
    pool, pool_all, rows_pool = timed(lambda: sweep(threads=a.threads), a.repeat)
    start = time.perf_counter()
    ray.init(num_cpus=a.cpus, include_dashboard=False, log_to_driver=False)
    init = time.perf_counter() - start
    on_ray, ray_all, rows_ray = timed(sweep, a.repeat)
    ray.shutdown()
    assert rows == rows_pool == rows_ray, "the three sweeps must give identical rows"

    cells = len(presets) * a.seeds
    print(f"sweep: {len(presets)} presets x {a.seeds} seeds x {a.episodes} episodes = {cells} runs")
    fmt = lambda ts: ", ".join(f"{t:.2f}" for t in ts)  # noqa: E731
    print(f"one process, 1 thread      : {one:7.2f} s   ({fmt(one_all)})")
    print(f"one process, {a.threads} threads     : {pool:7.2f} s   ({fmt(pool_all)})  speed-up {one / pool:.2f}x")
    print(f"Ray local cluster, {a.cpus} CPUs: {on_ray:7.2f} s   ({fmt(ray_all)})  speed-up {one / on_ray:.2f}x")
    print(f"ray.init (not counted)     : {init:7.2f} s")
    print("rows identical in all three: yes")


if __name__ == "__main__":
    main()
