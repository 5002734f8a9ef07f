"""The MuJoCo plant inside hoctl's loop, and the public controller step.

1. **Plant step rate.** For UR5 and Panda (MuJoCo's model of their URDFs, RK4 at 1 ms), the
   baseline measured in the same run is bare MuJoCo: ``mj_step`` called in a plain Python loop on
   the same model, with the torque written into ``qfrc_applied`` before each call. It is compared
   with a whole ``hoctl.simulate`` run of hosmc-nna on ``MujocoPlant`` (the controller, the
   logging and the divergence test included). The goal is a hoctl loop rate ≥ 50 % of bare
   ``mj_step``'s.
2. **Controller step latency.** ``ControllerStep.step`` for hosmc-nna, once per control period,
   driven by MuJoCo's loop as in examples/mujoco_own_loop.py. It is measured on Panda (7 joints,
   viscous friction) and on xArm7 (7 joints, Coulomb friction compensated): median and 99th
   percentile per call [µs]. The goal is a p99 ≤ 50 µs.

The machines are noisy (2 shared cores): rates are the best of ``--repeat`` runs.

Run: ``python benchmarks/bench_mujoco.py [--T 5] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import hoctl

ROOT = Path(__file__).resolve().parents[1]
XARM = ROOT / "tests" / "data" / "real_urdfs" / "xarm7_gripper.urdf"


def bare_rate(model, steps: int, n: int) -> float:
    """Steps per second of ``mj_step`` alone, with the torque written before each call."""
    import mujoco

    data = mujoco.MjData(model)
    tau = np.zeros(n)
    t0 = time.perf_counter()
    for _ in range(steps):
        data.qfrc_applied[:] = tau
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - t0)


def hoctl_rate(scenario, robot, plant, steps: int) -> float:
    """Steps per second of a whole hoctl.simulate run of hosmc-nna on the MuJoCo plant."""
    controller = scenario.controller("hosmc-nna", robot)
    t0 = time.perf_counter()
    scenario.run(controller, plant)
    return steps / (time.perf_counter() - t0)


def latency(robot_name, T: float) -> tuple[float, float, bool]:
    """Median and 99th percentile [µs] of ControllerStep.step in MuJoCo's loop."""
    import mujoco

    scenario = hoctl.Scenario.for_robot(robot_name, T=T, disturbance="none")
    robot = scenario.load_robot()
    ref = scenario.build_reference(robot)
    q0, dq0 = scenario.initial_state(robot, ref)
    model = hoctl.MujocoPlant(robot).model
    model.opt.timestep = scenario.dt
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q0, dq0
    step = hoctl.ControllerStep(scenario.controller("hosmc-nna", robot), ref, dt=scenario.dt)
    step.reset(q0, dq0)
    steps = round(T / scenario.dt)
    lat = np.empty(steps)
    clock = time.perf_counter
    for k in range(steps):
        t0 = clock()
        tau = step.step(k * scenario.dt, data.qpos, data.qvel)
        lat[k] = clock() - t0
        data.qfrc_applied[:] = tau
        mujoco.mj_step(model, data)
    us = lat[steps // 10 :] * 1e6  # the first tenth warms the caches
    return float(np.median(us)), float(np.percentile(us, 99)), step.compiled


def main(argv=None) -> int:
    import mujoco

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=5.0, help="simulated time per run [s]")
    parser.add_argument("--repeat", type=int, default=3, help="keep the best of N runs")
    args = parser.parse_args(argv)
    print(f"MuJoCo {mujoco.__version__}, RK4 at 1 ms, T = {args.T:g} s per run")
    print(f"{'arm':8s} {'bare mj_step [steps/s]':>23s} {'hoctl loop [steps/s]':>21s} "
          f"{'hoctl/bare':>10s}")  # fmt: skip
    for name in ("ur5", "panda"):
        scenario = hoctl.Scenario.for_robot(name, T=args.T)
        robot = scenario.load_robot()
        plant = hoctl.MujocoPlant(robot)
        steps = round(args.T / scenario.dt)
        hoctl_rate(scenario, robot, plant, steps)  # the kernels compiled or loaded, once
        model = plant.model
        model.opt.timestep = scenario.dt
        bare = max(bare_rate(model, steps, robot.nv) for _ in range(args.repeat))
        ours = max(hoctl_rate(scenario, robot, plant, steps) for _ in range(args.repeat))
        print(f"{name:8s} {bare:23.0f} {ours:21.0f} {ours / bare:10.2f}")
    print()
    print(f"{'controller step (hosmc-nna)':34s} {'median [us]':>11s} {'p99 [us]':>9s}")
    for label, name in (("panda, viscous friction", "panda"),
                        ("xarm7, Coulomb friction", str(XARM))):  # fmt: skip
        results = [latency(name, args.T) for _ in range(args.repeat)]
        med, p99, compiled = min(results, key=lambda r: r[1])
        law = "compiled" if compiled else "NumPy"
        print(f"{label + ' (' + law + ')':34s} {med:11.1f} {p99:9.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
