"""The compiled HOSMC and HOSMC-NNA law (:mod:`hoctl.controllers.hosmc`,
:mod:`hoctl.controllers.hosmc_nna`) and how the controller builds its
:class:`~hoctl.controllers.LawKernel`.

The law's inputs travel in named records (:func:`hoctl.controllers.kernels.record`):

- ``G``, the gains, ``(B, n)`` each: ``a1``, ``a2``, ``lam``, ``gamma_alpha``, ``gamma_beta``,
  ``dead_zone``, ``shtessel_gamma``, ``shtessel_eps`` and the network's ``gamma``, ``leakage``,
  ``scale_e``, ``scale_de``;
- ``C``, the scalars: the sliding variable's and the adaptation's switches (``ism``,
  ``linear_surface``, ``shtessel``, ``moreno``: the ``kernel_flags`` of the strategy classes in
  :mod:`hoctl.controllers.hosmc`, none set for σ = S and fixed gains), ``sigma_nominal``,
  the gain bounds, the adaptation's Lyapunov matrix ``p_a``, ``p_c``, ``p_b``, the control period
  ``dt`` and the network's flags;
- ``S``, the states and scratch, ``(B, n)`` each: ``ds0``, ``z`` (the integral sliding
  variable's), ``u_ast``, ``alpha``, ``beta`` and the power's inputs and outputs ``abs_e``,
  ``abs_de``, ``pe``, ``pde``;
- ``N``, the network: its centres ``c_e``, ``c_de`` and ``inv_denom`` ``(B, m)``, a scratch
  ``prod``; with the weights ``W`` ``(B, n, m)`` and ``H``: its ``features`` and ``exponents``
  ``(B, n, m)``;
- ``L``, the signal logs, ``(K, B, n)`` each: ``sigma``, ``alpha``, ``beta``, ``u_ast``,
  ``u_nom``, ``fhat``, ``W_norm``; ``wlog`` the weights ``(K, 1, n, m)``.

The kernel advances its own copy of the states: the controller's, from its reset, seed it.
Importing this module imports Numba.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hoctl._jit import clip, njit, numpy_sum
from hoctl._numpy_loops import run_loops
from hoctl.controllers.base import LawKernel
from hoctl.controllers.kernels import DQ, MOTION, OUT, Q, per_run, record, sign

__all__ = ["NetworkKernel", "hosmc", "hosmc_fused", "hosmc_inputs", "hosmc_kernel"]

#: The switches of the strategies (their ``kernel_flags``, beside them in
#: :mod:`hoctl.controllers.hosmc`), all off: σ = S, fixed gains.
STRATEGY_FLAGS = ("ism", "linear_surface", "shtessel", "moreno")

#: The signals of the kernel's log, in the order of the NumPy law's ``signals()``.
SIGNALS = ("sigma", "alpha", "beta", "u_ast", "u_nom")
NETWORK_SIGNALS = ("fhat", "W_norm")


class NetworkKernel(NamedTuple):
    """The network's part of the kernel (HOSMC-NNA's ``_network_kernel``).

    Attributes:
        gamma, leakage: The learning rate γ and σ-modification κ (number, ``(n,)`` or ``(B, n)``).
        scale: ``(n, 2)`` input scales of ``(e, ė)`` (ones when unscaled).
        scaled: Whether the inputs are scaled.
        W: ``(B, n, m)`` the weights at the start (copied into the kernel's state).
        centers: ``(m, 2)`` centres in the ``(e, ė)`` plane.
        inv_denom: ``(B, m)`` ``1/b²`` (or ``1/(2b²)``) per run and centre.
        leaky: Whether the leakage term is on.
        pb: ``(2,)`` the paper's ``PB`` of the weight law.
        weight_bound: The norm bound of ``Ŵ_i`` (≤ 0: none).
        learn_sigma: Whether the learning signal is σ (else the paper's ``Eᵀ P B``).
    """

    gamma: Any
    leakage: Any
    scale: np.ndarray
    scaled: bool
    W: np.ndarray
    centers: np.ndarray
    inv_denom: np.ndarray
    leaky: bool
    pb: np.ndarray
    weight_bound: float
    learn_sigma: bool


@njit
def hosmc_inputs(k, t, w, ref, G, C, S, H, N):
    """The inputs of the law's power and exp, which the simulator evaluates with NumPy: ``|e|``,
    ``|ė|`` (and ``|e|^½`` itself when k1 = ½, NumPy's square root), with the network the
    exponents ``−‖x − c_j‖² / b_j²`` ``(B, n, m)``."""
    g, c, s, h, nt = G[0], C[0], S[0], H[0], N[0]
    m = nt.c_e.shape[1]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            e = w[Q, b, i] - ref[0, k, i]
            de = w[DQ, b, i] - ref[1, k, i]
            s.abs_e[b, i] = abs(e)
            s.abs_de[b, i] = abs(de)
            if c.k1_sqrt:
                s.pe[b, i] = math.sqrt(abs(e))
            if c.network:
                if c.scaled:
                    xe, xde = e * g.scale_e[b, i], de * g.scale_de[b, i]
                else:
                    xe, xde = e, de
                for j in range(m):
                    d2 = (xe - nt.c_e[b, j]) ** 2 + (xde - nt.c_de[b, j]) ** 2
                    h.exponents[b, i, j] = -d2 * nt.inv_denom[b, j]


@njit
def hosmc(k, t, w, ref, G, C, S, W, H, N, L, wlog, record):
    """HOSMC's (and HOSMC-NNA's) acceleration ``q̈_d + u − f̂`` and one control period of its
    states — the sliding variable's integral, ``u_ast``, the gains α̂/β̂ and, with the network,
    its weights ``W`` ``(B, n, m)`` — all updated in place. ``S.pe``/``S.pde`` hold ``|e|^k1``
    and ``|ė|^k2``, ``H.features`` the features (from :func:`hosmc_inputs` and NumPy). Signals
    (when ``record``): σ, α̂, β̂, u_ast, u_nom (before the update); with the network f̂, ‖Ŵ‖ and
    ``wlog[k]`` = Ŵ (after it)."""
    g, c, s, h, nt, log = G[0], C[0], S[0], H[0], N[0], L[0]
    ism, linear, nn = c.ism, c.linear_surface, c.network
    amax, bmax = c.alpha_max, c.beta_max
    dt = c.dt
    m = W.shape[2]
    prod = nt.prod[0]
    for b in range(w.shape[1]):
        for i in range(w.shape[2]):
            e = w[Q, b, i] - ref[0, k, i]
            de = w[DQ, b, i] - ref[1, k, i]
            u_nom = -g.a1[b, i] * (sign(e) * s.pe[b, i]) - g.a2[b, i] * (sign(de) * s.pde[b, i])
            if ism:
                sigma = de - s.ds0[b, i] - s.z[b, i]
            elif linear:
                sigma = de + g.lam[b, i] * e
            else:
                sigma = e
            abs_sigma = abs(sigma)
            sign_sigma = sign(sigma)
            root = math.sqrt(abs_sigma)
            al, be, ua = s.alpha[b, i], s.beta[b, i], s.u_ast[b, i]
            u_vst = ua - al * sign_sigma * root
            if linear:
                u = u_vst - g.lam[b, i] * de + (u_nom if c.sigma_nominal else 0.0)
            else:
                u = u_nom + u_vst
            fhat = 0.0
            if nn:
                for j in range(m):
                    prod[j] = W[b, i, j] * h.features[b, i, j]
                fhat = numpy_sum(prod, 0, m)
                w[OUT, b, i] = ref[2, k, i] + u - fhat
            else:
                w[OUT, b, i] = ref[2, k, i] + u - 0.0
            w[MOTION, b, i] = ref[2, k, i] + (u - u_vst)
            if record:
                log.sigma[k, b, i] = sigma
                log.alpha[k, b, i] = al
                log.beta[k, b, i] = be
                log.u_ast[k, b, i] = ua
                log.u_nom[k, b, i] = u_nom
                if nn:
                    log.fhat[k, b, i] = fhat
            # one control period of the states (explicit Euler, after the output)
            if ism:
                s.z[b, i] = s.z[b, i] + dt * u_nom
            s.u_ast[b, i] = ua - (dt * be) * sign_sigma
            active = 1.0 if abs_sigma >= g.dead_zone[b, i] else 0.0
            if c.shtessel:
                rate = dt * g.gamma_alpha[b, i] * math.sqrt(g.shtessel_gamma[b, i] / 2.0)
                a_new = al + rate * (2.0 * active - 1.0)
                amin, bmin = g.alpha_min[b, i], g.beta_min[b, i]
                b_new = (2.0 * g.shtessel_eps[b, i]) * clip(a_new, amin, amax)
                s.alpha[b, i] = clip(a_new, amin, amax)
                s.beta[b, i] = clip(b_new, bmin, bmax)
            elif c.moreno:
                s_u = sign_sigma * ua
                dalpha = g.gamma_alpha[b, i] * (c.p_a * root + c.p_c * s_u)
                dbeta = 2.0 * g.gamma_beta[b, i] * (c.p_c * root + c.p_b * s_u)
                amin, bmin = g.alpha_min[b, i], g.beta_min[b, i]
                s.alpha[b, i] = clip(al + dt * (dalpha * active), amin, amax)
                s.beta[b, i] = clip(be + dt * (dbeta * active), bmin, bmax)
            if nn:
                _learn(b, i, e, de, sigma, abs_sigma, dt, g, c, W, h.features, prod, m)
                if record:
                    for j in range(m):
                        prod[j] = W[b, i, j] * W[b, i, j]
                        if wlog.shape[0] > 1:
                            wlog[k, b, i, j] = W[b, i, j]
                    log.W_norm[k, b, i] = math.sqrt(numpy_sum(prod, 0, m))


@njit
def hosmc_fused(k, t, w, ref, G, C, S, W, H, N, L, wlog, record, F, X):
    """:func:`hosmc_inputs`, the law's power and exp — NumPy's own loops, planned in ``F``
    (:func:`hoctl._numpy_loops.plan`; ``X`` its scratch) — and :func:`hosmc`, in one call: the
    numbers of the three separate steps, without two or three calls from Python per period."""
    hosmc_inputs(k, t, w, ref, G, C, S, H, N)
    run_loops(F, X)
    hosmc(k, t, w, ref, G, C, S, W, H, N, L, wlog, record)


@njit
def _learn(b, i, e, de, sigma, abs_sigma, dt, g, c, W, features, prod, m):
    """One control period of the network weights of run ``b``, joint ``i``: the adaptive law,
    then the norm projection (``W`` updated in place)."""
    if c.learn_sigma:
        signal, magnitude = sigma, abs_sigma
    else:
        signal = e * c.pb0 + de * c.pb1
        magnitude = math.hypot(e, de)
    gam = g.gamma[b, i]
    for j in range(m):
        rate_w = (gam * signal) * features[b, i, j]
        if c.leaky:
            rate_w -= (gam * g.leakage[b, i] * magnitude) * W[b, i, j]
        W[b, i, j] = W[b, i, j] + dt * rate_w
    bound = c.weight_bound
    if bound > 0.0:
        for j in range(m):
            prod[j] = W[b, i, j] * W[b, i, j]
        norm = math.sqrt(numpy_sum(prod, 0, m))
        scale = min(1.0, bound / max(norm, 1e-300))
        for j in range(m):
            W[b, i, j] *= scale


def hosmc_kernel(controller, steps: int, record_signals: bool) -> LawKernel | None:
    """The kernel of a :class:`~hoctl.controllers.HOSMC` (or HOSMC-NNA, its network from
    ``controller._network_kernel``) after its reset, for a run of ``steps`` control periods;
    ``None`` if its parameters cannot be compiled (gains that do not broadcast)."""
    p, n = controller.params, controller.n
    B = 1 if controller.batch is None else controller.batch
    shape = (B, n)
    net = controller._network_kernel(steps, record_signals)
    zeros = np.zeros(n)
    m = 1 if net is None else net.W.shape[-1]
    gains = per_run(
        shape, a1=p.a1, a2=p.a2, lam=p.lam, gamma_alpha=p.gamma_alpha, gamma_beta=p.gamma_beta,
        dead_zone=p.dead_zone, shtessel_gamma=p.shtessel_gamma, shtessel_eps=p.shtessel_eps,
        alpha_min=p.alpha_bounds[0], beta_min=p.beta_bounds[0],
        gamma=zeros if net is None else net.gamma, leakage=zeros if net is None else net.leakage,
        scale_e=1.0 if net is None else net.scale[:, 0],
        scale_de=1.0 if net is None else net.scale[:, 1],
    )  # fmt: skip
    if gains is None or per_run(shape, k1=p.k1, k2=controller.k2) is None:
        return None
    amax, bmax = p.alpha_bounds[1], p.beta_bounds[1]
    Pm = getattr(controller.adaptation, "P", np.zeros((2, 2)))
    k1_sqrt = np.ndim(p.k1) == 0 and float(p.k1) == 0.5  # NumPy's x ** 0.5 is sqrt(x)
    flags = {name: False for name in STRATEGY_FLAGS}
    flags.update(controller.surface.kernel_flags)
    flags.update(controller.adaptation.kernel_flags)
    C = record({
        **flags, "sigma_nominal": bool(p.sigma_nominal), "alpha_max": amax, "beta_max": bmax,
        "p_a": float(Pm[0, 0]), "p_c": float(Pm[0, 1]), "p_b": float(Pm[1, 1]),
        "dt": float(controller.dt), "k1_sqrt": bool(k1_sqrt), "network": net is not None,
        "leaky": bool(net is not None and net.leaky),
        "pb0": 0.0 if net is None else float(net.pb[0]),
        "pb1": 0.0 if net is None else float(net.pb[1]),
        "weight_bound": -1.0 if net is None else float(net.weight_bound),
        "learn_sigma": True if net is None else bool(net.learn_sigma),
        "scaled": bool(net is not None and net.scaled),
    })  # fmt: skip
    G = record(gains)
    # the kernel's own states, seeded by the controller's reset
    zero = np.zeros(shape)
    states = {name: zero for name in ("ds0", "z", "abs_e", "abs_de", "pe", "pde")}
    states.update({k: np.reshape(v, shape) for k, v in controller.surface.kernel_states().items()})
    states["u_ast"], states["alpha"], states["beta"] = (
        np.reshape(v, shape) for v in controller.kernel_states()
    )
    order = ("ds0", "z", "u_ast", "alpha", "beta", "abs_e", "abs_de", "pe", "pde")
    S = record({k: states[k] for k in order})
    W = np.zeros((B, n, 1)) if net is None else np.array(net.W.reshape(B, n, m))
    H = record({"features": np.zeros((B, n, m)), "exponents": np.zeros((B, n, m))})
    if net is None:
        N = record({"c_e": np.zeros((B, 1)), "c_de": np.zeros((B, 1)),
                    "inv_denom": np.zeros((B, 1)), "prod": np.zeros((B, 1))})  # fmt: skip
    else:
        N = record({
            "c_e": np.broadcast_to(net.centers[:, 0], (B, m)),
            "c_de": np.broadcast_to(net.centers[:, 1], (B, m)), "inv_denom": net.inv_denom,
            "prod": np.zeros((B, m)),
        })  # fmt: skip
    names = SIGNALS + (() if net is None else NETWORK_SIGNALS)
    K = steps if record_signals else 1
    L = record({name: np.zeros((K, B, n)) for name in (*SIGNALS, *NETWORK_SIGNALS)})
    own_weights = record_signals and net is not None and controller.batch is None
    wlog = np.zeros((steps, 1, n, m) if own_weights else (1, 1, 1, 1))
    s, h = S[0], H[0]
    # the NumPy law's power and exp, on arrays of the shapes the law uses
    state_shape = controller._state_shape()
    e_abs, de_abs = s["abs_e"].reshape(state_shape), s["abs_de"].reshape(state_shape)
    ufuncs = [] if k1_sqrt else [
        (_power_of(p.k1), (e_abs, _exponent(p.k1)), s["pe"].reshape(state_shape))
    ]  # fmt: skip
    ufuncs.append(
        (
            _power_of(controller.k2),
            (de_abs, _exponent(controller.k2)),
            s["pde"].reshape(state_shape),
        )
    )
    if net is not None:
        wshape = (*state_shape, m)
        ufuncs.append((np.exp, (h["exponents"].reshape(wshape),), h["features"].reshape(wshape)))
    logs = {}
    if record_signals:
        logs = {name: L[0][name].reshape(steps, *state_shape) for name in names}
        if own_weights:
            logs["W"] = wlog.reshape(steps, n, m)
    return LawKernel(
        hosmc, (G, C, S, W, H, N, L, wlog), "accel", logs, hosmc_inputs, (G, C, S, H, N),
        tuple(ufuncs), hosmc_fused, motion=True,
    )  # fmt: skip


def _power(base: np.ndarray, exponent, out: np.ndarray) -> None:
    """``out[:] = base ** exponent`` with NumPy's ``**`` (its fast paths included), as
    :func:`~hoctl.controllers.base.sig` computes it."""
    out[:] = base**exponent


#: Scalar exponents for which NumPy's ``**`` is not its ``power`` function (a square root, a
#: square, a reciprocal, ...).
_FAST_EXPONENTS = (-1.0, 0.0, 0.5, 1.0, 2.0)


def _exponent(exponent):
    """The exponent argument for :func:`_power_of`'s function: for ``numpy.power`` a scalar as
    the 0-d array NumPy turns it into at every call (the same values, 0.14 µs less per call)."""
    if _power_of(exponent) is np.power and np.ndim(exponent) == 0:
        return np.array(exponent, dtype=float)
    return exponent


def _power_of(exponent):
    """How to evaluate ``base ** exponent`` exactly as NumPy's ``**`` does: ``numpy.power``
    itself (no temporary array) unless ``**`` takes one of its fast paths."""
    if np.ndim(exponent) == 0 and float(exponent) in _FAST_EXPONENTS:
        return _power
    return np.power
