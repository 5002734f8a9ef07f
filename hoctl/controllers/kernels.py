"""Compiled control laws: the arithmetic of the built-in controllers' ``compute`` for one state
``(n,)``, on preallocated arrays.

Each kernel performs the operations of its controller's NumPy ``compute`` in the same order
(no fast-math; sums in NumPy's order, :func:`numpy_sum`; the law's ``power`` and ``exp`` are
NumPy's own, see :class:`~hoctl.controllers.LawKernel` and :mod:`hoctl._numpy_loops`), so the
two give the same numbers to the last bit. The Pinocchio part of a law (``M̂(q) a`` by RNEA,
the gravity ``Ĝ(q)``) stays a Pinocchio call in the simulator's Python loop. A controller
offers its kernel through :meth:`hoctl.controllers.Controller.kernel`; the readable ``compute``
remains the reference (and the path of every user-written controller). Importing this module
imports Numba.

Arguments are packed into few arrays (each array argument costs a call about 60 ns):

- ``w`` ``(R, B, n)``: the simulator's work array (B = 1 for a single run); a law reads the
  state from rows :data:`Q` and :data:`DQ` and writes its output to row :data:`OUT`;
- ``ref`` ``(3, K, n)``: the reference ``q_d``, ``q̇_d``, ``q̈_d`` at every control instant;
- ``P`` ``(p, B, n)``: the law's per-joint parameters (per run of a batch); ``C`` ``(c,)``: its
  scalars (codes and flags as floats); ``S`` ``(s, B, n)``: its states and scratch rows, advanced
  in place.
"""

from __future__ import annotations

import math

from hoctl._jit import clip as _clip
from hoctl._jit import njit, numpy_sum
from hoctl._numpy_loops import run_loops

__all__ = [
    "DQ",
    "OUT",
    "Q",
    "hosmc",
    "hosmc_fused",
    "hosmc_inputs",
    "linear_ct",
    "linear_pd",
    "numpy_sum",
    "smc",
]

#: Rows of the simulator's work array a law uses: the state and the law's output.
Q, DQ, OUT = 0, 1, 2


@njit
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x  # 0.0 (signed) or NaN, as numpy.sign


# ---------------------------------------------------------------- linear laws
@njit
def _ramp(t, soft_start, g, g0):
    """A SoftStart gain at ``t`` (``g0`` the value at 0): ``g0 + (g − g0) r``, r = 3s² − 2s³."""
    if soft_start <= 0.0 or t >= soft_start:
        return g
    s = t / soft_start
    r = s * s * (3.0 - 2.0 * s)
    return g0 + (g - g0) * r


@njit
def linear_pd(k, t, w, ref, P, C, record):
    """PD without its gravity term: ``out = −Kp e − Kd ė`` (the simulator adds Ĝ(q)).
    ``P`` rows: kp, kd, kp0, kd0 ``(B, n)``; ``C[0]``: the soft-start duration [s]."""
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            p = _ramp(t, C[0], P[0, b, i], P[2, b, i])
            d = _ramp(t, C[0], P[1, b, i], P[3, b, i])
            w[OUT, b, i] = -p * (w[Q, b, i] - ref[0, k, i]) - d * (w[DQ, b, i] - ref[1, k, i])


@njit
def linear_ct(k, t, w, ref, P, C, record):
    """Computed torque's acceleration: ``out = q̈_d − Kd ė − Kp e`` (``P``, ``C`` as
    :func:`linear_pd`)."""
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            p = _ramp(t, C[0], P[0, b, i], P[2, b, i])
            d = _ramp(t, C[0], P[1, b, i], P[3, b, i])
            w[OUT, b, i] = (
                ref[2, k, i] - d * (w[DQ, b, i] - ref[1, k, i]) - p * (w[Q, b, i] - ref[0, k, i])
            )


# ---------------------------------------------------------------- SMC
@njit
def smc(k, t, w, ref, P, C, sig, record):
    """SMC's acceleration: ``s = c e + ė``, ``out = q̈_d − c ė − ε sign(s)`` (``sat(s/φ)`` on the
    joints with a boundary layer φ > 0 when ``C[0]``); ``sig[k] = s`` when ``record``. ``P``
    rows: c, ε, φ ``(B, n)``."""
    layered = C[0] != 0.0
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            de = w[DQ, b, i] - ref[1, k, i]
            s = P[0, b, i] * (w[Q, b, i] - ref[0, k, i]) + de
            if layered and P[2, b, i] > 0.0:
                switch = _clip(s / P[2, b, i], -1.0, 1.0)
            else:
                switch = _sign(s)
            if record:
                sig[k, b, i] = s
            w[OUT, b, i] = ref[2, k, i] - P[0, b, i] * de - P[1, b, i] * switch


# ---------------------------------------------------------------- HOSMC (and its network)
#: ``variant`` and ``adapt`` codes of the HOSMC kernel.
VARIANT_CODES = {"ism": 0, "sigma": 1, "literal": 2}
ADAPT_CODES = {"shtessel": 0, "moreno": 1, "none": 2}

#: Rows of the HOSMC parameter array ``P``.
A1, A2, LAM, GA, GB, DEAD, SHG, SHE, GAMMA, LEAK, SCALE_E, SCALE_DE = range(12)
#: Entries of its scalars ``C``.
(
    VARIANT, ADAPT, SIGMA_NOMINAL, AMIN, AMAX, BMIN, BMAX, PAA, PAC, PBB, DT, NN, LEAKY, PB0,
    PB1, WBOUND, NN_SIGMA, SCALED, K1_SQRT,
) = range(19)  # fmt: skip
#: Rows of its states and scratch ``S``.
DS0, Z, U_AST, ALPHA, BETA, ABS_E, ABS_DE, PE, PDE = range(9)
#: Rows of the network array ``net`` ``(4, B, m)``: centres, ``1/b²`` (or ``1/(2b²)``) per run,
#: scratch.
C0, C1, INV_DENOM, PROD = range(4)


@njit
def hosmc_inputs(k, t, w, ref, P, C, S, H, net):
    """The inputs of the law's power and exp, which the simulator evaluates with NumPy: ``|e|``,
    ``|ė|`` (and ``|e|^½`` itself when k1 = ½, NumPy's square root), with the network the
    exponents ``H[1] = −‖x − c_j‖² / b_j²`` ``(B, n, m)``."""
    nn = C[NN] != 0.0
    scaled = C[SCALED] != 0.0
    m = net.shape[2]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            e = w[Q, b, i] - ref[0, k, i]
            de = w[DQ, b, i] - ref[1, k, i]
            S[ABS_E, b, i] = abs(e)
            S[ABS_DE, b, i] = abs(de)
            if C[K1_SQRT] != 0.0:
                S[PE, b, i] = math.sqrt(abs(e))
            if nn:
                if scaled:
                    xe, xde = e * P[SCALE_E, b, i], de * P[SCALE_DE, b, i]
                else:
                    xe, xde = e, de
                for j in range(m):
                    d2 = (xe - net[C0, b, j]) ** 2 + (xde - net[C1, b, j]) ** 2
                    H[1, b, i, j] = -d2 * net[INV_DENOM, b, j]


@njit
def hosmc(k, t, w, ref, P, C, S, W, H, net, sig, wlog, record):
    """HOSMC's (and HOSMC-NNA's) acceleration ``q̈_d + u − f̂`` and one control period of its
    states — the sliding variable's integral, ``u_ast``, the gains α̂/β̂ and, with the network,
    its weights ``W`` ``(B, n, m)`` — all updated in place. ``S[PE]``/``S[PDE]`` hold ``|e|^k1``
    and ``|ė|^k2``, ``H[0]`` the features (from :func:`hosmc_inputs` and NumPy). Signals (when
    ``record``): ``sig[0..4, k]`` = σ, α̂, β̂, u_ast, u_nom (before the update); with the network
    ``sig[5, k]`` = f̂, ``sig[6, k]`` = ‖Ŵ‖ and ``wlog[k]`` = Ŵ (after it)."""
    variant, adapt = int(C[VARIANT]), int(C[ADAPT])
    nn = C[NN] != 0.0
    amin, amax, bmin, bmax = C[AMIN], C[AMAX], C[BMIN], C[BMAX]
    dt = C[DT]
    m = W.shape[2]
    prod = net[PROD, 0]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            e = w[Q, b, i] - ref[0, k, i]
            de = w[DQ, b, i] - ref[1, k, i]
            u_nom = -P[A1, b, i] * (_sign(e) * S[PE, b, i]) - P[A2, b, i] * (
                _sign(de) * S[PDE, b, i]
            )
            if variant == 0:
                sigma = de - S[DS0, b, i] - S[Z, b, i]
            elif variant == 1:
                sigma = de + P[LAM, b, i] * e
            else:
                sigma = e
            abs_sigma = abs(sigma)
            sign_sigma = _sign(sigma)
            root = math.sqrt(abs_sigma)
            al, be, ua = S[ALPHA, b, i], S[BETA, b, i], S[U_AST, b, i]
            u_vst = ua - al * sign_sigma * root
            if variant == 1:
                u = u_vst - P[LAM, b, i] * de + (u_nom if C[SIGMA_NOMINAL] != 0.0 else 0.0)
            else:
                u = u_nom + u_vst
            fhat = 0.0
            if nn:
                for j in range(m):
                    prod[j] = W[b, i, j] * H[0, b, i, j]
                fhat = numpy_sum(prod, 0, m)
                w[OUT, b, i] = ref[2, k, i] + u - fhat
            else:
                w[OUT, b, i] = ref[2, k, i] + u - 0.0
            if record:
                sig[0, k, b, i] = sigma
                sig[1, k, b, i] = al
                sig[2, k, b, i] = be
                sig[3, k, b, i] = ua
                sig[4, k, b, i] = u_nom
                if nn:
                    sig[5, k, b, i] = fhat
            # one control period of the states (explicit Euler, after the output)
            if variant == 0:
                S[Z, b, i] = S[Z, b, i] + dt * u_nom
            S[U_AST, b, i] = ua - (dt * be) * sign_sigma
            active = 1.0 if abs_sigma >= P[DEAD, b, i] else 0.0
            if adapt == 0:
                rate = dt * P[GA, b, i] * math.sqrt(P[SHG, b, i] / 2.0)
                a_new = al + rate * (2.0 * active - 1.0)
                b_new = (2.0 * P[SHE, b, i]) * _clip(a_new, amin, amax)
                S[ALPHA, b, i] = _clip(a_new, amin, amax)
                S[BETA, b, i] = _clip(b_new, bmin, bmax)
            elif adapt == 1:
                s_u = sign_sigma * ua
                dalpha = P[GA, b, i] * (C[PAA] * root + C[PAC] * s_u)
                dbeta = 2.0 * P[GB, b, i] * (C[PAC] * root + C[PBB] * s_u)
                S[ALPHA, b, i] = _clip(al + dt * (dalpha * active), amin, amax)
                S[BETA, b, i] = _clip(be + dt * (dbeta * active), bmin, bmax)
            if nn:
                _learn(b, i, e, de, sigma, abs_sigma, dt, P, C, W, H, prod, m)
                if record:
                    for j in range(m):
                        prod[j] = W[b, i, j] * W[b, i, j]
                        if wlog.shape[0] > 1:
                            wlog[k, b, i, j] = W[b, i, j]
                    sig[6, k, b, i] = math.sqrt(numpy_sum(prod, 0, m))


@njit
def hosmc_fused(k, t, w, ref, P, C, S, W, H, net, sig, wlog, record, F, X):
    """:func:`hosmc_inputs`, the law's power and exp — NumPy's own loops, planned in ``F``
    (:func:`hoctl._numpy_loops.plan`; ``X`` its scratch) — and :func:`hosmc`, in one call: the
    numbers of the three separate steps, without two or three calls from Python per period."""
    hosmc_inputs(k, t, w, ref, P, C, S, H, net)
    run_loops(F, X)
    hosmc(k, t, w, ref, P, C, S, W, H, net, sig, wlog, record)


@njit
def _learn(b, i, e, de, sigma, abs_sigma, dt, P, C, W, H, prod, m):
    """One control period of the network weights of run ``b``, joint ``i``: the adaptive law,
    then the norm projection (``W`` updated in place)."""
    if C[NN_SIGMA] != 0.0:
        signal, magnitude = sigma, abs_sigma
    else:
        signal = e * C[PB0] + de * C[PB1]
        magnitude = math.hypot(e, de)
    g = P[GAMMA, b, i]
    for j in range(m):
        rate_w = (g * signal) * H[0, b, i, j]
        if C[LEAKY] != 0.0:
            rate_w -= (g * P[LEAK, b, i] * magnitude) * W[b, i, j]
        W[b, i, j] = W[b, i, j] + dt * rate_w
    bound = C[WBOUND]
    if bound > 0.0:
        for j in range(m):
            prod[j] = W[b, i, j] * W[b, i, j]
        norm = math.sqrt(numpy_sum(prod, 0, m))
        scale = min(1.0, bound / max(norm, 1e-300))
        for j in range(m):
            W[b, i, j] *= scale
