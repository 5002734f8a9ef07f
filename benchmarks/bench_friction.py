"""The cost of joint friction in the plant: µs per control step of single compiled runs with the
URDF's friction (smooth and stick-slip laws, the IMEX and the time-stepping steps) against the
same run frictionless, measured in the same process, on arms whose URDFs declare friction.

Run: ``python benchmarks/bench_friction.py [--T 5]``.
"""

from __future__ import annotations

import argparse
import time

from hoctl.scenario import Scenario


def per_step(sc, name: str, robot, **kwargs) -> float:
    """µs per control step of ``sc.run`` (the controller designed once, outside the timing)."""
    ctrl = sc.controller(name, robot)
    sc.run(ctrl, robot, T=0.05, **kwargs)  # compile and warm up
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        r = sc.run(ctrl, robot, **kwargs)
        best = min(best, (time.perf_counter() - t0) / r.t.size)
    return best * 1e6


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--T", type=float, default=2.0)
    args = p.parse_args(argv)
    for arm, armature in (("panda", None), ("talos_arm", None), ("xarm7", 0.02)):
        sc = Scenario.for_robot(arm, T=args.T, armature=armature)
        robot = sc.load_robot()
        for name in ("pd", "hosmc-nna"):
            base = per_step(sc, name, robot, friction="none")
            cells = []
            for integrator, law in (("rk4", "smooth"), ("rk4", "stick-slip"),
                                    ("euler", "smooth"), ("euler", "stick-slip")):  # fmt: skip
                ref = (
                    base
                    if integrator == "rk4"
                    else per_step(sc, name, robot, friction="none", integrator=integrator)
                )
                us = per_step(sc, name, robot, friction=law, integrator=integrator)
                cells.append(f"{integrator}/{law} {us:.1f} µs ({us / ref:.2f}×)")
            print(f"{arm} {name}: frictionless rk4 {base:.1f} µs/step; " + "; ".join(cells),
                  flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
