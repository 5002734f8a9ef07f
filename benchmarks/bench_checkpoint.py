"""Cost of checkpointing after every iteration (the tuner's default since a crash must lose at
most one iteration).

The same tuning run, with the same seed, is timed without a checkpoint and with one written after
every iteration (atomically: temporary file, then rename); the script prints the ratio of the two
wall times and the time of one checkpoint write next to one iteration's. On the paper's arm and on
UR5 (a robot-aware scenario, gains and weights tuned).

Goal: checkpointing every iteration costs ≤ 5 % of the run. Run:
``python benchmarks/bench_checkpoint.py [--particles 20] [--iters 10] [--horizon 1]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from hoctl.paper import paper_scenario
from hoctl.scenario import Scenario
from hoctl.tuning import TuningProblem, load_checkpoint, tune
from hoctl.tuning.tune import _save_checkpoint


def _timed(problem, args, checkpoint) -> tuple[float, object]:
    t0 = time.perf_counter()
    res = tune(
        problem,
        n_particles=args.particles,
        max_iter=args.iters,
        seed=0,
        checkpoint=checkpoint,
        checkpoint_every=1,
    )
    return time.perf_counter() - t0, res


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=20)
    parser.add_argument("--iters", type=int, default=10)
    parser.add_argument("--horizon", type=float, default=1.0)
    args = parser.parse_args(argv)
    cases = {
        "three_joint_arm": TuningProblem(
            scenario=paper_scenario(T=args.horizon), late_start=args.horizon / 2
        ),
        "ur5 (what=all)": TuningProblem(
            scenario=Scenario.for_robot("ur5", T=args.horizon),
            what="all",
            late_start=args.horizon / 2,
        ),
    }
    print(f"{args.particles} particles × {args.iters} iterations, {args.horizon:g} s horizon")
    print(
        f"{'problem':<18} {'no ckpt [s]':>12} {'ckpt [s]':>10} {'ratio':>7} "
        f"{'one write [ms]':>15} {'one iteration [ms]':>19} {'file [kB]':>10}"
    )
    for name, problem in cases.items():
        problem.baseline  # noqa: B018 - outside the timings
        plain, a = _timed(problem, args, None)
        with tempfile.TemporaryDirectory() as tmp:
            ckpt = Path(tmp) / "checkpoint.npz"
            with_ckpt, b = _timed(problem, args, ckpt)
            assert a.best_x.tolist() == b.best_x.tolist()  # same run
            state, meta = load_checkpoint(ckpt)
            reps = 50
            t0 = time.perf_counter()
            for _ in range(reps):
                _save_checkpoint(ckpt, state, meta)
            write = (time.perf_counter() - t0) / reps
            size = ckpt.stat().st_size
        per_iter = plain / (args.iters + 1)
        print(
            f"{name:<18} {plain:>12.2f} {with_ckpt:>10.2f} {with_ckpt / plain:>7.3f} "
            f"{write * 1e3:>15.2f} {per_iter * 1e3:>19.1f} {size / 1e3:>10.1f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
