"""Start-up: how long the commands take before any work of their own, against importing
Pinocchio in the same run (the machines are noisy: ratios are printed).

- ``hoctl simulate --T 1 --quiet`` on the paper's arm, warm (kernels cached): goal ≤ 4× ``python
  -c "import pinocchio"``;
- ``hoctl bench-pso``'s start-up before its first iteration: the time of ``--runs 1 --iters 1``
  minus the time one iteration takes (measured as the difference to ``--iters 2``);
- the first run with joint friction after an install: ``hoctl simulate --robot xarm7`` (10 s
  simulated, long enough to run compiled) with ``NUMBA_CACHE_DIR`` pointing at an empty folder
  (every kernel compiled), against the same run warm: the compile time. The same with ``--T 1``,
  which runs the NumPy loop. Before the simulation kernels are compiled, a run of fewer than
  10⁵ steps runs the NumPy loop (compiling only the friction solver both loops share); the
  compilation of every kernel a compiled friction run needs (``HOCTL_COMPILED=1``) is printed
  too.

Every command runs as a user's would: Python writes and reuses its bytecode
(``PYTHONDONTWRITEBYTECODE`` is removed from the commands' environment), and each is run once
before it is timed.

Run: ``python benchmarks/bench_startup.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def run(args: list[str], env=None) -> float:
    env = ENV if env is None else env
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
    run([py, "-c", "import pinocchio"])  # bytecode written
    run([*hoctl, "simulate", "--T", "1", "--quiet"])
    pin = best([py, "-c", "import pinocchio"], args.repeat)
    sim = best([*hoctl, "simulate", "--T", "1", "--quiet"], args.repeat)
    print(f"import pinocchio                 {pin:6.2f} s")
    print(f"hoctl simulate --T 1 (warm)       {sim:6.2f} s   {sim / pin:5.2f}× (goal ≤ 4)")
    with tempfile.TemporaryDirectory() as tmp:
        pso = [*hoctl, "bench-pso", "--runs", "1", "--no-plot", "--out", tmp, "--functions",
               "sphere"]  # fmt: skip
        run([*pso, "--iters", "1"])
        one = best([*pso, "--iters", "1"], args.repeat)
        two = best([*pso, "--iters", "2"], args.repeat)
    print(f"hoctl bench-pso start-up          {one - (two - one):6.2f} s   (goal ≤ 0.5 s)")
    for T in ("10", "1"):
        xarm = [*hoctl, "simulate", "--robot", "xarm7", "--T", T, "--quiet"]
        warm = best(xarm, 2)
        with tempfile.TemporaryDirectory() as cache:
            cold = run(xarm, {**ENV, "NUMBA_CACHE_DIR": cache})
        print(
            f"first friction run, T = {T:>2} s   {cold:6.2f} s   compile {cold - warm:5.1f} s "
            "(goal ≤ 15 s)"
        )
    forced = {**ENV, "HOCTL_COMPILED": "1"}
    xarm = [*hoctl, "simulate", "--robot", "xarm7", "--T", "10", "--quiet"]
    warm = best(xarm, 2, forced)
    with tempfile.TemporaryDirectory() as cache:
        cold = run(xarm, {**forced, "NUMBA_CACHE_DIR": cache})
    print(f"every kernel compiled (HOCTL_COMPILED=1) {cold:6.2f} s   compile {cold - warm:5.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
