"""Classic sliding-mode control with a constant reaching law (paper §3, spec §1)."""

from __future__ import annotations

import numpy as np

from hoctl.controllers.base import Controller, gain

__all__ = ["SMC"]


class SMC(Controller):
    """``s = c e + ė``, ``τ = M̂(q) (q̈_d − c ė − ε sign(s)) (+ Ĉ q̇ + Ĝ)``.

    The reaching law ``ṡ = −ε sign(s)`` needs ε above the bound of what the controller does not
    know (the disturbance, and ``f = −M⁻¹(C q̇ + G)`` in the ``"paper"`` uncertainty mode). The
    ``sign`` is not smoothed by default: this is the chattering baseline.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        c: Sliding-surface slope [1/s], > 0.
        epsilon: Switching gain [rad/s²], > 0.
        boundary_layer: Width φ of a boundary layer (``sat(s/φ)`` instead of ``sign(s)``) [rad/s];
            0 (default) keeps the discontinuous law.
        uncertainty: Uncertainty mode.
    """

    name = "smc"

    def __init__(self, model, *, c=10.0, epsilon=0.5, boundary_layer=0.0, uncertainty=None):
        super().__init__(model, uncertainty=uncertainty)
        self.c = gain(c, "c", self.n)
        self.epsilon = gain(epsilon, "epsilon", self.n)
        self.boundary_layer = gain(boundary_layer, "boundary_layer", self.n, low_inclusive=True)
        self._s = None

    def compute(self, t, q, dq, ref):
        e = q - ref.q
        de = dq - ref.dq
        s = self.c * e + de
        if np.any(self.boundary_layer > 0):
            phi = np.where(self.boundary_layer > 0, self.boundary_layer, 1.0)
            switch = np.where(self.boundary_layer > 0, np.clip(s / phi, -1.0, 1.0), np.sign(s))
        else:
            switch = np.sign(s)
        self._s = s
        a = ref.ddq - self.c * de - self.epsilon * switch
        return self.knowledge.torque(q, dq, a)

    def signals(self):
        return {} if self._s is None else {"s": self._s}

    def params(self):
        return {"c": self.c, "epsilon": self.epsilon, "boundary_layer": self.boundary_layer}
