"""The MuJoCo plant's per-step copies in and out of MuJoCo's arrays, compiled (one call each
instead of several NumPy calls: the plant step's own cost beside ``mj_step``). Importing this
module imports Numba."""

from __future__ import annotations

import math

from hoctl._jit import njit

__all__ = ["state_out", "torque_in"]


@njit
def torque_in(tau, td, j, applied):
    """``applied = τ − τ_d`` at the disturbance sample ``td[j]`` [N·m]."""
    for i in range(tau.shape[0]):
        applied[i] = tau[i] - td[j, i]


@njit
def state_out(qpos, qvel, offset, q, dq):
    """``q = qpos − offset``, ``q̇ = qvel``; whether both are finite."""
    ok = True
    for i in range(q.shape[0]):
        q[i] = qpos[i] - offset[i]
        dq[i] = qvel[i]
        if not (math.isfinite(q[i]) and math.isfinite(dq[i])):
            ok = False
    return ok
