"""hoctl's controller in a loop hoctl does not own: MuJoCo's ``mj_step`` loop in plain Python,
the controller called once per control period through :class:`hoctl.ControllerStep` — the way
one wires it into a real arm's fixed-rate loop (read the encoders, ``step``, write the torques).

The controller is designed on the robot's URDF (hoctl's defaults for that robot); MuJoCo steps
its own model of the same URDF (the one ``hoctl.MujocoPlant`` builds: the robot's joints, its
friction as ``frictionloss``, its rotor inertia as ``armature``, actuators bypassed). The loop's
result is then compared with ``hoctl.simulate`` on that MuJoCo plant: the two are the same
numbers. Run:

    python examples/mujoco_own_loop.py [--robot panda] [--controller hosmc-nna] [--T 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import hoctl
from hoctl.scenario import PlantChoice


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--controller", default="hosmc-nna")
    parser.add_argument("--T", type=float, default=5.0, help="duration [s]")
    args = parser.parse_args()

    import mujoco  # pip install 'hoctl[mujoco]'

    # what the controller is designed on, and the reference it tracks; the plant named is
    # MuJoCo's, so that the controllers leave out a Coulomb compensation MuJoCo's frictionloss
    # (a constraint) would turn into a negative damping (docs/controllers.md, "Joint friction")
    scenario = hoctl.Scenario.for_robot(
        args.robot, T=args.T, disturbance="none", plant=PlantChoice(kind="mujoco")
    )
    robot = scenario.load_robot()
    reference = scenario.build_reference(robot)
    q0, dq0 = scenario.initial_state(robot, reference)
    dt = scenario.dt  # the control period, and MuJoCo's step [s]

    # MuJoCo's model of the arm; your own loop from here on
    model = hoctl.MujocoPlant(robot).model
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q0, dq0
    mujoco.mj_forward(model, data)

    step = hoctl.ControllerStep(scenario.controller(args.controller, robot), reference, dt=dt)
    step.reset(q0, dq0)
    steps = round(args.T / dt)
    q_log = np.empty((steps + 1, robot.nv))
    q_log[0] = data.qpos
    latency = np.empty(steps)
    for k in range(steps):
        t = k * dt
        start = time.perf_counter()
        tau = step.step(t, data.qpos, data.qvel)  # [N·m], saturated at the effort limits
        latency[k] = time.perf_counter() - start
        data.qfrc_applied[:] = tau  # a torque at each joint: MuJoCo's actuators stay out
        mujoco.mj_step(model, data)
        q_log[k + 1] = data.qpos

    # the same run by hoctl's own loop on the MuJoCo plant
    result = scenario.run(args.controller, hoctl.MujocoPlant(robot))
    difference = float(np.abs(q_log - result.q).max())
    late = result.t >= scenario.late_window()
    error = float(np.abs(q_log - result.q_ref)[late].max())
    us = latency * 1e6
    print(
        f"{args.controller} on {robot.name}, MuJoCo {mujoco.__version__}, {steps} steps of {dt:g} s"
    )
    print(f"late max error: {error:.3g} rad")
    print(
        f"own loop vs hoctl.simulate on the MuJoCo plant: max |q difference| = {difference:.3g} rad"
    )
    print(f"controller step: median {np.median(us):.1f} us, 99th percentile "
          f"{np.percentile(us, 99):.1f} us ({'compiled' if step.compiled else 'NumPy'} law)")  # fmt: skip


if __name__ == "__main__":
    main()
