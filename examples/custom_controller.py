"""Write your own controller in a few lines and compare it with the paper's on the paper scenario.

A controller subclasses ``hoctl.controllers.Controller`` and implements ``compute(t, q, dq, ref)``;
internal states go in ``_reset`` and are advanced by ``self.dt`` inside ``compute``. Arrays may
carry a leading batch axis, so write element-wise NumPy.

Run: ``python examples/custom_controller.py [--T 10]``
"""

from __future__ import annotations

import argparse

import numpy as np

from hoctl import metrics
from hoctl.controllers import Controller, gain, register
from hoctl.paper import paper_scenario


@register
class PIDGravity(Controller):
    """PID on the joint error with the known gravity compensated: τ = −Kp e − Ki ∫e − Kd ė + Ĝ."""

    name = "pid-gravity"

    def __init__(self, model, *, kp=400.0, ki=800.0, kd=60.0, uncertainty=None):
        super().__init__(model, uncertainty=uncertainty)
        self.kp, self.ki, self.kd = (
            gain(g, k, self.n) for g, k in ((kp, "kp"), (ki, "ki"), (kd, "kd"))
        )

    def _reset(self, t, q, dq, ref):
        self.integral = np.zeros(self._state_shape())  # (n,) or (B, n)

    def compute(self, t, q, dq, ref):
        e, de = q - ref.q, dq - ref.dq
        tau = -self.kp * e - self.ki * self.integral - self.kd * de + self.knowledge.gravity(q)
        self.integral += self.dt * e  # advance the internal state by one control period
        return tau

    def signals(self):
        return {"integral": self.integral.copy()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=10.0, help="duration [s]")
    args = parser.parse_args(argv)
    # the "exact" mode lets the PID compensate gravity; the paper mode would hide it
    scenario = paper_scenario(T=args.T, uncertainty="exact")
    robot = scenario.load_robot()
    rows = []
    for name in ("pid-gravity", "smc", "hosmc-nna"):
        result = scenario.run(name, robot=robot)
        rows.append((name, metrics.rmse(result), metrics.max_abs_error(result, 0.5 * args.T)))
    for name, rmse, late in rows:
        print(
            f"{name:12s} RMSE {np.array2string(rmse, precision=5)}  "
            f"max|e| late {np.array2string(late, precision=3)}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
