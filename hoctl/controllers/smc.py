"""Classic sliding-mode control with a constant reaching law (paper §3; docs/controllers.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hoctl.controllers.base import Controller
from hoctl.controllers.params import ControllerParams, Gain, gain_field

__all__ = ["SMC", "SMCParams"]


@dataclass(frozen=True, eq=False)
class SMCParams(ControllerParams):
    """Parameters of :class:`SMC`.

    Attributes:
        c: Sliding-surface slope [1/s], > 0.
        epsilon: Switching gain [rad/s²], > 0.
        boundary_layer: Width φ of a boundary layer (``sat(s/φ)`` instead of ``sign(s)``)
            [rad/s], ≥ 0; 0 (default) keeps the discontinuous law.
    """

    c: Gain = gain_field(10.0)
    epsilon: Gain = gain_field(0.5)
    boundary_layer: Gain = gain_field(0.0, low_inclusive=True)


class SMC(Controller):
    """``s = c e + ė``, ``τ = M̂(q) (q̈_d − c ė − ε sign(s)) (+ Ĉ q̇ + Ĝ)``.

    The reaching law ``ṡ = −ε sign(s)`` needs ε above the bound of what the controller does not
    know (the disturbance, and ``f = −M⁻¹(C q̇ + G)`` in the ``"paper"`` uncertainty mode). The
    ``sign`` is not smoothed by default: this is the chattering baseline.

    Args:
        model: Robot model or :class:`~hoctl.controllers.Knowledge`.
        params: :class:`SMCParams`; keyword arguments (``c=``, ``epsilon=``,
            ``boundary_layer=``) override its fields.
        uncertainty: Uncertainty mode.
    """

    name = "smc"
    Params = SMCParams

    def __init__(self, model, params=None, *, uncertainty=None, **overrides):
        super().__init__(model, params, uncertainty=uncertainty, **overrides)
        self._s = None

    def compute(self, t, q, dq, ref):
        p = self.params
        e = q - ref.q
        de = dq - ref.dq
        s = p.c * e + de
        if np.any(p.boundary_layer > 0):
            phi = np.where(p.boundary_layer > 0, p.boundary_layer, 1.0)
            switch = np.where(p.boundary_layer > 0, np.clip(s / phi, -1.0, 1.0), np.sign(s))
        else:
            switch = np.sign(s)
        self._s = s
        a = ref.ddq - p.c * de - p.epsilon * switch
        # the switching term both reaches the surface and rejects the unknown: the known
        # friction is timed with the whole output
        return self.knowledge.torque(q, dq, a, self.dt or 0.0)

    def signals(self):
        return {} if self._s is None else {"s": self._s}

    def kernel(self, steps, record):
        from hoctl.controllers.smc_kernel import smc_kernel

        return smc_kernel(self, steps, record)
