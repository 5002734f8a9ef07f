"""The compiled SMC law (:mod:`hoctl.controllers.smc`) and how the controller builds its
:class:`~hoctl.controllers.LawKernel`. Importing this module imports Numba."""

from __future__ import annotations

import numpy as np

from hoctl._jit import clip, njit
from hoctl.controllers.base import LawKernel
from hoctl.controllers.kernels import DQ, OUT, Q, per_run, record, sign

__all__ = ["smc", "smc_kernel"]


@njit
def smc(k, t, w, ref, G, log, record):
    """SMC's acceleration: ``s = c e + ė``, ``out = q̈_d − c ė − ε sign(s)`` (``sat(s/φ)`` on the
    joints with a boundary layer φ > 0 when ``G[0].layered``); ``log[k] = s`` when ``record``.
    ``G``: the gains' record (``c``, ``epsilon``, ``phi`` ``(B, n)``, ``layered``)."""
    g = G[0]
    layered = g.layered
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            de = w[DQ, b, i] - ref[1, k, i]
            s = g.c[b, i] * (w[Q, b, i] - ref[0, k, i]) + de
            if layered and g.phi[b, i] > 0.0:
                switch = clip(s / g.phi[b, i], -1.0, 1.0)
            else:
                switch = sign(s)
            if record:
                log[k, b, i] = s
            w[OUT, b, i] = ref[2, k, i] - g.c[b, i] * de - g.epsilon[b, i] * switch


def smc_kernel(controller, steps: int, record_signals: bool) -> LawKernel | None:
    """The kernel of an :class:`~hoctl.controllers.SMC` for a run of ``steps`` control periods
    (``None`` if its gains cannot be broadcast to the run's shape)."""
    p = controller.params
    shape = (1 if controller.batch is None else controller.batch, controller.n)
    gains = per_run(shape, c=p.c, epsilon=p.epsilon, phi=p.boundary_layer)
    if gains is None:
        return None
    G = record({**gains, "layered": bool(np.any(np.asarray(p.boundary_layer) > 0))})
    s = np.zeros((steps if record_signals else 1, *shape))
    logs = {"s": s if controller.batch else s[:, 0]} if record_signals else {}
    return LawKernel(smc, (G, s), "accel", logs)
