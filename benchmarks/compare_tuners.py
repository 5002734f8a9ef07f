"""IPSO against PSO on the tuning fitness at equal budget, over several seeds, and the paper's
ranking of the four controllers on a held-out 10 s run.

Part 1 tunes HOSMC-NNA's Ŵ(0) on the paper scenario (5 s horizon) with both optimisers for each
seed (same particles, iterations and seeds) and prints mean and spread of the best fitness.
Part 2 runs SMC, HOSMC-NNA, HOSMC-NN-PSO and HOSMC-NN-IPSO (the shipped parameters) on the paper
scenario for 10 s and prints late-window tracking and chattering metrics.

Run: ``python benchmarks/compare_tuners.py [--seeds 5] [--particles 20] [--iters 20]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hoctl import metrics
from hoctl.paper import paper_scenario
from hoctl.tuning import TuningProblem, tune


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--particles", type=int, default=20)
    parser.add_argument("--iters", type=int, default=20)
    parser.add_argument("--skip-tuning", action="store_true")
    args = parser.parse_args(argv)

    if not args.skip_tuning:
        problem = TuningProblem()
        print(
            f"tuning fitness, {args.particles} particles × {args.iters} iterations, "
            f"seeds 0..{args.seeds - 1} (untuned: {problem.baseline.fitness[0]:.4f})"
        )
        best = {"pso": [], "ipso": []}
        for seed in range(args.seeds):
            for opt in ("pso", "ipso"):
                t0 = time.perf_counter()
                r = tune(
                    problem,
                    optimizer=opt,
                    n_particles=args.particles,
                    max_iter=args.iters,
                    seed=seed,
                )
                best[opt].append(r.best_fitness)
                print(
                    f"  seed {seed} {opt:4s} best {r.best_fitness:.5f}  ({time.perf_counter() - t0:.1f} s)"
                )
        for opt, v in best.items():
            v = np.array(v)
            print(
                f"{opt:4s}: mean {v.mean():.5f}  std {v.std(ddof=1) if v.size > 1 else 0:.5f}  "
                f"min {v.min():.5f}  max {v.max():.5f}"
            )
        wins = int(np.sum(np.array(best["ipso"]) < np.array(best["pso"])))
        print(f"IPSO better than PSO on {wins} of {args.seeds} seeds")

    print("\nheld-out run: paper scenario, T = 10 s, late window t >= 2 s")
    scenario = paper_scenario()
    robot = scenario.load_robot()
    print(
        f"{'controller':15s} {'max|e| late [rad]':>34s} {'RMSE late [rad]':>34s} {'TV late [N·m/s]':>28s}"
    )
    for name in ("smc", "hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso"):
        r = scenario.run(name, robot=robot)
        f = lambda a: "/".join(f"{x:.3g}" for x in a)  # noqa: E731
        print(
            f"{name:15s} {f(metrics.max_abs_error(r, 2.0)):>34s} {f(metrics.rmse(r, 2.0)):>34s} "
            f"{f(metrics.tv_rate(r, 2.0)):>28s}   ITAE {f(metrics.itae(r))}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
