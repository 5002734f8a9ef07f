"""The tuner's own overhead per evaluation, for every optimiser: ``hoctl.tuning.tune`` on the
paper's HOSMC-NNA Ŵ(0) problem (2 s horizon, the batched backend, a checkpoint written after
every iteration, as ``hoctl tune`` does), with the backend's ``evaluate`` timed; everything
else — the optimiser's ask/tell (pycma's, SciPy's thread hand-over, the swarm's passes), the
bookkeeping, the checkpoint writes — is the overhead. Goal: ≤ 5 % of the simulation's time.
A method's first use in a process (importing pycma, loading the swarm's compiled passes) is a
one-time cost, measured apart in a 1-iteration run before the timed one.

Run: ``python benchmarks/bench_tuner_overhead.py [--iters 10] [--methods ipso cma ...]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from hoctl.paper import paper_scenario
from hoctl.tuning import BatchedBackend, TuningProblem, tune


class TimedBackend(BatchedBackend):
    """The batched backend, its time in ``evaluate`` summed."""

    name = "batched"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.seconds = 0.0

    def evaluate(self, problem, X):
        t0 = time.perf_counter()
        try:
            return super().evaluate(problem, X)
        finally:
            self.seconds += time.perf_counter() - t0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iters", type=int, default=10)
    parser.add_argument("--horizon", type=float, default=2.0)
    parser.add_argument("--methods", nargs="+", default=["ipso", "ipso-paper", "pso", "cma", "de"])
    args = parser.parse_args(argv)
    scenario = paper_scenario(T=args.horizon)
    problem = TuningProblem(scenario=scenario, late_start=scenario.late_window())
    problem.evaluate(problem.default_vector()[None, :].repeat(20, 0))  # kernels loaded, baseline
    print(f"{'method':<11} {'evaluations':>11} {'wall [s]':>9} {'simulating [s]':>15} "
          f"{'overhead/eval [ms]':>19} {'overhead / simulation':>22}")  # fmt: skip
    for method in args.methods:
        # its first use in the process — importing pycma, loading the swarm's kernels — is a
        # one-time cost, paid once per command: measured apart, then the run itself
        once = TimedBackend()
        t0 = time.perf_counter()
        tune(problem, optimizer=method, n_particles=None if method == "cma" else 20, max_iter=1,
             seed=0, backend=once)  # fmt: skip
        first_use = time.perf_counter() - t0 - once.seconds
        backend = TimedBackend()
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = tune(problem, optimizer=method, n_particles=None if method == "cma" else 20,
                       max_iter=args.iters, seed=0, backend=backend,
                       checkpoint=Path(tmp) / "checkpoint.npz")  # fmt: skip
            wall = time.perf_counter() - t0
        over = wall - backend.seconds
        print(f"{method:<11} {res.evaluations:>11} {wall:>9.2f} {backend.seconds:>15.2f} "
              f"{1e3 * over / res.evaluations:>19.3f} "
              f"{100 * over / backend.seconds:>20.2f} %  (goal ≤ 5 %); first use "
              f"{first_use:.2f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
