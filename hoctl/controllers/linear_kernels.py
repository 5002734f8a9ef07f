"""The compiled PD and computed-torque laws (:mod:`hoctl.controllers.pd`,
:mod:`hoctl.controllers.computed_torque`) with their soft-start ramp, and how a controller builds
their :class:`~hoctl.controllers.LawKernel`. Importing this module imports Numba."""

from __future__ import annotations

from hoctl._jit import njit
from hoctl.controllers.base import LawKernel
from hoctl.controllers.kernels import DQ, OUT, Q, per_run, record

__all__ = ["linear_ct", "linear_pd", "soft_start_kernel"]


@njit
def _ramp(t, soft_start, g, g0):
    """A SoftStart gain at ``t`` (``g0`` the value at 0): ``g0 + (g − g0) r``, r = 3s² − 2s³."""
    if soft_start <= 0.0 or t >= soft_start:
        return g
    s = t / soft_start
    r = s * s * (3.0 - 2.0 * s)
    return g0 + (g - g0) * r


@njit
def linear_pd(k, t, w, ref, G, record):
    """PD without its gravity term: ``out = −Kp e − Kd ė`` (the simulator adds Ĝ(q)). ``G``:
    the gains' record (``kp``, ``kd``, ``kp0``, ``kd0`` ``(B, n)``, ``soft_start`` [s])."""
    g = G[0]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            p = _ramp(t, g.soft_start, g.kp[b, i], g.kp0[b, i])
            d = _ramp(t, g.soft_start, g.kd[b, i], g.kd0[b, i])
            w[OUT, b, i] = -p * (w[Q, b, i] - ref[0, k, i]) - d * (w[DQ, b, i] - ref[1, k, i])


@njit
def linear_ct(k, t, w, ref, G, record):
    """Computed torque's acceleration: ``out = q̈_d − Kd ė − Kp e`` (``G`` as :func:`linear_pd`)."""
    g = G[0]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            p = _ramp(t, g.soft_start, g.kp[b, i], g.kp0[b, i])
            d = _ramp(t, g.soft_start, g.kd[b, i], g.kd0[b, i])
            w[OUT, b, i] = (
                ref[2, k, i] - d * (w[DQ, b, i] - ref[1, k, i]) - p * (w[Q, b, i] - ref[0, k, i])
            )


def soft_start_kernel(controller, law: str) -> LawKernel | None:
    """The kernel of a linear law with a :class:`~hoctl.controllers.params.SoftStart` ramp:
    ``law`` ``"pd"`` (output: a torque, gravity added) or ``"computed-torque"`` (an
    acceleration); ``None`` if the gains cannot be broadcast to the run's shape."""
    p = controller.params
    shape = (1 if controller.batch is None else controller.batch, controller.n)
    gains = per_run(
        shape, kp=p.kp, kd=p.kd, kp0=p.kp if p.kp0 is None else p.kp0,
        kd0=p.kd if p.kd0 is None else p.kd0,
    )  # fmt: skip
    if gains is None:
        return None
    G = record({**gains, "soft_start": float(p.soft_start)})
    if law == "pd":
        return LawKernel(linear_pd, (G,), "torque+gravity")
    return LawKernel(linear_ct, (G,), "accel")
