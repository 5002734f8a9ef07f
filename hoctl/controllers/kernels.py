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

import math

import numpy as np

from hoctl._jit import njit

__all__ = ["hosmc", "hosmc_inputs", "linear_ct", "linear_pd", "numpy_sum", "smc"]


@njit
def _ramp(t, soft_start, g, g0, i):
    """A SoftStart gain at ``t`` (``g0`` the value at 0): ``g0 + (g − g0) r``, r = 3s² − 2s³."""
    if soft_start <= 0.0 or t >= soft_start:
        return g[i]
    s = t / soft_start
    r = s * s * (3.0 - 2.0 * s)
    return g0[i] + (g[i] - g0[i]) * r


@njit
def linear_pd(k, t, q, dq, qr, dqr, ddqr, kp, kd, soft_start, kp0, kd0, out, record):
    """PD without its gravity term: ``out = −Kp e − Kd ė`` (the simulator adds Ĝ(q))."""
    for i in range(q.size):
        p = _ramp(t, soft_start, kp, kp0, i)
        d = _ramp(t, soft_start, kd, kd0, i)
        out[i] = -p * (q[i] - qr[k, i]) - d * (dq[i] - dqr[k, i])


@njit
def linear_ct(k, t, q, dq, qr, dqr, ddqr, kp, kd, soft_start, kp0, kd0, out, record):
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
def smc(k, t, q, dq, qr, dqr, ddqr, c, epsilon, boundary_layer, layered, sig, out, record):
    """SMC's acceleration: ``s = c e + ė``, ``out = q̈_d − c ė − ε sign(s)`` (``sat(s/φ)`` on the
    joints with a boundary layer φ > 0 when ``layered``); ``sig[k] = s`` when ``record``."""
    for i in range(q.size):
        de = dq[i] - dqr[k, i]
        s = c[i] * (q[i] - qr[k, i]) + de
        if layered and boundary_layer[i] > 0.0:
            switch = _clip(s / boundary_layer[i], -1.0, 1.0)
        else:
            switch = _sign(s)
        if record:
            sig[k, i] = s
        out[i] = ddqr[k, i] - c[i] * de - epsilon[i] * switch


#: ``variant`` and ``adapt`` codes of the HOSMC kernel.
VARIANT_CODES = {"ism": 0, "sigma": 1, "literal": 2}
ADAPT_CODES = {"shtessel": 0, "moreno": 1, "none": 2}


@njit
def _clip(x, lo, hi):
    """``numpy.minimum(numpy.maximum(x, lo), hi)`` for one value (NaN stays NaN)."""
    if x < lo:
        x = lo
    if x > hi:
        x = hi
    return x


@njit
def _block_sum(a, lo, n):
    """NumPy's pairwise sum of a block of at most 128 terms."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit
def numpy_sum(a, lo, n):
    """``a[lo:lo + n].sum()`` in NumPy's order — its pairwise summation: sequential below 8
    terms, eight accumulators up to 128, the two halves (split at a multiple of 8) above — so a
    kernel's sum is NumPy's sum. (Without recursion: Numba's on-disk cache does not keep
    recursive functions.)"""
    if n <= 128:
        return _block_sum(a, lo, n)
    # the halves of NumPy's recursion, left to right, as a stack of (start, length, partial)
    starts = np.empty(64, dtype=np.int64)
    lengths = np.empty(64, dtype=np.int64)
    sums = np.empty(64)
    state = np.zeros(64, dtype=np.int64)  # 0: not split yet, 1: left done, 2: both done
    top = 0
    starts[0], lengths[0], state[0] = lo, n, 0
    result = 0.0
    while top >= 0:
        length = lengths[top]
        if length <= 128:
            value = _block_sum(a, starts[top], length)
            top -= 1
            if top < 0:
                result = value
                break
            if state[top] == 0:
                sums[top] = value
                state[top] = 1
                half = lengths[top] // 2
                half -= half % 8
                top += 1
                starts[top], lengths[top], state[top] = (
                    starts[top - 1] + half,
                    lengths[top - 1] - half,
                    0,
                )
            else:
                value = sums[top] + value
                # fold finished nodes upwards
                while True:
                    top -= 1
                    if top < 0:
                        result = value
                        break
                    if state[top] == 0:
                        sums[top] = value
                        state[top] = 1
                        half = lengths[top] // 2
                        half -= half % 8
                        top += 1
                        starts[top] = starts[top - 1] + half
                        lengths[top] = lengths[top - 1] - half
                        state[top] = 0
                        break
                    value = sums[top] + value
                if top < 0:
                    break
        else:
            half = length // 2
            half -= half % 8
            top += 1
            starts[top], lengths[top], state[top] = starts[top - 1], half, 0
    return result


@njit
def hosmc_inputs(
    k, t, q, dq, qr, dqr, ddqr, nn, scaled, inv_scale, c0, c1, inv_denom, abs_e, abs_de, arg
):  # fmt: skip
    """The inputs of HOSMC's transcendental functions, which the simulator evaluates with NumPy
    (its ``power`` and ``exp``, so the values are the NumPy law's to the last bit): ``|e|``,
    ``|ė|`` and, with the network, the exponents ``−‖x − c_j‖² / b_j²`` ``(n, m)``."""
    for i in range(q.size):
        e = q[i] - qr[k, i]
        de = dq[i] - dqr[k, i]
        abs_e[i] = abs(e)
        abs_de[i] = abs(de)
        if nn:
            if scaled:
                xe, xde = e * inv_scale[i, 0], de * inv_scale[i, 1]
            else:
                xe, xde = e, de
            for j in range(c0.size):
                d2 = (xe - c0[j]) ** 2 + (xde - c1[j]) ** 2
                arg[i, j] = -d2 * inv_denom[j]


@njit
def hosmc(
    k, t, q, dq, qr, dqr, ddqr,
    a1, a2, pe, pde, variant, lam, sigma_nominal, adapt, bounds, ga, gb, dead_zone, sh_gamma,
    sh_eps, P, dt, ds0, z, u_ast, alpha, beta,
    nn, W, gamma, leakage, leaky, pb, weight_bound, nn_sigma, h, prod, sig, wlog,
    out, record,
):  # fmt: skip
    """HOSMC's (and HOSMC-NNA's) acceleration ``q̈_d + u − f̂`` and one control period of its
    states — the sliding variable's integral ``z``, ``u_ast``, the gains ``alpha``/``beta`` and,
    with ``nn``, the network weights ``W`` ``(n, m)`` — all updated in place. ``pe``/``pde`` are
    ``|e|^k1``/``|ė|^k2`` and ``h`` the features, from :func:`hosmc_inputs` and NumPy. Signals
    (when ``record``): ``sig[0..4, k]`` = σ, α̂, β̂, u_ast, u_nom (before the update); with ``nn``
    ``sig[5, k]`` = f̂, ``sig[6, k]`` = ‖Ŵ‖ and ``wlog[k]`` = Ŵ (after it)."""
    n = q.size
    m = W.shape[1]
    amin, amax, bmin, bmax = bounds[0], bounds[1], bounds[2], bounds[3]
    for i in range(n):
        e = q[i] - qr[k, i]
        de = dq[i] - dqr[k, i]
        u_nom = -a1[i] * (_sign(e) * pe[i]) - a2[i] * (_sign(de) * pde[i])
        if variant == 0:
            sigma = de - ds0[i] - z[i]
        elif variant == 1:
            sigma = de + lam[i] * e
        else:
            sigma = e
        abs_sigma = abs(sigma)
        sign_sigma = _sign(sigma)
        root = math.sqrt(abs_sigma)
        al, be, ua = alpha[i], beta[i], u_ast[i]
        u_vst = ua - al * sign_sigma * root
        if variant == 1:
            u = u_vst - lam[i] * de + (u_nom if sigma_nominal else 0.0)
        else:
            u = u_nom + u_vst
        if nn:
            for j in range(m):
                prod[j] = W[i, j] * h[i, j]
            fhat = numpy_sum(prod, 0, m)
            out[i] = ddqr[k, i] + u - fhat
        else:
            out[i] = ddqr[k, i] + u - 0.0
        if record:
            sig[0, k, i] = sigma
            sig[1, k, i] = al
            sig[2, k, i] = be
            sig[3, k, i] = ua
            sig[4, k, i] = u_nom
            if nn:
                sig[5, k, i] = fhat
        # one control period of the states (explicit Euler, after the output)
        if variant == 0:
            z[i] = z[i] + dt * u_nom
        u_ast[i] = ua - (dt * be) * sign_sigma
        active = 1.0 if abs_sigma >= dead_zone[i] else 0.0
        if adapt == 0:
            rate = dt * ga[i] * math.sqrt(sh_gamma[i] / 2.0)
            a_new = al + rate * (2.0 * active - 1.0)
            b_new = (2.0 * sh_eps[i]) * _clip(a_new, amin, amax)
            alpha[i] = _clip(a_new, amin, amax)
            beta[i] = _clip(b_new, bmin, bmax)
        elif adapt == 1:
            s_u = sign_sigma * ua
            dalpha = ga[i] * (P[0, 0] * root + P[0, 1] * s_u)
            dbeta = 2.0 * gb[i] * (P[0, 1] * root + P[1, 1] * s_u)
            alpha[i] = _clip(al + dt * (dalpha * active), amin, amax)
            beta[i] = _clip(be + dt * (dbeta * active), bmin, bmax)
        if nn:
            if nn_sigma:
                signal, magnitude = sigma, abs_sigma
            else:
                signal = e * pb[0] + de * pb[1]
                magnitude = math.hypot(e, de)
            g = gamma[i]
            for j in range(m):
                rate_w = (g * signal) * h[i, j]
                if leaky:
                    rate_w -= (g * leakage[i] * magnitude) * W[i, j]
                W[i, j] = W[i, j] + dt * rate_w
            if weight_bound > 0.0:
                for j in range(m):
                    prod[j] = W[i, j] * W[i, j]
                norm = math.sqrt(numpy_sum(prod, 0, m))
                scale = min(1.0, weight_bound / max(norm, 1e-300))
                for j in range(m):
                    W[i, j] *= scale
            if record:
                for j in range(m):
                    prod[j] = W[i, j] * W[i, j]
                    wlog[k, i, j] = W[i, j]
                sig[6, k, i] = math.sqrt(numpy_sum(prod, 0, m))
