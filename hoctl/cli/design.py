"""``hoctl design``: the gains the model gives a controller on a robot, and the bounds behind
them."""

from __future__ import annotations

import argparse

import numpy as np

from hoctl.cli._common import add_command, add_import_option, format_table, print_json
from hoctl.cli._scenario import add_scenario_options

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "design",
        "Design a controller's gains from the model of a robot (the bounds of what it cannot "
        "compensate along the scenario's reference) and print them with those bounds.",
        "hoctl design --robot ur5 --controller smc --uncertainty paper\n"
        "  hoctl design --robot panda --controller hosmc-nna --json\n"
        "  hoctl design --robot arm.urdf --armature joint6=0.01 --no-friction --controller pd",
    )
    add_scenario_options(p)
    p.add_argument("--controller", default="hosmc-nna", help="controller name (default hosmc-nna)")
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

    from hoctl.metrics import unit_label

    quantity = {"unknown": "acceleration", "unknown_rate": "jerk", "torque_needed": "force",
                "initial_error": "position", "effort_limit": "force"}  # fmt: skip

    def unit(key: str) -> str:  # by the joints' types: rad or m, N·m or N
        return unit_label(quantity[key], robot.joint_types)

    rows = [(k, unit(k), *b[k]) for k in ("unknown", "unknown_rate", "torque_needed",
                                          "initial_error")]  # fmt: skip
    rows.append(("effort_limit", unit("effort_limit"), *robot.effort_limits.tolist()))
    print("\nbounds (per joint):")
    print(format_table(("bound", "unit", *robot.joint_names), rows))
    print("\ndesigned parameters (one value for every joint, or one per joint):")
    prow = []

    def add(key, value) -> None:
        try:
            arr = np.asarray(value, dtype=float)
        except ValueError:  # a pair of a per-joint and a common value: (lower, upper) bounds
            for part, v in zip(("lower", "upper"), value, strict=False):
                add(f"{key} ({part})", v)
            return
        if arr.size == 1:
            prow.append((key, float(arr.reshape(-1)[0]), *[""] * robot.nv))
        elif arr.shape == (robot.nv,):
            prow.append((key, "", *arr.tolist()))
        else:
            prow.append((key, str(np.round(arr, 4).tolist()), *[""] * robot.nv))

    for key, value in out["params"].items():
        add(key, value)
    print(format_table(("parameter", "every joint", *robot.joint_names), prow))
    for w in out["warnings"]:
        print(f"warning: {w}")
    return 0
