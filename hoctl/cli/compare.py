"""``hoctl compare``: the scenario's controllers side by side (figures, metrics, playback)."""

from __future__ import annotations

import argparse
import shlex
import sys

from hoctl.cli._common import add_command, add_import_option, print_json
from hoctl.cli._scenario import (
    add_save_scenario_option,
    add_scenario_options,
    save_ran,
    scenario_from_args,
)
from hoctl.errors import InvalidParameterError

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "compare",
        "Run a scenario's controllers (default: the paper's four on the paper scenario) and write "
        "Figures 4-7, a metrics table (Markdown, CSV, JSON) and the Meshcat playback HTML.",
        "hoctl compare --scenario scenarios/paper.toml --out paper-out",
    )
    p.add_argument(
        "--controllers", nargs="+", metavar="NAME", help="controllers (default: the scenario's)"
    )
    add_scenario_options(p)
    p.add_argument(
        "--out", default="compare-out", metavar="DIR", help="output folder (default compare-out)"
    )
    p.add_argument("--svg", action="store_true", help="also write the figures as SVG")
    p.add_argument("--no-playback", action="store_true", help="skip the playback HTML")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME.KEY=VALUE",
        help="a parameter of controller NAME (JSON value), e.g. --param smc.epsilon=5; as a "
        "scenario file's [params.NAME]",
    )
    add_save_scenario_option(p)
    add_import_option(p)
    p.set_defaults(run=run)


def _controller_params(scenario, pairs: list[str]) -> dict:
    """The scenario's ``controller_params`` with ``--param NAME.KEY=VALUE`` over them."""
    from hoctl.cli._scenario import _pairs
    from hoctl.controllers import available_controllers

    known = set(available_controllers())
    out = {k: dict(v) for k, v in scenario.controller_params.items()}
    for pair in pairs:
        name, dot, rest = pair.partition(".")
        if not dot or "=" not in rest or name not in known:
            why = (f"names no controller ({name!r} is not one; see hoctl simulate --list)"
                   if dot and "=" in rest else "needs NAME.KEY=VALUE")  # fmt: skip
            raise InvalidParameterError(f"--param {pair!r} {why}, e.g. --param smc.epsilon=5.")
        out.setdefault(name, {}).update(_pairs([rest], f"--param {name}"))
    return out


def run(args: argparse.Namespace) -> int:
    from hoctl.compare import compare, metrics_table

    names = args.controllers or []
    twice = sorted({c for c in names if names.count(c) > 1})
    if twice:
        raise InvalidParameterError(f"--controllers lists {twice} more than once.")
    scenario = scenario_from_args(args)
    if args.param:
        scenario = scenario.replace(controller_params=_controller_params(scenario, args.param))
    if args.save_scenario:
        from hoctl._io import check_writable

        check_writable(args.save_scenario)

    def progress(msg: str) -> None:
        if not args.json:
            print(f"hoctl compare: {msg}", file=sys.stderr)

    comp = compare(
        scenario,
        controllers=args.controllers,
        out=args.out,
        formats=("png", "svg") if args.svg else ("png",),
        playback=not args.no_playback,
        progress=progress,
    )
    if args.save_scenario:
        ran = scenario.replace(controllers=tuple(comp.results))  # --controllers included
        comp.files["scenario"] = str(save_ran(ran, args))
    if args.json:
        print_json({"scenario": comp.scenario, "metrics": comp.metrics, "files": comp.files})
    else:
        print(metrics_table(comp, "md"))
        for kind, path in comp.files.items():
            if not kind.startswith("result:"):
                print(f"wrote {path}")
    failed = {k: r for k, r in comp.results.items() if r.diverged or r.limits_violated}
    for name, r in failed.items():
        what = "diverged" if r.diverged else "left its joint limits"
        path = comp.files.get(f"result:{name}")
        replay = f"; replay: hoctl play {shlex.quote(str(path))}" if path else ""
        print(f"hoctl compare: {name} {what} ({r.message}){replay}", file=sys.stderr)
    return 1 if failed else 0
