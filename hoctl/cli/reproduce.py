"""``hoctl reproduce``: the whole paper in one command."""

from __future__ import annotations

import argparse
import sys
import time

from hoctl.cli._common import add_command

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "reproduce",
        "Reproduce the paper: dynamics check, Table 2 (PSO vs IPSO), the IPSO tuning (shipped "
        "parameters unless --retune), the four-controller comparison with Figures 4-7 and the "
        "playback, and report.md / report.html marking each claim reproduced or not.",
        "hoctl reproduce --quick --out paper-quick",
    )
    p.add_argument(
        "--out", default="hoctl-paper", metavar="DIR", help="output folder (default hoctl-paper)"
    )
    p.add_argument("--quick", action="store_true", help="smaller protocols (about a minute)")
    p.add_argument("--retune", action="store_true", help="re-run the PSO and IPSO tuning")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from hoctl.paper import reproduce

    t0 = time.perf_counter()

    def progress(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    report = reproduce(args.out, quick=args.quick, retune=args.retune, progress=progress)
    for c in report.claims:
        mark = "reproduced    " if c.reproduced else "NOT reproduced"
        print(f"{mark}  {c.section:12s} {c.text}\n                {c.measured}")
        if c.why and not c.reproduced:
            print(f"                why: {c.why}")
        if c.alternative and not c.reproduced:
            print(f"                with a documented change: {c.alternative}")
        if c.mujoco is not None:
            verdict = "holds" if c.mujoco else "does not hold"
            print(f"                on MuJoCo: {verdict} ({c.mujoco_measured})")
    print(f"\n{report.n_reproduced} of {len(report.claims)} claims reproduced")
    print(f"report: {report.files['report.md']} and {report.files['report.html']}")
    return 0
