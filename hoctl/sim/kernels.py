"""Compiled kernels of the stepping loop: the per-step bookkeeping and the integrators' stage
arithmetic, for a single run or a batch.

Each kernel does exactly the operations of the NumPy loop in :mod:`hoctl.sim.loop`, in the same
order and without fast-math, so both loops give the same numbers; only the Pinocchio calls (ABA,
RNEA, or their batched forms) stay in the Python loop between them. They work on one work array
``w`` ``(ROWS, B, n)`` (B = 1 for a single run) whose rows are named below (few array arguments:
each costs a Numba call about 60 ns). Importing this module imports Numba.
"""

from __future__ import annotations

import math

import numpy as np

from hoctl._jit import njit
from hoctl.controllers.kernels import DQ, Q

__all__ = [
    "A1",
    "A2",
    "A3",
    "A4",
    "BOUND",
    "LIMIT",
    "QPREV",
    "QS",
    "ROWS",
    "SAT",
    "TAU",
    "TEFF",
    "V2",
    "V3",
    "V4",
    "euler_end",
    "euler_position",
    "euler_velocity",
    "freeze",
    "measure",
    "record_step",
    "record_step_actuated",
    "rk4_end",
    "rk4_stage",
    "stage_torque",
    "state_finite",
]

#: Rows of the work array beyond the law's (``Q``, ``DQ``, ``OUT``, ``MOTION``): the RK4 stage
#: state and velocities, the four accelerations, the torque minus the disturbance, the applied
#: torque, the saturation counts, the effort limits, the divergence bound and the state before
#: the step.
QS, V2, V3, V4, A1, A2, A3, A4, TEFF, TAU, SAT, LIMIT, BOUND, QPREV = range(4, 18)
ROWS = 18


@njit
def _record(k, w, tau_cmd, ref, logs, saturate, td, j, alive, all_alive, act, AB, AT, alpha):
    """:func:`record_step`, with the actuator between the saturation and the plant when
    ``act``: a delay of ``AB.shape[0] − 1`` periods (the ring ``AB`` ``(D + 1, B, n)``, zero
    before the first command arrives), then the first-order lag ``τ += α (u − τ)`` on ``AT``
    (``α = 1``: none)."""
    ok = True
    slots = AB.shape[0]
    write, read = k % slots, (k + 1) % slots
    for b in range(w.shape[1]):
        live = all_alive or alive[b]
        for i in range(w.shape[2]):
            logs[0, k, b, i] = w[Q, b, i]
            logs[1, k, b, i] = w[DQ, b, i]
            w[QPREV, b, i] = w[Q, b, i]
            c = tau_cmd[b, i]
            x = c
            if saturate:  # as numpy.minimum(numpy.maximum(c, -limit), limit): NaN stays NaN
                lim = w[LIMIT, b, i]
                if x < -lim:
                    x = -lim
                if x > lim:
                    x = lim
                if x != c:  # NaN != NaN: counted, as the NumPy loop counts it
                    w[SAT, b, i] += 1.0
            if act:  # every run's actuator goes on; a dead run's output is zeroed below
                AB[write, b, i] = x
                u = AB[read, b, i]
                if alpha == 1.0:
                    x = u
                else:
                    x = AT[b, i] + alpha * (u - AT[b, i])
                AT[b, i] = x
            if live:
                if not math.isfinite(x) or not abs(w[Q, b, i] - ref[0, k, i]) <= w[BOUND, b, i]:
                    ok = False
            else:
                x, c = 0.0, 0.0
            w[TAU, b, i] = x
            w[TEFF, b, i] = x - td[j, i]
            logs[2, k, b, i] = x
            logs[3, k, b, i] = c
    return ok


@njit
def record_step(k, w, tau_cmd, ref, logs, saturate, td, j, alive, all_alive):
    """Log step ``k`` and apply the saturation: ``logs[0..3, k]`` = q, q̇, τ, τ_cmd with τ the
    clipped ``tau_cmd`` (``w[SAT]`` counts the clipped joints), kept in ``w[TAU]``; the runs
    dead before this step (``alive`` false) log and apply zero torque, as the NumPy loop does.
    Sets ``w[TEFF] = τ − τ_d`` at ``td[j]`` (the first ABA's torque) and ``w[QPREV] = q``.

    Returns:
        True if every live run is healthy: its torques finite, every ``|q − q_d| <= bound``.
    """
    # no actuator: the work array stands in for its (untouched) ring and lag state
    return _record(k, w, tau_cmd, ref, logs, saturate, td, j, alive, all_alive, False, w, w[SAT],
                   1.0)  # fmt: skip


@njit
def record_step_actuated(k, w, tau_cmd, ref, logs, saturate, td, j, alive, all_alive, AB, AT,
                         alpha):  # fmt: skip
    """:func:`record_step` with an actuator (delay ring ``AB``, lag state ``AT``, factor
    ``alpha``) between the saturation and the plant: τ is the actuated torque."""
    return _record(k, w, tau_cmd, ref, logs, saturate, td, j, alive, all_alive, True, AB, AT,
                   alpha)  # fmt: skip


@njit
def measure(k, w, m, Z, noisy, SQ, quantize, YB, F, difference, a, dt):
    """What the controller measures at step ``k``, into rows ``Q``, ``DQ`` of ``m``, from the
    plant's state in ``w`` — the NumPy loop's order: the noise draws ``Z`` ``(2, B, n)`` added
    (``noisy``), quantisation ``rint(q / Δ) Δ`` to ``SQ`` ``(n,)`` (``quantize``), a delay of
    ``YB.shape[1] − 1`` periods (the ring ``YB`` ``(2, D + 1, B, n)``, the first measurement
    standing for the ones before it), and the velocity: the delayed one, or (``difference``)
    the filtered difference ``v += a ((y − y_prev) / dt − v)`` on ``F`` ``(2, B, n)`` (``F[0]``
    the previous position, ``F[1]`` v, started at the true velocity)."""
    slots = YB.shape[1]
    write, read = k % slots, (k + 1) % slots
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            qm = w[Q, b, i]
            dqm = w[DQ, b, i]
            if noisy:
                qm = qm + Z[0, b, i]
                dqm = dqm + Z[1, b, i]
            if quantize:
                st = SQ[i]
                qm = np.rint(qm / st) * st
            if k == 0:
                for r in range(slots):
                    YB[0, r, b, i] = qm
                    YB[1, r, b, i] = dqm
            YB[0, write, b, i] = qm
            YB[1, write, b, i] = dqm
            y = YB[0, read, b, i]
            m[Q, b, i] = y
            if difference:
                if k > 0:
                    F[1, b, i] = F[1, b, i] + a * ((y - F[0, b, i]) / dt - F[1, b, i])
                F[0, b, i] = y
                m[DQ, b, i] = F[1, b, i]
            else:
                m[DQ, b, i] = YB[1, read, b, i]


@njit
def stage_torque(w, td, j):
    """``w[TEFF] = τ − τ_d`` at the disturbance sample ``td[j]`` (the first ABA's torque)."""
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            w[TEFF, b, i] = w[TAU, b, i] - td[j, i]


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
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            ab = a[b, i]
            w[acc, b, i] = ab
            w[vel, b, i] = w[DQ, b, i] + c * ab
            w[QS, b, i] = w[Q, b, i] + c * w[prev, b, i]
            w[TEFF, b, i] = w[TAU, b, i] - td[j, i]


@njit
def rk4_end(w, a4, h6, alive, all_alive):
    """The RK4 step, in place: ``q += h/6 (q̇ + 2 (v2 + v3) + v4)``,
    ``q̇ += h/6 (a1 + 2 (a2 + a3) + a4)``.

    Returns:
        Whether every live run's new positions and velocities are finite.
    """
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            dq = w[DQ, b, i]
            w[Q, b, i] = w[Q, b, i] + h6 * (dq + 2.0 * (w[V2, b, i] + w[V3, b, i]) + w[V4, b, i])
            w[DQ, b, i] = dq + h6 * (w[A1, b, i] + 2.0 * (w[A2, b, i] + w[A3, b, i]) + a4[b, i])
    return state_finite(w, alive, all_alive)


@njit
def euler_end(w, a, h, alive, all_alive):
    """Semi-implicit Euler, in place: ``q̇ += h a``, then ``q += h q̇``.

    Returns:
        Whether every live run's new positions and velocities are finite.
    """
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            v = w[DQ, b, i] + h * a[b, i]
            w[DQ, b, i] = v
            w[Q, b, i] = w[Q, b, i] + h * v
    return state_finite(w, alive, all_alive)


@njit
def euler_velocity(w, a, h):
    """Semi-implicit Euler's velocity, in place: ``q̇ += h a`` (then the friction step, then
    :func:`euler_position`)."""
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            w[DQ, b, i] = w[DQ, b, i] + h * a[b, i]


@njit
def euler_position(w, h, alive, all_alive):
    """Semi-implicit Euler's position, in place: ``q += h q̇``.

    Returns:
        Whether every live run's new positions and velocities are finite.
    """
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            w[Q, b, i] = w[Q, b, i] + h * w[DQ, b, i]
    return state_finite(w, alive, all_alive)


@njit
def state_finite(w, alive, all_alive):
    """Whether every live run's positions and velocities are finite."""
    for b in range(w.shape[1]):
        if not (all_alive or alive[b]):
            continue
        for i in range(w.shape[2]):
            if not (math.isfinite(w[Q, b, i]) and math.isfinite(w[DQ, b, i])):
                return False
    return True


@njit
def freeze(w, alive):
    """The dead runs keep their last finite state, at rest: ``q = q_prev``, ``q̇ = 0``."""
    for b in range(w.shape[1]):
        if not alive[b]:
            for i in range(w.shape[2]):
                w[Q, b, i] = w[QPREV, b, i]
                w[DQ, b, i] = 0.0
