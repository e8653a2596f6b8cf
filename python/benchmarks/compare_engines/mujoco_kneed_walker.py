"""MuJoCo on the card's kneed walker (kneed_walker.xml) for a given simulated time.

The walker starts from the card's (theta, omega) start (docs/model.md §5: straight
legs at +-theta/2, both soles on the floor, every segment turning at -omega about
the front foot's contact). With --tau it is driven by an approximation of the
card's intermittent controller (§7), evaluated every --control-period seconds
(1 ms by default) from the simulated state:

- hip: +amp on h = phi_swing_thigh - phi_stance_thigh for dur seconds from the
  step start; stance knee: -1 N m (extension hold) for the whole step;
- swing knee: +flex while the swing sole's centre is not ahead of the stance
  sole's, then 0 until the swing thigh turns down (its rate <= 0), then -ext;
- a step ends at heel strike: the swing sole touches the floor (centre below R)
  after it has risen 1 mm above it (armed) while ahead of the stance sole; the
  legs then swap roles.

With --passive no torque acts at all. Every torque is held constant between two
controller ticks, so this is a sampled, not an event-located, controller.

Two timings, both of the same trajectory:
- closed_loop: the controller's Python loop, one mj_step(nstep = period/dt) per
  tick (the physics runs in C between ticks; the loop adds Python overhead);
- replay: the generalized forces and knee latches the closed loop applied, step
  by step, replayed open-loop by mujoco.rollout (control_spec =
  mjSTATE_QFRC_APPLIED | mjSTATE_EQ_ACTIVE), one call
  into C for the whole run: the engine's own cost. MuJoCo is deterministic, so
  the replay reproduces the closed loop's final state (checked: final_state_diff).

Prints one JSON line. Times are in-process: wall (time.perf_counter) and CPU
(time.process_time) seconds; median of --repeat replays.
"""

import argparse
import json
import math
import os
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

HERE = os.path.dirname(os.path.abspath(__file__))
FOOT_RADIUS = 0.13
ARC_CENTRE_FROM_HIP = 0.66 - FOOT_RADIUS  # straight leg: hip to the sole's centre
ARMING_HEIGHT = 1e-3
FALL_HEIGHT = 0.8 * 0.66
LATCH_ANGLE = 0.05  # rad: a knee this close to straight is latched at heel strike
# The card's impact is instantaneous and keeps a knee at its stop latched through
# it; MuJoCo's soft contact spreads the impact over some 20 ms (solref 0.02), so
# a latch is not released in that window after a heel strike.
IMPACT_WINDOW = 0.02
# What the controller sets and the replay applies, step by step.
CONTROL_SPEC = int(mujoco.mjtState.mjSTATE_QFRC_APPLIED) | int(mujoco.mjtState.mjSTATE_EQ_ACTIVE)


class Walker:
    """Indices of the model's joints and feet; the legs are 0 and 1."""

    def __init__(self, model):
        jnt = lambda name: model.jnt_dofadr[model.joint(name).id]
        self.thigh = [jnt("thigh1"), jnt("thigh2")]
        self.knee = [jnt("knee1"), jnt("knee2")]
        self.hip_x, self.hip_z = jnt("hip_x"), jnt("hip_z")
        self.foot = [model.geom("foot1").id, model.geom("foot2").id]
        self.latch = [model.equality("latch1").id, model.equality("latch2").id]


def initial_state(model, data, walker, theta, omega):
    """The card's (theta, omega) start, leg 0 the stance (front) leg."""
    mujoco.mj_resetData(model, data)
    half = 0.5 * theta
    # Sole centre of the stance foot at (0, R); the hip above it along the leg.
    rx = -ARC_CENTRE_FROM_HIP * math.sin(half)
    ry = FOOT_RADIUS + ARC_CENTRE_FROM_HIP * math.cos(half)
    data.qpos[walker.hip_x], data.qpos[walker.hip_z] = rx, ry
    data.qpos[walker.thigh[0]], data.qpos[walker.thigh[1]] = half, -half
    # Rigid rotation about the contact P = (0, 0) at rate -omega (CCW positive).
    data.qvel[walker.hip_x], data.qvel[walker.hip_z] = omega * ry, -omega * rx
    data.qvel[walker.thigh[0]] = data.qvel[walker.thigh[1]] = -omega
    mujoco.mj_forward(model, data)


class Controller:
    """The sampled approximation of the card's intermittent controller."""

    def __init__(self, walker, tau, passive):
        self.w, self.tau, self.passive = walker, tau, passive
        self.stance, self.t_step, self.armed, self.phase = 0, 0.0, False, "flex"
        self.heel_strikes, self.fell_at = [], None

    def latch_stance_knee(self, data):
        """At a heel strike (and the start): latch the stance knee if it is
        (nearly) straight, unlatch the swing knee."""
        w = self.w
        data.eq_active[w.latch[1 - self.stance]] = False
        straight = data.qpos[w.knee[self.stance]] < LATCH_ANGLE
        data.eq_active[w.latch[self.stance]] = straight

    def release_latch(self, data):
        """Unlatch a latched knee whose latch pulls it towards extension (not
        within IMPACT_WINDOW of a heel strike)."""
        if self.heel_strikes and data.time - self.heel_strikes[-1] < IMPACT_WINDOW:
            return
        for leg in (0, 1):
            if data.eq_active[self.w.latch[leg]] and data.qfrc_constraint[self.w.knee[leg]] < 0.0:
                data.eq_active[self.w.latch[leg]] = False

    def tick(self, data):
        """Update the step bookkeeping, then write this tick's qfrc_applied."""
        w, sw = self.w, 1 - self.stance
        t = data.time
        clearance = data.geom_xpos[w.foot[sw]][2] - FOOT_RADIUS
        lead = data.geom_xpos[w.foot[sw]][0] - data.geom_xpos[w.foot[self.stance]][0]
        if self.fell_at is None and data.qpos[w.hip_z] < FALL_HEIGHT:
            self.fell_at = t
        if not self.armed and clearance > ARMING_HEIGHT:
            self.armed = True
        elif self.armed and clearance < 0.0 and lead > 0.0:
            self.heel_strikes.append(t)
            self.stance, sw = sw, self.stance
            self.t_step, self.armed, self.phase = t, False, "flex"
            lead = -lead
            self.latch_stance_knee(data)
        self.release_latch(data)
        data.qfrc_applied[:] = 0.0
        if self.passive:
            return
        amp, dur, flex, ext = self.tau
        if t - self.t_step < dur:
            data.qfrc_applied[w.thigh[sw]] += amp
            data.qfrc_applied[w.thigh[self.stance]] -= amp
        data.qfrc_applied[w.knee[self.stance]] = -1.0
        if self.phase == "flex" and lead > 0.0:
            self.phase = "coast"
        if self.phase == "coast" and data.qvel[w.thigh[sw]] <= 0.0:
            self.phase = "extend"
        data.qfrc_applied[w.knee[sw]] = {"flex": flex, "coast": 0.0, "extend": -ext}[self.phase]


def closed_loop(model, walker, args):
    """The controlled run; returns its timings, the controls applied at every
    physics step (generalized forces and latches) and the start and end states."""
    data = mujoco.MjData(model)
    initial_state(model, data, walker, args.theta, args.omega)
    state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start_state = np.empty(mujoco.mj_stateSize(model, state_spec))
    mujoco.mj_getState(model, data, start_state, state_spec)
    substeps = max(1, round(args.control_period / model.opt.timestep))
    ticks = math.ceil(args.t_end / (substeps * model.opt.timestep) - 1e-9)
    controller = Controller(walker, args.tau, args.passive)
    controller.latch_stance_knee(data)
    control_spec = CONTROL_SPEC
    controls = np.empty((ticks, mujoco.mj_stateSize(model, control_spec)))
    wall, cpu = time.perf_counter(), time.process_time()
    for k in range(ticks):
        controller.tick(data)
        mujoco.mj_getState(model, data, controls[k], control_spec)
        mujoco.mj_step(model, data, nstep=substeps)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    end_state = np.empty_like(start_state)
    mujoco.mj_getState(model, data, end_state, state_spec)
    return {
        "wall": wall, "cpu": cpu, "controller": controller,
        "controls": np.repeat(controls, substeps, axis=0),
        "start_state": start_state, "end_state": end_state,
        "hip_x_end": float(data.qpos[walker.hip_x]),
    }


def replay(model, run, repeat):
    """Times the open-loop replay of the closed loop's controls in one rollout call."""
    data = mujoco.MjData(model)
    control = run["controls"][np.newaxis]
    walls, cpus, state = [], [], None
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        state, _ = rollout.rollout(
            model, data, run["start_state"], control, control_spec=CONTROL_SPEC
        )
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    diff = float(np.max(np.abs(state[0, -1] - run["end_state"])))
    return statistics.median(walls), statistics.median(cpus), diff


def qpdw_end_time(path):
    """The simulated time of a `qpdw simulate --json` run: its last heel strike."""
    with open(path) as f:
        return json.load(f)["steps"][-1]["t"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--timestep", type=float, default=1e-3)
    parser.add_argument("--t-end", type=float, help="simulated time [s]")
    parser.add_argument("--qpdw-json", help="take --t-end from this qpdw simulate --json output")
    parser.add_argument("--theta", type=float, default=0.5235987755982988)
    parser.add_argument("--omega", type=float, default=1.1344640137963142)
    parser.add_argument("--tau", default="1,0.2,0.9,0.5", help="amp,dur,flex,ext")
    parser.add_argument("--passive", action="store_true", help="no torques at all")
    parser.add_argument("--control-period", type=float, default=1e-3)
    parser.add_argument("--repeat", type=int, default=5, help="replays timed (median)")
    args = parser.parse_args()
    if args.t_end is None:
        if args.qpdw_json is None:
            parser.error("give --t-end or --qpdw-json")
        args.t_end = qpdw_end_time(args.qpdw_json)
    args.tau = [float(v) for v in args.tau.split(",")]

    model = mujoco.MjModel.from_xml_path(os.path.join(HERE, "kneed_walker.xml"))
    model.opt.timestep = args.timestep
    walker = Walker(model)
    run = closed_loop(model, walker, args)
    replay_wall, replay_cpu, diff = replay(model, run, args.repeat)
    sim_time = run["controls"].shape[0] * args.timestep
    controller = run["controller"]
    print(json.dumps({
        "engine": "mujoco " + mujoco.__version__,
        "timestep": args.timestep,
        "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
        "passive": args.passive,
        "sim_time": sim_time,
        "physics_steps": run["controls"].shape[0],
        "heel_strikes": len(controller.heel_strikes),
        "fell_at": controller.fell_at,
        "hip_x_end": run["hip_x_end"],
        "closed_loop_wall_s": run["wall"],
        "closed_loop_cpu_s": run["cpu"],
        "replay_wall_s": replay_wall,
        "replay_cpu_s": replay_cpu,
        "replay_cpu_per_sim_s": replay_cpu / sim_time,
        "final_state_diff": diff,
    }))


if __name__ == "__main__":
    main()
