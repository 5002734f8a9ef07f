"""Speed and quality of hoctl's PSO/IPSO against pyswarms on the paper's Table 2 protocol.

Runs the whole protocol (functions x runs x iterations x particles) with

* hoctl ``pso``, ``ipso`` (spec defaults) and ``ipso`` with ``IPSOOptions.amended()``, each as one
  batched computation per function (``pso_batch``/``ipso_batch``);
* hoctl ``pso`` called once per run (no batching), to show what batching buys;
* pyswarms' ``GlobalBestPSO`` (the library a user would reach for) configured like hoctl's
  standard PSO: ``w`` 0.9 -> 0.4 (``oh_strategy={"w": "lin_variation"}``), ``c1 = c2 = 2``,
  velocity clamp ``+-0.2 (hi - lo)``, positions set to the nearest bound.

on the same objective functions, in the same process, and prints the wall times, the ratios
against pyswarms measured in this run, the share of the time spent inside the objective, and the
mean final values. pyswarms only seeds through NumPy's global generator, so its run ``r`` is
seeded with ``np.random.seed(r)``.

Usage::

    pip install -e ".[bench]"        # pyswarms 1.3 (works with NumPy 2.x)
    python benchmarks/bench_pso.py   # the full protocol: 5 functions x 50 runs x 200 x 50, D = 10
    python benchmarks/bench_pso.py --runs 10 --json
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time

import numpy as np

from hoctl.optim import IPSOOptions, PSOOptions, get_benchmark, ipso_batch, pso, pso_batch


class Timed:
    """An objective wrapper accumulating the time spent inside the objective."""

    def __init__(self, fun):
        self.fun = fun
        self.seconds = 0.0
        self.calls = 0

    def __call__(self, x):
        t0 = time.perf_counter()
        out = self.fun(x)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return out


def run_hoctl(label, keys, seeds, args):
    """Whole protocol for one hoctl optimiser: (seconds, objective seconds, finals per function)."""
    finals, total, inside = {}, 0.0, 0.0
    for key in keys:
        b = get_benchmark(key)
        fun = Timed(b.fun)
        kw = {"n_particles": args.pop, "max_iter": args.iters}
        t0 = time.perf_counter()
        if label == "hoctl pso (one call per run)":
            res = [pso(fun, b.bounds(args.dim), rng=s, **kw) for s in seeds]
        elif label == "hoctl pso":
            res = pso_batch(fun, b.bounds(args.dim), seeds, **kw)
        elif label == "hoctl ipso":
            res = ipso_batch(fun, b.bounds(args.dim), seeds, **kw)
        else:
            res = ipso_batch(fun, b.bounds(args.dim), seeds, options=IPSOOptions.amended(), **kw)
        total += time.perf_counter() - t0
        inside += fun.seconds
        finals[key] = np.array([r.fun for r in res])
    return total, inside, finals


def run_pyswarms(keys, args):
    import pyswarms as ps

    logging.getLogger("pyswarms").setLevel(logging.WARNING)
    finals, total, inside = {}, 0.0, 0.0
    o = PSOOptions()
    for key in keys:
        b = get_benchmark(key)
        lo, hi = np.full(args.dim, b.lower), np.full(args.dim, b.upper)
        vmax = o.velocity_clamp * (b.upper - b.lower)
        fun = Timed(b.fun)
        values = []
        t0 = time.perf_counter()
        for r in range(args.runs):
            np.random.seed(r)  # noqa: NPY002 - pyswarms draws from the global generator only
            opt = ps.single.GlobalBestPSO(
                n_particles=args.pop,
                dimensions=args.dim,
                options={"c1": o.c1, "c2": o.c2, "w": o.w_max},
                bounds=(lo, hi),
                oh_strategy={"w": "lin_variation"},
                bh_strategy="nearest",
                velocity_clamp=(-vmax, vmax),
            )
            cost, _ = opt.optimize(fun, iters=args.iters, verbose=False)
            values.append(cost)
        total += time.perf_counter() - t0
        inside += fun.seconds
        finals[key] = np.array(values)
    return total, inside, finals


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--iters", type=int, default=200)
    p.add_argument("--pop", type=int, default=50)
    p.add_argument("--dim", type=int, default=10)
    p.add_argument("--functions", nargs="+", default=["f1", "f2", "f3", "f4", "f5"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args(argv)

    keys = [get_benchmark(f).key for f in args.functions]
    seeds = np.random.SeedSequence(args.seed).spawn(args.runs)
    rows = {}
    for label in ("hoctl pso", "hoctl ipso", "hoctl ipso amended", "hoctl pso (one call per run)"):
        rows[label] = run_hoctl(label, keys, seeds, args)
    try:
        rows["pyswarms GlobalBestPSO"] = run_pyswarms(keys, args)
    except ImportError:
        print("pyswarms is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return 1
    base = rows["pyswarms GlobalBestPSO"][0]

    if args.json:
        out = {
            "protocol": {
                "runs": args.runs,
                "iters": args.iters,
                "pop": args.pop,
                "dim": args.dim,
                "functions": keys,
                "seed": args.seed,
            },
            "optimisers": {
                label: {
                    "seconds": sec,
                    "objective_seconds": inside,
                    "speedup_vs_pyswarms": base / sec,
                    "mean": {k: float(v.mean()) for k, v in finals.items()},
                }
                for label, (sec, inside, finals) in rows.items()
            },
        }
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0

    print(
        f"Table 2 protocol: {len(keys)} functions x {args.runs} runs x {args.iters} iterations "
        f"x {args.pop} particles, D = {args.dim}"
    )
    print()
    print(f"{'optimiser':32s} {'wall [s]':>9s} {'in objective':>13s} {'pyswarms / this':>16s}")
    for label, (sec, inside, _) in rows.items():
        print(
            f"{label:32s} {sec:9.3f} {inside:9.3f} s {100 * inside / sec:3.0f}% {base / sec:14.1f}x"
        )
    print()
    print("mean of the final best value over the runs:")
    print(f"{'optimiser':32s} " + " ".join(f"{k:>10s}" for k in keys))
    for label, (_, _, finals) in rows.items():
        print(f"{label:32s} " + " ".join(f"{finals[k].mean():10.3e}" for k in keys))
    return 0


if __name__ == "__main__":
    sys.exit(main())
