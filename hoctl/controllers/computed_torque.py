"""Computed-torque (inverse dynamics) control: the model-based baseline."""

from __future__ import annotations

from hoctl.controllers.base import Controller, gain

__all__ = ["ComputedTorque"]


class ComputedTorque(Controller):
    """``τ = M̂(q) (q̈_d − Kd ė − Kp e) (+ Ĉ q̇ + Ĝ)``: exact linearisation with the known model.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        kp: Stiffness of the error dynamics [1/s²] (``ë + Kd ė + Kp e = 0``).
        kd: Damping of the error dynamics [1/s].
        uncertainty: Uncertainty mode.
    """

    name = "computed-torque"

    def __init__(self, model, *, kp=100.0, kd=20.0, uncertainty=None) -> None:
        super().__init__(model, uncertainty=uncertainty)
        self.kp = gain(kp, "kp", self.n)
        self.kd = gain(kd, "kd", self.n)

    def compute(self, t, q, dq, ref):
        a = ref.ddq - self.kd * (dq - ref.dq) - self.kp * (q - ref.q)
        return self.knowledge.torque(q, dq, a)

    def params(self):
        return {"kp": self.kp, "kd": self.kd}
