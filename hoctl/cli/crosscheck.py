"""``hoctl crosscheck``: the scenario's controllers on hoctl's Pinocchio plant and on a MuJoCo
plant, side by side, with a verdict per claim."""

from __future__ import annotations

import argparse
import sys

from hoctl.cli._common import add_command, add_import_option, finite, print_json
from hoctl.cli._scenario import add_scenario_options, scenario_from_args

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "crosscheck",
        "Run controllers designed on the URDF on hoctl's Pinocchio plant and on a MuJoCo plant "
        "(--plant mujoco: MuJoCo's model of the same URDF, the default; mujoco:FILE.xml: an MJCF "
        "model of the arm) and write the side-by-side report (Markdown, HTML, JSON, figures).",
        "hoctl crosscheck --robot ur5 --controllers smc hosmc hosmc-nna --out ur5-crosscheck",
    )
    p.add_argument(
        "--controllers", nargs="+", metavar="NAME", help="controllers (default: the scenario's)"
    )
    add_scenario_options(p)
    p.add_argument(
        "--bound", type=finite(0.0, open_min=True), default=None, metavar="RAD",
        help="one late-error bound for every controller (default: 1e-3 rad for the HOSMC "
        "family, 1e-2 for the others)",
    )  # fmt: skip
    p.add_argument(
        "--out", default="crosscheck-out", metavar="DIR",
        help="output folder (default crosscheck-out)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the verdicts as one JSON object")
    add_import_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from hoctl.crosscheck import crosscheck
    from hoctl.errors import InvalidParameterError

    if args.plant is not None and args.plant.strip() == "pinocchio":
        raise InvalidParameterError(
            "hoctl crosscheck compares hoctl's Pinocchio plant with a MuJoCo plant: give "
            "--plant mujoco (the default) or --plant mujoco:FILE.xml."
        )
    scenario = scenario_from_args(args)
    if args.plant is None and scenario.plant.kind != "mujoco":
        from hoctl.scenario import PlantChoice

        scenario = scenario.replace(plant=PlantChoice(kind="mujoco"))

    def progress(msg: str) -> None:
        if not args.json:
            print(f"hoctl crosscheck: {msg}", file=sys.stderr)

    check = crosscheck(
        scenario, controllers=args.controllers, out=args.out, bound=args.bound, progress=progress
    )
    if args.json:
        print_json(
            {
                "plants": list(check.plants),
                "verdicts": [vars(v) for v in check.verdicts],
                "files": check.files,
            }
        )
        return 0
    for note in check.notes:
        print(f"MuJoCo plant: {note}", file=sys.stderr)
    print(f"{check.n_holding} of {len(check.verdicts)} claims hold on both plants:")
    for v in check.verdicts:
        print(f"  [{'holds' if v.holds else 'FAILS'}] {v.claim}: {v.measured}")
    for kind, path in check.files.items():
        if not kind.startswith("result:"):
            print(f"wrote {path}")
    return 0
