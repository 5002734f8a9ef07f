"""Compiled kernels of the joint-friction step (see :mod:`hoctl.sim.friction`).

Each step solves, for every run of a batch, the implicit velocity update

    W (V − v₀) = −s (D V + φ(V)),

with W = M(q) the joint-space inertia (armature included, ``(n, n)``), ``s`` [s] the step, D the
viscous damping ``(n,)`` [N·m·s/rad] and φ the Coulomb friction, ``φ_j = F_j tanh(V_j / v_s)``
(smooth) or ``φ_j ∈ F_j Sign(V_j)`` (stick-slip, set-valued: a joint at rest stays at rest while
the friction ``|φ_j| <= F_j`` can hold it). ``V`` is the minimiser of the strictly convex

    E(V) = ½ (V − v₀)ᵀ W (V − v₀) + s (½ Vᵀ D V + Σ_j ψ_j(V_j)),

``ψ_j = F_j v_s log cosh(V_j / v_s)`` or ``F_j |V_j|``: Newton's method with a backtracking line
search (smooth), a primal-dual active-set method with a coordinate-descent fallback (stick-slip).
Both loops of :func:`hoctl.simulate` call these same kernels, so they agree to the last bit.
Importing this module imports Numba.
"""

from __future__ import annotations

import math

import numpy as np

from hoctl._jit import njit
from hoctl.sim.kernels import DQ, TAU, Q, state_finite

__all__ = [
    "FROWS",
    "GAMMA",
    "euler_single_first",
    "euler_single_last",
    "imex_single_first",
    "imex_single_last",
    "imex_single_second",
    "imex_single_third",
    "imex_stage2",
    "imex_stage3",
    "implicit_step",
    "torque_minus",
    "torque_minus_between",
]

#: The coefficient γ = 1 − 1/√2 of the IMEX step (:mod:`hoctl.sim.friction`).
GAMMA = 1.0 - math.sqrt(0.5)

_NEWTON_ITERATIONS = 100
_ACTIVE_SET_ITERATIONS = 50
_DESCENT_SWEEPS = 20000


@njit
def _cholesky(A, n, L):
    """``L`` (lower) with ``L Lᵀ = A[:n, :n]``; False if ``A`` is not positive definite."""
    for i in range(n):
        for j in range(i + 1):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            if i == j:
                if not acc > 0.0:
                    return False
                L[i, i] = math.sqrt(acc)
            else:
                L[i, j] = acc / L[j, j]
    return True


@njit
def _cho_solve(L, b, n, x):
    """``x = A⁻¹ b`` from the Cholesky factor ``L`` of ``A`` (``x`` may be ``b``)."""
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


@njit
def _logcosh(x):
    """``log cosh x`` without overflow."""
    a = abs(x)
    return a + math.log1p(math.exp(-2.0 * a)) - math.log(2.0)


@njit
def _energy(A, b, V, s, F, vs, n):
    """``½ Vᵀ A V − bᵀ V + s Σ F_j v_s log cosh(V_j / v_s)`` (E up to a constant)."""
    e = 0.0
    for i in range(n):
        ai = 0.0
        for j in range(n):
            ai += A[i, j] * V[j]
        e += 0.5 * V[i] * ai - b[i] * V[i]
        if F[i] > 0.0:
            e += s * F[i] * vs * _logcosh(V[i] / vs)
    return e


@njit
def _prepare(W, v0, s, D, n, A, b):
    """``A = W + s diag(D)`` and ``b = W v₀``."""
    for i in range(n):
        acc = 0.0
        for j in range(n):
            A[i, j] = W[i, j]
            acc += W[i, j] * v0[j]
        A[i, i] += s * D[i]
        b[i] = acc


@njit
def _solve_smooth(W, v0, s, D, F, vs, V, work, vec, state, prev):
    """The minimiser ``V`` of E with the smooth Coulomb law; False if W is not positive
    definite (``V`` then unchanged)."""
    n = V.shape[0]
    A, H, L = work[0], work[1], work[2]
    b, g, d, Vt = vec[0], vec[1], vec[2], vec[3]
    coulomb = False
    for i in range(n):
        if F[i] > 0.0:
            coulomb = True
    if not coulomb:
        _prepare(W, v0, s, D, n, A, b)
        if not _cholesky(A, n, L):
            return False
        _cho_solve(L, b, n, V)  # the damping-only problem is linear
        return True
    # the start: the stick-slip solution (the limit v_s → 0), close to the smooth one
    if not _solve_stick(W, v0, s, D, F, Vt, work, vec[4:], state, prev):
        return False
    _prepare(W, v0, s, D, n, A, b)
    for _ in range(_NEWTON_ITERATIONS):
        scale = 1.0
        for i in range(n):
            acc = -b[i]
            for j in range(n):
                acc += A[i, j] * Vt[j]
                H[i, j] = A[i, j]
            if F[i] > 0.0:
                th = math.tanh(Vt[i] / vs)
                acc += s * F[i] * th
                H[i, i] += s * F[i] / vs * (1.0 - th * th)
            g[i] = acc
            scale = max(scale, abs(Vt[i]))
        if not _cholesky(H, n, L):
            return False
        _cho_solve(L, g, n, d)
        step, slope = 0.0, 0.0
        for i in range(n):
            step = max(step, abs(d[i]))
            slope += g[i] * d[i]
        if step <= 1e-3 * vs or not slope > 0.0:  # the quadratic region: full steps
            for i in range(n):
                Vt[i] -= d[i]
            if step <= 1e-13 * scale or not slope > 0.0:
                break
            continue
        e0 = _energy(A, b, Vt, s, F, vs, n)
        t = 1.0
        for _ in range(60):
            for i in range(n):
                V[i] = Vt[i] - t * d[i]
            if _energy(A, b, V, s, F, vs, n) <= e0 - 1e-4 * t * slope:
                break
            t *= 0.5
        for i in range(n):
            Vt[i] = V[i]
        if t * step <= 1e-15 * scale:
            break
    for i in range(n):
        V[i] = Vt[i]
    return True


@njit
def _solve_stick(W, v0, s, D, F, V, work, vec, state, prev):
    """The minimiser ``V`` of E with the set-valued Coulomb law (joints exactly at rest where
    the friction holds them); False if W is not positive definite."""
    n = V.shape[0]
    A, Ar, L = work[0], work[1], work[2]
    b, mu, r, x = vec[0], vec[1], vec[2], vec[3]
    _prepare(W, v0, s, D, n, A, b)
    if not _cholesky(A, n, L):
        return False
    _cho_solve(L, b, n, V)
    for i in range(n):
        mu[i] = 0.0
        prev[i] = 2
    converged = False
    for _ in range(_ACTIVE_SET_ITERATIONS):
        same = True
        for i in range(n):
            z = mu[i] + A[i, i] * V[i]
            lim = s * F[i]
            state[i] = 1 if z > lim else (-1 if z < -lim else 0)
            if state[i] != prev[i]:
                same = False
            prev[i] = state[i]
        if same:
            converged = True
            break
        m = 0  # the sliding joints' system: A_RR V_R = b_R − s F_R σ_R
        for i in range(n):
            if state[i] != 0:
                r[m] = b[i] - s * F[i] * state[i]
                c = 0
                for j in range(n):
                    if state[j] != 0:
                        Ar[m, c] = A[i, j]
                        c += 1
                m += 1
        if m and not _cholesky(Ar, m, L):
            return False
        if m:
            _cho_solve(L, r, m, x)
        c = 0
        for i in range(n):
            if state[i] != 0:
                V[i] = x[c]
                c += 1
            else:
                V[i] = 0.0
        for i in range(n):
            if state[i] != 0:
                mu[i] = s * F[i] * state[i]
            else:
                acc = b[i]
                for j in range(n):
                    acc -= A[i, j] * V[j]
                mu[i] = acc
    if converged:  # a fixed point of the active sets: check the sliding joints' directions
        for i in range(n):
            if state[i] != 0 and V[i] * state[i] < 0.0:
                converged = False
    if not converged:  # coordinate descent: slow, but converges for any W
        for _ in range(_DESCENT_SWEEPS):
            change, scale = 0.0, 1.0
            for i in range(n):
                acc = b[i]
                for j in range(n):
                    if j != i:
                        acc -= A[i, j] * V[j]
                lim = s * F[i]
                new = (acc - lim if acc > lim else (acc + lim if acc < -lim else 0.0)) / A[i, i]
                change = max(change, abs(new - V[i]))
                scale = max(scale, abs(new))
                V[i] = new
            if change <= 1e-15 * scale:
                break
    return True


@njit
def _row_ok(W, v, n):
    for i in range(n):
        if not math.isfinite(v[i]):
            return False
        for j in range(n):
            if not math.isfinite(W[i, j]):
                return False
    return True


@njit
def implicit_step(M, v, h, D, F, vs, stick, alive, all_alive):
    """The implicit (backward Euler) friction step of ``h`` [s], in place on ``v`` ``(B, n)``:
    smooth (``stick`` false) or stick-slip Coulomb law. ``M`` ``(B, n, n)``. Runs that are dead
    or not finite are left as they are."""
    B, n = v.shape
    work, vec = np.empty((3, n, n)), np.empty((8, n))
    state, prev = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    out = np.empty(n)
    for k in range(B):
        if not (all_alive or alive[k]) or not _row_ok(M[k], v[k], n):
            continue
        if stick:
            ok = _solve_stick(M[k], v[k], h, D, F, out, work, vec, state, prev)
        else:
            ok = _solve_smooth(M[k], v[k], h, D, F, vs, out, work, vec, state, prev)
        if ok:
            for i in range(n):
                v[k, i] = out[i]


@njit
def imex_stage2(q, v, a1, hg, q2, r2, v2):
    """The IMEX step's second stage before its solve: ``Q₂ = q + γh v``, ``r₂ = v + γh a₁``,
    and ``V₂`` started at ``r₂`` (all ``(B, n)``)."""
    for b in range(q.shape[0]):
        for i in range(q.shape[1]):
            q2[b, i] = q[b, i] + hg * v[b, i]
            r = v[b, i] + hg * a1[b, i]
            r2[b, i] = r
            v2[b, i] = r


@njit
def imex_stage3(q, v, a1, a2, v2, r2, h, d, c, q3, v3):
    """The IMEX step's third stage before its solve: ``Q₃ = q + h (δ v + (1 − δ) V₂)``,
    ``r₃ = v + h (δ a₁ + (1 − δ) a₂) + c (V₂ − r₂)`` (``c = (1 − γ)/γ``) in ``v3``."""
    e = 1.0 - d
    for b in range(q.shape[0]):
        for i in range(q.shape[1]):
            q3[b, i] = q[b, i] + h * (d * v[b, i] + e * v2[b, i])
            v3[b, i] = v[b, i] + h * (d * a1[b, i] + e * a2[b, i]) + c * (v2[b, i] - r2[b, i])


@njit
def torque_minus(tau, td, out):
    """``out = τ − τ_d`` (``tau`` ``(B, n)``, ``td`` ``(n,)``)."""
    for b in range(tau.shape[0]):
        for i in range(tau.shape[1]):
            out[b, i] = tau[b, i] - td[i]


@njit
def torque_minus_between(tau, td0, td1, c, out):
    """``out = τ − (τ_d0 + c (τ_d1 − τ_d0))``: the disturbance interpolated at ``c``."""
    for b in range(tau.shape[0]):
        for i in range(tau.shape[1]):
            out[b, i] = tau[b, i] - (td0[i] + c * (td1[i] - td0[i]))


# ---------------------------------------------------------------- single runs of the compiled loop
#: Rows of the friction buffer ``fb`` ``(FROWS, 1, n)`` of a single run: the first stage's
#: acceleration, the second stage's position, right-hand side and velocity, the third stage's
#: position and velocity, the torque at the second stage.
FA1, FQ2, FR2, FV2, FQ3, FV3, FTMID = range(7)
FROWS = 7


@njit
def _copy_mass(Mq, Mb):
    n = Mq.shape[0]
    for i in range(n):
        for j in range(n):
            Mb[0, i, j] = Mq[i, j]


@njit
def imex_single_first(w, a, hg, fb):
    """The IMEX step's first stage of a single run (``w``: the loop's work array, ``a`` the
    first ABA's ``(1, n)`` acceleration): :func:`imex_stage2` into ``fb``."""
    for i in range(a.shape[1]):
        fb[FA1, 0, i] = a[0, i]
    imex_stage2(w[Q], w[DQ], fb[FA1], hg, fb[FQ2], fb[FR2], fb[FV2])


@njit
def imex_single_second(Mq, Mb, fb, w, hg, D, F, vs, stick, alive, td, j, c):
    """The second stage's friction solve with ``M(Q₂)`` = ``Mq`` ``(n, n)`` (copied into
    ``Mb`` ``(1, n, n)``), and its torque τ − τ_d at ``c`` between ``td[j]`` and ``td[j + 1]``."""
    _copy_mass(Mq, Mb)
    implicit_step(Mb, fb[FV2], hg, D, F, vs, stick, alive, True)
    torque_minus_between(w[TAU], td[j], td[j + 1], c, fb[FTMID])


@njit
def imex_single_third(w, a, fb, h, d, c):
    """The third stage (``a``: the second ABA's acceleration): :func:`imex_stage3`."""
    imex_stage3(w[Q], w[DQ], fb[FA1], a, fb[FV2], fb[FR2], h, d, c, fb[FQ3], fb[FV3])


@njit
def imex_single_last(Mq, Mb, fb, w, hg, D, F, vs, stick, alive):
    """The third stage's friction solve with ``M(Q₃)``, then the new state into ``w``.

    Returns:
        Whether the new state is finite.
    """
    _copy_mass(Mq, Mb)
    implicit_step(Mb, fb[FV3], hg, D, F, vs, stick, alive, True)
    for i in range(w.shape[2]):
        w[Q, 0, i] = fb[FQ3, 0, i]
        w[DQ, 0, i] = fb[FV3, 0, i]
    return state_finite(w, alive, True)


@njit
def euler_single_first(w, a, h, fb):
    """Time-stepping of a single run, its free velocity: ``v* = q̇ + h a`` into ``fb[FV2]``."""
    for i in range(a.shape[1]):
        fb[FV2, 0, i] = w[DQ, 0, i] + h * a[0, i]


@njit
def euler_single_last(Mq, Mb, fb, w, h, D, F, vs, stick, alive):
    """Time-stepping's friction solve with ``M(q)``, then ``q += h v``, ``q̇ = v``.

    Returns:
        Whether the new state is finite.
    """
    _copy_mass(Mq, Mb)
    implicit_step(Mb, fb[FV2], h, D, F, vs, stick, alive, True)
    for i in range(w.shape[2]):
        w[Q, 0, i] = w[Q, 0, i] + h * fb[FV2, 0, i]
        w[DQ, 0, i] = fb[FV2, 0, i]
    return state_finite(w, alive, True)
