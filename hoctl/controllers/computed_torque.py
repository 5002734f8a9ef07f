"""Computed-torque (inverse dynamics) control: the model-based baseline."""

from __future__ import annotations

from dataclasses import dataclass

from hoctl.controllers.base import Controller
from hoctl.controllers.params import Gain, SoftStart, gain_field

__all__ = ["ComputedTorque", "ComputedTorqueParams"]


@dataclass(frozen=True, eq=False)
class ComputedTorqueParams(SoftStart):
    """Parameters of :class:`ComputedTorque` (error dynamics ``ë + Kd ė + Kp e = 0``; and the
    :class:`~hoctl.controllers.params.SoftStart` ramp).

    Attributes:
        kp: Stiffness of the error dynamics [1/s²], > 0.
        kd: Damping of the error dynamics [1/s], > 0.
    """

    kp: Gain = gain_field(100.0)
    kd: Gain = gain_field(20.0)


class ComputedTorque(Controller):
    """``τ = M̂(q) (q̈_d − Kd ė − Kp e) (+ Ĉ q̇ + Ĝ)``: exact linearisation with the known model.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params: :class:`ComputedTorqueParams`; keyword arguments override its fields.
        uncertainty: Uncertainty mode.
    """

    name = "computed-torque"
    Params = ComputedTorqueParams

    def compute(self, t, q, dq, ref):
        kp, kd = self.params.gains(t)
        a = ref.ddq - kd * (dq - ref.dq) - kp * (q - ref.q)
        return self.knowledge.torque(q, dq, a, self.dt or 0.0)

    def kernel(self, steps, record):
        from hoctl.controllers.linear_kernels import soft_start_kernel

        return soft_start_kernel(self, "computed-torque")
