"""PD control with (known) gravity compensation: the simplest baseline."""

from __future__ import annotations

from dataclasses import dataclass

from hoctl.controllers.base import Controller
from hoctl.controllers.params import Gain, SoftStart, gain_field

__all__ = ["PD", "PDParams"]


@dataclass(frozen=True, eq=False)
class PDParams(SoftStart):
    """Parameters of :class:`PD` (and the :class:`~hoctl.controllers.params.SoftStart` ramp).

    Attributes:
        kp: Position gain [N·m/rad] (number, ``(n,)`` or ``(B, n)``), > 0.
        kd: Velocity gain [N·m·s/rad], > 0.
    """

    kp: Gain = gain_field(400.0)
    kd: Gain = gain_field(60.0)


class PD(Controller):
    """``τ = −Kp e − Kd ė + Ĝ(q)``, ``e = q − q_d`` (Ĝ only if the controller knows the bias).

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params: :class:`PDParams`; keyword arguments (``kp=``, ``kd=``) override its fields.
        uncertainty: Uncertainty mode.
    """

    name = "pd"
    Params = PDParams

    def compute(self, t, q, dq, ref):
        kp, kd = self.params.gains(t)
        return -kp * (q - ref.q) - kd * (dq - ref.dq) + self.knowledge.holding_torque(q, dq)

    def kernel(self, steps, record):
        from hoctl.controllers.linear_kernels import soft_start_kernel

        return soft_start_kernel(self, "pd")
