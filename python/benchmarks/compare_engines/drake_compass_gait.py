"""Drake's compass gait (pydrake.examples.CompassGait), passive, for N steps.

RK3 (Drake's RungeKutta3Integrator, error-controlled) at target accuracy 1e-8,
Drake's default parameters (CompassGaitParams: point feet, m_H 10 kg, m 5 kg,
l 1 m, slope 0.0525 rad) and the initial state of Drake's own compass-gait
example (stance 0, swing 0, stancedot 0.4, swingdot -2.0), which settles onto the
passive limit cycle.

Steps are heel strikes: each is one reset (an unrestricted update of the
CompassGait system), counted by the Simulator. The simulation advances to a
fixed end time; ``--steps N`` without ``--t-end`` first finds the time of the
N-th heel strike in an untimed calibration run (with a monitor, which costs a
Python call per integrator step) and then runs the timed simulation, without a
monitor, from a fresh simulator to halfway between heel strikes N and N+1.

Prints one JSON line: the steps counted, the end time, the integrator steps and
the in-process wall and CPU times of the timed AdvanceTo (time.perf_counter,
time.process_time).
"""

import argparse
import json
import time

from pydrake.examples import CompassGait
from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    Simulator,
    SimulatorConfig,
)
from pydrake.systems.framework import EventStatus


def make_simulator(accuracy, max_step):
    """A fresh Simulator of the passive CompassGait with RK3 at `accuracy`."""
    plant = CompassGait()
    simulator = Simulator(plant)
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme="runge_kutta3",
            accuracy=accuracy,
            max_step_size=max_step,
            use_error_control=True,
        ),
        simulator,
    )
    context = simulator.get_mutable_context()
    context.SetAccuracy(accuracy)
    simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    plant.get_input_port(0).FixValue(context, [0.0])
    context.get_mutable_continuous_state_vector().SetFromVector([0.0, 0.0, 0.4, -2.0])
    simulator.Initialize()
    return simulator


def heel_strike_times(accuracy, max_step, steps):
    """Times of the first steps+1 heel strikes (an untimed calibration run)."""
    simulator = make_simulator(accuracy, max_step)
    times = []

    def monitor(context):
        # An unrestricted update (the reset) has happened since the last call.
        while simulator.get_num_unrestricted_updates() > len(times):
            times.append(context.get_time())
        if len(times) > steps:
            return EventStatus.ReachedTermination(None, "enough steps")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    simulator.AdvanceTo(10.0 * (steps + 1))
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--accuracy", type=float, default=1e-8)
    parser.add_argument("--max-step", type=float, default=0.1)
    parser.add_argument(
        "--t-end", type=float, default=None,
        help="end time of the timed run (skips the calibration run)",
    )
    args = parser.parse_args()

    t_end = args.t_end
    if t_end is None:
        times = heel_strike_times(args.accuracy, args.max_step, args.steps)
        t_end = 0.5 * (times[args.steps - 1] + times[args.steps])

    simulator = make_simulator(args.accuracy, args.max_step)
    start, start_cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(t_end)
    elapsed, elapsed_cpu = time.perf_counter() - start, time.process_time() - start_cpu
    print(json.dumps({
        "engine": "drake",
        "steps": simulator.get_num_unrestricted_updates(),
        "t_end": t_end,
        "integrator_steps": simulator.get_num_steps_taken(),
        "advance_s": elapsed,
        "advance_cpu_s": elapsed_cpu,
    }))


if __name__ == "__main__":
    main()
