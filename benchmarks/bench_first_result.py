"""Time to the first result on an arm hoctl has never seen: ``hoctl simulate --robot X.urdf``.

For three URDFs of the corpus (tests/data/real_urdfs/, as published, meshes absent), each run as
a new user would, in a fresh process: ``hoctl simulate --robot X.urdf --controller hosmc-nna
--T 5 --json``, measured from the command's start to its exit:

- **first**: the file copied to a new folder under a new name, with an empty cache folder
  (``XDG_CACHE_HOME``): nothing of it has been read before (the URDF's reading, the robot-aware
  scenario, the design, the compiled loop's first call for this arm's size);
- **warm**: the same file again, its URDF reading cached.

Baseline, measured in the same run: the same command on the built-in paper arm (``hoctl simulate
--controller hosmc-nna --T 5 --json``), warm. Ratios against it are printed (the machines are
noisy); the compiled kernels themselves are cached by Numba beside the installed package, so the
first run of all (right after ``pip install``) also compiles them — printed separately as
``--cold-numba``, which points ``NUMBA_CACHE_DIR`` at an empty folder.

Run: ``python benchmarks/bench_first_result.py [--repeat 3] [--cold-numba]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "data" / "real_urdfs"
ARMS = ("unitree_z1.urdf", "kinova_gen3_7dof.urdf", "so100.urdf")
COMMAND = ("simulate", "--controller", "hosmc-nna", "--T", "5", "--json")


def run(args, env) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "hoctl.cli", *args], env=env, capture_output=True, text=True
    )
    elapsed = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"hoctl {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="keep the fastest of N runs")
    parser.add_argument(
        "--cold-numba", action="store_true", help="also time a first run with no Numba cache"
    )
    args = parser.parse_args(argv)
    base_env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    run(COMMAND, base_env)  # the installed kernels compiled and cached, once
    baseline = min(run(COMMAND, base_env) for _ in range(args.repeat))
    print(f"baseline: the paper arm, warm: {baseline:.2f} s")
    print(f"{'arm':24s} {'first [s]':>10s} {'warm [s]':>9s} {'first/base':>11s} {'warm/base':>10s}")
    for name in ARMS:
        firsts, warms = [], []
        for k in range(args.repeat):
            with tempfile.TemporaryDirectory(prefix="hoctl-first-") as tmp:
                tmp = Path(tmp)
                copy = tmp / "arm" / f"new_{k}_{name}"
                copy.parent.mkdir()
                shutil.copy(CORPUS / name, copy)
                env = {**base_env, "XDG_CACHE_HOME": str(tmp / "cache")}
                robot = ("--robot", str(copy), "--out", str(tmp / "out"))
                firsts.append(run((*COMMAND, *robot), env))
                warms.append(run((*COMMAND, *robot), env))
        first, warm = min(firsts), min(warms)
        print(
            f"{name:24s} {first:10.2f} {warm:9.2f} {first / baseline:11.2f} {warm / baseline:10.2f}"
        )
    if args.cold_numba:
        with tempfile.TemporaryDirectory(prefix="hoctl-numba-") as tmp:
            env = {**base_env, "NUMBA_CACHE_DIR": tmp, "XDG_CACHE_HOME": str(Path(tmp) / "c")}
            copy = Path(tmp) / ARMS[0]
            shutil.copy(CORPUS / ARMS[0], copy)
            cold = run((*COMMAND, "--robot", str(copy)), env)
        print(f"{ARMS[0]} with no Numba cache (right after install): {cold:.2f} s, "
              f"{cold / baseline:.2f}x the baseline")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
