"""``hoctl bench-pso``: the paper's Table 2 protocol with convergence curves.

Compares standard PSO (``pso``), hoctl's default IPSO (``ipso``) and the paper's IPSO read as
literally as it stays well-posed (``ipso-paper``, ``IPSOOptions.paper()``) beside the paper's
values.
"""

from __future__ import annotations

import argparse
import math
import os

from hoctl.cli._common import add_command, count, format_table, print_json
from hoctl.errors import InvalidParameterError

__all__ = ["register", "run"]

PNG_NAME = "pso_convergence.png"
ABLATION_PNG_NAME = "pso_ablation.png"


def register(sub) -> None:
    p = add_command(
        sub,
        "bench-pso",
        "Reproduce the paper's Table 2: best/mean/std of standard PSO, hoctl's default IPSO and "
        "the paper's IPSO read as literally as it stays well-posed (IPSOOptions.paper()) over "
        "independent seeded runs on the benchmark functions, beside the paper's values, plus "
        "convergence curves (PNG).",
        "hoctl bench-pso --runs 50 --iters 200 --pop 50 --dim 10 --out results/",
    )
    p.add_argument(
        "--runs", type=count(1, 10_000), default=50, help="independent runs (default: 50)"
    )
    p.add_argument(
        "--iters", type=count(1, 10**6), default=200, help="iterations per run (default: 200)"
    )
    p.add_argument(
        "--pop", type=count(2, 100_000), default=50, help="particles per swarm (default: 50)"
    )
    p.add_argument("--dim", type=count(1, 10_000), default=10, help="dimension D (default: 10)")
    p.add_argument(
        "--functions",
        nargs="+",
        default=["f1", "f2", "f3", "f4", "f5"],
        metavar="F",
        help="benchmark keys or names: f1 sphere, f2 rosenbrock, f3 ackley, f4 rastrigin, "
        "f5 noncontinuous_rastrigin (default: all five)",
    )
    p.add_argument(
        "--seed",
        type=count(0, 2**63 - 1),
        default=0,
        help="root seed; run r uses SeedSequence(seed).spawn(runs)[r] (default: 0)",
    )
    p.add_argument(
        "--optimizers",
        nargs="+",
        default=["pso", "ipso", "ipso-paper"],
        metavar="OPT",
        help="optimisers to compare: pso (standard), ipso (hoctl's default IPSO), ipso-paper "
        "(the paper's IPSO read as literally as it stays well-posed, IPSOOptions.paper()) "
        "(default: all three)",
    )
    p.add_argument(
        "--ablation",
        action="store_true",
        help="also run IPSO with each component turned off or changed in turn, plus the paper "
        "preset as one row",
    )
    p.add_argument(
        "--ablation-base",
        choices=["ipso", "ipso-paper"],
        default="ipso",
        help="the IPSO the ablation changes one component of (default: ipso, hoctl's default)",
    )
    p.add_argument(
        "--out",
        default=".",
        metavar="DIR",
        help=f"folder for {PNG_NAME} (created if missing; default: .)",
    )
    p.add_argument("--no-plot", action="store_true", help="do not write the PNG")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def _prepare_out(folder: str) -> str:
    from hoctl._io import make_folder
    from hoctl.errors import InvalidParameterError

    try:
        make_folder(folder)  # remembered: a command that fails or is interrupted removes it empty
    except OSError as exc:
        raise InvalidParameterError(
            f"--out {folder!r} cannot be created ({exc.strerror or exc}); choose a writable folder"
        ) from exc
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidParameterError(
            f"--out {folder!r} is not a writable folder; choose another with --out DIR"
        )
    return folder


def _require_matplotlib() -> None:
    from hoctl.errors import HoctlError

    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise HoctlError(
            "the convergence plot needs matplotlib: pip install 'hoctl[viz]', or pass --no-plot"
        ) from exc


def _sci(x: float) -> str:
    if not math.isfinite(x):
        return str(x)
    return f"{x:.3e}"


def _table(result, methods: list[str]) -> str:
    from hoctl.paper.table2 import PAPER_COUNTERPART, PAPER_RELIABLE, PAPER_TABLE2

    rows = []
    for key in result.curves:
        for label in methods:
            st = result.stats(key, label)
            paper = PAPER_TABLE2.get(key, {}).get(PAPER_COUNTERPART.get(label, label))
            note = ""
            if paper is not None and not PAPER_RELIABLE.get(key, True):
                note = "paper row unreliable"
            rows.append(
                (
                    key,
                    label,
                    _sci(st.best),
                    _sci(st.mean),
                    _sci(st.std),
                    _sci(paper["best"]) if paper else "",
                    _sci(paper["mean"]) if paper else "",
                    _sci(paper["std"]) if paper else "",
                    note,
                )
            )
    headers = ("f", "method", "best", "mean", "std", "paper best", "paper mean", "paper std", "")
    return format_table(headers, rows)


def _ablation_table(result) -> str:
    keys = list(result.curves)
    rows = []
    for label in result.methods:
        rows.append((label, *(_sci(result.stats(k, label).mean) for k in keys)))
    return format_table(("variant (mean of final best)", *keys), rows)


def run(args: argparse.Namespace) -> int:
    from hoctl.optim.options import options_to_dict
    from hoctl.paper.table2 import (
        OPTIMIZERS,
        PAPER_COUNTERPART,
        PAPER_RELIABLE,
        PAPER_TABLE2,
        Table2Protocol,
        ablation_variants,
        default_methods,
        plot_convergence,
        run_table2,
    )
    from hoctl.viz.plots import save_figure

    for option in ("functions", "optimizers"):
        values = getattr(args, option)
        twice = sorted({v for v in values if values.count(v) > 1})
        if twice:
            raise InvalidParameterError(f"--{option} lists {twice} more than once.")
    if args.pop * args.dim > 10**7:
        raise InvalidParameterError(
            f"--pop {args.pop} × --dim {args.dim} = {args.pop * args.dim:,} coordinates per "
            "swarm; hoctl accepts at most 10,000,000 (80 MB per array)."
        )
    protocol = Table2Protocol(
        runs=args.runs,
        iters=args.iters,
        pop=args.pop,
        dim=args.dim,
        functions=tuple(args.functions),
        seed=args.seed,
    )
    chosen = default_methods(args.optimizers)
    out = None
    if not args.no_plot:
        out = _prepare_out(args.out)
        _require_matplotlib()  # fail before the runs, not after
    result = run_table2(protocol, chosen)
    methods = list(result.methods)
    ablations = {}
    if args.ablation:
        base = OPTIMIZERS[args.ablation_base]()
        ablations[args.ablation_base] = run_table2(protocol, ablation_variants(base))
    png = None
    if out is not None:
        png = str(save_figure(plot_convergence(result), os.path.join(out, PNG_NAME), dpi=120))
    wall = result.wall_s + sum(a.wall_s for a in ablations.values())

    if args.json:
        obj = {
            "protocol": protocol.as_dict()
            | {
                "methods": {k: options_to_dict(v) for k, v in result.methods.items()},
            },
            "results": {
                key: {
                    label: result.stats(key, label).as_dict()
                    | {
                        "mean_escapes": result.escapes[key][label],
                        "seconds": result.seconds[key][label],
                    }
                    for label in methods
                }
                for key in result.curves
            },
            "paper": {
                key: PAPER_TABLE2[key] | {"reliable": PAPER_RELIABLE[key]}
                for key in result.curves
                if key in PAPER_TABLE2
            },
            "paper_counterpart": {label: PAPER_COUNTERPART.get(label) for label in methods},
            "seconds_per_method": {label: result.method_seconds(label) for label in methods},
            "png": png,
            "wall_s": wall,
        }
        if ablations:
            obj["ablation"] = {
                base: {
                    label: {
                        "options": options_to_dict(opt),
                        "mean": {k: abl.stats(k, label).mean for k in abl.curves},
                        "std": {k: abl.stats(k, label).std for k in abl.curves},
                    }
                    for label, opt in abl.methods.items()
                }
                for base, abl in ablations.items()
            }
        print_json(obj)
        return 0

    p = protocol
    print(
        f"Table 2 protocol: {p.runs} runs x {p.iters} iterations x {p.pop} particles, "
        f"D = {p.dim}, seed {p.seed} (final best value of each run)"
    )
    print(
        "pso = standard PSO; ipso = hoctl's default IPSO (constant c1 = c2 = 2, gbest mutation\n"
        "every iteration, no escape move); ipso-paper = the paper's IPSO read as literally as\n"
        "it stays well-posed (IPSOOptions.paper()); both IPSO rows are shown beside the\n"
        "paper's IPSO (see docs/optim.md)"
    )
    print()
    print(_table(result, methods))
    unreliable = [k for k in result.curves if not PAPER_RELIABLE.get(k, True)]
    if unreliable:
        print()
        print(
            f"note: the paper's {'/'.join(unreliable)} rows are internally inconsistent "
            "(e.g. f4 PSO std 8.43 with best 2.15, mean 2.69 over 50 runs); "
            "do not read them as reliable targets"
        )
    for name, abl in ablations.items():
        print()
        print(f"ablation around {name} (mean of the final best value):")
        print(_ablation_table(abl))
    print()
    secs = ", ".join(f"{label} {result.method_seconds(label):.2f} s" for label in methods)
    print(f"time: {secs}; total {wall:.2f} s")
    if png:
        print(f"convergence curves: {png}")
    return 0
