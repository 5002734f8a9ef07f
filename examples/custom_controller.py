"""Write your own controller in a few lines and compare it with the paper's on the paper scenario.

A controller subclasses ``hoctl.controllers.Controller``, declares its parameters as a frozen
``ControllerParams`` dataclass and implements ``compute(t, q, dq, ref)``; internal states go in
``_reset`` and are advanced by ``self.dt`` inside ``compute``. Arrays may carry a leading batch axis,
so write element-wise NumPy. Its results record its parameters and rebuild it by name.

Run: ``python examples/custom_controller.py [--T 10]``
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

import hoctl
from hoctl import metrics
from hoctl.controllers import Controller, ControllerParams, gain_field, register


@dataclass(frozen=True, eq=False)
class PIDParams(ControllerParams):
    """Gains of :class:`PIDGravity` (each a number, (n,) per joint or (B, n) per batch element)."""

    kp: float = gain_field(400.0)  # [N·m/rad]
    ki: float = gain_field(800.0)  # [N·m/(rad·s)]
    kd: float = gain_field(60.0)  # [N·m·s/rad]


@register
class PIDGravity(Controller):
    """PID on the joint error with the known gravity compensated: τ = −Kp e − Ki ∫e − Kd ė + Ĝ."""

    name = "pid-gravity"
    Params = PIDParams

    def _reset(self, t, q, dq, ref):
        self.integral = np.zeros(self._state_shape())  # (n,) or (B, n)

    def compute(self, t, q, dq, ref):
        p, e, de = self.params, q - ref.q, dq - ref.dq
        tau = -p.kp * e - p.ki * self.integral - p.kd * de + self.knowledge.gravity(q)
        self.integral += self.dt * e  # advance the internal state by one control period
        return tau

    def signals(self):
        return {"integral": self.integral.copy()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=10.0, help="duration [s]")
    args = parser.parse_args(argv)
    # the "exact" mode lets the PID compensate gravity; the paper mode would hide it
    scenario = hoctl.paper_scenario(T=args.T, uncertainty="exact")
    robot = scenario.load_robot()
    rows = []
    for name in ("pid-gravity", "smc", "hosmc-nna"):
        result = scenario.run(name, robot=robot)
        rows.append((name, metrics.rmse(result), metrics.max_abs_error(result, 0.5 * args.T)))
    first = scenario.run("pid-gravity", robot=robot)
    again = scenario.run(
        hoctl.make_controller(first.meta["controller"], robot, **first.meta["params"]), robot=robot
    )
    assert np.array_equal(first.q, again.q)  # the result's metadata rebuilds the controller
    for name, rmse, late in rows:
        print(
            f"{name:12s} RMSE {np.array2string(rmse, precision=5)}  "
            f"max|e| late {np.array2string(late, precision=3)}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
