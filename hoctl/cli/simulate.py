"""``hoctl simulate``: one controller on one scenario, metrics as a table or JSON."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

from hoctl.cli._common import (
    add_command,
    add_import_option,
    finite,
    format_table,
    metric_rows,
    print_json,
)
from hoctl.cli._scenario import (
    _pairs,
    add_save_scenario_option,
    add_scenario_options,
    save_ran,
    scenario_from_args,
)
from hoctl.errors import HoctlError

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
    p.add_argument(
        "--controller", default="hosmc-nna", help="controller name (default: hosmc-nna); see --list"
    )
    p.add_argument("--list", action="store_true", help="list the controller names and exit")
    add_scenario_options(p)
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
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar (shown on a terminal after 2 s)"
    )
    add_save_scenario_option(p)
    p.add_argument(
        "--plant-sample",
        metavar="STUDY.json:K",
        help="run on plant K of a robustness study (with the study's scenario flags)",
    )
    add_import_option(p)
    p.set_defaults(run=run)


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
        from hoctl.cli._scenario import check_numbers

        check_numbers(data, f"parameter file '{path}'")
        params.update(data)
    params.update(_pairs(pairs, "--param"))
    return params


def run(args: argparse.Namespace) -> int:
    from hoctl.controllers import available_controllers

    if args.list:
        from hoctl.controllers.registry import controller_summary

        names = available_controllers()
        width = max(len(n) for n in names)
        for name in names:
            print(f"{name:{width}s}  {controller_summary(name)}".rstrip())
        return 0
    scenario = scenario_from_args(args)
    if args.save_scenario:
        if args.plant_sample:
            raise HoctlError(
                "--save-scenario with --plant-sample: a study's sampled plant is not part of a "
                "scenario; save the scenario without it (the study re-creates the sample)."
            )
        from hoctl._io import check_writable

        check_writable(args.save_scenario)
    out_dir = Path(args.out) if args.out else None
    if out_dir is None:
        return _simulate(args, scenario, None)
    from hoctl._io import check_writable, output_folder, output_lock

    output_folder(out_dir)
    with output_lock(out_dir, "hoctl simulate (--out)"):
        for name in (f"{args.controller}.npz", f"{args.controller}_metrics.json"):
            check_writable(out_dir / name)  # before the run: nothing written, then refused
        return _simulate(args, scenario, out_dir)


def _simulate(args: argparse.Namespace, scenario, out_dir) -> int:
    from hoctl import metrics
    from hoctl.metrics import late_start_for
    from hoctl.sim.plant import plant_summary

    robot = scenario.load_robot()
    from hoctl.cli.robots import gripper_note

    note = gripper_note(robot)
    if note and not args.json:
        print(f"note: {note}", file=sys.stderr)
    given = parse_params(args.param, args.params, robot, args.controller)
    controller = scenario.controller(args.controller, robot, **given)
    options = {"saturate": not args.no_saturation, "progress": not (args.quiet or args.json)}
    if args.plant_sample:
        from hoctl.robustness import plant_sample, run_sample

        result = run_sample(scenario, controller, plant_sample(args.plant_sample), robot, **options)
    else:
        result = scenario.run(controller, robot=robot, **options)
    late_start = scenario.late_start if args.late_start is None else args.late_start
    late = late_start_for(float(result.t[-1]), late_start)
    summary = metrics.summary(result, late_start=late)
    task = task_space(result, robot, late)
    files = {}
    if out_dir is not None:
        files["result"] = str(result.save(out_dir / f"{args.controller}.npz"))
    if args.save_scenario:
        files["scenario"] = str(save_ran(scenario, args, {args.controller: given}))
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
        "friction": result.meta.get("friction"),
        "friction_compensation": {
            "setting": scenario.friction_compensation,
            "on": scenario.compensates_friction(robot),
            "what": scenario.compensation_line(robot),
        },
        "plant": result.meta.get("plant"),
        "design_warnings": list(getattr(controller.design, "warnings", None) or []),
        "metrics": {k: summary[k] for k in CLI_METRICS},
        "units": {k: metrics.unit_label(k, robot.joint_types) for k in CLI_METRICS},
        "joint_units": {k: metrics.joint_units(k, robot.joint_types) for k in CLI_METRICS},
        "joint_types": list(robot.joint_types),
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
        ran = float(result.t[-1])
        why = (
            f" (half of the {ran:g} s simulated; the late window starts at {late_start:g} s)"
            if late < late_start
            else ""
        )
        print(
            f"{args.controller} on {robot.name}: T = {payload['T']:g} s, dt = {payload['dt']:g} s, "
            f"uncertainty = {payload['uncertainty']}, late window t >= {late:g} s{why}"
        )
        print(f"plant: {plant_summary(result.meta.get('plant'))}")
        for line in (result.meta.get("plant") or {}).get("notes", []):
            print(f"plant note: {line}", file=sys.stderr)
        print(f"plant friction: {friction_line(result.meta.get('friction'))}")
        if result.meta.get("friction"):
            print(f"friction compensation: {payload['friction_compensation']['what']}")
        for w in payload["design_warnings"]:
            print(f"design: {w}", file=sys.stderr)
        if result.diverged or result.limits_violated:
            what = "DIVERGED" if result.diverged else "LEFT ITS JOINT LIMITS"
            print(f"** run {what} ** {result.message}; the metrics below cover t <= {ran:g} s")
        rows = metric_rows(summary, CLI_METRICS, robot.joint_types)
        print(format_table(("metric", *robot.joint_names), rows))
        print(
            f"tool {task['frame']}: position error rmse {task['ee_rmse']:.4g} mm, late max "
            f"{task['ee_max_error_late']:.4g} mm; orientation rmse "
            f"{task['ee_orientation_rmse']:.4g} deg, late max "
            f"{task['ee_orientation_max_error_late']:.4g} deg"
        )
        if result.message and not (result.diverged or result.limits_violated):
            print(f"note: {result.message}")
        for kind, f in files.items():
            print(f"wrote {kind}: {f}")
        if "result" in files:
            print(f"replay: hoctl play {shlex.quote(files['result'])}")
    return 1 if (result.diverged or result.limits_violated) else 0


def friction_line(friction: dict | None) -> str:
    """A result's ``meta["friction"]`` in one line."""
    if not friction:
        return "none"

    def values(xs):
        xs = [float(x) for x in xs]
        return f"{xs[0]:g}" if len(set(xs)) == 1 else " ".join(f"{x:g}" for x in xs)

    law = friction["model"]
    if law == "smooth":
        law += f", v_s = {friction['velocity_scale']:g}"
    return f"{law}; damping {values(friction['damping'])}; Coulomb {values(friction['coulomb'])}"
