"""The paper's controllers on UR5 (6 joints) and Panda (7 arm joints), with their default gains.

Each joint tracks a 0.1 rad sinusoid around the robot's home posture from a 0.09 rad initial error;
the controllers know a nominal model (link masses 20 % off) and nothing of the disturbance.

Run: ``python examples/ur5_panda_tracking.py [--T 10]``
"""

from __future__ import annotations

import argparse

from hoctl import metrics
from hoctl.paper import paper_scenario

ARMS = {
    "ur5": {"robot": "ur5"},
    "panda": {"robot": "panda", "joints": tuple(f"panda_joint{i}" for i in range(1, 8))},
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=10.0, help="duration [s]")
    parser.add_argument("--uncertainty", default="nominal", help="exact or nominal")
    args = parser.parse_args(argv)
    late = min(2.0, args.T / 2)
    for arm, spec in ARMS.items():
        scenario = paper_scenario(
            **spec, T=args.T, uncertainty=args.uncertainty, disturbance="none", controller_params={}
        )
        robot = scenario.load_robot()
        for name in ("hosmc", "hosmc-nna"):
            result = scenario.run(name, robot=robot)
            worst = float(metrics.max_abs_error(result, late).max())
            print(
                f"{arm:6s} {name:10s} max|e| for t >= {late:g} s: {worst:.2e} rad"
                f"{'  (diverged)' if result.diverged else ''}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
