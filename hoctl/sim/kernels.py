"""Compiled kernels of the stepping loop (one state ``(n,)``): the per-step bookkeeping and the
integrators' stage arithmetic.

Each kernel does exactly the operations of the NumPy loop in :mod:`hoctl.sim.loop`, in the same
order and without fast-math, so both loops give the same numbers; only the Pinocchio calls (ABA,
RNEA) stay in the Python loop between them. They work on one work array ``w`` ``(ROWS, n)``
whose rows are named below (few array arguments: each costs a call about 60 ns). Importing this
module imports Numba.
"""

from __future__ import annotations

import math

from hoctl._jit import njit
from hoctl.controllers.kernels import DQ, Q

__all__ = [
    "A1",
    "A2",
    "A3",
    "A4",
    "BOUND",
    "LIMIT",
    "QS",
    "ROWS",
    "SAT",
    "TAU",
    "TEFF",
    "V2",
    "V3",
    "V4",
    "euler_end",
    "record_step",
    "rk4_end",
    "rk4_stage",
    "stage_torque",
    "state_finite",
]

#: Rows of the work array beyond the law's (``Q``, ``DQ``, ``OUT``): the RK4 stage state and
#: velocities, the four accelerations, the torque minus the disturbance, the applied torque, the
#: saturation counts, the effort limits and the divergence bound.
QS, V2, V3, V4, A1, A2, A3, A4, TEFF, TAU, SAT, LIMIT, BOUND = range(3, 16)
ROWS = 16


@njit
def record_step(k, w, tau_cmd, ref, logs, saturate, td, j):
    """Log step ``k`` and apply the saturation: ``logs[0..3, k]`` = q, q̇, τ, τ_cmd with τ the
    clipped ``tau_cmd`` (``w[SAT]`` counts the clipped joints), kept in ``w[TAU]``; and
    ``w[TEFF] = τ − τ_d`` at ``td[j]``, the first ABA's torque (as :func:`stage_torque`).

    Returns:
        True if the run is still healthy: every torque finite and every ``|q − q_d| <= bound``.
    """
    ok = True
    for i in range(w.shape[1]):
        logs[0, k, i] = w[Q, i]
        logs[1, k, i] = w[DQ, i]
        c = tau_cmd[i]
        x = c
        if saturate:  # as numpy.minimum(numpy.maximum(c, -limit), limit): NaN stays NaN
            lim = w[LIMIT, i]
            if x < -lim:
                x = -lim
            if x > lim:
                x = lim
            if x != c:  # NaN != NaN: counted, as the NumPy loop counts it
                w[SAT, i] += 1.0
        w[TAU, i] = x
        w[TEFF, i] = x - td[j, i]
        logs[2, k, i] = x
        logs[3, k, i] = c
        if not math.isfinite(x) or not abs(w[Q, i] - ref[0, k, i]) <= w[BOUND, i]:
            ok = False
    return ok


@njit
def stage_torque(w, td, j):
    """``w[TEFF] = τ − τ_d`` at the disturbance sample ``td[j]`` (the first ABA's torque)."""
    for i in range(w.shape[1]):
        w[TEFF, i] = w[TAU, i] - td[j, i]


@njit
def rk4_stage(w, a, stage, h, td, j):
    """Store the acceleration ``a`` of RK4 stage ``stage`` (1, 2 or 3) and prepare the next
    stage's state in ``w[QS]``, its velocity in ``w[V2 + stage - 1]`` and ``w[TEFF]``:
    ``v = q̇ + c·a``, ``q_s = q + c·v_prev`` (c = h/2, h/2, h; ``v_prev`` = q̇, v2, v3) and
    ``τ − τ_d`` at ``td[j]`` (the middle, or the end for stage 3)."""
    c = h if stage == 3 else 0.5 * h
    acc = A1 + stage - 1
    vel = V2 + stage - 1
    prev = DQ if stage == 1 else vel - 1
    for i in range(w.shape[1]):
        w[acc, i] = a[i]
        w[vel, i] = w[DQ, i] + c * a[i]
        w[QS, i] = w[Q, i] + c * w[prev, i]
        w[TEFF, i] = w[TAU, i] - td[j, i]


@njit
def rk4_end(w, a4, h6):
    """The RK4 step, in place: ``q += h/6 (q̇ + 2 (v2 + v3) + v4)``,
    ``q̇ += h/6 (a1 + 2 (a2 + a3) + a4)``."""
    for i in range(w.shape[1]):
        dq = w[DQ, i]
        w[Q, i] = w[Q, i] + h6 * (dq + 2.0 * (w[V2, i] + w[V3, i]) + w[V4, i])
        w[DQ, i] = dq + h6 * (w[A1, i] + 2.0 * (w[A2, i] + w[A3, i]) + a4[i])


@njit
def euler_end(w, a, h):
    """Semi-implicit Euler, in place: ``q̇ += h a``, then ``q += h q̇``."""
    for i in range(w.shape[1]):
        v = w[DQ, i] + h * a[i]
        w[DQ, i] = v
        w[Q, i] = w[Q, i] + h * v


@njit
def state_finite(w):
    """Whether every position and velocity is finite."""
    for i in range(w.shape[1]):
        if not (math.isfinite(w[Q, i]) and math.isfinite(w[DQ, i])):
            return False
    return True
