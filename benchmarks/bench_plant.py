"""The plant's effects in the compiled loop: the paper's robustness scenario (joint friction and
16-bit encoders), one hosmc-nna run on the compiled loop against the NumPy loop in the same
process (interleaved, best of ``--repeat``), then the robustness study of ``hoctl reproduce``
(the four controllers on ``--plants`` sampled plants, the process backend on a multi-core
machine) timed end to end.

Goals: the single run ≥ 3× the NumPy loop; the study ≥ 3× faster than the NumPy-loop-bound
118 s it took when sensors sent runs to the NumPy loop (docs/performance.md).
Run: ``python benchmarks/bench_plant.py [--repeat 3] [--plants 40] [--no-study]``.
"""

from __future__ import annotations

import argparse
import os
import time


def single_runs(repeat: int) -> None:
    from hoctl.paper import robustness_scenario

    sc = robustness_scenario()
    arm = sc.load_robot()
    ctrl = sc.controller("hosmc-nna", arm)
    sc.run(ctrl, arm, T=0.5)  # compile and warm up outside the timing
    sc.run(ctrl, arm, T=0.5, compiled=False)
    best = {True: float("inf"), False: float("inf")}
    for _ in range(repeat):
        for compiled in (True, False):
            t0 = time.perf_counter()
            r = sc.run(ctrl, arm, compiled=compiled)
            best[compiled] = min(best[compiled], time.perf_counter() - t0)
    steps = r.t.size
    print(
        f"robustness scenario, hosmc-nna, T = {sc.T:g} s ({steps} steps, {r.meta['integrator']},"
        f" encoder {r.meta['sensor']['quantization']:.3g} rad)"
    )
    for compiled in (True, False):
        label = "compiled loop" if compiled else "NumPy loop"
        print(f"  {label:14s} {best[compiled]:6.3f} s  {1e6 * best[compiled] / steps:7.1f} µs/step")
    print(f"  ratio          {best[False] / best[True]:6.2f}×  (goal ≥ 3×)")


def study_run(plants: int) -> None:
    from hoctl.paper import robustness_scenario
    from hoctl.robustness import study

    backend = "process" if (os.cpu_count() or 1) > 1 else "serial"
    t0 = time.perf_counter()
    res = study(robustness_scenario(), n=plants, seed=0, backend=backend)
    dt = time.perf_counter() - t0
    print(
        f"robustness study of hoctl reproduce: 4 controllers × {plants} plants, {backend} "
        f"backend: {dt:.1f} s  ({118.0 / dt:.2f}× faster than 118 s; goal ≥ 3×)"
    )
    print(res.ranking_table().splitlines()[0][:100])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--plants", type=int, default=40)
    p.add_argument("--no-study", action="store_true")
    args = p.parse_args(argv)
    single_runs(args.repeat)
    if not args.no_study:
        study_run(args.plants)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
