"""Computed-torque (inverse dynamics) control: the model-based baseline."""

from __future__ import annotations

from dataclasses import dataclass

from hoctl.controllers.base import Controller
from hoctl.controllers.params import ControllerParams, Gain, gain_field

__all__ = ["ComputedTorque", "ComputedTorqueParams"]


@dataclass(frozen=True, eq=False)
class ComputedTorqueParams(ControllerParams):
    """Parameters of :class:`ComputedTorque` (error dynamics ``ë + Kd ė + Kp e = 0``).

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
        p = self.params
        a = ref.ddq - p.kd * (dq - ref.dq) - p.kp * (q - ref.q)
        return self.knowledge.torque(q, dq, a)
