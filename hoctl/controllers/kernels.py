"""Compiled control laws: the arithmetic of the built-in controllers' ``compute`` for one state
``(n,)``, on preallocated arrays.

Each kernel performs the operations of its controller's NumPy ``compute`` in the same order
(no fast-math), so the two give the same numbers; the Pinocchio part of a law (``M̂(q) a`` by
RNEA, the gravity ``Ĝ(q)``) stays a Pinocchio call in the simulator's Python loop. A controller
offers its kernel through :meth:`hoctl.controllers.Controller.kernel`; the readable ``compute``
remains the reference (and the path of every user-written controller). Importing this module
imports Numba.
"""

from __future__ import annotations

from hoctl._jit import njit

__all__ = ["linear_ct", "linear_pd", "smc"]


@njit
def _ramp(t, soft_start, g, g0, i):
    """A SoftStart gain at ``t`` (``g0`` the value at 0): ``g0 + (g − g0) r``, r = 3s² − 2s³."""
    if soft_start <= 0.0 or t >= soft_start:
        return g[i]
    s = t / soft_start
    r = s * s * (3.0 - 2.0 * s)
    return g0[i] + (g[i] - g0[i]) * r


@njit
def linear_pd(k, t, q, dq, qr, dqr, ddqr, kp, kd, soft_start, kp0, kd0, out, sig, record):
    """PD without its gravity term: ``out = −Kp e − Kd ė`` (the simulator adds Ĝ(q))."""
    for i in range(q.size):
        p = _ramp(t, soft_start, kp, kp0, i)
        d = _ramp(t, soft_start, kd, kd0, i)
        out[i] = -p * (q[i] - qr[k, i]) - d * (dq[i] - dqr[k, i])


@njit
def linear_ct(k, t, q, dq, qr, dqr, ddqr, kp, kd, soft_start, kp0, kd0, out, sig, record):
    """Computed torque's acceleration: ``out = q̈_d − Kd ė − Kp e``."""
    for i in range(q.size):
        p = _ramp(t, soft_start, kp, kp0, i)
        d = _ramp(t, soft_start, kd, kd0, i)
        out[i] = ddqr[k, i] - d * (dq[i] - dqr[k, i]) - p * (q[i] - qr[k, i])


@njit
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x  # 0.0 (signed) or NaN, as numpy.sign


@njit
def smc(k, t, q, dq, qr, dqr, ddqr, c, epsilon, boundary_layer, layered, out, sig, record):
    """SMC's acceleration: ``s = c e + ė``, ``out = q̈_d − c ė − ε sign(s)`` (``sat(s/φ)`` on the
    joints with a boundary layer φ > 0 when ``layered``); ``sig[k] = s`` when ``record``."""
    for i in range(q.size):
        de = dq[i] - dqr[k, i]
        s = c[i] * (q[i] - qr[k, i]) + de
        if layered and boundary_layer[i] > 0.0:
            switch = min(max(s / boundary_layer[i], -1.0), 1.0)
        else:
            switch = _sign(s)
        if record:
            sig[k, i] = s
        out[i] = ddqr[k, i] - c[i] * de - epsilon[i] * switch
