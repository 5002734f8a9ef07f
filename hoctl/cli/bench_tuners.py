"""``hoctl bench-tuners``: IPSO against PSO, CMA-ES and differential evolution on the
controller-tuning problem at equal budgets of closed-loop evaluations, and on the Table 2
benchmark functions."""

from __future__ import annotations

import argparse
import sys

from hoctl.cli._common import add_command, add_import_option, count, finite, print_json

__all__ = ["register", "run"]


def register(sub) -> None:
    from hoctl.tuning.tuners import DEFAULT_ARMS, DEFAULT_METHODS

    p = add_command(
        sub,
        "bench-tuners",
        "Compare the optimisers (hoctl's IPSO, the paper's IPSO, PSO, CMA-ES, differential "
        "evolution) on HOSMC-NNA's weight-tuning problem — the paper's arm, UR5 and a friction "
        "arm, equal budgets of closed-loop evaluations, several seeds: best fitness, evaluations "
        "to 0.95 × the design's fitness, wall time — and on the Table 2 benchmark functions; "
        "writes tuners.md and tuners.json.",
        "hoctl bench-tuners --seeds 5 --budget 600 --out results/\n"
        "  hoctl bench-tuners --robots three_joint_arm --methods ipso cma --seeds 2 --budget 150\n"
        "  hoctl bench-tuners --import examples/own_optimizer.py --methods ipso cma local-random",
    )
    p.add_argument("--robots", nargs="+", default=list(DEFAULT_ARMS), metavar="ROBOT",
                   help=f"arms to tune on (default: {' '.join(DEFAULT_ARMS)})")  # fmt: skip
    p.add_argument("--methods", nargs="+", default=list(DEFAULT_METHODS), metavar="METHOD",
                   help=f"optimisers (default: {' '.join(DEFAULT_METHODS)}; one of your own "
                   "with --import FILE)")  # fmt: skip
    p.add_argument("--seeds", type=count(1, 1000), default=5, help="seeds per arm and method "
                   "(default 5)")  # fmt: skip
    p.add_argument("--budget", type=count(10, 10**7), default=600,
                   help="closed-loop evaluations per run (default 600)")  # fmt: skip
    p.add_argument("--horizon", type=finite(0.0, open_min=True), default=2.0,
                   help="the tuning scenario's length [s] (default 2)")  # fmt: skip
    p.add_argument("--function-runs", type=count(0, 10_000), default=10,
                   help="runs per benchmark function and method, Table 2 protocol (default "
                   "10; 0: none)")  # fmt: skip
    p.add_argument("--out", default=".", help="folder for tuners.md and tuners.json")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_import_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from hoctl.tuning.tuners import compare_tuners

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    res = compare_tuners(arms=args.robots, methods=args.methods, seeds=args.seeds,
                         budget=args.budget, horizon=args.horizon,
                         function_runs=args.function_runs, progress=say)  # fmt: skip
    files = res.write(args.out)
    if args.json:
        print_json(res.to_json())
        return 0
    print(res.markdown())
    print(f"wrote {files['markdown']} and {files['json']}")
    return 0
