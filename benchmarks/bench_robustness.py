"""Robustness study throughput: a study of N plants × the paper's four controllers on the paper
arm (and a smaller one on Panda, whose URDF's joint damping the plant applies), on each backend
(serial, a process pool, a local Ray instance), in robot-steps per second next to the single-run
floor (the Pinocchio calls of one frictionless step: four ABA and one RNEA), measured in the same
run. Also the paper's robustness scenario (friction and encoders, hence the NumPy loop).

Goal: the default 200-sample, 4-controller, 5 s study on the paper arm in ≤ 60 s on 2 cores.
Run: ``python benchmarks/bench_robustness.py [--samples 200] [--T 5] [--backends serial process]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hoctl.paper import paper_scenario
from hoctl.robustness import study
from hoctl.scenario import Scenario


def floor(robot, steps: int) -> float:
    import pinocchio as pin

    m, d = robot.model, robot.data
    q, v, tau = np.full(robot.nv, 0.1), np.zeros(robot.nv), np.ones(robot.nv)
    t0 = time.perf_counter()
    for _ in range(steps):
        pin.rnea(m, d, q, v, tau)
        for _ in range(4):
            pin.aba(m, d, q, v, tau)
    return steps / (time.perf_counter() - t0)


def main(argv=None) -> int:
    from hoctl.paper import robustness_scenario

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=200)
    p.add_argument("--T", type=float, default=5.0)
    p.add_argument("--backends", nargs="+", default=["serial", "process", "ray"])
    args = p.parse_args(argv)
    cases = (
        ("paper arm", paper_scenario(T=args.T), args.samples, None),
        ("panda", Scenario.for_robot("panda", T=args.T), max(1, args.samples // 10),
         ["pd", "computed-torque", "hosmc", "hosmc-nna"]),
        ("paper robustness scenario", robustness_scenario(T=args.T), max(1, args.samples // 4),
         None),
    )  # fmt: skip
    for label, sc, n, names in cases:
        robot = sc.load_robot()
        names = names or list(sc.controllers)
        study(sc, controllers=names[:1], n=1, seed=0)  # compile and warm up outside the timing
        fl = floor(robot, 20_000)
        steps = len(names) * n * (round(args.T / sc.dt) + 1)
        base = None
        for backend in args.backends:
            t0 = time.perf_counter()
            study(sc, controllers=names, n=n, seed=0, backend=backend)
            wall = time.perf_counter() - t0
            base = base or wall
            print(
                f"{label}, {backend}: {len(names)} controllers × {n} plants × {args.T:g} s: "
                f"{wall:.1f} s ({base / wall:.2f}× serial), {steps / wall:,.0f} robot-steps/s = "
                f"{100 * steps / wall / fl:.0f} % of the single-run floor ({fl:,.0f}/s)",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
