"""Runs the engine comparison of issue 24 in one session and prints the figures.

Every run is a whole process. The commands are interleaved (run 1 of each, then
run 2 of each, ...) so that a change in the machine's load falls on all of them
alike; each figure is the median over --runs runs. Wall time: time.perf_counter
around subprocess.run; CPU time: user + system time of the child, from
resource.getrusage(RUSAGE_CHILDREN). The Drake and MuJoCo scripts also report
their in-process times (the simulation call alone), medians taken here too.
Run it with the Python that has pydrake and mujoco (README.md); qpdw is this
workspace's release binary.
"""

import argparse
import importlib.metadata
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

LOCKED = ["simulate", "--variant", "locked", "--theta", "0.5425492360",
          "--omega", "1.0928668106", "--max-steps", "200", "--json"]
FREE = ["simulate", "--variant", "free", "--theta", "0.5235987755982988",
        "--omega", "1.1344640137963142", "--tau", "1,0.2,0.9,0.5",
        "--max-steps", "20", "--json"]


def timed(cmd):
    """One whole-process run: (wall s, CPU s, the last JSON line of its stdout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd="/tmp").stdout
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "out": json.loads(out.strip().splitlines()[-1])}


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def medians(results, keys):
    """Median of each whole-process key and of each in-process key of the outputs."""
    fig = {k: statistics.median(r[k] for r in results) for k in ("wall_s", "cpu_s")}
    for k in keys:
        fig[k] = statistics.median(r["out"][k] for r in results)
    return fig


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--qpdw", default=os.path.join(REPO, "target", "release", "qpdw"))
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    py = sys.executable
    drake = os.path.join(HERE, "drake_compass_gait.py")
    mj = os.path.join(HERE, "mujoco_kneed_walker.py")

    fig = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "versions": {p: importlib.metadata.version(p) for p in ("drake", "mujoco", "numpy")},
        "python": platform.python_version(),
        "uptime_start": uptime(),
    }
    free = timed([args.qpdw] + FREE)["out"]
    sim_time = free["steps"][-1]["t"]
    calib = timed([py, drake, "--steps", "200"])["out"]
    commands = {
        "qpdw_locked": [args.qpdw] + LOCKED,
        "qpdw_free": [args.qpdw] + FREE,
        "drake": [py, drake, "--t-end", repr(calib["t_end"])],
        "drake_import_only": [py, "-c", "import json, pydrake.examples, "
                              "pydrake.systems.analysis; print(json.dumps({}))"],
    }
    for dt in ("1e-3", "1e-4"):
        commands["mujoco_" + dt] = [py, mj, "--timestep", dt, "--t-end", repr(sim_time),
                                    "--repeat", "1"]
    results = {name: [] for name in commands}
    for _ in range(args.runs):
        for name, cmd in commands.items():
            results[name].append(timed(cmd))
    fig["uptime_end"] = uptime()
    fig["commands"] = {name: " ".join(cmd) for name, cmd in commands.items()}

    fig["qpdw_locked"] = medians(results["qpdw_locked"], [])
    fig["qpdw_locked"]["steps"] = len(results["qpdw_locked"][0]["out"]["steps"]) - 1
    fig["qpdw_locked"]["sim_time"] = results["qpdw_locked"][0]["out"]["steps"][-1]["t"]
    fig["qpdw_free"] = medians(results["qpdw_free"], [])
    fig["qpdw_free"].update(steps=len(free["steps"]) - 1, outcome=free["outcome"],
                            sim_time=sim_time)
    fig["drake"] = medians(results["drake"], ["advance_s", "advance_cpu_s"])
    fig["drake"].update({k: results["drake"][0]["out"][k]
                         for k in ("steps", "t_end", "integrator_steps")})
    fig["drake_import_only"] = medians(results["drake_import_only"], [])
    timings = ["replay_wall_s", "replay_cpu_s", "closed_loop_wall_s", "closed_loop_cpu_s"]
    for dt in ("1e-3", "1e-4"):
        name = "mujoco_" + dt
        fig[name] = medians(results[name], timings)
        fig[name].update({k: results[name][0]["out"][k] for k in (
            "sim_time", "physics_steps", "heel_strikes", "fell_at", "hip_x_end",
            "integrator", "final_state_diff")})

    ours_l, ours_f, d = fig["qpdw_locked"], fig["qpdw_free"], fig["drake"]
    ratios = {
        "drake whole-process wall / qpdw locked wall": d["wall_s"] / ours_l["wall_s"],
        "drake whole-process cpu / qpdw locked cpu": d["cpu_s"] / ours_l["cpu_s"],
        "drake AdvanceTo alone wall / qpdw locked wall": d["advance_s"] / ours_l["wall_s"],
        "drake AdvanceTo alone cpu / qpdw locked cpu": d["advance_cpu_s"] / ours_l["cpu_s"],
        "drake whole-process cpu / qpdw locked cpu, per simulated s": (
            (d["cpu_s"] / d["t_end"]) / (ours_l["cpu_s"] / ours_l["sim_time"])),
    }
    for dt in ("1e-3", "1e-4"):
        m = fig["mujoco_" + dt]
        for kind in ("replay", "closed_loop"):
            for clock in ("cpu", "wall"):
                ours = ours_f[clock + "_s"] / ours_f["sim_time"]
                theirs = m[f"{kind}_{clock}_s"] / m["sim_time"]
                ratios[f"mujoco dt {dt} {kind} {clock} / qpdw free {clock}, per simulated s"] = (
                    theirs / ours)
    fig["ratios"] = ratios
    print(json.dumps(fig, indent=1))


if __name__ == "__main__":
    main()
