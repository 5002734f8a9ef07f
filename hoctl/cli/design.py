"""``hoctl design``: the gains the model gives a controller on a robot, and the bounds behind
them."""

from __future__ import annotations

import argparse

import numpy as np

from hoctl.cli._common import add_command, add_import_option, finite, format_table, print_json

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "design",
        "Design a controller's gains from the model of a robot (the bounds of what it cannot "
        "compensate along the scenario's reference) and print them with those bounds.",
        "hoctl design --robot ur5 --controller smc --uncertainty paper\n"
        "  hoctl design --robot panda --controller hosmc-nna --json",
    )
    p.add_argument(
        "--robot", default=None, help="robot name or URDF path (default: three_joint_arm)"
    )
    p.add_argument("--joints", nargs="+", metavar="JOINT", help="joints to control (others locked)")
    p.add_argument(
        "--fixed-base", action="store_true", help="weld a floating base to the world (so100, ...)"
    )
    p.add_argument("--controller", default="hosmc-nna", help="controller name (default hosmc-nna)")
    p.add_argument(
        "--uncertainty", default=None, help="paper (default), exact or nominal: what it knows"
    )
    p.add_argument(
        "--T", type=finite(0.0, open_min=True), default=None, help="horizon of the scenario [s]"
    )
    p.add_argument(
        "--disturbance", default=None, help="paper, effort or none (default: the scenario's)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_import_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from hoctl.cli._scenario import scenario_from_args
    from hoctl.cli.robots import gripper_note

    scenario = scenario_from_args(args)
    robot = scenario.load_robot()
    result = scenario.design_controller(args.controller, robot)
    out = result.describe()
    out["robot"] = robot.name
    out["joint_names"] = list(robot.joint_names)
    out["uncertainty"] = scenario.uncertainty
    if args.json:
        print_json(out)
        return 0
    note = gripper_note(robot)
    if note:
        print(f"note: {note}")
    print(
        f"{args.controller} on {robot.name} ({scenario.uncertainty} uncertainty), designed over "
        f"T = {scenario.T:g} s of the scenario's reference"
    )
    b = out["bounds"]
    rows = [(k, *b[k]) for k in ("unknown", "unknown_rate", "torque_needed", "initial_error")]
    rows.append(("effort_limit", *robot.effort_limits.tolist()))
    print("\nbounds (per joint):")
    print(format_table(("bound", *robot.joint_names), rows))
    print("\ndesigned parameters:")
    prow = []
    for key, value in out["params"].items():
        arr = np.asarray(value, dtype=float)
        if arr.size == 1:
            prow.append((key, float(arr.reshape(-1)[0])))
        elif arr.shape == (robot.nv,):
            prow.append((key, *arr.tolist()))
        else:
            prow.append((key, np.round(arr, 4).tolist()))
    width = max(len(r) for r in prow)
    prow = [(*r, *([""] * (width - len(r)))) for r in prow]
    print(format_table(("parameter", *robot.joint_names[: width - 1]), prow))
    for w in out["warnings"]:
        print(f"warning: {w}")
    return 0
