"""``hoctl simulate``: one controller on one scenario, metrics as a table or JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hoctl.cli._common import add_command, add_import_option, finite, format_table, print_json
from hoctl.errors import HoctlError, InvalidParameterError

__all__ = ["register"]

#: Metrics printed by ``hoctl simulate`` (and its JSON), per joint.
CLI_METRICS = ("rmse", "iae", "itae", "max_error_late", "settling_time", "tv_rate_late", "effort")


def register(sub) -> None:
    p = add_command(
        sub,
        "simulate",
        "Simulate one controller in closed loop (default: the paper's scenario on the paper's arm) "
        "and print tracking and chattering metrics.",
        "hoctl simulate --controller hosmc-nna --T 10 --dt 0.001 --json\n"
        "  hoctl simulate --robot panda --uncertainty exact --controller hosmc\n"
        "  hoctl simulate --robot so100 --fixed-base --controller computed-torque",
    )
    p.add_argument("--scenario", metavar="FILE", help="TOML scenario file (default: the paper's)")
    p.add_argument(
        "--robot", default=None, help="robot name or URDF path (default: three_joint_arm)"
    )
    p.add_argument("--joints", nargs="+", metavar="JOINT", help="joints to control (others locked)")
    p.add_argument(
        "--fixed-base",
        action="store_true",
        help="weld a floating base to the world (so100, so101, ...)",
    )
    p.add_argument(
        "--controller", default="hosmc-nna", help="controller name (default: hosmc-nna); see --list"
    )
    p.add_argument("--list", action="store_true", help="list the controller names and exit")
    p.add_argument(
        "--T", type=finite(0.0, open_min=True), default=None, help="duration [s] (default 10)"
    )
    p.add_argument(
        "--dt",
        type=finite(0.0, 0.1, open_min=True),
        default=None,
        help="plant step [s] (default 0.001)",
    )
    p.add_argument(
        "--control-dt",
        type=finite(0.0, 1.0, open_min=True),
        default=None,
        help="controller period [s] (default: dt)",
    )
    p.add_argument("--integrator", default=None, help="rk4 (default) or euler")
    p.add_argument(
        "--uncertainty",
        default=None,
        help="what the controller knows: paper (M known, f unknown; default), exact, nominal",
    )
    p.add_argument(
        "--disturbance",
        default=None,
        help="paper (0.5 sin t N·m; the paper's arm's default), effort (1 %% of each joint's "
        "effort limit × sin t; other robots' default) or none",
    )
    p.add_argument(
        "--initial-error",
        type=finite(-10.0, 10.0),
        default=None,
        help="q(0) - q_d(0) [rad or m] on every joint (default: 0.09 on the paper's arm, 0.9 × "
        "each joint's reference amplitude on other robots)",
    )
    p.add_argument(
        "--reference",
        default=None,
        metavar="TYPE",
        help="the reference: sinusoid, quintic, via_points, or the tool's circle or line (by "
        "inverse kinematics; docs/trajectories.md)",
    )
    p.add_argument(
        "--reference-param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a key of the reference as in a scenario file's [reference] table (JSON value), "
        "e.g. --reference circle --reference-param radius=0.05 --reference-param plane='\"xz\"'",
    )
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="controller parameter (JSON value), e.g. --param epsilon=5 "
        "--param variant='\"sigma\"'",
    )
    p.add_argument("--params", metavar="FILE", help="JSON file of controller parameters")
    p.add_argument(
        "--no-saturation", action="store_true", help="do not clip torques at the effort limits"
    )
    p.add_argument(
        "--late-start",
        type=finite(0.0),
        default=None,
        help="start of the late window [s] (default 2)",
    )
    p.add_argument("--out", metavar="DIR", help="write RESULT.npz and metrics JSON into DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_import_option(p)
    p.set_defaults(run=run)


def scenario_from_args(args: argparse.Namespace):
    """The scenario of ``--scenario FILE``; else the paper's on the paper's arm and the
    robot-aware one (:meth:`hoctl.Scenario.for_robot`) on any other robot; with the explicit
    flags applied."""
    from hoctl.paper import paper_scenario
    from hoctl.scenario import Scenario, load_scenario

    changes = {}
    for name in (
        "robot",
        "T",
        "dt",
        "control_dt",
        "integrator",
        "uncertainty",
        "disturbance",
        "initial_error",
    ):
        value = getattr(args, name, None)
        if value is not None:
            changes[name] = value
    if getattr(args, "joints", None):
        changes["joints"] = tuple(args.joints)
    if getattr(args, "fixed_base", False):
        changes["fixed_base"] = True
    if changes.get("disturbance") not in (None, "paper", "effort", "none"):
        raise InvalidParameterError(
            f"--disturbance must be 'paper', 'effort' or 'none', got {changes['disturbance']!r}."
        )
    if getattr(args, "scenario", None):
        scenario = load_scenario(args.scenario).replace(**changes)
    else:
        robot = changes.pop("robot", "three_joint_arm")
        if robot == "three_joint_arm":
            scenario = paper_scenario(**changes)
        else:
            scenario = Scenario.for_robot(robot, **changes)
    kind, pairs = getattr(args, "reference", None), getattr(args, "reference_param", [])
    if kind is None and pairs:
        raise InvalidParameterError("--reference-param needs --reference TYPE.")
    if kind is not None:
        from hoctl.scenario.toml import reference_from_dict

        table = {"type": kind, **_pairs(pairs, "--reference-param")}
        section = reference_from_dict(table, scenario.T, source="--reference")
        scenario = scenario.replace(reference=section)
    return scenario


def task_space(result, robot, late: float) -> dict:
    """The tool's tracking errors for the CLI's output: position [mm], orientation [deg]."""
    from hoctl import metrics

    task = metrics.task_summary(result, robot, late_start=late)
    scale = {"ee_rmse": 1e3, "ee_max_error_late": 1e3}
    out = {"frame": task["frame"]}
    for key in (
        "ee_rmse",
        "ee_max_error_late",
        "ee_orientation_rmse",
        "ee_orientation_max_error_late",
    ):
        out[key] = float(task[key] * scale[key]) if key in scale else float(np.degrees(task[key]))
    out["units"] = {"ee_rmse": "mm", "ee_max_error_late": "mm", "ee_orientation_rmse": "deg",
                    "ee_orientation_max_error_late": "deg"}  # fmt: skip
    return out


def _pairs(pairs: list[str], flag: str) -> dict:
    """``KEY=VALUE`` pairs, each value JSON (a bare word: a string)."""
    out: dict = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise InvalidParameterError(f"{flag} needs KEY=VALUE, got {pair!r}.")
        try:
            out[key] = json.loads(text)
        except json.JSONDecodeError:
            out[key] = text
    return out


def parse_params(
    pairs: list[str], file: str | None, robot=None, controller: str | None = None
) -> dict:
    """Controller parameters from ``--params FILE`` then ``--param KEY=VALUE`` (JSON values).

    A tuned-parameters file made for another robot or controller is refused (when ``robot`` and
    ``controller`` are given)."""
    params: dict = {}
    if file:
        from hoctl._io import read_json

        path = Path(file)
        data = read_json(path, "parameter file")
        if isinstance(data, dict) and isinstance(data.get("params"), dict):
            if robot is not None and controller is not None and "format" in data:
                from hoctl.controllers.params_file import check_params_for

                check_params_for(data, robot, controller, where=f"params file '{path}'")
            data = data["params"]
        if not isinstance(data, dict):
            raise HoctlError(f"parameter file '{path}' must hold a JSON object of parameters.")
        params.update(data)
    params.update(_pairs(pairs, "--param"))
    return params


def run(args: argparse.Namespace) -> int:
    from hoctl import metrics
    from hoctl.controllers import available_controllers
    from hoctl.metrics import late_start_for

    if args.list:
        from hoctl.controllers.registry import controller_summary

        names = available_controllers()
        width = max(len(n) for n in names)
        for name in names:
            print(f"{name:{width}s}  {controller_summary(name)}".rstrip())
        return 0
    scenario = scenario_from_args(args)
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None:
        from hoctl._io import output_folder

        output_folder(out_dir)
    robot = scenario.load_robot()
    from hoctl.cli.robots import gripper_note

    note = gripper_note(robot)
    if note and not args.json:
        print(f"note: {note}", file=sys.stderr)
    controller = scenario.controller(
        args.controller, robot, **parse_params(args.param, args.params, robot, args.controller)
    )
    result = scenario.run(controller, robot=robot, saturate=not args.no_saturation)
    late_start = scenario.late_start if args.late_start is None else args.late_start
    late = late_start_for(float(result.t[-1]), late_start)
    summary = metrics.summary(result, late_start=late)
    task = task_space(result, robot, late)
    files = {}
    if out_dir is not None:
        files["result"] = str(result.save(out_dir / f"{args.controller}.npz"))
    payload = {
        "robot": robot.name,
        "controller": args.controller,
        "T": result.meta["T"],
        "dt": result.meta["dt"],
        "late_start": late,
        "uncertainty": result.meta["uncertainty"],
        "diverged": bool(result.diverged),
        "limits_violated": bool(result.limits_violated),
        "limit_violations": result.meta.get("limit_violations", []),
        "saturated": result.saturated,
        "message": result.message,
        "metrics": {k: summary[k] for k in CLI_METRICS},
        "task_space": task,
        "files": files,
    }
    if out_dir is not None:
        from hoctl._io import jsonable, write_text

        path = out_dir / f"{args.controller}_metrics.json"
        files["metrics"] = str(path)
        text = json.dumps(jsonable(payload), indent=2, allow_nan=False)
        write_text(path, text)
    if args.json:
        print_json(payload)
    else:
        print(
            f"{args.controller} on {robot.name}: T = {payload['T']:g} s, dt = {payload['dt']:g} s, "
            f"uncertainty = {payload['uncertainty']}, late window t >= {late:g} s"
        )
        rows = [(k, *[float(x) for x in summary[k]]) for k in CLI_METRICS]
        print(format_table(("metric", *robot.joint_names), rows))
        print(
            f"tool {task['frame']}: position error rmse {task['ee_rmse']:.4g} mm, late max "
            f"{task['ee_max_error_late']:.4g} mm; orientation rmse "
            f"{task['ee_orientation_rmse']:.4g} deg, late max "
            f"{task['ee_orientation_max_error_late']:.4g} deg"
        )
        if result.message:
            print(f"note: {result.message}")
        for kind, f in files.items():
            print(f"wrote {kind}: {f}")
    return 1 if (result.diverged or result.limits_violated) else 0
