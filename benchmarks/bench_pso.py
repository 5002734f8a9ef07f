"""Speed and quality of hoctl's PSO/IPSO against pyswarms on the paper's Table 2 protocol.

Runs the whole protocol (functions x runs x iterations x particles) with

* hoctl ``pso`` (standard), ``ipso`` (hoctl's default IPSO) and ``ipso-paper``
  (``IPSOOptions.paper()``, the paper's IPSO as literally as it stays well-posed), each as one batched computation per
  function (``pso_batch``/``ipso_batch``);
* hoctl ``pso`` called once per run (no batching), to show what batching buys;
* pyswarms' ``GlobalBestPSO`` (the library a user would reach for) configured like hoctl's
  standard PSO: ``w`` 0.9 -> 0.4 (``oh_strategy={"w": "lin_variation"}``), ``c1 = c2 = 2``,
  velocity clamp ``+-0.2 (hi - lo)``, positions set to the nearest bound.

on the same objective functions, in the same process, and prints the wall times, the ratios
against pyswarms measured in this run, the time spent inside the objective, the time the random
numbers of each hoctl optimiser cost on their own (the same draws, from the same per-run
generators, without the swarm), and the mean final values. Objective + random numbers is a floor
for hoctl's time, so ``pyswarms / floor`` bounds the ratio any implementation of the same
algorithm with the same random streams could reach. pyswarms only seeds through NumPy's global
generator, so its run ``r`` is seeded with ``np.random.seed(r)``.

With ``--repeat N`` every optimiser runs N times, interleaved, and the fastest wall time of each
is kept (the machine is shared and noisy).

Usage::

    pip install -e ".[bench]"        # pyswarms 1.3 (works with NumPy 2.x)
    python benchmarks/bench_pso.py   # the full protocol: 5 functions x 50 runs x 200 x 50, D = 10
    python benchmarks/bench_pso.py --repeat 3 --json
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time

import numpy as np

from hoctl.optim import IPSOOptions, PSOOptions, get_benchmark, ipso_batch, pso, pso_batch

HOCTL = {
    "hoctl pso": PSOOptions(),
    "hoctl ipso": IPSOOptions(),
    "hoctl ipso-paper": IPSOOptions.paper(),
}
UNBATCHED = "hoctl pso (one call per run)"
PYSWARMS = "pyswarms GlobalBestPSO"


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
    """Whole protocol for one hoctl optimiser: (seconds, objective seconds, finals, escapes)."""
    finals, escapes, total, inside = {}, {}, 0.0, 0.0
    for key in keys:
        b = get_benchmark(key)
        fun = Timed(b.fun)
        kw = {"n_particles": args.pop, "max_iter": args.iters}
        t0 = time.perf_counter()
        if label == UNBATCHED:
            res = [pso(fun, b.bounds(args.dim), rng=s, **kw) for s in seeds]
        elif isinstance(HOCTL[label], IPSOOptions):
            res = ipso_batch(fun, b.bounds(args.dim), seeds, options=HOCTL[label], **kw)
        else:
            res = pso_batch(fun, b.bounds(args.dim), seeds, options=HOCTL[label], **kw)
        total += time.perf_counter() - t0
        inside += fun.seconds
        finals[key] = np.array([r.fun for r in res])
        escapes[key] = np.array([r.n_escapes for r in res])
    return total, inside, finals, escapes


def random_number_seconds(options, keys, seeds, escapes, args):
    """Time of the random numbers alone: per run and iteration the uniform block of the move
    (``r1``, ``r2`` and, for the adaptive inertia, ``r_i``), plus one ``N(0, I)`` row per
    iteration with the gate open (mutation) and one uniform block per escape, drawn from one
    generator per run as the swarm does (the initial swarm is left out)."""
    n, d, T = args.pop, args.dim, args.iters
    ipso = isinstance(options, IPSOOptions)
    width = 2 * n * d + (n if ipso and options.inertia in ("adaptive", "literal") else 0)
    total = 0.0
    for key in keys:
        gens = [np.random.default_rng(s) for s in seeds]
        u = np.empty((len(gens), width))
        draws = [(g.random, u[r]) for r, g in enumerate(gens)]
        eta = np.empty(d)
        esc = np.empty((n, d))
        # Run r draws the gated numbers in as many iterations as its gate was open (the first
        # ones here; exact when the gate is always or never open, as for the three optimisers).
        opened = escapes[key] if ipso else np.zeros(len(gens), dtype=int)
        t0 = time.perf_counter()
        for t in range(T):
            for draw, row in draws:
                draw(out=row)
            for r in np.flatnonzero(opened > t):
                if options.escape:
                    gens[r].random(out=esc)
                if options.mutation:
                    gens[r].standard_normal(out=eta)
        total += time.perf_counter() - t0
    return total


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
    return total, inside, finals, None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--iters", type=int, default=200)
    p.add_argument("--pop", type=int, default=50)
    p.add_argument("--dim", type=int, default=10)
    p.add_argument("--functions", nargs="+", default=["f1", "f2", "f3", "f4", "f5"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--repeat", type=int, default=1, help="keep the fastest of N runs")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args(argv)

    try:
        import pyswarms  # noqa: F401
    except ImportError:
        print("pyswarms is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return 1
    keys = [get_benchmark(f).key for f in args.functions]
    seeds = np.random.SeedSequence(args.seed).spawn(args.runs)
    rows: dict[str, tuple] = {}
    rng_s: dict[str, float] = {}
    for _ in range(max(1, args.repeat)):
        for label in (*HOCTL, UNBATCHED, PYSWARMS):
            out = (
                run_pyswarms(keys, args)
                if label == PYSWARMS
                else run_hoctl(label, keys, seeds, args)
            )
            if label not in rows or out[0] < rows[label][0]:
                rows[label] = out
        for label, options in HOCTL.items():
            sec = random_number_seconds(options, keys, seeds, rows[label][3], args)
            rng_s[label] = min(rng_s.get(label, np.inf), sec)
    base = rows[PYSWARMS][0]

    if args.json:
        out = {
            "protocol": {
                "runs": args.runs,
                "iters": args.iters,
                "pop": args.pop,
                "dim": args.dim,
                "functions": keys,
                "seed": args.seed,
                "repeat": args.repeat,
            },
            "optimisers": {
                label: {
                    "seconds": sec,
                    "objective_seconds": inside,
                    "random_number_seconds": rng_s.get(label),
                    "speedup_vs_pyswarms": base / sec,
                    "speedup_bound": (base / (inside + rng_s[label]) if label in rng_s else None),
                    "mean": {k: float(v.mean()) for k, v in finals.items()},
                }
                for label, (sec, inside, finals, _) in rows.items()
            },
        }
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0

    print(
        f"Table 2 protocol: {len(keys)} functions x {args.runs} runs x {args.iters} iterations "
        f"x {args.pop} particles, D = {args.dim}"
        + (f"; fastest of {args.repeat}" if args.repeat > 1 else "")
    )
    print()
    head = ("optimiser", "wall [s]", "objective", "random nos", "rest", "pyswarms/this", "bound")
    print(
        f"{head[0]:30s} {head[1]:>9s} {head[2]:>10s} {head[3]:>10s} {head[4]:>7s} "
        f"{head[5]:>14s} {head[6]:>7s}"
    )
    for label, (sec, inside, _, _) in rows.items():
        r = rng_s.get(label)
        rest = sec - inside - (r or 0.0)
        bound = f"{base / (inside + r):6.1f}x" if r is not None else ""
        rtxt = f"{r:10.3f}" if r is not None else f"{'':10s}"
        print(
            f"{label:30s} {sec:9.3f} {inside:10.3f} {rtxt} {rest:7.3f} "
            f"{base / sec:13.1f}x {bound:>7s}"
        )
    print()
    print("objective, random nos: seconds inside the benchmark functions and drawing the same")
    print("random numbers alone; bound = pyswarms / (objective + random nos)")
    print()
    print("mean of the final best value over the runs:")
    print(f"{'optimiser':30s} " + " ".join(f"{k:>10s}" for k in keys))
    for label, (_, _, finals, _) in rows.items():
        print(f"{label:30s} " + " ".join(f"{finals[k].mean():10.3e}" for k in keys))
    return 0


if __name__ == "__main__":
    sys.exit(main())
