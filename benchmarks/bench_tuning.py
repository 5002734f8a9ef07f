"""Tuning throughput: closed-loop robot-steps per second of the four evaluation backends.

One iteration of a 50-particle swarm is scored by each backend (serial, batched, process, ray), next
to the floor: Pinocchio's ``abaInParallel`` (4 per step, RK4) and ``rneaInParallel`` (1 per step,
the controller's M a) alone for the same number of robot-steps. Then the wall time of a quick
tuning run (20 particles × 20 iterations) and an estimate of the paper-sized run (50 × 200, 5 s
horizon, 1 kHz) from a measured iteration.

Goals: batched ≥ 50 % of the floor and ≥ 10× serial; paper-sized run ≤ 2 min on 2 cores with
``hoctl tune``'s default backend; quick run ≤ 30 s. Run: ``python benchmarks/bench_tuning.py [--horizon 1] [--particles 50] [--skip-ray]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hoctl.paper import paper_scenario
from hoctl.tuning import TuningProblem, make_backend, tune
from hoctl.tuning.backends import auto_backend


def floor_steps_per_s(problem: TuningProblem, P: int, steps: int) -> float:
    import pinocchio as pin

    robot = problem.robot
    n = robot.nv
    pool = pin.ModelPool(robot.model, robot.n_threads)
    Q = np.asfortranarray(np.full((n, P), 0.09))
    V = np.zeros((n, P), order="F")
    T = np.zeros((n, P), order="F")
    out = np.zeros((n, P), order="F")
    nt = robot.n_threads
    t0 = time.perf_counter()
    for _ in range(steps):
        pin.rneaInParallel(nt, pool, Q, V, T, out)
        for _ in range(4):
            pin.abaInParallel(nt, pool, Q, V, T, out)
    return P * steps / (time.perf_counter() - t0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--horizon", type=float, default=1.0, help="simulated time per particle [s]"
    )
    parser.add_argument("--particles", type=int, default=50)
    parser.add_argument("--skip-ray", action="store_true", help="do not start Ray")
    parser.add_argument("--skip-runs", action="store_true", help="skip the quick tuning run")
    args = parser.parse_args(argv)
    P = args.particles
    problem = TuningProblem(scenario=paper_scenario(T=args.horizon), late_start=0.5 * args.horizon)
    steps = round(args.horizon / problem.scenario.dt)
    rng = np.random.default_rng(0)
    lo, hi = problem.bounds.T
    X = lo + (hi - lo) * rng.random((P, problem.dim))
    problem.baseline  # noqa: B018
    floor = floor_steps_per_s(problem, P, steps)
    print(f"{P} particles × {steps} steps ({args.horizon:g} s at 1 kHz), RK4\n")
    print(
        f"{'backend':10s} {'wall [s]':>9s} {'robot-steps/s':>14s} {'vs floor':>9s} {'vs serial':>10s}"
    )
    rates = {}
    names = ["serial", "batched", "process"] + ([] if args.skip_ray else ["ray"])
    for name in names:
        with make_backend(name) as backend:
            if name in ("process", "ray"):
                backend.evaluate(problem, X[:2])  # start the workers outside the timing
            t0 = time.perf_counter()
            backend.evaluate(problem, X)
            wall = time.perf_counter() - t0
        rates[name] = P * steps / wall
        print(
            f"{name:10s} {wall:9.3f} {rates[name]:14.0f} {rates[name] / floor:9.2f} "
            f"{rates[name] / rates['serial']:10.1f}"
        )
    print(
        f"{'floor':10s} {P * steps / floor:9.3f} {floor:14.0f} {1.0:9.2f} {floor / rates['serial']:10.1f}"
    )
    print(
        f"\nbatched: {100 * rates['batched'] / floor:.0f} % of the floor (goal ≥ 50 %), "
        f"{rates['batched'] / rates['serial']:.1f}× serial (goal ≥ 10×)"
    )

    full = TuningProblem()  # the paper scenario, 5 s horizon
    full.baseline  # noqa: B018
    Xf = lo + (hi - lo) * rng.random((50, full.dim))
    t0 = time.perf_counter()
    full.evaluate(Xf)
    it = time.perf_counter() - t0
    print(
        f"\none 50-particle iteration of the paper-sized run (5 s horizon), batched: {it:.2f} s → "
        f"estimated 50 × 200 run: {201 * it / 60:.1f} min"
    )
    name, options = auto_backend(full, 50)
    with make_backend(name, **options) as backend:
        backend.evaluate(full, Xf[:2])  # start the workers outside the timing
        its = []
        for _ in range(3):
            t0 = time.perf_counter()
            backend.evaluate(full, Xf)
            its.append(time.perf_counter() - t0)
    it = min(its)
    print(
        f"the same with hoctl tune's default backend (auto: {name} {options}): {it:.2f} s → "
        f"estimated 50 × 200 run: {201 * it / 60:.1f} min (goal ≤ 2 min on 2 cores)"
    )
    if not args.skip_runs:
        t0 = time.perf_counter()
        res = tune(full, n_particles=20, max_iter=20, seed=0)
        print(
            f"quick run (20 particles × 20 iterations, 5 s horizon): {time.perf_counter() - t0:.1f} s "
            f"(goal ≤ 30 s), best fitness {res.best_fitness:.4f} (untuned {res.baseline_fitness:.4f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
