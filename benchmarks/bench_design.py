"""Controller design and whole-controller tuning: how long they take.

Prints the wall time of the automatic design (hoctl.controllers.design) per arm, 3 to 7 joints,
for every designed controller (the bounds are computed once per design call), and the wall time
of a quick whole-controller tuning on UR5 (hosmc-nna, --what all, 20 particles x 20 iterations)
next to the weights-only tuning of the same size, as a ratio measured in the same run.

Goal: the design of a 7-joint arm in <= 0.5 s.
Run: ``python benchmarks/bench_design.py [--repeat 3] [--skip-tuning]``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

ARMS = ("three_joint_arm", "double_pendulum", "ur5", "kinova", "panda", "xarm7")
CONTROLLERS = ("pd", "computed-torque", "smc", "hosmc", "hosmc-nna")


def best_of(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    import hoctl
    from hoctl.tuning import TuningProblem, tune

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="keep the fastest of N runs")
    parser.add_argument("--skip-tuning", action="store_true", help="only time the design")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")

    print(f"{'arm':16s} {'joints':>6s} " + " ".join(f"{c:>16s}" for c in CONTROLLERS))
    for name in ARMS:
        scenario = hoctl.Scenario.for_robot(name, T=5.0)
        robot = scenario.load_robot()
        times = [
            best_of(lambda c=c, s=scenario, r=robot: s.design_controller(c, r), args.repeat)
            for c in CONTROLLERS
        ]
        print(f"{name:16s} {robot.nv:6d} " + " ".join(f"{t * 1e3:13.1f} ms" for t in times))
    if args.skip_tuning:
        return 0
    print("\nUR5 tuning, 20 particles x 20 iterations, batched, seed 0:")
    scenario = hoctl.Scenario.for_robot("ur5", T=5.0)
    walls = {}
    for what in ("weights", "all"):
        problem = TuningProblem(scenario=scenario, controller="hosmc-nna", what=what)
        t0 = time.perf_counter()
        res = tune(problem, n_particles=20, max_iter=20, seed=0)
        walls[what] = time.perf_counter() - t0
        print(
            f"  what={what:8s} dim {problem.dim:3d}: {walls[what]:6.1f} s, fitness "
            f"{res.best_fitness:.4g} (designed {res.baseline_fitness:.4g})"
        )
    print(f"  ratio all / weights: {walls['all'] / walls['weights']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
