"""Compiled kernels of the stepping loop (one state ``(n,)``): the per-step bookkeeping and the
integrators' stage arithmetic.

Each kernel does exactly the operations of the NumPy loop in :mod:`hoctl.sim.simulate`, in the
same order and without fast-math, so both paths give the same numbers; only the Pinocchio calls
(ABA, RNEA) stay in the Python loop between them. Importing this module imports Numba.
"""

from __future__ import annotations

import math

from hoctl._jit import njit

__all__ = ["euler_step", "record_step", "rk4_final", "rk4_stage", "shift", "state_finite"]


@njit
def record_step(k, q, dq, tau_cmd, limits, saturate, qr, bound, Q, DQ, TAU, TAU_CMD, sat, tau):
    """Log step ``k`` and apply the saturation: ``Q[k] = q``, ``DQ[k] = dq``, ``tau`` the clipped
    ``tau_cmd`` (``sat`` counts the clipped joints), ``TAU[k]``/``TAU_CMD[k]``.

    Returns:
        True if the run is still healthy: every torque finite and every ``|q − q_r| <= bound``.
    """
    ok = True
    for i in range(q.size):
        Q[k, i] = q[i]
        DQ[k, i] = dq[i]
        c = tau_cmd[i]
        x = c
        if saturate:  # as numpy.minimum(numpy.maximum(c, -limit), limit): NaN stays NaN
            if x < -limits[i]:
                x = -limits[i]
            if x > limits[i]:
                x = limits[i]
            if x != c:  # NaN != NaN: counted, as the NumPy loop counts it
                sat[i] += 1.0
        tau[i] = x
        TAU[k, i] = x
        TAU_CMD[k, i] = c
        if not math.isfinite(x) or not abs(q[i] - qr[k, i]) <= bound[i]:
            ok = False
    return ok


@njit
def shift(tau, td, out):
    """``out = tau − td`` (the torque minus the disturbance at a stage)."""
    for i in range(tau.size):
        out[i] = tau[i] - td[i]


@njit
def rk4_stage(q, dq, a, step, tau, td, v_prev, qs, vs, teff):
    """The next RK4 stage's state: ``vs = dq + step·a``, ``qs = q + step·v_prev``,
    ``teff = tau − td`` (``v_prev`` is ``dq`` for stage 2, ``v2``/``v3`` after)."""
    for i in range(q.size):
        vs[i] = dq[i] + step * a[i]
        qs[i] = q[i] + step * v_prev[i]
        teff[i] = tau[i] - td[i]


@njit
def rk4_final(q, dq, h6, v2, v3, v4, a1, a2, a3, a4, q_out, dq_out):
    """``q + h/6 (dq + 2 (v2 + v3) + v4)`` and ``dq + h/6 (a1 + 2 (a2 + a3) + a4)``."""
    for i in range(q.size):
        q_out[i] = q[i] + h6 * (dq[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
        dq_out[i] = dq[i] + h6 * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])


@njit
def euler_step(q, dq, h, a, q_out, dq_out):
    """Semi-implicit Euler: ``dq' = dq + h a``, then ``q' = q + h dq'``."""
    for i in range(q.size):
        v = dq[i] + h * a[i]
        dq_out[i] = v
        q_out[i] = q[i] + h * v


@njit
def state_finite(q, dq):
    """Whether every position and velocity is finite."""
    for i in range(q.size):
        if not (math.isfinite(q[i]) and math.isfinite(dq[i])):
            return False
    return True
