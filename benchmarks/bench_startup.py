"""Start-up: how long the commands take before any work of their own, against importing
Pinocchio in the same run (the machines are noisy: ratios are printed).

- ``hoctl simulate --T 1 --quiet`` on the paper's arm, warm (kernels cached): goal ≤ 4× ``python
  -c "import pinocchio"``;
- ``hoctl bench-pso``'s start-up before its first iteration: the time of ``--runs 1 --iters 1``
  minus the time one iteration takes (measured as the difference to ``--iters 2``);
- the first run with joint friction after an install: ``hoctl simulate --robot xarm7 --T 1`` with
  ``NUMBA_CACHE_DIR`` pointing at an empty folder (every kernel compiled), against the same run
  warm: the compile time.

Run: ``python benchmarks/bench_startup.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time


def run(args: list[str], env=None) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=env, cwd=tempfile.gettempdir())  # fmt: skip
    return time.perf_counter() - t0


def best(args: list[str], repeat: int, env=None) -> float:
    return min(run(args, env) for _ in range(repeat))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    py, hoctl = sys.executable, [sys.executable, "-m", "hoctl.cli"]
    run([*hoctl, "simulate", "--T", "1", "--quiet"])  # warm the kernel cache
    pin = best([py, "-c", "import pinocchio"], args.repeat)
    sim = best([*hoctl, "simulate", "--T", "1", "--quiet"], args.repeat)
    print(f"import pinocchio                 {pin:6.2f} s")
    print(f"hoctl simulate --T 1 (warm)       {sim:6.2f} s   {sim / pin:5.2f}× (goal ≤ 4)")
    with tempfile.TemporaryDirectory() as tmp:
        pso = [*hoctl, "bench-pso", "--runs", "1", "--no-plot", "--out", tmp, "--functions",
               "sphere"]  # fmt: skip
        one = best([*pso, "--iters", "1"], args.repeat)
        two = best([*pso, "--iters", "2"], args.repeat)
    print(f"hoctl bench-pso start-up          {one - (two - one):6.2f} s   (goal ≤ 0.5 s)")
    xarm = [*hoctl, "simulate", "--robot", "xarm7", "--T", "1", "--quiet"]
    warm = best(xarm, 2)
    with tempfile.TemporaryDirectory() as cache:
        cold = run(xarm, {**os.environ, "NUMBA_CACHE_DIR": cache})
    print(
        f"first friction run (cold kernels) {cold:6.2f} s   compile {cold - warm:5.1f} s "
        "(goal ≤ 15 s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
