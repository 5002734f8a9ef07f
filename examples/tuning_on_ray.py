"""Tune HOSMC-NNA's initial network weights with IPSO, the particles of every iteration spread
over Ray tasks (a local Ray instance, or a cluster: ``--address auto`` / ``ray://host:10001``).

Run: ``python examples/tuning_on_ray.py [--particles 20] [--iters 10] [--horizon 5] [--address ADDR]``
(needs ``pip install hoctl[ray]``).
"""

from __future__ import annotations

import argparse

from hoctl.paper import paper_scenario
from hoctl.tuning import TuningProblem, tune


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=20)
    parser.add_argument("--iters", type=int, default=10)
    parser.add_argument("--horizon", type=float, default=5.0, help="simulated time per run [s]")
    parser.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    parser.add_argument("--out", default=None, help="write the params file here")
    args = parser.parse_args(argv)
    problem = TuningProblem(
        scenario=paper_scenario(T=args.horizon), late_start=min(2.0, args.horizon / 2)
    )
    result = tune(
        problem,
        optimizer="ipso",
        n_particles=args.particles,
        max_iter=args.iters,
        backend="ray",
        backend_options={"address": args.address},
        seed=0,
    )
    print(
        f"best fitness {result.best_fitness:.4f} (untuned {result.baseline_fitness:.4f}), "
        f"{result.evaluations} closed-loop runs on Ray in {result.wall_s:.1f} s"
    )
    if args.out:
        print(f"wrote {result.save_params(args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
