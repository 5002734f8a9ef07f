"""The tool of a UR5 (or any arm) draws a 10 cm circle: a task-space path, solved into a joint
reference by inverse kinematics, tracked by three controllers; the tool's errors in millimetres
and degrees, and the figures of the tool's path and error.

The robot-aware scenario of the arm with a Cartesian reference — what a scenario file's
``[reference] type = "circle"`` gives — and the defaults a user gets (the controller knows M(q),
not the rest of the dynamics; a sinusoidal disturbance).

Run: ``python examples/cartesian_circle.py [--robot ur5] [--T 6] [--out DIR]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import hoctl
from hoctl import metrics
from hoctl.scenario import CircleSection, Scenario
from hoctl.viz import plots

CONTROLLERS = ("computed-torque", "smc", "hosmc-nna")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="ur5")
    p.add_argument("--T", type=float, default=6.0, help="duration [s]")
    p.add_argument("--radius", type=float, default=0.1, help="circle radius [m]")
    p.add_argument("--out", default=None, help="write tool_path.png and tool_error.png here")
    args = p.parse_args(argv)

    robot = hoctl.load_robot(args.robot)
    circle = CircleSection(radius=args.radius, plane="xy", period=4.0)
    scenario = Scenario.for_robot(robot, reference=circle, T=args.T)
    print(scenario.describe()["reference"], f"— tool frame {robot.tool_frame}")
    results = [scenario.run(name, robot) for name in CONTROLLERS]
    late = scenario.late_window()
    print(f"\n{'controller':16s} {'rmse [mm]':>10s} {'late max [mm]':>14s} {'late max [deg]':>15s}")
    for name, r in zip(CONTROLLERS, results, strict=True):
        t = metrics.task_summary(r, robot, late_start=late)
        print(
            f"{name:16s} {1e3 * t['ee_rmse']:10.3f} {1e3 * t['ee_max_error_late']:14.2e} "
            f"{t['ee_orientation_max_error_late'] * 57.29577951308232:15.2e}"
        )
    if args.out:
        out = Path(args.out)
        for kind, stem in (("ee_path", "tool_path"), ("ee", "tool_error")):
            fig, _ = plots.plot_results(results, kind, robot=robot, late_start=late)
            print("wrote", plots.save_figure(fig, out / f"{stem}.png", dpi=100))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
