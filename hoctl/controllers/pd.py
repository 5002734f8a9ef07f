"""PD control with (known) gravity compensation: the simplest baseline."""

from __future__ import annotations

from hoctl.controllers.base import Controller, gain

__all__ = ["PD"]


class PD(Controller):
    """``τ = −Kp e − Kd ė + Ĝ(q)``, ``e = q − q_d`` (Ĝ only if the controller knows the bias).

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        kp: Position gain [N·m/rad] (number, ``(n,)`` or ``(B, n)``).
        kd: Velocity gain [N·m·s/rad].
        uncertainty: Uncertainty mode.
    """

    name = "pd"

    def __init__(self, model, *, kp=400.0, kd=60.0, uncertainty=None) -> None:
        super().__init__(model, uncertainty=uncertainty)
        self.kp = gain(kp, "kp", self.n)
        self.kd = gain(kd, "kd", self.n)

    def compute(self, t, q, dq, ref):
        return -self.kp * (q - ref.q) - self.kd * (dq - ref.dq) + self.knowledge.gravity(q)

    def params(self):
        return {"kp": self.kp, "kd": self.kd}
